//! Tests of the whole engine through its public interface.

use nalgebra::{Isometry2, Vector2};
use proptest::prelude::*;

use crate::steps::{step_between, step_for};
use crate::{Gait, GaitParams, Mode, Side};

const DT: f64 = 0.005;

/// A command sequence: each `[vx, vy, vtheta]` held for its seconds.
fn commands() -> impl Strategy<Value = Vec<([f64; 3], f64)>> {
    let cmd =
        (-400.0..400.0f64, -300.0..300.0f64, -2.5..2.5f64, 0..4u8).prop_map(|(x, y, t, zero)| {
            match zero {
                // Zero commands and single axes are frequent in real use: stops, pure turns.
                0 => [0.0; 3],
                1 => [x, 0.0, 0.0],
                _ => [x, y, t],
            }
        });
    proptest::collection::vec((cmd, 0.05..2.5f64), 1..8)
}

/// Runs `g` through `seq` at 200 Hz, calling `each` after every advance.
fn run(g: &mut Gait, p: &GaitParams, seq: &[([f64; 3], f64)], mut each: impl FnMut(&Gait)) {
    for &(cmd, secs) in seq {
        g.set_target(cmd);
        for _ in 0..(secs / DT).round() as usize {
            g.advance(DT, p);
            each(g);
        }
    }
}

fn start_pose() -> Isometry2<f64> {
    Isometry2::new(Vector2::new(-1200.0, 300.0), 0.7)
}

/// The CoM within a step is the pendulum's closed form, written out here, and a fine RK4
/// integration of `x'' = (g/z)(x - p)` from the same state lands on the same end.
#[test]
fn com_follows_the_lipm_closed_form_over_a_step() {
    let p = GaitParams::default();
    let tc = (p.pendulum_height / p.gravity).sqrt();
    let mut g = Gait::standing(start_pose(), &p);
    let mut checked = 0;
    for (k, cmd) in [[200.0, 40.0, 0.4], [-100.0, -90.0, -0.8], [50.0, 0.0, 0.0]]
        .into_iter()
        .enumerate()
    {
        g.set_target(cmd);
        for _ in 0..(1.3 + 0.1 * k as f64) as usize * 200 + 37 * k {
            g.advance(DT, &p);
        }
        assert_eq!(g.mode(), Mode::Walking);
        // From the state now, to the end of this step.
        let (x0, v0, piv) = (g.com().xy().coords, g.com_velocity().xy(), g.zmp().coords);
        let steps = g.steps();
        let left = (1.0 - g.phase()) * p.step_duration;
        let n = (left / 0.001).floor() as usize;
        let mut probe = g;
        for i in 1..n {
            probe.advance(0.001, &p);
            let t = i as f64 * 0.001;
            let (c, s) = ((t / tc).cosh(), (t / tc).sinh());
            let x = piv + (x0 - piv) * c + v0 * (tc * s);
            let v = (x0 - piv) * (s / tc) + v0 * c;
            assert!((probe.com().xy().coords - x).norm() < 1e-9);
            assert!((probe.com_velocity().xy() - v).norm() < 1e-8);
            assert_eq!((probe.steps(), probe.zmp().coords), (steps, piv));
        }
        // RK4 at 10 us over the same span.
        let t_end = (n - 1) as f64 * 0.001;
        let (mut x, mut v) = (x0, v0);
        let m = (t_end / 1e-5).round() as usize;
        let h = t_end / m as f64;
        let f = |x: Vector2<f64>| (x - piv) / (tc * tc);
        for _ in 0..m {
            let (k1x, k1v) = (v, f(x));
            let (k2x, k2v) = (v + k1v * (h / 2.0), f(x + k1x * (h / 2.0)));
            let (k3x, k3v) = (v + k2v * (h / 2.0), f(x + k2x * (h / 2.0)));
            let (k4x, k4v) = (v + k3v * h, f(x + k3x * h));
            x += (k1x + k2x * 2.0 + k3x * 2.0 + k4x) * (h / 6.0);
            v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
        }
        assert!((probe.com().xy().coords - x).norm() < 1e-6, "{x}");
        assert!((probe.com_velocity().xy() - v).norm() < 1e-5);
        checked += 1;
    }
    assert_eq!(checked, 3);
}

