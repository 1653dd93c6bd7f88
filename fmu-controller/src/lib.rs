//! `wmr_controller.fmu`: the adaptive fuzzy output-feedback controller of Peng & Shi (observer
//! (10), (18), (19), kinematic controller (16), ITSMC (29)-(34)) as an FMI 2.0 Co-Simulation FMU.
//! Its variables are declared once, in [`ControllerVars`]: the measured pose and the outputs
//! here, the parameters in `wmr_model`'s [`ControllerParams`].
//!
//! A sampled-data controller: at each communication point its outputs are a function of its
//! state and the pose set at that point (direct feedthrough, declared in ModelStructure, computed
//! lazily when read); fmi2DoStep advances its states by one forward-Euler update over the step
//! using that measurement, and the voltages are held over the step by the master.
//! Steps longer than 5 ms are accepted with a logged warning (the sampled loop chatters there,
//! docs/paper-notes.md); steps at or beyond the forward-Euler stability limit (2 alpha_i, 2 / l1,
//! and 2 hgo_eps with the high-gain observer) are not taken: fmi2Discard, and the instance stays
//! at the step's start so a master can retry with a shorter step.

use fmi2_cs::{
    Capabilities, DefaultExperiment, Model, ModelError, ModelInfo, StateReader, StateWriter,
    StepError, StepReport,
};
use fmu_decl::{Declared, number};
use wmr_model::controller::{Controller, ControllerParams, ControllerState, Evaluation, STATE_LEN};
use wmr_model::controller_state::EVALUATION_LEN;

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
    #[var(output, unit = "V", depends = ["x", "y", "phi"])]
    pub u1: f64,
    /// Left wheel actuator voltage u2 = (U1 - U2)/2 (eq. 34)
    #[var(output, unit = "V", depends = ["x", "y", "phi"])]
    pub u2: f64,
    /// Reference robot x (eq. 13)
    #[var(output, unit = "m")]
    pub x_r: f64,
    /// Reference robot y (eq. 13)
    #[var(output, unit = "m")]
    pub y_r: f64,
    /// Reference robot heading (eq. 13)
    #[var(output, unit = "rad")]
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
    #[var(output, unit = "m", depends = ["x", "y", "phi"])]
    pub e1: f64,
    /// Tracking error e2 (eq. 14)
    #[var(output, unit = "m", depends = ["x", "y", "phi"])]
    pub e2: f64,
    /// Tracking error e3 = phi_r - phi (eq. 14)
    #[var(output, unit = "rad", depends = ["x", "y", "phi"])]
    pub e3: f64,
    /// Auxiliary velocity tracking error e_theta1 = v_c - v_hat
    #[var(output, unit = "m/s", depends = ["x", "y", "phi"])]
    pub e_v: f64,
    /// Auxiliary velocity tracking error e_theta2 = omega_c - omega_hat
    #[var(output, unit = "rad/s", depends = ["x", "y", "phi"])]
    pub e_omega: f64,
    /// Sliding variable s1 (eq. 29)
    #[var(output, depends = ["x", "y", "phi"])]
    pub s1: f64,
    /// Sliding variable s2 (eq. 29)
    #[var(output, depends = ["x", "y", "phi"])]
    pub s2: f64,
    /// Auxiliary linear velocity command (eq. 16)
    #[var(output, unit = "m/s", depends = ["x", "y", "phi"])]
    pub v_c: f64,
    /// Auxiliary angular velocity command (eq. 16)
    #[var(output, unit = "rad/s", depends = ["x", "y", "phi"])]
    pub omega_c: f64,
    /// Adapted robust gain d2hat_1 (eq. 33)
    #[var(output)]
    pub d2_hat1: f64,
    /// Adapted robust gain d2hat_2 (eq. 33)
    #[var(output)]
    pub d2_hat2: f64,
    #[var(flatten)]
    pub params: ControllerParams,
    #[var(start = OutputTiming::Feedthrough, min = 1, max = 2, description = "1 = voltages at the communication point from the pose set there (direct feedthrough); 2 = voltages computed in fmi2DoStep from the pose at the step's start and held until the next step (one sample of computation delay, the same in every master)")]
    pub output_timing: OutputTiming,
}

