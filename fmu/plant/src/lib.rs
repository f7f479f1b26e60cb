//! The `NaoPlant` FMU model: the plant of [`nao_plant`] behind the shared FMI glue.
//!
//! - [`PlantModel`]: the model, and the walk clock that lets a master step by any
//!   communication step size.
//! - `params.rs`: the table, one row per variable with the [`nao_plant::PlantConfig`] field it
//!   sets and reads: the preset (`task`, `model`), the `config` string over it, and each
//!   parameter the master set over both; `README.md` beside this crate renders it.
//! - [`fmu::vr`]: the handles of what the model reads and writes itself.
#![deny(missing_docs)]

mod clock;
pub mod fmu;
mod fmu_state;
pub mod params;
mod preset;

pub use fmu::PlantModel;
