//! Profile 5: the reference robot driven along a smooth path through waypoints.
//!
//! The path is the quintic spline through the points, parameterised by the cumulative chord
//! length u: natural (zero third and fourth derivatives at both ends) for an open path,
//! periodic for a closed one (the last point equal to the first). Its curvature
//! kappa = (x' y'' - y' x'') / |r'|^3 must be continuous for omega_r = v_r kappa to be (a
//! polyline, or a curve with only continuous tangents such as Catmull-Rom or joined Bezier
//! pieces, makes omega_r jump), and its slope too for omega_r' to be: a step in the reference's
//! angular acceleration is a step in the torque it asks for, which a cubic spline (continuous
//! kappa, kinked kappa') puts at every waypoint (docs/paper-notes.md, "Calm voltages on any
//! path"). The odd-degree spline of least degree with a continuous third derivative is the
//! quintic, continuous to the fourth. The axle midpoint P of the reference robot follows the path, heading along its
//! tangent, with the speed of a trapezoid in time from rest to rest over the path's length
//! (acceleration `a_max` up to `v_cruise`, down again at the same rate to stop at the end), so
//! P' = v_r (cos phi_r, sin phi_r) holds exactly: (13) in closed form, no integration.

use crate::math;
use nalgebra::{DMatrix, DVector};

/// 8-point Gauss-Legendre nodes and weights on [-1, 1] (for the arc length).
const GAUSS: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_27),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_361_96),
    (0.183_434_642_495_649_8, 0.362_683_783_378_361_96),
    (0.525_532_409_916_329, 0.313_706_645_877_887_27),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
];

/// The most waypoints a path may have (the spline is one dense system of 6 unknowns a segment).
pub const MAX_WAYPOINTS: usize = 200;

/// Samples per segment where the curvature and the tangent's turn are checked.
const CHECKS: usize = 64;

/// One coordinate of the spline: sum of c_j t^j (j = 0..5) on segment k, t = u - u_k.
#[derive(Debug, Clone, PartialEq)]
struct Quintic {
    coef: Vec<[f64; 6]>,
}

/// d^m/dt^m of t^j at `t`, times c_j: the coefficient row of derivative m of a quintic.
fn derivative_row(t: f64, m: usize) -> [f64; 6] {
    let mut row = [0.0; 6];
    for (j, r) in row.iter_mut().enumerate().skip(m) {
        let falling: f64 = (0..m).map(|i| (j - i) as f64).product();
        *r = falling * math::powi(t, (j - m) as i32);
    }
    row
}

impl Quintic {
    /// The quintic spline through `values` at the knots `u`: continuous to the fourth
    /// derivative at every inner knot (and at the closing one of a closed path); an open path
    /// has zero third and fourth derivatives at both ends (the natural conditions of odd
    /// degree 5). One dense system of 6 unknowns a segment.
    fn through(u: &[f64], values: &[f64], closed: bool) -> Quintic {
        let n = u.len() - 1;
        let h: Vec<f64> = (0..n).map(|k| u[k + 1] - u[k]).collect();
        let mut a = DMatrix::<f64>::zeros(6 * n, 6 * n);
        let mut rhs = DVector::<f64>::zeros(6 * n);
        let mut row = 0;
        let put = |a: &mut DMatrix<f64>, seg: usize, coefs: [f64; 6], sign: f64, r: usize| {
            for (j, c) in coefs.iter().enumerate() {
                a[(r, 6 * seg + j)] += sign * c;
            }
        };
        for k in 0..n {
            // Interpolation at both ends of segment k.
            put(&mut a, k, derivative_row(0.0, 0), 1.0, row);
            rhs[row] = values[k];
            row += 1;
            put(&mut a, k, derivative_row(h[k], 0), 1.0, row);
            rhs[row] = values[k + 1];
            row += 1;
        }
        let joints: Vec<(usize, usize)> = (0..n - 1)
            .map(|k| (k, k + 1))
            .chain(closed.then_some((n - 1, 0)))
            .collect();
        for &(before, after) in &joints {
            for m in 1..=4 {
                put(&mut a, before, derivative_row(h[before], m), 1.0, row);
                put(&mut a, after, derivative_row(0.0, m), -1.0, row);
                row += 1;
            }
        }
        if !closed {
            for m in [3, 4] {
                put(&mut a, 0, derivative_row(0.0, m), 1.0, row);
                row += 1;
                put(&mut a, n - 1, derivative_row(h[n - 1], m), 1.0, row);
                row += 1;
            }
        }
        debug_assert_eq!(row, 6 * n);
        let sol = a
            .lu()
            .solve(&rhs)
            .expect("the quintic spline system is regular");
        let coef = (0..n)
            .map(|k| std::array::from_fn(|j| sol[6 * k + j]))
            .collect();
        Quintic { coef }
    }

