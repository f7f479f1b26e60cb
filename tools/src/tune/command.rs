//! The `naodrl tune` command: the scenario's dimensions, the objective (each candidate one
//! run of the scheme, here or on a Slurm allocation), and the tuned scenario file.

use anyhow::{bail, Context};
use drl_controller::ControllerModel;
use fmi2::{Model, Start, VarType};

use super::srun::{Batch, Launcher};
use super::{climb, Climb, Dimension, Score, StepKind, TuneArgs};
use crate::cli::Via;
use experiment::report::Summary;
use experiment::runner::{self, Plan};
use experiment::scenario::{find_parameter, Params, Scenario, Value};

/// The dimension of a controller parameter: its current value in the scheme (else the
/// scheme's preset, what the FMU runs with when it is not set), its bounds from the variable
/// table, and how it steps.
fn dimension(scenario: &Scenario, scheme: usize, name: &str) -> anyhow::Result<Dimension> {
    let vars = ControllerModel::variables();
    let var = find_parameter(&vars, "DrlController", name).map_err(anyhow::Error::msg)?;
    if var.enumeration.is_some() {
        bail!("parameter \"{name}\" is an Enumeration; only numbers can be climbed");
    }
    if !matches!(var.var_type, VarType::Real | VarType::Integer) {
        bail!(
            "parameter \"{name}\" is a {}; only numbers can be climbed",
            var.var_type.name()
        );
    }
    let given = scenario.schemes[scheme]
        .params
        .get(name)
        .map(|v| v.get_ref());
    let spec = &scenario.schemes[scheme];
    let preset = spec.preset(scenario.task).map_err(anyhow::Error::msg)?;
    let start = match (given, drl_controller::value_of(name, &preset)) {
        (Some(Value::Real(r)), _) => *r,
        (Some(Value::Int(i)), _) => *i as f64,
        (None, Some(Start::Real(r))) => r,
        (None, Some(Start::Integer(i))) => f64::from(i),
        _ => bail!("parameter \"{name}\" has no numeric value to start from"),
    };
    let (min, max) = (var.min.unwrap_or(f64::MIN), var.max.unwrap_or(f64::MAX));
    let unit_interval = min >= 0.0 && max <= 1.0;
    if !unit_interval && start == 0.0 {
        bail!("parameter \"{name}\" starts at 0, where a relative step cannot move");
    }
    Ok(Dimension {
        name: name.to_owned(),
        start,
        step: if unit_interval { 0.1 } else { 0.25 },
        kind: if unit_interval {
            StepKind::Absolute
        } else {
            StepKind::Relative
        },
        min,
        max,
        integer: var.var_type == VarType::Integer,
    })
}

/// The scenario with scheme `scheme`'s parameters set to `values`, checked as a file's keys
/// are (a climbed value outside the variable's bounds is an error, not a silent clamp).
fn with_values(
    base: &Scenario,
    scheme: usize,
    dims: &[Dimension],
    values: &[f64],
) -> anyhow::Result<Scenario> {
    let params: Params = dims
        .iter()
        .zip(values)
        .map(|(d, &v)| {
            let value = if d.integer {
                Value::Int(v as i64)
            } else {
                Value::Real(v)
            };
            (d.name.clone(), toml::Spanned::new(0..0, value))
        })
        .collect();
    let mut s = base.clone();
    s.set_scheme_params(scheme, &params, None)
        .context("a tuned value")?;
    Ok(s)
}

/// One line of the log: the point and its score.
fn describe(dims: &[Dimension], values: &[f64], s: &Score) -> String {
    let point: Vec<String> = dims
        .iter()
        .zip(values)
        .map(|(d, v)| format!("{}={v:.4}", d.name))
        .collect();
    let ttt = s
        .time_to_threshold
        .map_or("-".to_owned(), |t| format!("{t:.0}"));
    format!(
        "{}  final {:.2} ± {:.2}  time-to-threshold {ttt} ({} runs reach it)",
        point.join(" "),
        s.mean,
        s.se,
        s.reaching
    )
}

