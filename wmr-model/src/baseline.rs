//! The baseline controller: the textbook design an engineer would write instead of the paper's
//! (docs/baseline.md), with the same interface. Output feedback like the paper's: it measures
//! the pose only.
//!
//! * The kinematic controller (16) of Kanayama et al. gives the velocity commands v_c, omega_c.
//! * A second-order filtered differentiator per measured coordinate (x, y, phi) estimates the
//!   velocities: p' = q, q' = w_f^2 (c - p) - 2 zeta w_f q with zeta = 1/sqrt 2 (Butterworth),
//!   v_hat = q_x cos p_phi + q_y sin p_phi (the speed of P, from (1)), omega_hat = q_phi.
//! * A PI loop per wheel on the wheel speeds (v +- R omega) / r, with anti-windup by conditional
//!   integration at the voltage limit u_max.
//!
//! The gains follow one rule from the nominal model (4), v' = a11 (u1 + u2) - a12 v, omega' =
//! a21 (u1 - u2) - a22 omega ([`BaselineParams::design`]): the PI zero cancels the motor pole
//! a12, the velocity loop is `separation` times faster than the kinematic loop, the
//! differentiator `separation` times faster than the velocity loop.
//!
//! A sampled-data controller with one sample of computation delay: a step from t evaluates at t
//! from the pose set there, shows that evaluation from t + h on, and advances the filter (exact
//! zero-order-hold discretisation, stable at any step) and the integrators.

use crate::math;
use fmu_decl::Declared;
use fmu_decl::state::{StateVisitor, all_finite};

use crate::controller_params::ReferenceSource;
use crate::params::{POSITIVE, ParamError, RobotParams, check};
use crate::reference::{KinematicGains, Reference, ReferenceSample, tracking_error_with};

/// The damping of the differentiator (Butterworth).
pub const FILTER_DAMPING: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// The baseline's parameters: the reference robot, the nominal model, the gains of (16), the
/// design rule's separation and the voltage limit.
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct BaselineParams {
    #[var(flatten)]
    pub reference: Reference,
    /// The nominal model the gains are designed from.
    #[var(flatten)]
    pub robot: RobotParams,
    #[var(flatten)]
    pub kinematic: KinematicGains,
    /// Bandwidth separation n of the design rule: the wheel-velocity loops close at n max(k1, k2), the differentiator at n times that
    #[var(start = 5.0, min = 1.0)]
    pub separation: f64,
    /// Voltage limit of the drives: the voltages are clipped to it and the integrators hold while a clipped voltage would grow (anti-windup)
    #[var(unit = "V", start = 24.0, min = POSITIVE)]
    pub u_max: f64,
    #[var(name = "reference", start = ReferenceSource::Internal, min = 1, max = 2, description = "1 (default) = the internal reference robot (13) with constant v_r, omega_r from x_r0, y_r0, phi_r0; 2 = the reference robot of the inputs x_ref, y_ref, phi_ref, v_ref, omega_ref")]
    pub reference_source: ReferenceSource,
}

