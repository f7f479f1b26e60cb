//! Checks the hand-written codecs against the `.lcm` files, with a parser, a hash and a
//! decoder written here independently of the crate's own.

use super::*;
use crate::lcm::{LcmError, LcmMessage};
use std::collections::HashMap;

const ROBOT_STATE_LCM: &str = include_str!("../../lcm/robot_state_t.lcm");
const WALK_COMMAND_LCM: &str = include_str!("../../lcm/walk_command_t.lcm");
const STEP_TELEMETRY_LCM: &str = include_str!("../../lcm/step_telemetry_t.lcm");
const EPISODE_SUMMARY_LCM: &str = include_str!("../../lcm/episode_summary_t.lcm");
const CONTROLLER_EPISODE_LCM: &str = include_str!("../../lcm/controller_episode_t.lcm");

/// A parsed member: name, type, dimensions as (is_variable, size text).
#[derive(Debug)]
struct Field {
    name: String,
    ty: String,
    dims: Vec<(bool, String)>,
}

#[derive(Debug)]
struct Schema {
    package: String,
    name: String,
    fields: Vec<Field>,
}

fn tokens(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.split("//").next().unwrap_or("");
        let mut cur = String::new();
        for ch in line.chars() {
            if ch.is_whitespace() || "{}[];,".contains(ch) {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
                if !ch.is_whitespace() {
                    out.push(ch.to_string());
                }
            } else {
                cur.push(ch);
            }
        }
        if !cur.is_empty() {
            out.push(cur);
        }
    }
    out
}

fn parse(text: &str) -> Schema {
    let t = tokens(text);
    assert_eq!(t[0], "package");
    assert_eq!(t[2], ";");
    assert_eq!(t[3], "struct");
    assert_eq!(t[5], "{");
    let mut fields = Vec::new();
    let mut i = 6;
    while t[i] != "}" {
        let ty = t[i].clone();
        let name = t[i + 1].clone();
        i += 2;
        let mut dims = Vec::new();
        while t[i] == "[" {
            let size = t[i + 1].clone();
            assert_eq!(t[i + 2], "]");
            dims.push((size.parse::<i64>().is_err(), size));
            i += 3;
        }
        assert_eq!(t[i], ";", "after member {name}");
        i += 1;
        fields.push(Field { name, ty, dims });
    }
    Schema {
        package: t[1].clone(),
        name: t[4].clone(),
        fields,
    }
}

/// lcm-gen's hash, written over u64 with an explicit sign-filling shift.
fn schema_fingerprint(s: &Schema) -> u64 {
    fn upd(v: u64, c: i64) -> u64 {
        let sra55 = if v >> 63 == 1 {
            (v >> 55) | !(u64::MAX >> 55)
        } else {
            v >> 55
        };
        ((v << 8) ^ sra55).wrapping_add(c as u64)
    }
    fn upd_str(mut v: u64, s: &str) -> u64 {
        v = upd(v, s.len() as i64);
        for b in s.bytes() {
            v = upd(v, i64::from(b as i8));
        }
        v
    }
    let mut v: u64 = 0x1234_5678;
    for f in &s.fields {
        v = upd_str(v, &f.name);
        v = upd_str(v, &f.ty);
        v = upd(v, f.dims.len() as i64);
        for (var, size) in &f.dims {
            v = upd(v, i64::from(*var));
            v = upd_str(v, size);
        }
    }
    v.rotate_left(1)
}

#[derive(Debug, Clone, PartialEq)]
enum Value {
    I64(i64),
    I32(i32),
    F64(u64),
    Str(String),
    Bool(bool),
    F64s(Vec<u64>),
}

