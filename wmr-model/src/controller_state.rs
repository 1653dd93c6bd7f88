//! What the controller computes at one sample ([`Evaluation`]) and what it carries from one
//! sample to the next ([`ControllerState`]), with their flat numeric forms for FMU states.

use crate::fuzzy::{RULES5, RULES6, RuleBase};

/// Everything the controller computes at one sample instant. Public fields are the FMU's
/// outputs; the rest feeds the Euler update.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Evaluation {
    /// Actuator voltages [u1, u2], eq. (34).
    pub u: [f64; 2],
    /// Reference pose [x_r, y_r, phi_r], eq. (13).
    pub pose_r: [f64; 3],
    /// Observer estimates [x_hat, y_hat, phi_hat, v_hat, omega_hat], eq. (10).
    pub estimate: [f64; 5],
    /// Tracking errors [e1, e2, e3], eq. (14).
    pub e: [f64; 3],
    /// Auxiliary velocity tracking errors [e_theta1, e_theta2] = [v_c - v_hat, omega_c - omega_hat].
    pub e_theta: [f64; 2],
    /// Sliding variables [s1, s2], eq. (29).
    pub s: [f64; 2],
    /// Auxiliary velocity commands [v_c, omega_c], eq. (16).
    pub vel_c: [f64; 2],
    /// Observer innovations [x_tilde, y_tilde, phi_tilde] (rotated into the robot frame).
    pub tilde: [f64; 3],
    /// Fuzzy approximations [g1_hat, g2_hat], eq. (12).
    pub g_hat: [f64; 2],
    /// [U1, U2] of (31).
    pub big_u: [f64; 2],
    /// The integrands of (29): |e_theta_i|^gamma_i sign(e_theta_i) (or e_theta_i for ISM).
    pub e_pow: [f64; 2],
}

/// The controller's dynamic state: everything that a snapshot must restore. `Copy`, so that
/// copies are plain in-place moves of its numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerState {
    /// Time of the next sample [s].
    pub t: f64,
    /// Fuzzy observer: [x_hat, y_hat, phi_hat] and [z1, z2] of (10).
    pub pose_hat: [f64; 3],
    pub z: [f64; 2],
    /// integral of |e_theta_i|^gamma_i sign(e_theta_i) in (29).
    pub integral: [f64; 2],
    /// e_theta_i(0) in (29).
    pub e_theta0: [f64; 2],
    /// d2hat_i of (32)-(33).
    pub d2_hat: [f64; 2],
    /// Filter (57) states [v_f, omega_f].
    pub filt: [f64; 2],
    /// Previous sample's s_i and time (for the s_i' estimate of Remark 4).
    pub s_prev: [f64; 2],
    pub t_prev: f64,
    /// High-gain observer positions p and rates q for x, y, phi.
    pub hgo_p: [f64; 3],
    pub hgo_q: [f64; 3],
    /// Measurement prefilter: the filtered pose and its rate at the last sample.
    pub pf_pose: [f64; 3],
    pub pf_rate: [f64; 3],
    /// `output_timing` = 2: the evaluation the outputs show until the next step (made in the
    /// last step from the pose at its start), and d2hat_i at that evaluation.
    pub held: Evaluation,
    pub held_d2_hat: [f64; 2],
}

/// Number of f64 values in [`ControllerState::to_values`].
pub const STATE_LEN: usize = 1 + 3 + 2 + RULES6 + RULES5 + 2 * 5 + 1 + 6 + 6 + EVALUATION_LEN + 2;

impl ControllerState {
    /// The state and the fuzzy parameters `rules` (theta_1, theta_2 of eq. 19, in rule order)
    /// as a flat, pointer-free list of numbers (for serialisation), in a fixed order.
    pub fn to_values(&self, rules: &RuleBase, out: &mut Vec<f64>) {
        out.push(self.t);
        out.extend_from_slice(&self.pose_hat);
        out.extend_from_slice(&self.z);
        let (mut theta1, mut theta2) = ([0.0; RULES6], [0.0; RULES5]);
        rules.write_theta(&mut theta1, &mut theta2);
        out.extend_from_slice(&theta1);
        out.extend_from_slice(&theta2);
        for pair in [
            &self.integral,
            &self.e_theta0,
            &self.d2_hat,
            &self.filt,
            &self.s_prev,
        ] {
            out.extend_from_slice(pair);
        }
        out.push(self.t_prev);
        out.extend_from_slice(&self.hgo_p);
        out.extend_from_slice(&self.hgo_q);
        out.extend_from_slice(&self.pf_pose);
        out.extend_from_slice(&self.pf_rate);
        self.held.to_values(out);
        out.extend_from_slice(&self.held_d2_hat);
    }

