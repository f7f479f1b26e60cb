//! `naodrl tune`: the custom hill climbing of Leottau et al. (2018), used there to set each
//! scheme's decay and NeASh factor, rerun on our plant so our tables compare tuned schemes
//! with tuned schemes.
//!
//! One parameter dimension at a time: from the current value, try both neighbours (value
//! times 1 ± step for scale parameters, value ± step for the unit-interval ones: `alpha`,
//! `lambda`, `epsilon0`, `beta0`, ...). A better neighbour is taken and the climb goes on in
//! that direction while it keeps improving; when neither neighbour helps, the step of that
//! dimension halves. A pass visits every dimension once; steps carry over between passes.
//!
//! An evaluation is [`crate::runner::run`] of the one scheme over `runs` runs, natively and
//! quietly, into a temporary directory. Every evaluation uses the same base seed, so the
//! plant draws the same episodes for every candidate (common random numbers): differences come
//! from the parameters, not from luck of the draw. Candidates are compared by the scenario's
//! final windowed performance (its `better` direction), ties by how many runs reach the
//! threshold and then by the mean time to threshold.
//!
//! The climbing ([`climb`]) is a pure function of an objective, tested on synthetic ones.

use anyhow::{bail, Context};
use drl_controller::ControllerModel;
use fmi2::{Model, Start, VarType};

use crate::cli::Via;
use crate::report::Better;
use crate::runner::{self, Plan};
use crate::scenario::{find_parameter, Scenario};

pub use crate::cli::TuneArgs;

/// How a dimension moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepKind {
    /// value * (1 ± step): for scale parameters (dec, neash_rho), whose good values span
    /// orders of magnitude.
    Relative,
    /// value ± step: for probabilities and rates in [0, 1].
    Absolute,
}

/// One parameter dimension of the climb.
#[derive(Debug, Clone, PartialEq)]
pub struct Dimension {
    /// Parameter name.
    pub name: String,
    /// Starting value.
    pub start: f64,
    /// Initial step (a fraction for [`StepKind::Relative`], a value otherwise).
    pub step: f64,
    /// How the step applies.
    pub kind: StepKind,
    /// Lowest allowed value.
    pub min: f64,
    /// Highest allowed value.
    pub max: f64,
    /// Integer parameter: candidates are rounded.
    pub integer: bool,
}

impl Dimension {
    /// The neighbour in direction `sign` (±1) at `step`, clamped, or `None` when it is the
    /// current value (at a bound, or rounded back).
    fn neighbour(&self, value: f64, step: f64, sign: f64) -> Option<f64> {
        let raw = match self.kind {
            StepKind::Relative => value * (1.0 + sign * step),
            StepKind::Absolute => value + sign * step,
        };
        let mut v = raw.clamp(self.min, self.max);
        if self.integer {
            v = v.round();
        }
        (v != value && v.is_finite()).then_some(v)
    }
}

/// An evaluation of one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Score {
    /// Mean final performance over the runs.
    pub mean: f64,
    /// Its standard error.
    pub se: f64,
    /// Runs that reach the threshold.
    pub reaching: usize,
    /// Mean time to threshold (episodes) of those runs.
    pub time_to_threshold: Option<f64>,
}

impl Score {
    /// Whether `self` is strictly better than `other`.
    pub fn beats(&self, other: &Score, better: Better) -> bool {
        let sign = match better {
            Better::Higher => 1.0,
            Better::Lower => -1.0,
        };
        let d = sign * (self.mean - other.mean);
        if d != 0.0 {
            return d > 0.0;
        }
        if self.reaching != other.reaching {
            return self.reaching > other.reaching;
        }
        match (self.time_to_threshold, other.time_to_threshold) {
            (Some(a), Some(b)) => a < b,
            _ => false,
        }
    }
}

/// The result of a climb.
#[derive(Debug, Clone, PartialEq)]
pub struct Climb {
    /// Best point, one value per dimension.
    pub best: Vec<f64>,
    /// Its score.
    pub score: Score,
    /// Every distinct point evaluated, in order.
    pub evaluations: Vec<(Vec<f64>, Score)>,
}

/// Moves in one direction at most this many times per visit of a dimension, so a flat or
/// noisy objective cannot make one visit run away.
const MAX_MOVES: usize = 4;

