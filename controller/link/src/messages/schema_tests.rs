//! The generated codecs against python-lcm's bytes, and the generator's output for every kind
//! of member (`lcmgen/test_types.lcm`). A generated type cannot drift from its `.lcm` file;
//! what these check is that the generator writes what lcm-gen's classes write.

use super::*;
use crate::lcm::{LcmError, LcmMessage};

fn hex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

pub(crate) fn sample_state() -> RobotState {
    RobotState {
        utime: 1_700_000_000_123_456,
        seq: 42,
        session: -0x1234_5678_9abc_def0,
        age_us: 1250,
        robot_id: "nao1".into(),
        rho: 812.5,
        gamma: -12.25,
        phi: 33.0,
        psi: 1500.0,
        ball_seen: true,
        odometry: [10.0, -20.0, 45.0],
        velocity: [80.0, -5.5, 12.0],
        episode: 7,
        done: true,
        reward: [-0.5, 0.25, 50.0],
    }
}

pub(crate) fn sample_command() -> WalkCommand {
    WalkCommand {
        utime: 1_700_000_000_223_456,
        seq: 43,
        session: 0x0fed_cba9_8765_4321,
        age_us: 310,
        vx: 120.0,
        vy: -35.5,
        vtheta: 7.25,
        ttl_ms: 400,
    }
}

pub(crate) fn sample_step() -> StepTelemetry {
    StepTelemetry {
        utime: 5,
        episode: 7,
        step: 99,
        scheme: "DRL-NeASh".into(),
        state: vec![800.0, 1.0, -2.0, 1500.0],
        action: vec![120.0, 0.0, -30.0],
        reward: vec![-1.5, -1.5, -1.5],
        epsilon: 0.25,
        beta: 0.5,
    }
}

pub(crate) fn sample_episode() -> EpisodeSummary {
    EpisodeSummary {
        utime: 9,
        run: "kick-2024".into(),
        scheme: "DRL-CoSh".into(),
        run_index: 3,
        episode: 1999,
        steps: 312,
        ret: -417.25,
        end_cause: "goal".into(),
        goal: true,
        speed_pct: 12.5,
        fault_pct: 3.0,
        fitness: 54.75,
        epsilon: 0.01,
        beta: 0.02,
    }
}

pub(crate) fn sample_controller_episode() -> ControllerEpisode {
    ControllerEpisode {
        utime: 11,
        run: "fmu-7".into(),
        scheme: "NeASh".into(),
        episode: 41,
        steps: 87,
        ret: -55.5,
        epsilon: 0.125,
        beta: 0.375,
        updates: 3571,
        rejected: 2,
    }
}

fn roundtrip<M: LcmMessage + PartialEq + std::fmt::Debug>(m: &M) {
    let bytes = m.encode().unwrap();
    assert_eq!(&M::decode(&bytes).unwrap(), m);
    // Every strict prefix is an error, never a panic.
    for k in 0..bytes.len() {
        let err = M::decode(&bytes[..k]).unwrap_err();
        assert!(
            matches!(err, LcmError::Truncated { .. } | LcmError::Length { .. }),
            "prefix {k}: {err:?}"
        );
    }
    // A trailing byte is an error.
    let mut long = bytes.clone();
    long.push(0);
    assert_eq!(M::decode(&long), Err(LcmError::Trailing { extra: 1 }));
    // A wrong fingerprint is an error.
    let mut wrong = bytes;
    wrong[7] ^= 1;
    assert!(matches!(
        M::decode(&wrong),
        Err(LcmError::Fingerprint { .. })
    ));
}

#[test]
fn roundtrips_truncations_trailing_and_fingerprints() {
    roundtrip(&sample_state());
    roundtrip(&sample_command());
    roundtrip(&sample_step());
    roundtrip(&sample_episode());
    roundtrip(&sample_controller_episode());
}

