//! The legs: the knee from the hip and the ankle, by two-link inverse kinematics.

use nalgebra::{Point3, Vector3};

/// The knee of a leg from `hip` to `ankle` with the given link lengths, bent toward `forward`
/// (the torso's x axis), in the plane of the leg and `forward`. A leg asked beyond its reach
/// stays straight along the hip-ankle line; one folded shorter than `|thigh - tibia|` folds
/// fully.
pub fn knee(
    hip: &Point3<f64>,
    ankle: &Point3<f64>,
    forward: &Vector3<f64>,
    thigh: f64,
    tibia: f64,
) -> Point3<f64> {
    let leg = ankle - hip;
    let d = leg.norm();
    if d.is_nan() || d <= 1e-9 {
        return hip + forward * thigh;
    }
    let u = leg / d;
    let d = d.min(thigh + tibia).max((thigh - tibia).abs());
    // Along the leg: a; off it, toward the front: h (law of cosines).
    let a = (thigh * thigh - tibia * tibia + d * d) / (2.0 * d);
    let h = (thigh * thigh - a * a).max(0.0).sqrt();
    let front = forward - u * forward.dot(&u);
    let n = front.try_normalize(1e-12).unwrap_or_else(|| {
        u.cross(&Vector3::y())
            .try_normalize(1e-12)
            .unwrap_or(Vector3::x())
    });
    hip + u * a + n * h
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Within reach, both links keep their lengths and the knee points forward.
        #[test]
        fn links_keep_their_lengths(ax in -80.0..80.0f64, ay in -80.0..80.0f64, az in -195.0..-120.0f64,
                                     yaw in -3.0..3.0f64) {
            let hip = Point3::new(10.0, -20.0, 230.0);
            let ankle = hip + Vector3::new(ax, ay, az);
            prop_assume!((ankle - hip).norm() < 202.9);
            let fwd = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
            let k = knee(&hip, &ankle, &fwd, 100.0, 102.9);
            prop_assert!(((k - hip).norm() - 100.0).abs() < 1e-9);
            prop_assert!(((ankle - k).norm() - 102.9).abs() < 1e-9);
            let mid = hip + (ankle - hip) * (100.0 / (100.0 + 102.9));
            prop_assert!((k - mid).dot(&fwd) >= -1e-9);
        }
    }

    #[test]
    fn out_of_reach_stays_straight() {
        let hip = Point3::new(0.0, 0.0, 300.0);
        let k = knee(&hip, &Point3::origin(), &Vector3::x(), 100.0, 102.9);
        assert!((k - Point3::new(0.0, 0.0, 200.0)).norm() < 1e-9);
    }
}
