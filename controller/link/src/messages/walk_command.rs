use crate::lcm::fingerprint::{fingerprint, Member};
use crate::lcm::{LcmError, LcmMessage, LcmReader, LcmWriter};

/// `naodrl.walk_command_t`: a walk velocity command with a time to live, counted on the
/// receiver's clock from the moment of receipt (see [`WalkCommand::live_for_us`]).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WalkCommand {
    /// The sender's wall clock, us since the Unix epoch: a label for logs, never compared
    /// with the receiver's clock.
    pub utime: i64,
    /// Sequence number, +1 per message within one session.
    pub seq: i64,
    /// The sender's session (boot) id: random and non-zero, new at each start.
    pub session: i64,
    /// How old the command's data is when sent, us, measured on the sender's clock.
    pub age_us: i32,
    /// Forward speed, mm/s.
    pub vx: f64,
    /// Sideways speed, mm/s.
    pub vy: f64,
    /// Turn rate, deg/s.
    pub vtheta: f64,
    /// Time to live, ms: the command is void `ttl_ms - age_us` after its receipt.
    pub ttl_ms: i32,
}

impl WalkCommand {
    /// The members of `walk_command_t.lcm`, in order.
    pub const MEMBERS: &'static [Member] = &[
        Member::scalar("utime", "int64_t"),
        Member::scalar("seq", "int64_t"),
        Member::scalar("session", "int64_t"),
        Member::scalar("age_us", "int32_t"),
        Member::scalar("vx", "double"),
        Member::scalar("vy", "double"),
        Member::scalar("vtheta", "double"),
        Member::scalar("ttl_ms", "int32_t"),
    ];

    /// The velocity `[vx, vy, vtheta]` (mm/s, mm/s, deg/s).
    pub fn velocity(&self) -> [f64; 3] {
        [self.vx, self.vy, self.vtheta]
    }

    /// How long the command stays live after its receipt, us: `ttl_ms` less the age it
    /// already had when sent (never negative). The receiver adds it to its own monotonic
    /// time of receipt; no two machines' clocks are compared.
    pub fn live_for_us(&self) -> i64 {
        (i64::from(self.ttl_ms) * 1000 - i64::from(self.age_us.max(0))).max(0)
    }
}

impl LcmMessage for WalkCommand {
    const TYPE_NAME: &'static str = "naodrl.walk_command_t";
    const FINGERPRINT: u64 = fingerprint(Self::MEMBERS);

    fn encode_members(&self, w: &mut LcmWriter) -> Result<(), LcmError> {
        w.put_i64(self.utime);
        w.put_i64(self.seq);
        w.put_i64(self.session);
        w.put_i32(self.age_us);
        w.put_f64(self.vx);
        w.put_f64(self.vy);
        w.put_f64(self.vtheta);
        w.put_i32(self.ttl_ms);
        Ok(())
    }

    fn decode_members(r: &mut LcmReader<'_>) -> Result<Self, LcmError> {
        Ok(Self {
            utime: r.get_i64()?,
            seq: r.get_i64()?,
            session: r.get_i64()?,
            age_us: r.get_i32()?,
            vx: r.get_f64()?,
            vy: r.get_f64()?,
            vtheta: r.get_f64()?,
            ttl_ms: r.get_i32()?,
        })
    }
}
