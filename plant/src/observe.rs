//! The observations rho, gamma, phi, psi of the notes, and their perception noise.

use nalgebra::{Isometry2, Point2, Vector2};
use rand::Rng;
use rand_distr::StandardNormal;

use crate::field::{heading_deg, unit_deg, wrap_deg};
use crate::params::{PerceptionNoise, RealismParams, SoccerParams};

/// The geometric state of a soccer task (Fig. 3 of the paper).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Robot-ball distance in mm.
    pub rho: f64,
    /// Ball bearing in the robot frame in deg (positive: ball on the robot's left).
    pub gamma: f64,
    /// Robot-ball-target angle in deg: wrap(heading(target - ball) - heading(ball - robot));
    /// 0 when robot, ball and target are aligned, positive when the robot stands to the left
    /// of the ball->target line seen from behind the ball.
    pub phi: f64,
    /// Ball-target distance in mm.
    pub psi: f64,
}

impl Observation {
    /// The exact observation of `ball` from the robot at `pose`, for `target`.
    pub fn exact(pose: &Isometry2<f64>, ball: &Point2<f64>, target: &Point2<f64>) -> Self {
        let local = pose.inverse_transform_point(ball);
        let robot = Point2::from(pose.translation.vector);
        let to_ball = ball - robot;
        let to_target = target - ball;
        let phi = if to_ball.norm() > 0.0 && to_target.norm() > 0.0 {
            wrap_deg(heading_deg(&to_target) - heading_deg(&to_ball))
        } else {
            0.0
        };
        let gamma = if local.coords.norm() > 0.0 {
            heading_deg(&local.coords)
        } else {
            0.0
        };
        Self {
            rho: local.coords.norm(),
            gamma,
            phi,
            psi: to_target.norm(),
        }
    }

    /// What the robot perceives: with B-Human's perception on, the ball is seen with a
    /// Gaussian distance and bearing error; then the variables are multiplied by the
    /// perception noise factor of [`SoccerParams::perception`].
    pub fn perceived<R: Rng>(
        pose: &Isometry2<f64>,
        ball: &Point2<f64>,
        target: &Point2<f64>,
        p: &SoccerParams,
        r: &RealismParams,
        rng: &mut R,
    ) -> Self {
        let mut seen = *ball;
        if r.bhuman_perception {
            let local = pose.inverse_transform_point(ball);
            let d = local.coords.norm();
            let nd: f64 = rng.sample(StandardNormal);
            let nb: f64 = rng.sample(StandardNormal);
            let d_seen = (d + r.distance_sigma(d) * nd).max(0.0);
            let b_seen = heading_deg(&local.coords) + r.bearing_sigma * nb;
            seen = pose.transform_point(&Point2::from(unit_deg(b_seen) * d_seen));
        }
        let o = Self::exact(pose, &seen, target);
        let mut f = [0.0; 4];
        match p.perception {
            PerceptionNoise::PerComponent => {
                for x in &mut f {
                    *x = 1.0 + p.perception_noise * rng.gen_range(-1.0..=1.0);
                }
            }
            PerceptionNoise::Shared => {
                let u: f64 = rng.gen_range(-1.0..=1.0);
                f = [1.0 + u * p.perception_noise * p.noise; 4];
            }
        }
        Self {
            rho: o.rho * f[0],
            gamma: o.gamma * f[1],
            phi: o.phi * f[2],
            psi: o.psi * f[3],
        }
    }

    /// As the plant's observation vector `[rho, gamma, phi, psi]`.
    pub fn to_array(self) -> [f64; 4] {
        [self.rho, self.gamma, self.phi, self.psi]
    }
}

