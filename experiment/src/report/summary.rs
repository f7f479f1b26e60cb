//! `summary.json` (machine-readable results per scheme) and `summary.md` (a table like the
//! paper's Tables 3 and 5, with the paper's figures beside ours).
//!
//! `summary.json` is exactly
//! `{"scenario", "metric": {"name", "better", "threshold", "window"}, "episodes", "runs",
//! "schemes": [{"name", "final_mean", "final_se", "time_to_threshold_mean",
//! "time_to_threshold_se", "runs_reaching_threshold", "curve_time_to_threshold",
//! "curve_time_to_threshold_se", "wall_s"}]}`, with a time to threshold `null` when it is
//! not reached. Two definitions sit side by side: `time_to_threshold_*` is the mean over the
//! runs that reach the threshold; `curve_time_to_threshold` is the authors' (the first
//! episode at which the run-averaged curve reaches it), with a bootstrap standard error.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use super::stats::{Better, MetricSpec, SchemeStats};

/// The paper's figures for one scheme, from the scenario file (Tables 3 and 5).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PaperFigures {
    /// Final performance, in the metric's units.
    pub final_perf: Option<f64>,
    /// Time to threshold, in episodes.
    pub time_to_threshold: Option<f64>,
}

/// The contents of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// The performance index and its threshold and window.
    pub metric: MetricSpec,
    /// Episodes per run, as configured.
    pub episodes: usize,
    /// Runs per scheme (the largest count over the schemes).
    pub runs: usize,
    /// One entry per scheme, in report order.
    pub schemes: Vec<SchemeSummary>,
}

/// One scheme's line of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SchemeSummary {
    /// Scheme name.
    pub name: String,
    /// Mean final performance across runs.
    pub final_mean: f64,
    /// Standard error of the final performance.
    pub final_se: f64,
    /// Mean time to threshold (episodes) over the runs reaching it; `None` if none does.
    pub time_to_threshold_mean: Option<f64>,
    /// Standard error of the time to threshold; `None` if no run reaches it.
    pub time_to_threshold_se: Option<f64>,
    /// How many runs reach the threshold.
    pub runs_reaching_threshold: usize,
    /// The authors' time to threshold: the first episode at which the run-averaged curve
    /// reaches it; `None` if it never does.
    #[serde(default)]
    pub curve_time_to_threshold: Option<u32>,
    /// Bootstrap standard error (over runs) of `curve_time_to_threshold`.
    #[serde(default)]
    pub curve_time_to_threshold_se: Option<f64>,
    /// Wall-clock time spent on the scheme, in s (0 when not measured).
    pub wall_s: f64,
}

impl Summary {
    /// Builds the summary from the statistics; `wall_s` gives the wall time per scheme.
    pub fn from_stats(
        scenario: &str,
        metric: &MetricSpec,
        episodes: usize,
        stats: &[SchemeStats],
        wall_s: &BTreeMap<String, f64>,
    ) -> Summary {
        Summary {
            scenario: scenario.to_string(),
            metric: metric.clone(),
            episodes,
            runs: stats.iter().map(|s| s.runs.len()).max().unwrap_or(0),
            schemes: stats
                .iter()
                .map(|s| SchemeSummary {
                    name: s.name.clone(),
                    final_mean: s.final_perf.mean,
                    final_se: s.final_perf.se,
                    time_to_threshold_mean: s.time_to_threshold.map(|t| t.mean),
                    time_to_threshold_se: s.time_to_threshold.map(|t| t.se),
                    runs_reaching_threshold: s.runs_reaching_threshold,
                    curve_time_to_threshold: s.curve_time_to_threshold,
                    curve_time_to_threshold_se: s.curve_time_to_threshold_se,
                    wall_s: wall_s.get(&s.name).copied().unwrap_or(0.0),
                })
                .collect(),
        }
    }
}

/// Writes `summary` as pretty JSON to `path`.
pub fn write_summary_json(path: &Path, summary: &Summary) -> Result<()> {
    let text = serde_json::to_string_pretty(summary).context("cannot encode summary.json")?;
    std::fs::write(path, text + "\n").with_context(|| format!("cannot write {}", path.display()))
}

