//! The naodrl command's subcommands. The binary (`src/main.rs`) only parses flags and
//! dispatches here or to [`experiment`], the library of the master, the runner and the
//! reports (`naodrl run`, `merge`, `plot`).
//!
//! # Brief overview
//!
//! - [`slurm`] writes the Slurm job array that runs a run's shards ([`experiment::sweep`]).
//! - [`simulate`], [`ssp`]: any FMU simulated alone, the loop as SSP.
//! - [`bench`]: `naodrl bench`; [`tune`]: the hill climbing of the paper's parameters;
//!   [`rollout`]: a controller from given start poses, as the authors' reference rows.
//! - [`robot`]: the bridge, the emulated robot, the recorder, the message codec.
#![deny(missing_docs)]

pub mod bench;
pub mod cli;
pub mod robot;
pub mod rollout;
pub mod simulate;
pub mod slurm;
pub mod ssp;
pub mod tune;