/// A sideways walk: the outer foot moves first, then steps alternate out and in.
#[test]
fn sideways_steps_move_the_outer_foot_first() {
    let p = GaitParams::default();
    for (vy, outer) in [(80.0, Side::Left), (-80.0, Side::Right)] {
        let mut g = Gait::standing(Isometry2::identity(), &p);
        g.set_target([0.0, vy, 0.0]);
        let mut landed = vec![];
        run(&mut g, &p, &[([0.0, vy, 0.0], 4.0)], |g| {
            if landed.len() < g.steps() as usize {
                let gap =
                    g.footprint(Side::Left).translation.y - g.footprint(Side::Right).translation.y;
                landed.push((g.support(), gap));
            }
        });
        assert_eq!(landed[0].0, outer, "{landed:?}");
        for w in landed.windows(2) {
            assert_eq!(w[1].0, w[0].0.other());
        }
        // Out (wider than the stance) on the outer foot's landings, in (the stance) on the
        // inner's, after the ramp.
        for &(side, gap) in &landed[6..] {
            let want = if side == outer {
                100.0 + 2.0 * vy.abs() * p.step_duration
            } else {
                100.0
            };
            assert!((gap - want).abs() < 1e-9, "{side:?} {gap}");
        }
    }
}

/// Starting from rest and stopping again leave the robot standing with its feet side by side,
/// its CoM between them, at rest; standing stays bit-identical.
#[test]
fn standing_walking_standing_returns_to_rest() {
    let p = GaitParams::default();
    for cmd in [
        [120.0, 0.0, 0.0],
        [-150.0, 70.0, 0.9],
        [30.0, -100.0, -1.0],
        [0.0, 0.0, 0.3],
    ] {
        let mut g = Gait::standing(start_pose(), &p);
        assert!(g.is_standing());
        run(&mut g, &p, &[(cmd, 3.0)], |_| {});
        assert!(!g.is_standing() && g.steps() > 8);
        g.set_target([0.0; 3]);
        let mut t = 0.0;
        while !g.is_standing() {
            g.advance(DT, &p);
            t += DT;
            assert!(t < 3.0, "{cmd:?} did not stop");
        }
        let (l, r) = (g.footprint(Side::Left), g.footprint(Side::Right));
        let rel = r.inverse() * l;
        assert!((rel.translation.vector - Vector2::new(0.0, 2.0 * p.hip_offset_y)).norm() < 1e-9);
        assert!(rel.rotation.angle().abs() < 1e-12);
        let mid = (l.translation.vector + r.translation.vector) * 0.5;
        assert!((g.com().xy().coords - mid).norm() < 1e-9);
        assert_eq!(g.com_velocity().norm(), 0.0);
        assert_eq!(g.velocity(), [0.0; 3]);
        assert_eq!(g.foot(Side::Left).translation.z, 0.0);
        let rest = g;
        for _ in 0..200 {
            g.advance(DT, &p);
        }
        assert_eq!(g, rest);
    }
}

/// The state serializes (postcard, the project's checkpoint encoding) and a restored copy
/// continues bit for bit.
#[test]
fn serde_round_trip_continues_bit_for_bit() {
    let p = GaitParams::default();
    let mut g = Gait::standing(start_pose(), &p);
    run(
        &mut g,
        &p,
        &[([150.0, 30.0, 0.5], 1.234), ([0.0, -60.0, -0.2], 0.7)],
        |_| {},
    );
    let bytes = postcard::to_stdvec(&g).unwrap();
    let mut back: Gait = postcard::from_bytes(&bytes).unwrap();
    assert_eq!(back, g);
    assert!(postcard::from_bytes::<Gait>(&bytes[..bytes.len() - 1]).is_err());
    let seq = [([-80.0, 0.0, 1.0], 1.5), ([0.0; 3], 3.0)];
    let mut trace = vec![];
    run(&mut g, &p, &seq, |g| {
        trace.push((g.com(), g.foot(Side::Left), g.knee(Side::Right)))
    });
    let mut i = 0;
    run(&mut back, &p, &seq, |b| {
        assert!(trace[i] == (b.com(), b.foot(Side::Left), b.knee(Side::Right)));
        i += 1;
    });
    assert_eq!(back, g);
}

