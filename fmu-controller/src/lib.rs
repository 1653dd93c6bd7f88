//! `wmr_controller.fmu`: the adaptive fuzzy output-feedback controller of Peng & Shi (observer
//! (10), (18), (19), kinematic controller (16), ITSMC (29)-(34)) as an FMI 2.0 Co-Simulation FMU.
//!
//! A sampled-data controller: at each communication point its outputs are a function of its
//! state and the pose set at that point (direct feedthrough, declared in ModelStructure, computed
//! lazily when read); fmi2DoStep advances its states by one forward-Euler update over the step
//! using that measurement, and the voltages are held over the step by the master.
//! Steps longer than 5 ms are accepted with a logged warning (the sampled loop chatters there,
//! PAPER-NOTES); steps at or beyond the forward-Euler stability limit (2 alpha_i, 2 / l1, and
//! 2 hgo_eps with the high-gain observer) are refused with fmi2Error.

use fmi2_cs::variables::DefaultExperiment;
use fmi2_cs::{Model, ModelError, ModelInfo, StepReport, Values, Variable};
use wmr_model::RobotParams;
use wmr_model::controller::{
    Controller, ControllerParams, ControllerState, ObserverKind, RobustTerm, STATE_LEN,
    SlidingSurface,
};
use wmr_model::fuzzy::FuzzySets;
use wmr_model::reference::Reference;

/// Value references of the Real variables (dense, in table order).
pub mod vr {
    pub const X: u32 = 0;
    pub const Y: u32 = 1;
    pub const PHI: u32 = 2;
    pub const U1: u32 = 3;
    pub const U2: u32 = 4;
    pub const X_R: u32 = 5;
    pub const Y_R: u32 = 6;
    pub const PHI_R: u32 = 7;
    pub const X_HAT: u32 = 8;
    pub const Y_HAT: u32 = 9;
    pub const PHI_HAT: u32 = 10;
    pub const V_HAT: u32 = 11;
    pub const OMEGA_HAT: u32 = 12;
    pub const E1: u32 = 13;
    pub const E2: u32 = 14;
    pub const E3: u32 = 15;
    pub const E_V: u32 = 16;
    pub const E_OMEGA: u32 = 17;
    pub const S1: u32 = 18;
    pub const S2: u32 = 19;
    pub const V_C: u32 = 20;
    pub const OMEGA_C: u32 = 21;
    pub const D2_HAT1: u32 = 22;
    pub const D2_HAT2: u32 = 23;
    pub const V_R: u32 = 24;
    pub const OMEGA_R: u32 = 25;
    pub const X_R0: u32 = 26;
    pub const Y_R0: u32 = 27;
    pub const PHI_R0: u32 = 28;
    pub const M: u32 = 29;
    pub const I: u32 = 30;
    pub const BIG_R: u32 = 31;
    pub const R: u32 = 32;
    pub const D: u32 = 33;
    pub const N: u32 = 34;
    pub const K_T: u32 = 35;
    pub const K_B: u32 = 36;
    pub const R_A: u32 = 37;
    pub const L1: u32 = 38;
    pub const L2: u32 = 39;
    pub const MU1: u32 = 40;
    pub const MU2: u32 = 41;
    pub const SIGMA1: u32 = 42;
    pub const SIGMA2: u32 = 43;
    pub const K1: u32 = 44;
    pub const K2: u32 = 45;
    pub const K3: u32 = 46;
    pub const ALPHA1: u32 = 47;
    pub const ALPHA2: u32 = 48;
    pub const BETA1: u32 = 49;
    pub const BETA2: u32 = 50;
    pub const GAMMA1: u32 = 51;
    pub const GAMMA2: u32 = 52;
    pub const K11: u32 = 53;
    pub const K12: u32 = 54;
    pub const K21: u32 = 55;
    pub const K22: u32 = 56;
    pub const RHO: u32 = 57;
    pub const ETA1: u32 = 58;
    pub const ETA2: u32 = 59;
    pub const VARSIGMA1: u32 = 60;
    pub const VARSIGMA2: u32 = 61;
    pub const EPSILON1: u32 = 62;
    pub const EPSILON2: u32 = 63;
    pub const DELTA1: u32 = 64;
    pub const DELTA2: u32 = 65;
    pub const FUZZY_C1: u32 = 66;
    pub const FUZZY_C2: u32 = 67;
    pub const FUZZY_C3: u32 = 68;
    pub const FUZZY_WIDTH: u32 = 69;
    pub const THETA0: u32 = 70;
    pub const D2_HAT0: u32 = 71;
    pub const X_HAT0: u32 = 72;
    pub const Y_HAT0: u32 = 73;
    pub const PHI_HAT0: u32 = 74;
    pub const HGO_EPS: u32 = 75;
    pub const S0: u32 = 76;
}

