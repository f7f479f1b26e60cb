//! The named readings of the soccer tasks as the FMU's parameters give them: a `model` that
//! picks the preset of a task (the authors' 2D simulator, or the paper's equations), and one
//! switch per behaviour, so an ablation can turn one behaviour of a model to the other
//! reading. An empty switch keeps the model's choice; a negative number likewise.

use serde::de::DeserializeOwned;

use crate::config::{PlantConfig, TaskConfig};
use crate::tasks::{DribblingModel, KickModel};

/// The reading a set of parameters asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct Readings<'a> {
    /// `model`: "" (keep the configuration's), a [`KickModel`] or a [`DribblingModel`] name.
    pub model: &'a str,
    /// `push_reference`: "bearing" or "ball-direction" ([`crate::PushReference`]).
    pub push_reference: &'a str,
    /// `speed_noise`: "absolute" or "scaled" ([`crate::SpeedNoise`]).
    pub speed_noise: &'a str,
    /// `push_heading`: "contact" or "period-start" ([`crate::PushHeading`]).
    pub push_heading: &'a str,
    /// `perception`: "per-component" or "shared" ([`crate::PerceptionNoise`]).
    pub perception: &'a str,
    /// `ends` (kicking): "eq2" or "authors" ([`crate::KickEnds`]).
    pub ends: &'a str,
    /// `end_signal`: "semantic" or "bootstrap" ([`crate::EndSignal`]).
    pub end_signal: &'a str,
    /// `roll_out` (kicking): "instant", "real-time" or "per-period" ([`crate::RollOut`]).
    pub roll_out: &'a str,
    /// `roll_speed` (kicking): "linear" or "energy" ([`crate::RollSpeed`]).
    pub roll_speed: &'a str,
    /// `goal_test` (kicking): "crossing" or "past-line" ([`crate::GoalTest`]).
    pub goal_test: &'a str,
    /// `reward`: kicking "eq2" or "authors" ([`crate::KickReward`]); dribbling "eq6" or
    /// "graded" ([`crate::DribbleReward`]).
    pub reward: &'a str,
    /// `goal_half_width` in mm (kicking; negative: the model's).
    pub goal_half_width: f64,
    /// `start_phi_min` in deg (kicking; negative: the model's).
    pub start_phi_min: f64,
    /// `failure_penalty` in reward units (negative: the model's).
    pub failure_penalty: f64,
    /// `substeps`: walk substeps per control period (0: the model's, or the configuration's).
    pub substeps: i32,
}

impl Default for Readings<'_> {
    /// Every switch empty, every number negative: the configuration as it is.
    fn default() -> Self {
        Self {
            model: "",
            push_reference: "",
            speed_noise: "",
            push_heading: "",
            perception: "",
            ends: "",
            end_signal: "",
            roll_out: "",
            roll_speed: "",
            goal_test: "",
            reward: "",
            goal_half_width: -1.0,
            start_phi_min: -1.0,
            failure_penalty: -1.0,
            substeps: 0,
        }
    }
}

/// A switch's value, or None when empty.
fn choice<T: DeserializeOwned>(name: &str, text: &str) -> Result<Option<T>, String> {
    if text.is_empty() {
        return Ok(None);
    }
    serde_json::from_value(serde_json::Value::String(text.into()))
        .map(Some)
        .map_err(|e| format!("parameter {name}: {e}"))
}

fn set<T>(target: &mut T, value: Option<T>) {
    if let Some(v) = value {
        *target = v;
    }
}

fn set_real(target: &mut f64, value: f64) {
    if value >= 0.0 {
        *target = value;
    }
}