/// When the controller computes the voltages it hands out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputTiming {
    /// At the communication point, from the pose set there (direct feedthrough): exact in a
    /// Gauss-Seidel master that sets the pose before it reads the voltages.
    Feedthrough = 1,
    /// In fmi2DoStep, from the pose at the step's start, held as the output until the next
    /// step: one sample of computation delay, as a digital controller on a bench, and the same
    /// result whether a master exchanges before or after stepping.
    Delayed = 2,
}
fmu_decl::integer_enum!(OutputTiming {
    Feedthrough = 1,
    Delayed = 2
});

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
    documentation: "<h2>Equations (Peng &amp; Shi)</h2>\n<pre>tilde:   x~ = (x - x^) cos phi + (y - y^) sin phi,  y~ = -(x - x^) sin phi + (y - y^) cos phi,  phi~ = phi - phi^\nobserver (10): v^ = z1 + l2 x~,  w^ = z2 + l2 phi~\n   x^' = v^ cos phi - w^ d sin phi + l1 x~ cos phi - l1 y~ sin phi   (y^', phi^' likewise)\n   z1' = g1^ + a11 U1 + l1 l2 x~ + phi1,   z2' = g2^ + a21 U2 + l1 l2 phi~ + phi2\n(18): phi1 = x~ - (e1 + d - d cos e3),  phi2 = y~ d + phi~ - sin(e3) / k3\n(12), (8)-(9): g1^ = theta1' xi1(x^, y^, phi^, v^, w^, y~) (729 rules),  g2^ = theta2' xi2(x^, y^, phi^, v^, w^) (243 rules)\n(19): theta1' = mu1 v^ (xi1 - sigma1 sign(v^) theta1),  theta2' = mu2 w^ (xi2 - sigma2 sign(w^) theta2)\n(13): reference robot with constant v_r, omega_r (closed form)\n(14): e1 = (x_r - x) cos phi + (y_r - y) sin phi,  e2 = -(x_r - x) sin phi + (y_r - y) cos phi,  e3 = phi_r - phi\n(16): v_c = v_r cos e3 + k1 (e1 + d - d cos e3),  w_c = omega_r + k3 v_r (e2 - d sin e3) + k2 sin e3\n(57): alpha_i x_f' + x_f = x_c; its derivative replaces v_c', w_c' (Remark 6)\n(29): s_i = e_thetai - e_thetai(0) + beta_i int |e_thetai|^gamma_i sign(e_thetai),  e_theta = (v_c - v^, w_c - w^)\n(31): U1 = [v_c' - g1^ - x~ + e1 + d - d cos e3 + beta1 |e_theta1|^gamma1 sign + k11 s1 + k12 |s1|^rho sign(s1) + u_r1] / a11\n      U2 = [w_c' - g2^ - y~ d - phi~ + sin(e3)/k3 + beta2 |e_theta2|^gamma2 sign + k21 s2 + k22 |s2|^rho sign(s2) + u_r2] / a21\n(32)-(33): u_ri = (d2^_i + eta_i) sign(s_i),  d2^_i' = varsigma_i |s_i|\n(34): u1 = (U1 + U2) / 2,  u2 = (U1 - U2) / 2</pre>\n<p>Variants: <code>sliding_surface</code> = 2 uses s = e - e(0) + beta int e (comparison 1 of section V); <code>observer</code> = 2 replaces (10) by a second-order high-gain observer per measured coordinate (p' = q + 2 (c - p) / eps, q' = (c - p) / eps^2; v^ = q_x cos phi + q_y sin phi, w^ = q_phi), feeding the same controller (comparison 2); <code>robust_term</code> = 2 uses the boundary layer and adaptation of Remark 4 with s' estimated by a backward difference. <code>s0</code> &gt; 0 replaces k_i2 |s|^rho sign(s) by its chord inside |s| &lt; s0; <code>prefilter</code> &gt; 0 passes the measured pose through a critically damped alpha-beta filter of that bandwidth (per coordinate: prediction p + dt q, gains 1 - theta^2 and (1 - theta)^2 / dt, theta = exp(-prefilter dt)) before anything else uses it; <code>adaptation</code> = 2 replaces (19) by theta_i' = mu_i (xi_i e_i - sigma_i theta_i) with e = (x~, phi~) (none of these is in the paper).</p>\n<p>Initial state (at fmi2ExitInitializationMode, from the pose set in initialisation mode): x^, y^, phi^ from x_hat0.. (0), v^(0) = w^(0) = 0 (z1(0) = -l2 x~(0), z2(0) = -l2 phi~(0)), theta_i(0) = theta0, d2^_i(0) = d2_hat0, filter states = v_c(0), w_c(0), so s(0) = 0.</p>\n<p>Sampled-data semantics: outputs at a communication point come from the state and the pose set at that point (direct feedthrough of x, y, phi); fmi2DoStep makes one forward-Euler update with that pose. Steps longer than 5 ms return fmi2Warning once; steps at or beyond 2 alpha_i, 2 / l1 (and 2 hgo_eps) are not taken (fmi2Discard; the instance stays at the step's start and a shorter step can follow).</p><p>The robot parameters <code>m</code> to <code>R_a</code> are the controller's nominal model of the robot.</p>",
};