/// Value references of the Integer variables.
pub mod ivr {
    pub const SLIDING_SURFACE: u32 = 0;
    pub const OBSERVER: u32 = 1;
    pub const ROBUST_TERM: u32 = 2;
}

const POS: f64 = f64::MIN_POSITIVE;

/// The controller's variables (names are the interface contract).
pub static VARIABLES: [Variable; 80] = {
    use Variable as V;
    [
        V::input(
            "x",
            vr::X,
            0.0,
            Some("m"),
            "Measured x of C (the only measurements are x, y, phi: output feedback)",
        ),
        V::input("y", vr::Y, 0.0, Some("m"), "Measured y of C"),
        V::input(
            "phi",
            vr::PHI,
            0.0,
            Some("rad"),
            "Measured heading, not wrapped",
        ),
        V::output(
            "u1",
            vr::U1,
            Some("V"),
            "Right wheel actuator voltage u1 = (U1 + U2)/2 (eq. 34)",
            &["x", "y", "phi"],
        ),
        V::output(
            "u2",
            vr::U2,
            Some("V"),
            "Left wheel actuator voltage u2 = (U1 - U2)/2 (eq. 34)",
            &["x", "y", "phi"],
        ),
        V::output("x_r", vr::X_R, Some("m"), "Reference robot x (eq. 13)", &[]),
        V::output("y_r", vr::Y_R, Some("m"), "Reference robot y (eq. 13)", &[]),
        V::output(
            "phi_r",
            vr::PHI_R,
            Some("rad"),
            "Reference robot heading (eq. 13)",
            &[],
        ),
        V::output(
            "x_hat",
            vr::X_HAT,
            Some("m"),
            "Observer estimate of x (eq. 10; high-gain: p_x)",
            &[],
        ),
        V::output(
            "y_hat",
            vr::Y_HAT,
            Some("m"),
            "Observer estimate of y (eq. 10; high-gain: p_y)",
            &[],
        ),
        V::output(
            "phi_hat",
            vr::PHI_HAT,
            Some("rad"),
            "Observer estimate of phi (eq. 10; high-gain: p_phi)",
            &[],
        ),
        V::output(
            "v_hat",
            vr::V_HAT,
            Some("m/s"),
            "Observer estimate of v: z1 + l2 x_tilde (eq. 10)",
            &["x", "y", "phi"],
        ),
        V::output(
            "omega_hat",
            vr::OMEGA_HAT,
            Some("rad/s"),
            "Observer estimate of omega: z2 + l2 phi_tilde (eq. 10)",
            &["x", "y", "phi"],
        ),
        V::output(
            "e1",
            vr::E1,
            Some("m"),
            "Tracking error e1 (eq. 14)",
            &["x", "y", "phi"],
        ),
        V::output(
            "e2",
            vr::E2,
            Some("m"),
            "Tracking error e2 (eq. 14)",
            &["x", "y", "phi"],
        ),
        V::output(
            "e3",
            vr::E3,
            Some("rad"),
            "Tracking error e3 = phi_r - phi (eq. 14)",
            &["x", "y", "phi"],
        ),
        V::output(
            "e_v",
            vr::E_V,
            Some("m/s"),
            "Auxiliary velocity tracking error e_theta1 = v_c - v_hat",
            &["x", "y", "phi"],
        ),
        V::output(
            "e_omega",
            vr::E_OMEGA,
            Some("rad/s"),
            "Auxiliary velocity tracking error e_theta2 = omega_c - omega_hat",
            &["x", "y", "phi"],
        ),
        V::output(
            "s1",
            vr::S1,
            None,
            "Sliding variable s1 (eq. 29)",
            &["x", "y", "phi"],
        ),
        V::output(
            "s2",
            vr::S2,
            None,
            "Sliding variable s2 (eq. 29)",
            &["x", "y", "phi"],
        ),
        V::output(
            "v_c",
            vr::V_C,
            Some("m/s"),
            "Auxiliary linear velocity command (eq. 16)",
            &["x", "y", "phi"],
        ),
        V::output(
            "omega_c",
            vr::OMEGA_C,
            Some("rad/s"),
            "Auxiliary angular velocity command (eq. 16)",
            &["x", "y", "phi"],
        ),
        V::output(
            "d2_hat1",
            vr::D2_HAT1,
            None,
            "Adapted robust gain d2hat_1 (eq. 33)",
            &[],
        ),
        V::output(
            "d2_hat2",
            vr::D2_HAT2,
            None,
            "Adapted robust gain d2hat_2 (eq. 33)",
            &[],
        ),
        V::parameter(
            "v_r",
            vr::V_R,
            0.5,
            Some("m/s"),
            "Reference linear velocity (section V)",
        ),
        V::parameter(
            "omega_r",
            vr::OMEGA_R,
            1.0,
            Some("rad/s"),
            "Reference angular velocity (section V)",
        ),
        V::parameter(
            "x_r0",
            vr::X_R0,
            0.0,
            Some("m"),
            "Reference robot x at the start time",
        ),
        V::parameter(
            "y_r0",
            vr::Y_R0,
            0.0,
            Some("m"),
            "Reference robot y at the start time",
        ),
        V::parameter(
            "phi_r0",
            vr::PHI_R0,
            0.0,
            Some("rad"),
            "Reference robot heading at the start time",
        ),
        V::parameter(
            "m",
            vr::M,
            32.0,
            Some("kg"),
            "Nominal mass (controller model)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "I",
            vr::I,
            19.455,
            Some("kg.m2"),
            "Nominal moment of inertia; must exceed m d^2",
        )
        .bounded(Some(POS), None),
        V::parameter("R", vr::BIG_R, 0.75, Some("m"), "Nominal half axle length")
            .bounded(Some(POS), None),
        V::parameter("r", vr::R, 0.15, Some("m"), "Nominal wheel radius").bounded(Some(POS), None),
        V::parameter("d", vr::D, 0.3, Some("m"), "Nominal distance P-C").bounded(Some(0.0), None),
        V::parameter("N", vr::N, 20.0, None, "Nominal gear ratio").bounded(Some(POS), None),
        V::parameter(
            "K_T",
            vr::K_T,
            0.2639,
            Some("N.m/A"),
            "Nominal torque constant",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "K_b",
            vr::K_B,
            0.019,
            Some("V.s/rad"),
            "Nominal back-emf constant",
        )
        .bounded(Some(0.0), None),
        V::parameter(
            "R_a",
            vr::R_A,
            1.6,
            Some("Ohm"),
            "Nominal armature resistance",
        )
        .bounded(Some(POS), None),
        V::parameter("l1", vr::L1, 30.0, None, "Observer gain l1 (eq. 10)")
            .bounded(Some(POS), None),
        V::parameter(
            "l2",
            vr::L2,
            50.0,
            None,
            "Observer gain l2 (eq. 10), > 1/2 (Theorem 1)",
        )
        .bounded(Some(0.5), None),
        V::parameter("mu1", vr::MU1, 0.5, None, "Adaptation gain mu1 (eq. 19)")
            .bounded(Some(POS), None),
        V::parameter("mu2", vr::MU2, 0.5, None, "Adaptation gain mu2 (eq. 19)")
            .bounded(Some(POS), None),
        V::parameter("sigma1", vr::SIGMA1, 0.1, None, "Leakage sigma1 (eq. 19)")
            .bounded(Some(POS), None),
        V::parameter("sigma2", vr::SIGMA2, 0.1, None, "Leakage sigma2 (eq. 19)")
            .bounded(Some(POS), None),
        V::parameter("k1", vr::K1, 1.0, None, "Kinematic gain k1 (eq. 16)")
            .bounded(Some(POS), None),
        V::parameter("k2", vr::K2, 3.0, None, "Kinematic gain k2 (eq. 16)")
            .bounded(Some(POS), None),
        V::parameter("k3", vr::K3, 10.0, None, "Kinematic gain k3 (eq. 16)")
            .bounded(Some(POS), None),
        V::parameter(
            "alpha1",
            vr::ALPHA1,
            0.01,
            Some("s"),
            "Filter time constant alpha1 (eq. 57)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "alpha2",
            vr::ALPHA2,
            0.01,
            Some("s"),
            "Filter time constant alpha2 (eq. 57)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "beta1",
            vr::BETA1,
            1.0,
            None,
            "Sliding surface gain beta1 (eq. 29)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "beta2",
            vr::BETA2,
            1.0,
            None,
            "Sliding surface gain beta2 (eq. 29)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "gamma1",
            vr::GAMMA1,
            0.8,
            None,
            "Terminal exponent gamma1, 0 < gamma1 < 1 (eq. 29)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "gamma2",
            vr::GAMMA2,
            0.8,
            None,
            "Terminal exponent gamma2, 0 < gamma2 < 1 (eq. 29)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "k11",
            vr::K11,
            5.0,
            None,
            "Linear reaching gain k11 (eq. 31)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "k12",
            vr::K12,
            5.0,
            None,
            "Power reaching gain k12 (eq. 31)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "k21",
            vr::K21,
            5.0,
            None,
            "Linear reaching gain k21 (eq. 31)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "k22",
            vr::K22,
            5.0,
            None,
            "Power reaching gain k22 (eq. 31)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "rho",
            vr::RHO,
            0.3,
            None,
            "Reaching exponent rho, 0 < rho < 1 (eq. 31)",
        )
        .bounded(Some(POS), None),
        V::parameter("eta1", vr::ETA1, 0.1, None, "Robust margin eta1 (eq. 32)")
            .bounded(Some(POS), None),
        V::parameter("eta2", vr::ETA2, 0.1, None, "Robust margin eta2 (eq. 32)")
            .bounded(Some(POS), None),
        V::parameter(
            "varsigma1",
            vr::VARSIGMA1,
            0.001,
            None,
            "Adaptation gain varsigma1 (eq. 33)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "varsigma2",
            vr::VARSIGMA2,
            0.001,
            None,
            "Adaptation gain varsigma2 (eq. 33)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "epsilon1",
            vr::EPSILON1,
            0.01,
            None,
            "Boundary-layer width epsilon1 (Remark 4; robust_term = 2)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "epsilon2",
            vr::EPSILON2,
            0.01,
            None,
            "Boundary-layer width epsilon2 (Remark 4; robust_term = 2)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "delta1",
            vr::DELTA1,
            0.001,
            None,
            "Lower bound delta1 of d2hat_1 (Remark 4; robust_term = 2)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "delta2",
            vr::DELTA2,
            0.001,
            None,
            "Lower bound delta2 of d2hat_2 (Remark 4; robust_term = 2)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "fuzzy_c1",
            vr::FUZZY_C1,
            -1.25,
            None,
            "Centre of the first Gaussian fuzzy set (section V)",
        ),
        V::parameter(
            "fuzzy_c2",
            vr::FUZZY_C2,
            0.0,
            None,
            "Centre of the second Gaussian fuzzy set (section V)",
        ),
        V::parameter(
            "fuzzy_c3",
            vr::FUZZY_C3,
            1.25,
            None,
            "Centre of the third Gaussian fuzzy set (section V)",
        ),
        V::parameter(
            "fuzzy_width",
            vr::FUZZY_WIDTH,
            0.6,
            None,
            "Width of the Gaussian fuzzy sets (section V)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "theta0",
            vr::THETA0,
            0.01,
            None,
            "Initial value of every fuzzy parameter theta_i (section V)",
        ),
        V::parameter(
            "d2_hat0",
            vr::D2_HAT0,
            0.01,
            None,
            "Initial robust gains d2hat_i(0) (section V)",
        ),
        V::parameter(
            "x_hat0",
            vr::X_HAT0,
            0.0,
            Some("m"),
            "Initial observer x_hat (section V: 0)",
        ),
        V::parameter(
            "y_hat0",
            vr::Y_HAT0,
            0.0,
            Some("m"),
            "Initial observer y_hat (section V: 0)",
        ),
        V::parameter(
            "phi_hat0",
            vr::PHI_HAT0,
            0.0,
            Some("rad"),
            "Initial observer phi_hat (section V: 0)",
        ),
        V::parameter(
            "hgo_eps",
            vr::HGO_EPS,
            0.01,
            Some("s"),
            "High-gain observer parameter eps (observer = 2)",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "s0",
            vr::S0,
            0.0,
            None,
            "Half-width of a linear zone replacing |s|^rho near 0 (not in the paper; 0 = off)",
        )
        .bounded(Some(0.0), None),
        V::switch(
            "sliding_surface",
            ivr::SLIDING_SURFACE,
            1,
            1,
            2,
            "1 = integral terminal sliding surface (eq. 29), 2 = conventional integral sliding surface (section V, comparison 1)",
        ),
        V::switch(
            "observer",
            ivr::OBSERVER,
            1,
            1,
            2,
            "1 = adaptive fuzzy observer (eq. 10), 2 = high-gain observer (section V, comparison 2)",
        ),
        V::switch(
            "robust_term",
            ivr::ROBUST_TERM,
            1,
            1,
            2,
            "1 = sign law (eq. 32-33), 2 = boundary layer with the adaptation of Remark 4",
        ),
    ]
};

