//! `DrlController`: the learning core of [`drl`] behind the FMI 2.0 glue of [`fmi2`].
//!
//! Each communication step reads the plant's observation, rewards, `done` and `truncated`, runs one
//! [`drl::Controller::step`] (selection, SARSA(lambda) update, schedules) and outputs the walk
//! command. `task`, `scheme` and `source` choose the preset of Tables 1 and 2, `config` may
//! replace it with a whole drl configuration, and every other parameter the master sets
//! applies over either; one it does not set keeps the preset's (or the config's) value. FMU
//! states hold the full run state (weights, traces, schedules, random generator), so a master
//! can checkpoint a learning run and roll it back bit for bit.
//!
//! # Brief overview
//!
//! - [`ControllerModel`]: the [`fmi2::Model`].
//! - `params.rs`: the table, one row per variable with the [`Settings`] field it sets
//!   (the drl configuration and the instance's own); `README.md` beside this crate renders
//!   it (`cargo test --release -p naodrl-controller-fmu -- --ignored regenerate_readme_table`
//!   regenerates the table).
//! - [`vr`]: the handles of what the model reads and writes itself.
//!
//! # Example
//!
//! ```
//! use drl_controller::{vr, ControllerModel};
//! use fmi2::{Model, NativeInstance, Slave};
//!
//! let mut c = NativeInstance::<ControllerModel>::new("c", None)?;
//! c.setup_experiment(0.0, None)?;
//! c.enter_initialization_mode()?;
//! let seed = ControllerModel::variables().into_iter().find(|v| v.name == "seed").unwrap();
//! c.set_integer(&[seed.vr], &[7])?;
//! c.exit_initialization_mode()?;
//! c.set_real(&[vr::RHO.0, vr::GAMMA.0, vr::PHI.0, vr::PSI.0], &[900.0, 5.0, -10.0, 1500.0])?;
//! c.do_step(0.0, 0.2)?;
//! let mut cmd = [0.0; 3];
//! c.get_real(&[vr::VX.0, vr::VY.0, vr::VTHETA.0], &mut cmd)?;
//! assert!((0.0..=120.0).contains(&cmd[0]));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod fmu_state;
mod model;
mod params;
mod settings;
mod telemetry;
pub mod vr;

pub use model::ControllerModel;
pub use nao_plant::Task;
pub use params::value_of;
pub use settings::{name, parse, Settings, Source};
