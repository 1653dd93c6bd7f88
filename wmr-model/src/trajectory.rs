//! Reference robots (13) driven by a velocity profile v_r(t), omega_r(t): the paths a user asks
//! the controller to follow beyond section V's circle (`wmr_reference.fmu`).
//!
//! (13) moves the point C at distance d ahead of the axle midpoint P of the reference robot:
//! with P = C - d (cos phi_r, sin phi_r), (13) is P' = v_r (cos phi_r, sin phi_r),
//! phi_r' = omega_r. The constant profile is integrated in closed form
//! ([`Reference::pose`], the controller's own reference, so both agree to the bit). For the
//! others the heading phi_r is the closed-form integral of omega_r, and P the integral of
//! v_r (cos phi_r, sin phi_r): a quadrature, by Simpson's rule (the classical Runge-Kutta method
//! for a rate that does not depend on the state) on a fixed grid of [`GRID`] seconds from the
//! start, and from the last grid point to the instant asked for by one more Simpson step of the
//! remaining length. The pose at an instant therefore depends on the instant only, never on the
//! communication steps that led there.

use fmu_decl::Declared;

use crate::params::{POSITIVE, ParamError, check};
use crate::reference::{Reference, ReferenceSample};

/// The internal step of the quadrature [s]. For the profiles here its truncation error is below
/// the rounding of 20 000 steps: the pose after 20 s is within 1e-11 m of the closed form (where
/// one exists) and of a grid 16 times finer (tested).
pub const GRID: f64 = 1e-3;

/// Which velocity profile drives the reference robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProfileKind {
    /// v_r = v_0, omega_r = omega_0 (section V: 0.5 m/s, 1 rad/s: a circle).
    Constant = 1,
    /// v_r = v_0, omega_r = omega_0 + omega_a sin(2 pi t / T_omega) (snakes, figure eights).
    SineTurn = 2,
    /// v_r = v_0 + v_a sin(2 pi t / T_v), omega_r = omega_0 (speeding up, stopping, reversing).
    SineSpeed = 3,
}

fmu_decl::integer_enum!(ProfileKind {
    Constant = 1,
    SineTurn = 2,
    SineSpeed = 3
});

/// The parameters of a reference robot and its profile, declared once; t is the time since the
/// experiment's start.
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct ProfileParams {
    #[var(name = "profile", start = ProfileKind::Constant, min = 1, max = 3, description = "1 = constant v_0, omega_0 (section V's circle); 2 = omega_r = omega_0 + omega_a sin(2 pi t / T_omega) at v_r = v_0; 3 = v_r = v_0 + v_a sin(2 pi t / T_v) at omega_r = omega_0")]
    pub kind: ProfileKind,
    /// Linear velocity v_0 of the profile (section V: 0.5)
    #[var(unit = "m/s", start = 0.5)]
    pub v_0: f64,
    /// Angular velocity omega_0 of the profile (section V: 1)
    #[var(unit = "rad/s", start = 1.0)]
    pub omega_0: f64,
    /// Amplitude omega_a of the turn rate's sine (profile 2)
    #[var(unit = "rad/s", start = 0.0)]
    pub omega_a: f64,
    /// Period T_omega of the turn rate's sine (profile 2)
    #[var(name = "T_omega", unit = "s", start = 10.0, min = POSITIVE)]
    pub t_omega: f64,
    /// Amplitude v_a of the speed's sine (profile 3)
    #[var(unit = "m/s", start = 0.0)]
    pub v_a: f64,
    /// Period T_v of the speed's sine (profile 3)
    #[var(name = "T_v", unit = "s", start = 10.0, min = POSITIVE)]
    pub t_v: f64,
    /// Distance d from the reference robot's axle midpoint P to its point C, the point (13)
    /// moves (the robot's d)
    #[var(unit = "m", start = 0.3, min = 0.0)]
    pub d: f64,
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
    pub pose0: [f64; 3],
}

impl ProfileParams {
    /// Every value finite, periods positive, d not negative; a failure names the variable.
    pub fn validate(&self) -> Result<(), ParamError> {
        use check::*;
        let n = Self::NAMES;
        finite(n.v_0, self.v_0)?;
        finite(n.omega_0, self.omega_0)?;
        finite(n.omega_a, self.omega_a)?;
        positive(n.t_omega, self.t_omega)?;
        finite(n.v_a, self.v_a)?;
        positive(n.t_v, self.t_v)?;
        non_negative(n.d, self.d)?;
        for (name, v) in n.pose0.into_iter().zip(self.pose0) {
            finite(name, v)?;
        }
        Ok(())
    }

