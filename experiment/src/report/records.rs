//! The CSV files of a run directory: `episodes.csv` (one row per episode of every scheme and
//! run, appended as runs finish and read back for `naodrl plot` and resume) and `curves.csv`
//! (the averaged learning curves).
//!
//! `episodes.csv` columns, in order: `scheme, run, episode, return, steps, end_cause, goal,
//! speed_pct, fault_pct, fitness, metric, epsilon, beta`. An absent optional value is an empty
//! cell. Floats are written in their shortest round-trip form, so reading a file back gives the
//! same records bit for bit.

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::Path;

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use super::stats::SchemeStats;

/// The header of `episodes.csv`, in column order.
pub const EPISODE_COLUMNS: [&str; 13] = [
    "scheme",
    "run",
    "episode",
    "return",
    "steps",
    "end_cause",
    "goal",
    "speed_pct",
    "fault_pct",
    "fitness",
    "metric",
    "epsilon",
    "beta",
];

/// One learning episode of one run of one scheme: a row of `episodes.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Scheme name, e.g. `DRL+NeASh-SrcHQ`.
    pub scheme: String,
    /// Run index within the scheme.
    pub run: u32,
    /// Episode index within the run, 0-based.
    pub episode: u32,
    /// Return of the episode (sum of the common reward; column `return`).
    #[serde(rename = "return")]
    pub ret: f64,
    /// Control steps taken in the episode.
    pub steps: u32,
    /// Why the episode ended (e.g. `pushed`, `timeout`, `out_of_field`).
    pub end_cause: String,
    /// Kicking: whether a goal was scored.
    pub goal: Option<bool>,
    /// Dribbling: % of maximum forward speed, %S_Fmax.
    pub speed_pct: Option<f64>,
    /// Dribbling: % of time in fault state, %T_FS.
    pub fault_pct: Option<f64>,
    /// Dribbling: global fitness F = ((100 - %S_Fmax) + %T_FS) / 2.
    pub fitness: Option<f64>,
    /// The per-episode value of the scenario's metric: 100 * goal for kicking (its windowed
    /// mean is Eq. 4's scored goal rate), F for dribbling, steps for mountain car.
    pub metric: f64,
    /// Exploration rate epsilon during the episode.
    pub epsilon: f64,
    /// Transfer probability beta during the episode.
    pub beta: f64,
}

/// A streaming `episodes.csv` writer: the runner appends the records of each run as it
/// finishes. Rows are buffered; call [`EpisodeWriter::flush`] (or use
/// [`EpisodeWriter::write_all`]) to make them durable.
pub struct EpisodeWriter<W: Write> {
    csv: csv::Writer<W>,
}

impl EpisodeWriter<File> {
    /// Creates (or truncates) `path` and writes the header.
    pub fn create(path: &Path) -> Result<Self> {
        let file =
            File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        EpisodeWriter::new(file, true)
    }

    /// Opens `path` for appending (resume). A missing or empty file gets the header; an
    /// existing one must start with exactly [`EPISODE_COLUMNS`].
    pub fn append(path: &Path) -> Result<Self> {
        let has_content = path.exists()
            && std::fs::metadata(path)
                .with_context(|| format!("cannot stat {}", path.display()))?
                .len()
                > 0;
        if has_content {
            let mut reader = csv::Reader::from_path(path)
                .with_context(|| format!("cannot open {}", path.display()))?;
            let header = reader
                .headers()
                .with_context(|| format!("cannot read the header of {}", path.display()))?;
            if !header.iter().eq(EPISODE_COLUMNS.iter().copied()) {
                bail!(
                    "{} has columns {:?}, expected {:?}",
                    path.display(),
                    header.iter().collect::<Vec<_>>(),
                    EPISODE_COLUMNS
                );
            }
        }
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .with_context(|| format!("cannot open {} for appending", path.display()))?;
        EpisodeWriter::new(file, !has_content)
    }
}

impl<W: Write> EpisodeWriter<W> {
    /// Wraps any writer; `header` says whether to write the header row first.
    pub fn new(inner: W, header: bool) -> Result<Self> {
        let mut csv = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(inner);
        if header {
            csv.write_record(EPISODE_COLUMNS)
                .context("cannot write the episodes.csv header")?;
        }
        Ok(EpisodeWriter { csv })
    }

    /// Appends one record (buffered).
    pub fn write(&mut self, record: &EpisodeRecord) -> Result<()> {
        self.csv.serialize(record).with_context(|| {
            format!(
                "cannot write episode {} of {} run {}",
                record.episode, record.scheme, record.run
            )
        })
    }

    /// Appends the records (e.g. one finished run) and flushes them.
    pub fn write_all(&mut self, records: &[EpisodeRecord]) -> Result<()> {
        for record in records {
            self.write(record)?;
        }
        self.flush()
    }

    /// Flushes the buffered rows to the underlying writer.
    pub fn flush(&mut self) -> Result<()> {
        self.csv.flush().context("cannot flush episodes.csv")
    }

