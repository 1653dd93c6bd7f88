//! The reference robot of eq. (13) with constant v_r and omega_r, integrated in closed form (no
//! integrator drift, exact at any time), and the sample of a reference robot the controller
//! tracks (from this closed form, or from outside: `crate::trajectory`).

use crate::math;
use fmu_decl::Declared;

use crate::params::{POSITIVE, ParamError, check};

/// Reference robot parameters: constant velocities and the pose at the experiment's start
/// (section V: v_r = 0.5, omega_r = 1, q_r(0) = 0).
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct Reference {
    /// Reference linear velocity (section V)
    #[var(unit = "m/s", start = 0.5)]
    pub v_r: f64,
    /// Reference angular velocity (section V)
    #[var(unit = "rad/s", start = 1.0)]
    pub omega_r: f64,
    /// The pose at the experiment's start.
    #[var(flatten)]
    pub start: StartPose,
}

/// A reference robot's pose q_r(0) at the experiment's start, declared once for the
/// controller's own reference and for `wmr_reference.fmu`.
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct StartPose {
    #[var(
        name = "x_r0",
        unit = "m",
        description = "Reference robot x at the start time"
    )]
    #[var(
        name = "y_r0",
        unit = "m",
        description = "Reference robot y at the start time"
    )]
    #[var(
        name = "phi_r0",
        unit = "rad",
        description = "Reference robot heading at the start time"
    )]
    pub pose: [f64; 3],
}

/// sin(x) / x, 1 at 0.
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        1.0 - x * x / 6.0
    } else {
        math::sin(x) / x
    }
}

/// The reference robot (13) at one instant: its pose q_r = [x_r, y_r, phi_r] and its
/// velocities v_r, omega_r, all the kinematic controller (16) needs of it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReferenceSample {
    pub pose: [f64; 3],
    pub v_r: f64,
    pub omega_r: f64,
}

impl Reference {
    /// The sample at `tau` seconds after the start ([`Reference::pose`] and the constant
    /// velocities).
    pub fn sample(&self, tau: f64, d: f64) -> ReferenceSample {
        ReferenceSample {
            pose: self.pose(tau, d),
            v_r: self.v_r,
            omega_r: self.omega_r,
        }
    }

    /// q_r(tau) = [x_r, y_r, phi_r] at `tau` seconds after the start, the exact solution of (13):
    /// phi_r = phi_r0 + omega_r tau, and with a = phi_r0 + omega_r tau / 2,
    /// x_r = x_r0 + v_r tau sinc(omega_r tau / 2) cos a + d (cos phi_r - cos phi_r0),
    /// y_r = y_r0 + v_r tau sinc(omega_r tau / 2) sin a + d (sin phi_r - sin phi_r0).
    pub fn pose(&self, tau: f64, d: f64) -> [f64; 3] {
        let [x0, y0, p0] = self.start.pose;
        let phi = p0 + self.omega_r * tau;
        let half = 0.5 * self.omega_r * tau;
        let chord = self.v_r * tau * sinc(half);
        let (sa, ca) = math::sin_cos(p0 + half);
        [
            x0 + chord * ca + d * (math::cos(phi) - math::cos(p0)),
            y0 + chord * sa + d * (math::sin(phi) - math::sin(p0)),
            phi,
        ]
    }
}

/// The tracking errors (14) of the robot at `pose` = [x, y, phi] against the reference pose
/// `pose_r`: e1 = (x_r - x) cos phi + (y_r - y) sin phi, e2 = -(x_r - x) sin phi +
/// (y_r - y) cos phi, e3 = phi_r - phi. `trig` = (sin phi, cos phi).
pub fn tracking_error_with(pose_r: [f64; 3], pose: [f64; 3], (sp, cp): (f64, f64)) -> [f64; 3] {
    let (dx, dy) = (pose_r[0] - pose[0], pose_r[1] - pose[1]);
    [dx * cp + dy * sp, -dx * sp + dy * cp, pose_r[2] - pose[2]]
}

/// The gains k1, k2, k3 of the kinematic controller (16) (section V: 1, 3, 10), declared once for
/// every controller that uses the law.
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct KinematicGains {
    /// Kinematic gain k1 (eq. 16)
    #[var(start = 1.0, min = POSITIVE)]
    pub k1: f64,
    /// Kinematic gain k2 (eq. 16)
    #[var(start = 3.0, min = POSITIVE)]
    pub k2: f64,
    /// Kinematic gain k3 (eq. 16)
    #[var(start = 10.0, min = POSITIVE)]
    pub k3: f64,
}

impl KinematicGains {
    /// Every gain positive (the Lyapunov argument behind (16) needs k1, k2, k3 > 0).
    pub fn validate(&self) -> Result<(), ParamError> {
        let n = Self::NAMES;
        check::positive(n.k1, self.k1)?;
        check::positive(n.k2, self.k2)?;
        check::positive(n.k3, self.k3)
    }