    /// v_r, omega_r at `tau` seconds after the start.
    pub fn velocities(&self, tau: f64) -> (f64, f64) {
        use std::f64::consts::TAU;
        match self.kind {
            ProfileKind::Constant => (self.v_0, self.omega_0),
            ProfileKind::SineTurn => (
                self.v_0,
                self.omega_0 + self.omega_a * (TAU * tau / self.t_omega).sin(),
            ),
            ProfileKind::SineSpeed => (
                self.v_0 + self.v_a * (TAU * tau / self.t_v).sin(),
                self.omega_0,
            ),
        }
    }

    /// phi_r at `tau`: phi_r0 plus the integral of omega_r from the start.
    pub fn heading(&self, tau: f64) -> f64 {
        use std::f64::consts::TAU;
        let turned = match self.kind {
            ProfileKind::Constant | ProfileKind::SineSpeed => self.omega_0 * tau,
            ProfileKind::SineTurn => {
                let w = TAU / self.t_omega;
                self.omega_0 * tau + self.omega_a / w * (1.0 - (w * tau).cos())
            }
        };
        self.pose0[2] + turned
    }

    /// The constant profile as the controller's internal reference.
    fn constant(&self) -> Reference {
        Reference {
            v_r: self.v_0,
            omega_r: self.omega_0,
            pose0: self.pose0,
        }
    }
}

/// A reference robot driven by its profile: the grid point reached and its state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceRobot {
    p: ProfileParams,
    /// The grid point reached, k (its time is k GRID after the start).
    k: u64,
    /// P at grid point k.
    state: [f64; 2],
    grid: f64,
}

impl ReferenceRobot {
    pub fn new(p: ProfileParams) -> Result<Self, ParamError> {
        Self::with_grid(p, GRID)
    }

    /// A robot integrated on a grid of `grid` seconds (tests compare grids).
    pub fn with_grid(p: ProfileParams, grid: f64) -> Result<Self, ParamError> {
        p.validate()?;
        let mut r = Self {
            p,
            k: 0,
            state: [0.0; 2],
            grid,
        };
        r.restart();
        Ok(r)
    }

    pub fn params(&self) -> &ProfileParams {
        &self.p
    }

    fn restart(&mut self) {
        let [x0, y0, phi0] = self.p.pose0;
        let (s, c) = phi0.sin_cos();
        self.k = 0;
        self.state = [x0 - self.p.d * c, y0 - self.p.d * s];
    }

    /// P' of (13) at `tau`: v_r (cos phi_r, sin phi_r).
    fn rate(&self, tau: f64) -> [f64; 2] {
        let (v, _) = self.p.velocities(tau);
        let (s, c) = self.p.heading(tau).sin_cos();
        [v * c, v * s]
    }

    /// P after one Simpson step of length `h` from `tau`, where it is `y`.
    fn simpson(&self, tau: f64, y: [f64; 2], h: f64) -> [f64; 2] {
        let (a, m, b) = (self.rate(tau), self.rate(tau + 0.5 * h), self.rate(tau + h));
        [0, 1].map(|i| y[i] + h / 6.0 * (a[i] + 4.0 * m[i] + b[i]))
    }

    /// The reference robot at `tau` seconds after the start. Later instants advance the grid;
    /// an instant before the grid point reached (a master that went back without restoring
    /// a state) integrates again from the start.
    pub fn sample(&mut self, tau: f64) -> ReferenceSample {
        if self.p.kind == ProfileKind::Constant {
            return self.p.constant().sample(tau, self.p.d);
        }
        let g = self.grid;
        let grid_time = |k: u64| k as f64 * g;
        if tau < grid_time(self.k) - 1e-9 * g {
            self.restart();
        }
        // A grid point within 1e-9 of a grid step above tau counts as reached: the instant is
        // that point, up to the rounding of the master's t0 + k h.
        while grid_time(self.k + 1) <= tau + 1e-9 * g {
            self.state = self.simpson(grid_time(self.k), self.state, g);
            self.k += 1;
        }
        let rest = tau - grid_time(self.k);
        let [px, py] = if rest == 0.0 {
            self.state
        } else {
            self.simpson(grid_time(self.k), self.state, rest)
        };
        let phi = self.p.heading(tau);
        let (v_r, omega_r) = self.p.velocities(tau);
        let (s, c) = phi.sin_cos();
        ReferenceSample {
            pose: [px + self.p.d * c, py + self.p.d * s, phi],
            v_r,
            omega_r,
        }
    }

