//! The swing foot's path: a lift-and-place profile in closed form.
//!
//! Along the ground the sole's centre and its yaw follow the quintic `s = 10u^3 - 15u^4 + 6u^5`
//! of the phase `u` (zero velocity and acceleration at lift-off and touch-down); its height
//! is `lift * 64 u^3 (1 - u)^3`, whose apex at mid-swing is `lift` and whose velocity and
//! acceleration vanish at both ends. The foot stays level.

use nalgebra::{Isometry2, Isometry3, Translation3, UnitComplex, UnitQuaternion, Vector3};

/// The horizontal progress `s(u)` and `ds/du`.
pub fn progress(u: f64) -> (f64, f64) {
    let u = u.clamp(0.0, 1.0);
    let s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
    let ds = 30.0 * u * u * (1.0 - u) * (1.0 - u);
    (s, ds)
}

/// The height fraction `h(u)` (apex 1 at `u = 0.5`) and `dh/du`.
pub fn height(u: f64) -> (f64, f64) {
    let u = u.clamp(0.0, 1.0);
    let w = u * (1.0 - u);
    (64.0 * w * w * w, 192.0 * w * w * (1.0 - 2.0 * u))
}

/// A planted foot's 3D pose (its sole on the ground, `z = 0`).
pub fn planted(foot: &Isometry2<f64>) -> Isometry3<f64> {
    let t = foot.translation.vector;
    Isometry3::from_parts(
        Translation3::new(t.x, t.y, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), foot.rotation.angle()),
    )
}

/// The swing foot from `from` to `to`, with apex `lift` mm, over `duration` s, at phase `u`:
/// its yaw (as a rotation), its sole centre's position, its linear velocity (mm/s) and its
/// yaw rate (rad/s).
pub struct SwingState {
    /// The sole's yaw.
    pub yaw: UnitComplex<f64>,
    /// The sole centre, mm.
    pub pos: Vector3<f64>,
    /// The sole centre's velocity, mm/s.
    pub vel: Vector3<f64>,
    /// The yaw rate, rad/s.
    pub yaw_rate: f64,
}

/// See [`SwingState`].
pub fn swing(
    from: &Isometry2<f64>,
    to: &Isometry2<f64>,
    lift: f64,
    duration: f64,
    u: f64,
) -> SwingState {
    let (s, ds) = progress(u);
    let (h, dh) = height(u);
    let a = from.translation.vector;
    let d = to.translation.vector - a;
    let turn = from.rotation.angle_to(&to.rotation);
    let xy = a + d * s;
    let rate = ds / duration;
    SwingState {
        yaw: from.rotation * UnitComplex::new(turn * s),
        pos: Vector3::new(xy.x, xy.y, lift * h),
        vel: Vector3::new(d.x * rate, d.y * rate, lift * dh / duration),
        yaw_rate: turn * rate,
    }
}

impl SwingState {
    /// The 3D pose: the sole centre, level, at its yaw.
    pub fn pose(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(self.pos),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.yaw.angle()),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn profile_ends_at_rest_and_peaks_at_the_lift() {
        assert_eq!(progress(0.0), (0.0, 0.0));
        assert_eq!(progress(1.0), (1.0, 0.0));
        assert_eq!(height(0.0), (0.0, 0.0));
        assert_eq!(height(1.0), (0.0, 0.0));
        assert_eq!(height(0.5).0, 1.0);
        for i in 0..=1000 {
            assert!(height(f64::from(i) / 1000.0).0 <= 1.0);
        }
    }

    /// The analytic velocity is the derivative of the path.
    #[test]
    fn velocity_is_the_paths_derivative() {
        let from = Isometry2::new(Vector2::new(-30.0, 50.0), 0.1);
        let to = Isometry2::new(Vector2::new(60.0, 90.0), 0.5);
        let (d, h) = (0.25, 1e-7);
        for i in 1..100 {
            let u = f64::from(i) / 100.0;
            let mid = swing(&from, &to, 17.0, d, u);
            let lo = swing(&from, &to, 17.0, d, u - h / d);
            let hi = swing(&from, &to, 17.0, d, u + h / d);
            let fd = (hi.pos - lo.pos) / (2.0 * h);
            assert!((fd - mid.vel).norm() < 1e-4, "{u}: {fd} {}", mid.vel);
            let fd_yaw = lo.yaw.angle_to(&hi.yaw) / (2.0 * h);
            assert!((fd_yaw - mid.yaw_rate).abs() < 1e-6);
        }
        let end = swing(&from, &to, 17.0, d, 1.0);
        assert!((end.pos.xy() - to.translation.vector).norm() < 1e-12 && end.pos.z == 0.0);
        assert!((end.yaw.angle() - 0.5).abs() < 1e-12);
    }
}
