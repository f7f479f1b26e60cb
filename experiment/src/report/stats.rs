//! Learning statistics, as in the paper's section 4: the windowed performance index of each
//! run (Eq. 4 for kicking), learning curves averaged over runs with standard errors (Figs. 5
//! to 7), final performance and time to threshold (Tables 3 and 5).
//!
//! Definitions used throughout:
//! - **Windowed mean** of a run at episode position `i` (0-based): the mean of `metric` over
//!   the trailing `min(window, i + 1)` episodes, so the first `window - 1` points average over
//!   fewer episodes than the window. For kicking with `metric = 100 * goal` and a window of
//!   200 this is Eq. 4's scored goal rate in %.
//! - **Standard error** across `n` runs: sample standard deviation (denominator `n - 1`) over
//!   `sqrt(n)`; 0 when `n = 1`.
//! - **Time to threshold** of a run: the first episode count `i + 1` (1-based, as the paper
//!   counts episodes) at which the windowed mean reaches the threshold (`>=` when higher is
//!   better, `<=` when lower is better), counted only once the window is full (`i + 1 >=
//!   window`), so a lucky start over a few episodes does not count. Runs that never reach it
//!   are left out of its mean and SE, and counted apart.
//! - **Final performance** of a run: its windowed mean at its last episode.

use std::collections::BTreeMap;

use anyhow::{bail, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use shortest::Shortest;

use super::records::EpisodeRecord;

/// Which direction of the metric is better.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Better {
    /// Larger is better (scored goal rate).
    Higher,
    /// Smaller is better (dribbling fitness F, mountain-car steps).
    Lower,
}

impl Better {
    /// Whether `value` reaches `threshold` in this direction (inclusive).
    pub fn reaches(self, value: f64, threshold: f64) -> bool {
        match self {
            Better::Higher => value >= threshold,
            Better::Lower => value <= threshold,
        }
    }
}

/// The scenario's performance index, e.g. `{name = "scored_goal_rate", better = "higher",
/// threshold = 40, window = 200}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricSpec {
    /// Metric name, used as the plot's y label.
    pub name: String,
    /// Which direction is better.
    pub better: Better,
    /// Threshold of the time to threshold, in the metric's units.
    pub threshold: f64,
    /// Trailing window in episodes (values below 1 act as 1).
    pub window: usize,
}

/// Mean and standard error of a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanSe {
    /// Sample mean.
    pub mean: f64,
    /// Standard error: sample sd (n - 1 denominator) / sqrt(n); 0 for n = 1.
    pub se: f64,
    /// Sample size.
    pub n: usize,
}

/// Mean and standard error of `values`; `None` when empty.
pub fn mean_se(values: &[f64]) -> Option<MeanSe> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    let nf = n as f64;
    let mean = values.iter().sum::<f64>() / nf;
    let se = if n == 1 {
        0.0
    } else {
        let ss: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
        (ss / (nf - 1.0)).sqrt() / nf.sqrt()
    };
    Some(MeanSe { mean, se, n })
}

/// Trailing windowed means: point `i` is the mean of `values[i + 1 - min(window, i + 1) ..= i]`.
pub fn windowed_means(values: &[f64], window: usize) -> Vec<f64> {
    let window = window.max(1);
    (0..values.len())
        .map(|i| {
            let lo = (i + 1).saturating_sub(window);
            values[lo..=i].iter().sum::<f64>() / (i + 1 - lo) as f64
        })
        .collect()
}

/// Time to threshold of one run from its windowed means: the 1-based episode count of the
/// first full-window point that reaches the threshold, or `None`.
pub fn time_to_threshold(windowed: &[f64], metric: &MetricSpec) -> Option<u32> {
    let first_full = metric.window.max(1) - 1;
    windowed
        .iter()
        .enumerate()
        .skip(first_full)
        .find(|(_, &v)| metric.better.reaches(v, metric.threshold))
        .and_then(|(i, _)| u32::try_from(i + 1).ok())
}

/// One run's statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct RunStats {
    /// Run index.
    pub run: u32,
    /// Episode index of the run's first record.
    pub first_episode: u32,
    /// Windowed mean at each episode, in order.
    pub windowed: Vec<f64>,
    /// Time to threshold in episodes, if reached.
    pub time_to_threshold: Option<u32>,
}

/// One point of an averaged learning curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// Episode index (as in `episodes.csv`).
    pub episode: u32,
    /// Mean across runs of the windowed metric.
    pub mean: f64,
    /// Standard error across runs.
    pub se: f64,
    /// Number of runs having this episode.
    pub runs: usize,
}

