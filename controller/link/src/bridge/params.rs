/// The walk's velocity limits; commands are clamped into them. A bridge takes them from its
/// policy (the range of each agent's action set), so they are written nowhere else.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkLimits {
    /// Forward speed range, mm/s.
    pub vx: [f64; 2],
    /// Sideways speed range, mm/s.
    pub vy: [f64; 2],
    /// Turn rate range, deg/s.
    pub vtheta: [f64; 2],
}

impl WalkLimits {
    /// The limits `[min[i], max[i]]` of `[vx, vy, vtheta]`.
    pub fn new(min: [f64; 3], max: [f64; 3]) -> Self {
        Self {
            vx: [min[0], max[0]],
            vy: [min[1], max[1]],
            vtheta: [min[2], max[2]],
        }
    }

    /// No limits: every finite command passes (a policy that is not a walk's, as the
    /// round-trip bench's echo).
    pub const NONE: Self = Self {
        vx: [f64::MIN, f64::MAX],
        vy: [f64::MIN, f64::MAX],
        vtheta: [f64::MIN, f64::MAX],
    };

    /// Clamps a finite `[vx, vy, vtheta]` into the limits; returns it and whether any
    /// component moved.
    pub fn clamp(&self, v: [f64; 3]) -> ([f64; 3], bool) {
        let lims = [self.vx, self.vy, self.vtheta];
        let mut out = v;
        let mut moved = false;
        for (x, [lo, hi]) in out.iter_mut().zip(lims) {
            let c = x.max(lo).min(hi);
            moved |= c != *x;
            *x = c;
        }
        (out, moved)
    }
}

/// What the bridge commands while the robot does not see the ball: the observation is
/// stale then, so the policy is not asked and does not learn from those steps.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum BallLost {
    /// Stand still (zero command), the default.
    #[default]
    Stop,
    /// Turn in place to search, at this rate (deg/s; clamped into the walk's limits).
    Turn {
        /// Turn rate, deg/s (positive: counter-clockwise).
        vtheta: f64,
    },
}

/// Bridge parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BridgeParams {
    /// Control period, s (soccer: 0.2).
    pub period_s: f64,
    /// Watchdog: with no fresh state for this long the bridge commands zero, s (default
    /// 4 periods = 0.8 s; twist_mux and diff_drive_controller use 0.5 s).
    pub watchdog_s: f64,
    /// A state the robot reports older than this (its `age_us`, measured on the robot's own
    /// clock) is late and dropped, s (default 0.8). No wall clocks are compared.
    pub max_state_age_s: f64,
    /// Time to live written into each command, ms (default 600: three periods), counted by
    /// the robot from the command's receipt.
    pub command_ttl_ms: i32,
    /// Largest plausible distance (rho, psi, odometry x and y), mm (default 20 000).
    pub max_distance_mm: f64,
    /// The walk's limits.
    pub limits: WalkLimits,
    /// The safe command while the ball is not seen.
    pub ball_lost: BallLost,
}

impl BridgeParams {
    /// The default parameters for a walk of these limits.
    pub fn with_limits(limits: WalkLimits) -> Self {
        Self {
            period_s: 0.2,
            watchdog_s: 0.8,
            max_state_age_s: 0.8,
            command_ttl_ms: 600,
            max_distance_mm: 20_000.0,
            limits,
            ball_lost: BallLost::Stop,
        }
    }
}

/// The kicking walk's limits, the plant's range: what the tests of this crate clamp to.
#[cfg(test)]
pub(crate) fn kicking() -> WalkLimits {
    let r = nao_plant::WalkRange::KICKING;
    WalkLimits::new(r.min, r.max)
}
