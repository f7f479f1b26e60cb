//! The walk: command clipping and rate limiting, speed noise and pose integration.

use nalgebra::{Isometry2, Vector2};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::params::{RealismParams, SoccerParams, WalkParams};

/// The robot's walk state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Walk {
    /// Pose in the field frame (translation in mm, rotation the heading).
    pub pose: Isometry2<f64>,
    /// The clipped and rate-limited command `[vx mm/s, vy mm/s, vtheta deg/s]`.
    pub command: [f64; 3],
    /// The executed body velocity (after noise and odometry error), same units.
    pub velocity: [f64; 3],
    /// The action waiting one period when [`RealismParams::latency`] is on.
    pub delayed: [f64; 3],
    /// Time in s until the next walk-step boundary ([`RealismParams::hold_walk_step`]).
    pub step_clock: f64,
}

impl Walk {
    /// A robot standing still at `pose`.
    pub fn standing(pose: Isometry2<f64>) -> Self {
        Self {
            pose,
            command: [0.0; 3],
            velocity: [0.0; 3],
            delayed: [0.0; 3],
            step_clock: 0.0,
        }
    }

    /// Heading in degrees, in (-180, 180].
    pub fn heading_deg(&self) -> f64 {
        crate::field::wrap_deg(self.pose.rotation.angle().to_degrees())
    }

    /// The executed velocity in the field frame, mm/s.
    pub fn world_velocity(&self) -> Vector2<f64> {
        self.pose.rotation * Vector2::new(self.velocity[0], self.velocity[1])
    }

    /// Takes the action of this period (the previous one under latency), clips it to the
    /// task's limits and moves the command towards it by at most the rate limit.
    pub fn set_command(&mut self, action: [f64; 3], p: &SoccerParams, r: &RealismParams) {
        let target = if r.latency {
            std::mem::replace(&mut self.delayed, action)
        } else {
            action
        };
        for (i, &a) in target.iter().enumerate() {
            let a = a.clamp(p.action_min[i], p.action_max[i]);
            let c = self.command[i];
            self.command[i] = c + (a - c).clamp(-p.rate_limit[i], p.rate_limit[i]);
        }
    }

    /// The command scaled by one speed-noise draw, `clip(1 + sigma N, 1 +- bound_scale
    /// bound_i)` per axis, and by the odometry scale.
    pub fn noisy_command<R: Rng>(
        &self,
        w: &WalkParams,
        r: &RealismParams,
        bound_scale: f64,
        rng: &mut R,
    ) -> [f64; 3] {
        let n: f64 = rng.sample(StandardNormal);
        std::array::from_fn(|i| {
            let b = bound_scale * w.speed_noise_bound[i];
            self.command[i]
                * (1.0 + w.speed_noise_sigma * n).clamp(1.0 - b, 1.0 + b)
                * r.odometry_scale[i]
        })
    }

    /// Executes `v` for `dt` s: immediately, or at the next walk-step boundary when
    /// [`RealismParams::hold_walk_step`] is on; then integrates the pose (Euler in the body
    /// frame: translation with the old heading, then the turn).
    pub fn substep(&mut self, v: [f64; 3], dt: f64, r: &RealismParams) {
        if r.hold_walk_step {
            if self.step_clock <= 1e-9 {
                self.velocity = v;
                self.step_clock += r.walk_step;
            }
            self.step_clock -= dt;
        } else {
            self.velocity = v;
        }
        let [vx, vy, vth] = self.velocity;
        self.pose *= Isometry2::new(Vector2::new(vx * dt, vy * dt), (vth * dt).to_radians());
    }

