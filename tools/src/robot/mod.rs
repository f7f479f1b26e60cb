//! The zenoh commands: `naodrl robot` (the bridge), `naodrl robot-sim` (the plant as a
//! stand-in robot), `naodrl record` (an LCM log of `naodrl/**`) and `naodrl msg` (one
//! message between JSON and LCM bytes).
//!
//! The logic lives in `link` (bridge core, gate, impairer, recorder) and `drl` (the
//! controller); this module wires them to the command line:
//! - [`bridge`]: `link::bridge::Bridge` around a `drl::Controller` ([`policy`]);
//! - [`robot_sim`]: `nao_plant::Plant` behind `link::gate::RobotCommandGate` ([`sim`]);
//! - [`record`]: `link::recorder::Recorder` until a duration or a signal;
//! - [`msg`]: serde_json and the LCM codecs.
//!
//! Every zenoh command opens the loopback default of `link::session` on
//! `tcp/127.0.0.1:7447`; `--endpoint` or the environment variable `NAODRL_ZENOH_ENDPOINT` move it
//! (tests use private ports), and `--zenoh-config FILE` replaces it.

mod bridge;
pub mod judge;
mod msg;
pub mod policy;
pub mod sim;
mod stop;

use std::path::Path;

use anyhow::Context;
use link::{LinkSession, SessionConfig};
use shortest::Shortest;

pub use self::bridge::bridge;
pub use self::msg::msg;
pub use self::sim::robot_sim;
pub use self::stop::{StopCause, Stopper};

fn open_session(endpoint: Option<&str>, config_file: Option<&Path>) -> anyhow::Result<LinkSession> {
    let cfg = SessionConfig::of_process(endpoint, config_file.map(Path::to_path_buf));
    LinkSession::open(&cfg).with_context(|| format!("opening a zenoh session ({})", cfg.endpoint))
}

/// Checks a duration flag: a finite number of seconds above zero.
fn positive_seconds(flag: &str, seconds: f64) -> anyhow::Result<()> {
    anyhow::ensure!(
        seconds.is_finite() && seconds > 0.0,
        "{flag} must be a positive number of seconds, got {}",
        Shortest(seconds)
    );
    Ok(())
}

fn write_json(path: &Path, value: &serde_json::Value) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))
}

/// `naodrl record`: everything heard on `key` into the LCM log file `out`, until `duration`
/// seconds have passed or SIGINT/SIGTERM; prints the number of events.
pub fn record(
    out: &Path,
    key: &str,
    duration: Option<f64>,
    zenoh_config: Option<&Path>,
) -> anyhow::Result<()> {
    let stopper = Stopper::install(duration)?;
    let session = open_session(None, zenoh_config)?;
    let recorder = link::recorder::Recorder::start(&session, out, key)?;
    eprintln!("naodrl record: {key} -> {}", out.display());
    let cause = fmi2::items::name(&stopper.wait());
    let n = recorder.finish()?;
    session.close()?;
    eprintln!("naodrl record: stopped ({cause}), {n} events");
    println!("{n}");
    Ok(())
}
