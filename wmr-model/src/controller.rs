//! The adaptive fuzzy output-feedback controller of sections III-IV as a sampled-data controller:
//! at each sample instant it takes the measured pose q = [x, y, phi] (the only measurement),
//! computes the voltages from its state and that measurement (direct feedthrough), and holds them
//! until the next sample; its own states advance by one explicit Euler update per sample, using
//! the measurement of that instant (docs/paper-notes.md, "Discretisation of the controller").
//!
//! Pieces, with the paper's equations:
//! * observer: the adaptive fuzzy observer (10) with phi_1, phi_2 of (18) and the adaptation law
//!   (19), or (comparison 2 of section V) a high-gain observer;
//! * reference robot (13) (see [`crate::reference`]), tracking errors (14), kinematic controller
//!   (16), first-order filter (57) whose derivative stands in for the derivative of v_c, omega_c
//!   (Remark 6);
//! * integral terminal sliding surface (29) (or the conventional integral surface of comparison
//!   1), control law (31), robust term (32) with adaptation (33) (or the boundary layer of
//!   Remark 4), voltages (34);
//! * not in the paper, off by default: a prefilter on the measured pose ([`crate::prefilter`]),
//!   whose output every piece above then uses in place of the measurement.

use crate::math;
use fmu_decl::state::StateVisitor;

use crate::fuzzy::{RULES5, RULES6, RuleBase};
use crate::params::{ParamError, check};
use crate::prefilter;
use crate::{sig_pow, sign};

pub use crate::controller_params::{
    Adaptation, ControllerParams, ObserverKind, OutputTiming, ReferenceSource, RobustTerm,
    SlidingSurface,
};
pub use crate::reference::ReferenceSample;

pub use crate::controller_state::{ControllerState, Evaluation};

/// The controller: parameters, state, and the scratch of the last evaluation (no allocation
/// after construction).
#[derive(Debug)]
pub struct Controller {
    p: ControllerParams,
    a11: f64,
    a21: f64,
    t0: f64,
    state: ControllerState,
    /// The fuzzy systems (12) and their parameters (19).
    rules: RuleBase,
    /// The reference robot of the inputs, as last set ([`ReferenceSource::Inputs`]).
    input: ReferenceSample,
    /// The last evaluation and the measurement and time it was made for.
    cache: Option<([f64; 3], f64, Evaluation, Sample)>,
    /// The continuous-time controller ([`Controller::continuous`]): no sample is held and the
    /// prefilter is its continuous limit.
    continuous: bool,
}

impl Clone for Controller {
    fn clone(&self) -> Self {
        Self {
            p: self.p,
            a11: self.a11,
            a21: self.a21,
            t0: self.t0,
            state: self.state,
            rules: self.rules,
            input: self.input,
            cache: self.cache,
            continuous: self.continuous,
        }
    }

    /// Copies in place (an FMU state taken into an existing one): no temporary of the ~10 KB state.
    fn clone_from(&mut self, src: &Self) {
        self.p = src.p;
        self.a11 = src.a11;
        self.a21 = src.a21;
        self.t0 = src.t0;
        self.state = src.state;
        self.rules = src.rules;
        self.input = src.input;
        self.cache = src.cache;
        self.continuous = src.continuous;
    }
}

/// Observer quantities at one sample.
struct Observed {
    pose_hat: [f64; 3],
    tilde: [f64; 3],
    vel_hat: [f64; 2],
}

/// Kinematic quantities at one sample.
struct Kinematic {
    pose_r: [f64; 3],
    e: [f64; 3],
    vel_c: [f64; 2],
    /// (sin e3, cos e3).
    trig3: (f64, f64),
}

/// What an evaluation computed for the step that follows it: the pose the controller used (the
/// measurement, or the prefilter's output), the prefilter's sample, and the sines and cosines
/// (sin phi, cos phi) of that pose's heading and (sin e3, cos e3).
#[derive(Debug, Clone, Copy)]
struct Sample {
    pose: [f64; 3],
    prefiltered: Option<prefilter::Sample>,
    phi: (f64, f64),
    e3: (f64, f64),
}

