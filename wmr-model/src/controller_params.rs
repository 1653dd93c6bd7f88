//! The controller's parameters, declared once (`#[derive(Declared)]`): the nominal robot, the
//! reference robot, the gains of section V, and the switches between the paper's laws and its
//! comparisons, with the paper's conditions on them.

use fmu_decl::Declared;

use crate::fuzzy::FuzzySets;
use crate::params::{POSITIVE, ParamError, RobotParams, check};
use crate::reference::{KinematicGains, Reference};

/// Which sliding surface the ITSMC uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlidingSurface {
    /// s = e - e(0) + beta int |e|^gamma sign(e), eq. (29).
    IntegralTerminal = 1,
    /// s = e - e(0) + beta int e: the conventional integral sliding mode of comparison 1
    /// (gamma = 1, docs/paper-notes.md item 8).
    ConventionalIntegral = 2,
}

/// Which observer estimates the unmeasured velocities.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObserverKind {
    /// The adaptive fuzzy observer (10), (18), (19).
    AdaptiveFuzzy = 1,
    /// Comparison 2 of section V. The paper only cites "[27]'s method"; this is a standard
    /// second-order high-gain observer on each measured coordinate c in {x, y, phi}:
    /// p' = q + (2/eps)(c - p), q' = (c - p)/eps^2, with v_hat = q_x cos(phi) + q_y sin(phi),
    /// omega_hat = q_phi, feeding the same ITSMC (including the fuzzy approximation g_hat, whose
    /// adaptation (19) is then driven by the high-gain estimates). x_tilde, y_tilde, phi_tilde in
    /// (31) are the high-gain innovations, rotated as in (10).
    HighGain = 2,
}

/// Which robust term u_ri the ITSMC uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobustTerm {
    /// u_ri = (d2hat_i + eta_i) sign(s_i), eq. (32), with d2hat_i' = varsigma_i |s_i|, eq. (33).
    Sign = 1,
    /// Remark 4: a boundary layer of width epsilon_i on sign(s_i), and
    /// d2hat_i' = varsigma_i |s_i| sign(s_i s_i') while d2hat_i > delta_i, varsigma_i delta_i
    /// otherwise (the paper omits the dot on d2hat). s_i' is estimated by the backward difference
    /// of s_i between the last two samples.
    BoundaryLayer = 2,
}

/// Which adaptation law updates the fuzzy parameters theta_i.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Adaptation {
    /// Eq. (19) as written: theta_i' = mu_i y_i (xi_i - sigma_i sign(y_i) theta_i), driven by
    /// y = (v_hat, omega_hat).
    PaperEq19 = 1,
    /// Not in the paper: driven by the observer's output error, with sigma-modification,
    /// theta_i' = mu_i (xi_i e_i - sigma_i theta_i), e = (x_tilde, phi_tilde) of eq. (10)
    /// (docs/paper-notes.md, "An adaptation law driven by the output error").
    OutputError = 2,
}

/// When the controller computes the voltages (and every other output) it shows at a
/// communication point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputTiming {
    /// At the communication point, from the pose set there (direct feedthrough). Exact in a
    /// Gauss-Seidel master, which sets the pose before it reads the voltages; in a master that
    /// reads the voltages before it sets the pose (Jacobi), the observer integrates voltages the
    /// plant did not get (docs/design.md, "One result in every master").
    Feedthrough = 1,
    /// In the step, from the pose at the step's start, and shown from the step's end until the
    /// next step: one sample of computation delay, as a digital controller on a bench. No output
    /// depends on an input at the same point, so every master order gives the same bits.
    Delayed = 2,
}

/// Where the controller takes the reference robot (13) from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceSource {
    /// Its own: constant v_r, omega_r from q_r0 in closed form (section V).
    Internal = 1,
    /// The inputs x_ref, y_ref, phi_ref, v_ref, omega_ref set at each communication point (a
    /// reference robot driven by any velocity profile, e.g. `wmr_reference.fmu`).
    Inputs = 2,
}

