//! The Type (2,0) robot driven by two DC motors: kinematics (1) and dynamics (4), with the
//! lumped uncertainty f of section V added as written in eq. (4) (docs/paper-notes.md, item 1).

use crate::math;
use fmu_decl::Declared;
use fmu_decl::state::StateVisitor;
use nalgebra::Vector5;

use crate::params::{ParamError, RobotParams, check};
use crate::sign;

/// Coefficients of the lumped uncertainty of section V:
/// f_i = c_v vel_i + c_c sign(vel_i) + A_d sin(w_d t), vel = (v, omega). Tunable in the plant
/// (a bench changes the friction and the disturbance during a run).
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct Uncertainty {
    /// Uncertainty f_i = c_v vel_i + c_c sign(vel_i) + A_d sin(w_d t): viscous coefficient (section V)
    #[var(start = 0.8, variability = "tunable")]
    pub c_v: f64,
    /// Uncertainty: Coulomb coefficient (section V)
    #[var(start = 0.5, variability = "tunable")]
    pub c_c: f64,
    /// Uncertainty: disturbance amplitude (section V)
    #[var(name = "A_d", start = 3.0, variability = "tunable")]
    pub a_d: f64,
    /// Uncertainty: disturbance frequency (section V)
    #[var(unit = "rad/s", start = 0.01, variability = "tunable")]
    pub w_d: f64,
}

impl Uncertainty {
    /// No uncertainty: f = 0.
    pub const NONE: Self = Self {
        c_v: 0.0,
        c_c: 0.0,
        a_d: 0.0,
        w_d: 0.0,
    };

    /// f_i(t, vel_i) of section V.
    #[inline]
    pub fn f(&self, t: f64, vel: f64) -> f64 {
        self.c_v * vel + self.c_c * sign(vel) + self.a_d * math::sin(self.w_d * t)
    }
}

/// Plant parameters: the robot, the initial state, the uncertainty and the integrator's
/// largest internal step (section V: initial state [0.1, 0.2, 0, 0, 0]). Tunable, for a bench
/// that changes them during a run ([`Plant::retune`]): the payload (`m`, `I`), the
/// uncertainty, the push, and the drives' limit.
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct PlantParams {
    #[var(flatten, tunable = ["m", "I"])]
    pub robot: RobotParams,
    #[var(name = "x0", unit = "m", start = 0.1, description = "Initial x")]
    #[var(name = "y0", unit = "m", start = 0.2, description = "Initial y")]
    #[var(name = "phi0", unit = "rad", description = "Initial heading")]
    #[var(name = "v0", unit = "m/s", description = "Initial linear velocity")]
    #[var(
        name = "omega0",
        unit = "rad/s",
        description = "Initial angular velocity"
    )]
    pub initial: [f64; 5],
    #[var(flatten)]
    pub uncertainty: Uncertainty,
    /// Longest internal RK4 step; a doStep is split into equal sub-steps no longer than this
    #[var(unit = "s", start = 2.5e-4, min = crate::params::POSITIVE)]
    pub internal_step: f64,
    /// Clip the actuator voltages to [-u_max, u_max] before they drive the motors (not in the paper)
    #[var(start = false, variability = "tunable")]
    pub saturate: bool,
    /// Voltage limit of the drives, used when saturate is true
    #[var(unit = "V", start = 24.0, min = crate::params::POSITIVE, variability = "tunable")]
    pub u_max: f64,
    /// The push, declared by the FMU after its other variables (so that the value references
    /// of earlier releases stay as they were) and copied in here.
    #[var(skip)]
    pub push: Push,
}

/// A push on the robot (not in the paper): accelerations added to f1, f2 of eq. (4), zero by
/// default; a bench sets them during a run for a disturbance pulse.
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct Push {
    /// A push along the heading: an acceleration added to f1 of eq. (4) (not in the paper; 0 = none)
    #[var(unit = "m/s2", start = 0.0, variability = "tunable")]
    pub push_v: f64,
    /// A turning push: an angular acceleration added to f2 of eq. (4) (not in the paper; 0 = none)
    #[var(unit = "rad/s2", start = 0.0, variability = "tunable")]
    pub push_omega: f64,
}

