use crate::lcm::fingerprint::{fingerprint, Member};
use crate::lcm::{LcmError, LcmMessage, LcmReader, LcmWriter};

/// `naodrl.walk_command_t`: a walk velocity command with a time to live.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WalkCommand {
    /// Time stamp, us since the Unix epoch.
    pub utime: i64,
    /// Sequence number, +1 per message from one sender.
    pub seq: i64,
    /// Forward speed, mm/s.
    pub vx: f64,
    /// Sideways speed, mm/s.
    pub vy: f64,
    /// Turn rate, deg/s.
    pub vtheta: f64,
    /// Time to live, ms: the command is void after `utime + ttl_ms`.
    pub ttl_ms: i32,
}

impl WalkCommand {
    /// The members of `walk_command_t.lcm`, in order.
    pub const MEMBERS: &'static [Member] = &[
        Member::scalar("utime", "int64_t"),
        Member::scalar("seq", "int64_t"),
        Member::scalar("vx", "double"),
        Member::scalar("vy", "double"),
        Member::scalar("vtheta", "double"),
        Member::scalar("ttl_ms", "int32_t"),
    ];

    /// The velocity `[vx, vy, vtheta]` (mm/s, mm/s, deg/s).
    pub fn velocity(&self) -> [f64; 3] {
        [self.vx, self.vy, self.vtheta]
    }

    /// When the command expires, us since the Unix epoch (saturating).
    pub fn expires_at_us(&self) -> i64 {
        self.utime
            .saturating_add(i64::from(self.ttl_ms).saturating_mul(1000))
    }
}

impl LcmMessage for WalkCommand {
    const TYPE_NAME: &'static str = "naodrl.walk_command_t";
    const FINGERPRINT: u64 = fingerprint(Self::MEMBERS);

    fn encode_members(&self, w: &mut LcmWriter) -> Result<(), LcmError> {
        w.put_i64(self.utime);
        w.put_i64(self.seq);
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
            vx: r.get_f64()?,
            vy: r.get_f64()?,
            vtheta: r.get_f64()?,
            ttl_ms: r.get_i32()?,
        })
    }
}
