//! `wmr_baseline.fmu`: the textbook controller of `wmr_model::baseline` (the kinematic
//! controller (16), a filtered differentiator of the measured pose, a PI loop per wheel with
//! anti-windup) as an FMI 2.0 and 3.0 Co-Simulation FMU with the interface of
//! `wmr_controller.fmu`: the measured pose and the reference robot in, the voltages out
//! (docs/baseline.md).
//!
//! A sampled-data controller with one sample of computation delay: fmi2DoStep evaluates at the
//! step's start from the pose set there and shows that evaluation from the step's end on. No
//! output depends on an input at the same communication point, so every master order gives the
//! same result, and a read changes nothing.

use fmu_core::{
    Capabilities, DefaultExperiment, Model, ModelError, ModelInfo, StateVisitor, StepError,
    StepReport,
};
use fmu_decl::Declared;
use wmr_model::baseline::{Baseline, BaselineParams};
use wmr_model::reference::ReferenceSample;

/// Every variable of the baseline (the names the controller uses keep their meaning).
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct BaselineVars {
    /// Measured x of C (the only measurements are x, y, phi: output feedback)
    #[var(input, unit = "m")]
    pub x: f64,
    /// Measured y of C
    #[var(input, unit = "m")]
    pub y: f64,
    /// Measured heading, not wrapped
    #[var(input, unit = "rad")]
    pub phi: f64,
    /// The reference robot's x (eq. 13), used with reference = 2
    #[var(input, unit = "m")]
    pub x_ref: f64,
    /// The reference robot's y (eq. 13), used with reference = 2
    #[var(input, unit = "m")]
    pub y_ref: f64,
    /// The reference robot's heading (eq. 13), used with reference = 2
    #[var(input, unit = "rad")]
    pub phi_ref: f64,
    /// The reference robot's linear velocity v_r (eq. 13), used with reference = 2
    #[var(input, unit = "m/s", start = 0.5)]
    pub v_ref: f64,
    /// The reference robot's angular velocity omega_r (eq. 13), used with reference = 2
    #[var(input, unit = "rad/s", start = 1.0)]
    pub omega_ref: f64,
    /// Right wheel actuator voltage, clipped to u_max
    #[var(output, unit = "V")]
    pub u1: f64,
    /// Left wheel actuator voltage, clipped to u_max
    #[var(output, unit = "V")]
    pub u2: f64,
    /// Reference robot x (eq. 13) in use: internal, or the input x_ref
    #[var(output, unit = "m")]
    pub x_r: f64,
    /// Reference robot y (eq. 13) in use
    #[var(output, unit = "m")]
    pub y_r: f64,
    /// Reference robot heading (eq. 13) in use
    #[var(output, unit = "rad")]
    pub phi_r: f64,
    /// Tracking error e1 (eq. 14) of the measured pose
    #[var(output, unit = "m")]
    pub e1: f64,
    /// Tracking error e2 (eq. 14)
    #[var(output, unit = "m")]
    pub e2: f64,
    /// Tracking error e3 = phi_r - phi (eq. 14)
    #[var(output, unit = "rad")]
    pub e3: f64,
    /// Estimate of v from the differentiated pose
    #[var(output, unit = "m/s")]
    pub v_hat: f64,
    /// Estimate of omega from the differentiated heading
    #[var(output, unit = "rad/s")]
    pub omega_hat: f64,
    /// Velocity error v_c - v_hat (the controller's e_theta1)
    #[var(output, unit = "m/s")]
    pub e_v: f64,
    /// Velocity error omega_c - omega_hat (the controller's e_theta2)
    #[var(output, unit = "rad/s")]
    pub e_omega: f64,
    /// Linear velocity command (eq. 16)
    #[var(output, unit = "m/s")]
    pub v_c: f64,
    /// Angular velocity command (eq. 16)
    #[var(output, unit = "rad/s")]
    pub omega_c: f64,
    /// Estimated right wheel speed (v_hat + R omega_hat) / r
    #[var(output, unit = "rad/s")]
    pub w1_hat: f64,
    /// Estimated left wheel speed (v_hat - R omega_hat) / r
    #[var(output, unit = "rad/s")]
    pub w2_hat: f64,
    /// Commanded right wheel speed (v_c + R omega_c) / r
    #[var(output, unit = "rad/s")]
    pub w1_c: f64,
    /// Commanded left wheel speed (v_c - R omega_c) / r
    #[var(output, unit = "rad/s")]
    pub w2_c: f64,
    /// Whether a voltage is clipped to u_max
    #[var(output)]
    pub saturated: bool,
    #[var(flatten)]
    pub params: BaselineParams,
}

