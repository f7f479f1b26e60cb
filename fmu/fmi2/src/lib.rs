//! FMI 2.0 co-simulation for naodrl: the export glue that turns a small [`Model`] into every
//! fmi2 function of a shared library, the importer that loads any FMI 2.0 co-simulation FMU
//! behind a safe API, `modelDescription.xml` writing and reading, `.fmu` packaging, and an
//! in-process adapter that runs a model through the very same glue.
//!
//! # Brief overview
//!
//! - Export: implement [`Model`] (an info header, a variable table of [`Variable`]s, `new` and
//!   `do_step`; FMU states by opting into [`Model::save`]/[`Model::load`]), then invoke
//!   [`export_fmu!`] once in a `cdylib`. The glue owns the [`Values`], enforces the state machine
//!   ([`Phase`], [`Call`]), validates every set (causality, NaN, min/max, unknown value
//!   references) and answers misuse with `fmi2Error` and a logged message; no panic crosses the C
//!   boundary. A model declares what it can do in [`Capabilities`]; Enumeration variables
//!   ([`Variable::enumeration`], read back with [`Values::item`]) get their `TypeDefinitions`.
//!   In Initialization Mode the outputs read are the model's initial values for what was set.
//! - [`Table`]: a model's declarative table, each [`Row`] a variable and the field of the
//!   model's configuration it sets and reads; [`Table::apply`] sets what the master set
//!   ([`Values::given`]: a value it did not set is `None`, not a start value in disguise), the
//!   start values come from a default configuration, and [`markdown`] renders it for a README.
//! - [`model_description`] writes `modelDescription.xml` from the same table;
//!   `ModelDescription::parse` reads one back, leniently (feature `import`).
//! - Feature `import` (the importer's dependencies: libloading, zip, quick-xml, tempfile; an FMU
//!   binary builds without it): `package::write_fmu` zips description, binary and resources
//!   into an `.fmu`; `Fmu::load` and `Fmu::instantiate` give an `Instance` that borrows its
//!   `Fmu`; errors are `ImportError` and [`CallError`] (with the FMU's log messages).
//! - [`Slave`] is what a master drives; both [`Instance`] and [`NativeInstance`] implement it,
//!   so a run through the FMU and a native run are bit-identical.
//!
//! # Example
//!
//! ```
//! use fmi2::{Environment, Model, ModelInfo, NativeInstance, RealRef, Slave, StepError, Values, Variable};
//!
//! /// y(t) = integral of k * u.
//! struct Integrator;
//! const K: RealRef = RealRef(0);
//! const U: RealRef = RealRef(1);
//! const Y: RealRef = RealRef(2);
//!
//! impl Model for Integrator {
//!     fn info() -> ModelInfo {
//!         ModelInfo { name: "Integrator".into(), identifier: "Integrator".into(), guid: "{1}".into(), ..Default::default() }
//!     }
//!     fn variables() -> Vec<Variable> {
//!         vec![
//!             Variable::real("k", K.0).parameter().start(2.0),
//!             Variable::real("u", U.0).input(),
//!             Variable::real("y", Y.0).output(),
//!         ]
//!     }
//!     fn new(values: &mut Values, _env: &Environment) -> Result<Self, String> {
//!         values.set_real(Y, 0.0);
//!         Ok(Integrator)
//!     }
//!     fn do_step(&mut self, v: &mut Values, _t: f64, h: f64) -> Result<(), StepError> {
//!         v.set_real(Y, v.real(Y) + v.real(K) * v.real(U) * h);
//!         Ok(())
//!     }
//! }
//!
//! let mut sim = NativeInstance::<Integrator>::new("i", None)?;
//! sim.setup_experiment(0.0, None)?;
//! sim.enter_initialization_mode()?;
//! assert!(sim.set_real(&[K.0], &[f64::NAN]).is_err(), "a NaN parameter is refused");
//! sim.exit_initialization_mode()?;
//! sim.set_real(&[U.0], &[1.5])?;
//! sim.do_step(0.0, 0.5)?;
//! let mut y = [0.0];
//! sim.get_real(&[Y.0], &mut y)?;
//! assert_eq!(y, [1.5]);
//! // A NaN input is accepted with fmi2Warning and reaches the model, whose guard handles it.
//! sim.set_real(&[U.0], &[f64::NAN])?;
//! // The model declares no capabilities (Capabilities::MINIMAL): a fixed step, which the glue
//! // holds it to, and the description says so.
//! assert!(sim.do_step(0.5, 0.25).is_err());
//! let xml = fmi2::model_description::<Integrator>()?;
//! assert!(xml.contains("canHandleVariableCommunicationStepSize=\"false\""));
//! assert!(xml.contains("<Unknown index=\"3\" dependencies=\"\"/>"), "no direct feedthrough");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod defaults;
mod error;
pub mod export;
pub mod ffi;
mod glue;
#[cfg(feature = "import")]
mod import;
pub mod items;
mod log;
mod macros;
#[cfg(feature = "import")]
mod md_read;
mod md_write;
mod model;
mod native;
#[cfg(feature = "import")]
pub mod package;
mod param;
mod slave;
mod state;
mod values;
mod variable;

pub use defaults::{start_values_text, with_starts, START_VALUES_FILE};
pub use error::{CallError, LogMessage};
#[cfg(feature = "import")]
pub use error::{ImportError, PackageError};
pub use ffi::Status;
pub use glue::{resource_path, Snapshot};
#[cfg(feature = "import")]
pub use import::{Fmu, Instance, StateHandle};
#[cfg(feature = "import")]
pub use md_read::{
    CoSimulation, DefaultExperimentXml, EnumerationXml, ItemXml, ModelDescription, ModelStructure,
    ModelVariables, ParseError, ScalarVariable, SimpleType, TypeAttributes, TypeDefinitions,
    UnitDefinitions, UnitXml, Unknown, Unknowns,
};
pub use md_write::{escape as xml_escape, model_description, model_description_with, TableError};
pub use model::{Capabilities, DefaultExperiment, Environment, Model, ModelInfo, StepError};
pub use native::NativeInstance;
pub use param::{
    between_markers, check_between_markers, markdown, replace_between_markers,
    write_between_markers, Row, Table,
};
pub use slave::{Slave, StepOutcome};
pub use state::{Call, Phase};
pub use values::{BooleanRef, IntegerRef, RealRef, StringRef, Values, MAX_VALUE_REFERENCE};
pub use variable::{
    Causality, EnumType, Initial, Start, StartValue, VarType, Variability, Variable,
};
