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
//! An evaluation is [`experiment::runner::run`] of the one scheme over `runs` runs, natively and
//! quietly, into a temporary directory. Every evaluation uses the same base seed, so the
//! plant draws the same episodes for every candidate (common random numbers): differences come
//! from the parameters, not from luck of the draw. Candidates are compared by the scenario's
//! final windowed performance (its `better` direction), ties by how many runs reach the
//! threshold and then by the mean time to threshold.
//!
//! The climbing ([`climb`]) is a pure function of an objective, tested on synthetic ones.

mod command;
mod srun;

use experiment::report::Better;

pub use crate::cli::TuneArgs;
pub use command::tune;
pub use srun::Launcher;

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

/// Evaluates a batch of points: one score per point, in order. The points of a batch do not
/// depend on each other's scores, so an objective may evaluate them at once (on the cores of
/// one machine, or on a Slurm allocation's nodes).
pub type Objective<'a> = dyn FnMut(&[Vec<f64>]) -> anyhow::Result<Vec<Score>> + 'a;

/// Points already evaluated, with their scores, in evaluation order.
struct Seen<'o, 'a> {
    objective: &'o mut Objective<'a>,
    points: Vec<(Vec<f64>, Score)>,
}

impl Seen<'_, '_> {
    /// The scores of `xs`, evaluating (as one batch) only the points not seen before.
    fn eval(&mut self, xs: &[Vec<f64>]) -> anyhow::Result<Vec<Score>> {
        let mut new: Vec<Vec<f64>> = Vec::new();
        for x in xs {
            if !self.points.iter().any(|(p, _)| p == x) && !new.contains(x) {
                new.push(x.clone());
            }
        }
        if !new.is_empty() {
            let scores = (self.objective)(&new)?;
            anyhow::ensure!(
                scores.len() == new.len(),
                "the objective scored {} of {} points",
                scores.len(),
                new.len()
            );
            self.points.extend(new.into_iter().zip(scores));
        }
        Ok(xs
            .iter()
            .map(|x| {
                self.points
                    .iter()
                    .find(|(p, _)| p == x)
                    .expect("evaluated above")
                    .1
            })
            .collect())
    }
}

/// Hill-climbs `objective` from the dimensions' starts. Points already evaluated are not
/// evaluated again (the objective is deterministic at a fixed seed, and evaluations cost
/// seconds each). The two neighbours of a visit are one batch; the moves that follow in the
/// better direction depend on each other, one point each.
pub fn climb(
    dims: &[Dimension],
    passes: usize,
    better: Better,
    objective: &mut Objective,
) -> anyhow::Result<Climb> {
    let mut seen = Seen {
        objective,
        points: Vec::new(),
    };
    let mut x: Vec<f64> = dims.iter().map(|d| d.start).collect();
    let mut steps: Vec<f64> = dims.iter().map(|d| d.step).collect();
    let mut score = seen.eval(std::slice::from_ref(&x))?[0];
    for _ in 0..passes {
        for (i, dim) in dims.iter().enumerate() {
            let moves: Vec<(f64, Vec<f64>)> = [1.0, -1.0]
                .into_iter()
                .filter_map(|sign| {
                    let v = dim.neighbour(x[i], steps[i], sign)?;
                    let mut y = x.clone();
                    y[i] = v;
                    Some((sign, y))
                })
                .collect();
            let points: Vec<Vec<f64>> = moves.iter().map(|(_, y)| y.clone()).collect();
            let scores = seen.eval(&points)?;
            // The better of the two neighbours, if it beats the current point.
            let mut direction: Option<(f64, Vec<f64>, Score)> = None;
            for ((sign, y), s) in moves.into_iter().zip(scores) {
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
                let s = seen.eval(std::slice::from_ref(&y))?[0];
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
        evaluations: seen.points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Climbs an objective of one point at a time; also returns the size of every batch.
    fn climb_by_point(
        dims: &[Dimension],
        passes: usize,
        better: Better,
        f: &mut dyn FnMut(&[f64]) -> anyhow::Result<Score>,
    ) -> (anyhow::Result<Climb>, Vec<usize>) {
        let mut batches = Vec::new();
        let mut batch = |xs: &[Vec<f64>]| {
            batches.push(xs.len());
            xs.iter().map(|x| f(x)).collect()
        };
        let c = climb(dims, passes, better, &mut batch);
        (c, batches)
    }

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
        let c = climb_by_point(&dims, 3, Better::Higher, &mut f).0.unwrap();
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
        let (c, batches) = climb_by_point(&dims, 1, Better::Higher, &mut f);
        let c = c.unwrap();
        let points: Vec<f64> = c.evaluations.iter().map(|(p, _)| p[0]).collect();
        // Start, up (36.25 wins over the start), down (21.75 loses), then on up: 45.3125 loses.
        assert_eq!(points, vec![29.0, 36.25, 21.75, 45.3125]);
        // The two neighbours are one batch: a Slurm allocation evaluates them at once.
        assert_eq!(batches, vec![1, 2, 1]);
        assert_eq!(c.best, vec![36.25]);
    }

    #[test]
    fn lower_is_better_climbs_the_other_way() {
        let dims = [rel("dec", 29.0)];
        let mut f = |x: &[f64]| Ok(score(x[0]));
        let up = climb_by_point(&dims, 1, Better::Higher, &mut f).0.unwrap();
        let down = climb_by_point(&dims, 1, Better::Lower, &mut f).0.unwrap();
        assert!(up.best[0] > 29.0 && down.best[0] < 29.0, "{up:?} {down:?}");
    }

    #[test]
    fn at_the_optimum_the_step_halves() {
        let dims = [rel("dec", 40.0)];
        let mut f = |x: &[f64]| Ok(score(-(x[0] - 40.0).abs()));
        let c = climb_by_point(&dims, 2, Better::Higher, &mut f).0.unwrap();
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
        let c = climb_by_point(&dims, 1, Better::Higher, &mut f).0.unwrap();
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
        let c = climb_by_point(&[d], 1, Better::Higher, &mut f).0.unwrap();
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
        assert!(
            climb_by_point(&[rel("dec", 29.0)], 1, Better::Higher, &mut f)
                .0
                .is_err()
        );
    }
}