impl PlantParams {
    pub fn validate(&self) -> Result<(), ParamError> {
        self.robot.validate()?;
        let n = Self::NAMES;
        let u = &self.uncertainty;
        check::finite(n.uncertainty.c_v, u.c_v)?;
        check::finite(n.uncertainty.c_c, u.c_c)?;
        check::finite(n.uncertainty.a_d, u.a_d)?;
        check::finite(n.uncertainty.w_d, u.w_d)?;
        let push = Push::NAMES;
        check::finite(push.push_v, self.push.push_v)?;
        check::finite(push.push_omega, self.push.push_omega)?;
        for (name, v) in n.initial.into_iter().zip(self.initial) {
            check::finite(name, v)?;
        }
        check::positive(n.internal_step, self.internal_step)?;
        check::positive(n.u_max, self.u_max)
    }
}

/// The most RK4 sub-steps one call of [`Plant::step`] makes (bounds the time a step can take).
pub const MAX_SUBSTEPS: u64 = 1_000_000;

/// The plant state [x, y, phi, v, omega] of eq. (4).
pub type State = Vector5<f64>;

/// The robot with its motors, integrated with fixed-step RK4.
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    params: PlantParams,
    a11: f64,
    a12: f64,
    a21: f64,
    a22: f64,
    time: f64,
    state: State,
}

impl Plant {
    /// A validated plant at time `t0` in its initial state.
    pub fn new(params: PlantParams, t0: f64) -> Result<Self, ParamError> {
        params.validate()?;
        check::finite("startTime", t0)?;
        let c = params.robot.coefficients();
        Ok(Self {
            params,
            a11: c.a11,
            a12: c.a12,
            a21: c.a21,
            a22: c.a22,
            time: t0,
            state: State::from(params.initial),
        })
    }

    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// The parameters `params` from now on, the state kept: validated as [`Plant::new`] does,
    /// the coefficients of eq. (4) recomputed (a payload changes m and I). On an error nothing
    /// changes.
    pub fn retune(&mut self, params: PlantParams) -> Result<(), ParamError> {
        params.validate()?;
        let c = params.robot.coefficients();
        (self.a11, self.a12, self.a21, self.a22) = (c.a11, c.a12, c.a21, c.a22);
        self.params = params;
        Ok(())
    }

    /// Eq. (4) with U1 = u1 + u2, U2 = u1 - u2, f of section V and the push added to f.
    pub fn derivative(&self, t: f64, s: &State, u: [f64; 2]) -> State {
        let (phi, v, w) = (s[2], s[3], s[4]);
        let d = self.params.robot.d;
        let (sin, cos) = math::sin_cos(phi);
        let big_u1 = u[0] + u[1];
        let big_u2 = u[0] - u[1];
        let f = &self.params.uncertainty;
        State::new(
            v * cos - w * d * sin,
            v * sin + w * d * cos,
            w,
            f.f(t, v) + self.params.push.push_v + self.a11 * big_u1 - self.a12 * v,
            f.f(t, w) + self.params.push.push_omega + self.a21 * big_u2 - self.a22 * w,
        )
    }

    /// The number of RK4 sub-steps of a step `h`: `ceil(h / internal_step)`, or `None` when that
    /// exceeds [`MAX_SUBSTEPS`] (or `h` is not a positive number).
    pub fn substeps(&self, h: f64) -> Option<u64> {
        let n = (h / self.params.internal_step).ceil().max(1.0);
        (h > 0.0 && n <= MAX_SUBSTEPS as f64).then_some(n as u64)
    }

    /// Advances by `h` > 0 with the voltages `u` = [u1, u2] held (zero-order hold), in
    /// `ceil(h / internal_step)` equal RK4 sub-steps.
    ///
    /// # Panics
    /// If [`Plant::substeps`] is `None` for `h`: callers that take `h` from outside check it.
    pub fn step(&mut self, u: [f64; 2], h: f64) {
        let u = self.drive(u);
        let n = self
            .substeps(h)
            .expect("step needs more than MAX_SUBSTEPS sub-steps") as f64;
        let dt = h / n;
        let t0 = self.time;
        let mut s = self.state;
        for k in 0..n as u64 {
            let t = t0 + k as f64 * dt;
            let k1 = self.derivative(t, &s, u);
            let k2 = self.derivative(t + 0.5 * dt, &(s + k1 * (0.5 * dt)), u);
            let k3 = self.derivative(t + 0.5 * dt, &(s + k2 * (0.5 * dt)), u);
            let k4 = self.derivative(t + dt, &(s + k3 * dt), u);
            s += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        }
        self.state = s;
        self.time = t0 + h;
    }

