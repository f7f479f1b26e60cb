//! The ball: rolling with constant deceleration, and the point-contact push law of the notes.

use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};

use crate::field::{heading_deg, unit_deg};
use crate::params::{PushReference, SoccerParams};

/// Ball state in the field frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ball {
    /// Centre in mm.
    pub pos: Point2<f64>,
    /// Velocity in mm/s.
    pub vel: Vector2<f64>,
    /// The stored direction of motion (unit vector): the last push's heading, and before the
    /// first push the robot->ball bearing at the start of the episode (the authors' code
    /// keeps it so; [`PushReference::BallDirection`] measures pushes against it).
    pub direction: Vector2<f64>,
}

impl Ball {
    /// A ball at rest at `pos` whose stored direction is `direction` (normalised; +x if zero).
    pub fn at_rest(pos: Point2<f64>, direction: Vector2<f64>) -> Self {
        let n = direction.norm();
        Self {
            pos,
            vel: Vector2::zeros(),
            direction: if n > 0.0 { direction / n } else { Vector2::x() },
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
/// `robot_vel` (mm/s), on `ball`. `n0`, `n1` are the clipped noise draws of the notes:
/// heading = bearing robot->ball + `push_heading_noise` n0, and
/// speed = max(0, (g |v| + s n1) cos(delta) |v| / 100), delta the angle between `robot_vel`
/// and the bearing, or the ball's stored direction under [`PushReference::BallDirection`].
pub fn push(
    robot: &Point2<f64>,
    robot_vel: &Vector2<f64>,
    ball: &Ball,
    p: &SoccerParams,
    n0: f64,
    n1: f64,
) -> Push {
    let v = robot_vel.norm();
    let to_ball = ball.pos - robot;
    // A ball exactly under the robot point is pushed along the robot's motion.
    let bearing = if to_ball.norm() > 0.0 {
        to_ball.normalize()
    } else if v > 0.0 {
        robot_vel / v
    } else {
        Vector2::x()
    };
    let reference = match p.push_reference {
        PushReference::Bearing => bearing,
        PushReference::BallDirection => ball.direction,
    };
    let cos_delta = if v > 0.0 {
        reference.dot(robot_vel) / v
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
                vel: Vector2::new(v * 0.6, v * 0.8),
                ..Ball::at_rest(Point2::origin(), Vector2::x())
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

    /// A ball at rest at (x, y) whose stored direction is +x.
    fn at(x: f64, y: f64) -> Ball {
        Ball::at_rest(Point2::new(x, y), Vector2::x())
    }

    #[test]
    fn push_speed_law() {
        let p = SoccerParams::default();
        let robot = Point2::new(0.0, 0.0);
        let push_at = |vel: [f64; 2], ball: Ball, n0: f64, n1: f64| {
            push(&robot, &Vector2::from(vel), &ball, &p, n0, n1).velocity()
        };
        // Walking straight at the ball at 120 mm/s: 0.1 * 120^2 = 1440 mm/s, rolling 1.38 m.
        let v = push_at([120.0, 0.0], at(40.0, 0.0), 0.0, 0.0);
        assert!((v - Vector2::new(1440.0, 0.0)).norm() < 1e-9);
        let b = Ball {
            vel: v,
            ..Ball::at_rest(Point2::origin(), Vector2::x())
        };
        assert!((b.stopping_distance(750.0) - 1382.4).abs() < 1e-9);
        // Ball 60 deg off the walking direction: cos 60 halves the speed; heading = bearing.
        let ball = Point2::new(20.0, 20.0 * 3f64.sqrt());
        let v = push_at([120.0, 0.0], at(ball.x, ball.y), 0.0, 0.0);
        assert!((v.norm() - 720.0).abs() < 1e-9);
        assert!((heading_deg(&v) - 60.0).abs() < 1e-9);
        // Walking away from the ball: no push speed. Heading noise n0 = 1 turns it 20 deg.
        let back = push_at([-50.0, 0.0], at(40.0, 0.0), 0.0, 0.0);
        assert_eq!(back.norm(), 0.0);
        let v = push_at([100.0, 0.0], at(40.0, 0.0), 1.0, 1.0);
        assert!((heading_deg(&v) - 20.0).abs() < 1e-9);
        assert!((v.norm() - (1000.0 + 78.24) * 100.0 / 100.0).abs() < 1e-9);
    }

    #[test]
    fn sideways_strafe_pushes_hard_only_against_the_stored_direction() {
        // The ball sits on the robot's left (+y) and was last seen moving along +y (the
        // start bearing). The robot strafes into it along +y at 70 mm/s, bearing 60 deg off.
        let robot = Point2::origin();
        let strafe = Vector2::new(0.0, 70.0);
        let ball = Ball::at_rest(Point2::new(20.0, 20.0 * 3f64.sqrt()), Vector2::y());
        let bearing = SoccerParams::default();
        let stored = SoccerParams {
            push_reference: PushReference::BallDirection,
            ..bearing
        };
        // Stored direction: cos = 1, full speed 10 * 70^2 / 100 = 490 mm/s.
        let full = push(&robot, &strafe, &ball, &stored, 0.0, 0.0);
        assert!((full.speed - 490.0).abs() < 1e-9, "{}", full.speed);
        // Current bearing (60 deg from +x, 30 deg from the strafe): cos 30.
        let cur = push(&robot, &strafe, &ball, &bearing, 0.0, 0.0);
        assert!((cur.speed - 490.0 * 30f64.to_radians().cos()).abs() < 1e-9);
        // Both send the ball along the bearing.
        assert!((full.heading - 60.0).abs() < 1e-9 && (cur.heading - 60.0).abs() < 1e-9);
        // A pure sideways strafe past a ball stored along +x pushes nothing under the stored
        // reading, and something under the bearing reading.
        let side = Ball::at_rest(Point2::new(0.0, 40.0), Vector2::x());
        assert_eq!(push(&robot, &strafe, &side, &stored, 0.0, 0.0).speed, 0.0);
        assert!(push(&robot, &strafe, &side, &bearing, 0.0, 0.0).speed > 400.0);
    }
}