/// Reads a `summary.json`.
pub fn read_summary(path: &Path) -> Result<Summary> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("cannot parse {}", path.display()))
}

/// The `summary.md` text: a header naming the scenario, metric, window, threshold, runs and
/// episodes, then one table row per scheme with our figures, the paper's (`paper`, by scheme
/// name; `—` when absent) and the wall time.
pub fn summary_markdown(summary: &Summary, paper: &BTreeMap<String, PaperFigures>) -> String {
    let m = &summary.metric;
    let better = match m.better {
        Better::Higher => "higher",
        Better::Lower => "lower",
    };
    let mut out = String::new();
    // Writing to a String cannot fail.
    let _ = writeln!(out, "# {}\n", summary.scenario);
    let _ = writeln!(
        out,
        "Scenario `{}`: metric `{}` ({better} is better), windowed mean over the last {} \
         episodes, threshold {}; {} runs of {} episodes per scheme. Final performance: each \
         run's mean over its last window, averaged over runs. Time to threshold, as the \
         authors define it: the first episode at which the run-averaged curve reaches the \
         threshold (± a bootstrap SE over runs); beside it the mean over the runs that reach \
         it on their own.\n",
        summary.scenario,
        m.name,
        m.window,
        fmt_num(m.threshold),
        summary.runs,
        summary.episodes
    );
    let _ = writeln!(
        out,
        "| Approach | Final performance (mean ± SE) | Time to threshold {0} (authors', ± \
         bootstrap SE) | Per-run time to threshold {0} (mean ± SE, runs reaching) | Paper \
         final | Paper time to threshold | Wall time (s) |",
        fmt_num(m.threshold)
    );
    out.push_str("|---|---|---|---|---|---|---|\n");
    for s in &summary.schemes {
        let ttt = match (s.time_to_threshold_mean, s.time_to_threshold_se) {
            (Some(mean), Some(se)) => format!("{mean:.1} ± {se:.1}"),
            _ => "not reached".to_string(),
        };
        let curve = match (s.curve_time_to_threshold, s.curve_time_to_threshold_se) {
            (Some(t), Some(se)) => format!("{t} ± {se:.0}"),
            (Some(t), None) => format!("{t}"),
            (None, _) => "not reached".to_string(),
        };
        let figures = paper.get(&s.name).copied().unwrap_or_default();
        let _ = writeln!(
            out,
            "| {} | {:.2} ± {:.2} | {curve} | {ttt} ({}/{}) | {} | {} | {:.1} |",
            s.name,
            s.final_mean,
            s.final_se,
            s.runs_reaching_threshold,
            summary.runs,
            figures
                .final_perf
                .map_or("—".to_string(), |v| format!("{v:.2}")),
            figures
                .time_to_threshold
                .map_or("—".to_string(), |v| format!("{v:.0}")),
            s.wall_s
        );
    }
    out
}