static INFO: ModelInfo = ModelInfo {
    model_name: "WmrController",
    model_identifier: "wmr_controller",
    description: "Adaptive fuzzy output-feedback controller of a nonholonomic wheeled mobile robot (Peng & Shi): adaptive fuzzy observer and integral terminal sliding mode control; measured pose in, actuator voltages out",
    version: env!("CARGO_PKG_VERSION"),
    variables: &VARIABLES,
    default_experiment: DefaultExperiment {
        start: 0.0,
        stop: 20.0,
        step: 1e-3,
    },
    documentation: "<h2>Equations (Peng &amp; Shi)</h2>\n<pre>tilde:   x~ = (x - x^) cos phi + (y - y^) sin phi,  y~ = -(x - x^) sin phi + (y - y^) cos phi,  phi~ = phi - phi^\nobserver (10): v^ = z1 + l2 x~,  w^ = z2 + l2 phi~\n   x^' = v^ cos phi - w^ d sin phi + l1 x~ cos phi - l1 y~ sin phi   (y^', phi^' likewise)\n   z1' = g1^ + a11 U1 + l1 l2 x~ + phi1,   z2' = g2^ + a21 U2 + l1 l2 phi~ + phi2\n(18): phi1 = x~ - (e1 + d - d cos e3),  phi2 = y~ d + phi~ - sin(e3) / k3\n(12), (8)-(9): g1^ = theta1' xi1(x^, y^, phi^, v^, w^, y~) (729 rules),  g2^ = theta2' xi2(x^, y^, phi^, v^, w^) (243 rules)\n(19): theta1' = mu1 v^ (xi1 - sigma1 sign(v^) theta1),  theta2' = mu2 w^ (xi2 - sigma2 sign(w^) theta2)\n(13): reference robot with constant v_r, omega_r (closed form)\n(14): e1 = (x_r - x) cos phi + (y_r - y) sin phi,  e2 = -(x_r - x) sin phi + (y_r - y) cos phi,  e3 = phi_r - phi\n(16): v_c = v_r cos e3 + k1 (e1 + d - d cos e3),  w_c = omega_r + k3 v_r (e2 - d sin e3) + k2 sin e3\n(57): alpha_i x_f' + x_f = x_c; its derivative replaces v_c', w_c' (Remark 6)\n(29): s_i = e_thetai - e_thetai(0) + beta_i int |e_thetai|^gamma_i sign(e_thetai),  e_theta = (v_c - v^, w_c - w^)\n(31): U1 = [v_c' - g1^ - x~ + e1 + d - d cos e3 + beta1 |e_theta1|^gamma1 sign + k11 s1 + k12 |s1|^rho sign(s1) + u_r1] / a11\n      U2 = [w_c' - g2^ - y~ d - phi~ + sin(e3)/k3 + beta2 |e_theta2|^gamma2 sign + k21 s2 + k22 |s2|^rho sign(s2) + u_r2] / a21\n(32)-(33): u_ri = (d2^_i + eta_i) sign(s_i),  d2^_i' = varsigma_i |s_i|\n(34): u1 = (U1 + U2) / 2,  u2 = (U1 - U2) / 2</pre>\n<p>Variants: <code>sliding_surface</code> = 2 uses s = e - e(0) + beta int e (comparison 1 of section V); <code>observer</code> = 2 replaces (10) by a second-order high-gain observer per measured coordinate (p' = q + 2 (c - p) / eps, q' = (c - p) / eps^2; v^ = q_x cos phi + q_y sin phi, w^ = q_phi), feeding the same controller (comparison 2); <code>robust_term</code> = 2 uses the boundary layer and adaptation of Remark 4 with s' estimated by a backward difference. <code>s0</code> &gt; 0 replaces k_i2 |s|^rho sign(s) by its chord inside |s| &lt; s0 (not in the paper).</p>\n<p>Initial state (at fmi2ExitInitializationMode, from the pose set in initialisation mode): x^, y^, phi^ from x_hat0.. (0), v^(0) = w^(0) = 0 (z1(0) = -l2 x~(0), z2(0) = -l2 phi~(0)), theta_i(0) = theta0, d2^_i(0) = d2_hat0, filter states = v_c(0), w_c(0), so s(0) = 0.</p>\n<p>Sampled-data semantics: outputs at a communication point come from the state and the pose set at that point (direct feedthrough of x, y, phi); fmi2DoStep makes one forward-Euler update with that pose. Steps longer than 5 ms return fmi2Warning once; steps at or beyond 2 alpha_i, 2 / l1 (and 2 hgo_eps) are refused.</p>",
};