/// Hill-climbs `objective` from the dimensions' starts. Points already evaluated are not
/// evaluated again (the objective is deterministic at a fixed seed, and evaluations cost
/// seconds each).
pub fn climb(
    dims: &[Dimension],
    passes: usize,
    better: Better,
    objective: &mut dyn FnMut(&[f64]) -> anyhow::Result<Score>,
) -> anyhow::Result<Climb> {
    let mut seen: Vec<(Vec<f64>, Score)> = Vec::new();
    let mut eval = |x: &[f64]| -> anyhow::Result<Score> {
        if let Some((_, s)) = seen.iter().find(|(p, _)| p.as_slice() == x) {
            return Ok(*s);
        }
        let s = objective(x)?;
        seen.push((x.to_vec(), s));
        Ok(s)
    };
    let mut x: Vec<f64> = dims.iter().map(|d| d.start).collect();
    let mut steps: Vec<f64> = dims.iter().map(|d| d.step).collect();
    let mut score = eval(&x)?;
    for _ in 0..passes {
        for (i, dim) in dims.iter().enumerate() {
            // The better of the two neighbours, if it beats the current point.
            let mut direction: Option<(f64, Vec<f64>, Score)> = None;
            for sign in [1.0, -1.0] {
                let Some(v) = dim.neighbour(x[i], steps[i], sign) else {
                    continue;
                };
                let mut y = x.clone();
                y[i] = v;
                let s = eval(&y)?;
                let bar = direction.as_ref().map_or(&score, |d| &d.2);
                if s.beats(bar, better) {
                    direction = Some((sign, y, s));
                }
            }
            let Some((sign, y, s)) = direction else {
                steps[i] *= 0.5;
                continue;
            };
            (x, score) = (y, s);
            for _ in 1..MAX_MOVES {
                let Some(v) = dim.neighbour(x[i], steps[i], sign) else {
                    break;
                };
                let mut y = x.clone();
                y[i] = v;
                let s = eval(&y)?;
                if !s.beats(&score, better) {
                    break;
                }
                (x, score) = (y, s);
            }
        }
    }
    Ok(Climb {
        best: x,
        score,
        evaluations: seen,
    })
}