impl Controller {
    /// A controller whose first sample is at `t0` with the measurement `pose` (the master sets it
    /// in initialisation mode). Observer: x_hat etc. from `observer_pose0`, and v_hat(0) =
    /// omega_hat(0) = 0, i.e. z1(0) = -l2 x_tilde(0), z2(0) = -l2 phi_tilde(0) (docs/paper-notes.md,
    /// item 4); filter (57) v_f(0) = v_c(0); e_theta(0) taken at t0 so s(0) = 0 (29).
    pub fn new(p: ControllerParams, t0: f64, pose: [f64; 3]) -> Result<Self, ParamError> {
        Self::following(p, t0, pose, p.reference.sample(0.0, p.robot.d))
    }

    /// [`Controller::new`] with the reference inputs `input` set at `t0` (used with
    /// [`ReferenceSource::Inputs`]; the internal reference ignores them).
    pub fn following(
        p: ControllerParams,
        t0: f64,
        pose: [f64; 3],
        input: ReferenceSample,
    ) -> Result<Self, ParamError> {
        p.validate()?;
        check::start_pose(t0, pose)?;
        let c = p.robot.coefficients();
        let mut state = ControllerState::zeroed();
        state.t = t0;
        state.t_prev = t0;
        state.pose_hat = p.observer_pose0;
        state.hgo_p = p.observer_pose0;
        state.d2_hat = [p.d2_hat0; 2];
        state.pf_pose = pose;
        let mut ctrl = Self {
            p,
            a11: c.a11,
            a21: c.a21,
            t0,
            state,
            rules: RuleBase::new(p.theta0),
            input,
            cache: None,
            continuous: false,
        };
        let trig = math::sin_cos(pose[2]);
        let tilde = ctrl.observe(pose, trig).tilde;
        ctrl.state.z = [-p.l2 * tilde[0], -p.l2 * tilde[2]];
        let vel_hat = ctrl.observe(pose, trig).vel_hat;
        let kin = ctrl.kinematic(pose, trig);
        ctrl.state.filt = kin.vel_c;
        ctrl.state.e_theta0 = [kin.vel_c[0] - vel_hat[0], kin.vel_c[1] - vel_hat[1]];
        // output_timing = 2 shows the evaluation at the start until the first step ends.
        ctrl.state.held = ctrl.evaluate(pose);
        ctrl.state.held_d2_hat = ctrl.state.d2_hat;
        Ok(ctrl)
    }

    pub fn params(&self) -> &ControllerParams {
        &self.p
    }

    /// The parameters `p` from the next evaluation on, the state kept: validated as
    /// [`Controller::new`] does. Only tunable parameters may differ from the present ones (the
    /// FMI layer refuses to set the others during a run): nothing derived from the fixed ones
    /// is rebuilt. On an error nothing changes.
    pub fn retune(&mut self, p: ControllerParams) -> Result<(), ParamError> {
        p.validate()?;
        self.p = p;
        self.cache = None;
        Ok(())
    }

    pub fn state(&self) -> &ControllerState {
        &self.state
    }

    /// The fuzzy systems and their parameters.
    pub fn rules(&self) -> &RuleBase {
        &self.rules
    }

    /// The dynamic state in one order, the state's fields ([`ControllerState::visit`]) then
    /// the fuzzy parameters theta_1 and theta_2 of (19) in rule order: FMU states save and
    /// restore the controller through it.
    pub fn visit_state(&mut self, v: &mut (impl StateVisitor + ?Sized)) {
        self.state.visit(v);
        let (mut theta1, mut theta2) = ([0.0; RULES6], [0.0; RULES5]);
        self.rules.write_theta(&mut theta1, &mut theta2);
        v.reals("fuzzy parameters theta_1", &mut theta1);
        v.reals("fuzzy parameters theta_2", &mut theta2);
        self.rules = RuleBase::from_theta(&theta1, &theta2);
        self.cache = None;
    }

    /// Time of the next sample.
    pub fn time(&self) -> f64 {
        self.state.t
    }

    pub fn start_time(&self) -> f64 {
        self.t0
    }

