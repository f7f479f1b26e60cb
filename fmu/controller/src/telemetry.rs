//! Optional zenoh telemetry of the controller FMU: per-step telemetry (decimated) and a
//! per-episode summary, on `naodrl/<run_id>/telemetry` and `naodrl/<run_id>/episode`, over the
//! link crate's loopback default (or the JSON5 file of `zenoh_config`). Off by default: an
//! FMU that opens sockets unasked would surprise a simulation engineer.

use std::path::PathBuf;

use link::bridge::now_us;
use link::telemetry::TelemetryPublisher;
use link::{EpisodeSummary, LinkSession, SessionConfig, StepTelemetry};

/// The open session and what an episode has gathered so far.
pub struct Telemetry {
    // Declared first so it drops first: the publishers before the session they live on.
    publisher: TelemetryPublisher,
    _session: LinkSession,
    run: String,
    scheme: String,
    step: i64,
    ret: f64,
}

impl Telemetry {
    /// Opens the session; `NAODRL_ZENOH_ENDPOINT` overrides the loopback endpoint.
    pub fn open(
        run: &str,
        scheme: &str,
        decimation: u32,
        config_file: Option<PathBuf>,
    ) -> Result<Telemetry, String> {
        let mut cfg = SessionConfig {
            config_file,
            ..SessionConfig::default()
        };
        if let Ok(endpoint) = std::env::var("NAODRL_ZENOH_ENDPOINT") {
            cfg.endpoint = endpoint;
        }
        let session = LinkSession::open(&cfg).map_err(|e| format!("telemetry: {e}"))?;
        let publisher = TelemetryPublisher::new(&session, run, decimation)
            .map_err(|e| format!("telemetry: {e}"))?;
        Ok(Telemetry {
            publisher,
            _session: session,
            run: run.to_owned(),
            scheme: scheme.to_owned(),
            step: 0,
            ret: 0.0,
        })
    }

    /// Publishes one step, and the episode summary when it ended. Publishing is best effort:
    /// a network problem must not stop a simulation.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        episode: u64,
        obs: &[f64],
        action: &[f64],
        rewards: &[f64],
        done: bool,
        epsilon: f64,
        beta: f64,
    ) {
        let utime = now_us();
        let _ = self.publisher.step(&StepTelemetry {
            utime,
            episode: episode as i64,
            step: self.step,
            scheme: self.scheme.clone(),
            state: obs.to_vec(),
            action: action.to_vec(),
            reward: rewards.to_vec(),
            epsilon,
            beta,
        });
        self.step += 1;
        self.ret += rewards.iter().sum::<f64>() / rewards.len().max(1) as f64;
        if done {
            let _ = self.publisher.episode(&EpisodeSummary {
                utime,
                run: self.run.clone(),
                scheme: self.scheme.clone(),
                run_index: 0,
                episode: episode as i64,
                steps: self.step as i32,
                ret: self.ret,
                end_cause: "done".into(),
                goal: false,
                speed_pct: f64::NAN,
                fault_pct: f64::NAN,
                fitness: f64::NAN,
                epsilon,
                beta,
            });
            self.step = 0;
            self.ret = 0.0;
        }
    }
}
