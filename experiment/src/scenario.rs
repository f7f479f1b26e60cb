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
use shortest::Shortest;
use toml::Spanned;

use crate::report::{MetricSpec, PaperFigures};
use drl_controller::ControllerModel;
use nao_plant::Task;
use plant_fmu::PlantModel;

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
    pub params: Params,
    /// The paper's figures for this scheme, shown beside ours.
    #[serde(default)]
    pub paper: PaperFigures,
}

impl SchemeSpec {
    /// The source the runner sets: the scheme's, else the task's own.
    pub fn source_for(&self, task: Task) -> String {
        self.source.clone().unwrap_or_else(|| {
            match task {
                Task::Kicking => "kicking-hq",
                Task::Dribbling => "dribbling",
                Task::MountainCar3d => "none",
            }
            .into()
        })
    }

    /// The controller's preset for this scheme (Tables 1 and 2): what each parameter its
    /// `params` do not name runs with.
    pub fn preset(&self, task: Task) -> Result<drl_controller::Settings, String> {
        use drl_controller::{parse, Settings, Source};
        Settings::preset(
            task,
            parse(&drl::Scheme::ALL, "scheme", &self.kind)?,
            parse(&Source::ALL, "source", &self.source_for(task))?,
        )
    }
}

/// A scenario file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Its name, in reports.
    pub name: String,
    /// kicking, dribbling or mountain-car-3d (both FMUs' `task`).
    pub task: Task,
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
    pub plant: Params,
    /// The schemes, in report order.
    #[serde(rename = "scheme")]
    pub schemes: Vec<SchemeSpec>,
}

/// Parameter values by FMU name, each with where its file wrote it.
pub type Params = BTreeMap<String, Spanned<Value>>;

/// Controller parameters the runner sets itself, per run.
const RUNNER_SET: [&str; 6] = [
    "task",
    "scheme",
    "source",
    "seed",
    "max_episodes",
    "policy_out",
];