    /// Flushes and returns the underlying writer.
    pub fn into_inner(self) -> Result<W> {
        self.csv
            .into_inner()
            .map_err(|e| anyhow::anyhow!("cannot flush episodes.csv: {}", e.error()))
    }
}

/// Reads every record of the `episodes.csv` at `path`.
pub fn read_episodes(path: &Path) -> Result<Vec<EpisodeRecord>> {
    let file = File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    read_episodes_from(file).with_context(|| format!("in {}", path.display()))
}

/// Reads every record of an `episodes.csv` stream (columns matched by header name).
pub fn read_episodes_from<R: Read>(reader: R) -> Result<Vec<EpisodeRecord>> {
    let mut csv = csv::Reader::from_reader(reader);
    let mut records = Vec::new();
    for (i, row) in csv.deserialize().enumerate() {
        // Row 1 is the header, so data row i is on line i + 2.
        let record: EpisodeRecord = row.with_context(|| format!("bad row on line {}", i + 2))?;
        records.push(record);
    }
    Ok(records)
}

/// One row of `curves.csv`.
#[derive(Serialize)]
struct CurveRow<'a> {
    scheme: &'a str,
    episode: u32,
    mean: f64,
    se: f64,
    runs: usize,
}

/// Writes `curves.csv` (`scheme, episode, mean, se, runs`): per scheme and episode index (as
/// in `episodes.csv`), the mean and standard error across runs of the windowed metric, and the
/// number of runs that reached that episode.
pub fn write_curves(path: &Path, stats: &[SchemeStats]) -> Result<()> {
    let mut csv = csv::Writer::from_path(path)
        .with_context(|| format!("cannot create {}", path.display()))?;
    for scheme in stats {
        for point in &scheme.curve {
            csv.serialize(CurveRow {
                scheme: &scheme.name,
                episode: point.episode,
                mean: point.mean,
                se: point.se,
                runs: point.runs,
            })
            .with_context(|| format!("cannot write {}", path.display()))?;
        }
    }
    csv.flush()
        .with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A kicking-style record with the dribbling fields absent.
    pub(crate) fn record(scheme: &str, run: u32, episode: u32, metric: f64) -> EpisodeRecord {
        EpisodeRecord {
            scheme: scheme.to_string(),
            run,
            episode,
            ret: -1.25 + f64::from(episode),
            steps: 10 + episode,
            end_cause: "pushed".to_string(),
            goal: Some(metric > 50.0),
            speed_pct: None,
            fault_pct: None,
            fitness: None,
            metric,
            epsilon: 0.1 / 3.0,
            beta: 0.5,
        }
    }

    #[test]
    fn round_trip_keeps_every_field_including_none_cells() {
        let kick = record("DRL-Ind", 0, 0, 100.0);
        let dribble = EpisodeRecord {
            scheme: "DRL+NeASh".to_string(),
            run: 3,
            episode: 7,
            ret: 12.5,
            steps: 400,
            end_cause: "target".to_string(),
            goal: None,
            speed_pct: Some(61.0),
            fault_pct: Some(1e-3),
            fitness: Some(0.1 + 0.2),
            metric: 0.1 + 0.2,
            epsilon: 0.0,
            beta: 1.0 / 7.0,
        };
        let mut writer = EpisodeWriter::new(Vec::new(), true).unwrap();
        writer.write_all(&[kick.clone(), dribble.clone()]).unwrap();
        let bytes = writer.into_inner().unwrap();
        let text = String::from_utf8(bytes.clone()).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next().unwrap(), EPISODE_COLUMNS.join(","));
        // goal present, then three empty cells for the dribbling fields.
        assert!(lines.next().unwrap().contains(",true,,,,100"), "{text}");
        assert!(lines.next().unwrap().contains("target,,61"), "{text}");
        let back = read_episodes_from(bytes.as_slice()).unwrap();
        assert_eq!(back, vec![kick, dribble]);
    }

    #[test]
    fn append_writes_the_header_once_and_rejects_foreign_files() {
        let dir = super::super::tests::scratch_dir("append");
        let path = dir.join("episodes.csv");
        EpisodeWriter::append(&path)
            .unwrap()
            .write_all(&[record("A", 0, 0, 0.0)])
            .unwrap();
        EpisodeWriter::append(&path)
            .unwrap()
            .write_all(&[record("A", 0, 1, 100.0)])
            .unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.matches("scheme,run").count(), 1, "{text}");
        assert_eq!(read_episodes(&path).unwrap().len(), 2);

        let foreign = dir.join("other.csv");
        std::fs::write(&foreign, "a,b\n1,2\n").unwrap();
        assert!(EpisodeWriter::append(&foreign).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_malformed_row_is_an_error_naming_its_line() {
        let mut text = EPISODE_COLUMNS.join(",");
        text.push_str("\nA,0,0,1.0,5,pushed,maybe,,,,0,0,0\n");
        let err = read_episodes_from(text.as_bytes()).unwrap_err();
        assert!(format!("{err:#}").contains("line 2"), "{err:#}");
    }
}