/// One scheme's statistics over its runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SchemeStats {
    /// Scheme name.
    pub name: String,
    /// Per-run statistics, by run index.
    pub runs: Vec<RunStats>,
    /// Averaged learning curve, by episode.
    pub curve: Vec<CurvePoint>,
    /// Final performance across runs.
    pub final_perf: MeanSe,
    /// Time to threshold across the runs that reach it; `None` if none does.
    pub time_to_threshold: Option<MeanSe>,
    /// How many runs reach the threshold.
    pub runs_reaching_threshold: usize,
    /// The authors' time to threshold: the first full-window episode at which the
    /// run-averaged curve reaches the threshold (notes, "Metric"); `None` if it never does.
    pub curve_time_to_threshold: Option<u32>,
    /// Its bootstrap standard error over runs, from the resamples that reach the threshold.
    pub curve_time_to_threshold_se: Option<f64>,
}

/// Bootstrap resamples behind [`SchemeStats::curve_time_to_threshold_se`].
const BOOTSTRAP_RESAMPLES: usize = 400;

/// The authors' time to threshold of the curve averaged over `runs` (indices into
/// `run_stats`, repeats allowed); runs are aligned on their episode offsets.
fn curve_crossing(run_stats: &[RunStats], runs: &[usize], metric: &MetricSpec) -> Option<u32> {
    let len = runs.iter().map(|&r| run_stats[r].windowed.len()).min()?;
    let mean: Vec<f64> = (0..len)
        .map(|k| runs.iter().map(|&r| run_stats[r].windowed[k]).sum::<f64>() / runs.len() as f64)
        .collect();
    time_to_threshold(&mean, metric)
}

/// The authors' time to threshold and its bootstrap standard error over runs.
fn curve_time_with_se(run_stats: &[RunStats], metric: &MetricSpec) -> (Option<u32>, Option<f64>) {
    let all: Vec<usize> = (0..run_stats.len()).collect();
    let point = curve_crossing(run_stats, &all, metric);
    if point.is_none() || run_stats.len() < 2 {
        return (point, None);
    }
    // A fixed seed: the same records always give the same standard error.
    let mut rng = ChaCha8Rng::seed_from_u64(0x5EED);
    let n = run_stats.len();
    let crossings: Vec<f64> = (0..BOOTSTRAP_RESAMPLES)
        .filter_map(|_| {
            let pick: Vec<usize> = (0..n).map(|_| rng.gen_range(0..n)).collect();
            curve_crossing(run_stats, &pick, metric).map(f64::from)
        })
        .collect();
    let se = mean_se(&crossings).map(|m| m.se * (m.n as f64).sqrt());
    (point, se)
}

/// Groups `records` by scheme and run and computes every statistic. Schemes come in
/// `scheme_order` first, then any other scheme of the records in name order. Errors: a listed
/// scheme without records, a non-finite metric, or a run whose episodes are not consecutive
/// (a gap or a duplicate).
pub fn scheme_stats(
    records: &[EpisodeRecord],
    metric: &MetricSpec,
    scheme_order: &[String],
) -> Result<Vec<SchemeStats>> {
    let mut grouped: BTreeMap<&str, BTreeMap<u32, Vec<&EpisodeRecord>>> = BTreeMap::new();
    for r in records {
        if !r.metric.is_finite() {
            bail!(
                "{} run {} episode {}: metric is {}",
                r.scheme,
                r.run,
                r.episode,
                Shortest(r.metric)
            );
        }
        grouped
            .entry(r.scheme.as_str())
            .or_default()
            .entry(r.run)
            .or_default()
            .push(r);
    }
    let mut names: Vec<&str> = Vec::new();
    for name in scheme_order {
        if !grouped.contains_key(name.as_str()) {
            bail!("scheme {name} has no episodes");
        }
        if !names.contains(&name.as_str()) {
            names.push(name);
        }
    }
    for name in grouped.keys() {
        if !names.contains(name) {
            names.push(name);
        }
    }
    names
        .into_iter()
        .map(|name| one_scheme(name, &grouped[name], metric))
        .collect()
}

