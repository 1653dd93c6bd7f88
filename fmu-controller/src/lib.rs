//! `wmr_controller.fmu`: the adaptive fuzzy output-feedback controller of Peng & Shi (observer
//! (10), (18), (19), kinematic controller (16), ITSMC (29)-(34)) as an FMI 2.0 Co-Simulation and
//! Model Exchange FMU (and an FMI 3.0 one with Co-Simulation, Model Exchange and Scheduled
//! Execution).
//! Its variables are declared once, in [`ControllerVars`]: the measured pose and the outputs
//! here, the parameters in `wmr_model`'s
//! [`ControllerParams`](wmr_model::controller::ControllerParams).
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
//!
//! Model Exchange is the continuous-time controller of `wmr_model::controller::continuous`: its
//! 995 continuous states (`states`, `theta1`, `theta2`) and their derivatives are declared here,
//! the voltages are the evaluation for the pose set now, and `robust_term` = 2 is refused.

use fmu_core::{
    Capabilities, DefaultExperiment, Environment, Interface, Model, ModelError, ModelInfo,
    StateVisitor, StepError, StepReport,
};
use fmu_decl::number;
use wmr_model::controller::{CONTINUOUS_LEN, Controller, SMALL_STATES};
use wmr_model::fuzzy::RULES6;

mod vars;
pub use vars::ControllerVars;

static INFO: ModelInfo = ModelInfo {
    model_name: "WmrController",
    model_identifier: "wmr_controller",
    description: "Adaptive fuzzy output-feedback controller of a nonholonomic wheeled mobile robot (Peng & Shi): adaptive fuzzy observer and integral terminal sliding mode control; measured pose in, actuator voltages out",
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
    // 6: the continuous states and their derivatives joined the variables.
    // 7: the record is the controller's visit of its fields, the fuzzy parameters last.
    const STATE_VERSION: u32 = 7;
    // do_step undoes a step that diverges itself (Controller::advance), so the layer does not
    // copy the ~10 KB of fuzzy parameters before every step.
    const RESTORES_FAILED_STEPS: bool = true;
    // FMI 3.0 Scheduled Execution: one sample update per tick of the clock `sample`, as one
    // fmi3DoStep of the sampled controller (the partition of a bench's control task).
    const SCHEDULED_EXECUTION: bool = true;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn configure(vars: &ControllerVars, start_time: f64) -> Result<Self, ModelError> {
        Self::configure_in(vars, start_time, &Environment::default())
    }

    /// The sampled controller for Co-Simulation and Scheduled Execution, the continuous-time one
    /// for Model Exchange.
    fn configure_in(
        vars: &ControllerVars,
        start_time: f64,
        env: &Environment<'_>,
    ) -> Result<Self, ModelError> {
        let pose = [vars.x, vars.y, vars.phi];
        let build = match env.interface {
            Interface::CoSimulation | Interface::ScheduledExecution => Controller::following,
            Interface::ModelExchange => Controller::continuous,
        };
        let ctrl = build(vars.params, start_time, pose, vars.reference_input())
            .map_err(ModelError::new)?;
        Ok(Self {
            ctrl,
            warned_long_step: false,
        })
    }

    fn retune(&mut self, vars: &ControllerVars) -> Result<(), ModelError> {
        self.ctrl.retune(vars.params).map_err(ModelError::new)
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

    /// Model Exchange: the continuous-time controller of `wmr_model::controller::continuous`
    /// (its states: `states`, `theta1`, `theta2`).
    const MODEL_EXCHANGE: bool = true;

    fn set_time(&mut self, t: f64) {
        self.ctrl.set_time(t);
    }

    fn continuous_states(&self, x: &mut [f64]) {
        let x: &mut [f64; CONTINUOUS_LEN] = x.try_into().expect("the declared state vector");
        self.ctrl.write_continuous_states(x);
    }

    fn set_continuous_states(&mut self, x: &[f64]) {
        self.ctrl
            .set_continuous_states(x.try_into().expect("the declared state vector"));
    }

    /// The derivatives for the present pose and reference inputs.
    fn derivatives(&mut self, v: &mut ControllerVars) {
        self.ctrl.set_reference_input(v.reference_input());
        let mut dx = [0.0; CONTINUOUS_LEN];
        self.ctrl.derivatives([v.x, v.y, v.phi], &mut dx);
        let (small, theta) = dx.split_at(SMALL_STATES);
        let (theta1, theta2) = theta.split_at(RULES6);
        v.der_states.copy_from_slice(small);
        v.der_theta1.copy_from_slice(theta1);
        v.der_theta2.copy_from_slice(theta2);
    }

    fn health(&self) -> Result<(), String> {
        self.ctrl.health().map_err(str::to_string)
    }

    /// The long-step warning flag and the controller state (with the held evaluation).
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        v.flag("long-step warning flag", &mut self.warned_long_step);
        self.ctrl.visit_state(v);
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
fmi2_export::export_fmi2!(WmrController);
#[cfg(not(feature = "idle"))]
fmi3_export::export_fmi3!(WmrController);
#[cfg(feature = "idle")]
fmi2_export::export_fmi2!(fmu_core::idle::Idle<WmrController>);
