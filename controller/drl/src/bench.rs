//! A synthetic kicking workload for benchmarks (`cargo bench`, `naodrl bench`).
//!
//! [`Workload`] drives a [`Controller`] with a toy approach-the-ball trajectory: the ball's
//! polar position in the robot frame moves with the commanded velocity, phi drifts with the
//! lateral speed, the reward is Eq. 2's shaping term, and an episode ends when the robot
//! reaches the ball or loses it (|gamma| > 120 deg), both terminal, or is truncated after 300
//! steps. Its own ChaCha8 stream
//! (from the seed) draws the starts and the noise, so a run is reproducible.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::{ConfigError, Scheme};
use crate::controller::{Controller, EpisodeEnd};
use crate::presets::{kicking, Simulator, SourceQuality};

/// A kicking controller fed with synthetic observations.
#[derive(Debug)]
pub struct Workload {
    controller: Controller,
    rng: ChaCha8Rng,
    obs: [f64; 4],
    reward: f64,
    end: EpisodeEnd,
    t: u32,
}

impl Workload {
    /// The kicking preset (SrcHQ, 2D) for `scheme`, with its own seeded trajectory.
    pub fn kicking(scheme: Scheme, seed: u64) -> Result<Workload, ConfigError> {
        let controller =
            Controller::new(kicking(scheme, SourceQuality::High, Simulator::TwoD), seed)?;
        let mut w = Workload {
            controller,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5eed),
            obs: [0.0; 4],
            reward: 0.0,
            end: EpisodeEnd::None,
            t: 0,
        };
        w.reset();
        Ok(w)
    }

    fn reset(&mut self) {
        self.obs = [
            self.rng.gen_range(950.0..1050.0),
            self.rng.gen_range(-30.0..30.0),
            self.rng.gen_range(-90.0..90.0),
            1500.0,
        ];
        self.reward = 0.0;
        self.end = EpisodeEnd::None;
        self.t = 0;
    }

    /// One controller step (state in, action out, learning update) and one toy plant step.
    /// Returns the commanded vx, so that the work cannot be optimised away.
    pub fn step(&mut self) -> f64 {
        let r = [self.reward; 3];
        let a = self.controller.step(&self.obs, &r, self.end);
        let (vx, vy, vth) = (a[0], a[1], a[2]);
        if self.end.is_end() {
            self.reset();
            return vx;
        }
        let dt = 0.2;
        let (rho, g) = (self.obs[0], self.obs[1].to_radians());
        let bx = rho * g.cos() - vx * dt;
        let by = rho * g.sin() - vy * dt;
        let gamma = (by.atan2(bx).to_degrees() - vth * dt + self.rng.gen_range(-1.0..1.0))
            .clamp(-180.0, 180.0);
        let rho = bx.hypot(by);
        let phi =
            (self.obs[2] - 0.3 * vy * dt + self.rng.gen_range(-1.0..1.0)).clamp(-180.0, 180.0);
        self.obs = [rho, gamma, phi, self.obs[3]];
        self.t += 1;
        self.reward = -(rho / 2000.0 + phi.abs() / 90.0 + gamma.abs() / 90.0);
        if rho < 50.0 {
            self.reward = 100.0 * (-phi.abs() / 30.0).exp();
            self.end = EpisodeEnd::Terminal;
        } else if gamma.abs() > 120.0 {
            self.end = EpisodeEnd::Terminal;
        } else if self.t >= 300 {
            self.end = EpisodeEnd::Truncated;
        }
        vx
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }
}

/// A closure doing one [`Workload::step`] per call (for `naodrl bench`).
pub fn kicking_step_workload(
    scheme: Scheme,
    seed: u64,
) -> Result<impl FnMut() -> f64, ConfigError> {
    let mut w = Workload::kicking(scheme, seed)?;
    Ok(move || w.step())
}
