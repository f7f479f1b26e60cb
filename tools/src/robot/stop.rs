//! When a long-running command stops: after `--duration`, or at SIGINT/SIGTERM (the `ctrlc`
//! crate with its `termination` feature), so that each command can leave cleanly: the
//! bridge commands zero and both write their stats.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use shortest::Shortest;

/// Set by the signal handler; one per process, as the handler is.
static SIGNALLED: AtomicBool = AtomicBool::new(false);
static INSTALLED: OnceLock<Result<(), String>> = OnceLock::new();

/// Why a command stopped; its serde name (`fmi2::items::name`) is what the stats files and
/// the log lines say.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopCause {
    /// SIGINT or SIGTERM.
    Signal,
    /// `--duration` passed.
    Duration,
    /// The command finished its work (e.g. `--episodes`).
    Done,
}

/// Watches the signal flag and a deadline.
#[derive(Debug, Clone, Copy)]
pub struct Stopper {
    deadline: Option<Instant>,
}

impl Stopper {
    /// Installs the process's signal handler (once; later calls reuse it) and starts the
    /// clock of `duration_s`.
    pub fn install(duration_s: Option<f64>) -> anyhow::Result<Self> {
        INSTALLED
            .get_or_init(|| {
                ctrlc::set_handler(|| SIGNALLED.store(true, Ordering::SeqCst))
                    .map_err(|e| e.to_string())
            })
            .clone()
            .map_err(|e| anyhow::anyhow!("installing the signal handler: {e}"))?;
        let deadline = match duration_s {
            Some(d) if d.is_finite() && d >= 0.0 => {
                Some(Instant::now() + Duration::from_secs_f64(d))
            }
            Some(d) => {
                anyhow::bail!(
                    "--duration must be a non-negative number of seconds, got {}",
                    Shortest(d)
                )
            }
            None => None,
        };
        Ok(Self { deadline })
    }

    /// Why to stop now, if so.
    pub fn check(&self) -> Option<StopCause> {
        if SIGNALLED.load(Ordering::SeqCst) {
            Some(StopCause::Signal)
        } else if self.deadline.is_some_and(|d| Instant::now() >= d) {
            Some(StopCause::Duration)
        } else {
            None
        }
    }

    /// Blocks until a signal or the deadline.
    pub fn wait(&self) -> StopCause {
        loop {
            if let Some(c) = self.check() {
                return c;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}
