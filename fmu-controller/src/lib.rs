//! `wmr_controller.fmu`: the adaptive fuzzy output-feedback controller of Peng & Shi (observer
//! (10), (18), (19), kinematic controller (16), ITSMC (29)-(34)) as an FMI 2.0 Co-Simulation FMU.
//! Its variables are declared once, in [`ControllerVars`]: the measured pose and the outputs
//! here, the parameters in `wmr_model`'s [`ControllerParams`].
//!
//! A sampled-data controller: fmi2DoStep advances its states by one forward-Euler update over
//! the step, using the pose set at its start. By default (`output_timing` = 2) it also computes
//! the voltages there and shows them from the step's end until the next step (one sample of
//! computation delay), so no output depends on an input at the same communication point and
//! every master order gives the same result; `output_timing` = 1 computes them at the
//! communication point from the pose set there (direct feedthrough, declared in ModelStructure).
//! Reading an output never changes the simulation (docs/design.md, "One result in every master").
//! Steps longer than 5 ms are accepted with a logged warning (the sampled loop chatters there,
//! docs/paper-notes.md); steps at or beyond the forward-Euler stability limit (2 alpha_i, 2 / l1,
//! and 2 hgo_eps with the high-gain observer) are not taken: fmi2Discard, and the instance stays
//! at the step's start so a master can retry with a shorter step.

use fmu_core::{
    Capabilities, DefaultExperiment, Model, ModelError, ModelInfo, StateReader, StateWriter,
    StepError, StepReport,
};
use fmu_decl::{Declared, number};
use wmr_model::controller::{
    Controller, ControllerParams, ControllerState, ReferenceSample, STATE_LEN,
};

/// Every variable of the controller (names are the interface contract).
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct ControllerVars {
    /// Measured x of C (the only measurements are x, y, phi: output feedback)
    #[var(input, unit = "m")]
    pub x: f64,
    /// Measured y of C
    #[var(input, unit = "m")]
    pub y: f64,
    /// Measured heading, not wrapped
    #[var(input, unit = "rad")]
    pub phi: f64,
    /// Right wheel actuator voltage u1 = (U1 + U2)/2 (eq. 34)
    #[var(output, unit = "V", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub u1: f64,
    /// Left wheel actuator voltage u2 = (U1 - U2)/2 (eq. 34)
    #[var(output, unit = "V", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub u2: f64,
    /// Reference robot x (eq. 13) in use: internal, or the input x_ref
    #[var(output, unit = "m", depends = ["x_ref"])]
    pub x_r: f64,
    /// Reference robot y (eq. 13) in use: internal, or the input y_ref
    #[var(output, unit = "m", depends = ["y_ref"])]
    pub y_r: f64,
    /// Reference robot heading (eq. 13) in use: internal, or the input phi_ref
    #[var(output, unit = "rad", depends = ["phi_ref"])]
    pub phi_r: f64,
    /// Observer estimate of x (eq. 10; high-gain: p_x)
    #[var(output, unit = "m")]
    pub x_hat: f64,
    /// Observer estimate of y (eq. 10; high-gain: p_y)
    #[var(output, unit = "m")]
    pub y_hat: f64,
    /// Observer estimate of phi (eq. 10; high-gain: p_phi)
    #[var(output, unit = "rad")]
    pub phi_hat: f64,
    /// Observer estimate of v: z1 + l2 x_tilde (eq. 10)
    #[var(output, unit = "m/s", depends = ["x", "y", "phi"])]
    pub v_hat: f64,
    /// Observer estimate of omega: z2 + l2 phi_tilde (eq. 10)
    #[var(output, unit = "rad/s", depends = ["x", "y", "phi"])]
    pub omega_hat: f64,
    /// Tracking error e1 (eq. 14)
    #[var(output, unit = "m", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub e1: f64,
    /// Tracking error e2 (eq. 14)
    #[var(output, unit = "m", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub e2: f64,
    /// Tracking error e3 = phi_r - phi (eq. 14)
    #[var(output, unit = "rad", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub e3: f64,
    /// Auxiliary velocity tracking error e_theta1 = v_c - v_hat
    #[var(output, unit = "m/s", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub e_v: f64,
    /// Auxiliary velocity tracking error e_theta2 = omega_c - omega_hat
    #[var(output, unit = "rad/s", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub e_omega: f64,
    /// Sliding variable s1 (eq. 29)
    #[var(output, depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub s1: f64,
    /// Sliding variable s2 (eq. 29)
    #[var(output, depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub s2: f64,
    /// Auxiliary linear velocity command (eq. 16)
    #[var(output, unit = "m/s", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub v_c: f64,
    /// Auxiliary angular velocity command (eq. 16)
    #[var(output, unit = "rad/s", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub omega_c: f64,
    /// Adapted robust gain d2hat_1 (eq. 33)
    #[var(output)]
    pub d2_hat1: f64,
    /// Adapted robust gain d2hat_2 (eq. 33)
    #[var(output)]
    pub d2_hat2: f64,
    /// The parameters, `reference` last.
    #[var(flatten)]
    pub params: ControllerParams,
    /// The reference robot's x (eq. 13), used with reference = 2 (declared after the
    /// parameters, so the value references of earlier releases stay as they were)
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
}

