//! SPL field and goal geometry, angle helpers, and the straight ball path against the field.

use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};

use crate::config::{check_ranges, ConfigError};

/// Field and goal geometry; the origin is the field centre, x points at the opponent goal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FieldParams {
    /// Field length in mm (goal line to goal line). SPL and notes: 9000.
    pub length: f64,
    /// Field width in mm (touch line to touch line). SPL and notes: 6000.
    pub width: f64,
    /// Half the goal mouth in mm: a goal is the ball centre crossing the goal line with
    /// `|y| <` this. Notes: 750 (posts at +-800, 1.5 m inner width).
    pub goal_half_width: f64,
}

impl Default for FieldParams {
    fn default() -> Self {
        Self {
            length: 9000.0,
            width: 6000.0,
            goal_half_width: 750.0,
        }
    }
}

/// Where a straight rolling ball ends up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallPath {
    /// Where the ball stops or leaves the field (mm).
    pub end: Point2<f64>,
    /// The ball crosses the opponent goal line between the posts.
    pub goal: bool,
    /// The ball leaves the field (goal included).
    pub leaves_field: bool,
}

/// Path length from `start` along `dir` (one coordinate) to the boundary at +-`half` it moves
/// towards; infinite when it does not move along that axis.
fn exit_along(half: f64, start: f64, dir: f64) -> f64 {
    if dir > 0.0 {
        (half - start) / dir
    } else if dir < 0.0 {
        (-half - start) / dir
    } else {
        f64::INFINITY
    }
}

impl FieldParams {
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        let half_width = self.width / 2.0;
        check_ranges(&[
            ("field.length", self.length, 1.0, 1e6),
            ("field.width", self.width, 1.0, 1e6),
            (
                "field.goal_half_width",
                self.goal_half_width,
                0.0,
                half_width,
            ),
        ])
    }

    /// Whether `p` lies on the field (lines included).
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        p.x.abs() <= self.length / 2.0 && p.y.abs() <= self.width / 2.0
    }

    /// Centre of the opponent goal (on the goal line, x = length / 2).
    pub fn opponent_goal(&self) -> Point2<f64> {
        Point2::new(self.length / 2.0, 0.0)
    }

    /// The path of a ball starting at `start` (on the field) along the unit vector `dir`
    /// for `distance` mm: it ends where it stops or where it first leaves the field, and is a
    /// goal when it leaves through the opponent goal mouth.
    pub fn ball_path(&self, start: &Point2<f64>, dir: &Vector2<f64>, distance: f64) -> BallPath {
        let (hx, hy) = (self.length / 2.0, self.width / 2.0);
        // Path length to each boundary the ball moves towards.
        let exit_x = exit_along(hx, start.x, dir.x);
        let exit_y = exit_along(hy, start.y, dir.y);
        let exit = exit_x.min(exit_y).max(0.0);
        if distance < exit {
            return BallPath {
                end: start + dir * distance,
                goal: false,
                leaves_field: false,
            };
        }
        let end = start + dir * exit;
        let goal = exit_x <= exit_y && dir.x > 0.0 && end.y.abs() < self.goal_half_width;
        BallPath {
            end,
            goal,
            leaves_field: true,
        }
    }
}

/// Wraps an angle in degrees to (-180, 180].
pub fn wrap_deg(a: f64) -> f64 {
    let w = (a + 180.0).rem_euclid(360.0) - 180.0;
    if w == -180.0 {
        180.0
    } else {
        w
    }
}

/// Direction of a vector in degrees, in (-180, 180].
pub fn heading_deg(v: &Vector2<f64>) -> f64 {
    wrap_deg(v.y.atan2(v.x).to_degrees())
}

/// The unit vector of a direction given in degrees.
pub fn unit_deg(deg: f64) -> Vector2<f64> {
    let r = deg.to_radians();
    Vector2::new(r.cos(), r.sin())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_is_half_open() {
        assert_eq!(wrap_deg(180.0), 180.0);
        assert_eq!(wrap_deg(-180.0), 180.0);
        assert_eq!(wrap_deg(190.0), -170.0);
        assert_eq!(wrap_deg(-540.0), 180.0);
        assert!((wrap_deg(725.0) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn goal_and_wide_shots_are_told_apart() {
        let f = FieldParams::default();
        let start = Point2::new(3000.0, 0.0);
        // Straight at the goal, long enough: a goal, ending on the goal line.
        let p = f.ball_path(&start, &Vector2::x(), 2000.0);
        assert!(p.goal && p.leaves_field);
        assert!((p.end.x - 4500.0).abs() < 1e-9);
        // Too short: stops 100 mm before the line.
        let p = f.ball_path(&start, &Vector2::x(), 1400.0);
        assert!(!p.goal && !p.leaves_field);
        assert!((p.end - Point2::new(4400.0, 0.0)).norm() < 1e-9);
        // Aimed 30 deg off: crosses the line at y = 1500 tan 30 = 866 > 750, wide of the post.
        let p = f.ball_path(&start, &unit_deg(30.0), 3000.0);
        assert!(!p.goal && p.leaves_field);
        assert!((p.end.y - 1500.0 * 30f64.to_radians().tan()).abs() < 1e-6);
        // 25 deg: y = 699 < 750, inside the post.
        assert!(f.ball_path(&start, &unit_deg(25.0), 3000.0).goal);
        // Out over the touch line first.
        let p = f.ball_path(&Point2::new(0.0, 2900.0), &unit_deg(45.0), 3000.0);
        assert!(!p.goal && p.leaves_field && (p.end.y - 3000.0).abs() < 1e-9);
    }
}
