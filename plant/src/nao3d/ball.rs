//! The SPL ball: its constants, its state, and its roll on the carpet.

use nalgebra::{Point3, Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::config::{check_ranges, ConfigError};

/// The ball and the carpet it rolls on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BallParams {
    /// Radius in mm. SPL rules since 2016 (setup_environment.tex): a 100 mm foam ball.
    pub radius: f64,
    /// Mass in kg. SPL rules since 2016: 44 g.
    pub mass: f64,
    /// Rolling deceleration on the carpet in mm/s^2, a constant deceleration as SPL codes
    /// model it (rapier has no rolling friction of its own). 300: B-Human's
    /// ballSpecification.cfg (2022-2025) and SimRobot's ball, whose carpet cuts the speed by
    /// 0.3 m/s^2; SimRobot is the 3D simulator of the paper's Tables 3 and 5. (The authors' 2D
    /// law, 750, is their fit of a 2D model, not a property of the carpet.)
    pub roll_decel: f64,
    /// Ball-carpet friction coefficient (slip until the ball rolls). SimRobot's ball: 0.3.
    pub carpet_friction: f64,
    /// Ball-carpet restitution: a foam ball does not bounce on turf. 0.
    pub carpet_restitution: f64,
}

impl Default for BallParams {
    fn default() -> Self {
        Self {
            radius: 50.0,
            mass: 0.044,
            roll_decel: 300.0,
            carpet_friction: 0.3,
            carpet_restitution: 0.0,
        }
    }
}

impl BallParams {
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        check_ranges(&[
            ("nao3d.ball.radius", self.radius, 10.0, 500.0),
            ("nao3d.ball.mass", self.mass, 1e-3, 10.0),
            ("nao3d.ball.roll_decel", self.roll_decel, 0.0, 1e4),
            ("nao3d.ball.carpet_friction", self.carpet_friction, 0.0, 2.0),
            (
                "nao3d.ball.carpet_restitution",
                self.carpet_restitution,
                0.0,
                1.0,
            ),
        ])
    }

    /// How far a ball rolling at `speed` mm/s on the carpet goes before it stops, in mm:
    /// `v^2 / 2a` (constant deceleration).
    pub fn roll_distance(&self, speed: f64) -> f64 {
        if self.roll_decel > 0.0 {
            speed * speed / (2.0 * self.roll_decel)
        } else {
            f64::INFINITY
        }
    }
}

/// The ball's rigid-body state, field frame (x, y on the carpet, z up), mm and s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ball3d {
    /// Centre in mm.
    pub pos: Point3<f64>,
    /// Orientation as a unit quaternion `[i, j, k, w]`.
    pub rot: [f64; 4],
    /// Linear velocity in mm/s.
    pub vel: Vector3<f64>,
    /// Angular velocity in rad/s.
    pub spin: Vector3<f64>,
}

impl Ball3d {
    /// A ball at rest on the carpet at `(x, y)`.
    pub fn at_rest(x: f64, y: f64, p: &BallParams) -> Self {
        Self {
            pos: Point3::new(x, y, p.radius),
            rot: [0.0, 0.0, 0.0, 1.0],
            vel: Vector3::zeros(),
            spin: Vector3::zeros(),
        }
    }

    /// The orientation as a quaternion.
    pub fn orientation(&self) -> UnitQuaternion<f64> {
        let [i, j, k, w] = self.rot;
        UnitQuaternion::from_quaternion(Quaternion::new(w, i, j, k))
    }

    /// Horizontal speed in mm/s.
    pub fn ground_speed(&self) -> f64 {
        self.vel.xy().norm()
    }

    /// Whether the ball lies on the carpet (its centre within 2 mm of its resting height,
    /// not moving up or down by more than 50 mm/s, which the contact solver's settling stays
    /// well below): the state in which it rolls.
    pub fn on_carpet(&self, p: &BallParams) -> bool {
        self.pos.z < p.radius + 2.0 && self.vel.z.abs() < 50.0
    }

    /// Whether the ball has come to rest on the carpet.
    pub fn at_rest_on(&self, p: &BallParams) -> bool {
        self.on_carpet(p) && self.ground_speed() < 1.0
    }

    /// The carpet's rolling resistance over `dt`: the horizontal speed drops by
    /// `roll_decel dt` (never below 0), and the spin with it, so a rolling ball keeps rolling
    /// without slip. Applied after each physics step while the ball is on the carpet.
    pub fn resist(&mut self, dt: f64, p: &BallParams) {
        let v = self.ground_speed();
        if v <= 0.0 {
            return;
        }
        let f = ((v - p.roll_decel * dt) / v).max(0.0);
        self.vel.x *= f;
        self.vel.y *= f;
        self.spin *= f;
    }

    /// One step of `dt` of a ball rolling freely on the carpet, without contacts: the
    /// closed form of constant deceleration (the physics engine is skipped when nothing can
    /// touch the ball; a free roll is what it would compute).
    pub fn roll_freely(&mut self, dt: f64, p: &BallParams) {
        let v = self.ground_speed();
        if v <= 0.0 {
            self.vel = Vector3::zeros();
            self.spin = Vector3::zeros();
            return;
        }
        let t = if p.roll_decel > 0.0 {
            dt.min(v / p.roll_decel)
        } else {
            dt
        };
        let dir = self.vel.xy() / v;
        let travel = v * t - 0.5 * p.roll_decel * t * t;
        self.pos.x += dir.x * travel;
        self.pos.y += dir.y * travel;
        self.pos.z = p.radius;
        let turn = travel / p.radius;
        let axis = Vector3::new(-dir.y, dir.x, 0.0);
        let rot = UnitQuaternion::from_scaled_axis(axis * turn) * self.orientation();
        let q = rot.quaternion();
        self.rot = [q.i, q.j, q.k, q.w];
        let v1 = (v - p.roll_decel * t).max(0.0);
        self.vel = Vector3::new(dir.x * v1, dir.y * v1, 0.0);
        self.spin = axis * (v1 / p.radius);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_free_roll_goes_the_analytic_distance() {
        let p = BallParams::default();
        for &v0 in &[300.0, 1000.0, 1440.0] {
            let mut b = Ball3d::at_rest(0.0, 0.0, &p);
            b.vel = Vector3::new(v0 * 0.6, v0 * 0.8, 0.0);
            let mut t = 0.0;
            while b.ground_speed() > 0.0 {
                b.roll_freely(1.0 / 240.0, &p);
                t += 1.0 / 240.0;
                assert!(t < 10.0);
            }
            let d = b.pos.coords.xy().norm();
            assert!(
                (d - p.roll_distance(v0)).abs() < 1e-6,
                "{d} vs {}",
                p.roll_distance(v0)
            );
            assert!((t - v0 / p.roll_decel).abs() < 1.0 / 240.0 + 1e-9);
        }
    }

    #[test]
    fn resistance_keeps_rolling_without_slip() {
        let p = BallParams::default();
        let mut b = Ball3d::at_rest(0.0, 0.0, &p);
        b.vel = Vector3::new(500.0, 0.0, 0.0);
        b.spin = Vector3::new(0.0, 10.0, 0.0);
        b.resist(0.1, &p);
        assert!((b.vel.x - 470.0).abs() < 1e-9);
        assert!((b.spin.y - 10.0 * 470.0 / 500.0).abs() < 1e-12);
        b.resist(10.0, &p);
        assert_eq!(b.ground_speed(), 0.0);
    }
}