/// Decodes a buffer by walking the schema (fingerprint checked by the caller).
fn schema_decode(s: &Schema, bytes: &[u8]) -> HashMap<String, Value> {
    let mut pos = 8;
    let mut take = |n: usize| {
        let b = bytes[pos..pos + n].to_vec();
        pos += n;
        b
    };
    let mut out: HashMap<String, Value> = HashMap::new();
    for f in &s.fields {
        let scalar = |take: &mut dyn FnMut(usize) -> Vec<u8>| -> Value {
            match f.ty.as_str() {
                "int64_t" => Value::I64(i64::from_be_bytes(take(8).try_into().unwrap())),
                "int32_t" => Value::I32(i32::from_be_bytes(take(4).try_into().unwrap())),
                "double" => Value::F64(u64::from_be_bytes(take(8).try_into().unwrap())),
                "boolean" => Value::Bool(take(1)[0] != 0),
                "string" => {
                    let n = i32::from_be_bytes(take(4).try_into().unwrap()) as usize;
                    let b = take(n);
                    assert_eq!(b[n - 1], 0);
                    Value::Str(String::from_utf8(b[..n - 1].to_vec()).unwrap())
                }
                other => panic!("type {other} not in this test"),
            }
        };
        let v = match f.dims.as_slice() {
            [] => scalar(&mut take),
            [(var, size)] => {
                assert_eq!(f.ty, "double");
                let n = if *var {
                    match out[size.as_str()] {
                        Value::I32(n) => n as usize,
                        ref v => panic!("size {size} is {v:?}"),
                    }
                } else {
                    size.parse().unwrap()
                };
                let xs = (0..n)
                    .map(|_| u64::from_be_bytes(take(8).try_into().unwrap()))
                    .collect();
                Value::F64s(xs)
            }
            _ => panic!("multi-dimensional arrays not in this test"),
        };
        out.insert(f.name.clone(), v);
    }
    assert_eq!(
        pos,
        bytes.len(),
        "schema walk must consume the whole buffer"
    );
    out
}

fn f(x: f64) -> Value {
    Value::F64(x.to_bits())
}
fn fs(x: &[f64]) -> Value {
    Value::F64s(x.iter().map(|v| v.to_bits()).collect())
}
fn s(x: &str) -> Value {
    Value::Str(x.to_owned())
}