impl Readings<'_> {
    /// Applies the model, then the switches, to `config`'s task.
    pub fn apply(&self, config: &mut PlantConfig) -> Result<(), String> {
        self.apply_task(config)?;
        match self.substeps {
            0 => {}
            n if n > 0 => config.walk.substeps = n as u32,
            n => return Err(format!("parameter substeps = {n} is negative")),
        }
        config.validate().map_err(|e| format!("configuration: {e}"))
    }

    /// The soccer switches shared by kicking and dribbling.
    fn apply_soccer(&self, s: &mut crate::SoccerParams) -> Result<(), String> {
        set(
            &mut s.push_reference,
            choice("push_reference", self.push_reference)?,
        );
        set(&mut s.speed_noise, choice("speed_noise", self.speed_noise)?);
        set(
            &mut s.push_heading,
            choice("push_heading", self.push_heading)?,
        );
        set(&mut s.perception, choice("perception", self.perception)?);
        Ok(())
    }

    fn apply_task(&self, config: &mut PlantConfig) -> Result<(), String> {
        let unknown = |task: &str, names: &str| {
            format!(
                "parameter model: \"{}\" is not a {task} model ({names})",
                self.model
            )
        };
        match &mut config.task {
            TaskConfig::Kicking(k) => {
                if !self.model.is_empty() {
                    let m = KickModel::from_name(self.model)
                        .ok_or_else(|| unknown("kicking", "eq2, authors-2d"))?;
                    let preset = PlantConfig::kicking(m);
                    *k = m.params();
                    config.field = preset.field;
                    config.walk.substeps = preset.walk.substeps;
                }
                self.apply_soccer(&mut k.soccer)?;
                set(&mut k.ends, choice("ends", self.ends)?);
                set(&mut k.end_signal, choice("end_signal", self.end_signal)?);
                set(&mut k.roll_out, choice("roll_out", self.roll_out)?);
                set(&mut k.roll_speed, choice("roll_speed", self.roll_speed)?);
                set(&mut k.goal_test, choice("goal_test", self.goal_test)?);
                set(&mut k.reward, choice("reward", self.reward)?);
                set_real(&mut config.field.goal_half_width, self.goal_half_width);
                set_real(&mut k.start_phi_min, self.start_phi_min);
                set_real(&mut k.failure_penalty, self.failure_penalty);
            }
            TaskConfig::Dribbling(d) => {
                if !self.model.is_empty() {
                    *d = DribblingModel::from_name(self.model)
                        .ok_or_else(|| unknown("dribbling", "eq6, authors-2d"))?
                        .params();
                }
                self.apply_soccer(&mut d.soccer)?;
                set(&mut d.end_signal, choice("end_signal", self.end_signal)?);
                set(&mut d.reward, choice("reward", self.reward)?);
                set_real(&mut d.failure_penalty, self.failure_penalty);
                let kicking_only = [
                    ("ends", self.ends),
                    ("roll_out", self.roll_out),
                    ("roll_speed", self.roll_speed),
                    ("goal_test", self.goal_test),
                ];
                for (name, given) in kicking_only {
                    if !given.is_empty() {
                        return Err(format!("parameter {name} applies to kicking only"));
                    }
                }
            }
            TaskConfig::MountainCar3d(_) if *self != Readings::default() => {
                return Err(
                    "the soccer readings and substeps do not apply to the mountain car".into(),
                );
            }
            TaskConfig::MountainCar3d(_) => {}
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{EndSignal, KickingParams, PushReference, RollOut};

    fn kicking(r: Readings<'_>) -> Result<PlantConfig, String> {
        let mut c = PlantConfig::default();
        r.apply(&mut c).map(|()| c)
    }

    #[test]
    fn model_then_one_switch_back() {
        let c = kicking(Readings {
            model: "authors-2d",
            ..Readings::default()
        })
        .unwrap();
        let TaskConfig::Kicking(k) = c.task else {
            panic!()
        };
        assert_eq!(k, KickModel::Authors2d.params());
        assert_eq!(c.field.goal_half_width, 1500.0);
        let c = kicking(Readings {
            model: "authors-2d",
            push_reference: "bearing",
            goal_half_width: 750.0,
            ..Readings::default()
        })
        .unwrap();
        let TaskConfig::Kicking(k) = c.task else {
            panic!()
        };
        assert_eq!(k.soccer.push_reference, PushReference::Bearing);
        assert_eq!(
            (k.roll_out, k.end_signal),
            (RollOut::PerPeriod, EndSignal::Bootstrap)
        );
        assert_eq!(c.field.goal_half_width, 750.0);
        // No model: the configuration's reading (eq2 by default).
        let c = kicking(Readings::default()).unwrap();
        assert_eq!(c.task, TaskConfig::Kicking(KickingParams::default()));
    }

    #[test]
    fn bad_names_say_what_is_allowed() {
        let e = kicking(Readings {
            model: "authors",
            ..Readings::default()
        })
        .unwrap_err();
        assert!(e.contains("eq2, authors-2d"), "{e}");
        let e = kicking(Readings {
            roll_out: "slow",
            ..Readings::default()
        })
        .unwrap_err();
        assert!(e.contains("roll_out") && e.contains("real-time"), "{e}");
    }
}
