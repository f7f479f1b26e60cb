//! The CoM's closed forms: the linear inverted pendulum over a fixed pivot (single support and
//! the start), and for the stop the pendulum over the rest point less a quintic that brings it
//! exactly to rest.
//!
//! The 3D linear inverted pendulum (Kajita 2001; B-Human 2013's walk, Graf & Röfer 2010): a
//! point mass at constant height `z` over a pivot `p` obeys `x'' = (x - p) / Tc^2` on each
//! horizontal axis, `Tc = sqrt(z / g)`, so from `(x0, v0)`
//! `x(t) = p + (x0 - p) cosh(t/Tc) + Tc v0 sinh(t/Tc)`. Its divergent component (the capture
//! point, "DCM") `xi = x + Tc v` moves as `xi(t) = p + (xi0 - p) e^(t/Tc)`: it alone decides
//! whether the walk falls, so [`pivot_for`] places the pivot that brings it where the next step
//! needs it.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// Position, velocity and acceleration of the CoM's ground projection (mm, mm/s, mm/s^2).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Motion {
    /// Position, mm.
    pub pos: Vector2<f64>,
    /// Velocity, mm/s.
    pub vel: Vector2<f64>,
    /// Acceleration, mm/s^2.
    pub acc: Vector2<f64>,
}

/// The pendulum's state at `t` after `start`, about `pivot`, with time constant `tc` (s).
pub fn pendulum(start: &Motion, pivot: Vector2<f64>, tc: f64, t: f64) -> Motion {
    let e = (t / tc).exp();
    let (cosh, sinh) = (0.5 * (e + 1.0 / e), 0.5 * (e - 1.0 / e));
    let d = start.pos - pivot;
    let pos = pivot + d * cosh + start.vel * (tc * sinh);
    Motion {
        pos,
        vel: d * (sinh / tc) + start.vel * cosh,
        acc: (pos - pivot) / (tc * tc),
    }
}

/// The pivot that takes the divergent component from `xi0` to `xi1` in a phase whose
/// `e^(T/Tc) - 1` is `growth` (> 0): `p = xi0 + (xi0 - xi1) / growth`.
pub fn pivot_for(xi0: Vector2<f64>, xi1: Vector2<f64>, growth: f64) -> Vector2<f64> {
    xi0 + (xi0 - xi1) / growth.max(f64::MIN_POSITIVE)
}

/// The quintic from `from` to `to` over `duration` s, at `t`: position, velocity and
/// acceleration are `from`'s at 0 and `to`'s at `duration`.
pub fn quintic(from: &Motion, to: &Motion, duration: f64, t: f64) -> Motion {
    let d = duration;
    let (v, a) = (from.vel * d, from.acc * (d * d));
    // Normalised time s = t / d; x(s) = x0 + v s + a s^2 / 2 + c3 s^3 + c4 s^4 + c5 s^5.
    let gap = to.pos - from.pos - v - a * 0.5;
    let end_vel = to.vel * d - (v + a);
    let end_acc = to.acc * (d * d) - a;
    let c3 = gap * 10.0 - end_vel * 4.0 + end_acc * 0.5;
    let c4 = gap * -15.0 + end_vel * 7.0 - end_acc;
    let c5 = gap * 6.0 - end_vel * 3.0 + end_acc * 0.5;
    let s = (t / d).clamp(0.0, 1.0);
    let pos = from.pos + v * s + a * (0.5 * s * s) + (c3 + (c4 + c5 * s) * s) * (s * s * s);
    let vel = v + a * s + (c3 * 3.0 + (c4 * 4.0 + c5 * (5.0 * s)) * s) * (s * s);
    let acc = a + (c3 * 6.0 + (c4 * 12.0 + c5 * (20.0 * s)) * s) * s;
    Motion {
        pos,
        vel: vel / d,
        acc: acc / (d * d),
    }
}