/// The dimension of a controller parameter: its current value in the scheme (else the FMU's
/// start value), its bounds from the variable table, and how it steps.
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
    let start = match (given, &var.start) {
        (Some(crate::scenario::Value::Real(r)), _) => *r,
        (Some(crate::scenario::Value::Int(i)), _) => *i as f64,
        (None, Some(Start::Real(r))) => *r,
        (None, Some(Start::Integer(i))) => f64::from(*i),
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

/// The scenario as a TOML table with scheme `scheme`'s parameters set to `values`.
fn with_values(
    base: &toml::Table,
    scheme: usize,
    dims: &[Dimension],
    values: &[f64],
) -> anyhow::Result<toml::Table> {
    let mut table = base.clone();
    let params = table
        .get_mut("scheme")
        .and_then(|s| s.as_array_mut())
        .and_then(|a| a.get_mut(scheme))
        .and_then(|s| s.as_table_mut())
        .context("the scenario's [[scheme]] array")?
        .entry("params")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        .as_table_mut()
        .context("a scheme's params is a table")?;
    for (d, &v) in dims.iter().zip(values) {
        let value = if d.integer {
            toml::Value::Integer(v as i64)
        } else {
            toml::Value::Float(v)
        };
        params.insert(d.name.clone(), value);
    }
    Ok(table)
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
    let base: toml::Table = toml::from_str(&text)?;
    scenario.select(std::slice::from_ref(&args.scheme))?;
    let scheme = scenario
        .schemes
        .iter()
        .position(|s| s.name == args.scheme)
        .context("a selected scheme is in the scenario")?;
    if args.params.is_empty() || args.runs == 0 || args.episodes == Some(0) {
        bail!("tune needs at least one parameter, runs > 0 and episodes > 0");
    }
    let dims = args
        .params
        .iter()
        .map(|p| dimension(&scenario, scheme, p))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let scratch = tempfile::tempdir().context("creating a temporary directory")?;
    let mut count = 0;
    let mut objective = |values: &[f64]| -> anyhow::Result<Score> {
        count += 1;
        let candidate = Scenario::parse(&toml::to_string(&with_values(
            &base, scheme, &dims, values,
        )?)?)?;
        let out = scratch.path().join(format!("eval-{count}"));
        let plan = Plan {
            runs: args.runs,
            episodes: args.episodes.unwrap_or(scenario.episodes),
            seed: args.seed.unwrap_or(scenario.seed),
            scenario: candidate,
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
        println!("eval {count:>3}: {}", describe(&dims, values, &score));
        Ok(score)
    };
    let result = climb(&dims, args.passes, scenario.metric.better, &mut objective)?;
    println!("best: {}", describe(&dims, &result.best, &result.score));
    write_tuned(args, &text, &base, scheme, &dims, &result)?;
    println!("{}", args.out.display());
    Ok(())
}

/// Writes the tuned scenario, with the climb as a comment, and checks that it reads back. The
/// input's leading comments are kept (TOML serialization drops comments), so tuning one
/// scheme after another in the same file keeps the record of every climb.
fn write_tuned(
    args: &TuneArgs,
    input: &str,
    base: &toml::Table,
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

    fn rel(name: &str, start: f64) -> Dimension {
        Dimension {
            name: name.into(),
            start,
            step: 0.25,
            kind: StepKind::Relative,
            min: 0.0,
            max: f64::MAX,
            integer: false,
        }
    }

    fn score(mean: f64) -> Score {
        Score {
            mean,
            se: 0.0,
            reaching: 0,
            time_to_threshold: None,
        }
    }

    #[test]
    fn it_climbs_a_concave_bowl_one_dimension_at_a_time() {
        let dims = [rel("dec", 29.0), rel("neash_rho", 25.0)];
        let mut f = |x: &[f64]| Ok(score(-(x[0] - 40.0).powi(2) - (x[1] - 10.0).powi(2)));
        let c = climb(&dims, 3, Better::Higher, &mut f).unwrap();
        // 29 -> 36.25 -> 45.3 is worse than 36.25, so dec stops at 36.25 in pass 1;
        // 25 -> 18.75 -> 14.06 -> 10.55; later passes refine with halved steps.
        assert!((c.best[0] - 40.0).abs() < 4.0, "{:?}", c.best);
        assert!((c.best[1] - 10.0).abs() < 1.0, "{:?}", c.best);
        assert_eq!(c.evaluations[0].0, vec![29.0, 25.0]);
        assert!(c.score.mean > c.evaluations[0].1.mean);
        // No point is evaluated twice.
        for (k, (p, _)) in c.evaluations.iter().enumerate() {
            assert!(!c.evaluations[..k].iter().any(|(q, _)| q == p));
        }
    }

    #[test]
    fn the_first_pass_follows_the_hand_computed_path() {
        let dims = [rel("dec", 29.0)];
        let mut f = |x: &[f64]| Ok(score(-(x[0] - 40.0).powi(2)));
        let c = climb(&dims, 1, Better::Higher, &mut f).unwrap();
        let points: Vec<f64> = c.evaluations.iter().map(|(p, _)| p[0]).collect();
        // Start, up (36.25 wins over the start), down (21.75 loses), then on up: 45.3125 loses.
        assert_eq!(points, vec![29.0, 36.25, 21.75, 45.3125]);
        assert_eq!(c.best, vec![36.25]);
    }

    #[test]
    fn lower_is_better_climbs_the_other_way() {
        let dims = [rel("dec", 29.0)];
        let mut f = |x: &[f64]| Ok(score(x[0]));
        let up = climb(&dims, 1, Better::Higher, &mut f).unwrap();
        let down = climb(&dims, 1, Better::Lower, &mut f).unwrap();
        assert!(up.best[0] > 29.0 && down.best[0] < 29.0, "{up:?} {down:?}");
    }

    #[test]
    fn at_the_optimum_the_step_halves() {
        let dims = [rel("dec", 40.0)];
        let mut f = |x: &[f64]| Ok(score(-(x[0] - 40.0).abs()));
        let c = climb(&dims, 2, Better::Higher, &mut f).unwrap();
        let points: Vec<f64> = c.evaluations.iter().map(|(p, _)| p[0]).collect();
        assert_eq!(points, vec![40.0, 50.0, 30.0, 45.0, 35.0]);
        assert_eq!(c.best, vec![40.0]);
    }

    #[test]
    fn ties_go_to_more_runs_reaching_then_the_earlier_threshold() {
        let dims = [rel("dec", 29.0)];
        // Flat performance; the threshold comes earlier for larger values.
        let mut f = |x: &[f64]| {
            Ok(Score {
                time_to_threshold: Some(1000.0 - x[0]),
                reaching: 4,
                ..score(50.0)
            })
        };
        let c = climb(&dims, 1, Better::Higher, &mut f).unwrap();
        assert!(c.best[0] > 29.0, "{c:?}");
        let a = Score {
            reaching: 3,
            time_to_threshold: Some(1.0),
            ..score(50.0)
        };
        let b = Score {
            reaching: 4,
            time_to_threshold: Some(900.0),
            ..score(50.0)
        };
        assert!(b.beats(&a, Better::Higher) && !a.beats(&b, Better::Higher));
        assert!(!a.beats(&a, Better::Higher));
    }

    #[test]
    fn absolute_steps_stop_at_the_bounds_and_integers_round() {
        let d = Dimension {
            step: 0.1,
            kind: StepKind::Absolute,
            max: 1.0,
            ..rel("epsilon0", 1.0)
        };
        assert_eq!(d.neighbour(1.0, 0.1, 1.0), None);
        assert_eq!(d.neighbour(1.0, 0.1, -1.0), Some(0.9));
        let mut f = |x: &[f64]| Ok(score(x[0]));
        let c = climb(&[d], 1, Better::Higher, &mut f).unwrap();
        assert_eq!((c.best.clone(), c.evaluations.len()), (vec![1.0], 2));
        let n = Dimension {
            integer: true,
            ..rel("max_episodes", 3.0)
        };
        assert_eq!(n.neighbour(3.0, 0.1, 1.0), None);
        assert_eq!(n.neighbour(3.0, 0.25, 1.0), Some(4.0));
    }

    #[test]
    fn an_evaluation_error_stops_the_climb() {
        let mut f = |x: &[f64]| {
            if x[0] > 30.0 {
                anyhow::bail!("boom")
            }
            Ok(score(0.0))
        };
        assert!(climb(&[rel("dec", 29.0)], 1, Better::Higher, &mut f).is_err());
    }

    fn kicking() -> (String, Scenario) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/kicking-2d.toml");
        let text = std::fs::read_to_string(path).unwrap();
        let s = Scenario::parse(&text).unwrap();
        (text, s)
    }

    #[test]
    fn dimensions_come_from_the_scheme_and_the_variable_table() {
        let (_, s) = kicking();
        let neash = s
            .schemes
            .iter()
            .position(|x| x.name == "NeASh-SrcHQ")
            .unwrap();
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
        // epsilon0 is not in NeASh's params: the FMU's start value.
        assert_eq!(dimension(&s, neash, "epsilon0").unwrap().start, 1.0);
        assert!(dimension(&s, neash, "decay").is_err());
        assert!(dimension(&s, neash, "scheme").is_err());
    }

    #[test]
    fn the_tuned_scenario_changes_only_the_tuned_scheme() {
        let (text, s) = kicking();
        let base: toml::Table = toml::from_str(&text).unwrap();
        let neash = s
            .schemes
            .iter()
            .position(|x| x.name == "NeASh-SrcHQ")
            .unwrap();
        let dims = [
            dimension(&s, neash, "dec").unwrap(),
            dimension(&s, neash, "neash_rho").unwrap(),
        ];
        let t = with_values(&base, neash, &dims, &[33.5, 20.0]).unwrap();
        let back = Scenario::parse(&toml::to_string(&t).unwrap()).unwrap();
        let p = &back.schemes[neash].params;
        assert_eq!(p["dec"].get_ref(), &crate::scenario::Value::Real(33.5));
        assert_eq!(
            p["neash_rho"].get_ref(),
            &crate::scenario::Value::Real(20.0)
        );
        assert_eq!(p["alpha"].get_ref(), &crate::scenario::Value::Real(0.2));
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