fmu_decl::integer_enum!(ReferenceSource {
    Internal = 1,
    Inputs = 2
});
fmu_decl::integer_enum!(OutputTiming {
    Feedthrough = 1,
    Delayed = 2
});
fmu_decl::integer_enum!(Adaptation {
    PaperEq19 = 1,
    OutputError = 2
});
fmu_decl::integer_enum!(SlidingSurface {
    IntegralTerminal = 1,
    ConventionalIntegral = 2
});
fmu_decl::integer_enum!(ObserverKind {
    AdaptiveFuzzy = 1,
    HighGain = 2
});
fmu_decl::integer_enum!(RobustTerm {
    Sign = 1,
    BoundaryLayer = 2
});

/// All controller parameters, declared once: defaults are those of section V. Pairs `[a, b]`
/// hold the parameters indexed i = 1, 2 in the paper.
///
/// Tunable (set during a run, [`crate::controller::Controller::retune`]): the gains an engineer
/// turns while watching the loop, those of the kinematic controller (16), of the reaching law
/// (31), the robust margins (32) and `s0`. Fixed: the structure switches, the observer's and
/// the adaptation's gains, the surface (29) and the exponent rho (the observer's estimates,
/// the adaptive parameters and the integral of the surface are states whose meaning they
/// define: changing them mid-run would leave those states describing another system), the
/// nominal model and the initial values (docs/interface.md, "Tunable parameters").
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct ControllerParams {
    #[var(flatten)]
    pub reference: Reference,
    /// The controller's nominal model (a11, a21 of eq. 4 are derived from it).
    #[var(flatten)]
    pub robot: RobotParams,
    /// Observer gain l1 (eq. 10)
    #[var(start = 30.0, min = POSITIVE)]
    pub l1: f64,
    /// Observer gain l2 (eq. 10), > 1/2 (Theorem 1)
    #[var(start = 50.0, min = 0.5)]
    pub l2: f64,
    #[var(name = "mu1", start = 0.5, min = POSITIVE, description = "Adaptation gain mu1 (eq. 19, or of the law adaptation selects)")]
    #[var(name = "mu2", start = 0.5, min = POSITIVE, description = "Adaptation gain mu2 (eq. 19, or of the law adaptation selects)")]
    pub mu: [f64; 2],
    #[var(name = "sigma1", start = 0.1, min = POSITIVE, description = "Leakage sigma1 (eq. 19, or of the law adaptation selects)")]
    #[var(name = "sigma2", start = 0.1, min = POSITIVE, description = "Leakage sigma2 (eq. 19, or of the law adaptation selects)")]
    pub sigma: [f64; 2],
    /// The gains of the kinematic controller (16).
    #[var(flatten, tunable = ["k1", "k2", "k3"])]
    pub kinematic: KinematicGains,
    #[var(name = "alpha1", unit = "s", start = 0.01, min = POSITIVE, description = "Filter time constant alpha1 (eq. 57)")]
    #[var(name = "alpha2", unit = "s", start = 0.01, min = POSITIVE, description = "Filter time constant alpha2 (eq. 57)")]
    pub alpha: [f64; 2],
    #[var(name = "beta1", start = 1.0, min = POSITIVE, description = "Sliding surface gain beta1 (eq. 29)")]
    #[var(name = "beta2", start = 1.0, min = POSITIVE, description = "Sliding surface gain beta2 (eq. 29)")]
    pub beta: [f64; 2],
    #[var(name = "gamma1", start = 0.8, min = POSITIVE, max = 1.0, description = "Terminal exponent gamma1, 0 < gamma1 < 1 (eq. 29)")]
    #[var(name = "gamma2", start = 0.8, min = POSITIVE, max = 1.0, description = "Terminal exponent gamma2, 0 < gamma2 < 1 (eq. 29)")]
    pub gamma: [f64; 2],
    /// k_i1, the linear reaching gains of (31): [k11, k21].
    #[var(name = "k11", start = 5.0, min = POSITIVE, variability = "tunable", description = "Linear reaching gain k11 (eq. 31)")]
    #[var(name = "k21", start = 5.0, min = POSITIVE, variability = "tunable", description = "Linear reaching gain k21 (eq. 31)")]
    pub k_lin: [f64; 2],
    /// k_i2, the power reaching gains of (31): [k12, k22].
    #[var(name = "k12", start = 5.0, min = POSITIVE, variability = "tunable", description = "Power reaching gain k12 (eq. 31)")]
    #[var(name = "k22", start = 5.0, min = POSITIVE, variability = "tunable", description = "Power reaching gain k22 (eq. 31)")]
    pub k_pow: [f64; 2],
    /// Reaching exponent rho, 0 < rho < 1 (eq. 31)
    #[var(start = 0.3, min = POSITIVE, max = 1.0)]
    pub rho: f64,
    #[var(name = "eta1", start = 0.1, min = POSITIVE, variability = "tunable", description = "Robust margin eta1 (eq. 32)")]
    #[var(name = "eta2", start = 0.1, min = POSITIVE, variability = "tunable", description = "Robust margin eta2 (eq. 32)")]
    pub eta: [f64; 2],
    #[var(name = "varsigma1", start = 0.001, min = POSITIVE, description = "Adaptation gain varsigma1 (eq. 33)")]
    #[var(name = "varsigma2", start = 0.001, min = POSITIVE, description = "Adaptation gain varsigma2 (eq. 33)")]
    pub varsigma: [f64; 2],
    #[var(name = "epsilon1", start = 0.01, min = POSITIVE, description = "Boundary-layer width epsilon1 (Remark 4; robust_term = 2)")]
    #[var(name = "epsilon2", start = 0.01, min = POSITIVE, description = "Boundary-layer width epsilon2 (Remark 4; robust_term = 2)")]
    pub epsilon: [f64; 2],
    #[var(name = "delta1", start = 0.001, min = POSITIVE, description = "Lower bound delta1 of d2hat_1 (Remark 4; robust_term = 2)")]
    #[var(name = "delta2", start = 0.001, min = POSITIVE, description = "Lower bound delta2 of d2hat_2 (Remark 4; robust_term = 2)")]
    pub delta: [f64; 2],
    #[var(flatten)]
    pub sets: FuzzySets,
    /// Initial value of every fuzzy parameter theta_i (section V)
    #[var(start = 0.01)]
    pub theta0: f64,
    /// Initial robust gains d2hat_i(0) (section V)
    #[var(start = 0.01)]
    pub d2_hat0: f64,
    /// Initial observer pose; v_hat(0) = omega_hat(0) = 0.
    #[var(
        name = "x_hat0",
        unit = "m",
        description = "Initial observer x_hat (section V: 0)"
    )]
    #[var(
        name = "y_hat0",
        unit = "m",
        description = "Initial observer y_hat (section V: 0)"
    )]
    #[var(
        name = "phi_hat0",
        unit = "rad",
        description = "Initial observer phi_hat (section V: 0)"
    )]
    pub observer_pose0: [f64; 3],
    /// High-gain observer parameter eps (observer = 2)
    #[var(unit = "s", start = 0.01, min = POSITIVE)]
    pub hgo_eps: f64,
    /// Half-width of a linear zone replacing |s|^rho near 0 (not in the paper; 0 = off)
    ///
    /// Inside |s| < s0 the power law k_i2 |s|^rho sign(s) is replaced by its chord
    /// k_i2 s0^rho s / s0, removing the infinite slope at 0 that makes the sampled loop chatter
    /// (docs/paper-notes.md, "Chattering from |s|^rho").
    #[var(
        start = 0.0,
        min = 0.0,
        variability = "tunable",
        description = "Half-width of a linear zone replacing |s|^rho near 0 (not in the paper; 0 = off)"
    )]
    pub s0: f64,
    /// Bandwidth of the measurement prefilter (not in the paper; 0 = off)
    ///
    /// When positive, the measured pose passes a critically damped alpha-beta tracking filter of
    /// this bandwidth before the observer and the kinematic controller use it
    /// ([`crate::prefilter`]; docs/paper-notes.md, "A prefilter for a noisy pose").
    #[var(
        unit = "rad/s",
        start = 0.0,
        min = 0.0,
        description = "Bandwidth of a critically damped alpha-beta prefilter on the measured pose (not in the paper; 0 = off)"
    )]
    pub prefilter: f64,
    #[var(start = SlidingSurface::IntegralTerminal, min = 1, max = 2, description = "1 = integral terminal sliding surface (eq. 29), 2 = conventional integral sliding surface (section V, comparison 1)")]
    pub sliding_surface: SlidingSurface,
    #[var(start = ObserverKind::AdaptiveFuzzy, min = 1, max = 2, description = "1 = adaptive fuzzy observer (eq. 10), 2 = high-gain observer (section V, comparison 2)")]
    pub observer: ObserverKind,
    #[var(start = RobustTerm::Sign, min = 1, max = 2, description = "1 = sign law (eq. 32-33), 2 = boundary layer with the adaptation of Remark 4")]
    pub robust_term: RobustTerm,
    #[var(start = Adaptation::PaperEq19, min = 1, max = 2, description = "1 = adaptation law (19) driven by v_hat, omega_hat; 2 = driven by the output error x_tilde, phi_tilde with sigma-modification (not in the paper; mu_i, sigma_i are its gain and leakage)")]
    pub adaptation: Adaptation,
    #[var(start = OutputTiming::Delayed, min = 1, max = 2, description = "2 (default) = voltages computed in the step from the pose at its start and held until the next step (one sample of computation delay; the same result in every master order); 1 = voltages at the communication point from the pose set there (direct feedthrough; exact only in masters that set the pose before reading the voltages)")]
    pub output_timing: OutputTiming,
    #[var(name = "reference", start = ReferenceSource::Internal, min = 1, max = 2, description = "1 (default) = the internal reference robot (13) with constant v_r, omega_r from x_r0, y_r0, phi_r0 (section V); 2 = the reference robot of the inputs x_ref, y_ref, phi_ref, v_ref, omega_ref (any path; v_r, omega_r, x_r0, y_r0, phi_r0 are then unused)")]
    pub reference_source: ReferenceSource,
}

