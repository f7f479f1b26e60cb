//! From the walk command to footsteps: the step request, its limits, and where the swing foot
//! lands.
//!
//! As in B-Human 2013's walk (`WalkingEngine::generateNextStepSize`): the command becomes a
//! request `[x, y, turn]` a step, clamped to the step limits and rate limited against the
//! previous step's request; `x` is taken by every step, `y` and `turn` only by the outer foot
//! (the left foot when stepping or turning left), and the inner foot's step closes the stance
//! again. A sideways walk thus alternates an outward and an inward step.

use nalgebra::{Isometry2, Vector2};
use serde::{Deserialize, Serialize};

use crate::GaitParams;

/// A foot (or leg).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum Side {
    /// The left foot.
    #[default]
    Left,
    /// The right foot.
    Right,
}

impl Side {
    /// The other foot.
    pub fn other(self) -> Self {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }

    /// +1 for the left foot, -1 for the right: the sign of its lateral offset.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }

    /// The index of this foot in `[left, right]` arrays.
    pub fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
}

/// The request a command `v` (mm/s, mm/s, rad/s) asks for at step duration `t`: `x` each
/// step, `y` and `turn` each two steps. Non-finite components ask for nothing.
pub(crate) fn wanted_request(v: [f64; 3], t: f64) -> [f64; 3] {
    let finite = |a: f64| if a.is_finite() { a } else { 0.0 };
    [
        finite(v[0]) * t,
        finite(v[1]) * 2.0 * t,
        finite(v[2]) * 2.0 * t,
    ]
}

/// `a` limited to `[lo, hi]` (no panic on NaN bounds, unlike `f64::clamp`).
fn limit(a: f64, lo: f64, hi: f64) -> f64 {
    a.min(hi).max(lo)
}

/// `r` clamped to the step limits.
pub(crate) fn clamp_request(r: [f64; 3], p: &GaitParams) -> [f64; 3] {
    [
        limit(r[0], -p.max_step_backward, p.max_step[0]),
        limit(r[1], -p.max_step[1], p.max_step[1]),
        limit(r[2], -p.max_step[2], p.max_step[2]),
    ]
}

/// The next step's request: the command's, clamped to the step limits, then moved from
/// `previous` by at most `max_step_change` per component. A `previous` within the limits gives
/// a result within them.
pub fn next_request(command: [f64; 3], previous: [f64; 3], p: &GaitParams) -> [f64; 3] {
    let want = clamp_request(wanted_request(command, p.step_duration), p);
    let mut r = [0.0; 3];
    for i in 0..3 {
        let d = p.max_step_change[i];
        r[i] = limit(want[i], previous[i] - d, previous[i] + d);
    }
    r
}

/// The step the `swing` foot takes for `request`: `x` always, `y` and `turn` only when that
/// foot is the outer one for them, 0 otherwise.
pub fn step_for(request: [f64; 3], swing: Side) -> [f64; 3] {
    let outer = |a: f64| if a * swing.sign() > 0.0 { a } else { 0.0 };
    [request[0], outer(request[1]), outer(request[2])]
}

/// The first swing foot when walking starts with `request`: the outer foot of a sideways
/// step, else of a turn, else the left.
pub(crate) fn first_swing(request: [f64; 3]) -> Side {
    let lead = if request[1] != 0.0 {
        request[1]
    } else {
        request[2]
    };
    if lead < 0.0 {
        Side::Right
    } else {
        Side::Left
    }
}

/// The offset `(0, s)` as an isometry.
fn beside(s: f64) -> Isometry2<f64> {
    Isometry2::new(Vector2::new(0.0, s), 0.0)
}

/// Where the `swing` foot lands for `step` from the `support` foot's sole pose: the stance
/// midpoint beside the support foot, moved by `step` in its own frame, then half the stance
/// width out to the swing side. A zero step lands it beside the support foot, parallel.
pub fn landing(
    support: &Isometry2<f64>,
    swing: Side,
    step: [f64; 3],
    p: &GaitParams,
) -> Isometry2<f64> {
    let half = swing.sign() * p.hip_offset_y;
    support * beside(half) * Isometry2::new(Vector2::new(step[0], step[1]), step[2]) * beside(half)
}

