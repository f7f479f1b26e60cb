use crate::lcm::fingerprint::{fingerprint, Dim, Member};
use crate::lcm::{LcmError, LcmMessage, LcmReader, LcmWriter};

/// `naodrl.robot_state_t`: what the robot perceives, once per control period.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotState {
    /// The sender's wall clock, us since the Unix epoch: a label for logs, never compared
    /// with the receiver's clock.
    pub utime: i64,
    /// Sequence number, +1 per message within one session.
    pub seq: i64,
    /// The sender's session (boot) id: random and non-zero, new at each start, so that a
    /// restarted sender is told from a reordered one.
    pub session: i64,
    /// How old the perception is when sent, us, measured on the sender's clock.
    pub age_us: i32,
    /// The robot's name (the `<robot>` of the key expressions).
    pub robot_id: String,
    /// Robot-ball distance, mm.
    pub rho: f64,
    /// Ball bearing in the robot frame, deg.
    pub gamma: f64,
    /// Robot-ball-target alignment angle, deg.
    pub phi: f64,
    /// Ball-target distance, mm.
    pub psi: f64,
    /// Whether the ball is currently seen; when not, the observation is stale and the bridge
    /// sends its safe command instead of asking the policy.
    pub ball_seen: bool,
    /// Odometry: x mm, y mm, theta deg.
    pub odometry: [f64; 3],
    /// Executed body velocity: vx mm/s, vy mm/s, vtheta deg/s (zero once the robot stopped).
    pub velocity: [f64; 3],
    /// Episode index on the robot side (0 first), so that a bridge that lost the terminal
    /// state still sees the episode boundary.
    pub episode: i64,
    /// Terminal state: the next period starts episode `episode + 1` (contract's protocol).
    pub done: bool,
    /// The task's reward per agent for the last period, so that a bridge can learn online.
    pub reward: [f64; 3],
}

impl RobotState {
    /// The members of `robot_state_t.lcm`, in order.
    pub const MEMBERS: &'static [Member] = &[
        Member::scalar("utime", "int64_t"),
        Member::scalar("seq", "int64_t"),
        Member::scalar("session", "int64_t"),
        Member::scalar("age_us", "int32_t"),
        Member::scalar("robot_id", "string"),
        Member::scalar("rho", "double"),
        Member::scalar("gamma", "double"),
        Member::scalar("phi", "double"),
        Member::scalar("psi", "double"),
        Member::scalar("ball_seen", "boolean"),
        Member::array("odometry", "double", &[Dim::Const("3")]),
        Member::array("velocity", "double", &[Dim::Const("3")]),
        Member::scalar("episode", "int64_t"),
        Member::scalar("done", "boolean"),
        Member::array("reward", "double", &[Dim::Const("3")]),
    ];

    /// The observation `[rho, gamma, phi, psi]` (mm, deg, deg, mm).
    pub fn observation(&self) -> [f64; 4] {
        [self.rho, self.gamma, self.phi, self.psi]
    }
}

impl LcmMessage for RobotState {
    const TYPE_NAME: &'static str = "naodrl.robot_state_t";
    const FINGERPRINT: u64 = fingerprint(Self::MEMBERS);

    fn encode_members(&self, w: &mut LcmWriter) -> Result<(), LcmError> {
        w.put_i64(self.utime);
        w.put_i64(self.seq);
        w.put_i64(self.session);
        w.put_i32(self.age_us);
        w.put_str("robot_id", &self.robot_id)?;
        w.put_f64(self.rho);
        w.put_f64(self.gamma);
        w.put_f64(self.phi);
        w.put_f64(self.psi);
        w.put_bool(self.ball_seen);
        w.put_f64s(&self.odometry);
        w.put_f64s(&self.velocity);
        w.put_i64(self.episode);
        w.put_bool(self.done);
        w.put_f64s(&self.reward);
        Ok(())
    }

    fn decode_members(r: &mut LcmReader<'_>) -> Result<Self, LcmError> {
        Ok(Self {
            utime: r.get_i64()?,
            seq: r.get_i64()?,
            session: r.get_i64()?,
            age_us: r.get_i32()?,
            robot_id: r.get_string()?,
            rho: r.get_f64()?,
            gamma: r.get_f64()?,
            phi: r.get_f64()?,
            psi: r.get_f64()?,
            ball_seen: r.get_bool()?,
            odometry: r.get_f64_array()?,
            velocity: r.get_f64_array()?,
            episode: r.get_i64()?,
            done: r.get_bool()?,
            reward: r.get_f64_array()?,
        })
    }
}
