//! `DrlController`: the learning core of [`drl`] behind the FMI 2.0 glue of [`fmi2`].
//!
//! Each communication step reads the plant's observation, rewards, `done` and `truncated`, runs one
//! [`drl::Controller::step`] (selection, SARSA(lambda) update, schedules) and outputs the walk
//! command. The parameters choose the task preset, the scheme and the source, and override the
//! learning parameters of Table 1; `config` may instead carry a whole drl configuration. FMU
//! states hold the full run state (weights, traces, schedules, random generator), so a master
//! can checkpoint a learning run and roll it back bit for bit.
//!
//! # Brief overview
//!
//! - [`ControllerModel`]: the [`fmi2::Model`]; its variable table is [`ControllerModel::variables`]
//!   and `README.md` beside this crate lists it with the equations.
//! - [`Params`]: the parameters as read from the variables, and the
//!   [`drl::ControllerConfig`] they make.
//! - [`vr`]: the value references.
//!
//! # Example
//!
//! ```
//! use drl_controller::{vr, ControllerModel};
//! use fmi2::{NativeInstance, Slave};
//!
//! let mut c = NativeInstance::<ControllerModel>::new("c", None)?;
//! c.setup_experiment(0.0, None)?;
//! c.enter_initialization_mode()?;
//! c.set_integer(&[vr::SEED.0], &[7])?;
//! c.exit_initialization_mode()?;
//! c.set_real(&[vr::RHO.0, vr::GAMMA.0, vr::PHI.0, vr::PSI.0], &[900.0, 5.0, -10.0, 1500.0])?;
//! c.do_step(0.0, 0.2)?;
//! let mut cmd = [0.0; 3];
//! c.get_real(&[vr::VX.0, vr::VY.0, vr::VTHETA.0], &mut cmd)?;
//! assert!((0.0..=120.0).contains(&cmd[0]));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod model;
mod params;
mod telemetry;
pub mod vr;

pub use model::ControllerModel;
pub use params::{choice_code, choice_names, parse_scheme, Params, Task};
