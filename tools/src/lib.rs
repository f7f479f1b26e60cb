//! The naodrl tools: the co-simulation master, the experiment runner, packing and simulating
//! FMUs, benchmarks, and the zenoh commands. The binary (`src/main.rs`) only parses flags and
//! dispatches here.
//!
//! # Brief overview
//!
//! - [`master`]: steps the controller against the plant, Gauss-Seidel, through
//!   [`fmi2::Slave`] (natively or through the packed FMUs).
//! - [`runner`]: a scenario's schemes and runs on all cores, checkpoints and resume, and the
//!   [`report`]s; [`scenario`] reads the TOML files; [`ablation`] runs a scenario under a
//!   list of variants; [`sweep`] cuts a run into shards for other machines and merges them
//!   back, and [`slurm`] writes the Slurm job array that runs them.
//! - [`pack`], [`simulate`], [`ssp`]: FMUs out, any FMU simulated alone, the loop as SSP.
//! - [`bench`]: `naodrl bench`; [`tune`]: the hill climbing of the paper's parameters;
//!   [`rollout`]: a controller from given start poses, as the authors' reference rows.
//! - [`robot`]: the bridge, the emulated robot, the recorder, the message codec.
#![deny(missing_docs)]

pub mod ablation;
pub mod bench;
pub mod cli;
pub mod master;
pub mod pack;
pub mod report;
pub mod robot;
pub mod rollout;
pub mod runner;
pub mod scenario;
pub mod simulate;
pub mod slurm;
pub mod ssp;
pub mod sweep;
pub mod tune;