fn one_scheme(
    name: &str,
    runs: &BTreeMap<u32, Vec<&EpisodeRecord>>,
    metric: &MetricSpec,
) -> Result<SchemeStats> {
    let mut run_stats = Vec::with_capacity(runs.len());
    for (&run, episodes) in runs {
        let mut episodes = episodes.clone();
        episodes.sort_by_key(|r| r.episode);
        for pair in episodes.windows(2) {
            if pair[1].episode != pair[0].episode + 1 {
                bail!(
                    "{name} run {run}: episode {} follows episode {} (gap or duplicate)",
                    pair[1].episode,
                    pair[0].episode
                );
            }
        }
        let values: Vec<f64> = episodes.iter().map(|r| r.metric).collect();
        let windowed = windowed_means(&values, metric.window);
        run_stats.push(RunStats {
            run,
            first_episode: episodes[0].episode,
            time_to_threshold: time_to_threshold(&windowed, metric),
            windowed,
        });
    }

    let mut by_episode: BTreeMap<u32, Vec<f64>> = BTreeMap::new();
    for r in &run_stats {
        for (k, &v) in (r.first_episode..).zip(&r.windowed) {
            by_episode.entry(k).or_default().push(v);
        }
    }
    let curve = by_episode
        .iter()
        .filter_map(|(&episode, values)| {
            mean_se(values).map(|m| CurvePoint {
                episode,
                mean: m.mean,
                se: m.se,
                runs: m.n,
            })
        })
        .collect();

    let finals: Vec<f64> = run_stats
        .iter()
        .filter_map(|r| r.windowed.last().copied())
        .collect();
    let Some(final_perf) = mean_se(&finals) else {
        bail!("scheme {name} has no episodes");
    };
    let reached: Vec<f64> = run_stats
        .iter()
        .filter_map(|r| r.time_to_threshold.map(f64::from))
        .collect();
    let (curve_time_to_threshold, curve_time_to_threshold_se) =
        curve_time_with_se(&run_stats, metric);
    Ok(SchemeStats {
        name: name.to_string(),
        curve,
        final_perf,
        time_to_threshold: mean_se(&reached),
        runs_reaching_threshold: reached.len(),
        curve_time_to_threshold,
        curve_time_to_threshold_se,
        runs: run_stats,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::report::records::tests::record;

    /// A metric called `name` (the plots' y label) whose higher values are better.
    pub(crate) fn higher(name: &str, threshold: f64, window: usize) -> MetricSpec {
        MetricSpec {
            name: name.to_string(),
            better: Better::Higher,
            threshold,
            window,
        }
    }

    fn spec(better: Better, threshold: f64, window: usize) -> MetricSpec {
        MetricSpec {
            name: "m".to_string(),
            better,
            threshold,
            window,
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn authors_time_to_threshold_is_where_the_averaged_curve_crosses() {
        // Three runs crossing 40 at points 3, 5 and never: their mean crosses at point 4
        // (1-based 5), later than the per-run mean of the two that reach it (4 + 1).
        let m = spec(Better::Higher, 40.0, 1);
        let run = |w: &[f64]| RunStats {
            run: 0,
            first_episode: 0,
            windowed: w.to_vec(),
            time_to_threshold: time_to_threshold(w, &m),
        };
        let runs = [
            run(&[0.0, 10.0, 30.0, 50.0, 60.0, 60.0]),
            run(&[0.0, 0.0, 10.0, 20.0, 45.0, 50.0]),
            run(&[0.0, 0.0, 0.0, 10.0, 20.0, 30.0]),
        ];
        assert_eq!(curve_crossing(&runs, &[0, 1, 2], &m), Some(5));
        assert_eq!(curve_crossing(&runs, &[2, 2, 2], &m), None);
        let (t, se) = curve_time_with_se(&runs, &m);
        assert_eq!(t, Some(5));
        let se = se.unwrap();
        assert!(se > 0.0 && se < 2.0, "{se}");
        // Deterministic: the same runs give the same standard error.
        assert_eq!(curve_time_with_se(&runs, &m).1, Some(se));
    }

    #[test]
    fn windowed_mean_uses_the_partial_window_at_the_start() {
        let w = windowed_means(&[0.0, 100.0, 100.0, 0.0, 100.0], 3);
        let expect = [0.0, 50.0, 200.0 / 3.0, 200.0 / 3.0, 200.0 / 3.0];
        assert_eq!(w.len(), 5);
        for (a, b) in w.iter().zip(expect) {
            assert!(close(*a, b), "{w:?}");
        }
        assert_eq!(windowed_means(&[1.0, 2.0, 3.0], 1), vec![1.0, 2.0, 3.0]);
        assert!(windowed_means(&[], 200).is_empty());
    }

    #[test]
    fn standard_error_uses_the_sample_sd() {
        // 1, 2, 3, 4: mean 2.5, sample variance 5/3, se = sqrt(5/3)/2.
        let m = mean_se(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert!(close(m.mean, 2.5));
        assert!(close(m.se, (5.0f64 / 3.0).sqrt() / 2.0), "{m:?}");
        assert_eq!(m.n, 4);
        assert_eq!(
            mean_se(&[7.0]),
            Some(MeanSe {
                mean: 7.0,
                se: 0.0,
                n: 1
            })
        );
        assert_eq!(mean_se(&[]), None);
    }

    #[test]
    fn time_to_threshold_waits_for_a_full_window() {
        // Windowed (w = 2): 100, 50, 50, 100: the first point reaches 60 but the window is
        // not full yet; the first full-window point reaching it is the 4th episode.
        let w = windowed_means(&[100.0, 0.0, 100.0, 100.0], 2);
        assert_eq!(
            time_to_threshold(&w, &spec(Better::Higher, 60.0, 2)),
            Some(4)
        );
        assert_eq!(
            time_to_threshold(&w, &spec(Better::Higher, 50.0, 2)),
            Some(2)
        );
        assert_eq!(time_to_threshold(&w, &spec(Better::Higher, 101.0, 2)), None);
        // Fewer episodes than the window: never full, never reached.
        assert_eq!(time_to_threshold(&w, &spec(Better::Higher, 0.0, 5)), None);
    }

    #[test]
    fn time_to_threshold_lower_is_better() {
        let w = windowed_means(&[200.0, 150.0, 120.0, 90.0], 1);
        let s = spec(Better::Lower, 120.0, 1);
        assert_eq!(time_to_threshold(&w, &s), Some(3));
        assert_eq!(time_to_threshold(&w, &spec(Better::Lower, 80.0, 1)), None);
        assert!(Better::Lower.reaches(1.0, 1.0) && !Better::Lower.reaches(1.5, 1.0));
    }

    #[test]
    fn scheme_stats_by_hand() {
        // Scheme A, window 2, threshold 50 (higher):
        //   run 0 metrics 0, 100, 100 -> windowed 0, 50, 100 -> ttt 2, final 100
        //   run 1 metrics 0, 0, 100   -> windowed 0, 0, 50   -> ttt 3, final 50
        //   run 2 metrics 0, 0, 0     -> windowed 0, 0, 0    -> never, final 0
        let mut records = Vec::new();
        for (run, ms) in [[0.0, 100.0, 100.0], [0.0, 0.0, 100.0], [0.0, 0.0, 0.0]]
            .iter()
            .enumerate()
        {
            for (e, &m) in ms.iter().enumerate().rev() {
                records.push(record("A", run as u32, e as u32, m));
            }
        }
        records.push(record("B", 0, 0, 100.0));
        let order = vec!["B".to_string(), "A".to_string()];
        let stats = scheme_stats(&records, &spec(Better::Higher, 50.0, 2), &order).unwrap();
        assert_eq!(stats[0].name, "B");
        let a = &stats[1];
        assert_eq!(a.runs.len(), 3);
        assert_eq!(a.runs[0].windowed, vec![0.0, 50.0, 100.0]);
        assert!(close(a.final_perf.mean, 50.0));
        assert!(
            close(a.final_perf.se, 50.0 / 3f64.sqrt()),
            "{:?}",
            a.final_perf
        );
        assert_eq!(a.runs_reaching_threshold, 2);
        let t = a.time_to_threshold.unwrap();
        assert!(close(t.mean, 2.5) && close(t.se, 0.5), "{t:?}");
        assert_eq!(a.curve.len(), 3);
        // Episode 1: windowed 50, 0, 0 -> mean 50/3, sd 50/sqrt(3), se 50/3.
        assert_eq!(a.curve[1].episode, 1);
        assert!(close(a.curve[1].mean, 50.0 / 3.0));
        assert!(close(a.curve[1].se, 50.0 / 3.0), "{:?}", a.curve[1]);
        assert_eq!(a.curve[1].runs, 3);
        // B: one run, one episode, window not full: SE 0, never reached.
        assert_eq!(stats[0].final_perf.se, 0.0);
        assert_eq!(stats[0].time_to_threshold, None);
    }

    #[test]
    fn scheme_stats_rejects_bad_input() {
        let s = spec(Better::Higher, 50.0, 2);
        let gap = vec![record("A", 0, 0, 0.0), record("A", 0, 2, 0.0)];
        assert!(scheme_stats(&gap, &s, &[]).is_err());
        let dup = vec![record("A", 0, 0, 0.0), record("A", 0, 0, 0.0)];
        assert!(scheme_stats(&dup, &s, &[]).is_err());
        let nan = vec![record("A", 0, 0, f64::NAN)];
        assert!(scheme_stats(&nan, &s, &[]).is_err());
        let ok = vec![record("A", 0, 0, 0.0)];
        assert!(scheme_stats(&ok, &s, &["Z".to_string()]).is_err());
    }
}