    /// Value, first and second derivative on segment `k` at `t` from its start.
    fn eval(&self, k: usize, t: f64) -> [f64; 3] {
        let c = &self.coef[k];
        [0, 1, 2].map(|m| derivative_row(t, m).iter().zip(c).map(|(r, c)| r * c).sum())
    }
}

/// A path through waypoints and the motion of the reference robot's P along it.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoints {
    origin: String,
    /// The file's line of each waypoint.
    lines: Vec<usize>,
    points: Vec<[f64; 2]>,
    /// The knots: cumulative chord length.
    u: Vec<f64>,
    x: Quintic,
    y: Quintic,
    /// Arc length at each knot.
    s: Vec<f64>,
    /// The tangent's angle at each knot, unwrapped along the path.
    heading: Vec<f64>,
    /// The speed profile: cruise speed reached, time of accelerating, time at cruise.
    v_peak: f64,
    a_max: f64,
    t_ramp: f64,
    t_cruise: f64,
}

impl Waypoints {
    /// Reads the CSV text of file `origin`: a waypoint `x, y` [m] per line (blank lines,
    /// `#` comments and a first line that is not numbers are skipped), at least two, each at
    /// least 1 mm from the one before; the path is closed when the last equals the first.
    /// `v_cruise` and `a_max` shape the speed. An error names the file, the line and the rule.
    pub fn parse(text: &str, origin: &str, v_cruise: f64, a_max: f64) -> Result<Self, String> {
        let (mut points, mut lines) = (Vec::<[f64; 2]>::new(), Vec::new());
        for (n, row) in super::csv::rows::<2>(text, origin, "x, y")? {
            if let Some(last) = points.last() {
                let gap = math::hypot(row[0] - last[0], row[1] - last[1]);
                let closes = points.len() >= 3 && row == points[0];
                if gap < 1e-3 && !closes {
                    return Err(format!(
                        "{origin} line {n}: the waypoint is {} m from the one before, less than 1 mm",
                        fmu_decl::number(gap)
                    ));
                }
            }
            points.push(row);
            lines.push(n);
        }
        if points.len() > MAX_WAYPOINTS {
            return Err(format!(
                "{origin}: {} waypoints, at most {MAX_WAYPOINTS}",
                points.len()
            ));
        }
        if points.len() < 2 {
            return Err(format!(
                "{origin}: {} waypoints, a path needs at least two",
                points.len()
            ));
        }
        let closed = points.len() >= 4 && points[0] == points[points.len() - 1];
        let mut u = vec![0.0];
        for k in 1..points.len() {
            let [a, b] = [points[k - 1], points[k]];
            u.push(u[k - 1] + math::hypot(b[0] - a[0], b[1] - a[1]));
        }
        let xs: Vec<f64> = points.iter().map(|p| p[0]).collect();
        let ys: Vec<f64> = points.iter().map(|p| p[1]).collect();
        let mut w = Waypoints {
            origin: origin.to_string(),
            lines,
            x: Quintic::through(&u, &xs, closed),
            y: Quintic::through(&u, &ys, closed),
            points,
            u,
            s: vec![0.0],
            heading: Vec::new(),
            v_peak: 0.0,
            a_max,
            t_ramp: 0.0,
            t_cruise: 0.0,
        };
        w.heading.push(w.angle(0, 0.0));
        for k in 0..w.segments() {
            let h = w.u[k + 1] - w.u[k];
            let length = w.arc(k, h);
            w.s.push(w.s[k] + length);
            // The tangent's turn over the segment, from samples (each step far below pi); the
            // heading inside a segment is its start's plus the wrapped angle difference, which
            // needs every partial turn below pi.
            let (mut turn, mut widest) = (0.0_f64, 0.0_f64);
            let mut before = w.angle(k, 0.0);
            for j in 1..=CHECKS {
                let a = w.angle(k, h * j as f64 / CHECKS as f64);
                turn += wrap(a - before);
                widest = widest.max(turn.abs());
                before = a;
            }
            if widest >= 0.9 * std::f64::consts::PI {
                return Err(format!(
                    "{} lines {}-{}: the path turns by {} rad between these waypoints; add waypoints between them",
                    w.origin,
                    w.lines[k],
                    w.lines[k + 1],
                    fmu_decl::number(widest)
                ));
            }
            w.heading.push(w.heading[k] + turn);
        }
        // The trapezoid: up at a_max to v_cruise, down at a_max to rest at the end.
        let length = w.length();
        let ramp = v_cruise * v_cruise / a_max;
        w.v_peak = if ramp <= length {
            v_cruise
        } else {
            (a_max * length).sqrt()
        };
        w.t_ramp = w.v_peak / a_max;
        w.t_cruise = (length - w.v_peak * w.t_ramp) / w.v_peak;
        Ok(w)
    }

