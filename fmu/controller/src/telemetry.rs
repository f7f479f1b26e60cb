//! Optional zenoh telemetry of the controller FMU: per-step telemetry (decimated) on
//! `naodrl/run/<run_id>/telemetry` and, at each episode's end, what the controller knows of
//! it ([`ControllerEpisode`]: return, steps, epsilon, beta, updates, rejected) on
//! `naodrl/run/<run_id>/controller`, over the link crate's loopback default (or the JSON5
//! file of `zenoh_config`). Goals and end causes are the plant's: the runner publishes those.
//!
//! Off by default: an FMU that opens sockets unasked would surprise a simulation engineer.
//! The session belongs to the instance, not to its FMU state: `fmi2SetFMUstate` keeps it
//! and restores only the episode's tally ([`Tally`]). Every publication is best effort and
//! never blocks (congestion control `Drop`).

use std::path::PathBuf;

use link::bridge::now_us;
use link::telemetry::TelemetryPublisher;
use link::{ControllerEpisode, LinkSession, SessionConfig, StepTelemetry};

/// What the current episode has gathered so far: part of the FMU state, so that a restored
/// state publishes the episode it belongs to.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tally {
    /// Steps of the episode so far.
    pub steps: i64,
    /// Sum over those steps of the agents' mean reward.
    pub ret: f64,
}

/// What the controller knows when it publishes a step.
pub struct StepInfo<'a> {
    /// Episode of the step (the one that a `done` step ends).
    pub episode: u64,
    /// Observation.
    pub obs: &'a [f64],
    /// Action taken.
    pub action: &'a [f64],
    /// Rewards, one per agent.
    pub rewards: &'a [f64],
    /// The step ended the episode.
    pub done: bool,
    /// Exploration probability.
    pub epsilon: f64,
    /// Transfer probability.
    pub beta: f64,
    /// SARSA(lambda) updates so far.
    pub updates: u64,
    /// Rejected steps so far.
    pub rejected: u64,
}

/// The open session and the current episode's tally.
pub struct Telemetry {
    // Declared first so it drops first: the publishers before the session they live on.
    publisher: TelemetryPublisher,
    _session: LinkSession,
    run: String,
    scheme: String,
    tally: Tally,
}

fn saturating_i64(x: u64) -> i64 {
    i64::try_from(x).unwrap_or(i64::MAX)
}

impl Telemetry {
    /// Opens the session; `NAODRL_ZENOH_ENDPOINT` overrides the loopback endpoint.
    pub fn open(
        run: &str,
        scheme: &str,
        decimation: u32,
        config_file: Option<PathBuf>,
    ) -> Result<Telemetry, String> {
        let cfg = SessionConfig::of_process(None, config_file);
        let session = LinkSession::open(&cfg).map_err(|e| format!("telemetry: {e}"))?;
        let publisher = TelemetryPublisher::new(&session, run, decimation)
            .map_err(|e| format!("telemetry: {e}"))?;
        Ok(Telemetry {
            publisher,
            _session: session,
            run: run.to_owned(),
            scheme: scheme.to_owned(),
            tally: Tally::default(),
        })
    }

    /// The current episode's tally.
    pub fn tally(&self) -> Tally {
        self.tally
    }

    /// Continues from a restored FMU state's tally.
    pub fn restore(&mut self, tally: Tally) {
        self.tally = tally;
    }

    /// Publishes one step, and the controller's episode message when it ended. Publishing
    /// is best effort: a network problem must not stop a simulation.
    pub fn step(&mut self, s: &StepInfo<'_>) {
        let utime = now_us();
        let (scheme, step) = (&self.scheme, self.tally.steps);
        let _ = self.publisher.step_with(|| {
            Ok::<_, link::LinkError>(StepTelemetry {
                utime,
                episode: saturating_i64(s.episode),
                step,
                scheme: scheme.clone(),
                state: s.obs.to_vec(),
                action: s.action.to_vec(),
                reward: s.rewards.to_vec(),
                epsilon: s.epsilon,
                beta: s.beta,
            })
        });
        self.tally.steps += 1;
        self.tally.ret += s.rewards.iter().sum::<f64>() / s.rewards.len().max(1) as f64;
        if s.done {
            let _ = self.publisher.controller_episode(&ControllerEpisode {
                utime,
                run: self.run.clone(),
                scheme: self.scheme.clone(),
                episode: saturating_i64(s.episode),
                steps: self.tally.steps,
                ret: self.tally.ret,
                epsilon: s.epsilon,
                beta: s.beta,
                updates: saturating_i64(s.updates),
                rejected: saturating_i64(s.rejected),
            });
            self.tally = Tally::default();
        }
    }
}