/// `naodrl tune`: climbs, prints every evaluation, writes the tuned scenario and prints its
/// path.
pub fn tune(args: &TuneArgs) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&args.scenario)
        .with_context(|| format!("reading {}", args.scenario.display()))?;
    let scenario =
        Scenario::parse(&text).with_context(|| format!("scenario {}", args.scenario.display()))?;
    let scheme = scenario.scheme_index(&args.scheme)?;
    if args.params.is_empty() || args.runs == 0 || args.episodes == Some(0) {
        bail!("tune needs at least one parameter, runs > 0 and episodes > 0");
    }
    let dims = args
        .params
        .iter()
        .map(|p| dimension(&scenario, scheme, p))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let launcher = Launcher::choose(args.launcher)?;
    let scratch = launcher.scratch(&args.out)?;
    let episodes = args.episodes.unwrap_or(scenario.episodes);
    let seed = args.seed.unwrap_or(scenario.seed);
    let mut count = 0;
    let mut objective = |points: &[Vec<f64>]| -> anyhow::Result<Vec<Score>> {
        let texts = points
            .iter()
            .map(|values| {
                Ok(toml::to_string(&with_values(
                    &scenario, scheme, &dims, values,
                )?)?)
            })
            .collect::<anyhow::Result<Vec<String>>>()?;
        let first = count + 1;
        count += points.len();
        let summaries = match &launcher {
            Launcher::Local => texts
                .iter()
                .enumerate()
                .map(|(k, text)| {
                    let out = scratch.path().join(format!("eval-{}", first + k));
                    let plan = Plan {
                        runs: args.runs,
                        episodes,
                        seed,
                        scenario: Scenario::parse(text)?,
                        schemes: vec![scheme],
                        via: Via::Native,
                        jobs: args.jobs.unwrap_or_else(runner::default_jobs),
                        out: out.clone(),
                        resume: false,
                        checkpoint_every: 0,
                        telemetry: None,
                        progress: false,
                    };
                    let summary = runner::run(&plan)?;
                    let _ = std::fs::remove_dir_all(&out);
                    Ok(summary)
                })
                .collect::<anyhow::Result<Vec<Summary>>>()?,
            Launcher::Srun(allocation) => allocation.evaluate(&Batch {
                dir: scratch.path(),
                first,
                scenarios: &texts,
                scheme: &args.scheme,
                runs: args.runs,
                episodes,
                seed,
            })?,
        };
        let mut scores = Vec::new();
        for (k, (values, summary)) in points.iter().zip(summaries).enumerate() {
            let s = summary
                .schemes
                .first()
                .context("the run reports its scheme")?;
            let score = Score {
                mean: s.final_mean,
                se: s.final_se,
                reaching: s.runs_reaching_threshold,
                time_to_threshold: s.time_to_threshold_mean,
            };
            println!("eval {:>3}: {}", first + k, describe(&dims, values, &score));
            scores.push(score);
        }
        Ok(scores)
    };
    let result = climb(&dims, args.passes, scenario.metric.better, &mut objective)?;
    println!("best: {}", describe(&dims, &result.best, &result.score));
    write_tuned(args, &text, &scenario, scheme, &dims, &result)?;
    println!("{}", args.out.display());
    Ok(())
}