    fn segments(&self) -> usize {
        self.u.len() - 1
    }

    /// The path's length.
    pub fn length(&self) -> f64 {
        self.s[self.segments()]
    }

    /// The time the robot comes to rest at the end.
    pub fn duration(&self) -> f64 {
        2.0 * self.t_ramp + self.t_cruise
    }

    /// The speed the profile reaches (v_cruise, or less on a path too short to reach it).
    pub fn peak_speed(&self) -> f64 {
        self.v_peak
    }

    /// The waypoints.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// The largest |curvature| between each pair of waypoints, with their lines.
    pub fn curvatures(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        (0..self.segments()).map(|k| {
            let h = self.u[k + 1] - self.u[k];
            let worst = (0..=CHECKS)
                .map(|j| self.curvature(k, h * j as f64 / CHECKS as f64).abs())
                .fold(0.0, f64::max);
            (self.lines[k], self.lines[k + 1], worst)
        })
    }

    /// The file it was read from.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    fn derivatives(&self, k: usize, t: f64) -> ([f64; 3], [f64; 3]) {
        (self.x.eval(k, t), self.y.eval(k, t))
    }

    fn angle(&self, k: usize, t: f64) -> f64 {
        let (x, y) = self.derivatives(k, t);
        math::atan2(y[1], x[1])
    }

    /// The signed curvature on segment `k` at `t`.
    fn curvature(&self, k: usize, t: f64) -> f64 {
        let (x, y) = self.derivatives(k, t);
        (x[1] * y[2] - y[1] * x[2]) / math::powi(math::hypot(x[1], y[1]), 3)
    }

    /// The arc length of segment `k` from its start to `t` (Gauss-Legendre).
    fn arc(&self, k: usize, t: f64) -> f64 {
        let half = 0.5 * t;
        GAUSS
            .iter()
            .map(|(node, weight)| {
                let (x, y) = self.derivatives(k, half * (1.0 + node));
                weight * math::hypot(x[1], y[1])
            })
            .sum::<f64>()
            * half
    }

    /// The segment and the offset on it where the arc length is `s` (Newton on the arc
    /// length, kept inside the segment).
    fn locate(&self, s: f64) -> (usize, f64) {
        let n = self.segments();
        let k = (self.s.partition_point(|&x| x <= s).max(1) - 1).min(n - 1);
        let h = self.u[k + 1] - self.u[k];
        let want = s - self.s[k];
        let seg = self.s[k + 1] - self.s[k];
        let mut t = (h * want / seg).clamp(0.0, h);
        for _ in 0..30 {
            let (x, y) = self.derivatives(k, t);
            let next = (t - (self.arc(k, t) - want) / math::hypot(x[1], y[1])).clamp(0.0, h);
            let done = (next - t).abs() <= 1e-15 * h.max(1.0);
            t = next;
            if done {
                break;
            }
        }
        (k, t)
    }

    /// Distance along the path and speed at `tau` seconds after the start.
    fn travel(&self, tau: f64) -> (f64, f64) {
        let (a, v, tr, tc) = (self.a_max, self.v_peak, self.t_ramp, self.t_cruise);
        let ramp = 0.5 * v * tr;
        if tau <= 0.0 {
            (0.0, 0.0)
        } else if tau < tr {
            (0.5 * a * tau * tau, a * tau)
        } else if tau < tr + tc {
            (ramp + v * (tau - tr), v)
        } else if tau < 2.0 * tr + tc {
            let r = 2.0 * tr + tc - tau;
            (self.length() - 0.5 * a * r * r, a * r)
        } else {
            (self.length(), 0.0)
        }
    }

    /// P, the heading, v_r and omega_r at `tau` seconds after the start.
    pub fn state(&self, tau: f64) -> ([f64; 2], f64, f64, f64) {
        let (s, v) = self.travel(tau);
        let (k, t) = self.locate(s);
        let (x, y) = self.derivatives(k, t);
        let heading = self.heading[k] + wrap(self.angle(k, t) - self.angle(k, 0.0));
        ([x[0], y[0]], heading, v, v * self.curvature(k, t))
    }
}