/// Steps above this return fmi2Warning once per instance: the sampled loop chatters there.
pub const LONG_STEP: f64 = 5e-3;

/// The controller as an FMI model.
#[derive(Debug, Clone)]
pub struct WmrController {
    ctrl: Controller,
    warned_long_step: bool,
}

/// The nine robot parameters, which sit contiguously from `m` to `R_a` in the table in the order
/// of [`RobotParams::NAMES`] (checked by a test).
fn robot_params(v: &Values) -> RobotParams {
    let block = &v.real[vr::M as usize..=vr::R_A as usize];
    RobotParams::from_array(block.try_into().expect("m..R_a is nine values"))
}

fn params_from(v: &Values) -> Result<ControllerParams, ModelError> {
    let r = |i: u32| v.real[i as usize];
    let pair = |a: u32, b: u32| [r(a), r(b)];
    let int = |i: u32| v.integer[i as usize];
    Ok(ControllerParams {
        robot: robot_params(v),
        reference: Reference {
            v_r: r(vr::V_R),
            omega_r: r(vr::OMEGA_R),
            pose0: [r(vr::X_R0), r(vr::Y_R0), r(vr::PHI_R0)],
        },
        l1: r(vr::L1),
        l2: r(vr::L2),
        mu: pair(vr::MU1, vr::MU2),
        sigma: pair(vr::SIGMA1, vr::SIGMA2),
        k1: r(vr::K1),
        k2: r(vr::K2),
        k3: r(vr::K3),
        alpha: pair(vr::ALPHA1, vr::ALPHA2),
        beta: pair(vr::BETA1, vr::BETA2),
        gamma: pair(vr::GAMMA1, vr::GAMMA2),
        k_lin: pair(vr::K11, vr::K21),
        k_pow: pair(vr::K12, vr::K22),
        rho: r(vr::RHO),
        eta: pair(vr::ETA1, vr::ETA2),
        varsigma: pair(vr::VARSIGMA1, vr::VARSIGMA2),
        epsilon: pair(vr::EPSILON1, vr::EPSILON2),
        delta: pair(vr::DELTA1, vr::DELTA2),
        sets: FuzzySets {
            centres: [r(vr::FUZZY_C1), r(vr::FUZZY_C2), r(vr::FUZZY_C3)],
            width: r(vr::FUZZY_WIDTH),
        },
        theta0: r(vr::THETA0),
        d2_hat0: r(vr::D2_HAT0),
        observer_pose0: [r(vr::X_HAT0), r(vr::Y_HAT0), r(vr::PHI_HAT0)],
        hgo_eps: r(vr::HGO_EPS),
        s0: r(vr::S0),
        sliding_surface: SlidingSurface::from_code(int(ivr::SLIDING_SURFACE))
            .map_err(ModelError::new)?,
        observer: ObserverKind::from_code(int(ivr::OBSERVER)).map_err(ModelError::new)?,
        robust_term: RobustTerm::from_code(int(ivr::ROBUST_TERM)).map_err(ModelError::new)?,
    })
}

