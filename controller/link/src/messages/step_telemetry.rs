use crate::lcm::fingerprint::{fingerprint, Dim, Member};
use crate::lcm::{LcmError, LcmMessage, LcmReader, LcmWriter};

/// `naodrl.step_telemetry_t`: one learning step. The `n_*` length members of the `.lcm`
/// definition are the lengths of the vectors here.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepTelemetry {
    /// Time stamp, us since the Unix epoch.
    pub utime: i64,
    /// Episode index (0-based).
    pub episode: i64,
    /// Step index within the episode (0-based).
    pub step: i64,
    /// The learning scheme's name.
    pub scheme: String,
    /// The observation (task units, e.g. mm and deg).
    pub state: Vec<f64>,
    /// The action taken (e.g. mm/s, mm/s, deg/s).
    pub action: Vec<f64>,
    /// The rewards, one per agent.
    pub reward: Vec<f64>,
    /// Exploration probability at this step.
    pub epsilon: f64,
    /// Transfer probability at this step.
    pub beta: f64,
}

impl StepTelemetry {
    /// The members of `step_telemetry_t.lcm`, in order.
    pub const MEMBERS: &'static [Member] = &[
        Member::scalar("utime", "int64_t"),
        Member::scalar("episode", "int64_t"),
        Member::scalar("step", "int64_t"),
        Member::scalar("scheme", "string"),
        Member::scalar("n_state", "int32_t"),
        Member::array("state", "double", &[Dim::Var("n_state")]),
        Member::scalar("n_action", "int32_t"),
        Member::array("action", "double", &[Dim::Var("n_action")]),
        Member::scalar("n_reward", "int32_t"),
        Member::array("reward", "double", &[Dim::Var("n_reward")]),
        Member::scalar("epsilon", "double"),
        Member::scalar("beta", "double"),
    ];
}

impl LcmMessage for StepTelemetry {
    const TYPE_NAME: &'static str = "naodrl.step_telemetry_t";
    const FINGERPRINT: u64 = fingerprint(Self::MEMBERS);

    fn encode_members(&self, w: &mut LcmWriter) -> Result<(), LcmError> {
        w.put_i64(self.utime);
        w.put_i64(self.episode);
        w.put_i64(self.step);
        w.put_str("scheme", &self.scheme)?;
        w.put_len("state", self.state.len())?;
        w.put_f64s(&self.state);
        w.put_len("action", self.action.len())?;
        w.put_f64s(&self.action);
        w.put_len("reward", self.reward.len())?;
        w.put_f64s(&self.reward);
        w.put_f64(self.epsilon);
        w.put_f64(self.beta);
        Ok(())
    }

    fn decode_members(r: &mut LcmReader<'_>) -> Result<Self, LcmError> {
        let utime = r.get_i64()?;
        let episode = r.get_i64()?;
        let step = r.get_i64()?;
        let scheme = r.get_string()?;
        let n = r.get_len(8)?;
        let state = r.get_f64s(n)?;
        let n = r.get_len(8)?;
        let action = r.get_f64s(n)?;
        let n = r.get_len(8)?;
        let reward = r.get_f64s(n)?;
        Ok(Self {
            utime,
            episode,
            step,
            scheme,
            state,
            action,
            reward,
            epsilon: r.get_f64()?,
            beta: r.get_f64()?,
        })
    }
}
