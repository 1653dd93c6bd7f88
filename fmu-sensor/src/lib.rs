//! `wmr_sensor.fmu`: the pose sensor of `wmr_model::sensor` (noise, resolution, transport delay,
//! lost samples) as an FMI 2.0 Co-Simulation FMU, between the plant and the controller. With
//! every parameter at its default the outputs equal the inputs exactly.

use fmu_core::{
    Capabilities, DefaultExperiment, Model, ModelError, ModelInfo, StateVisitor, StepError,
    StepReport,
};
use fmu_decl::Declared;
use wmr_model::sensor::{DELAY_SAMPLES, Sensor, SensorParams};

/// Every variable of the sensor (names are the interface contract).
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct SensorVars {
    /// True x of C
    #[var(input, unit = "m")]
    pub x: f64,
    /// True y of C
    #[var(input, unit = "m")]
    pub y: f64,
    /// True heading, not wrapped
    #[var(input, unit = "rad")]
    pub phi: f64,
    /// Measured x: noise, resolution, delay and lost samples applied
    #[var(output, unit = "m", depends = ["x", "y", "phi"])]
    pub x_meas: f64,
    /// Measured y
    #[var(output, unit = "m", depends = ["x", "y", "phi"])]
    pub y_meas: f64,
    /// Measured heading
    #[var(output, unit = "rad", depends = ["x", "y", "phi"])]
    pub phi_meas: f64,
    #[var(flatten)]
    pub params: SensorParams,
}

static INFO: ModelInfo = ModelInfo {
    model_name: "WmrSensor",
    model_identifier: "wmr_sensor",
    description: "Pose sensor of a wheeled mobile robot bench: white Gaussian noise, resolution, transport delay and lost samples on x, y, phi; an exact copy by default",
    default_experiment: DefaultExperiment {
        start: 0.0,
        stop: 20.0,
        step: 1e-3,
    },
    capabilities: Capabilities::ALL,
    units: wmr_model::UNITS,
    documentation: "<h2>Measurement</h2>\n<p>At each communication point k the sensor draws its noise n_k ~ N(0, diag(sigma_xy, sigma_xy, sigma_phi)^2) and its loss (probability <code>dropout</code>) once, from a SplitMix64 stream seeded by <code>seed</code>. The sample of point k is round((pose_k + n_k) / quantum) * quantum (no rounding for a zero quantum), or the previous sample if it is lost. The output at point t is the newest sample taken at or before t - <code>delay</code>: the delay is realised in whole communication steps; before the first such sample, the first sample. The outputs are direct feedthrough of x, y, phi when <code>delay</code> = 0. The RNG state and the delay line are part of the FMU state.</p>\n<h2>Tunable parameters</h2>\n<p>Noise (<code>sigma_xy</code>, <code>sigma_phi</code>), resolution (<code>quantum_xy</code>, <code>quantum_phi</code>), <code>delay</code> and <code>dropout</code> may be set between steps: resolution and delay act on the outputs at once, noise and dropout from the next communication point (the present point's were drawn when it began); they are checked by the same rules, and are part of the FMU state. A delay switched on starts with an empty delay line, which holds the first new sample until the delay has passed. The <code>seed</code> is fixed: one run is one random sequence.</p>",
    resources: &[],
};

/// The sensor as an FMI model.
#[derive(Debug)]
pub struct WmrSensor {
    sensor: Sensor,
    /// The short-delay-line warning was given (once per instance, not per step).
    warned: bool,
}

impl Clone for WmrSensor {
    fn clone(&self) -> Self {
        Self {
            sensor: self.sensor.clone(),
            warned: self.warned,
        }
    }

    /// In place: the rollback copy before each step allocates nothing.
    fn clone_from(&mut self, source: &Self) {
        self.sensor.clone_from(&source.sensor);
        self.warned = source.warned;
    }
}

fn pose(v: &SensorVars) -> [f64; 3] {
    [v.x, v.y, v.phi]
}

impl Model for WmrSensor {
    type Vars = SensorVars;
    // 2: the record is the sensor's visit of its fields (typed, the delay line counted).
    const STATE_VERSION: u32 = 2;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn configure(vars: &SensorVars, start_time: f64) -> Result<Self, ModelError> {
        Sensor::new(vars.params, start_time, pose(vars))
            .map(|sensor| Self {
                sensor,
                warned: false,
            })
            .map_err(ModelError::new)
    }

    fn retune(&mut self, vars: &SensorVars) -> Result<(), ModelError> {
        self.sensor.retune(vars.params).map_err(ModelError::new)
    }

    fn calculate(&mut self, v: &mut SensorVars) {
        [v.x_meas, v.y_meas, v.phi_meas] = self.sensor.output(pose(v));
    }

    fn do_step(&mut self, v: &SensorVars, t: f64, h: f64) -> Result<StepReport, StepError> {
        self.sensor.step(pose(v), t + h);
        let mut report = StepReport::default();
        let p = self.sensor.params();
        if !self.warned && p.delay > 0.0 && p.delay / h > DELAY_SAMPLES as f64 - 2.0 {
            self.warned = true;
            report.warning = Some(format!(
                "delay = {} s spans more than the {DELAY_SAMPLES} samples the sensor keeps at steps of {} s: the delay is shortened",
                fmu_decl::number(p.delay),
                fmu_decl::number(h)
            ));
        }
        Ok(report)
    }

    fn health(&self) -> Result<(), String> {
        Ok(())
    }

    /// The warning flag, then the sensor's state.
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        v.flag("delay warning flag", &mut self.warned);
        self.sensor.visit_state(v);
    }
}

fmi2_export::export_fmi2!(WmrSensor);
fmi3_export::export_fmi3!(WmrSensor);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declaration_is_consistent() {
        fmu_core::declaration::check::<WmrSensor>().unwrap();
        let names: Vec<_> = SensorVars::table().iter().map(|v| v.name).collect();
        assert_eq!(
            names[..6],
            ["x", "y", "phi", "x_meas", "y_meas", "phi_meas"]
        );
    }
}
