//! Physical parameters shared by the plant and the controller's nominal model, their derived
//! coefficients of eq. (4), and the validation error every model reports.

/// A parameter that breaks a rule. `name` is the FMI variable name (the interface contract), so
/// an FMU can pass the message on unchanged.
use fmu_decl::Declared;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter `{name}` = {}: {rule}", fmu_decl::number(*.value))]
pub struct ParamError {
    pub name: &'static str,
    pub value: f64,
    pub rule: &'static str,
}

impl ParamError {
    pub fn new(name: &'static str, value: f64, rule: &'static str) -> Self {
        Self { name, value, rule }
    }
}

/// Checks used by every parameter set: each returns the error naming the parameter.
pub mod check {
    use super::ParamError;

    pub fn finite(name: &'static str, v: f64) -> Result<(), ParamError> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(ParamError::new(name, v, "must be finite"))
        }
    }

    /// The start time and the measured pose x, y, phi a controller starts from: all finite.
    pub fn start_pose(t0: f64, pose: [f64; 3]) -> Result<(), ParamError> {
        finite("startTime", t0)?;
        for (n, v) in ["x", "y", "phi"].into_iter().zip(pose) {
            finite(n, v)?;
        }
        Ok(())
    }

    pub fn positive(name: &'static str, v: f64) -> Result<(), ParamError> {
        finite(name, v)?;
        if v > 0.0 {
            Ok(())
        } else {
            Err(ParamError::new(name, v, "must be > 0"))
        }
    }

    pub fn non_negative(name: &'static str, v: f64) -> Result<(), ParamError> {
        finite(name, v)?;
        if v >= 0.0 {
            Ok(())
        } else {
            Err(ParamError::new(name, v, "must be >= 0"))
        }
    }

    /// 0 < v < 1 (the exponents gamma_i and rho of (29) and (31)).
    pub fn open_unit(name: &'static str, v: f64) -> Result<(), ParamError> {
        finite(name, v)?;
        if v > 0.0 && v < 1.0 {
            Ok(())
        } else {
            Err(ParamError::new(name, v, "must satisfy 0 < value < 1"))
        }
    }

    pub fn greater_than(
        name: &'static str,
        v: f64,
        bound: f64,
        rule: &'static str,
    ) -> Result<(), ParamError> {
        finite(name, v)?;
        if v > bound {
            Ok(())
        } else {
            Err(ParamError::new(name, v, rule))
        }
    }
}

/// The smallest positive number: the lower bound of a parameter that must be > 0.
pub const POSITIVE: f64 = f64::MIN_POSITIVE;

/// Robot and actuator parameters of eq. (2)-(4), one declared block used by the plant and by
/// the controller's nominal model. Defaults are those of section V (the paper's reference [20]).
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct RobotParams {
    /// Mass of the robot
    #[var(unit = "kg", start = 32.0, min = POSITIVE)]
    pub m: f64,
    /// Moment of inertia about C; must exceed m d^2
    #[var(name = "I", unit = "kg.m2", start = 19.455, min = POSITIVE)]
    pub inertia: f64,
    /// Half of the distance between the driving wheels
    #[var(name = "R", unit = "m", start = 0.75, min = POSITIVE)]
    pub axle_half: f64,
    /// Wheel radius
    #[var(name = "r", unit = "m", start = 0.15, min = POSITIVE)]
    pub wheel_radius: f64,
    /// Distance from P (axle midpoint) to C
    #[var(unit = "m", start = 0.3, min = 0.0)]
    pub d: f64,
    /// Gear ratio
    #[var(name = "N", start = 20.0, min = POSITIVE)]
    pub gear_ratio: f64,
    /// Motor torque constant
    #[var(name = "K_T", unit = "N.m/A", start = 0.2639, min = POSITIVE)]
    pub k_t: f64,
    /// Back-emf constant (not used by the controller: the terms a12 v, a22 omega of eq. 4 it enters are inside g1, g2, which the fuzzy systems approximate)
    #[var(name = "K_b", unit = "V.s/rad", start = 0.019, min = 0.0)]
    pub k_b: f64,
    /// Armature resistance
    #[var(name = "R_a", unit = "Ohm", start = 1.6, min = POSITIVE)]
    pub r_a: f64,
}

