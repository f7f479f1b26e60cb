#![allow(non_snake_case)] // the crate is named after the FMU's modelIdentifier, as FMI requires
//! The `DrlController` FMU binary: every fmi2 function, from the shared glue, over
//! [`drl_controller::ControllerModel`].
fmi2::export_fmu!(drl_controller::ControllerModel);