impl BaselineParams {
    /// Finite reference, a valid nominal robot, positive gains, separation >= 1, u_max > 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        let n = Self::NAMES;
        let r = &self.reference;
        check::finite(n.reference.v_r, r.v_r)?;
        check::finite(n.reference.omega_r, r.omega_r)?;
        for (name, v) in n.reference.start.pose.into_iter().zip(r.start.pose) {
            check::finite(name, v)?;
        }
        self.robot.validate()?;
        self.kinematic.validate()?;
        check::finite(n.separation, self.separation)?;
        if self.separation < 1.0 {
            return Err(ParamError::new(
                n.separation,
                self.separation,
                "must be >= 1",
            ));
        }
        check::positive(n.u_max, self.u_max)
    }

    /// The gains of the design rule.
    ///
    /// Per wheel, u_i = kp e_i + ki int e_i on the wheel-speed error e_i. Both wheels with the
    /// same gains act on the sum and the difference of (4): the linear channel's loop is
    /// kp (2 a11 / r) (s + ki/kp) / (s (s + a12)) F(s), the angular one's
    /// kp (2 a21 R / r) (s + ki/kp) / (s (s + a22)) F(s), F the differentiator's transfer
    /// function w_f^2 / (s^2 + 2 zeta w_f s + w_f^2). The slower channel (the smaller of a11 and
    /// a21 R: the linear one for section V's robot, 0.687 against 0.746) sets the gains: ki/kp
    /// cancels its motor pole (a12 or a22), which leaves vel / vel_c = w_v / (s + w_v F(s)) with
    /// w_v = 2 a11 kp / r (or 2 a21 R kp / r). The rule asks for the bandwidth
    /// w_b = separation * max(k1, k2) of that channel (-3 dB) and w_f = separation * w_b; with
    /// F(j w_b) = a + j b, |vel / vel_c| = 1 / sqrt 2 at w_b gives
    /// w_v = w_b (b + sqrt(b^2 + 2 - |F|^2)) / (2 - |F|^2) (w_v = w_b without a filter; the
    /// filter's lag lowers it). The other channel's loop gain is larger by their ratio (1.09 for
    /// section V's robot), with a near pole-zero pair. With K_b = 0 the motor poles are at 0 and
    /// ki = 0 (P only).
    pub fn design(&self) -> Design {
        let c = self.robot.coefficients();
        let k = &self.kinematic;
        let kinematic = k.k1.max(k.k2);
        let bandwidth = self.separation * kinematic;
        let filter = self.separation * bandwidth;
        // F(j w_b) of the Butterworth differentiator, x = w_b / w_f: |F|^2 = 1 / (1 + x^4).
        let x = bandwidth / filter;
        let (f2, b) = (
            1.0 / (1.0 + math::powi(x, 4)),
            -2.0 * FILTER_DAMPING * x / (1.0 + math::powi(x, 4)),
        );
        let loop_gain = bandwidth * (b + (b * b + 2.0 - f2).sqrt()) / (2.0 - f2);
        // Volts to acceleration per unit of kp and wheel speed, and the motor pole, of the
        // slower channel.
        let (input, pole) = if c.a11 <= c.a21 * self.robot.axle_half {
            (c.a11, c.a12)
        } else {
            (c.a21 * self.robot.axle_half, c.a22)
        };
        let kp = loop_gain * self.robot.wheel_radius / (2.0 * input);
        Design {
            kinematic,
            bandwidth,
            loop_gain,
            filter,
            kp,
            ki: kp * pole,
        }
    }
}

/// The numbers of the design rule ([`BaselineParams::design`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Design {
    /// The kinematic loop's fastest rate near the reference, max(k1, k2) [rad/s]: (16) makes
    /// e1' = -k1 e1 and e3' = -k2 sin e3 to first order.
    pub kinematic: f64,
    /// The wheel-velocity loops' bandwidth (-3 dB of v / v_c), separation * kinematic [rad/s].
    pub bandwidth: f64,
    /// w_v = 2 a11 kp / r (or 2 a21 R kp / r), the slower channel's loop gain [rad/s].
    pub loop_gain: f64,
    /// The differentiator's natural frequency, separation * bandwidth [rad/s].
    pub filter: f64,
    /// Proportional gain per wheel [V s/rad].
    pub kp: f64,
    /// Integral gain per wheel [V/rad].
    pub ki: f64,
}

/// What the baseline computes at one instant (all of its outputs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Evaluation {
    /// u1, u2 (right, left), clipped to +-u_max.
    pub u: [f64; 2],
    /// The reference pose q_r (13) in use.
    pub pose_r: [f64; 3],
    /// Tracking errors e1, e2, e3 (14) of the measured pose.
    pub e: [f64; 3],
    /// v_hat, omega_hat of the differentiator.
    pub vel_hat: [f64; 2],
    /// v_c, omega_c of (16).
    pub vel_c: [f64; 2],
    /// Estimated wheel speeds (right, left) [rad/s].
    pub wheel_hat: [f64; 2],
    /// Commanded wheel speeds (right, left) [rad/s].
    pub wheel_c: [f64; 2],
    /// Whether a voltage was clipped.
    pub saturated: bool,
}

/// The baseline's dynamic state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaselineState {
    /// Time of the next sample.
    pub t: f64,
    /// Differentiator state [p, q] of x, y, phi.
    pub filter: [[f64; 2]; 3],
    /// The integral voltages ki int e_i of the two PI loops.
    pub integral: [f64; 2],
    /// The evaluation shown until the next step ends.
    pub held: Evaluation,
}