    /// The kinematic controller (16): the velocity commands [v_c, omega_c] that track the
    /// reference robot `r` with tracking errors `e` (14), (sin e3, cos e3) = `trig3` and the
    /// robot's d: v_c = v_r cos e3 + k1 (e1 + d - d cos e3),
    /// omega_c = omega_r + k3 v_r (e2 - d sin e3) + k2 sin e3. v_r and omega_r are those of the
    /// instant (any reference robot, not only a constant one).
    pub fn commands(
        &self,
        r: &ReferenceSample,
        e: [f64; 3],
        (s3, c3): (f64, f64),
        d: f64,
    ) -> [f64; 2] {
        let Self { k1, k2, k3 } = *self;
        [
            r.v_r * c3 + k1 * (e[0] + d - d * c3),
            r.omega_r + k3 * r.v_r * (e[1] - d * s3) + k2 * s3,
        ]
    }
}

/// [`tracking_error_with`] for any pose (e.g. the plant's true pose, for metrics).
pub fn tracking_error(pose_r: [f64; 3], pose: [f64; 3]) -> [f64; 3] {
    tracking_error_with(pose_r, pose, math::sin_cos(pose[2]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With constant v_r, omega_r the point P of the reference robot stays on a circle of radius
    /// v_r / omega_r; C = P + d (cos, sin) also stays on a circle, of radius
    /// sqrt((v_r/omega_r)^2 + d^2).
    #[test]
    fn reference_stays_on_its_circle() {
        let r = Reference::default();
        let d = 0.3;
        // Centre of P's circle: P(0) + (v/w) (-sin phi0, cos phi0) = (0 - d, 0.5).
        let centre = (-d, 0.5);
        let radius = (0.25_f64 + d * d).sqrt();
        for k in 0..2000 {
            let tau = k as f64 * 0.01;
            let [x, y, phi] = r.pose(tau, d);
            let dist = (math::powi(x - centre.0, 2) + math::powi(y - centre.1, 2)).sqrt();
            assert!((dist - radius).abs() < 1e-12, "t={tau}: {dist} vs {radius}");
            assert!((phi - tau).abs() < 1e-15);
        }
    }

    /// The closed form satisfies eq. (13): compare with a central difference.
    #[test]
    fn closed_form_satisfies_eq13() {
        let r = Reference {
            v_r: 0.7,
            omega_r: -0.4,
            start: StartPose {
                pose: [1.0, -2.0, 0.3],
            },
        };
        let (d, h) = (0.2, 1e-5);
        for tau in [1e-3, 0.5, 3.0, 17.0] {
            let a = r.pose(tau + h, d);
            let b = r.pose(tau - h, d);
            let dt = 2.0 * h;
            let phi = r.pose(tau, d)[2];
            let xd = r.v_r * math::cos(phi) - r.omega_r * d * math::sin(phi);
            let yd = r.v_r * math::sin(phi) + r.omega_r * d * math::cos(phi);
            assert!(((a[0] - b[0]) / dt - xd).abs() < 1e-6);
            assert!(
                ((a[1] - b[1]) / dt - yd).abs() < 1e-6,
                "tau={tau}: {} vs {yd}",
                (a[1] - b[1]) / dt
            );
        }
        // A straight line when omega_r = 0.
        let s = Reference { omega_r: 0.0, ..r };
        let [x, y, _] = s.pose(2.0, d);
        assert!((x - (1.0 + 1.4 * math::cos(0.3_f64))).abs() < 1e-12);
        assert!((y - (-2.0 + 1.4 * math::sin(0.3_f64))).abs() < 1e-12);
    }

    #[test]
    fn tracking_errors_are_the_reference_in_the_robot_frame() {
        // The reference 1 m ahead and 2 m to the left of a robot heading +y.
        let pose = [1.0, 1.0, std::f64::consts::FRAC_PI_2];
        let e = tracking_error([-1.0, 2.0, 2.0], pose);
        assert!(
            (e[0] - 1.0).abs() < 1e-15 && (e[1] - 2.0).abs() < 1e-15,
            "{e:?}"
        );
        assert_eq!(e[2], 2.0 - std::f64::consts::FRAC_PI_2);
    }

    /// (16) on the reference itself commands the reference's velocities, and a lateral error
    /// e2 turns the robot towards the reference by k3 v_r e2.
    #[test]
    fn the_kinematic_controller_commands_the_references_velocities_on_track() {
        let r = ReferenceSample {
            pose: [0.0; 3],
            v_r: 0.4,
            omega_r: -0.7,
        };
        let k = KinematicGains::default();
        assert_eq!(k.commands(&r, [0.0; 3], (0.0, 1.0), 0.3), [0.4, -0.7]);
        let [v, w] = k.commands(&r, [0.0, 0.01, 0.0], (0.0, 1.0), 0.3);
        assert_eq!(v, 0.4);
        assert!((w - (-0.7 + 10.0 * 0.4 * 0.01)).abs() < 1e-15);
    }
}