/// Writes the tuned scenario, with the climb as a comment, and checks that it reads back. The
/// input's leading comments are kept (TOML serialization drops comments), so tuning one
/// scheme after another in the same file keeps the record of every climb.
fn write_tuned(
    args: &TuneArgs,
    input: &str,
    base: &Scenario,
    scheme: usize,
    dims: &[Dimension],
    result: &Climb,
) -> anyhow::Result<()> {
    let mut header: String = input
        .lines()
        .take_while(|l| l.starts_with('#'))
        .map(|l| format!("{l}\n"))
        .collect();
    header.push_str(&format!(
        "# Tuned by `naodrl tune {} --scheme {} --params {} --runs {}{} --passes {}`.\n\
         # Start and best (final windowed performance, mean ± SE over the runs):\n",
        args.scenario.display(),
        args.scheme,
        args.params.join(","),
        args.runs,
        args.episodes
            .map_or(String::new(), |e| format!(" --episodes {e}")),
        args.passes,
    ));
    if let Some((x, s)) = result.evaluations.first() {
        header.push_str(&format!("#   start: {}\n", describe(dims, x, s)));
    }
    header.push_str(&format!(
        "#   best:  {}\n",
        describe(dims, &result.best, &result.score)
    ));
    let body = toml::to_string(&with_values(base, scheme, dims, &result.best)?)?;
    let text = format!("{header}{body}");
    Scenario::parse(&text).context("the tuned scenario does not read back")?;
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    runner::write_atomically(&args.out, |f| {
        use std::io::Write as _;
        f.write_all(text.as_bytes())?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn kicking() -> (String, Scenario) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/kicking-2d.toml");
        let text = std::fs::read_to_string(path).unwrap();
        let s = Scenario::parse(&text).unwrap();
        (text, s)
    }

    #[test]
    fn dimensions_come_from_the_scheme_and_the_variable_table() {
        let (_, s) = kicking();
        let neash = s.scheme_index("NeASh-SrcHQ").unwrap();
        let dec = dimension(&s, neash, "dec").unwrap();
        assert_eq!(
            (dec.start, dec.kind, dec.min),
            (29.0, StepKind::Relative, 0.0)
        );
        let alpha = dimension(&s, neash, "alpha").unwrap();
        assert_eq!(
            (alpha.kind, alpha.max, alpha.step),
            (StepKind::Absolute, 1.0, 0.1)
        );
        // epsilon0 and tau0 are not in NeASh's params: the preset's.
        assert_eq!(dimension(&s, neash, "epsilon0").unwrap().start, 1.0);
        assert_eq!(dimension(&s, neash, "tau0").unwrap().start, 70.0);
        assert!(dimension(&s, neash, "decay").is_err());
        assert!(dimension(&s, neash, "scheme").is_err());
    }

    /// A scheme that names no dec climbs from its Table 1 preset, not one start for all.
    #[test]
    fn an_unnamed_parameter_starts_at_the_scheme_s_preset() {
        let (_, mut s) = kicking();
        for (name, dec, rho) in [("NeASh-SrcLQ", 12.0, 16.0), ("CoSh-SrcHQ", 19.0, 25.0)] {
            let k = s.scheme_index(name).unwrap();
            s.schemes[k].params.remove("dec");
            s.schemes[k].params.remove("neash_rho");
            assert_eq!(dimension(&s, k, "dec").unwrap().start, dec, "{name}");
            assert_eq!(dimension(&s, k, "neash_rho").unwrap().start, rho, "{name}");
        }
    }

    #[test]
    fn the_tuned_scenario_changes_only_the_tuned_scheme() {
        let (_, s) = kicking();
        let neash = s.scheme_index("NeASh-SrcHQ").unwrap();
        let dims = [
            dimension(&s, neash, "dec").unwrap(),
            dimension(&s, neash, "neash_rho").unwrap(),
        ];
        let t = with_values(&s, neash, &dims, &[33.5, 20.0]).unwrap();
        let back = Scenario::parse(&toml::to_string(&t).unwrap()).unwrap();
        let p = &back.schemes[neash].params;
        assert_eq!(p["dec"].get_ref(), &Value::Real(33.5));
        assert_eq!(p["neash_rho"].get_ref(), &Value::Real(20.0));
        assert_eq!(p["alpha"].get_ref(), &Value::Real(0.2));
        // A climbed value outside the variable's bounds is refused.
        assert!(with_values(&s, neash, &dims[..1], &[-1.0]).is_err());
        assert_eq!(back.schemes.len(), s.schemes.len());
        for (a, b) in back
            .schemes
            .iter()
            .zip(&s.schemes)
            .filter(|(a, _)| a.name != "NeASh-SrcHQ")
        {
            assert_eq!(a.params.len(), b.params.len());
            for (k, v) in &a.params {
                assert_eq!(v.get_ref(), b.params[k].get_ref(), "{} {k}", a.name);
            }
            assert_eq!(a.paper, b.paper);
        }
        assert_eq!(
            (back.episodes, back.runs, back.seed),
            (s.episodes, s.runs, s.seed)
        );
    }
}