/// An error at the line of `text` where `value` was written (no line for a value made by a
/// command, with no `text`).
fn at(text: Option<&str>, value: &Spanned<Value>, msg: String) -> anyhow::Error {
    match text {
        Some(text) => {
            let offset = value.span().start.min(text.len());
            anyhow::anyhow!("line {}: {msg}", text[..offset].matches('\n').count() + 1)
        }
        None => anyhow::anyhow!(msg),
    }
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
    if let Some(e) = &var.enumeration {
        return match value {
            Value::Text(item) if e.value_of(item).is_some() => Ok(()),
            _ => Err(format!(
                "{model} parameter \"{name}\" = {value:?} is not one of {}",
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
                "{model} parameter \"{name}\" = {} is outside [{}, {}]",
                Shortest(x),
                Shortest(lo),
                Shortest(hi)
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
        if s.episodes == 0 || s.runs == 0 || s.schemes.is_empty() {
            bail!("a scenario needs episodes > 0, runs > 0 and at least one [[scheme]]");
        }
        let mut names = std::collections::BTreeSet::new();
        for scheme in &s.schemes {
            if !names.insert(scheme.name.as_str()) {
                bail!("scheme \"{}\" appears twice", scheme.name);
            }
            drl_controller::parse(&drl::Scheme::ALL, "scheme", &scheme.kind)
                .map_err(|m| anyhow::anyhow!("scheme {}: {m}", scheme.name))?;
        }
        let plant = std::mem::take(&mut s.plant);
        s.set_plant(&plant, Some(text))?;
        for k in 0..s.schemes.len() {
            let params = std::mem::take(&mut s.schemes[k].params);
            s.set_scheme_params(k, &params, Some(text))?;
        }
        Ok(s)
    }

    /// Sets NaoPlant parameters over the scenario's own, each checked as a key of the file
    /// is. An error names its line in `text`, the file the values were read from, if any.
    pub fn set_plant(&mut self, params: &Params, text: Option<&str>) -> anyhow::Result<()> {
        let vars = PlantModel::variables();
        for (name, value) in params {
            if name == "task" || name == "seed" {
                return Err(at(
                    text,
                    value,
                    format!("[plant] {name} is set by the runner"),
                ));
            }
            check_param(&vars, "NaoPlant", name, value.get_ref())
                .map_err(|m| at(text, value, m))?;
            self.plant.insert(name.clone(), value.clone());
        }
        Ok(())
    }

    /// Sets DrlController parameters of scheme `k` over its own, checked likewise (a choice,
    /// such as `draws`, by its Enumeration item).
    pub fn set_scheme_params(
        &mut self,
        k: usize,
        params: &Params,
        text: Option<&str>,
    ) -> anyhow::Result<()> {
        let vars = ControllerModel::variables();
        let scheme = &mut self.schemes[k];
        for (name, value) in params {
            let fail = |m: String| at(text, value, format!("scheme {}: {m}", scheme.name));
            if RUNNER_SET.contains(&name.as_str()) {
                return Err(fail(format!("{name} is set by the runner")));
            }
            check_param(&vars, "DrlController", name, value.get_ref()).map_err(fail)?;
            scheme.params.insert(name.clone(), value.clone());
        }
        Ok(())
    }

    /// The position of the scheme called `name`, or an error listing the names there are.
    pub fn scheme_index(&self, name: &str) -> anyhow::Result<usize> {
        match self.schemes.iter().position(|s| s.name == name) {
            Some(k) => Ok(k),
            None => {
                let known: Vec<_> = self.schemes.iter().map(|s| s.name.as_str()).collect();
                bail!(
                    "no scheme \"{name}\" in {} (it has {})",
                    self.name,
                    known.join(", ")
                )
            }
        }
    }

    /// The schemes `--schemes` selects (all when empty), in scenario order.
    pub fn select(&self, names: &[String]) -> anyhow::Result<Vec<&SchemeSpec>> {
        for n in names {
            self.scheme_index(n)?;
        }
        Ok(self
            .schemes
            .iter()
            .filter(|s| names.is_empty() || names.contains(&s.name))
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

    /// Each edit of GOOD is refused with an error that holds each of the texts given.
    #[test]
    fn a_bad_key_names_its_line() {
        let cases: [(&str, &str, &[&str]); 6] = [
            ("dec = 29", "decay = 29", &["line 17", "\"decay\""]),
            ("noise = 0.01", "noise = \"loud\"", &["line 12", "noise"]),
            ("runs = 2", "runs = 2\nrunz = 3", &["line 6", "runz"]),
            ("kind = \"NeASh\"", "kind = \"Fancy\"", &["Fancy"]),
            ("dec = 29", "draws = 3", &["line 17", "synchronized"]),
            ("dec = 29", "draws = \"some\"", &["line 17", "authors"]),
        ];
        for (from, to, wanted) in cases {
            let bad = GOOD.replace(from, to);
            let e = format!("{:#}", Scenario::parse(&bad).unwrap_err());
            assert!(wanted.iter().all(|w| e.contains(w)), "{to}: {e}");
        }
    }

    /// A scenario turns a realism switch off and sets the walk's substeps by their own keys;
    /// there is no "keep" item or value to write.
    #[test]
    fn plant_switches_and_substeps_by_key() {
        let text = GOOD.replace(
            "noise = 0.01",
            "noise = 0.01\nlatency = \"off\"\nsubsteps = 2",
        );
        let s = Scenario::parse(&text).unwrap();
        assert_eq!(s.plant["latency"].get_ref(), &Value::Text("off".into()));
        assert_eq!(s.plant["substeps"].get_ref(), &Value::Int(2));
        for bad in ["latency = \"model\"", "substeps = 0", "noise = -1.0"] {
            let text = GOOD.replace("noise = 0.01", bad);
            assert!(Scenario::parse(&text).is_err(), "{bad}");
        }
    }

    /// The learner's choices are Enumerations a scenario names by item, never by a code.
    #[test]
    fn choice_parameters_by_name() {
        let text = GOOD.replace(
            "dec = 29",
            "dec = 29, draws = \"authors\", exploration = \"softmax\", \
             neash_exploit = \"exploration\", neash_spread = \"rho\", tau0 = 70.0, \
             random_ties = false, raw_trace_activations = true, paper_q0 = false, q0 = 5.0",
        );
        let s = Scenario::parse(&text).unwrap();
        let p = &s.schemes[0].params;
        assert_eq!(p["draws"].get_ref(), &Value::Text("authors".into()));
        let coded = GOOD.replace("dec = 29", "exploration = 1");
        let e = format!("{:#}", Scenario::parse(&coded).unwrap_err());
        assert!(e.contains("epsilon-greedy, softmax"), "{e}");
    }
}