    /// Eq. (4) at the present time and state for the voltages `u` as they reach the motors
    /// ([`Plant::drive`]): the right-hand side a solver of the continuous-time plant
    /// integrates (Model Exchange).
    pub fn rates(&self, u: [f64; 2]) -> State {
        self.derivative(self.time, &self.state, self.drive(u))
    }

    /// The voltages that reach the motors: clipped to [-u_max, u_max] when `saturate` is on.
    pub fn drive(&self, u: [f64; 2]) -> [f64; 2] {
        if self.params.saturate {
            u.map(|v| v.clamp(-self.params.u_max, self.params.u_max))
        } else {
            u
        }
    }

    /// Whether `drive` clips `u`.
    pub fn saturates(&self, u: [f64; 2]) -> bool {
        self.drive(u) != u
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    /// Moves the plant's clock (the FMI layer follows the master's communication points).
    pub fn set_time(&mut self, t: f64) {
        self.time = t;
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    pub fn set_state(&mut self, s: State) {
        self.state = s;
    }

    /// The time and [x, y, phi, v, omega], in one order: FMU states save and restore the plant
    /// through it.
    pub fn visit_state(&mut self, v: &mut (impl StateVisitor + ?Sized)) {
        v.real("plant time", &mut self.time);
        v.reals(
            "plant state [x, y, phi, v, omega]",
            self.state.as_mut_slice(),
        );
    }

    /// The measured pose q = [x, y, phi].
    pub fn pose(&self) -> [f64; 3] {
        [self.state[0], self.state[1], self.state[2]]
    }

    /// `Err` with a reason when a state is no longer finite or has left any physical range
    /// (|value| > 1e9): the loop has diverged.
    pub fn health(&self) -> Result<(), &'static str> {
        if self.state.iter().all(|v| v.abs() <= 1e9) {
            Ok(())
        } else {
            Err("a plant state is not finite or exceeds 1e9 in magnitude (diverged)")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plant_without_f() -> Plant {
        let params = PlantParams {
            uncertainty: Uncertainty::NONE,
            initial: [0.0; 5],
            ..PlantParams::default()
        };
        Plant::new(params, 0.0).unwrap()
    }

    /// Equal voltages, f = 0: omega stays 0 and v settles to a11 U1 / a12 (eq. 4), with the
    /// first-order response v(t) = v_inf (1 - exp(-a12 t)).
    #[test]
    fn equal_voltages_settle_to_eq4_speed() {
        let mut p = plant_without_f();
        let c = p.params.robot.coefficients();
        let u = 1.5;
        let v_inf = c.a11 * (2.0 * u) / c.a12;
        p.step([u, u], 0.5);
        let v_half = v_inf * (1.0 - math::exp(-c.a12 * 0.5));
        assert!(
            (p.state()[3] - v_half).abs() < 1e-9,
            "{} vs {v_half}",
            p.state()[3]
        );
        for _ in 0..100 {
            p.step([u, u], 0.1);
        }
        assert!((p.state()[3] - v_inf).abs() < 1e-9);
        assert_eq!(p.state()[4], 0.0);
        assert_eq!(p.state()[2], 0.0);
        // Straight line along X at phi = 0: x grows, y stays.
        assert!(p.state()[0] > 0.0 && p.state()[1] == 0.0);
    }

    /// Opposite voltages turn in place at omega = a21 U2 / a22.
    #[test]
    fn opposite_voltages_turn_at_eq4_rate() {
        let mut p = plant_without_f();
        let c = p.params.robot.coefficients();
        for _ in 0..200 {
            p.step([1.0, -1.0], 0.05);
        }
        assert!((p.state()[4] - c.a21 * 2.0 / c.a22).abs() < 1e-9);
        assert!(p.state()[3].abs() < 1e-15);
    }

    /// The result does not depend on how a horizon is split beyond RK4's own error.
    #[test]
    fn splitting_a_horizon_changes_little() {
        let params = PlantParams::default();
        let mut a = Plant::new(params, 0.0).unwrap();
        let mut b = Plant::new(params, 0.0).unwrap();
        a.step([1.0, 0.5], 0.1);
        for _ in 0..100 {
            b.step([1.0, 0.5], 0.001);
        }
        assert!(
            (a.state() - b.state()).amax() < 1e-9,
            "{:?}",
            a.state() - b.state()
        );
    }

    /// The right-hand side Model Exchange hands a solver is the one the RK4 integrates: a short
    /// step moves the state by h times it, to second order, and the clip applies to it too.
    #[test]
    fn rates_are_the_right_hand_side_the_steps_integrate() {
        let params = PlantParams {
            initial: [0.1, 0.2, 0.3, 0.4, 0.5],
            saturate: true,
            u_max: 5.0,
            ..PlantParams::default()
        };
        let mut p = Plant::new(params, 2.0).unwrap();
        let u = [9.0, -1.0];
        let r = p.rates(u);
        assert_eq!(r, p.rates([5.0, -1.0]), "clipped at u_max");
        assert_eq!(r, p.derivative(2.0, p.state(), [5.0, -1.0]));
        let (s0, h) = (*p.state(), 1e-6);
        p.step(u, h);
        let moved = (p.state() - s0) / h;
        assert!((moved - r).norm() < 1e-4 * r.norm(), "{moved} vs {r}");
    }

    /// Saturation is symmetric and per wheel: each voltage beyond +-u_max drives the motor as
    /// +-u_max would, on either side, and one wheel's clipping leaves the other's voltage alone.
    #[test]
    fn saturation_clips_both_signs_on_both_wheels() {
        let params = PlantParams {
            saturate: true,
            u_max: 12.0,
            ..PlantParams::default()
        };
        let p = Plant::new(params, 0.0).unwrap();
        for (u, driven) in [
            ([30.0, -30.0], [12.0, -12.0]),
            ([-30.0, 30.0], [-12.0, 12.0]),
            ([-12.5, 5.0], [-12.0, 5.0]),
            ([5.0, -12.5], [5.0, -12.0]),
            ([-12.0, 12.0], [-12.0, 12.0]),
        ] {
            assert_eq!(p.drive(u), driven, "{u:?}");
            assert_eq!(p.saturates(u), u != driven, "{u:?}");
        }
        // The motion under a clipped voltage is the motion under the limit itself.
        let run = |saturate: bool, u: [f64; 2]| {
            let mut p = Plant::new(PlantParams { saturate, ..params }, 0.0).unwrap();
            for _ in 0..50 {
                p.step(u, 1e-3);
            }
            *p.state()
        };
        assert_eq!(run(true, [-40.0, 20.0]), run(false, [-12.0, 12.0]));
        assert_eq!(run(true, [7.0, -40.0]), run(false, [7.0, -12.0]));
        assert_ne!(run(true, [7.0, -40.0]), run(false, [7.0, -40.0]));
    }

    #[test]
    fn substeps_are_bounded() {
        let p = Plant::new(PlantParams::default(), 0.0).unwrap();
        assert_eq!(p.substeps(1e-3), Some(4));
        assert_eq!(p.substeps(1e-9), Some(1));
        assert_eq!(p.substeps(1e9), None);
        assert_eq!(p.substeps(0.0), None);
        assert_eq!(p.substeps(f64::NAN), None);
    }

    #[test]
    fn validation_names_the_parameter() {
        let p = PlantParams {
            internal_step: 0.0,
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "internal_step");
        let mut p = PlantParams::default();
        p.initial[2] = f64::NAN;
        assert_eq!(p.validate().unwrap_err().name, "phi0");
        let mut p = PlantParams::default();
        p.uncertainty.a_d = f64::INFINITY;
        assert_eq!(p.validate().unwrap_err().name, "A_d");
        let mut p = PlantParams::default();
        p.robot.m = -1.0;
        assert_eq!(p.validate().unwrap_err().name, "m");
    }
}
