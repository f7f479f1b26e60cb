//! Telemetry of a learning run: step samples on `naodrl/run/<run>/telemetry`, the runner's
//! episode summaries on `naodrl/run/<run>/episode` and the controller FMU's on
//! `naodrl/run/<run>/controller`.
//!
//! Everything is sent with congestion control `Drop`: a publication sits on the
//! controller's path (`fmi2DoStep`, the runner's loop, the bridge's callback), and a slow or
//! stalled subscriber must never stall it. Under congestion a message is lost rather than
//! late; episode summaries go at a higher priority than the decimated steps.

use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

use crate::{
    keys, ControllerEpisode, EpisodeSummary, LcmMessage, LinkError, LinkSession, StepTelemetry,
};

/// Publishes one run's telemetry.
pub struct TelemetryPublisher {
    run: String,
    decimation: u64,
    seen: u64,
    /// Steps to skip before the next publication.
    skip: u64,
    published: u64,
    steps: zenoh::pubsub::Publisher<'static>,
    episodes: zenoh::pubsub::Publisher<'static>,
    controller_episodes: zenoh::pubsub::Publisher<'static>,
}

impl std::fmt::Debug for TelemetryPublisher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TelemetryPublisher")
            .field("run", &self.run)
            .field("decimation", &self.decimation)
            .field("seen", &self.seen)
            .field("published", &self.published)
            .finish()
    }
}

/// Puts one encoded message (`what` names it in the error).
fn put(
    publisher: &zenoh::pubsub::Publisher<'static>,
    bytes: Vec<u8>,
    what: &str,
) -> Result<(), LinkError> {
    publisher
        .put(bytes)
        .wait()
        .map_err(LinkError::zenoh(format!("put {what}")))
}

impl TelemetryPublisher {
    /// A publisher for run `run` that publishes every `decimation`-th step (0 counts as 1).
    pub fn new(session: &LinkSession, run: &str, decimation: u32) -> Result<Self, LinkError> {
        let publisher = |key: String, priority| {
            session
                .session()
                .declare_publisher(key.clone())
                .congestion_control(CongestionControl::Drop)
                .priority(priority)
                .wait()
                .map_err(LinkError::zenoh(format!("declare publisher {key}")))
        };
        let steps = publisher(keys::telemetry(run)?, Priority::DataLow)?;
        let episodes = publisher(keys::episode(run)?, Priority::Data)?;
        let controller_episodes = publisher(keys::controller_episode(run)?, Priority::Data)?;
        Ok(Self {
            run: run.to_owned(),
            decimation: u64::from(decimation.max(1)),
            seen: 0,
            skip: 0,
            published: 0,
            steps,
            episodes,
            controller_episodes,
        })
    }

    /// The run id.
    pub fn run(&self) -> &str {
        &self.run
    }

    /// Offers one step; publishes it if it is the first of its group of `decimation`.
    /// Returns whether it was published.
    pub fn step(&mut self, msg: &StepTelemetry) -> Result<bool, LinkError> {
        if !self.turn() {
            return Ok(false);
        }
        self.publish(msg)?;
        Ok(true)
    }

    /// [`step`](Self::step) with the message built by `build`, which runs only for a step
    /// that is published: the skipped ones (nine in ten by default) then cost a counter, not
    /// a message of four allocations and the reads that fill it.
    pub fn step_with<E: From<LinkError>>(
        &mut self,
        build: impl FnOnce() -> Result<StepTelemetry, E>,
    ) -> Result<bool, E> {
        if !self.turn() {
            return Ok(false);
        }
        self.publish(&build()?)?;
        Ok(true)
    }

    /// Counts a step offered; whether it is the first of its group of `decimation`.
    fn turn(&mut self) -> bool {
        self.seen += 1;
        if self.skip > 0 {
            self.skip -= 1;
            return false;
        }
        self.skip = self.decimation - 1;
        true
    }

    fn publish(&mut self, msg: &StepTelemetry) -> Result<(), LinkError> {
        put(&self.steps, msg.encode()?, "step telemetry")?;
        self.published += 1;
        Ok(())
    }

    /// Publishes the controller's view of an episode's end.
    pub fn controller_episode(&self, msg: &ControllerEpisode) -> Result<(), LinkError> {
        put(
            &self.controller_episodes,
            msg.encode()?,
            "controller episode",
        )
    }

    /// Publishes an episode summary.
    pub fn episode(&self, msg: &EpisodeSummary) -> Result<(), LinkError> {
        put(&self.episodes, msg.encode()?, "episode summary")
    }

    /// Steps offered and steps published so far.
    pub fn counts(&self) -> (u64, u64) {
        (self.seen, self.published)
    }
}
