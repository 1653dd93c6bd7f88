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

use crate::math;
use fmu_decl::Declared;
use fmu_decl::state::StateVisitor;

use crate::params::{POSITIVE, ParamError, check};
use crate::reference::{Reference, ReferenceSample, StartPose};

mod csv;
mod table;
mod waypoints;

pub use table::Table;
pub use waypoints::Waypoints;

/// The units of a reference robot's variables, with their exponents of kg, m, s, A, rad.
pub const UNITS: &[fmu_decl::Unit] = &[
    fmu_decl::Unit::new("m", [0, 1, 0, 0, 0]),
    fmu_decl::Unit::new("rad", [0, 0, 0, 0, 1]),
    fmu_decl::Unit::new("s", [0, 0, 1, 0, 0]),
    fmu_decl::Unit::new("m/s", [0, 1, -1, 0, 0]),
    fmu_decl::Unit::new("rad/s", [0, 0, -1, 0, 1]),
    fmu_decl::Unit::new("m/s2", [0, 1, -2, 0, 0]),
];

/// The internal step of the quadrature [s]. For the profiles here its truncation error is below
/// the rounding of 20 000 steps: the pose after 20 s is within 1e-10 m of the closed form (where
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
    /// v_r, omega_r from the rows of a table ([`Table`]).
    Table = 4,
    /// Along a smooth path through waypoints ([`Waypoints`]).
    Waypoints = 5,
}

fmu_decl::integer_enum!(ProfileKind {
    Constant = 1,
    SineTurn = 2,
    SineSpeed = 3,
    Table = 4,
    Waypoints = 5
});

/// The parameters of a reference robot and its profile, declared once; t is the time since the
/// experiment's start.
#[derive(Debug, Clone, PartialEq, Declared)]
pub struct ProfileParams {
    #[var(name = "profile", start = ProfileKind::Constant, min = 1, max = 5, description = "1 = constant v_0, omega_0 (section V's circle); 2 = omega_r = omega_0 + omega_a sin(2 pi t / T_omega) at v_r = v_0; 3 = v_r = v_0 + v_a sin(2 pi t / T_v) at omega_r = omega_0; 4 = v_r, omega_r from the rows of the CSV file `table`; 5 = along the quintic spline through the waypoints of the CSV file `waypoints`, at v_cruise with acceleration a_max, from rest to rest")]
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
    /// The pose at the start (not used by profile 5, which starts at its first waypoint).
    #[var(flatten)]
    pub start: StartPose,
    /// The CSV of profile 4: rows t [s], v_r [m/s], omega_r [rad/s], linear between rows and held beyond the ends; a relative path is a file of the FMU's resources/ (speed_table.csv is shipped)
    #[var(start = "speed_table.csv")]
    pub table: String,
    /// The CSV of profile 5: waypoints x [m], y [m] of the path of the reference robot's axle midpoint P (closed when the last equals the first); a relative path is a file of the FMU's resources/ (aisle_lap.csv is shipped)
    #[var(start = "aisle_lap.csv")]
    pub waypoints: String,
    /// The cruise speed along the waypoints (profile 5)
    #[var(unit = "m/s", start = 0.4, min = POSITIVE)]
    pub v_cruise: f64,
    /// The acceleration from rest to v_cruise and back along the waypoints (profile 5)
    #[var(unit = "m/s2", start = 0.2, min = POSITIVE)]
    pub a_max: f64,
    /// The largest |v_r| the reference robot may ask for (the robot's limit): a profile beyond it is refused
    #[var(unit = "m/s", start = 2.0, min = POSITIVE)]
    pub v_max: f64,
    /// The largest |omega_r| the reference robot may ask for (the robot's limit): a profile beyond it is refused
    #[var(unit = "rad/s", start = 5.0, min = POSITIVE)]
    pub omega_max: f64,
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
        for (name, v) in n.start.pose.into_iter().zip(self.start.pose) {
            finite(name, v)?;
        }
        positive(n.v_cruise, self.v_cruise)?;
        positive(n.a_max, self.a_max)?;
        positive(n.v_max, self.v_max)?;
        positive(n.omega_max, self.omega_max)?;
        Ok(())
    }
}

/// A velocity profile ready to drive the robot: the parameters, and the table of profile 4 or
/// the waypoints of profile 5.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    p: ProfileParams,
    table: Option<Table>,
    waypoints: Option<Waypoints>,
}

