use crate::lcm::fingerprint::{fingerprint, Member};
use crate::lcm::{LcmError, LcmMessage, LcmReader, LcmWriter};

/// `naodrl.episode_summary_t`: the end of one episode.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeSummary {
    /// Time stamp, us since the Unix epoch.
    pub utime: i64,
    /// The run id (the `<run>` of the key expressions).
    pub run: String,
    /// The learning scheme's name.
    pub scheme: String,
    /// Which repetition of the scheme this run is (0-based).
    pub run_index: i32,
    /// Episode index (0-based).
    pub episode: i64,
    /// Steps in the episode.
    pub steps: i32,
    /// Undiscounted return of the episode.
    pub ret: f64,
    /// Why the episode ended (e.g. `goal`, `timeout`, `out_of_field`).
    pub end_cause: String,
    /// Whether a goal was scored.
    pub goal: bool,
    /// Dribbling %S_Fmax, percent.
    pub speed_pct: f64,
    /// Dribbling %T_FS, percent.
    pub fault_pct: f64,
    /// Dribbling fitness F, percent.
    pub fitness: f64,
    /// Exploration probability during the episode.
    pub epsilon: f64,
    /// Transfer probability during the episode.
    pub beta: f64,
}

impl EpisodeSummary {
    /// The members of `episode_summary_t.lcm`, in order.
    pub const MEMBERS: &'static [Member] = &[
        Member::scalar("utime", "int64_t"),
        Member::scalar("run", "string"),
        Member::scalar("scheme", "string"),
        Member::scalar("run_index", "int32_t"),
        Member::scalar("episode", "int64_t"),
        Member::scalar("steps", "int32_t"),
        Member::scalar("ret", "double"),
        Member::scalar("end_cause", "string"),
        Member::scalar("goal", "boolean"),
        Member::scalar("speed_pct", "double"),
        Member::scalar("fault_pct", "double"),
        Member::scalar("fitness", "double"),
        Member::scalar("epsilon", "double"),
        Member::scalar("beta", "double"),
    ];
}

impl LcmMessage for EpisodeSummary {
    const TYPE_NAME: &'static str = "naodrl.episode_summary_t";
    const FINGERPRINT: u64 = fingerprint(Self::MEMBERS);

    fn encode_members(&self, w: &mut LcmWriter) -> Result<(), LcmError> {
        w.put_i64(self.utime);
        w.put_str("run", &self.run)?;
        w.put_str("scheme", &self.scheme)?;
        w.put_i32(self.run_index);
        w.put_i64(self.episode);
        w.put_i32(self.steps);
        w.put_f64(self.ret);
        w.put_str("end_cause", &self.end_cause)?;
        w.put_bool(self.goal);
        w.put_f64(self.speed_pct);
        w.put_f64(self.fault_pct);
        w.put_f64(self.fitness);
        w.put_f64(self.epsilon);
        w.put_f64(self.beta);
        Ok(())
    }

    fn decode_members(r: &mut LcmReader<'_>) -> Result<Self, LcmError> {
        Ok(Self {
            utime: r.get_i64()?,
            run: r.get_string()?,
            scheme: r.get_string()?,
            run_index: r.get_i32()?,
            episode: r.get_i64()?,
            steps: r.get_i32()?,
            ret: r.get_f64()?,
            end_cause: r.get_string()?,
            goal: r.get_bool()?,
            speed_pct: r.get_f64()?,
            fault_pct: r.get_f64()?,
            fitness: r.get_f64()?,
            epsilon: r.get_f64()?,
            beta: r.get_f64()?,
        })
    }
}