impl BaselineState {
    /// Every field in one order: FMU states save and restore the baseline through it, and
    /// [`Baseline::health`] checks the numbers it hands over.
    pub fn visit(&mut self, v: &mut (impl StateVisitor + ?Sized)) {
        v.real("baseline sample time", &mut self.t);
        for f in &mut self.filter {
            v.reals("baseline differentiator state", f);
        }
        v.reals("baseline PI integrals", &mut self.integral);
        self.held.visit(v);
    }
}

impl Evaluation {
    /// Every output of the evaluation in one order (the held evaluation is part of the state).
    pub fn visit(&mut self, v: &mut (impl StateVisitor + ?Sized)) {
        v.reals("held u", &mut self.u);
        v.reals("held reference pose", &mut self.pose_r);
        v.reals("held e", &mut self.e);
        v.reals("held velocity estimates", &mut self.vel_hat);
        v.reals("held velocity commands", &mut self.vel_c);
        v.reals("held wheel speed estimates", &mut self.wheel_hat);
        v.reals("held wheel speed commands", &mut self.wheel_c);
        v.flag("held saturated flag", &mut self.saturated);
    }
}

/// The transition matrix exp(A h) of the differentiator p' = q, q' = w^2 (c - p) - 2 zeta w q
/// (A = [[0, 1], [-w^2, -2 zeta w]], zeta < 1): exp(A h) = e^(-zeta w h) (cos(w_d h) I +
/// sin(w_d h) / w_d (A + zeta w I)), w_d = w sqrt(1 - zeta^2). With c held over the step,
/// x(t + h) = [c, 0] + exp(A h) (x(t) - [c, 0]): exact at any h.
pub fn filter_transition(w: f64, h: f64) -> [[f64; 2]; 2] {
    let z = FILTER_DAMPING;
    let wd = w * (1.0 - z * z).sqrt();
    let (s, c) = math::sin_cos(wd * h);
    let decay = math::exp(-z * w * h);
    let s = s / wd;
    [
        [decay * (c + s * z * w), decay * s],
        [-decay * s * w * w, decay * (c - s * z * w)],
    ]
}

/// The baseline controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Baseline {
    p: BaselineParams,
    design: Design,
    t0: f64,
    input: ReferenceSample,
    state: BaselineState,
}

impl Baseline {
    /// A baseline whose first sample is at `t0` with the measurement `pose` and the reference
    /// inputs `input` (used with [`ReferenceSource::Inputs`]). The differentiator starts at rest
    /// at the measured pose (the robot starts at rest, as in section V), the integrators at 0;
    /// the evaluation at the start is shown until the first step ends.
    pub fn new(
        p: BaselineParams,
        t0: f64,
        pose: [f64; 3],
        input: ReferenceSample,
    ) -> Result<Self, ParamError> {
        p.validate()?;
        check::start_pose(t0, pose)?;
        let mut b = Self {
            p,
            design: p.design(),
            t0,
            input,
            state: BaselineState {
                t: t0,
                filter: pose.map(|c| [c, 0.0]),
                integral: [0.0; 2],
                held: Evaluation::default(),
            },
        };
        b.state.held = b.evaluate(pose, None).0;
        Ok(b)
    }

    pub fn params(&self) -> &BaselineParams {
        &self.p
    }

    pub fn design(&self) -> &Design {
        &self.design
    }

    pub fn state(&self) -> &BaselineState {
        &self.state
    }

    pub fn set_state(&mut self, s: BaselineState) {
        self.state = s;
    }

    /// [`BaselineState::visit`] of the present state (FMU states save and restore through it).
    pub fn visit_state(&mut self, v: &mut (impl StateVisitor + ?Sized)) {
        self.state.visit(v);
    }

    /// The evaluation shown at the present communication point.
    pub fn held(&self) -> &Evaluation {
        &self.state.held
    }

    /// Sets the reference inputs of the present instant.
    pub fn set_reference_input(&mut self, input: ReferenceSample) {
        self.input = input;
    }

