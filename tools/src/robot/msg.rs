//! `naodrl msg encode|decode TYPE`: one message between JSON (the struct's members, by
//! name) and LCM bytes, so that tests in any language can check our codec against theirs.

use std::io::{Read, Write};

use anyhow::Context;
use link::{ControllerEpisode, EpisodeSummary, LcmMessage, RobotState, StepTelemetry, WalkCommand};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// The message type names `naodrl msg` takes.
pub const KINDS: [&str; 5] = [
    "robot_state",
    "walk_command",
    "step_telemetry",
    "episode_summary",
    "controller_episode",
];

fn encode<M: LcmMessage + DeserializeOwned>(json: &str) -> anyhow::Result<Vec<u8>> {
    let m: M = serde_json::from_str(json).with_context(|| format!("JSON of {}", M::TYPE_NAME))?;
    Ok(m.encode()?)
}

fn decode<M: LcmMessage + Serialize>(bytes: &[u8]) -> anyhow::Result<String> {
    let m = M::decode(bytes).with_context(|| format!("LCM bytes of {}", M::TYPE_NAME))?;
    Ok(serde_json::to_string(&m)?)
}

/// The JSON codec of one message type.
struct Codec {
    encode: fn(&str) -> anyhow::Result<Vec<u8>>,
    decode: fn(&[u8]) -> anyhow::Result<String>,
}

impl Codec {
    fn of<M: LcmMessage + Serialize + DeserializeOwned>() -> Codec {
        Codec {
            encode: encode::<M>,
            decode: decode::<M>,
        }
    }

    /// The codec of a `kind` name.
    fn named(kind: &str) -> anyhow::Result<Codec> {
        Ok(match kind {
            "robot_state" => Codec::of::<RobotState>(),
            "walk_command" => Codec::of::<WalkCommand>(),
            "step_telemetry" => Codec::of::<StepTelemetry>(),
            "episode_summary" => Codec::of::<EpisodeSummary>(),
            "controller_episode" => Codec::of::<ControllerEpisode>(),
            other => anyhow::bail!("unknown message type {other:?}; one of {KINDS:?}"),
        })
    }
}

/// JSON text of a `kind` message to its LCM bytes.
pub fn encode_json(kind: &str, json: &str) -> anyhow::Result<Vec<u8>> {
    (Codec::named(kind)?.encode)(json)
}

/// LCM bytes of a `kind` message to JSON text.
pub fn decode_bytes(kind: &str, bytes: &[u8]) -> anyhow::Result<String> {
    (Codec::named(kind)?.decode)(bytes)
}

/// `encode`: JSON on stdin, LCM bytes on stdout; `decode`: the reverse.
pub fn msg(direction: &str, kind: &str) -> anyhow::Result<()> {
    let mut input = Vec::new();
    std::io::stdin()
        .read_to_end(&mut input)
        .context("reading stdin")?;
    let out = match direction {
        "encode" => encode_json(
            kind,
            std::str::from_utf8(&input).context("stdin is not UTF-8")?,
        )?,
        "decode" => (decode_bytes(kind, &input)? + "\n").into_bytes(),
        other => anyhow::bail!("direction must be encode or decode, got {other:?}"),
    };
    let mut stdout = std::io::stdout().lock();
    stdout.write_all(&out)?;
    stdout.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_round_trips_through_lcm_bytes() {
        let json = r#"{"utime":5,"seq":2,"session":-7,"age_us":40,"vx":100.5,"vy":-3.25,"vtheta":1e-3,"ttl_ms":600}"#;
        let bytes = encode_json("walk_command", json).unwrap();
        assert_eq!(&bytes[..8], &WalkCommand::FINGERPRINT.to_be_bytes());
        let back = decode_bytes("walk_command", &bytes).unwrap();
        assert_eq!(
            back,
            r#"{"utime":5,"seq":2,"session":-7,"age_us":40,"vx":100.5,"vy":-3.25,"vtheta":0.001,"ttl_ms":600}"#
        );
    }

    #[test]
    fn unknown_types_members_and_bad_bytes_are_errors() {
        assert!(encode_json("nope", "{}").is_err());
        assert!(encode_json("walk_command", r#"{"utime":5}"#).is_err());
        let json = r#"{"utime":5,"seq":2,"session":1,"age_us":0,"vx":1,"vy":0,"vtheta":0,"ttl_ms":6,"extra":1}"#;
        assert!(encode_json("walk_command", json).is_err());
        assert!(decode_bytes("robot_state", &[0; 5]).is_err());
    }
}
