//! A first-order lag `T y' = u − y`, advanced over each communication step by its exact
//! discretisation for an input held over the step.
#![allow(non_snake_case)] // FMI variable names follow Modelica's lowerCamel convention

use fmu_from_struct::prelude::*;

#[derive(Fmu, Default)]
#[fmu_from_struct(fmi_version = 2)]
pub struct RustLag {
    #[fmu_from_struct(parameter)]
    #[fmu_from_struct(start_value = 0.5)]
    pub timeConstant: f64,
    #[fmu_from_struct(input)]
    pub u: f64,
    #[fmu_from_struct(output)]
    pub y: f64,
}

impl FmuFunctions for RustLag {
    fn do_step(&mut self, _current_time: f64, time_step: f64) {
        self.y += (self.u - self.y) * (1.0 - (-time_step / self.timeConstant).exp());
    }
}
