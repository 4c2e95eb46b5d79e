//! The `ScaraClosedLoop` FMU: every `fmi2*` function of the FMI 2.0 common and
//! co-simulation API, exported from this cdylib for
//! [`scara_fmu::models::ClosedLoopFmu`].
#![allow(non_snake_case)]

scara_fmu::export_fmi2!(scara_fmu::models::ClosedLoopFmu);
