//! The ball: rolling with constant deceleration, and the point-contact push law of the notes.

use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};

use crate::field::{heading_deg, unit_deg};
use crate::params::SoccerParams;

/// Ball state in the field frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ball {
    /// Centre in mm.
    pub pos: Point2<f64>,
    /// Velocity in mm/s.
    pub vel: Vector2<f64>,
}

impl Ball {
    /// A ball at rest at `pos`.
    pub fn at_rest(pos: Point2<f64>) -> Self {
        Self {
            pos,
            vel: Vector2::zeros(),
        }
    }

    /// Speed in mm/s.
    pub fn speed(&self) -> f64 {
        self.vel.norm()
    }

    /// Distance in mm the ball rolls before stopping at deceleration `decel` (mm/s^2): v^2 / 2a.
    pub fn stopping_distance(&self, decel: f64) -> f64 {
        let v = self.speed();
        v * v / (2.0 * decel)
    }

    /// Rolls the ball for `dt` s at constant deceleration `decel`, in closed form (exact for
    /// any `dt`: the ball stops after v / a s and v^2 / 2a mm).
    pub fn advance(&mut self, dt: f64, decel: f64) {
        let v = self.speed();
        if v <= 0.0 {
            return;
        }
        let dir = self.vel / v;
        if v <= decel * dt {
            self.pos += dir * (v * v / (2.0 * decel));
            self.vel = Vector2::zeros();
        } else {
            self.pos += dir * (v * dt - 0.5 * decel * dt * dt);
            self.vel = dir * (v - decel * dt);
        }
    }
}

/// A push: the ball's new heading (deg, field frame) and speed (mm/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Push {
    /// Heading in deg.
    pub heading: f64,
    /// Speed in mm/s.
    pub speed: f64,
}

impl Push {
    /// The ball velocity in mm/s.
    pub fn velocity(&self) -> Vector2<f64> {
        unit_deg(self.heading) * self.speed
    }
}

/// The push of a robot taken as a point at `robot`, moving with the world velocity
/// `robot_vel` (mm/s), on the ball at `ball`. `n0`, `n1` are the clipped noise draws of the
/// notes: heading = bearing robot->ball + `push_heading_noise` n0, and
/// speed = max(0, (g |v| + s n1) cos(delta) |v| / 100), delta the angle between `robot_vel`
/// and the bearing.
pub fn push(
    robot: &Point2<f64>,
    robot_vel: &Vector2<f64>,
    ball: &Point2<f64>,
    p: &SoccerParams,
    n0: f64,
    n1: f64,
) -> Push {
    let v = robot_vel.norm();
    let to_ball = ball - robot;
    // A ball exactly under the robot point is pushed along the robot's motion.
    let bearing = if to_ball.norm() > 0.0 {
        to_ball.normalize()
    } else if v > 0.0 {
        robot_vel / v
    } else {
        Vector2::x()
    };
    let cos_delta = if v > 0.0 {
        bearing.dot(robot_vel) / v
    } else {
        0.0
    };
    let speed =
        ((p.push_speed_gain * v + p.push_speed_noise * n1) * cos_delta * v / 100.0).max(0.0);
    Push {
        heading: heading_deg(&bearing) + p.push_heading_noise * n0,
        speed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rolling_ball_stops_after_v2_over_2a() {
        for &(v, a, dt) in &[
            (1440.0, 750.0, 0.05),
            (1000.0, 150.0, 0.2),
            (333.0, 750.0, 10.0),
        ] {
            let mut b = Ball {
                pos: Point2::origin(),
                vel: Vector2::new(v * 0.6, v * 0.8),
            };
            let expect = v * v / (2.0 * a);
            assert!((b.stopping_distance(a) - expect).abs() < 1e-9);
            for _ in 0..100_000 {
                b.advance(dt, a);
                if b.speed() == 0.0 {
                    break;
                }
            }
            assert_eq!(b.speed(), 0.0);
            assert!(
                (b.pos.coords.norm() - expect).abs() < 1e-6,
                "{v} {a} {dt}: {}",
                b.pos
            );
            assert!((b.pos.y / b.pos.x - 0.8 / 0.6).abs() < 1e-9);
        }
    }

    #[test]
    fn push_speed_law() {
        let p = SoccerParams::default();
        let robot = Point2::new(0.0, 0.0);
        // Walking straight at the ball at 120 mm/s: 0.1 * 120^2 = 1440 mm/s, rolling 1.38 m.
        let v = push(
            &robot,
            &Vector2::new(120.0, 0.0),
            &Point2::new(40.0, 0.0),
            &p,
            0.0,
            0.0,
        )
        .velocity();
        assert!((v - Vector2::new(1440.0, 0.0)).norm() < 1e-9);
        let b = Ball {
            pos: Point2::origin(),
            vel: v,
        };
        assert!((b.stopping_distance(750.0) - 1382.4).abs() < 1e-9);
        // Ball 60 deg off the walking direction: cos 60 halves the speed; heading = bearing.
        let ball = Point2::new(20.0, 20.0 * 3f64.sqrt());
        let v = push(&robot, &Vector2::new(120.0, 0.0), &ball, &p, 0.0, 0.0).velocity();
        assert!((v.norm() - 720.0).abs() < 1e-9);
        assert!((heading_deg(&v) - 60.0).abs() < 1e-9);
        // Walking away from the ball: no push speed. Heading noise n0 = 1 turns it 20 deg.
        let back = push(
            &robot,
            &Vector2::new(-50.0, 0.0),
            &Point2::new(40.0, 0.0),
            &p,
            0.0,
            0.0,
        )
        .velocity();
        assert_eq!(back.norm(), 0.0);
        let v = push(
            &robot,
            &Vector2::new(100.0, 0.0),
            &Point2::new(40.0, 0.0),
            &p,
            1.0,
            1.0,
        )
        .velocity();
        assert!((heading_deg(&v) - 20.0).abs() < 1e-9);
        assert!((v.norm() - (1000.0 + 78.24) * 100.0 / 100.0).abs() < 1e-9);
    }
}
