//! Scenario files: the plant, the schemes with their parameters, runs, episodes and the metric.
//!
//! Parameter tables hold FMU parameter names (`[plant]` for NaoPlant, a scheme's `params` for
//! DrlController), so the native run and the FMU run set exactly the same values. Every key is
//! checked against the models' variable tables when the file is read, and an error names the
//! line of the offending key or value.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{bail, Context};
use fmi2::{Model, VarType, Variable};
use serde::{Deserialize, Serialize};
use toml::Spanned;

use crate::report::{MetricSpec, PaperFigures};
use drl_controller::ControllerModel;
use nao_plant::PlantModel;

/// A parameter value as a scenario gives it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Value {
    /// A Boolean parameter.
    Bool(bool),
    /// An Integer parameter (or a Real written without a point).
    Int(i64),
    /// A Real parameter.
    Real(f64),
    /// A String parameter.
    Text(String),
}

/// One scheme of a scenario.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SchemeSpec {
    /// The name `--schemes` takes and summary.json prints.
    pub name: String,
    /// The controller's scheme: Ind, CoSh, NeASh, CRL or Src.
    pub kind: String,
    /// The source of knowledge (kicking-hq, kicking-lq, dribbling, linear, none).
    #[serde(default)]
    pub source: Option<String>,
    /// Controller parameters by FMU name.
    #[serde(default)]
    pub params: BTreeMap<String, Spanned<Value>>,
    /// The paper's figures for this scheme, shown beside ours.
    #[serde(default)]
    pub paper: PaperFigures,
}

/// A scenario file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Its name, in reports.
    pub name: String,
    /// kicking, dribbling or mountain-car-3d (both FMUs' `task`).
    pub task: String,
    /// Episodes per run.
    pub episodes: usize,
    /// Runs per scheme.
    pub runs: usize,
    /// Base seed; run k of every scheme sees the same plant seed.
    #[serde(default)]
    pub seed: u64,
    /// The performance figure, its window and threshold.
    pub metric: MetricSpec,
    /// Plant parameters by FMU name.
    #[serde(default)]
    pub plant: BTreeMap<String, Spanned<Value>>,
    /// The schemes, in report order.
    #[serde(rename = "scheme")]
    pub schemes: Vec<SchemeSpec>,
}

/// 1-based line of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// The parameter `name` of a model's variable table.
pub fn find_parameter<'a>(
    vars: &'a [Variable],
    model: &str,
    name: &str,
) -> Result<&'a Variable, String> {
    vars.iter()
        .find(|v| v.name == name && v.causality == fmi2::Causality::Parameter)
        .ok_or_else(|| format!("{model} has no parameter \"{name}\""))
}

/// Checks that `name = value` fits a parameter of `vars`, within its min and max.
fn check_param(vars: &[Variable], model: &str, name: &str, value: &Value) -> Result<(), String> {
    let var = find_parameter(vars, model, name)?;
    if let (Some(e), Value::Text(item)) = (&var.enumeration, value) {
        return match e.value_of(item) {
            Some(_) => Ok(()),
            None => Err(format!(
                "{model} parameter \"{name}\" \"{item}\" is not one of {}",
                e.items.join(", ")
            )),
        };
    }
    let x = match value {
        Value::Int(x) => Some(*x as f64),
        Value::Real(x) => Some(*x),
        _ => None,
    };
    if let Some(x) = x {
        let (lo, hi) = (var.min.unwrap_or(f64::MIN), var.max.unwrap_or(f64::MAX));
        if !(lo..=hi).contains(&x) {
            return Err(format!(
                "{model} parameter \"{name}\" = {x} is outside [{lo}, {hi}]"
            ));
        }
    }
    let fits = matches!(
        (var.var_type, value),
        (VarType::Real, Value::Real(_) | Value::Int(_))
            | (VarType::Integer, Value::Int(_))
            | (VarType::Boolean, Value::Bool(_))
            | (VarType::String, Value::Text(_))
    );
    if !fits {
        return Err(format!(
            "{model} parameter \"{name}\" is a {}, not {value:?}",
            var.var_type.name()
        ));
    }
    Ok(())
}

