//! The controller as the continuous-time design the paper analyses: its states (the observer
//! (10) or the high-gain observer, the fuzzy parameters of (19), the integral of (29), d2hat_i of
//! (33), the filter (57) and the prefilter) are integrated by a solver outside it, which sets the
//! time and the states and reads their derivatives (Model Exchange). The derivatives are the
//! same right-hand sides the sampled controller's Euler update takes one step of
//! ([`Controller::rates`]); the voltages (34) are the evaluation for the pose at the present
//! time (no sample is held, whatever `output_timing` says).
//!
//! Two pieces of the sampled controller have no continuous form and change here:
//! * the prefilter (not in the paper) becomes its continuous limit p' = q + 2 omega (c - p),
//!   q' = omega^2 (c - p) per coordinate, and the controller uses its state p;
//! * Remark 4's adaptation needs s_i', which the sampled controller estimates by a difference
//!   of two samples and which needs the measurement's derivative here: `robust_term` = 2 is
//!   refused.
//!
//! The sign terms of (32)-(33) stay as they are: the right-hand side is discontinuous at s_i = 0
//! and a variable-step solver meets it with short steps (docs/tools.md, "Model Exchange").

use super::{Controller, ObserverKind, ReferenceSample, RobustTerm};
use crate::controller_params::ControllerParams;
use crate::fuzzy::{RULES5, RULES6, RuleBase};
use crate::params::ParamError;
use fmu_decl::Declared;

/// The number of continuous states besides the fuzzy parameters ([`small_state_names`] in the
/// order of the state vector).
pub const SMALL_STATES: usize = 23;

/// The length of the continuous state vector: [`SMALL_STATES`], then theta_1 (729) and
/// theta_2 (243) in rule order.
pub const CONTINUOUS_LEN: usize = SMALL_STATES + RULES6 + RULES5;

const THETA1: std::ops::Range<usize> = SMALL_STATES..SMALL_STATES + RULES6;
const THETA2: std::ops::Range<usize> = SMALL_STATES + RULES6..CONTINUOUS_LEN;

impl Controller {
    /// The continuous-time controller at `t0` for the measurement `pose` and the reference
    /// inputs `input`, started as [`Controller::following`] starts the sampled one; `Err` for
    /// `robust_term` = 2, which has no continuous form.
    pub fn continuous(
        p: ControllerParams,
        t0: f64,
        pose: [f64; 3],
        input: ReferenceSample,
    ) -> Result<Self, ParamError> {
        if p.robust_term == RobustTerm::BoundaryLayer {
            return Err(ParamError::new(
                ControllerParams::NAMES.robust_term,
                2.0,
                "must be 1 under Model Exchange: Remark 4's adaptation needs s_i', which the continuous-time controller cannot take from the pose alone (the Co-Simulation interface estimates it from two samples)",
            ));
        }
        let mut ctrl = Self::following(p, t0, pose, input)?;
        ctrl.continuous = true;
        ctrl.cache = None;
        Ok(ctrl)
    }

    /// Whether this is the continuous-time controller.
    pub fn is_continuous(&self) -> bool {
        self.continuous
    }

    /// The time of the next evaluation (continuous time: the solver's).
    pub fn set_time(&mut self, t: f64) {
        self.state.t = t;
    }

    /// The continuous states in the order [`CONTINUOUS_LEN`] describes.
    pub fn write_continuous_states(&self, x: &mut [f64; CONTINUOUS_LEN]) {
        let mut state = self.state;
        pack(&mut state, x);
        let (head, theta2) = x.split_at_mut(THETA2.start);
        self.rules.write_theta(
            (&mut head[THETA1]).try_into().expect("729 values"),
            theta2.try_into().expect("243 values"),
        );
    }

    /// Sets the continuous states from `x` (the order of [`Controller::write_continuous_states`]).
    pub fn set_continuous_states(&mut self, x: &[f64; CONTINUOUS_LEN]) {
        let mut k = 0;
        for (_, part) in small_states(&mut self.state) {
            let n = part.len();
            part.copy_from_slice(&x[k..k + n]);
            k += n;
        }
        self.rules = RuleBase::from_theta(
            x[THETA1].try_into().expect("729 values"),
            x[THETA2].try_into().expect("243 values"),
        );
        self.cache = None;
    }