/// A non-finite command counts as zero; a bad dt does nothing.
#[test]
fn bad_inputs_do_nothing_harmful() {
    let p = GaitParams::default();
    let mut g = Gait::standing(start_pose(), &p);
    g.set_target([f64::NAN, f64::INFINITY, -f64::INFINITY]);
    assert_eq!(g.target(), [0.0; 3]);
    g.set_target([100.0, 0.0, 0.0]);
    let before = g;
    for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        g.advance(dt, &p);
    }
    assert_eq!(g, before);
    // Parameters that validate refuses still cannot stall or panic advance.
    let mut bad = p;
    bad.step_duration = 0.0;
    bad.gravity = f64::NAN;
    bad.max_step_change = [f64::NAN; 3];
    g.advance(0.5, &bad);
    assert!(g.steps() > 0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Every landed step is within the step limits, is the outer-foot split of its request,
    /// and each request differs from the one before by at most the change limit.
    #[test]
    fn step_and_acceleration_limits_hold(seq in commands()) {
        let p = GaitParams::default();
        let mut g = Gait::standing(start_pose(), &p);
        let (mut last_steps, mut request, mut before) = (0, [0.0; 3], [0.0; 3]);
        let mut bad = None;
        run(&mut g, &p, &seq, |g| {
            if g.steps() > last_steps {
                last_steps = g.steps();
                let side = g.support();
                let s = step_between(&g.footprint(side.other()), side, &g.footprint(side), &p);
                let want = step_for(request, side);
                let ok = s[0] <= p.max_step[0] + 1e-9 && s[0] >= -p.max_step_backward - 1e-9
                    && s[1].abs() <= p.max_step[1] + 1e-9 && s[2].abs() <= p.max_step[2] + 1e-12
                    && (0..3).all(|i| (s[i] - want[i]).abs() < 1e-9)
                    && (0..3).all(|i| (request[i] - before[i]).abs() <= p.max_step_change[i] * (1.0 + 1e-12));
                if !ok && bad.is_none() {
                    bad = Some((s, request, before));
                }
                before = request;
            }
            if g.mode() == Mode::Walking {
                request = g.request();
            }
        });
        prop_assert!(bad.is_none(), "{bad:?}");
    }

    /// For any command sequence the CoM stays over the feet, the ZMP stays on the support
    /// sole while walking (between the soles in double support), and the legs can reach.
    /// (Over 1500 sequences: the CoM at most 75 mm from the feet's midpoint, the ZMP within
    /// 55 % of the sole's half size, the legs stretched to 196.5 of 202.9 mm.)
    #[test]
    fn com_stays_bounded_over_the_feet(seq in commands()) {
        let p = GaitParams::default();
        let mut g = Gait::standing(start_pose(), &p);
        let mut worst = (0.0f64, 0.0f64, 0.0f64);
        run(&mut g, &p, &seq, |g| {
            let mid = (g.footprint(Side::Left).translation.vector
                + g.footprint(Side::Right).translation.vector) * 0.5;
            worst.0 = worst.0.max((g.com().xy().coords - mid).norm());
            let zmp = g.zmp().coords;
            let off = match g.mode() {
                Mode::Walking => {
                    let local = g.footprint(g.support()).inverse() * nalgebra::Point2::from(zmp);
                    (local.x.abs() / (0.5 * p.sole_length)).max(local.y.abs() / (0.5 * p.sole_width))
                }
                // Double support starts and ends side by side: the ZMP between the soles.
                Mode::Starting | Mode::Stopping => {
                    let local = g.footprint(Side::Right).inverse() * nalgebra::Point2::from(zmp);
                    let across = (local.y - p.hip_offset_y).abs() / (p.hip_offset_y + 0.5 * p.sole_width);
                    (local.x.abs() / (0.5 * p.sole_length)).max(across)
                }
                Mode::Standing => 0.0,
            };
            worst.1 = worst.1.max(off);
            for side in [Side::Left, Side::Right] {
                worst.2 = worst.2.max((g.hip(side) - g.ankle(side)).norm());
            }
        });
        prop_assert!(worst.0 < 150.0, "CoM {} mm from the feet", worst.0);
        prop_assert!(worst.1 <= 1.0, "ZMP at {} of the sole's half size", worst.1);
        prop_assert!(worst.2 <= p.thigh + p.tibia, "leg stretched to {}", worst.2);
    }

    /// A held command is tracked: after the ramp, the mean velocity over whole walk cycles is
    /// the clamped command's.
    #[test]
    fn a_constant_command_is_tracked(cmd in proptest::array::uniform3(-1.0..1.0f64), slow_turn in any::<bool>()) {
        let p = GaitParams::default();
        let v = [cmd[0] * 300.0, cmd[1] * 150.0, cmd[2] * if slow_turn { 0.52 } else { 1.4 }];
        let want = p.clamp_velocity(v);
        let mut g = Gait::standing(start_pose(), &p);
        run(&mut g, &p, &[(v, 3.0)], |_| {});
        let (t0, a) = (0.0, g);
        let cycles = 8.0;
        run(&mut g, &p, &[(v, cycles * 2.0 * p.step_duration)], |_| {});
        let b = g;
        let dt = cycles * 2.0 * p.step_duration - t0;
        let turn = a.pose().rotation.angle_to(&b.pose().rotation);
        let yaw_rate = (turn + if want[2] * turn < 0.0 { 2.0 * std::f64::consts::PI * want[2].signum() } else { 0.0 }) / dt;
        prop_assert!((yaw_rate - want[2]).abs() < 1e-9 + 0.01 * want[2].abs(), "{yaw_rate} {want:?}");
        if want[2] == 0.0 {
            let d = a.pose().rotation.inverse() * (b.com().xy() - a.com().xy()) / dt;
            prop_assert!((d.x - want[0]).abs() < 1e-6 + 0.01 * want[0].abs(), "{d} {want:?}");
            prop_assert!((d.y - want[1]).abs() < 1e-6 + 0.01 * want[1].abs(), "{d} {want:?}");
        } else {
            // Turning: the stance (the feet's midpoint once the inner foot has closed it)
            // moves along the arc; its chord over one cycle is the speed's, to a few %. The
            // path is a polygon (the outer foot turns once a cycle, and a side step and a turn
            // to opposite sides fall on different steps): 5 % up to the 2D plant's 30 deg/s,
            // 10 % up to the walk's 1 rad/s.
            let mut c = b;
            let mut mids = vec![];
            let mut last = c.steps();
            run(&mut c, &p, &[(v, 6.0 * p.step_duration)], |g| {
                if g.steps() > last {
                    last = g.steps();
                    if g.support().sign() * want[2] < 0.0 {
                        mids.push((g.footprint(Side::Left).translation.vector
                            + g.footprint(Side::Right).translation.vector) * 0.5);
                    }
                }
            });
            let cycle = 2.0 * p.step_duration;
            let speed = (mids[1] - mids[0]).norm() / cycle;
            let half = 0.5 * want[2] * cycle;
            let wanted = (want[0] * want[0] + want[1] * want[1]).sqrt() * half.sin() / half;
            let tol = if want[2].abs() <= 0.53 { 0.05 } else { 0.10 };
            prop_assert!((speed - wanted).abs() < 1e-6 + tol * wanted, "{speed} {wanted} {want:?}");
        }
    }

    /// Advancing by 5 ms or by 1 ms gives the same states (closed forms), and the feet and
    /// the CoM are continuous in position and velocity across every phase change.
    #[test]
    fn any_dt_gives_the_same_continuous_path(seq in commands()) {
        let p = GaitParams::default();
        let mut coarse = Gait::standing(start_pose(), &p);
        let mut fine = coarse;
        let mut worst = (0.0f64, 0.0f64, 0.0f64);
        let mut last = fine;
        for &(cmd, secs) in &seq {
            coarse.set_target(cmd);
            fine.set_target(cmd);
            for _ in 0..(secs / DT).round() as usize {
                coarse.advance(DT, &p);
                for _ in 0..5 {
                    fine.advance(0.001, &p);
                    // One millisecond: the position moves by v dt up to the curvature, and
                    // the velocity by the acceleration's dt.
                    for side in [Side::Left, Side::Right] {
                        let (a, b) = (last.foot(side).translation.vector, fine.foot(side).translation.vector);
                        let (va, vb) = (last.foot_velocity(side), fine.foot_velocity(side));
                        worst.1 = worst.1.max((b - a - (va + vb) * 0.0005).norm());
                        worst.2 = worst.2.max((vb - va).norm());
                    }
                    let (a, b) = (last.com().coords, fine.com().coords);
                    let (va, vb) = (last.com_velocity(), fine.com_velocity());
                    worst.1 = worst.1.max((b - a - (va + vb) * 0.0005).norm());
                    worst.2 = worst.2.max((vb - va).norm());
                    last = fine;
                }
                let gap = (coarse.com() - fine.com()).norm()
                    + (coarse.foot(Side::Left).translation.vector - fine.foot(Side::Left).translation.vector).norm()
                    + (coarse.foot(Side::Right).translation.vector - fine.foot(Side::Right).translation.vector).norm();
                worst.0 = worst.0.max(gap);
                prop_assert_eq!((coarse.steps(), coarse.mode(), coarse.support()), (fine.steps(), fine.mode(), fine.support()));
            }
        }
        prop_assert!(worst.0 < 1e-6, "5 ms and 1 ms differ by {} mm", worst.0);
        prop_assert!(worst.1 < 0.01, "a position jumps by {} mm", worst.1);
        prop_assert!(worst.2 < 25.0, "a velocity jumps by {} mm/s in 1 ms", worst.2);
    }
}
