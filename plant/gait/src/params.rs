//! The walk's constants ([`GaitParams`]) and their check ([`GaitParams::validate`]).
//!
//! Lengths in mm, times in s, angles in rad. Each field's doc names the source of its default.
//! "B-Human 2013" is the B-Human Code Release 2013 (its 3D-LIPM walk, Graf & Röfer 2010), file
//! `Config/walkingEngine.cfg`; "Aldebaran links" is Aldebaran's NAO documentation, "H25 - Links"
//! (V3.3 and later bodies, the same for V4 to V6).

use serde::{Deserialize, Serialize};

/// A parameter that [`GaitParams::validate`] refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GaitError {
    /// A parameter is NaN or infinite.
    #[error("gait parameter {name} is not finite ({value})")]
    NonFinite {
        /// The field's name, as in the TOML (`max_step[1]` for an array element).
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A parameter lies outside its admissible range.
    #[error("gait parameter {name} = {value} is outside [{min}, {max}]")]
    OutOfRange {
        /// The field's name, as in the TOML (`max_step[1]` for an array element).
        name: &'static str,
        /// Its value.
        value: f64,
        /// Smallest admissible value.
        min: f64,
        /// Largest admissible value.
        max: f64,
    },
}

/// The walking engine's constants: timing, the pendulum, NAO's leg geometry and the step limits.
///
/// A step's sizes are those of B-Human 2013's step: `x` is how far the swing foot lands ahead
/// of the support foot (the body's advance in one step); `y` and `turn` are the outer foot's
/// opening beyond the side-by-side stance, taken by the outer foot's step only (the inner foot
/// then closes back to the stance), so they are the body's motion in two steps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaitParams {
    /// Duration of one single-support phase in s (half a walk cycle); the start and the stop
    /// (double support) take as long. Default 0.25 s: B-Human Code Release 2025's NAO V6 walk
    /// and rUNSWift 2022's `Walk2014Generator` (B-Human 2013: `walkStepDuration` 525 ms a cycle).
    pub step_duration: f64,
    /// Height of the pendulum (the CoM) above the ground in mm, constant while walking.
    /// B-Human 2013: `walkHeight` 262 mm (and `standComPosition` z 262).
    pub pendulum_height: f64,
    /// Gravity in mm/s^2. B-Human 2013's `WalkingEngine.cpp`: 9806.65 (standard gravity).
    pub gravity: f64,
    /// Lateral offset of each hip joint from the torso's centre line in mm, and half the
    /// side-by-side stance width. Aldebaran links: `HipOffsetY` 50 mm; B-Human 2013 stands with
    /// the CoM 50 mm beside each foot (`standComPosition` y 50).
    pub hip_offset_y: f64,
    /// Height of NAO's torso frame above the hip joints in mm. Aldebaran links: `HipOffsetZ` 85.
    pub hip_offset_z: f64,
    /// Height of the hip joints above the ground while walking in mm (the torso upright above
    /// the CoM). rUNSWift 2022 (`Walk2014Generator`, `hiph` 0.23 m) and HULKs 2024
    /// (`walking_engine`, 0.23 m); straight legs would give 248 mm.
    pub hip_height: f64,
    /// Thigh length, hip to knee, in mm. Aldebaran links: `ThighLength` 100.
    pub thigh: f64,
    /// Tibia length, knee to ankle, in mm. Aldebaran links: `TibiaLength` 102.90.
    pub tibia: f64,
    /// Height of the ankle joint above the sole in mm. Aldebaran links: `FootHeight` 45.19
    /// (V3.3 and later).
    pub foot_height: f64,
    /// How far the sole's centre lies ahead of the ankle in mm. SimRobot's NAO V6 model
    /// (B-Human's `NaoV6H25.rsi3`): the foot's 150 x 75 mm box is centred 20 mm forward.
    pub sole_forward: f64,
    /// Sole length in mm. SimRobot's NAO V6 foot box: 150 mm.
    pub sole_length: f64,
    /// Sole width in mm. SimRobot's NAO V6 foot box: 75 mm.
    pub sole_width: f64,
    /// Apex height of the swing foot's sole above the ground in mm. B-Human 2013:
    /// `walkLiftOffset` z 17 mm.
    pub foot_lift: f64,
    /// Largest step `[x mm, y mm, turn rad]` (forward; the outer foot's side and turn
    /// opening). B-Human 2013: `speedMax` x 120 mm a cycle (60 mm a step), y 50 mm, rotation
    /// 0.5 rad. At 0.25 s steps: 240 mm/s, 100 mm/s, 1 rad/s.
    pub max_step: [f64; 3],
    /// Largest backward step in mm (a positive number). B-Human 2013: `speedMaxBackwards`
    /// 80 mm a cycle, 40 mm a step.
    pub max_step_backward: f64,
    /// Largest change of the step `[x mm, y mm, turn rad]` from one step to the next: the
    /// acceleration limit. x: B-Human Code Release 2025's V6 walk accelerates by 75 mm/s a
    /// step, 18.75 mm at 0.25 s; y and turn: B-Human 2013 `speedMaxChange` y 20 mm, rotation
    /// 0.1 rad.
    pub max_step_change: [f64; 3],
}

