//! What the controller computes at one sample ([`Evaluation`]) and what it carries from one
//! sample to the next ([`ControllerState`]), with their flat numeric forms for FMU states.

use fmu_decl::state::StateVisitor;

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

impl ControllerState {
    /// Every field in one order (the fuzzy parameters are the rule base's:
    /// [`crate::controller::Controller::visit_state`] visits both).
    pub fn visit(&mut self, v: &mut (impl StateVisitor + ?Sized)) {
        v.real("controller sample time", &mut self.t);
        v.reals("observer pose estimate", &mut self.pose_hat);
        v.reals("observer z", &mut self.z);
        v.reals("sliding integrals", &mut self.integral);
        v.reals("e_theta(0)", &mut self.e_theta0);
        v.reals("d2_hat", &mut self.d2_hat);
        v.reals("filter (57) state", &mut self.filt);
        v.reals("previous s", &mut self.s_prev);
        v.real("previous sample time", &mut self.t_prev);
        v.reals("high-gain observer p", &mut self.hgo_p);
        v.reals("high-gain observer q", &mut self.hgo_q);
        v.reals("prefilter pose", &mut self.pf_pose);
        v.reals("prefilter rate", &mut self.pf_rate);
        self.held.visit(v);
        v.reals("held d2_hat", &mut self.held_d2_hat);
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

impl Evaluation {
    /// Every number in one order (the evaluation a controller holds is part of its state).
    pub fn visit(&mut self, v: &mut (impl StateVisitor + ?Sized)) {
        v.reals("held u", &mut self.u);
        v.reals("held reference pose", &mut self.pose_r);
        v.reals("held estimate", &mut self.estimate);
        v.reals("held e", &mut self.e);
        v.reals("held e_theta", &mut self.e_theta);
        v.reals("held s", &mut self.s);
        v.reals("held velocity commands", &mut self.vel_c);
        v.reals("held innovations", &mut self.tilde);
        v.reals("held g_hat", &mut self.g_hat);
        v.reals("held U", &mut self.big_u);
        v.reals("held integrands of (29)", &mut self.e_pow);
    }
}