/// Steps above this return fmi2Warning once per instance: the sampled loop chatters there.
pub const LONG_STEP: f64 = 5e-3;

/// The controller as an FMI model.
#[derive(Debug, Clone)]
pub struct WmrController {
    ctrl: Controller,
    warned_long_step: bool,
    timing: OutputTiming,
    /// Feedthrough: the voltages of the last evaluation handed out, which the plant holds over
    /// the next step; the observer integrates these (a master may have read them before it set
    /// the pose of this step).
    handed_out: Option<[f64; 2]>,
    /// Delayed: the evaluation the outputs show until the next step, and d2_hat at it.
    held: (Evaluation, [f64; 2]),
}

impl Model for WmrController {
    type Vars = ControllerVars;
    // 3: the prefilter's state joined the controller state.
    const STATE_VERSION: u32 = 3;
    // do_step undoes a step that diverges itself (Controller::try_step_applied), so the layer
    // does not copy the ~10 KB of fuzzy parameters before every step.
    const RESTORES_FAILED_STEPS: bool = true;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn configure(vars: &ControllerVars, start_time: f64) -> Result<Self, ModelError> {
        let pose = [vars.x, vars.y, vars.phi];
        let mut ctrl = Controller::new(vars.params, start_time, pose).map_err(ModelError::new)?;
        let held = (ctrl.evaluate(pose), ctrl.state().d2_hat);
        Ok(Self {
            ctrl,
            warned_long_step: false,
            timing: vars.output_timing,
            handed_out: None,
            held,
        })
    }

    fn calculate(&mut self, v: &mut ControllerVars) {
        let (ev, d2_hat) = match self.timing {
            OutputTiming::Feedthrough => {
                let ev = self.ctrl.evaluate([v.x, v.y, v.phi]);
                self.handed_out = Some(ev.u);
                (ev, self.ctrl.state().d2_hat)
            }
            OutputTiming::Delayed => self.held,
        };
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
        let pose = [v.x, v.y, v.phi];
        let diverged = |why: &str| StepError::Diverged(why.to_string());
        match self.timing {
            OutputTiming::Feedthrough => {
                self.ctrl
                    .try_step_applied(t, pose, h, self.handed_out)
                    .map_err(diverged)?;
            }
            OutputTiming::Delayed => {
                // The plant holds the voltages shown since the last step; the new ones, from
                // the pose at this step's start, are shown from the end of this step on.
                let d2_hat = self.ctrl.state().d2_hat;
                let ev = self
                    .ctrl
                    .try_step_applied(t, pose, h, Some(self.held.0.u))
                    .map_err(diverged)?;
                self.held = (ev, d2_hat);
            }
        }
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

    /// The long-step warning flag, the controller state, the voltages handed out (flag and
    /// two numbers), the held evaluation and its d2_hat.
    fn save_state(&self, w: &mut StateWriter) {
        w.bool(self.warned_long_step);
        let mut values = Vec::with_capacity(STATE_LEN);
        self.ctrl.state().to_values(self.ctrl.rules(), &mut values);
        w.f64s(&values);
        w.bool(self.handed_out.is_some());
        w.f64s(&self.handed_out.unwrap_or_default());
        let mut held = Vec::with_capacity(EVALUATION_LEN + 2);
        self.held.0.to_values(&mut held);
        held.extend_from_slice(&self.held.1);
        w.f64s(&held);
    }

    fn load_state(&mut self, r: &mut StateReader) -> Result<(), ModelError> {
        let warned = r.bool("long-step warning flag")?;
        let values = r.f64s(STATE_LEN, "controller state")?;
        let (state, rules) = ControllerState::from_values(&values)
            .ok_or_else(|| ModelError::new("controller state is malformed"))?;
        let has_handed_out = r.bool("handed-out flag")?;
        let handed_out = r.f64s(2, "voltages handed out")?;
        let held = r.f64s(EVALUATION_LEN + 2, "held evaluation")?;
        self.warned_long_step = warned;
        self.ctrl.set_state(state, rules);
        self.handed_out = has_handed_out.then(|| [handed_out[0], handed_out[1]]);
        let ev = Evaluation::from_values(&held[..EVALUATION_LEN]).expect("checked length");
        self.held = (ev, [held[EVALUATION_LEN], held[EVALUATION_LEN + 1]]);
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
fmi2_cs::export_fmi2!(fmi2_cs::idle::Idle<WmrController>);

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_decl::{Kind, Value};

    #[test]
    fn declaration_is_consistent_and_its_defaults_are_section_v() {
        fmi2_cs::description::check::<WmrController>().unwrap();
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