impl ControllerVars {
    /// The reference robot of the inputs.
    fn reference_input(&self) -> ReferenceSample {
        ReferenceSample {
            pose: [self.x_ref, self.y_ref, self.phi_ref],
            v_r: self.v_ref,
            omega_r: self.omega_ref,
        }
    }
}

static INFO: ModelInfo = ModelInfo {
    model_name: "WmrController",
    model_identifier: "wmr_controller",
    description: "Adaptive fuzzy output-feedback controller of a nonholonomic wheeled mobile robot (Peng & Shi): adaptive fuzzy observer and integral terminal sliding mode control; measured pose in, actuator voltages out",
    version: env!("CARGO_PKG_VERSION"),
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

/// Steps above this return fmi2Warning once per instance: the sampled loop chatters there.
pub const LONG_STEP: f64 = 5e-3;

/// The controller as an FMI model.
#[derive(Debug, Clone)]
pub struct WmrController {
    ctrl: Controller,
    warned_long_step: bool,
}

impl Model for WmrController {
    type Vars = ControllerVars;
    // 4: the held evaluation joined the controller state, the voltages last read left it.
    // 5: the reference inputs joined the variables.
    const STATE_VERSION: u32 = 5;
    // do_step undoes a step that diverges itself (Controller::advance), so the layer does not
    // copy the ~10 KB of fuzzy parameters before every step.
    const RESTORES_FAILED_STEPS: bool = true;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn configure(vars: &ControllerVars, start_time: f64) -> Result<Self, ModelError> {
        let pose = [vars.x, vars.y, vars.phi];
        let ctrl = Controller::following(vars.params, start_time, pose, vars.reference_input())
            .map_err(ModelError::new)?;
        Ok(Self {
            ctrl,
            warned_long_step: false,
        })
    }

    /// The outputs of `Controller::outputs`: a read changes nothing a later step or read sees.
    fn calculate(&mut self, v: &mut ControllerVars) {
        self.ctrl.set_reference_input(v.reference_input());
        let (ev, d2_hat) = self.ctrl.outputs([v.x, v.y, v.phi]);
        [v.u1, v.u2] = ev.u;
        [v.x_r, v.y_r, v.phi_r] = ev.pose_r;
        [v.x_hat, v.y_hat, v.phi_hat, v.v_hat, v.omega_hat] = ev.estimate;
        [v.e1, v.e2, v.e3] = ev.e;
        [v.e_v, v.e_omega] = ev.e_theta;
        [v.s1, v.s2] = ev.s;
        [v.v_c, v.omega_c] = ev.vel_c;
        [v.d2_hat1, v.d2_hat2] = d2_hat;
    }

    fn do_step(&mut self, v: &ControllerVars, t: f64, h: f64) -> Result<StepReport, StepError> {
        let limit = self.ctrl.max_stable_step();
        if h >= limit {
            return Err(StepError::Rejected(format!(
                "communicationStepSize = {} s is at or beyond the controller's forward-Euler stability limit {} s (2 alpha_i, 2 / l1, 2 hgo_eps)",
                number(h),
                number(limit)
            )));
        }
        self.ctrl.set_reference_input(v.reference_input());
        self.ctrl
            .advance(t, [v.x, v.y, v.phi], h)
            .map_err(|why| StepError::Diverged(why.to_string()))?;
        let mut report = StepReport::default();
        if h > LONG_STEP && !self.warned_long_step {
            self.warned_long_step = true;
            report.warning = Some(format!(
                "communicationStepSize = {} s exceeds {LONG_STEP} s: the sampled-data controller makes one Euler update per step and chatters at such steps (docs/paper-notes.md); results will differ from the continuous-time design",
                number(h)
            ));
        }
        Ok(report)
    }

    fn health(&self) -> Result<(), String> {
        self.ctrl.health().map_err(str::to_string)
    }

    /// The long-step warning flag and the controller state (with the held evaluation).
    fn save_state(&self, w: &mut StateWriter) {
        w.bool(self.warned_long_step);
        let mut values = Vec::with_capacity(STATE_LEN);
        self.ctrl.state().to_values(self.ctrl.rules(), &mut values);
        w.f64s(&values);
    }

    fn load_state(&mut self, r: &mut StateReader) -> Result<(), ModelError> {
        let warned = r.bool("long-step warning flag")?;
        let values = r.f64s(STATE_LEN, "controller state")?;
        let (state, rules) = ControllerState::from_values(&values)
            .ok_or_else(|| ModelError::new("controller state is malformed"))?;
        self.warned_long_step = warned;
        self.ctrl.set_state(state, rules);
        Ok(())
    }

    /// Test feature: `eta1` = 0.123456 panics in fmi2DoStep, 0.234567 in the fmi2SetReal that
    /// sets it, 0.345678 in fmi2SetFMUstate.
    fn injected_panic(v: &ControllerVars, function: &str) -> bool {
        let at = match v.params.eta[0] {
            0.123456 => "fmi2DoStep",
            0.234567 => "fmi2SetReal",
            0.345678 => "fmi2SetFMUstate",
            _ => return false,
        };
        cfg!(feature = "panic-injection") && function == at
    }
}

#[cfg(not(feature = "idle"))]
fmi2_cs::export_fmi2!(WmrController);
#[cfg(not(feature = "idle"))]
fmi3_cs::export_fmi3!(WmrController);
#[cfg(feature = "idle")]
fmi2_cs::export_fmi2!(fmu_core::idle::Idle<WmrController>);

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_decl::{Kind, Value};

    #[test]
    fn declaration_is_consistent_and_its_defaults_are_section_v() {
        fmu_core::declaration::check::<WmrController>().unwrap();
        assert_eq!(
            ControllerVars::default().params,
            ControllerParams::default()
        );
        ControllerParams::default().validate().unwrap();
        let t = ControllerVars::table();
        assert_eq!([t[0].name, t[3].name, t[24].name], ["x", "u1", "v_r"]);
    }

    #[test]
    fn every_integer_in_its_declared_range_is_accepted() {
        let mut v = ControllerVars::default();
        for (i, var) in ControllerVars::table().iter().enumerate() {
            if var.kind == Kind::Integer {
                let (lo, hi) = (var.min.unwrap() as i32, var.max.unwrap() as i32);
                for code in lo..=hi {
                    v.set(i, Value::Integer(code)).unwrap();
                }
                assert!(v.set(i, Value::Integer(hi + 1)).is_err(), "{}", var.name);
            }
        }
    }
}
