//! The preset the plant's parameters start from: `task` and `model`, or the `config` string
//! that replaces them; and the public names of the choices.

use fmi2::items::{name, parse};
use fmi2::Values;

use crate::fmu::vr::*;
use nao_plant::{DribblingModel, KickModel, MountainCarParams, PlantConfig, Task, TaskConfig};

/// The names of `model`'s items: the kicking models, then the dribbling ones not already
/// named.
pub(crate) fn model_items() -> Vec<String> {
    let mut names: Vec<String> = KickModel::ALL.iter().map(name).collect();
    for n in DribblingModel::ALL.iter().map(name) {
        if !names.contains(&n) {
            names.push(n);
        }
    }
    names
}

/// The preset `task` and `model` choose, replaced by the `config` string when there is one.
fn preset(v: &Values) -> Result<PlantConfig, String> {
    let task = parse(&Task::ALL, "task", v.item(TASK))?;
    let model = crate::params::variable("model")
        .and_then(|var| v.given(&var))
        .map(|_| v.item(MODEL));
    let text = v.string(CONFIG);
    if !text.trim().is_empty() {
        if let Some(m) = model {
            return Err(format!(
                "parameter model = \"{m}\" beside a config string: the config replaces the \
                 model's preset; give one of them"
            ));
        }
        let config: PlantConfig =
            toml::from_str(text).map_err(|e| format!("parameter config: {e}"))?;
        if config.task.task() != task {
            return Err(format!(
                "parameter task = \"{}\" but the config string's task is {}",
                name(&task),
                name(&config.task.task())
            ));
        }
        return Ok(config);
    }
    let unknown = |e: String| format!("parameter {e}: the {} models", name(&task));
    Ok(match task {
        Task::Kicking => {
            let m = match model {
                Some(m) => parse(&KickModel::ALL, "model", m).map_err(unknown)?,
                None => KickModel::default(),
            };
            PlantConfig::kicking(m)
        }
        Task::Dribbling => {
            let m = match model {
                Some(m) => parse(&DribblingModel::ALL, "model", m).map_err(unknown)?,
                None => DribblingModel::default(),
            };
            PlantConfig::dribbling(m)
        }
        Task::MountainCar3d if model.is_some() => {
            return Err(format!(
                "parameter model \"{}\": the mountain-car-3d task has no models",
                model.unwrap_or_default()
            ))
        }
        Task::MountainCar3d => {
            PlantConfig::with_task(TaskConfig::MountainCar3d(MountainCarParams::default()))
        }
    })
}

/// The configuration the parameters in `v` describe, in the order of the module doc.
pub(crate) fn read_config(v: &Values) -> Result<PlantConfig, String> {
    let mut config = preset(v)?;
    crate::params::apply(v, &mut config)?;
    config
        .validate()
        .map_err(|e| format!("configuration: {e}"))?;
    Ok(config)
}