/// The robot pose at `distance` mm from `ball` such that the ball sits at bearing
/// `gamma` deg in the robot frame and the robot-ball-target angle is `phi` deg.
pub fn pose_for(
    ball: &Point2<f64>,
    target: &Point2<f64>,
    distance: f64,
    gamma: f64,
    phi: f64,
) -> Isometry2<f64> {
    let bearing = heading_deg(&(target - ball)) - phi; // direction robot -> ball
    let robot = ball - unit_deg(bearing) * distance;
    Isometry2::new(
        Vector2::new(robot.x, robot.y),
        (bearing - gamma).to_radians(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn phi_sign_on_both_sides_and_zero_when_aligned() {
        let ball = Point2::new(0.0, 0.0);
        let target = Point2::new(2000.0, 0.0);
        let facing = |x: f64, y: f64| {
            let d = Vector2::new(-x, -y);
            Isometry2::new(Vector2::new(x, y), d.y.atan2(d.x))
        };
        let aligned = Observation::exact(&facing(-1000.0, 0.0), &ball, &target);
        assert!(aligned.phi.abs() < 1e-12 && aligned.gamma.abs() < 1e-12);
        assert!((aligned.rho - 1000.0).abs() < 1e-9 && (aligned.psi - 2000.0).abs() < 1e-9);
        // Robot on the left of the ball->target line (y > 0): phi = +atan(100/1000).
        let left = Observation::exact(&facing(-1000.0, 100.0), &ball, &target);
        assert!((left.phi - 0.1f64.atan().to_degrees()).abs() < 1e-9);
        let right = Observation::exact(&facing(-1000.0, -100.0), &ball, &target);
        assert!((right.phi + 0.1f64.atan().to_degrees()).abs() < 1e-9);
        // Robot beyond the ball: phi near 180.
        assert!(
            Observation::exact(&facing(1000.0, 1.0), &ball, &target)
                .phi
                .abs()
                > 179.0
        );
    }

    #[test]
    fn gamma_is_the_bearing_in_the_robot_frame() {
        let pose = Isometry2::new(Vector2::new(100.0, 100.0), 90f64.to_radians());
        // Ball straight ahead (+y in the field) then on the robot's left (-x in the field).
        let o = Observation::exact(&pose, &Point2::new(100.0, 600.0), &Point2::new(0.0, 0.0));
        assert!(o.gamma.abs() < 1e-9 && (o.rho - 500.0).abs() < 1e-9);
        let o = Observation::exact(&pose, &Point2::new(-400.0, 100.0), &Point2::new(0.0, 0.0));
        assert!((o.gamma - 90.0).abs() < 1e-9);
    }

    #[test]
    fn pose_for_inverts_the_observation() {
        let (ball, target) = (Point2::new(3000.0, 0.0), Point2::new(4500.0, 0.0));
        for &(d, g, ph) in &[
            (1000.0, 10.0, -45.0),
            (950.0, -29.0, 89.0),
            (247.5, 0.0, 0.0),
        ] {
            let o = Observation::exact(&pose_for(&ball, &target, d, g, ph), &ball, &target);
            assert!(
                (o.rho - d).abs() < 1e-9 && (o.gamma - g).abs() < 1e-9 && (o.phi - ph).abs() < 1e-9
            );
        }
    }

    #[test]
    fn perception_noise_is_bounded_and_bhuman_noise_has_its_sigma() {
        let (p, mut r) = (SoccerParams::default(), RealismParams::default());
        let (ball, target) = (Point2::new(1000.0, 0.0), Point2::new(3000.0, 500.0));
        let pose = Isometry2::new(Vector2::new(0.0, 0.0), 0.2);
        let exact = Observation::exact(&pose, &ball, &target);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..1000 {
            let o = Observation::perceived(&pose, &ball, &target, &p, &r, &mut rng);
            assert!((o.rho / exact.rho - 1.0).abs() <= 0.0025 + 1e-12);
            assert!((o.phi / exact.phi - 1.0).abs() <= 0.0025 + 1e-12);
        }
        r.bhuman_perception = true;
        let n = 20_000;
        let (mut s1, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let e = Observation::perceived(&pose, &ball, &target, &p, &r, &mut rng).rho - exact.rho;
            s1 += e;
            s2 += e * e;
        }
        let sd = (s2 / n as f64 - (s1 / n as f64).powi(2)).sqrt();
        // Sigma at 1 m is 50 mm (plus 0.25 % uniform, 1.4 mm rms).
        assert!((sd - 50.0).abs() < 2.0, "{sd}");
    }
}