    /// The reference robot (13) at the present sample instant.
    pub fn reference(&self) -> ReferenceSample {
        match self.p.reference_source {
            ReferenceSource::Internal => self
                .p
                .reference
                .sample(self.state.t - self.t0, self.p.robot.d),
            ReferenceSource::Inputs => self.input,
        }
    }

    /// The evaluation at the present instant for the measurement `pose`, and the unclipped PI
    /// voltages; the velocity command is that of (16), or `command` when given.
    fn evaluate(&self, pose: [f64; 3], command: Option<[f64; 2]>) -> (Evaluation, [f64; 2]) {
        let [fx, fy, fphi] = self.state.filter;
        let (sp, cp) = math::sin_cos(fphi[0]);
        let vel_hat = [fx[1] * cp + fy[1] * sp, fphi[1]];
        let r = self.reference();
        let e = tracking_error_with(r.pose, pose, math::sin_cos(pose[2]));
        let vel_c = command.unwrap_or_else(|| {
            self.p
                .kinematic
                .commands(&r, e, math::sin_cos(e[2]), self.p.robot.d)
        });
        let (wheel_c, wheel_hat) = (self.wheels(vel_c), self.wheels(vel_hat));
        let unclipped =
            [0, 1].map(|i| self.design.kp * (wheel_c[i] - wheel_hat[i]) + self.state.integral[i]);
        let u = unclipped.map(|x| x.clamp(-self.p.u_max, self.p.u_max));
        let ev = Evaluation {
            u,
            pose_r: r.pose,
            e,
            vel_hat,
            vel_c,
            wheel_hat,
            wheel_c,
            saturated: u != unclipped,
        };
        (ev, unclipped)
    }

    /// Wheel speeds (right, left) of the velocities [v, omega] of P: (v +- R omega) / r.
    fn wheels(&self, [v, w]: [f64; 2]) -> [f64; 2] {
        let (big_r, r) = (self.p.robot.axle_half, self.p.robot.wheel_radius);
        [(v + big_r * w) / r, (v - big_r * w) / r]
    }

    /// One sample of a master stepping from its time `t` by `h` with the measurement `pose` set
    /// at `t`: the evaluation for `pose` is shown from `t + h` on; the differentiator takes the
    /// pose held over the step, each integrator the wheel's error unless its voltage is clipped
    /// and the error would drive it further. On `Err` (a state left the finite numbers) the
    /// baseline is as before the call.
    pub fn advance(&mut self, t: f64, pose: [f64; 3], h: f64) -> Result<(), &'static str> {
        self.advance_with(t, pose, h, None)
    }

    /// [`Baseline::advance`] with the velocity command [v_c, omega_c] given instead of (16):
    /// the velocity loops alone.
    pub fn advance_commanded(
        &mut self,
        t: f64,
        pose: [f64; 3],
        h: f64,
        command: [f64; 2],
    ) -> Result<(), &'static str> {
        self.advance_with(t, pose, h, Some(command))
    }

    fn advance_with(
        &mut self,
        t: f64,
        pose: [f64; 3],
        h: f64,
        command: Option<[f64; 2]>,
    ) -> Result<(), &'static str> {
        let before = self.state;
        let (ev, unclipped) = self.evaluate(pose, command);
        let s = &mut self.state;
        for (i, (z, u)) in s.integral.iter_mut().zip(unclipped).enumerate() {
            let err = ev.wheel_c[i] - ev.wheel_hat[i];
            let winding = u.abs() > self.p.u_max && err * u > 0.0;
            if !winding {
                *z += self.design.ki * err * h;
            }
        }
        let phi = filter_transition(self.design.filter, h);
        for (x, c) in s.filter.iter_mut().zip(pose) {
            let (dp, q) = (x[0] - c, x[1]);
            *x = [
                c + phi[0][0] * dp + phi[0][1] * q,
                phi[1][0] * dp + phi[1][1] * q,
            ];
        }
        s.t = t + h;
        s.held = ev;
        if let Err(why) = self.health() {
            self.state = before;
            return Err(why);
        }
        Ok(())
    }

    /// Whether every state is finite.
    pub fn health(&self) -> Result<(), &'static str> {
        let mut s = self.state;
        if all_finite(|v| s.visit(v)) {
            Ok(())
        } else {
            Err("a state of the baseline is no longer finite")
        }
    }
}

#[cfg(test)]
mod tests;
