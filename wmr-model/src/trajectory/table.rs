//! Profile 4: the reference robot's velocities from a table of rows t, v_r, omega_r.

/// A velocity table: rows (t, v_r, omega_r), t strictly increasing (t is the time since the
/// start); v_r and omega_r linear in t between rows, the first row's values before it and the
/// last row's after it.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The file it was read from, as errors name it.
    origin: String,
    /// The file's line of each row.
    lines: Vec<usize>,
    t: Vec<f64>,
    v: Vec<f64>,
    omega: Vec<f64>,
    /// The integral of omega_r from the first row to each row.
    turned: Vec<f64>,
}

impl Table {
    /// Reads the CSV text of file `origin`: a row `t, v_r, omega_r` per line (numbers, comma
    /// separated); blank lines and lines starting with `#` are skipped, and so is a first row
    /// that is not numbers (a header). An error names the file, the line and the rule.
    pub fn parse(text: &str, origin: &str) -> Result<Table, String> {
        let (mut t, mut v, mut omega, mut lines) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (n, [ti, vi, wi]) in super::csv::rows::<3>(text, origin, "t, v_r, omega_r")? {
            if let Some(&last) = t.last()
                && ti <= last
            {
                return Err(format!(
                    "{origin} line {n}: t = {ti} does not increase (the row before has t = {last})"
                ));
            }
            lines.push(n);
            t.push(ti);
            v.push(vi);
            omega.push(wi);
        }
        if t.len() < 2 {
            return Err(format!(
                "{origin}: {} rows, a table needs at least two",
                t.len()
            ));
        }
        let mut turned = vec![0.0];
        for k in 1..t.len() {
            turned.push(turned[k - 1] + 0.5 * (omega[k - 1] + omega[k]) * (t[k] - t[k - 1]));
        }
        Ok(Table {
            origin: origin.to_string(),
            lines,
            t,
            v,
            omega,
            turned,
        })
    }

    /// The file it was read from.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The rows' times (where the velocities' slopes change).
    pub fn knots(&self) -> &[f64] {
        &self.t
    }

    /// The rows: (line of the file, t, v_r, omega_r) of each.
    pub fn rows(&self) -> impl Iterator<Item = (usize, f64, f64, f64)> + '_ {
        (0..self.t.len()).map(|k| (self.lines[k], self.t[k], self.v[k], self.omega[k]))
    }

    /// The segment [t_k, t_k+1) holding `tau`, or `None` before the first row / after the last.
    fn segment(&self, tau: f64) -> Option<usize> {
        let last = self.t.len() - 1;
        if tau < self.t[0] || tau >= self.t[last] {
            return None;
        }
        Some(self.t.partition_point(|&x| x <= tau) - 1)
    }

    /// v_r, omega_r at `tau`.
    pub fn velocities(&self, tau: f64) -> (f64, f64) {
        let last = self.t.len() - 1;
        match self.segment(tau) {
            Some(k) => {
                let a = (tau - self.t[k]) / (self.t[k + 1] - self.t[k]);
                let lerp = |x: &[f64]| x[k] + a * (x[k + 1] - x[k]);
                (lerp(&self.v), lerp(&self.omega))
            }
            None if tau < self.t[0] => (self.v[0], self.omega[0]),
            None => (self.v[last], self.omega[last]),
        }
    }

    /// The integral of omega_r from the first row's time to `tau` (negative before it).
    fn turned_from_first(&self, tau: f64) -> f64 {
        let last = self.t.len() - 1;
        match self.segment(tau) {
            Some(k) => {
                let dt = tau - self.t[k];
                let slope = (self.omega[k + 1] - self.omega[k]) / (self.t[k + 1] - self.t[k]);
                self.turned[k] + self.omega[k] * dt + 0.5 * slope * dt * dt
            }
            None if tau < self.t[0] => self.omega[0] * (tau - self.t[0]),
            None => self.turned[last] + self.omega[last] * (tau - self.t[last]),
        }
    }

    /// The integral of omega_r from the start (tau = 0) to `tau`, in closed form.
    pub fn turned(&self, tau: f64) -> f64 {
        self.turned_from_first(tau) - self.turned_from_first(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str =
        "# a test table\nt, v_r, omega_r\n0, 0, 0\n2, 0.5, 0\n\n4, 0.5, 1\n6, 0, 0\n";

    #[test]
    fn a_table_interpolates_and_holds_its_ends() {
        let tab = Table::parse(TEXT, "test.csv").unwrap();
        assert_eq!(tab.knots(), [0.0, 2.0, 4.0, 6.0]);
        assert_eq!(tab.velocities(1.0), (0.25, 0.0));
        assert_eq!(tab.velocities(3.0), (0.5, 0.5));
        assert_eq!(tab.velocities(-1.0), (0.0, 0.0));
        assert_eq!(tab.velocities(9.0), (0.0, 0.0));
        // The turn: 0 until 2 s, then omega ramps 0 -> 1 -> 0 over 2..6 s: 2 rad in all.
        assert_eq!(tab.turned(2.0), 0.0);
        assert!((tab.turned(3.0) - 0.25).abs() < 1e-15);
        assert!((tab.turned(6.0) - 2.0).abs() < 1e-15);
        assert!((tab.turned(8.0) - 2.0).abs() < 1e-15);
    }

    #[test]
    fn a_bad_table_is_named_by_file_line_and_rule() {
        let cases = [
            ("0, 0, 0\n1, 2\n", "t.csv line 2: 2 values, a row has three"),
            (
                "0, 0, 0\n1, nan, 0\n",
                "t.csv line 2: NaN is not a finite number",
            ),
            (
                "0, 0, 0\n1, 0, 0\n1, 0, 0\n",
                "t.csv line 3: t = 1 does not increase",
            ),
            (
                "t, v, w\n0, 0, 0\n",
                "t.csv: 1 rows, a table needs at least two",
            ),
            (
                "0, 0, 0\nfast, 0, 0\n",
                "t.csv line 2: \"fast, 0, 0\" is not three numbers",
            ),
            ("", "t.csv: 0 rows"),
        ];
        for (text, want) in cases {
            let e = Table::parse(text, "t.csv").unwrap_err();
            assert!(e.starts_with(want), "{e}");
        }
    }
}
