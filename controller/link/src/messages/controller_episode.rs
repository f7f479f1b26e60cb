use crate::lcm::fingerprint::{fingerprint, Member};
use crate::lcm::{LcmError, LcmMessage, LcmReader, LcmWriter};

/// `naodrl.controller_episode_t`: the end of one episode as the controller FMU knows it.
///
/// Every member is something the controller measured; goals, end causes and task metrics
/// belong to the plant and the runner ([`EpisodeSummary`](crate::EpisodeSummary)).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerEpisode {
    /// Time stamp, us since the Unix epoch.
    pub utime: i64,
    /// The FMU's `run_id`.
    pub run: String,
    /// The FMU's `scheme` parameter.
    pub scheme: String,
    /// Episode index (0-based).
    pub episode: i64,
    /// Communication steps in the episode, the terminal one included.
    pub steps: i64,
    /// Undiscounted return: the sum over the steps of the agents' mean reward.
    pub ret: f64,
    /// Exploration probability during the episode.
    pub epsilon: f64,
    /// Transfer probability during the episode.
    pub beta: f64,
    /// SARSA(lambda) updates made so far, all episodes.
    pub updates: i64,
    /// Steps rejected so far for non-finite inputs.
    pub rejected: i64,
}

impl ControllerEpisode {
    /// The members of `controller_episode_t.lcm`, in order.
    pub const MEMBERS: &'static [Member] = &[
        Member::scalar("utime", "int64_t"),
        Member::scalar("run", "string"),
        Member::scalar("scheme", "string"),
        Member::scalar("episode", "int64_t"),
        Member::scalar("steps", "int64_t"),
        Member::scalar("ret", "double"),
        Member::scalar("epsilon", "double"),
        Member::scalar("beta", "double"),
        Member::scalar("updates", "int64_t"),
        Member::scalar("rejected", "int64_t"),
    ];
}

impl LcmMessage for ControllerEpisode {
    const TYPE_NAME: &'static str = "naodrl.controller_episode_t";
    const FINGERPRINT: u64 = fingerprint(Self::MEMBERS);

    fn encode_members(&self, w: &mut LcmWriter) -> Result<(), LcmError> {
        w.put_i64(self.utime);
        w.put_str("run", &self.run)?;
        w.put_str("scheme", &self.scheme)?;
        w.put_i64(self.episode);
        w.put_i64(self.steps);
        w.put_f64(self.ret);
        w.put_f64(self.epsilon);
        w.put_f64(self.beta);
        w.put_i64(self.updates);
        w.put_i64(self.rejected);
        Ok(())
    }

    fn decode_members(r: &mut LcmReader<'_>) -> Result<Self, LcmError> {
        Ok(Self {
            utime: r.get_i64()?,
            run: r.get_string()?,
            scheme: r.get_string()?,
            episode: r.get_i64()?,
            steps: r.get_i64()?,
            ret: r.get_f64()?,
            epsilon: r.get_f64()?,
            beta: r.get_f64()?,
            updates: r.get_i64()?,
            rejected: r.get_i64()?,
        })
    }
}