/// The coefficients of eq. (4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    pub a11: f64,
    pub a12: f64,
    pub a21: f64,
    pub a22: f64,
}

impl RobotParams {
    /// Physical validity: positive mass, resistance, radii, gear ratio and torque constant,
    /// non-negative back-emf constant and offset, and a positive reduced inertia I - m d^2 (the
    /// (2,2) entry of M-bar in eq. (2)).
    pub fn validate(&self) -> Result<(), ParamError> {
        use check::*;
        let n = Self::NAMES;
        positive(n.m, self.m)?;
        positive(n.inertia, self.inertia)?;
        positive(n.axle_half, self.axle_half)?;
        positive(n.wheel_radius, self.wheel_radius)?;
        non_negative(n.d, self.d)?;
        positive(n.gear_ratio, self.gear_ratio)?;
        positive(n.k_t, self.k_t)?;
        non_negative(n.k_b, self.k_b)?;
        positive(n.r_a, self.r_a)?;
        if self.reduced_inertia() <= 0.0 {
            return Err(ParamError::new(
                n.inertia,
                self.inertia,
                "must exceed m*d^2 (I - m d^2 is the reduced inertia of eq. 2)",
            ));
        }
        Ok(())
    }

    /// I - m d^2 of eq. (2).
    pub fn reduced_inertia(&self) -> f64 {
        self.inertia - self.m * self.d * self.d
    }

    /// a11, a12, a21, a22 of eq. (4).
    pub fn coefficients(&self) -> Coefficients {
        let motor = self.gear_ratio * self.k_t / self.r_a;
        let emf = self.gear_ratio * self.gear_ratio * self.k_t * self.k_b / self.r_a;
        let inv_r = 1.0 / self.wheel_radius;
        let j = self.reduced_inertia();
        let rr = self.axle_half * inv_r;
        Coefficients {
            a11: motor / self.m * inv_r,
            a12: emf * 2.0 / self.m * inv_r * inv_r,
            a21: motor / j * rr,
            a22: emf * 2.0 / j * rr * rr,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/paper-notes.md: a11 = 0.687240, a12 = 3.482014, a21 = 0.995098, a22 = 3.781373.
    #[test]
    fn section_v_coefficients() {
        let p = RobotParams::default();
        let c = p.coefficients();
        assert!((p.reduced_inertia() - 16.575).abs() < 1e-12);
        assert!((c.a11 - 0.687240).abs() < 5e-7, "{c:?}");
        assert!((c.a12 - 3.482014).abs() < 5e-7, "{c:?}");
        assert!((c.a21 - 0.995098).abs() < 5e-7, "{c:?}");
        assert!((c.a22 - 3.781373).abs() < 5e-7, "{c:?}");
    }

    #[test]
    fn every_rule_rejects_its_bad_value() {
        type Edit = fn(&mut RobotParams);
        let cases: [(&str, Edit); 12] = [
            ("m", |p| p.m = 0.0),
            ("m", |p| p.m = f64::NAN),
            ("I", |p| p.inertia = -1.0),
            ("I", |p| p.inertia = 2.0), // 2 < m d^2 = 2.88
            ("R", |p| p.axle_half = 0.0),
            ("r", |p| p.wheel_radius = -0.1),
            ("d", |p| p.d = -0.3),
            ("N", |p| p.gear_ratio = 0.0),
            ("K_T", |p| p.k_t = 0.0),
            ("K_b", |p| p.k_b = -1.0),
            ("R_a", |p| p.r_a = 0.0),
            ("R_a", |p| p.r_a = f64::INFINITY),
        ];
        for (name, edit) in cases {
            let mut p = RobotParams::default();
            edit(&mut p);
            let err = p.validate().expect_err(name);
            assert_eq!(err.name, name, "{err}");
        }
        RobotParams::default().validate().unwrap();
    }
}