#[test]
fn huge_lengths_are_errors() {
    // step_telemetry with n_state = i32::MAX and n_state = -1.
    let m = sample_step();
    let bytes = m.encode().unwrap();
    // The n_state member sits after fingerprint(8) + 3 * int64(24) + scheme(4 + 9 + 1).
    let at = 8 + 24 + 4 + m.scheme.len() + 1;
    assert_eq!(&bytes[at..at + 4], &[0, 0, 0, 4]);
    for bad in [i32::MAX, -1, i32::MIN, 5] {
        let mut b = bytes.clone();
        b[at..at + 4].copy_from_slice(&bad.to_be_bytes());
        let err = StepTelemetry::decode(&b).unwrap_err();
        if bad == 5 {
            // Plausible but wrong: the rest no longer lines up.
            assert!(err != LcmError::Trailing { extra: 0 });
        } else {
            assert!(
                matches!(err, LcmError::Length { offset, .. } if offset == at),
                "{err:?}"
            );
        }
    }
    // A string length of 2^31 - 1 in robot_state (after fingerprint, utime, seq, session,
    // age_us).
    let mut b = sample_state().encode().unwrap();
    b[36..40].copy_from_slice(&i32::MAX.to_be_bytes());
    assert!(matches!(
        RobotState::decode(&b),
        Err(LcmError::Length { .. })
    ));
}

/// The types of `lcmgen/test_types.lcm`.
mod test_types {
    include!(concat!(env!("OUT_DIR"), "/test_types.rs"));
}

use test_types::{AllTypes, Label, Point, Tree};

fn point(x: f64, y: f64, name: &str) -> Point {
    Point {
        x,
        y,
        label: Label { name: name.into() },
    }
}

fn tree(value: i32, children: Vec<Tree>) -> Tree {
    Tree { children, value }
}

pub(crate) fn sample_all_types() -> AllTypes {
    AllTypes {
        i8: -5,
        i16: -300,
        i32: 70_000,
        i64: -(1 << 40),
        f32: 1.5,
        f64: -2.25,
        text: "h\u{e9}llo".into(),
        flag: true,
        raw: 200,
        r#type: "kw".into(),
        quad: [1, 2, 3, 250],
        blob: vec![9, 8, 7],
        cols: 3,
        grid: vec![vec![1.0, 2.0, 3.0], vec![4.0, 5.0, 6.0]],
        flags: vec![true, false],
        pairs: [vec![1, -2, 3], vec![4, 5, -6]],
        fixed: [[0.5, 1.0, 1.5], [2.0, 2.5, 3.0]],
        origin: point(1.0, 2.0, "o"),
        corners: [point(3.0, 4.0, "a"), point(5.0, 6.0, "b")],
        path: vec![point(7.0, 8.0, "p")],
        tree: tree(0, vec![tree(1, vec![]), tree(2, vec![tree(3, vec![])])]),
    }
}

/// `encode()` of the classes lcm-gen (lcm 1.5.3) generates from `lcmgen/test_types.lcm`, for
/// the values of `sample_all_types`: the fingerprints (see `lcmgen::tests`) and every kind of
/// member.
#[test]
fn test_types_match_python_lcm() {
    let all = "67f71b6aad7dab36fbfed400011170ffffff00000000003fc00000c002000000000000000000\
               0768c3a96c6c6f0001c8000000036b7700010203fa030908070002000000033ff0000000000000\
               4000000000000000400800000000000040100000000000004014000000000000401800000000\
               000001000000000000000001fffffffffffffffe000000000000000300000000000000040000\
               000000000005fffffffffffffffa3f0000003f8000003fc00000400000004020000040400000\
               3ff00000000000004000000000000000000000026f0040080000000000004010000000000000\
               000000026100401400000000000040180000000000000000000262000000000000000001401c\
               00000000000040200000000000000000000270000000000200000000000000010000000100000\
               000000000030000000200000000";
    let tree = "277ca80737fc3570000000020000000000000001000000010000000000000003000000020000\
                0000";
    let m = sample_all_types();
    assert_eq!(m.encode().unwrap(), hex(all));
    assert_eq!(AllTypes::decode(&hex(all)).unwrap(), m);
    assert_eq!(m.tree.encode().unwrap(), hex(tree));
    roundtrip(&m);
}

#[test]
fn a_recursive_type_nests_at_most_max_depth() {
    let deep = |n: usize| (0..n).fold(tree(0, vec![]), |t, i| tree(i as i32, vec![t]));
    let ok = deep(crate::lcm::MAX_DEPTH);
    assert_eq!(Tree::decode(&ok.encode().unwrap()).unwrap(), ok);
    let bytes = deep(crate::lcm::MAX_DEPTH + 1).encode().unwrap();
    assert!(matches!(
        Tree::decode(&bytes),
        Err(LcmError::TooDeep { max: 64, .. })
    ));
}

#[test]
fn test_types_constants() {
    assert_eq!(AllTypes::SMALL, -8i8);
    assert_eq!(AllTypes::MIDDLE, 0x7fffi16);
    assert_eq!(AllTypes::HUGE, i64::MAX);
    assert_eq!(AllTypes::RATIO, 0.5f32);
    assert_eq!(AllTypes::SCALE, 1e-3f64);
}