    /// The time derivatives of the continuous states at the present time and states for the
    /// measurement `pose`, in the order of [`Controller::write_continuous_states`]; the states
    /// of the observer not in use (and of the prefilter when it is off) have derivative 0. Of
    /// the sampled controller: the right-hand sides its next Euler update takes (for the
    /// voltages of `pose`).
    pub fn derivatives(&mut self, pose: [f64; 3], dx: &mut [f64; CONTINUOUS_LEN]) {
        let (ev, sample) = self.evaluated(pose);
        // s_i' enters Remark 4's adaptation only, which the continuous-time form refuses.
        let s_dot = if self.continuous {
            [0.0; 2]
        } else {
            self.sampled_s_dot(ev.s)
        };
        let r = self.rates(&ev, &sample, ev.big_u, s_dot);
        let p = &self.p;
        // The rates, in a state of their own, laid out as the states are.
        let mut d = super::ControllerState::zeroed();
        match p.observer {
            ObserverKind::AdaptiveFuzzy => (d.pose_hat, d.z) = (r.pose_hat, r.z),
            ObserverKind::HighGain => (d.hgo_p, d.hgo_q) = (r.hgo_p, r.hgo_q),
        }
        (d.integral, d.d2_hat, d.filt) = (r.integral, r.d2_hat, r.filt);
        if p.prefilter > 0.0 {
            let w = p.prefilter;
            for (c, meas) in pose.into_iter().enumerate() {
                let innov = meas - self.state.pf_pose[c];
                d.pf_pose[c] = self.state.pf_rate[c] + 2.0 * w * innov;
                d.pf_rate[c] = w * w * innov;
            }
        }
        pack(&mut d, dx);
        let (head, theta2) = dx.split_at_mut(THETA2.start);
        self.rules.write_rates(
            r.law,
            (p.mu, p.sigma, r.drive),
            (&mut head[THETA1]).try_into().expect("729 values"),
            theta2.try_into().expect("243 values"),
        );
    }
}

/// A block of continuous states: the names of its numbers and the numbers.
type Block<'a> = (&'static [&'static str], &'a mut [f64]);

/// The continuous states of `s` besides the fuzzy parameters, in the order of the state vector
/// ([`SMALL_STATES`]), each block with the names its numbers have as the controller FMU's
/// variables: the one place that order is written (the FMU's declaration is checked against
/// [`small_state_names`]). x_hat, y_hat, phi_hat, z1, z2 (10); the integrals of (29); d2hat_1,
/// d2hat_2 (33); v_f, omega_f (57); the high-gain observer's p and q of x, y, phi; the
/// prefilter's p and q of x, y, phi.
fn small_states(s: &mut super::ControllerState) -> [Block<'_>; 9] {
    [
        (
            &["observer.x_hat", "observer.y_hat", "observer.phi_hat"],
            &mut s.pose_hat,
        ),
        (&["observer.z1", "observer.z2"], &mut s.z),
        (&["sliding.integral1", "sliding.integral2"], &mut s.integral),
        (&["robust.d2_hat1", "robust.d2_hat2"], &mut s.d2_hat),
        (&["filter.v_f", "filter.omega_f"], &mut s.filt),
        (&["hgo.p_x", "hgo.p_y", "hgo.p_phi"], &mut s.hgo_p),
        (&["hgo.q_x", "hgo.q_y", "hgo.q_phi"], &mut s.hgo_q),
        (
            &["prefilter.p_x", "prefilter.p_y", "prefilter.p_phi"],
            &mut s.pf_pose,
        ),
        (
            &["prefilter.q_x", "prefilter.q_y", "prefilter.q_phi"],
            &mut s.pf_rate,
        ),
    ]
}

/// The names of the [`SMALL_STATES`] continuous states in the order of the state vector, as
/// [`small_states`] gives them.
pub fn small_state_names() -> [&'static str; SMALL_STATES] {
    let mut names = [""; SMALL_STATES];
    let mut k = 0;
    for (block, values) in small_states(&mut super::ControllerState::zeroed()) {
        assert_eq!(block.len(), values.len(), "one name per number: {block:?}");
        names[k..k + block.len()].copy_from_slice(block);
        k += block.len();
    }
    assert_eq!(k, SMALL_STATES);
    names
}

/// [`small_states`] of `s` into the front of `x`.
fn pack(s: &mut super::ControllerState, x: &mut [f64]) {
    let mut k = 0;
    for (_, part) in small_states(s) {
        x[k..k + part.len()].copy_from_slice(part);
        k += part.len();
    }
    debug_assert_eq!(k, SMALL_STATES);
}

#[cfg(test)]
mod tests;