    /// The inverse of [`Self::to_values`]; `None` if the length is wrong or a value is not finite.
    pub fn from_values(v: &[f64]) -> Option<(Self, RuleBase)> {
        if v.len() != STATE_LEN || v.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let mut it = v.iter().copied();
        let mut take = |out: &mut [f64]| out.iter_mut().for_each(|o| *o = it.next().unwrap());
        let mut s = Self::zeroed();
        let mut t = [0.0];
        take(&mut t);
        s.t = t[0];
        take(&mut s.pose_hat);
        take(&mut s.z);
        let (mut theta1, mut theta2) = ([0.0; RULES6], [0.0; RULES5]);
        take(&mut theta1);
        take(&mut theta2);
        let rules = RuleBase::from_theta(&theta1, &theta2);
        take(&mut s.integral);
        take(&mut s.e_theta0);
        take(&mut s.d2_hat);
        take(&mut s.filt);
        take(&mut s.s_prev);
        take(&mut t);
        s.t_prev = t[0];
        take(&mut s.hgo_p);
        take(&mut s.hgo_q);
        take(&mut s.pf_pose);
        take(&mut s.pf_rate);
        let mut held = [0.0; EVALUATION_LEN];
        take(&mut held);
        s.held = Evaluation::from_values(&held)?;
        take(&mut s.held_d2_hat);
        Some((s, rules))
    }

    pub(crate) fn zeroed() -> Self {
        Self {
            t: 0.0,
            pose_hat: [0.0; 3],
            z: [0.0; 2],
            integral: [0.0; 2],
            e_theta0: [0.0; 2],
            d2_hat: [0.0; 2],
            filt: [0.0; 2],
            s_prev: [0.0; 2],
            t_prev: 0.0,
            hgo_p: [0.0; 3],
            hgo_q: [0.0; 3],
            pf_pose: [0.0; 3],
            pf_rate: [0.0; 3],
            held: Evaluation::default(),
            held_d2_hat: [0.0; 2],
        }
    }
}

/// The number of values of an [`Evaluation`] in [`Evaluation::to_values`].
pub const EVALUATION_LEN: usize = 28;

impl Evaluation {
    /// Every number, in a fixed order (FMU states of a controller that holds its outputs).
    pub fn to_values(&self, out: &mut Vec<f64>) {
        let parts: [&[f64]; 11] = [
            &self.u,
            &self.pose_r,
            &self.estimate,
            &self.e,
            &self.e_theta,
            &self.s,
            &self.vel_c,
            &self.tilde,
            &self.g_hat,
            &self.big_u,
            &self.e_pow,
        ];
        parts.iter().for_each(|p| out.extend_from_slice(p));
    }

    /// The inverse of [`Evaluation::to_values`]; `None` unless `v` has [`EVALUATION_LEN`]
    /// numbers.
    pub fn from_values(v: &[f64]) -> Option<Self> {
        if v.len() != EVALUATION_LEN {
            return None;
        }
        let mut ev = Evaluation::default();
        let mut rest = v;
        let mut take = |dst: &mut [f64]| {
            let (a, b) = rest.split_at(dst.len());
            dst.copy_from_slice(a);
            rest = b;
        };
        take(&mut ev.u);
        take(&mut ev.pose_r);
        take(&mut ev.estimate);
        take(&mut ev.e);
        take(&mut ev.e_theta);
        take(&mut ev.s);
        take(&mut ev.vel_c);
        take(&mut ev.tilde);
        take(&mut ev.g_hat);
        take(&mut ev.big_u);
        take(&mut ev.e_pow);
        Some(ev)
    }
}