impl Scenario {
    /// Reads and checks a scenario file.
    pub fn load(path: &Path) -> anyhow::Result<Scenario> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading scenario {}", path.display()))?;
        Scenario::parse(&text).with_context(|| format!("scenario {}", path.display()))
    }

    /// Parses and checks scenario text.
    pub fn parse(text: &str) -> anyhow::Result<Scenario> {
        let mut s: Scenario = toml::from_str(text)?;
        let at = |span: std::ops::Range<usize>, msg: String| {
            anyhow::anyhow!("line {}: {msg}", line_of(text, span.start))
        };
        if !["kicking", "dribbling", "mountain-car-3d"].contains(&s.task.as_str()) {
            bail!(
                "task \"{}\" is not one of kicking, dribbling, mountain-car-3d",
                s.task
            );
        }
        if s.episodes == 0 || s.runs == 0 || s.schemes.is_empty() {
            bail!("a scenario needs episodes > 0, runs > 0 and at least one [[scheme]]");
        }
        let plant_vars = PlantModel::variables();
        for (name, value) in &s.plant {
            if name == "task" || name == "seed" {
                return Err(at(
                    value.span(),
                    format!("[plant] {name} is set by the runner"),
                ));
            }
            check_param(&plant_vars, "NaoPlant", name, value.get_ref())
                .map_err(|m| at(value.span(), m))?;
        }
        let controller_vars = ControllerModel::variables();
        let mut names = std::collections::BTreeSet::new();
        for scheme in &mut s.schemes {
            for (name, value) in &mut scheme.params {
                // A choice parameter (draws, exploration, ...) may be written by name.
                if let (Some(names), Value::Text(t)) =
                    (drl_controller::choice_names(name), value.get_ref())
                {
                    let code = drl_controller::choice_code(name, t).ok_or_else(|| {
                        at(
                            value.span(),
                            format!(
                                "scheme {}: {name} = \"{t}\" is not one of {}",
                                scheme.name,
                                names.join(", ")
                            ),
                        )
                    })?;
                    *value.get_mut() = Value::Int(code.into());
                }
            }
        }
        for scheme in &s.schemes {
            if !names.insert(scheme.name.as_str()) {
                bail!("scheme \"{}\" appears twice", scheme.name);
            }
            drl_controller::parse_scheme(&scheme.kind)
                .map_err(|m| anyhow::anyhow!("scheme {}: {m}", scheme.name))?;
            for (name, value) in &scheme.params {
                if [
                    "task",
                    "scheme",
                    "source",
                    "seed",
                    "max_episodes",
                    "policy_out",
                ]
                .contains(&name.as_str())
                {
                    return Err(at(
                        value.span(),
                        format!("scheme {}: {name} is set by the runner", scheme.name),
                    ));
                }
                check_param(&controller_vars, "DrlController", name, value.get_ref())
                    .map_err(|m| at(value.span(), format!("scheme {}: {m}", scheme.name)))?;
            }
        }
        Ok(s)
    }

    /// The schemes `--schemes` selects (all when empty), in scenario order.
    pub fn select(&self, names: &[String]) -> anyhow::Result<Vec<&SchemeSpec>> {
        if names.is_empty() {
            return Ok(self.schemes.iter().collect());
        }
        for n in names {
            if !self.schemes.iter().any(|s| &s.name == n) {
                let known: Vec<_> = self.schemes.iter().map(|s| s.name.as_str()).collect();
                bail!(
                    "no scheme \"{n}\" in {} (it has {})",
                    self.name,
                    known.join(", ")
                );
            }
        }
        Ok(self
            .schemes
            .iter()
            .filter(|s| names.contains(&s.name))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
name = "t"
task = "kicking"
episodes = 10
runs = 2
[metric]
name = "scored_goal_rate"
better = "higher"
threshold = 40.0
window = 5
[plant]
noise = 0.01
[[scheme]]
name = "A"
kind = "NeASh"
source = "kicking-hq"
params = { neash_rho = 25.0, dec = 29 }
"#;

    #[test]
    fn a_good_scenario_parses() {
        let s = Scenario::parse(GOOD).unwrap();
        assert_eq!(s.schemes[0].params["dec"].get_ref(), &Value::Int(29));
        assert_eq!(s.select(&["A".into()]).unwrap().len(), 1);
        assert!(s.select(&["B".into()]).is_err());
    }

    #[test]
    fn every_shipped_scenario_parses() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        let mut n = 0;
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml")
                && !crate::ablation::is_ablation(&path).unwrap()
            {
                Scenario::load(&path).unwrap();
                n += 1;
            }
        }
        assert!(n >= 4);
    }

    #[test]
    fn a_bad_key_names_its_line() {
        let bad = GOOD.replace("dec = 29", "decay = 29");
        let e = format!("{:#}", Scenario::parse(&bad).unwrap_err());
        assert!(e.contains("line 17") && e.contains("\"decay\""), "{e}");
        let bad = GOOD.replace("noise = 0.01", "noise = \"loud\"");
        let e = format!("{:#}", Scenario::parse(&bad).unwrap_err());
        assert!(e.contains("line 12") && e.contains("noise"), "{e}");
        let bad = GOOD.replace("runs = 2", "runs = 2\nrunz = 3");
        let e = format!("{:#}", Scenario::parse(&bad).unwrap_err());
        assert!(e.contains("runz") && e.contains("line 6"), "{e}");
        let bad = GOOD.replace("kind = \"NeASh\"", "kind = \"Fancy\"");
        assert!(Scenario::parse(&bad).is_err());
        let bad = GOOD.replace("dec = 29", "draws = 3");
        let e = format!("{:#}", Scenario::parse(&bad).unwrap_err());
        assert!(e.contains("line 17") && e.contains("outside [0, 2]"), "{e}");
        let bad = GOOD.replace("dec = 29", "draws = \"some\"");
        let e = format!("{:#}", Scenario::parse(&bad).unwrap_err());
        assert!(e.contains("line 17") && e.contains("authors"), "{e}");
    }

    /// The learner's choices as a scenario writes them: by name or by code.
    #[test]
    fn choice_parameters_by_name_or_code() {
        let text = GOOD.replace(
            "dec = 29",
            "dec = 29, draws = \"authors\", exploration = 1, neash_exploit = \"exploration\", \
             neash_spread = \"rho\", tau0 = 70.0, random_ties = false, \
             raw_trace_activations = true, paper_q0 = false, q0 = 5.0",
        );
        let s = Scenario::parse(&text).unwrap();
        let p = &s.schemes[0].params;
        let get = |k: &str| p[k].get_ref().clone();
        assert_eq!(get("draws"), Value::Int(2));
        assert_eq!(get("exploration"), Value::Int(1));
        assert_eq!(get("neash_exploit"), Value::Int(1));
        assert_eq!(get("neash_spread"), Value::Int(1));
        assert_eq!(get("random_ties"), Value::Bool(false));
    }
}