/// What a profile reads from files: the table of profile 4, the waypoints of profile 5.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Files {
    pub table: Option<Table>,
    pub waypoints: Option<Waypoints>,
}

impl Profile {
    /// The profile of `p` with the `files` it reads (the table of profile 4, the waypoints of
    /// profile 5). The parameters' rules, and the limits v_max and omega_max on the whole
    /// profile, are checked: an error names the parameter, or the file and its line.
    pub fn new(p: ProfileParams, files: Files) -> Result<Self, String> {
        let Files { table, waypoints } = files;
        p.validate().map_err(|e| e.to_string())?;
        let n = ProfileParams::NAMES;
        let (v_peak, omega_peak) = match p.kind {
            ProfileKind::Constant => (p.v_0.abs(), p.omega_0.abs()),
            ProfileKind::SineTurn => (p.v_0.abs(), p.omega_0.abs() + p.omega_a.abs()),
            ProfileKind::SineSpeed => (p.v_0.abs() + p.v_a.abs(), p.omega_0.abs()),
            ProfileKind::Table => {
                let tab = table
                    .as_ref()
                    .ok_or_else(|| format!("profile = 4 needs the table `{}`", p.table))?;
                for (line, _, v, omega) in tab.rows() {
                    let at = format!("{} line {line}", tab.origin());
                    if v.abs() > p.v_max {
                        return Err(format!(
                            "{at}: |v_r| = {} m/s exceeds v_max = {} m/s",
                            fmu_decl::number(v.abs()),
                            fmu_decl::number(p.v_max)
                        ));
                    }
                    if omega.abs() > p.omega_max {
                        return Err(format!(
                            "{at}: |omega_r| = {} rad/s exceeds omega_max = {} rad/s",
                            fmu_decl::number(omega.abs()),
                            fmu_decl::number(p.omega_max)
                        ));
                    }
                }
                (0.0, 0.0)
            }
            ProfileKind::Waypoints => {
                let w = waypoints
                    .as_ref()
                    .ok_or_else(|| format!("profile = 5 needs the waypoints `{}`", p.waypoints))?;
                for (from, to, kappa) in w.curvatures() {
                    let omega = w.peak_speed() * kappa;
                    if omega > p.omega_max {
                        return Err(format!(
                            "{} lines {from}-{to}: the path's radius of {} m needs |omega_r| = {} rad/s at {} m/s, beyond omega_max = {} rad/s (spread the waypoints or lower v_cruise)",
                            w.origin(),
                            fmu_decl::number(1.0 / kappa),
                            fmu_decl::number(omega),
                            fmu_decl::number(w.peak_speed()),
                            fmu_decl::number(p.omega_max)
                        ));
                    }
                }
                (w.peak_speed(), 0.0)
            }
        };
        if v_peak > p.v_max {
            return Err(format!(
                "profile {}: |v_r| reaches {} m/s, beyond `{}` = {} m/s",
                p.kind.code(),
                fmu_decl::number(v_peak),
                n.v_max,
                fmu_decl::number(p.v_max)
            ));
        }
        if omega_peak > p.omega_max {
            return Err(format!(
                "profile {}: |omega_r| reaches {} rad/s, beyond `{}` = {} rad/s",
                p.kind.code(),
                fmu_decl::number(omega_peak),
                n.omega_max,
                fmu_decl::number(p.omega_max)
            ));
        }
        Ok(Self {
            p,
            table,
            waypoints,
        })
    }

    /// The times after the start where the velocities' slopes change (a table's rows).
    fn knots(&self) -> &[f64] {
        self.table.as_ref().map_or(&[], |t| t.knots())
    }

    /// v_r, omega_r at `tau` seconds after the start.
    pub fn velocities(&self, tau: f64) -> (f64, f64) {
        use std::f64::consts::TAU;
        let p = &self.p;
        match p.kind {
            ProfileKind::Constant => (p.v_0, p.omega_0),
            ProfileKind::SineTurn => (
                p.v_0,
                p.omega_0 + p.omega_a * math::sin(TAU * tau / p.t_omega),
            ),
            ProfileKind::SineSpeed => (p.v_0 + p.v_a * math::sin(TAU * tau / p.t_v), p.omega_0),
            ProfileKind::Table => self.table().velocities(tau),
            ProfileKind::Waypoints => {
                let (_, _, v, omega) = self.waypoints().state(tau);
                (v, omega)
            }
        }
    }