    /// The integration state, for an FMU state: the grid point and P there.
    pub fn save(&self) -> (u64, [f64; 2]) {
        (self.k, self.state)
    }

    /// Restores what [`ReferenceRobot::save`] gave.
    pub fn load(&mut self, k: u64, state: [f64; 2]) {
        self.k = k;
        self.state = state;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(kind: ProfileKind) -> ProfileParams {
        ProfileParams {
            kind,
            omega_a: 0.8,
            t_omega: 12.0,
            v_a: 0.5,
            t_v: 8.0,
            v_0: 0.3,
            pose0: [0.2, -0.1, 0.4],
            ..ProfileParams::default()
        }
    }

    #[test]
    fn the_constant_profile_is_the_controllers_own_reference() {
        let p = ProfileParams::default();
        let mut r = ReferenceRobot::new(p).unwrap();
        let internal = Reference::default();
        for tau in [0.0, 1e-3, 2.75, 20.0] {
            assert_eq!(r.sample(tau), internal.sample(tau, 0.3));
        }
    }

    #[test]
    fn the_grid_integrator_meets_the_closed_form_and_a_finer_grid() {
        // A SineSpeed profile without speed variation is a circle: the closed form holds.
        let circle = ProfileParams {
            kind: ProfileKind::SineSpeed,
            v_a: 0.0,
            ..params(ProfileKind::Constant)
        };
        let mut r = ReferenceRobot::new(circle).unwrap();
        let exact = circle.constant();
        for k in 0..=200 {
            let tau = k as f64 * 0.1;
            let (a, b) = (r.sample(tau).pose, exact.pose(tau, circle.d));
            for i in 0..3 {
                assert!((a[i] - b[i]).abs() < 1e-11, "tau = {tau}: {a:?} {b:?}");
            }
        }
        for kind in [ProfileKind::SineTurn, ProfileKind::SineSpeed] {
            let mut coarse = ReferenceRobot::new(params(kind)).unwrap();
            let mut fine = ReferenceRobot::with_grid(params(kind), GRID / 16.0).unwrap();
            let (a, b) = (coarse.sample(20.0).pose, fine.sample(20.0).pose);
            for i in 0..3 {
                assert!((a[i] - b[i]).abs() < 1e-11, "{kind:?}: {a:?} {b:?}");
            }
        }
    }

    #[test]
    fn an_instant_gives_the_same_bits_whatever_steps_led_there() {
        let p = params(ProfileKind::SineTurn);
        let mut one = ReferenceRobot::new(p).unwrap();
        let mut other = ReferenceRobot::new(p).unwrap();
        for k in 0..=700 {
            one.sample(k as f64 * 1e-3);
        }
        for k in 0..=140 {
            other.sample(k as f64 * 5e-3);
        }
        assert_eq!(one.sample(0.7), other.sample(0.7));
        // Off the grid, and back to an earlier instant.
        let late = other.sample(0.70037);
        assert_eq!(one.sample(0.70037), late);
        assert_eq!(one.sample(0.1), ReferenceRobot::new(p).unwrap().sample(0.1));
    }

    /// (13) itself: the pose's derivative (central differences) against the velocities.
    #[test]
    fn every_profile_satisfies_13() {
        for kind in [
            ProfileKind::Constant,
            ProfileKind::SineTurn,
            ProfileKind::SineSpeed,
        ] {
            let p = params(kind);
            let mut r = ReferenceRobot::new(p).unwrap();
            let h = 1e-4;
            for k in 1..100 {
                let tau = k as f64 * 0.173;
                let (a, m, b) = (r.sample(tau - h), r.sample(tau), r.sample(tau + h));
                let dq = [0, 1, 2].map(|i| (b.pose[i] - a.pose[i]) / (2.0 * h));
                let (s, c) = m.pose[2].sin_cos();
                let want = [
                    m.v_r * c - m.omega_r * p.d * s,
                    m.v_r * s + m.omega_r * p.d * c,
                    m.omega_r,
                ];
                for i in 0..3 {
                    assert!(
                        (dq[i] - want[i]).abs() < 1e-7,
                        "{kind:?} at {tau}: {dq:?} {want:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn bad_parameters_are_named() {
        let bad = ProfileParams {
            t_omega: 0.0,
            ..ProfileParams::default()
        };
        let e = ReferenceRobot::new(bad).unwrap_err();
        assert_eq!(e.name, "T_omega");
        let bad = ProfileParams {
            v_a: f64::NAN,
            ..ProfileParams::default()
        };
        assert_eq!(ReferenceRobot::new(bad).unwrap_err().name, "v_a");
    }
}