impl BaselineVars {
    fn pose(&self) -> [f64; 3] {
        [self.x, self.y, self.phi]
    }

    fn reference_input(&self) -> ReferenceSample {
        ReferenceSample {
            pose: [self.x_ref, self.y_ref, self.phi_ref],
            v_r: self.v_ref,
            omega_r: self.omega_ref,
        }
    }
}

static INFO: ModelInfo = ModelInfo {
    model_name: "WmrBaseline",
    model_identifier: "wmr_baseline",
    description: "Baseline tracking controller of a wheeled mobile robot: kinematic controller (Kanayama et al.), velocities from a filtered differentiator of the measured pose, a PI loop per wheel with anti-windup; measured pose in, actuator voltages out",
    default_experiment: DefaultExperiment {
        start: 0.0,
        stop: 20.0,
        step: 1e-3,
    },
    capabilities: Capabilities::ALL,
    units: wmr_model::UNITS,
    documentation: include_str!("documentation.html"),
    resources: &[],
};

/// The baseline as an FMI model.
#[derive(Debug, Clone)]
pub struct WmrBaseline {
    baseline: Baseline,
}

impl Model for WmrBaseline {
    type Vars = BaselineVars;
    // 2: the record is the baseline's visit of its fields, the saturated flag a flag (version
    // 1 read it from past the last value written and lost it).
    const STATE_VERSION: u32 = 2;
    // advance undoes a step that leaves the finite numbers itself.
    const RESTORES_FAILED_STEPS: bool = true;
    // FMI 3.0 Scheduled Execution: one sample per tick of the clock `sample`, as one fmi3DoStep.
    const SCHEDULED_EXECUTION: bool = true;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn configure(vars: &BaselineVars, start_time: f64) -> Result<Self, ModelError> {
        Baseline::new(vars.params, start_time, vars.pose(), vars.reference_input())
            .map(|baseline| Self { baseline })
            .map_err(ModelError::new)
    }

    /// The held evaluation: it does not depend on the inputs set since the last step.
    fn calculate(&mut self, v: &mut BaselineVars) {
        let ev = self.baseline.held();
        [v.u1, v.u2] = ev.u;
        [v.x_r, v.y_r, v.phi_r] = ev.pose_r;
        [v.e1, v.e2, v.e3] = ev.e;
        [v.v_hat, v.omega_hat] = ev.vel_hat;
        [v.v_c, v.omega_c] = ev.vel_c;
        [v.e_v, v.e_omega] = [0, 1].map(|i| ev.vel_c[i] - ev.vel_hat[i]);
        [v.w1_hat, v.w2_hat] = ev.wheel_hat;
        [v.w1_c, v.w2_c] = ev.wheel_c;
        v.saturated = ev.saturated;
    }

    fn do_step(&mut self, v: &BaselineVars, t: f64, h: f64) -> Result<StepReport, StepError> {
        self.baseline.set_reference_input(v.reference_input());
        self.baseline
            .advance(t, v.pose(), h)
            .map_err(|why| StepError::Diverged(why.to_string()))?;
        Ok(StepReport::default())
    }

    fn health(&self) -> Result<(), String> {
        self.baseline.health().map_err(str::to_string)
    }

    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        self.baseline.visit_state(v);
    }
}

fmi2_export::export_fmi2!(WmrBaseline);
fmi3_export::export_fmi3!(WmrBaseline);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declaration_is_consistent_and_has_the_controllers_interface() {
        fmu_core::declaration::check::<WmrBaseline>().unwrap();
        let t = BaselineVars::table();
        let names: Vec<_> = t.iter().map(|v| v.name).collect();
        for name in [
            "x",
            "y",
            "phi",
            "x_ref",
            "y_ref",
            "phi_ref",
            "v_ref",
            "omega_ref",
            "u1",
            "u2",
            "reference",
            "u_max",
            "k1",
        ] {
            assert!(names.contains(&name), "{name}");
        }
        BaselineParams::default().validate().unwrap();
    }
}