impl Default for GaitParams {
    fn default() -> Self {
        Self {
            step_duration: 0.25,
            pendulum_height: 262.0,
            gravity: 9806.65,
            hip_offset_y: 50.0,
            hip_offset_z: 85.0,
            hip_height: 230.0,
            thigh: 100.0,
            tibia: 102.9,
            foot_height: 45.19,
            sole_forward: 20.0,
            sole_length: 150.0,
            sole_width: 75.0,
            foot_lift: 17.0,
            max_step: [60.0, 50.0, 0.5],
            max_step_backward: 40.0,
            max_step_change: [18.75, 20.0, 0.1],
        }
    }
}

/// Checks that `value` is finite and inside `[min, max]`.
fn check(name: &'static str, value: f64, min: f64, max: f64) -> Result<(), GaitError> {
    if !value.is_finite() {
        return Err(GaitError::NonFinite { name, value });
    }
    if value < min || value > max {
        return Err(GaitError::OutOfRange {
            name,
            value,
            min,
            max,
        });
    }
    Ok(())
}

impl GaitParams {
    /// Refuses a NaN, an infinity or a value outside its range, naming the parameter. The
    /// ranges keep the closed forms well conditioned (a step of at least 50 ms, a pendulum of
    /// at least 50 mm) and the legs able to reach: the hips stand above the lifted swing ankle
    /// and no higher than the straight leg.
    pub fn validate(&self) -> Result<(), GaitError> {
        let pi = std::f64::consts::PI;
        let checks: [(&'static str, f64, f64, f64); 20] = [
            ("step_duration", self.step_duration, 0.05, 2.0),
            ("pendulum_height", self.pendulum_height, 50.0, 2000.0),
            ("gravity", self.gravity, 100.0, 1e5),
            ("hip_offset_y", self.hip_offset_y, 1.0, 500.0),
            ("hip_offset_z", self.hip_offset_z, 0.0, 1000.0),
            ("thigh", self.thigh, 1.0, 1000.0),
            ("tibia", self.tibia, 1.0, 1000.0),
            ("foot_height", self.foot_height, 0.0, 500.0),
            ("sole_forward", self.sole_forward, -500.0, 500.0),
            ("sole_length", self.sole_length, 1.0, 1000.0),
            ("sole_width", self.sole_width, 1.0, 1000.0),
            ("foot_lift", self.foot_lift, 0.0, 500.0),
            ("max_step[0]", self.max_step[0], 0.0, 1000.0),
            ("max_step[1]", self.max_step[1], 0.0, 1000.0),
            ("max_step[2]", self.max_step[2], 0.0, pi),
            ("max_step_backward", self.max_step_backward, 0.0, 1000.0),
            ("max_step_change[0]", self.max_step_change[0], 1e-3, 1000.0),
            ("max_step_change[1]", self.max_step_change[1], 1e-3, 1000.0),
            ("max_step_change[2]", self.max_step_change[2], 1e-4, pi),
            ("hip_height", self.hip_height, 1.0, 5000.0),
        ];
        for (name, value, min, max) in checks {
            check(name, value, min, max)?;
        }
        // The swing ankle at the foot's apex stays below the hip, and the planted leg can
        // reach the ground.
        check(
            "hip_height",
            self.hip_height,
            self.foot_height + self.foot_lift + 1.0,
            self.foot_height + self.thigh + self.tibia,
        )
    }

    /// The mean walk velocity `[vx mm/s, vy mm/s, vtheta rad/s]` that a held command `v`
    /// reaches: `v` clamped to the step limits (a step of `x` each `step_duration`; `y` and
    /// `turn` once in two steps). Non-finite components count as 0.
    pub fn clamp_velocity(&self, v: [f64; 3]) -> [f64; 3] {
        let t = self.step_duration;
        let r = crate::steps::clamp_request(crate::steps::wanted_request(v, t), self);
        [r[0] / t, r[1] / (2.0 * t), r[2] / (2.0 * t)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        assert_eq!(GaitParams::default().validate(), Ok(()));
    }

    /// Every field, set to NaN, to minus one and to an absurd size, is refused by name.
    #[test]
    fn validate_names_each_bad_parameter() {
        type Field = fn(&mut GaitParams) -> &mut f64;
        let fields: [(&str, Field); 20] = [
            ("step_duration", |p| &mut p.step_duration),
            ("pendulum_height", |p| &mut p.pendulum_height),
            ("gravity", |p| &mut p.gravity),
            ("hip_offset_y", |p| &mut p.hip_offset_y),
            ("hip_offset_z", |p| &mut p.hip_offset_z),
            ("hip_height", |p| &mut p.hip_height),
            ("thigh", |p| &mut p.thigh),
            ("tibia", |p| &mut p.tibia),
            ("foot_height", |p| &mut p.foot_height),
            ("sole_forward", |p| &mut p.sole_forward),
            ("sole_length", |p| &mut p.sole_length),
            ("sole_width", |p| &mut p.sole_width),
            ("foot_lift", |p| &mut p.foot_lift),
            ("max_step[0]", |p| &mut p.max_step[0]),
            ("max_step[1]", |p| &mut p.max_step[1]),
            ("max_step[2]", |p| &mut p.max_step[2]),
            ("max_step_backward", |p| &mut p.max_step_backward),
            ("max_step_change[0]", |p| &mut p.max_step_change[0]),
            ("max_step_change[1]", |p| &mut p.max_step_change[1]),
            ("max_step_change[2]", |p| &mut p.max_step_change[2]),
        ];
        for (name, field) in fields {
            for bad in [f64::NAN, f64::INFINITY, -1e7, 1e7] {
                let mut p = GaitParams::default();
                *field(&mut p) = bad;
                let err = p.validate().expect_err(name);
                let (got, value) = match err {
                    GaitError::NonFinite { name, value } => (name, value),
                    GaitError::OutOfRange { name, value, .. } => (name, value),
                };
                assert_eq!(got, name, "{err}");
                assert!(err.to_string().contains(name), "{err}");
                assert_eq!(value.to_bits(), bad.to_bits(), "{err}");
            }
        }
        // The issue's examples: a step period of 0, a negative height.
        let p = GaitParams {
            step_duration: 0.0,
            ..GaitParams::default()
        };
        let msg = p.validate().unwrap_err().to_string();
        assert!(
            msg.contains("step_duration = 0 is outside [0.05, 2]"),
            "{msg}"
        );
        let p = GaitParams {
            pendulum_height: -262.0,
            ..GaitParams::default()
        };
        assert!(matches!(
            p.validate(),
            Err(GaitError::OutOfRange {
                name: "pendulum_height",
                ..
            })
        ));
    }

    #[test]
    fn hips_must_reach_the_ground_and_clear_the_lifted_foot() {
        let mut p = GaitParams {
            hip_height: 249.0, // above the straight leg, 248.09
            ..GaitParams::default()
        };
        assert!(matches!(
            p.validate(),
            Err(GaitError::OutOfRange {
                name: "hip_height",
                ..
            })
        ));
        p.hip_height = 60.0; // below the lifted ankle, 62.19
        assert!(matches!(
            p.validate(),
            Err(GaitError::OutOfRange {
                name: "hip_height",
                ..
            })
        ));
    }

    #[test]
    fn clamped_velocity_follows_the_step_limits() {
        let p = GaitParams::default();
        assert_eq!(p.clamp_velocity([1e4, -1e4, 1e4]), [240.0, -100.0, 1.0]);
        assert_eq!(p.clamp_velocity([-1e4, 0.0, -1e4]), [-160.0, 0.0, -1.0]);
        assert_eq!(p.clamp_velocity([120.0, f64::NAN, 0.2]), [120.0, 0.0, 0.2]);
    }

    #[test]
    fn toml_style_defaults_fill_missing_fields_and_unknown_ones_are_refused() {
        let p: GaitParams = serde_json::from_str(r#"{"step_duration": 0.3}"#).unwrap();
        assert_eq!(p.step_duration, 0.3);
        assert_eq!(p.thigh, 100.0);
        assert!(serde_json::from_str::<GaitParams>(r#"{"stepduration": 0.3}"#).is_err());
    }
}