    /// A necessary (not sufficient) bound on the sample period for the forward-Euler update to
    /// be stable: 2 alpha_i for the filter (57), 2 / l1 for the observer's pose loop and, with the
    /// high-gain observer, 2 eps.
    pub fn max_stable_step(&self) -> f64 {
        let mut h = (2.0 * self.p.alpha[0])
            .min(2.0 * self.p.alpha[1])
            .min(2.0 / self.p.l1);
        if self.p.observer == ObserverKind::HighGain {
            h = h.min(2.0 * self.p.hgo_eps);
        }
        h
    }

    /// The reference robot (13) at the present sample instant: the internal one, or the inputs
    /// as last set.
    pub fn reference(&self) -> ReferenceSample {
        match self.p.reference_source {
            ReferenceSource::Internal => self
                .p
                .reference
                .sample(self.state.t - self.t0, self.p.robot.d),
            ReferenceSource::Inputs => self.input,
        }
    }

    /// The reference pose q_r (13) at the present sample instant.
    pub fn reference_pose(&self) -> [f64; 3] {
        self.reference().pose
    }

    /// Sets the reference inputs (x_ref, y_ref, phi_ref, v_ref, omega_ref) of the present
    /// instant; an evaluation made for other inputs is not reused.
    pub fn set_reference_input(&mut self, input: ReferenceSample) {
        if input != self.input {
            self.input = input;
            if self.p.reference_source == ReferenceSource::Inputs {
                self.cache = None;
            }
        }
    }

    /// `trig` = (sin phi, cos phi) of the measured heading.
    fn observe(&self, pose: [f64; 3], (sp, cp): (f64, f64)) -> Observed {
        let [x, y, phi] = pose;
        let s = &self.state;
        let pose_hat = match self.p.observer {
            ObserverKind::AdaptiveFuzzy => s.pose_hat,
            ObserverKind::HighGain => s.hgo_p,
        };
        let (dx, dy) = (x - pose_hat[0], y - pose_hat[1]);
        let tilde = [dx * cp + dy * sp, -dx * sp + dy * cp, phi - pose_hat[2]];
        let vel_hat = match self.p.observer {
            // v_hat = z1 + l2 x_tilde, omega_hat = z2 + l2 phi_tilde, eq. (10).
            ObserverKind::AdaptiveFuzzy => {
                [s.z[0] + self.p.l2 * tilde[0], s.z[1] + self.p.l2 * tilde[2]]
            }
            ObserverKind::HighGain => [s.hgo_q[0] * cp + s.hgo_q[1] * sp, s.hgo_q[2]],
        };
        Observed {
            pose_hat,
            tilde,
            vel_hat,
        }
    }

    fn kinematic(&self, pose: [f64; 3], (sp, cp): (f64, f64)) -> Kinematic {
        let d = self.p.robot.d;
        let r = self.reference();
        let pose_r = r.pose;
        let e = crate::reference::tracking_error_with(pose_r, pose, (sp, cp));
        let trig3 = math::sin_cos(e[2]);
        Kinematic {
            pose_r,
            e,
            vel_c: self.p.kinematic.commands(&r, e, trig3, d),
            trig3,
        }
    }

    /// k_i2 |s|^rho sign(s) of (31), optionally smoothed inside |s| < s0.
    fn power_term(&self, i: usize, s: f64) -> f64 {
        let (k, rho, s0) = (self.p.k_pow[i], self.p.rho, self.p.s0);
        if s.abs() < s0 {
            k * math::powf(s0, rho) * s / s0
        } else {
            k * sig_pow(s, rho)
        }
    }

    /// u_ri of (32) or Remark 4.
    fn robust(&self, i: usize, s: f64) -> f64 {
        let gain = self.state.d2_hat[i] + self.p.eta[i];
        match self.p.robust_term {
            RobustTerm::Sign => gain * sign(s),
            RobustTerm::BoundaryLayer => {
                let eps = self.p.epsilon[i];
                if s.abs() >= eps {
                    gain * sign(s)
                } else {
                    gain * s / eps
                }
            }
        }
    }

    /// Everything at the current sample instant for the measurement `pose`: the voltages (34) and
    /// every output. Repeated calls with the same measurement reuse the result.
    pub fn evaluate(&mut self, pose: [f64; 3]) -> Evaluation {
        self.evaluated(pose).0
    }

