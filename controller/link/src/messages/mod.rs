//! The naodrl message types, one per `.lcm` file in `controller/link/lcm/`.
//!
//! `build.rs` generates each struct, its documentation (the `.lcm` file's comments) and its
//! codec from the `.lcm` file, so the type cannot drift from its definition; what is written
//! here by hand are the few methods the rest of the workspace adds.

include!(concat!(env!("OUT_DIR"), "/messages.rs"));

#[cfg(test)]
mod fuzz_tests;
#[cfg(test)]
mod schema_tests;

impl RobotState {
    /// The observation `[rho, gamma, phi, psi]` (mm, deg, deg, mm).
    pub fn observation(&self) -> [f64; 4] {
        [self.rho, self.gamma, self.phi, self.psi]
    }
}

impl WalkCommand {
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