/// The step that took the `swing` foot from the `support` foot to `landed` (the inverse of
/// [`landing`]): `[x, y, turn]`, turn in (-pi, pi].
pub fn step_between(
    support: &Isometry2<f64>,
    swing: Side,
    landed: &Isometry2<f64>,
    p: &GaitParams,
) -> [f64; 3] {
    let half = swing.sign() * p.hip_offset_y;
    let s = (support * beside(half)).inverse() * landed * beside(-half);
    [s.translation.x, s.translation.y, s.rotation.angle()]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn sideways_and_turning_move_the_outer_foot_only() {
        assert_eq!(step_for([30.0, 40.0, 0.2], Side::Left), [30.0, 40.0, 0.2]);
        assert_eq!(step_for([30.0, 40.0, 0.2], Side::Right), [30.0, 0.0, 0.0]);
        assert_eq!(
            step_for([30.0, -40.0, 0.2], Side::Right),
            [30.0, -40.0, 0.0]
        );
        assert_eq!(first_swing([0.0, -1.0, 0.5]), Side::Right);
        assert_eq!(first_swing([0.0, 0.0, -0.5]), Side::Right);
        assert_eq!(first_swing([10.0, 0.0, 0.0]), Side::Left);
    }

    #[test]
    fn a_zero_step_lands_beside_the_support_foot() {
        let p = GaitParams::default();
        let right = Isometry2::new(Vector2::new(100.0, -50.0), 0.3);
        let left = landing(&right, Side::Left, [0.0; 3], &p);
        let local = right.inverse() * left;
        assert!((local.translation.vector - Vector2::new(0.0, 100.0)).norm() < 1e-12);
        assert!(local.rotation.angle().abs() < 1e-12);
    }

    #[test]
    fn turning_in_place_rotates_about_the_stance_midpoint() {
        let p = GaitParams::default();
        let right = Isometry2::new(Vector2::new(0.0, -50.0), 0.0);
        let left = landing(&right, Side::Left, [0.0, 0.0, 0.4], &p);
        // The left foot turned 0.4 rad about (0, 0), 50 mm from it.
        assert!((left.translation.vector.norm() - 50.0).abs() < 1e-12);
        assert!((left.rotation.angle() - 0.4).abs() < 1e-12);
        let right2 = landing(&left, Side::Right, [0.0; 3], &p);
        assert!(right2.translation.vector.norm() - 50.0 < 1e-12);
        assert!((right2.rotation.angle() - 0.4).abs() < 1e-12);
    }

    proptest! {
        /// The request stays in the limits and moves by at most the change limit, whatever
        /// the command.
        #[test]
        fn request_limits_hold(cmd in proptest::array::uniform3(-1e4..1e4f64),
                               prev in proptest::array::uniform3(-1.0..1.0f64)) {
            let p = GaitParams::default();
            let prev = clamp_request([prev[0] * 60.0, prev[1] * 50.0, prev[2] * 0.5], &p);
            let r = next_request(cmd, prev, &p);
            prop_assert!(r[0] <= p.max_step[0] && r[0] >= -p.max_step_backward);
            prop_assert!(r[1].abs() <= p.max_step[1] && r[2].abs() <= p.max_step[2]);
            for i in 0..3 {
                prop_assert!((r[i] - prev[i]).abs() <= p.max_step_change[i] * (1.0 + 1e-12));
            }
        }

        /// step_between inverts landing.
        #[test]
        fn step_between_inverts_landing(x in -40.0..60.0f64, y in -50.0..50.0f64, turn in -0.5..0.5f64,
                                        sx in -1e3..1e3f64, yaw in -3.0..3.0f64, left in any::<bool>()) {
            let p = GaitParams::default();
            let swing = if left { Side::Left } else { Side::Right };
            let support = Isometry2::new(Vector2::new(sx, -sx), yaw);
            let landed = landing(&support, swing, [x, y, turn], &p);
            let s = step_between(&support, swing, &landed, &p);
            prop_assert!((s[0] - x).abs() < 1e-9 && (s[1] - y).abs() < 1e-9 && (s[2] - turn).abs() < 1e-12);
        }
    }
}