/// The stop: the pendulum over `rest` from `start`, less the quintic (from zero) that removes
/// what the pendulum has left at `duration`, so the CoM is at rest on `rest` then. With the
/// divergent component at `rest` the pendulum alone would only creep there (its convergent
/// part decays as `e^(-t/Tc)`); the quintic is that residue, so the ZMP stays near `rest`.
pub fn stop(start: &Motion, rest: Vector2<f64>, tc: f64, duration: f64, t: f64) -> Motion {
    let free = pendulum(start, rest, tc, t);
    let end = pendulum(start, rest, tc, duration);
    let residue = Motion {
        pos: end.pos - rest,
        ..end
    };
    let fix = quintic(&Motion::default(), &residue, duration, t);
    Motion {
        pos: free.pos - fix.pos,
        vel: free.vel - fix.vel,
        acc: free.acc - fix.acc,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// x'' = (x - p) / Tc^2 by classical RK4 with `n` steps over `t`.
    fn rk4(start: &Motion, p: Vector2<f64>, tc: f64, t: f64, n: usize) -> Motion {
        let f = |x: Vector2<f64>, v: Vector2<f64>| (v, (x - p) / (tc * tc));
        let (mut x, mut v) = (start.pos, start.vel);
        let h = t / n as f64;
        for _ in 0..n {
            let (k1x, k1v) = f(x, v);
            let (k2x, k2v) = f(x + k1x * (h / 2.0), v + k1v * (h / 2.0));
            let (k3x, k3v) = f(x + k2x * (h / 2.0), v + k2v * (h / 2.0));
            let (k4x, k4v) = f(x + k3x * h, v + k3v * h);
            x += (k1x + k2x * 2.0 + k3x * 2.0 + k4x) * (h / 6.0);
            v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
        }
        Motion {
            pos: x,
            vel: v,
            acc: (x - p) / (tc * tc),
        }
    }

    proptest! {
        /// The closed form against a fine RK4 integration of the pendulum's equation.
        #[test]
        fn pendulum_matches_rk4(x0 in -100.0..100.0f64, y0 in -100.0..100.0f64,
                                vx in -400.0..400.0f64, vy in -400.0..400.0f64,
                                px in -80.0..80.0f64, py in -80.0..80.0f64,
                                t in 0.0..0.3f64) {
            let tc = (262.0f64 / 9806.65).sqrt();
            let start = Motion { pos: Vector2::new(x0, y0), vel: Vector2::new(vx, vy), acc: Vector2::zeros() };
            let p = Vector2::new(px, py);
            let exact = pendulum(&start, p, tc, t);
            let num = rk4(&start, p, tc, t, 3000);
            prop_assert!((exact.pos - num.pos).norm() < 1e-6, "{exact:?} {num:?}");
            prop_assert!((exact.vel - num.vel).norm() < 1e-5, "{exact:?} {num:?}");
        }

        /// The pivot rule lands the divergent component where it was asked to.
        #[test]
        fn pivot_rule_reaches_the_asked_dcm(x0 in -100.0..100.0f64, vx in -400.0..400.0f64,
                                            goal in -100.0..100.0f64, t in 0.05..0.5f64) {
            let tc = (262.0f64 / 9806.65).sqrt();
            let start = Motion { pos: Vector2::new(x0, -x0), vel: Vector2::new(vx, 0.5 * vx), acc: Vector2::zeros() };
            let xi0 = start.pos + start.vel * tc;
            let goal = Vector2::new(goal, 2.0 * goal);
            let p = pivot_for(xi0, goal, (t / tc).exp_m1());
            let end = pendulum(&start, p, tc, t);
            prop_assert!((end.pos + end.vel * tc - goal).norm() < 1e-9 * (1.0 + goal.norm() + xi0.norm()) * 100.0);
        }

        /// The quintic meets its boundary values and its derivatives are the derivatives.
        #[test]
        fn quintic_meets_its_ends(x0 in -50.0..50.0f64, v0 in -300.0..300.0f64, a0 in -3000.0..3000.0f64,
                                  x1 in -50.0..50.0f64, v1 in -300.0..300.0f64, s in 0.0..1.0f64) {
            let from = Motion { pos: Vector2::new(x0, 1.0), vel: Vector2::new(v0, 2.0), acc: Vector2::new(a0, 3.0) };
            let to = Motion { pos: Vector2::new(x1, -x1), vel: Vector2::new(v1, 0.0), acc: Vector2::new(-a0, 1.0) };
            let d = 0.25;
            let m0 = quintic(&from, &to, d, 0.0);
            prop_assert!((m0.pos - from.pos).norm() < 1e-9 && (m0.vel - from.vel).norm() < 1e-9);
            prop_assert!((m0.acc - from.acc).norm() < 1e-6);
            let m1 = quintic(&from, &to, d, d);
            prop_assert!((m1.pos - to.pos).norm() < 1e-9 && (m1.vel - to.vel).norm() < 1e-9);
            prop_assert!((m1.acc - to.acc).norm() < 1e-6);
            let (t, h) = (s * 0.2 + 0.01, 1e-6);
            let (lo, hi) = (quintic(&from, &to, d, t - h), quintic(&from, &to, d, t + h));
            let mid = quintic(&from, &to, d, t);
            prop_assert!(((hi.pos - lo.pos) / (2.0 * h) - mid.vel).norm() < 1e-4);
            prop_assert!(((hi.vel - lo.vel) / (2.0 * h) - mid.acc).norm() < 1e-2);
        }

        /// The stop starts from the given state and ends at rest on the rest point.
        #[test]
        fn stop_ends_at_rest(x0 in -50.0..50.0f64, v0 in -300.0..300.0f64, rest in -50.0..50.0f64) {
            let tc = (262.0f64 / 9806.65).sqrt();
            let start = Motion { pos: Vector2::new(x0, 0.0), vel: Vector2::new(v0, 0.0), acc: Vector2::zeros() };
            let rest = Vector2::new(rest, 10.0);
            let m0 = stop(&start, rest, tc, 0.25, 0.0);
            prop_assert!((m0.pos - start.pos).norm() < 1e-9 && (m0.vel - start.vel).norm() < 1e-9);
            let m1 = stop(&start, rest, tc, 0.25, 0.25);
            prop_assert!((m1.pos - rest).norm() < 1e-9 && m1.vel.norm() < 1e-9 && m1.acc.norm() < 1e-6);
        }
    }
}