fn pose(v: &Values) -> [f64; 3] {
    [
        v.real[vr::X as usize],
        v.real[vr::Y as usize],
        v.real[vr::PHI as usize],
    ]
}

impl Model for WmrController {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn configure(values: &Values, start_time: f64) -> Result<Self, ModelError> {
        let p = params_from(values)?;
        let ctrl = Controller::new(p, start_time, pose(values)).map_err(ModelError::new)?;
        Ok(Self {
            ctrl,
            warned_long_step: false,
        })
    }

    fn calculate(&mut self, values: &mut Values) {
        let ev = self.ctrl.evaluate(pose(values));
        let st = self.ctrl.state();
        let outputs: [(u32, f64); 21] = [
            (vr::U1, ev.u[0]),
            (vr::U2, ev.u[1]),
            (vr::X_R, ev.pose_r[0]),
            (vr::Y_R, ev.pose_r[1]),
            (vr::PHI_R, ev.pose_r[2]),
            (vr::X_HAT, ev.estimate[0]),
            (vr::Y_HAT, ev.estimate[1]),
            (vr::PHI_HAT, ev.estimate[2]),
            (vr::V_HAT, ev.estimate[3]),
            (vr::OMEGA_HAT, ev.estimate[4]),
            (vr::E1, ev.e[0]),
            (vr::E2, ev.e[1]),
            (vr::E3, ev.e[2]),
            (vr::E_V, ev.e_theta[0]),
            (vr::E_OMEGA, ev.e_theta[1]),
            (vr::S1, ev.s[0]),
            (vr::S2, ev.s[1]),
            (vr::V_C, ev.vel_c[0]),
            (vr::OMEGA_C, ev.vel_c[1]),
            (vr::D2_HAT1, st.d2_hat[0]),
            (vr::D2_HAT2, st.d2_hat[1]),
        ];
        for (k, x) in outputs {
            values.real[k as usize] = x;
        }
    }

