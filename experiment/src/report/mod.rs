//! Reports of an experiment run: from the per-episode records of every scheme and run to the
//! files of the output directory, as in the paper's section 4.
//!
//! - [`records`]: `episodes.csv` (streaming [`EpisodeWriter`], [`read_episodes`]) and
//!   `curves.csv`.
//! - [`stats`]: windowed performance index per run, learning curves with standard errors,
//!   final performance and time to threshold ([`scheme_stats`]; the definitions are on that
//!   module's page).
//! - [`summary`]: `summary.json` ([`Summary`]) and `summary.md` (a table like Tables 3 and 5).
//! - [`plot`]: `learning-curves.png` (like Figs. 5 to 7).
//!
//! [`write_reports`] writes everything but `episodes.csv` (which the runner streams);
//! [`plot_dir`] re-renders the plot of an existing directory (`naodrl plot`).

pub mod plot;
pub mod records;
pub mod stats;
pub mod summary;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Result;

pub use plot::{ensure_font, plot_learning_curves, DEFAULT_FONT};
pub use records::{read_episodes, write_curves, EpisodeRecord, EpisodeWriter, EPISODE_COLUMNS};
pub use stats::{scheme_stats, Better, MeanSe, MetricSpec, SchemeStats};
pub use summary::{
    read_summary, summary_markdown, write_summary_json, PaperFigures, SchemeSummary, Summary,
};

/// File name of the per-episode records.
pub const EPISODES_CSV: &str = "episodes.csv";
/// File name of the averaged learning curves.
pub const CURVES_CSV: &str = "curves.csv";
/// File name of the machine-readable summary.
pub const SUMMARY_JSON: &str = "summary.json";
/// File name of the summary table.
pub const SUMMARY_MD: &str = "summary.md";
/// File name of the learning-curve plot.
pub const CURVES_PNG: &str = "learning-curves.png";

/// Writes `curves.csv`, `summary.json`, `summary.md` and `learning-curves.png` into `dir`
/// from `records`, and returns the summary.
///
/// `episodes` is the configured number of episodes per run; `wall_s` the wall time per scheme
/// (s); `paper` the paper's figures per scheme for `summary.md`; `scheme_order` the order of
/// the schemes in every file (schemes of `records` not listed follow in name order). The
/// plot is written last: if it fails (e.g. the font is missing) the other files are already
/// in place and the error says why.
#[allow(clippy::too_many_arguments)] // The runner's call site names each input.
pub fn write_reports(
    dir: &Path,
    scenario: &str,
    metric: &MetricSpec,
    episodes: usize,
    records: &[EpisodeRecord],
    wall_s: &BTreeMap<String, f64>,
    paper: &BTreeMap<String, PaperFigures>,
    scheme_order: &[String],
) -> Result<Summary> {
    let stats = scheme_stats(records, metric, scheme_order)?;
    write_curves(&dir.join(CURVES_CSV), &stats)?;
    let summary = Summary::from_stats(scenario, metric, episodes, &stats, wall_s);
    write_summary_json(&dir.join(SUMMARY_JSON), &summary)?;
    let md_path = dir.join(SUMMARY_MD);
    let md = summary_markdown(&summary, paper) + "\n" + &end_causes_markdown(records, &summary);
    std::fs::write(&md_path, md)
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", md_path.display()))?;
    plot_learning_curves(&dir.join(CURVES_PNG), scenario, metric, &stats)?;
    Ok(summary)
}

/// How the episodes of each scheme ended: one row per scheme, one column per end cause, in
/// percent of all its episodes (over every run).
pub fn end_causes_markdown(records: &[EpisodeRecord], summary: &Summary) -> String {
    let mut counts: BTreeMap<&str, BTreeMap<&str, usize>> = BTreeMap::new();
    let mut causes: Vec<&str> = Vec::new();
    for r in records {
        *counts
            .entry(r.scheme.as_str())
            .or_default()
            .entry(r.end_cause.as_str())
            .or_default() += 1;
        if !causes.contains(&r.end_cause.as_str()) {
            causes.push(&r.end_cause);
        }
    }
    causes.sort_unstable();
    let mut out = format!(
        "End causes (% of all episodes of a scheme)\n\n| Approach | {} |\n|---|{}\n",
        causes.join(" | "),
        "---|".repeat(causes.len())
    );
    for s in &summary.schemes {
        let Some(c) = counts.get(s.name.as_str()) else {
            continue;
        };
        let total: usize = c.values().sum();
        let cells: Vec<String> = causes
            .iter()
            .map(|k| {
                format!(
                    "{:.1}",
                    100.0 * *c.get(k).unwrap_or(&0) as f64 / total as f64
                )
            })
            .collect();
        out.push_str(&format!("| {} | {} |\n", s.name, cells.join(" | ")));
    }
    out
}