impl ControllerParams {
    /// The paper's stability conditions and physical sense, each failure naming the FMI variable.
    pub fn validate(&self) -> Result<(), ParamError> {
        use check::*;
        let n = Self::NAMES;
        self.robot.validate()?;
        let r = &self.reference;
        finite(n.reference.v_r, r.v_r)?;
        finite(n.reference.omega_r, r.omega_r)?;
        for (name, v) in n.reference.start.pose.into_iter().zip(r.start.pose) {
            finite(name, v)?;
        }
        positive(n.l1, self.l1)?;
        // V1-bar of Theorem 1 is positive definite only for l2 > 1/2.
        greater_than(n.l2, self.l2, 0.5, "must be > 1/2 (Theorem 1)")?;
        type Rule = fn(&'static str, f64) -> Result<(), ParamError>;
        let pairs: [([&'static str; 2], &[f64; 2], Rule); 11] = [
            (n.mu, &self.mu, positive),
            (n.sigma, &self.sigma, positive),
            (n.alpha, &self.alpha, positive),
            (n.beta, &self.beta, positive),
            (n.gamma, &self.gamma, open_unit),
            (n.k_lin, &self.k_lin, positive),
            (n.k_pow, &self.k_pow, positive),
            (n.eta, &self.eta, positive),
            (n.varsigma, &self.varsigma, positive),
            (n.epsilon, &self.epsilon, positive),
            (n.delta, &self.delta, positive),
        ];
        for (names, values, rule) in pairs {
            rule(names[0], values[0])?;
            rule(names[1], values[1])?;
        }
        self.kinematic.validate()?;
        open_unit(n.rho, self.rho)?;
        let c = self.sets.centres;
        for (name, v) in n.sets.centres.into_iter().zip(c) {
            finite(name, v)?;
        }
        if !(c[0] < c[1] && c[1] < c[2]) {
            return Err(ParamError::new(
                n.sets.centres[1],
                c[1],
                "centres must satisfy fuzzy_c1 < fuzzy_c2 < fuzzy_c3",
            ));
        }
        positive(n.sets.width, self.sets.width)?;
        finite(n.theta0, self.theta0)?;
        finite(n.d2_hat0, self.d2_hat0)?;
        for (name, v) in n.observer_pose0.into_iter().zip(self.observer_pose0) {
            finite(name, v)?;
        }
        positive(n.hgo_eps, self.hgo_eps)?;
        non_negative(n.s0, self.s0)?;
        non_negative(n.prefilter, self.prefilter)
    }
}