    fn waypoints(&self) -> &Waypoints {
        self.waypoints
            .as_ref()
            .expect("Profile::new checks profile 5 has its waypoints")
    }

    fn table(&self) -> &Table {
        self.table
            .as_ref()
            .expect("Profile::new checks profile 4 has its table")
    }

    /// phi_r at `tau`: phi_r0 plus the integral of omega_r from the start.
    pub fn heading(&self, tau: f64) -> f64 {
        use std::f64::consts::TAU;
        let p = &self.p;
        let turned = match p.kind {
            ProfileKind::Constant | ProfileKind::SineSpeed => p.omega_0 * tau,
            ProfileKind::SineTurn => {
                let w = TAU / p.t_omega;
                p.omega_0 * tau + p.omega_a / w * (1.0 - math::cos(w * tau))
            }
            ProfileKind::Table => self.table().turned(tau),
            ProfileKind::Waypoints => return self.waypoints().state(tau).1,
        };
        p.start.pose[2] + turned
    }

    /// The constant profile as the controller's internal reference.
    fn constant(&self) -> Reference {
        Reference {
            v_r: self.p.v_0,
            omega_r: self.p.omega_0,
            start: self.p.start,
        }
    }
}

/// A reference robot driven by its profile: the grid point reached and its state.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceRobot {
    p: Profile,
    /// The grid point reached, k (its time is k GRID after the start).
    k: u64,
    /// P at grid point k.
    state: [f64; 2],
    grid: f64,
}

impl ReferenceRobot {
    pub fn new(p: Profile) -> Self {
        Self::with_grid(p, GRID)
    }

    /// A robot integrated on a grid of `grid` seconds (tests compare grids).
    pub fn with_grid(p: Profile, grid: f64) -> Self {
        let mut r = Self {
            p,
            k: 0,
            state: [0.0; 2],
            grid,
        };
        r.restart();
        r
    }

    fn restart(&mut self) {
        let p = &self.p.p;
        let [x0, y0, phi0] = p.start.pose;
        let (s, c) = math::sin_cos(phi0);
        self.k = 0;
        self.state = [x0 - p.d * c, y0 - p.d * s];
    }

    /// P' of (13) at `tau`: v_r (cos phi_r, sin phi_r).
    fn rate(&self, tau: f64) -> [f64; 2] {
        let (v, _) = self.p.velocities(tau);
        let (s, c) = math::sin_cos(self.p.heading(tau));
        [v * c, v * s]
    }

    /// P after one Simpson step of length `h` from `tau`, where it is `y`; split at the
    /// profile's knots inside the step, so each piece has smooth velocities.
    fn simpson(&self, tau: f64, y: [f64; 2], h: f64) -> [f64; 2] {
        let end = tau + h;
        let mut from = tau;
        let mut y = y;
        let inside = self.p.knots().iter().filter(|&&k| k > tau && k < end);
        for &to in inside.chain(std::iter::once(&end)) {
            let h = to - from;
            let (a, m, b) = (self.rate(from), self.rate(from + 0.5 * h), self.rate(to));
            y = [0, 1].map(|i| y[i] + h / 6.0 * (a[i] + 4.0 * m[i] + b[i]));
            from = to;
        }
        y
    }

    /// The reference robot at `tau` seconds after the start. Later instants advance the grid;
    /// an instant before the grid point reached (a master that went back without restoring
    /// a state) integrates again from the start.
    pub fn sample(&mut self, tau: f64) -> ReferenceSample {
        let d = self.p.p.d;
        match self.p.p.kind {
            ProfileKind::Constant => return self.p.constant().sample(tau, d),
            ProfileKind::Waypoints => {
                let ([px, py], phi, v_r, omega_r) = self.p.waypoints().state(tau);
                let (s, c) = math::sin_cos(phi);
                return ReferenceSample {
                    pose: [px + d * c, py + d * s, phi],
                    v_r,
                    omega_r,
                };
            }
            _ => {}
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
        let (s, c) = math::sin_cos(phi);
        ReferenceSample {
            pose: [px + d * c, py + d * s, phi],
            v_r,
            omega_r,
        }
    }

    /// The integration state, the grid point and P there, in one order: FMU states save and
    /// restore the robot through it.
    pub fn visit_state(&mut self, v: &mut (impl StateVisitor + ?Sized)) {
        v.word("reference grid point", &mut self.k);
        v.reals("reference P at the grid point", &mut self.state);
    }
}

#[cfg(test)]
mod tests;
