//! The experiments of naodrl: the co-simulation master, the runner and its reports, as a
//! library. The `naodrl` command (`tools/`) parses flags and calls here; a notebook or another
//! tool can do the same.
//!
//! # Brief overview
//!
//! - [`master`]: steps the controller against the plant, Gauss-Seidel, through
//!   [`fmi2::Slave`] (natively or through the packed FMUs).
//! - [`scenario`]: the TOML scenario files, each key checked against the FMUs' variable
//!   tables; [`ablation`] runs a scenario under a list of variants.
//! - [`runner`]: a scenario's schemes and runs on all cores, checkpoints and resume, and the
//!   [`report`]s (episodes.csv, curves, summary.json, plots).
//! - [`sweep`]: cuts a run into shards for other machines and merges them back.
//! - [`pack`]: the two FMUs, written from the models' own tables (`--via fmu` runs them).
//! - [`args`]: what a run is asked to do, the flags of `naodrl run`.
#![deny(missing_docs)]

pub mod ablation;
pub mod args;
pub mod master;
pub mod pack;
pub mod report;
pub mod runner;
pub mod scenario;
pub mod sweep;
