//! The mathematics of Peng & Shi, "Adaptive Fuzzy Output Feedback Control of a Nonholonomic
//! Wheeled Mobile Robot" (the paper), free of any FMI concern.
//!
//! * [`plant`]: the Type (2,0) robot with its DC motors, eq. (1)-(4), and the lumped uncertainty
//!   of section V.
//! * [`fuzzy`]: the fuzzy logic system (8)-(9) in a factorised form that cannot underflow.
//! * [`controller`]: the adaptive fuzzy observer (10), (18), (19), the reference robot (13), the
//!   tracking errors (14), the kinematic controller (16), the filter (57) and the integral
//!   terminal sliding mode controller (29)-(34) with the variants of section V and Remark 4.
//! * [`baseline`]: the textbook controller an engineer would write instead (kinematic
//!   controller (16), a filtered differentiator, a PI loop per wheel), for comparisons.
//! * [`closed_loop`]: the sampled-data loop of section V (zero-order hold both ways), and the
//!   continuous-time loop the paper analyses ([`ode`] integrates it).
//! * [`metrics`]: the numbers a run is judged by, and the claims of section V.
//! * [`trajectory`]: reference robots (13) driven by time-varying velocity profiles.
//!
//! Equation numbers in doc comments refer to the paper.

pub mod baseline;
pub mod closed_loop;
pub mod controller;
pub mod controller_params;
pub mod controller_state;
pub mod fuzzy;
pub mod math;
pub mod metrics;
pub mod ode;
pub mod params;
pub mod plant;
pub mod prefilter;
pub mod recovery;
pub mod reference;
pub mod sensor;
#[cfg(test)]
mod testing;
pub mod trajectory;

pub use params::{Coefficients, ParamError, RobotParams};

use fmu_decl::Unit;

/// The SI units the robot's variables use, with their exponents of kg, m, s, A, rad.
pub const UNITS: &[Unit] = &[
    Unit::new("m", [0, 1, 0, 0, 0]),
    Unit::new("rad", [0, 0, 0, 0, 1]),
    Unit::new("s", [0, 0, 1, 0, 0]),
    Unit::new("1/s", [0, 0, -1, 0, 0]),
    Unit::new("m/s", [0, 1, -1, 0, 0]),
    Unit::new("rad/s", [0, 0, -1, 0, 1]),
    Unit::new("m/s2", [0, 1, -2, 0, 0]),
    Unit::new("rad/s2", [0, 0, -2, 0, 1]),
    Unit::new("kg", [1, 0, 0, 0, 0]),
    Unit::new("kg.m2", [1, 2, 0, 0, 0]),
    Unit::new("V", [1, 2, -3, -1, 0]),
    Unit::new("Ohm", [1, 2, -3, -2, 0]),
    Unit::new("N.m/A", [1, 2, -2, -1, 0]),
    Unit::new("V.s/rad", [1, 2, -2, -1, -1]),
];

/// sign(x) with sign(0) = 0, as the paper's sign function (`f64::signum(0.0)` is +1).
#[inline]
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// |x|^gamma sign(x), the "signed power" of the terminal attractor (5)-(6).
#[inline]
pub fn sig_pow(x: f64, gamma: f64) -> f64 {
    if x == 0.0 {
        0.0
    } else {
        math::powf(x.abs(), gamma).copysign(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_of_zero_is_zero() {
        assert_eq!(sign(0.0), 0.0);
        assert_eq!(sign(-0.0), 0.0);
        assert_eq!(sign(2.0), 1.0);
        assert_eq!(sign(-1e-300), -1.0);
    }

    #[test]
    fn signed_power_is_odd() {
        assert_eq!(sig_pow(0.0, 0.8), 0.0);
        assert!((sig_pow(-8.0, 1.0 / 3.0) + 2.0).abs() < 1e-12);
        assert!((sig_pow(4.0, 0.5) - 2.0).abs() < 1e-12);
    }

    /// The terminal attractor e' = -beta |e|^gamma sign(e) of eq. (6) follows its analytic
    /// solution |e|^(1-gamma) = |e0|^(1-gamma) - beta (1-gamma) t and reaches 0 at the t_s of
    /// eq. (7).
    #[test]
    fn terminal_attractor_reaches_zero_at_eq7_time() {
        let (beta, gamma, e0) = (1.0, 0.8, 0.5_f64);
        let ts = math::powf(e0.abs(), 1.0 - gamma) / (beta * (1.0 - gamma)); // eq. (7)
        let f = |e: f64| -beta * sig_pow(e, gamma);
        let h = 1e-5;
        let (mut e, mut k) = (e0, 0_u64);
        let mut check_at = vec![0.25 * ts, 0.5 * ts, 0.9 * ts, 0.99 * ts];
        while (k as f64) * h < 1.01 * ts {
            let k1 = f(e);
            let k2 = f(e + 0.5 * h * k1);
            let k3 = f(e + 0.5 * h * k2);
            let k4 = f(e + h * k3);
            // Clamp at the attractor: once e would cross zero it stays there (sign(0) = 0).
            let next = e + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            e = if next * e <= 0.0 { 0.0 } else { next };
            k += 1;
            let t = k as f64 * h;
            if let Some(&tc) = check_at.first()
                && t >= tc
            {
                let analytic = math::powf(e0, 1.0 - gamma) - beta * (1.0 - gamma) * t;
                assert!(
                    (math::powf(e, 1.0 - gamma) - analytic).abs() < 1e-6,
                    "t = {t}"
                );
                check_at.remove(0);
            }
        }
        assert!(check_at.is_empty());
        assert!(
            e.abs() < 1e-20,
            "not at the origin shortly after t_s = {ts}: {e}"
        );
    }
}
