//! Fuzzing every decoder with a million random and mutated buffers (seeded), and property
//! round trips.

use super::schema_tests::{
    sample_all_types, sample_command, sample_controller_episode, sample_episode, sample_state,
    sample_step,
};
use super::*;
use crate::lcm::LcmMessage;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Buffers per decoder; the five message types make a million, the generator's test type
/// adds its own.
const PER_DECODER: usize = 200_000;

fn mutate(rng: &mut ChaCha8Rng, seed: &[u8]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..rng.gen_range(1..4) {
        match rng.gen_range(0..6) {
            0 if !b.is_empty() => {
                let i = rng.gen_range(0..b.len());
                b[i] ^= 1 << rng.gen_range(0..8);
            }
            1 if !b.is_empty() => {
                let i = rng.gen_range(0..b.len());
                b[i] = rng.gen();
            }
            2 => b.truncate(rng.gen_range(0..=b.len())),
            3 => {
                let i = rng.gen_range(0..=b.len());
                b.insert(i, rng.gen());
            }
            4 if b.len() >= 12 => {
                // Overwrite a 4-byte window with an extreme length.
                let i = rng.gen_range(8..=b.len() - 4);
                let v: i32 =
                    [i32::MAX, i32::MIN, -1, 0, 1, 1 << 20, (1 << 20) + 1][rng.gen_range(0..7)];
                b[i..i + 4].copy_from_slice(&v.to_be_bytes());
            }
            _ => b.extend((0..rng.gen_range(0..16)).map(|_| rng.gen::<u8>())),
        }
    }
    b
}

/// Returns (decoded, canonical) counts; panics only if a decoded buffer fails to re-encode
/// to the same bytes.
fn fuzz<M: LcmMessage>(seed_msg: &M, rng_seed: u64) -> usize {
    let seed = seed_msg.encode().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(rng_seed);
    let mut ok = 0;
    for i in 0..PER_DECODER {
        let buf = if i % 2 == 0 {
            mutate(&mut rng, &seed)
        } else {
            // Random bytes behind a valid fingerprint, so decoding goes past the first check.
            let n = rng.gen_range(0..seed.len() * 2);
            let mut b = M::FINGERPRINT.to_be_bytes().to_vec();
            b.extend((0..n).map(|_| rng.gen::<u8>()));
            b
        };
        if let Ok(m) = M::decode(&buf) {
            ok += 1;
            assert_eq!(m.encode().unwrap(), buf, "decode/encode must be canonical");
        }
    }
    ok
}

#[test]
fn a_million_fuzzed_buffers_never_panic() {
    let ok = [
        fuzz(&sample_state(), 1),
        fuzz(&sample_command(), 2),
        fuzz(&sample_step(), 3),
        fuzz(&sample_episode(), 4),
        fuzz(&sample_controller_episode(), 5),
        fuzz(&sample_all_types(), 6),
    ];
    // Single-bit flips in doubles decode fine, so every decoder accepted some buffers.
    assert!(ok.iter().all(|&n| n > 1000), "{ok:?}");
}

fn text() -> impl Strategy<Value = String> {
    proptest::collection::vec(any::<char>(), 0..12).prop_map(|v| v.into_iter().collect())
}

fn doubles() -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(any::<f64>(), 0..8)
}

fn same_bytes<M: LcmMessage>(m: &M) -> bool {
    let b = m.encode().unwrap();
    M::decode(&b).unwrap().encode().unwrap() == b
}

proptest! {
    #[test]
    fn robot_state_roundtrips(utime: i64, seq: i64, session: i64, age_us: i32, id in text(), v: [f64; 4], seen: bool, odo: [f64; 3], vel: [f64; 3], episode: i64, done: bool, reward: [f64; 3]) {
        let m = RobotState { utime, seq, session, age_us, robot_id: id, rho: v[0], gamma: v[1], phi: v[2], psi: v[3], ball_seen: seen, odometry: odo, velocity: vel, episode, done, reward };
        prop_assert!(same_bytes(&m));
        if v.iter().chain(odo.iter()).chain(vel.iter()).chain(reward.iter()).all(|x| !x.is_nan()) {
            prop_assert_eq!(RobotState::decode(&m.encode().unwrap()).unwrap(), m);
        }
    }

    #[test]
    fn walk_command_roundtrips(utime: i64, seq: i64, session: i64, age_us: i32, v: [f64; 3], ttl_ms: i32) {
        let m = WalkCommand { utime, seq, session, age_us, vx: v[0], vy: v[1], vtheta: v[2], ttl_ms };
        prop_assert!(same_bytes(&m));
    }

    #[test]
    fn step_telemetry_roundtrips(utime: i64, episode: i64, step: i64, scheme in text(),
                                 state in doubles(), action in doubles(), reward in doubles(),
                                 epsilon: f64, beta: f64) {
        let m = StepTelemetry { utime, episode, step, scheme, state, action, reward, epsilon, beta };
        prop_assert!(same_bytes(&m));
    }

    #[test]
    fn episode_summary_roundtrips(utime: i64, run in text(), scheme in text(), run_index: i32,
                                  episode: i64, steps: i32, f: [f64; 6], end_cause in text(),
                                  goal: bool, beta: f64) {
        let m = EpisodeSummary { utime, run, scheme, run_index, episode, steps, ret: f[0],
            end_cause, goal, speed_pct: f[1], fault_pct: f[2], fitness: f[3], epsilon: f[4], beta };
        prop_assert!(same_bytes(&m));
    }
    #[test]
    fn controller_episode_roundtrips(utime: i64, run in text(), scheme in text(), episode: i64,
                                     steps: i64, f: [f64; 3], updates: i64, rejected: i64) {
        let m = ControllerEpisode { utime, run, scheme, episode, steps, ret: f[0],
            epsilon: f[1], beta: f[2], updates, rejected };
        prop_assert!(same_bytes(&m));
    }
}