    /// Stops the robot (command and velocity zero), as the authors do once the ball is kicked.
    pub fn stop(&mut self) {
        self.command = [0.0; 3];
        self.velocity = [0.0; 3];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn quiet() -> WalkParams {
        WalkParams {
            speed_noise_sigma: 0.0,
            ..WalkParams::default()
        }
    }

    #[test]
    fn straight_walk_covers_v_t() {
        // Exact, then with a 0.9 odometry scale (the executed distance shrinks by 10 %).
        for scale in [1.0, 0.9] {
            let p = SoccerParams::default();
            let r = RealismParams {
                odometry_scale: [scale; 3],
                ..RealismParams::default()
            };
            let w = quiet();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
            let start = Isometry2::new(Vector2::new(-1000.0, 200.0), 30f64.to_radians());
            let mut walk = Walk::standing(start);
            let steps = 50;
            for _ in 0..steps {
                walk.set_command([100.0, 0.0, 0.0], &p, &r);
                let v = walk.noisy_command(&w, &r, 1.0, &mut rng);
                for _ in 0..w.substeps {
                    walk.substep(v, w.period / f64::from(w.substeps), &r);
                }
            }
            // Ramp 40, 80, then 100 mm/s: 0.2 (60 + 20) mm lost against 100 mm/s throughout.
            let dist = scale * (100.0 * 0.2 * steps as f64 - 0.2 * (60.0 + 20.0));
            let moved = walk.pose.translation.vector - start.translation.vector;
            assert!((moved.norm() - dist).abs() < 1e-9, "{}", moved.norm());
            assert!((crate::field::heading_deg(&moved) - 30.0).abs() < 1e-9);
            assert!((walk.heading_deg() - 30.0).abs() < 1e-9);
        }
    }

    #[test]
    fn turning_walk_follows_the_euler_arc() {
        let (r, w) = (RealismParams::default(), quiet());
        let mut walk = Walk::standing(Isometry2::identity());
        let dt = w.period / f64::from(w.substeps);
        let n = 1000;
        for _ in 0..n {
            walk.substep([100.0, 0.0, 18.0], dt, &r);
        }
        // Exact circle radius v / omega. The Euler polygon (chords along the old heading) has
        // its centre and phase shifted by v dt / 2 each: the error stays below v dt.
        let radius = 100.0 / 18f64.to_radians();
        let th = (18.0 * dt * n as f64).to_radians();
        let exact = Vector2::new(radius * th.sin(), radius * (1.0 - th.cos()));
        let err = (walk.pose.translation.vector - exact).norm();
        assert!(err <= 100.0 * dt * 1.001 && err > 0.0, "{err} {radius}");
        assert!(crate::field::wrap_deg(walk.heading_deg() - 18.0 * dt * n as f64).abs() < 1e-9);
    }

    #[test]
    fn clip_and_rate_limit_hold() {
        let (p, r) = (SoccerParams::default(), RealismParams::default());
        let mut walk = Walk::standing(Isometry2::identity());
        let mut prev = walk.command;
        for k in 0..40 {
            let a = if k % 10 < 5 {
                [500.0, -500.0, 500.0]
            } else {
                [-500.0, 500.0, -500.0]
            };
            walk.set_command(a, &p, &r);
            for (i, prev) in prev.iter().enumerate() {
                assert!((walk.command[i] - prev).abs() <= p.rate_limit[i] + 1e-12);
                assert!(walk.command[i] >= p.action_min[i] && walk.command[i] <= p.action_max[i]);
            }
            prev = walk.command;
        }
        walk.set_command([500.0, 0.0, 0.0], &p, &r);
        walk.set_command([500.0, 0.0, 0.0], &p, &r);
        walk.set_command([500.0, 0.0, 0.0], &p, &r);
        assert_eq!(walk.command[0], 120.0);
    }

    #[test]
    fn latency_and_walk_step_hold() {
        let p = SoccerParams::default();
        let r = RealismParams {
            latency: true,
            hold_walk_step: true,
            ..RealismParams::default()
        };
        let mut walk = Walk::standing(Isometry2::identity());
        walk.set_command([30.0, 0.0, 0.0], &p, &r);
        assert_eq!(walk.command, [0.0; 3]);
        walk.set_command([0.0, 0.0, 0.0], &p, &r);
        assert_eq!(walk.command[0], 30.0);
        // Held velocity: changes only every 0.25 s (5 substeps of 0.05 s).
        let mut changes = Vec::new();
        for k in 0..20 {
            let before = walk.velocity[0];
            walk.substep([k as f64 + 1.0, 0.0, 0.0], 0.05, &r);
            if walk.velocity[0] != before {
                changes.push(k);
            }
        }
        assert_eq!(changes, vec![0, 5, 10, 15]);
    }

    /// 10,000 noisy executions of the command [100, 50, 20] at clip scale `bound_scale`: the
    /// executed vx and vtheta ranges.
    fn executed_ranges(bound_scale: f64) -> ([f64; 2], [f64; 2]) {
        let (w, r) = (WalkParams::default(), RealismParams::default());
        let mut walk = Walk::standing(Isometry2::identity());
        walk.command = [100.0, 50.0, 20.0];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (mut vx, mut vth) = ([f64::MAX, f64::MIN], [f64::MAX, f64::MIN]);
        for _ in 0..10_000 {
            let v = walk.noisy_command(&w, &r, bound_scale, &mut rng);
            vx = [vx[0].min(v[0]), vx[1].max(v[0])];
            vth = [vth[0].min(v[2]), vth[1].max(v[2])];
        }
        (vx, vth)
    }

    #[test]
    fn speed_noise_stays_inside_its_bounds() {
        let ([lo, hi], [tlo, thi]) = executed_ranges(1.0);
        assert!(lo >= 85.0 - 1e-9 && hi <= 115.0 + 1e-9, "{lo} {hi}");
        assert!(tlo >= 19.4 - 1e-9 && thi <= 20.6 + 1e-9, "{tlo} {thi}");
        assert!(lo < 85.0 + 1e-9 && hi > 115.0 - 1e-9, "the clip is reached");
    }

    #[test]
    fn noise_clip_scaled_by_noise_is_a_thousandth_of_the_absolute_one() {
        // NOISE = 0.01: the vx factor stays within 1 +- 0.0015, the vtheta one 1 +- 0.0003.
        let ([lo, hi], [tlo, thi]) = executed_ranges(0.01);
        assert!((lo / 100.0 - 1.0).abs() <= 0.0015 + 1e-12, "{lo}");
        assert!((hi / 100.0 - 1.0).abs() <= 0.0015 + 1e-12, "{hi}");
        assert!((tlo / 20.0 - 1.0).abs() <= 0.0003 + 1e-12, "{tlo}");
        assert!((thi / 20.0 - 1.0).abs() <= 0.0003 + 1e-12, "{thi}");
        // 0.3 N almost always leaves +-0.15 %: the clip is what bounds the factor.
        assert!(lo < 99.85 + 1e-9 && hi > 100.15 - 1e-9, "{lo} {hi}");
    }
}
