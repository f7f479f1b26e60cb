//! The preset the plant's parameters start from: `task` and `model`, or the `config` string
//! that replaces them; and the public names of the choices.

use fmi2::items::{name, parse};
use fmi2::Values;

use crate::fmu::vr::*;
use nao_plant::{DribblingModel, KickModel, MountainCarParams, PlantConfig, Task, TaskConfig};

/// The names of `model`'s items: the 2D readings (kicking's, then dribbling's not already
/// named), then `nao-3d`, which came after them, so that no item's number moved when it came.
pub(crate) fn model_items() -> Vec<String> {
    let kick = KickModel::ALL.iter().map(|m| (name(m), m.is_3d()));
    let dribble = DribblingModel::ALL.iter().map(|m| (name(m), m.is_3d()));
    let all: Vec<(String, bool)> = kick.chain(dribble).collect();
    let mut names: Vec<String> = Vec::new();
    let in_order = all
        .iter()
        .filter(|(_, d3)| !d3)
        .chain(all.iter().filter(|(_, d3)| *d3));
    for (n, _) in in_order {
        if !names.contains(n) {
            names.push(n.clone());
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

#[cfg(test)]
mod tests {
    /// An SSP file or a master that set `model` by number keeps its reading: the items
    /// numbered before `nao-3d` came keep their numbers (1 eq2, 2 authors-2d, 3 eq6).
    #[test]
    fn no_model_number_moved_when_nao_3d_came() {
        assert_eq!(
            super::model_items(),
            ["eq2", "authors-2d", "eq6", "nao-3d"].map(String::from)
        );
    }
}