fn check<M: LcmMessage>(text: &str, msg: &M, expected: Vec<(&str, Value)>) {
    let schema = parse(text);
    assert_eq!(schema.package, "naodrl");
    assert_eq!(format!("{}.{}", schema.package, schema.name), M::TYPE_NAME);
    assert_eq!(
        schema_fingerprint(&schema),
        M::FINGERPRINT,
        "{}",
        M::TYPE_NAME
    );
    let names: Vec<&str> = schema.fields.iter().map(|f| f.name.as_str()).collect();
    let listed: Vec<&str> = expected.iter().map(|(n, _)| *n).collect();
    assert_eq!(names, listed, "member list of {}", M::TYPE_NAME);
    let bytes = msg.encode().unwrap();
    assert_eq!(&bytes[..8], &M::FINGERPRINT.to_be_bytes());
    let decoded = schema_decode(&schema, &bytes);
    for (name, v) in expected {
        assert_eq!(decoded[name], v, "{}.{name}", M::TYPE_NAME);
    }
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

#[test]
fn robot_state_matches_its_lcm_file() {
    let m = sample_state();
    check(
        ROBOT_STATE_LCM,
        &m,
        vec![
            ("utime", Value::I64(m.utime)),
            ("seq", Value::I64(m.seq)),
            ("session", Value::I64(m.session)),
            ("age_us", Value::I32(m.age_us)),
            ("robot_id", s(&m.robot_id)),
            ("rho", f(m.rho)),
            ("gamma", f(m.gamma)),
            ("phi", f(m.phi)),
            ("psi", f(m.psi)),
            ("ball_seen", Value::Bool(m.ball_seen)),
            ("odometry", fs(&m.odometry)),
            ("velocity", fs(&m.velocity)),
            ("episode", Value::I64(m.episode)),
            ("done", Value::Bool(m.done)),
            ("reward", fs(&m.reward)),
        ],
    );
}

#[test]
fn walk_command_matches_its_lcm_file() {
    let m = sample_command();
    check(
        WALK_COMMAND_LCM,
        &m,
        vec![
            ("utime", Value::I64(m.utime)),
            ("seq", Value::I64(m.seq)),
            ("session", Value::I64(m.session)),
            ("age_us", Value::I32(m.age_us)),
            ("vx", f(m.vx)),
            ("vy", f(m.vy)),
            ("vtheta", f(m.vtheta)),
            ("ttl_ms", Value::I32(m.ttl_ms)),
        ],
    );
}

#[test]
fn step_telemetry_matches_its_lcm_file() {
    let m = sample_step();
    check(
        STEP_TELEMETRY_LCM,
        &m,
        vec![
            ("utime", Value::I64(m.utime)),
            ("episode", Value::I64(m.episode)),
            ("step", Value::I64(m.step)),
            ("scheme", s(&m.scheme)),
            ("n_state", Value::I32(4)),
            ("state", fs(&m.state)),
            ("n_action", Value::I32(3)),
            ("action", fs(&m.action)),
            ("n_reward", Value::I32(3)),
            ("reward", fs(&m.reward)),
            ("epsilon", f(m.epsilon)),
            ("beta", f(m.beta)),
        ],
    );
}

#[test]
fn episode_summary_matches_its_lcm_file() {
    let m = sample_episode();
    check(
        EPISODE_SUMMARY_LCM,
        &m,
        vec![
            ("utime", Value::I64(m.utime)),
            ("run", s(&m.run)),
            ("scheme", s(&m.scheme)),
            ("run_index", Value::I32(m.run_index)),
            ("episode", Value::I64(m.episode)),
            ("steps", Value::I32(m.steps)),
            ("ret", f(m.ret)),
            ("end_cause", s(&m.end_cause)),
            ("goal", Value::Bool(m.goal)),
            ("speed_pct", f(m.speed_pct)),
            ("fault_pct", f(m.fault_pct)),
            ("fitness", f(m.fitness)),
            ("epsilon", f(m.epsilon)),
            ("beta", f(m.beta)),
        ],
    );
}

#[test]
fn controller_episode_matches_its_lcm_file() {
    let m = sample_controller_episode();
    check(
        CONTROLLER_EPISODE_LCM,
        &m,
        vec![
            ("utime", Value::I64(m.utime)),
            ("run", s(&m.run)),
            ("scheme", s(&m.scheme)),
            ("episode", Value::I64(m.episode)),
            ("steps", Value::I64(m.steps)),
            ("ret", f(m.ret)),
            ("epsilon", f(m.epsilon)),
            ("beta", f(m.beta)),
            ("updates", Value::I64(m.updates)),
            ("rejected", Value::I64(m.rejected)),
        ],
    );
}

#[test]
fn independent_hash_reproduces_lcm_example_t() {
    let text = "package exlcm;\nstruct example_t {\n int64_t timestamp;\n double position[3];\n \
                double orientation[4];\n int32_t num_ranges;\n int16_t ranges[num_ranges];\n \
                string name;\n boolean enabled;\n}\n";
    let schema = parse(text);
    assert_eq!(
        schema_fingerprint(&schema),
        0x1baa_9e29_b0fb_aa8b_u64.rotate_left(1)
    );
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
fn fingerprints_are_distinct() {
    let fps = [
        RobotState::FINGERPRINT,
        WalkCommand::FINGERPRINT,
        StepTelemetry::FINGERPRINT,
        EpisodeSummary::FINGERPRINT,
        ControllerEpisode::FINGERPRINT,
    ];
    for i in 0..fps.len() {
        for j in i + 1..fps.len() {
            assert_ne!(fps[i], fps[j]);
        }
    }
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

/// Fingerprints and encodings produced by the Python classes that `lcm-gen -p` (lcm 1.5.3)
/// generates from our `.lcm` files, for the sample messages above.
mod lcm_gen_known_answers {
    use super::*;

    fn hex(s: &str) -> Vec<u8> {
        (0..s.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
            .collect()
    }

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
