#![allow(non_snake_case)] // the crate is named after the FMU's modelIdentifier, as FMI requires
//! The `NaoPlant` FMU binary: every fmi2 function, from the shared glue, over
//! [`plant_fmu::PlantModel`].
fmi2::export_fmu!(plant_fmu::PlantModel);