    /// The evaluation for `pose` at the current instant and the sines and cosines it used.
    fn evaluated(&mut self, pose: [f64; 3]) -> (Evaluation, Sample) {
        if let Some((q, t, ev, trig)) = &self.cache
            && *q == pose
            && *t == self.state.t
        {
            return (*ev, *trig);
        }
        let (ev, sample) = self.compute(pose);
        self.cache = Some((pose, self.state.t, ev, sample));
        (ev, sample)
    }

    fn compute(&mut self, measured: [f64; 3]) -> (Evaluation, Sample) {
        let p = self.p;
        let prefiltered = (p.prefilter > 0.0 && !self.continuous).then(|| {
            let st = &self.state;
            prefilter::sample(
                p.prefilter,
                st.t - st.t_prev,
                st.pf_pose,
                st.pf_rate,
                measured,
            )
        });
        let pose = match prefiltered {
            Some(f) => f.pose,
            // The continuous-time prefilter's output is its state.
            None if p.prefilter > 0.0 => self.state.pf_pose,
            None => measured,
        };
        let trig_phi = math::sin_cos(pose[2]);
        let obs = self.observe(pose, trig_phi);
        let kin = self.kinematic(pose, trig_phi);
        let d = p.robot.d;
        let [xt, yt, pt] = obs.tilde;
        let e1 = kin.e[0];
        let (s3, c3) = kin.trig3;
        let e_theta = [kin.vel_c[0] - obs.vel_hat[0], kin.vel_c[1] - obs.vel_hat[1]];
        let e_pow = match p.sliding_surface {
            SlidingSurface::IntegralTerminal => [
                sig_pow(e_theta[0], p.gamma[0]),
                sig_pow(e_theta[1], p.gamma[1]),
            ],
            SlidingSurface::ConventionalIntegral => e_theta,
        };
        // Eq. (29).
        let s = [0, 1]
            .map(|i| e_theta[i] - self.state.e_theta0[i] + p.beta[i] * self.state.integral[i]);
        // Fuzzy approximations (12) on Y_hat_1 = [x_hat, y_hat, phi_hat, v_hat, omega_hat, y_tilde].
        let [xh, yh, ph] = obs.pose_hat;
        // One pass over the rules: the last sample's adaptation step (19) applied, the basis
        // (8)-(9) at this sample, and g_hat = theta' xi.
        let g_hat = self
            .rules
            .evaluate(&p.sets, &[xh, yh, ph, obs.vel_hat[0], obs.vel_hat[1], yt]);
        // Derivatives of v_c, omega_c from the filter (57) (Remark 6).
        let vel_c_dot = [0, 1].map(|i| (kin.vel_c[i] - self.state.filt[i]) / p.alpha[i]);
        // Eq. (31).
        let big_u1 = (vel_c_dot[0] - g_hat[0] - xt + e1 + d - d * c3
            + p.beta[0] * e_pow[0]
            + p.k_lin[0] * s[0]
            + self.power_term(0, s[0])
            + self.robust(0, s[0]))
            / self.a11;
        let big_u2 = (vel_c_dot[1] - g_hat[1] - yt * d - pt
            + s3 / p.kinematic.k3
            + p.beta[1] * e_pow[1]
            + p.k_lin[1] * s[1]
            + self.power_term(1, s[1])
            + self.robust(1, s[1]))
            / self.a21;
        let ev = Evaluation {
            // Eq. (34).
            u: [0.5 * (big_u1 + big_u2), 0.5 * (big_u1 - big_u2)],
            pose_r: kin.pose_r,
            estimate: [xh, yh, ph, obs.vel_hat[0], obs.vel_hat[1]],
            e: kin.e,
            e_theta,
            s,
            vel_c: kin.vel_c,
            tilde: obs.tilde,
            g_hat,
            big_u: [big_u1, big_u2],
            e_pow,
        };
        let sample = Sample {
            pose,
            prefiltered,
            phi: trig_phi,
            e3: kin.trig3,
        };
        (ev, sample)
    }
}

mod continuous;
mod update;

pub use continuous::{CONTINUOUS_LEN, SMALL_STATES, small_state_names};

#[cfg(test)]
mod tests;