    fn do_step(&mut self, values: &Values, t: f64, h: f64) -> Result<StepReport, ModelError> {
        let limit = self.ctrl.max_stable_step();
        if h >= limit {
            return Err(ModelError::new(format!(
                "communicationStepSize = {h} s is at or beyond the controller's forward-Euler stability limit {limit} s (2 alpha_i, 2 / l1, 2 hgo_eps); use a shorter step"
            )));
        }
        if self.ctrl.time() != t {
            self.ctrl.set_time(t);
        }
        self.ctrl.step(pose(values), h);
        let mut report = StepReport::default();
        if h > LONG_STEP && !self.warned_long_step {
            self.warned_long_step = true;
            report.warning = Some(format!(
                "communicationStepSize = {h} s exceeds {LONG_STEP} s: the sampled-data controller makes one Euler update per step and chatters at such steps (PAPER-NOTES); results will differ from the continuous-time design"
            ));
        }
        Ok(report)
    }

    fn health(&self) -> Result<(), String> {
        self.ctrl.health().map_err(str::to_string)
    }

    fn save_state(&self, out: &mut Vec<f64>) {
        out.push(self.warned_long_step as u8 as f64);
        self.ctrl.state().to_values(out);
    }

    fn load_state(&mut self, s: &[f64]) -> Result<(), ModelError> {
        let bad = || {
            ModelError::new(format!(
                "controller state must be {} finite numbers",
                STATE_LEN + 1
            ))
        };
        let (flag, rest) = s.split_first().ok_or_else(bad)?;
        let state = ControllerState::from_values(rest).ok_or_else(bad)?;
        self.warned_long_step = *flag != 0.0;
        self.ctrl.set_state(state);
        Ok(())
    }

    fn injected_panic(values: &Values) -> bool {
        cfg!(feature = "panic-injection") && values.real[vr::ETA1 as usize] == 0.123456
    }
}

fmi2_cs::export_fmi2!(WmrController);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robot_parameters_are_contiguous_in_the_order_of_the_model() {
        assert_eq!(INFO.real_names(vr::M..=vr::R_A), RobotParams::NAMES);
    }

    #[test]
    fn table_is_consistent_and_matches_the_model_defaults() {
        INFO.check().unwrap();
        let v = Values::start(&VARIABLES);
        assert_eq!(params_from(&v).unwrap(), ControllerParams::default());
    }

    #[test]
    fn bad_switch_is_named() {
        let mut v = Values::start(&VARIABLES);
        v.integer[ivr::OBSERVER as usize] = 3;
        let e = WmrController::configure(&v, 0.0).unwrap_err();
        assert!(e.0.contains("`observer`"), "{e}");
    }
}