/// An angle difference into (-pi, pi].
fn wrap(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = a.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAP: &str = "x, y\n0, 0\n2, 0\n3, 1\n2, 2\n0, 2\n-1, 1\n0, 0\n";

    #[test]
    fn the_path_passes_through_every_waypoint_with_continuous_curvature() {
        for (text, closed) in [(LAP, true), ("0, 0\n1, 0.5\n3, 0.2\n4, 1\n", false)] {
            let w = Waypoints::parse(text, "p.csv", 0.4, 0.2).unwrap();
            for (k, p) in w.points().iter().enumerate() {
                let at = if k < w.segments() {
                    w.derivatives(k, 0.0)
                } else {
                    w.derivatives(k - 1, w.u[k] - w.u[k - 1])
                };
                assert!((at.0[0] - p[0]).abs() < 1e-12 && (at.1[0] - p[1]).abs() < 1e-12);
            }
            // Curvature from both sides of every inner knot (and the closing one).
            let last = w.segments();
            let joints: Vec<(usize, usize)> = (1..last)
                .map(|k| (k - 1, k))
                .chain(closed.then_some((last - 1, 0)))
                .collect();
            for (before, after) in joints {
                let end = w.u[before + 1] - w.u[before];
                let left = w.curvature(before, end);
                let right = w.curvature(after, 0.0);
                assert!((left - right).abs() < 1e-9, "{text}: {left} {right}");
                // And its slope (by differences one micrometre of u either side).
                let e = 1e-6;
                let slope_left = (left - w.curvature(before, end - e)) / e;
                let slope_right = (w.curvature(after, e) - right) / e;
                assert!(
                    (slope_left - slope_right).abs() < 1e-4,
                    "{text}: {slope_left} {slope_right}"
                );
            }
        }
    }

    #[test]
    fn the_robot_moves_from_rest_to_rest_along_the_arc_length() {
        let w = Waypoints::parse(LAP, "lap.csv", 0.4, 0.2).unwrap();
        let (p0, _, v0, _) = w.state(0.0);
        assert_eq!((p0, v0), ([0.0, 0.0], 0.0));
        let (end, _, v_end, w_end) = w.state(w.duration() + 1.0);
        assert!((end[0]).abs() < 1e-9 && end[1].abs() < 1e-9 && v_end == 0.0 && w_end == 0.0);
        assert_eq!(w.peak_speed(), 0.4);
        // The distance travelled equals the arc length: P moved at v_r along the tangent.
        let n = 20_000;
        let dt = w.duration() / n as f64;
        let mut travelled = 0.0;
        let mut prev = w.state(0.0).0;
        for k in 1..=n {
            let p = w.state(k as f64 * dt).0;
            travelled += math::hypot(p[0] - prev[0], p[1] - prev[1]);
            prev = p;
        }
        assert!(
            (travelled / w.length() - 1.0).abs() < 1e-6,
            "{travelled} {}",
            w.length()
        );
        // The heading goes once around a lap.
        let turned = w.state(w.duration()).1 - w.state(0.0).1;
        assert!((turned - std::f64::consts::TAU).abs() < 1e-9, "{turned}");
    }

    #[test]
    fn bad_waypoints_are_named_by_file_line_and_rule() {
        let many: String = (0..=MAX_WAYPOINTS).map(|k| format!("{k}, 0\n")).collect();
        let e = Waypoints::parse(&many, "w.csv", 0.4, 0.2).unwrap_err();
        assert_eq!(e, "w.csv: 201 waypoints, at most 200");
        let cases = [
            ("0, 0\n", "w.csv: 1 waypoints, a path needs at least two"),
            (
                "0, 0\n0.0001, 0\n",
                "w.csv line 2: the waypoint is 0.0001 m from the one before",
            ),
            ("0, 0\n1, inf\n", "w.csv line 2: inf is not a finite number"),
            (
                "0, 0\n1, 2, 3\n",
                "w.csv line 2: 3 values, a row has two: x, y",
            ),
            (
                "0, 0\nnorth, 1\n",
                "w.csv line 2: \"north, 1\" is not two numbers",
            ),
        ];
        for (text, want) in cases {
            let e = Waypoints::parse(text, "w.csv", 0.4, 0.2).unwrap_err();
            assert!(e.starts_with(want), "{e}");
        }
    }
}