/// Re-renders `learning-curves.png` in `dir` from its `episodes.csv`, with the scenario,
/// metric and scheme order of its `summary.json`. Returns the path of the PNG.
pub fn plot_dir(dir: &Path) -> Result<PathBuf> {
    let summary = read_summary(&dir.join(SUMMARY_JSON))?;
    let records = read_episodes(&dir.join(EPISODES_CSV))?;
    let order: Vec<String> = summary.schemes.iter().map(|s| s.name.clone()).collect();
    let stats = scheme_stats(&records, &summary.metric, &order)?;
    let png = dir.join(CURVES_PNG);
    plot_learning_curves(&png, &summary.scenario, &summary.metric, &stats)?;
    Ok(png)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use records::tests::record;

    /// A fresh, empty scratch directory unique to this process and `name`.
    pub(crate) fn scratch_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("naodrl-report-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn write_reports_then_plot_dir() {
        let dir = scratch_dir("write-reports");
        // Two schemes, two runs of 4 episodes, window 2, threshold 50 (higher).
        // "Good" metrics 0,100,100,100 (both runs): windowed 0,50,100,100 -> ttt 2, final 100.
        // "Bad"  metrics 0,0,0,100 and 0,0,0,0: windowed ..,50 / ..,0 -> ttt 4 for run 0.
        let mut records = Vec::new();
        for run in 0..2 {
            for (e, m) in [0.0, 100.0, 100.0, 100.0].into_iter().enumerate() {
                records.push(record("Good", run, e as u32, m));
            }
            let last = if run == 0 { 100.0 } else { 0.0 };
            for (e, m) in [0.0, 0.0, 0.0, last].into_iter().enumerate() {
                records.push(record("Bad", run, e as u32, m));
            }
        }
        let mut writer = EpisodeWriter::create(&dir.join(EPISODES_CSV)).unwrap();
        writer.write_all(&records).unwrap();
        let metric = crate::report::stats::tests::higher("scored_goal_rate", 50.0, 2);
        let wall = BTreeMap::from([("Good".to_string(), 1.5)]);
        let paper = BTreeMap::from([(
            "Bad".to_string(),
            PaperFigures {
                final_perf: Some(40.16),
                time_to_threshold: Some(1631.0),
            },
        )]);
        let order = vec!["Good".to_string(), "Bad".to_string()];
        let result = write_reports(&dir, "kick", &metric, 4, &records, &wall, &paper, &order);
        let font = Path::new(DEFAULT_FONT).exists();
        let summary = if font {
            result.unwrap()
        } else {
            assert!(result.is_err());
            read_summary(&dir.join(SUMMARY_JSON)).unwrap()
        };
        assert_eq!((summary.runs, summary.episodes), (2, 4));
        let good = &summary.schemes[0];
        assert_eq!(good.name, "Good");
        assert_eq!((good.final_mean, good.final_se), (100.0, 0.0));
        assert_eq!(good.time_to_threshold_mean, Some(2.0));
        assert_eq!((good.runs_reaching_threshold, good.wall_s), (2, 1.5));
        let bad = &summary.schemes[1];
        assert_eq!((bad.final_mean, bad.final_se), (25.0, 25.0));
        assert_eq!(bad.time_to_threshold_mean, Some(4.0));
        assert_eq!((bad.runs_reaching_threshold, bad.wall_s), (1, 0.0));

        let curves = std::fs::read_to_string(dir.join(CURVES_CSV)).unwrap();
        let lines: Vec<&str> = curves.lines().collect();
        assert_eq!(lines[0], "scheme,episode,mean,se,runs");
        assert_eq!(lines.len(), 1 + 8);
        assert_eq!(lines[2], "Good,1,50.0,0.0,2");
        assert_eq!(lines[8], "Bad,3,25.0,25.0,2");

        let md = std::fs::read_to_string(dir.join(SUMMARY_MD)).unwrap();
        assert!(md.contains("| Good |") && md.contains("| Bad |"), "{md}");
        assert!(md.contains("40.16") && md.contains("1631"), "{md}");
        // Every record ended "pushed": 100 % for both schemes.
        assert!(md.contains("| Approach | pushed |"), "{md}");
        assert!(
            md.contains("| Good | 100.0 |") && md.contains("| Bad | 100.0 |"),
            "{md}"
        );

        if font {
            let png = dir.join(CURVES_PNG);
            std::fs::remove_file(&png).unwrap();
            assert_eq!(plot_dir(&dir).unwrap(), png);
            assert_eq!(&std::fs::read(&png).unwrap()[..4], b"\x89PNG");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn plot_dir_without_a_summary_is_an_error() {
        let dir = scratch_dir("plot-dir-empty");
        assert!(plot_dir(&dir).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