/// A threshold as written by a person: `40`, `30.5`.
fn fmt_num(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{v:.0}")
    } else {
        format!("{v}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    fn sample() -> Summary {
        Summary {
            scenario: "kicking-2d".to_string(),
            metric: crate::report::stats::tests::higher("scored_goal_rate", 40.0, 200),
            episodes: 2000,
            runs: 25,
            schemes: vec![
                SchemeSummary {
                    name: "DRL+NeASh-SrcHQ".to_string(),
                    final_mean: 54.5,
                    final_se: 1.25,
                    time_to_threshold_mean: Some(775.0),
                    time_to_threshold_se: Some(30.0),
                    runs_reaching_threshold: 25,
                    curve_time_to_threshold: Some(760),
                    curve_time_to_threshold_se: Some(41.5),
                    wall_s: 12.5,
                },
                SchemeSummary {
                    name: "DRL-Ind".to_string(),
                    final_mean: 20.0,
                    final_se: 0.5,
                    time_to_threshold_mean: None,
                    time_to_threshold_se: None,
                    runs_reaching_threshold: 0,
                    curve_time_to_threshold: None,
                    curve_time_to_threshold_se: None,
                    wall_s: 3.0,
                },
            ],
        }
    }

    fn keys(v: &Value) -> Vec<&str> {
        let mut k: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        k.sort_unstable();
        k
    }

    #[test]
    fn summary_json_has_exactly_the_specified_keys_and_types() {
        let v: Value = serde_json::to_value(sample()).unwrap();
        assert_eq!(
            keys(&v),
            ["episodes", "metric", "runs", "scenario", "schemes"]
        );
        assert!(v["scenario"].is_string());
        assert_eq!(v["episodes"].as_u64(), Some(2000));
        assert_eq!(v["runs"].as_u64(), Some(25));
        let m = &v["metric"];
        assert_eq!(keys(m), ["better", "name", "threshold", "window"]);
        assert_eq!(m["better"], "higher");
        assert_eq!(m["name"], "scored_goal_rate");
        assert_eq!(m["threshold"].as_f64(), Some(40.0));
        assert_eq!(m["window"].as_u64(), Some(200));
        let schemes = v["schemes"].as_array().unwrap();
        assert_eq!(schemes.len(), 2);
        for s in schemes {
            assert_eq!(
                keys(s),
                [
                    "curve_time_to_threshold",
                    "curve_time_to_threshold_se",
                    "final_mean",
                    "final_se",
                    "name",
                    "runs_reaching_threshold",
                    "time_to_threshold_mean",
                    "time_to_threshold_se",
                    "wall_s"
                ]
            );
            assert!(s["name"].is_string());
            assert!(s["final_mean"].is_f64() && s["final_se"].is_f64());
            assert!(s["runs_reaching_threshold"].is_u64());
            assert!(s["wall_s"].is_f64());
        }
        assert_eq!(schemes[0]["time_to_threshold_mean"].as_f64(), Some(775.0));
        assert_eq!(schemes[0]["time_to_threshold_se"].as_f64(), Some(30.0));
        assert!(schemes[1]["time_to_threshold_mean"].is_null());
        assert!(schemes[1]["time_to_threshold_se"].is_null());
        assert_eq!(schemes[0]["curve_time_to_threshold"].as_u64(), Some(760));
        assert!(schemes[1]["curve_time_to_threshold"].is_null());
        let lower = serde_json::to_value(Better::Lower).unwrap();
        assert_eq!(lower, "lower");
    }

    #[test]
    fn summary_json_round_trips_through_a_file() {
        let dir = super::super::tests::scratch_dir("summary-json");
        let path = dir.join("summary.json");
        write_summary_json(&path, &sample()).unwrap();
        assert_eq!(read_summary(&path).unwrap(), sample());
        std::fs::write(&path, "{\"scenario\": 1}").unwrap();
        assert!(read_summary(&path).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn markdown_names_each_scheme_with_the_paper_figures() {
        let mut paper = BTreeMap::new();
        paper.insert(
            "DRL+NeASh-SrcHQ".to_string(),
            PaperFigures {
                final_perf: Some(54.55),
                time_to_threshold: Some(775.0),
            },
        );
        paper.insert(
            "DRL-Ind".to_string(),
            PaperFigures {
                final_perf: Some(40.16),
                time_to_threshold: None,
            },
        );
        let md = summary_markdown(&sample(), &paper);
        assert!(
            md.contains("kicking-2d") && md.contains("scored_goal_rate"),
            "{md}"
        );
        assert!(
            md.contains("last 200 episodes") && md.contains("threshold 40"),
            "{md}"
        );
        assert!(md.contains("25 runs of 2000 episodes"), "{md}");
        let neash = md
            .lines()
            .find(|l| l.starts_with("| DRL+NeASh-SrcHQ"))
            .unwrap();
        assert_eq!(
            neash,
            "| DRL+NeASh-SrcHQ | 54.50 ± 1.25 | 760 ± 42 | 775.0 ± 30.0 (25/25) | 54.55 | 775 | 12.5 |"
        );
        let ind = md.lines().find(|l| l.starts_with("| DRL-Ind")).unwrap();
        assert_eq!(
            ind,
            "| DRL-Ind | 20.00 ± 0.50 | not reached | not reached (0/25) | 40.16 | — | 3.0 |"
        );
    }

    #[test]
    fn paper_figures_parse_from_a_scenario_table() {
        let f: PaperFigures = toml::from_str("final_perf = 22.04").unwrap();
        assert_eq!(f.final_perf, Some(22.04));
        assert_eq!(f.time_to_threshold, None);
    }
}