#[test]
fn arrays_that_share_a_length_must_agree() {
    // rows is derived from grid, and flags must have as many elements.
    let mut m = sample_all_types();
    m.flags.push(true);
    assert_eq!(
        m.encode(),
        Err(LcmError::LengthMismatch {
            what: "flags",
            len: 3,
            expected: 2
        })
    );
    // cols sizes an inner dimension: it is a field, and every row must match it.
    let mut m = sample_all_types();
    m.grid[1].pop();
    assert!(matches!(
        m.encode(),
        Err(LcmError::LengthMismatch {
            what: "grid",
            len: 2,
            expected: 3
        })
    ));
    let mut m = sample_all_types();
    m.pairs[0].push(0);
    assert!(matches!(
        m.encode(),
        Err(LcmError::LengthMismatch { what: "pairs", .. })
    ));
    // n_blob is an int8_t.
    let mut m = sample_all_types();
    m.blob = vec![0; 128];
    assert_eq!(
        m.encode(),
        Err(LcmError::TooLong {
            what: "n_blob",
            len: 128,
            max: 127
        })
    );
}

/// Fingerprints and encodings produced by the Python classes that `lcm-gen -p` (lcm 1.5.3)
/// generates from our `.lcm` files, for the sample messages above.
mod lcm_gen_known_answers {
    use super::*;

    #[test]
    fn fingerprints_match_lcm_gen() {
        // `_get_packed_fingerprint()` of each lcm-gen class: the base hash rotated by one.
        assert_eq!(RobotState::FINGERPRINT, 0x9012_0741_a118_cf2b);
        assert_eq!(WalkCommand::FINGERPRINT, 0xa79b_a820_5240_8788);
        assert_eq!(StepTelemetry::FINGERPRINT, 0x995c_551e_2956_669f);
        assert_eq!(EpisodeSummary::FINGERPRINT, 0x1abc_9d63_2c4d_fb05);
        assert_eq!(ControllerEpisode::FINGERPRINT, 0x5f7d_b08e_1ef7_f019);
    }

    #[test]
    fn encodings_match_python_lcm() {
        let walk = "a79ba8205240878800060a241821a8e0000000000000002b0fedcba98765432100000136\
                    405e000000000000c041c00000000000401d00000000000000000190";
        let step = "995c551e2956669f00000000000000050000000000000007000000000000006300000\
                    00a44524c2d4e65415368000000000440890000000000003ff0000000000000c000000000000000\
                    409770000000000000000003405e0000000000000000000000000000c03e000000000000000000\
                    03bff8000000000000bff8000000000000bff80000000000003fd00000000000003fe000000000\
                    0000";
        let state = "90120741a118cf2b00060a2418202240000000000000002aedcba98765432110000004e2\
                     000000056e616f31004089640000000000c0288000000000004040800000000000409770000000\
                     0000014024000000000000c03400000000000040468000000000004054000000000000c0160000\
                     000000004028000000000000000000000000000701bfe00000000000003fd00000000000004049\
                     000000000000";
        let controller = "5f7db08e1ef7f019000000000000000b00000006666d752d3700000000064e6541536800\
                          00000000000000290000000000000057c04bc000000000003fc00000000000003fd80000\
                          000000000000000000000df30000000000000002";
        let episode = "1abc9d632c4dfb0500000000000000090000000a6b69636b2d32303234000000000944524c\
                       2d436f5368000000000300000000000007cf00000138c07a14000000000000000005676f61\
                       6c000140290000000000004008000000000000404b6000000000003f847ae147ae147b3f94\
                       7ae147ae147b";
        assert_eq!(sample_command().encode().unwrap(), hex(walk));
        assert_eq!(sample_step().encode().unwrap(), hex(step));
        assert_eq!(sample_state().encode().unwrap(), hex(state));
        assert_eq!(sample_episode().encode().unwrap(), hex(episode));
        assert_eq!(
            sample_controller_episode().encode().unwrap(),
            hex(controller)
        );
        assert_eq!(WalkCommand::decode(&hex(walk)).unwrap(), sample_command());
        assert_eq!(RobotState::decode(&hex(state)).unwrap(), sample_state());
        assert_eq!(
            EpisodeSummary::decode(&hex(episode)).unwrap(),
            sample_episode()
        );
    }
}
