//! The numbers a closed-loop run is judged by, computed from its signals: the one definition
//! every master uses (the Rust master writes them, the fmpy harness asks `wmr-cosim --metrics`
//! for them), and the claims of the paper's section V they are compared with.

use crate::closed_loop::Sample;
use crate::reference::tracking_error;

/// The length of the window at the end of a run over which its tail is judged, "the last 5 s"
/// [s]: max |e_i| and max |e_theta_i| there, and the observer's bias (the mean of v_hat - v and
/// omega_hat - omega) there. Every claim of section V, the scorecard and the studies reads it.
pub const TAIL_WINDOW: f64 = 5.0;

/// What section V reports for one configuration: max_i |e_i| stays below `e_bound` from
/// `e_from` on, max_i |e_theta_i| below `e_theta_bound` from `e_theta_from` on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Claim {
    pub e_bound: f64,
    pub e_from: f64,
    pub e_theta_bound: f64,
    pub e_theta_from: f64,
}

/// The claims of section V, per configuration (parameter set) of the closed loop: the proposed
/// controller and the two comparisons (conventional ISM, high-gain observer).
pub const SECTION_V: [(&str, Claim); 3] = [
    (
        "proposed",
        Claim {
            e_bound: 2.402e-2,
            e_from: 3.124,
            e_theta_bound: 5.909e-4,
            e_theta_from: 4.96,
        },
    ),
    (
        "ism",
        Claim {
            e_bound: 2.42e-2,
            e_from: 5.654,
            e_theta_bound: 1.889e-3,
            e_theta_from: 8.105,
        },
    ),
    (
        "hgo",
        Claim {
            e_bound: 0.1722,
            e_from: 5.409,
            e_theta_bound: 0.4221,
            e_theta_from: 3.509,
        },
    ),
];

/// The claim for the proposed controller: "the paper's bound" of [`Metrics`].
pub const PAPER: Claim = SECTION_V[0].1;

/// The claim of section V for configuration `name`, if it reports one.
pub fn claim(name: &str) -> Option<Claim> {
    SECTION_V.iter().find(|(n, _)| *n == name).map(|(_, c)| *c)
}

/// The signals the metrics need, one value per communication point.
pub struct Columns<'a> {
    pub t: &'a [f64],
    /// The plant's (true) pose x, y, phi.
    pub pose: [&'a [f64]; 3],
    /// The reference pose x_r, y_r, phi_r at the same points.
    pub pose_r: [&'a [f64]; 3],
    /// e_theta1, e_theta2.
    pub e_theta: [&'a [f64]; 2],
    /// u1, u2.
    pub u: [&'a [f64]; 2],
    pub v: &'a [f64],
    pub v_hat: &'a [f64],
    pub omega: &'a [f64],
    pub omega_hat: &'a [f64],
}

/// The error signals of a run, per communication point.
#[derive(Debug, Clone, PartialEq)]
pub struct Errors {
    /// e1, e2, e3 (14) of the plant's pose against the reference at the same point: the
    /// robot's own errors, whatever the controller measured or when it computed its e_i.
    pub e: [Vec<f64>; 3],
    /// max_i |e_i|.
    pub e_max: Vec<f64>,
    /// max_i |e_theta_i| of the controller's e_theta1, e_theta2.
    pub e_theta_max: Vec<f64>,
}

/// The tracking errors (14) of the robot at `pose` against `pose_r`, per point: e1, e2, e3 and
/// max_i |e_i|.
pub fn position_errors(pose: [&[f64]; 3], pose_r: [&[f64]; 3]) -> ([Vec<f64>; 3], Vec<f64>) {
    let at = |p: &[&[f64]; 3], k: usize| [p[0][k], p[1][k], p[2][k]];
    let rows: Vec<[f64; 3]> = (0..pose[0].len())
        .map(|k| tracking_error(at(&pose_r, k), at(&pose, k)))
        .collect();
    let e_max = rows
        .iter()
        .map(|r| r.iter().fold(0.0_f64, |m, x| m.max(x.abs())))
        .collect();
    (
        [0, 1, 2].map(|i| rows.iter().map(|r| r[i]).collect()),
        e_max,
    )
}

impl Columns<'_> {
    pub fn errors(&self) -> Errors {
        let (e, e_max) = position_errors(self.pose, self.pose_r);
        let [a, b] = self.e_theta;
        Errors {
            e,
            e_max,
            e_theta_max: a.iter().zip(b).map(|(x, y)| x.abs().max(y.abs())).collect(),
        }
    }
}

/// First time after which `value <= bound` holds to the end.
pub fn settling_time(t: &[f64], value: &[f64], bound: f64) -> Option<f64> {
    match value.iter().rposition(|v| *v > bound) {
        None => t.first().copied(),
        Some(i) if i + 1 < t.len() => Some(t[i + 1]),
        Some(_) => None,
    }
}

/// The largest of `value` from time `from` on (within 1e-12 s), `None` if the run ends before.
pub fn max_from(t: &[f64], value: &[f64], from: f64) -> Option<f64> {
    value
        .iter()
        .zip(t)
        .filter(|(_, ti)| **ti >= from - 1e-12)
        .map(|(x, _)| *x)
        .reduce(f64::max)
}

/// The largest change of u1 or u2 between consecutive samples from t = 1 s on (chattering).
pub fn max_jump_after_1s(t: &[f64], [u1, u2]: [&[f64]; 2]) -> f64 {
    (0..t.len().saturating_sub(1))
        .filter(|&k| t[k] >= 1.0)
        .map(|k| (u1[k + 1] - u1[k]).abs().max((u2[k + 1] - u2[k]).abs()))
        .fold(0.0, f64::max)
}

/// How well any controller tracks, from the signals every controller has: the plant's pose,
/// the reference's and the two voltages (the scorecard's numbers; [`Metrics`] adds those of the
/// paper's controller's own outputs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Score {
    pub stop_time: f64,
    /// max_i |e_i| over the last 5 s.
    pub max_e_last5: Option<f64>,
    /// First time after which max_i |e_i| stays below the paper's bound ([`PAPER`]).
    pub settle_e_paper: Option<f64>,
    /// Root mean square over the run of the position error sqrt(e1^2 + e2^2) [m].
    pub rms_e: f64,
    /// Root mean square over the run of the voltages, sqrt(mean((u1^2 + u2^2) / 2)) [V].
    pub rms_u: f64,
    /// max |u_i| over the run [V].
    pub peak_u: f64,
    /// [`max_jump_after_1s`] [V].
    pub max_u_jump_after_1s: f64,
    /// True when every signal read was finite.
    pub all_finite: bool,
}

impl Score {
    /// From the times, the tracking errors and their max_i |e_i| ([`position_errors`]) and
    /// the voltages.
    pub fn of(
        t: &[f64],
        (e, e_max): (&[Vec<f64>; 3], &[f64]),
        u: [&[f64]; 2],
        all_finite: bool,
    ) -> Self {
        let n = t.len().max(1) as f64;
        let end = t.last().copied().unwrap_or(0.0);
        let [e1, e2, _] = e;
        let rms_e = (e1.iter().zip(e2).map(|(a, b)| a * a + b * b).sum::<f64>() / n).sqrt();
        let [u1, u2] = u;
        let rms_u = (u1
            .iter()
            .zip(u2)
            .map(|(a, b)| (a * a + b * b) / 2.0)
            .sum::<f64>()
            / n)
            .sqrt();
        let peak_u = u1.iter().chain(u2).fold(0.0_f64, |m, x| m.max(x.abs()));
        Self {
            stop_time: end,
            max_e_last5: max_from(t, e_max, end - TAIL_WINDOW),
            settle_e_paper: settling_time(t, e_max, PAPER.e_bound),
            rms_e,
            rms_u,
            peak_u,
            max_u_jump_after_1s: max_jump_after_1s(t, u),
            all_finite,
        }
    }
}

/// A run measured against a [`Claim`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Against {
    /// max_i |e_i| from the claim's time on.
    pub max_e_after: Option<f64>,
    pub max_e_theta_after: Option<f64>,
    /// First time after which max_i |e_i| stays below the claim's bound.
    pub settle_e: Option<f64>,
    pub settle_e_theta: Option<f64>,
}

impl Against {
    pub fn of(t: &[f64], errors: &Errors, claim: Claim) -> Self {
        Self {
            max_e_after: max_from(t, &errors.e_max, claim.e_from),
            max_e_theta_after: max_from(t, &errors.e_theta_max, claim.e_theta_from),
            settle_e: settling_time(t, &errors.e_max, claim.e_bound),
            settle_e_theta: settling_time(t, &errors.e_theta_max, claim.e_theta_bound),
        }
    }
}

/// Numbers the paper reports, and a few more, computed from a run; a window the run does not
/// reach gives `None`. The position errors e_i are those of [`Errors::e`]; e_theta_i, the
/// voltages and the estimates are the controller's outputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    pub stop_time: f64,
    pub samples: usize,
    /// First time after which max_i |e_i| stays below the paper's bound ([`PAPER`]), if it does.
    pub settle_e_paper: Option<f64>,
    /// First time after which max_i |e_i| stays below 1e-2.
    pub settle_e_1e2: Option<f64>,
    /// First time after which max_i |e_theta_i| stays below the paper's bound.
    pub settle_e_theta_paper: Option<f64>,
    /// First time after which max_i |e_theta_i| stays below 1e-2.
    pub settle_e_theta_1e2: Option<f64>,
    /// max_i |e_theta_i| from the paper's time (4.96 s) on.
    pub max_e_theta_after_4_96: Option<f64>,
    /// max_i |e_i| from the paper's time (3.124 s) on.
    pub max_e_after_3_124: Option<f64>,
    /// max_i |e_i| over the last 5 s.
    pub max_e_last5: Option<f64>,
    /// max_i |e_theta_i| over the last 5 s.
    pub max_e_theta_last5: Option<f64>,
    pub u1_range: [f64; 2],
    pub u2_range: [f64; 2],
    /// Largest change of u1 or u2 between consecutive samples from t = 1 s on (chattering).
    pub max_u_jump_after_1s: f64,
    /// Mean of v_hat - v and omega_hat - omega over the last 5 s (observer bias).
    pub bias_v: f64,
    pub bias_omega: f64,
    /// True when every recorded signal is finite.
    pub all_finite: bool,
}

impl Metrics {
    /// From signal columns and their [`Columns::errors`]; `all_finite` says whether every
    /// recorded signal was finite.
    pub fn from_columns(c: &Columns, errors: &Errors, all_finite: bool) -> Self {
        let t = c.t;
        let n = t.len();
        let (e, eth) = (&errors.e_max, &errors.e_theta_max);
        let end = t.last().copied().unwrap_or(0.0);
        let last5 = end - TAIL_WINDOW;
        let paper = Against::of(t, errors, PAPER);
        let range = |u: &[f64]| {
            u.iter()
                .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], x| {
                    [lo.min(*x), hi.max(*x)]
                })
        };
        let [u1, u2] = c.u;
        let jump = max_jump_after_1s(t, c.u);
        let mean_last5 = |a: &[f64], b: &[f64]| {
            let d: Vec<f64> = (0..n)
                .filter(|&k| t[k] >= last5 - 1e-12)
                .map(|k| a[k] - b[k])
                .collect();
            d.iter().sum::<f64>() / d.len().max(1) as f64
        };
        Self {
            stop_time: end,
            samples: n,
            settle_e_paper: paper.settle_e,
            settle_e_1e2: settling_time(t, e, 1e-2),
            settle_e_theta_paper: paper.settle_e_theta,
            settle_e_theta_1e2: settling_time(t, eth, 1e-2),
            max_e_theta_after_4_96: paper.max_e_theta_after,
            max_e_after_3_124: paper.max_e_after,
            max_e_last5: max_from(t, e, last5),
            max_e_theta_last5: max_from(t, eth, last5),
            u1_range: range(u1),
            u2_range: range(u2),
            max_u_jump_after_1s: jump,
            bias_v: mean_last5(c.v_hat, c.v),
            bias_omega: mean_last5(c.omega_hat, c.omega),
            all_finite,
        }
    }

    /// From the samples of [`crate::closed_loop::run`].
    pub fn of(samples: &[Sample]) -> Self {
        let col = |f: &dyn Fn(&Sample) -> f64| samples.iter().map(f).collect::<Vec<f64>>();
        let t = col(&|s| s.t);
        let pose = [0, 1, 2].map(|i| col(&|s| s.plant[i]));
        let pose_r = [0, 1, 2].map(|i| col(&|s| s.controller.pose_r[i]));
        let eth = [0, 1].map(|i| col(&|s| s.controller.e_theta[i]));
        let u = [0, 1].map(|i| col(&|s| s.controller.u[i]));
        let (v, v_hat) = (col(&|s| s.plant[3]), col(&|s| s.controller.estimate[3]));
        let (omega, omega_hat) = (col(&|s| s.plant[4]), col(&|s| s.controller.estimate[4]));
        let all_finite = samples.iter().all(|s| {
            let c = &s.controller;
            s.plant
                .iter()
                .chain(&c.u)
                .chain(&c.pose_r)
                .chain(&c.estimate)
                .chain(&c.e)
                .chain(&c.e_theta)
                .chain(&c.s)
                .chain(&c.vel_c)
                .all(|v| v.is_finite())
        });
        let columns = Columns {
            t: &t,
            pose: [&pose[0], &pose[1], &pose[2]],
            pose_r: [&pose_r[0], &pose_r[1], &pose_r[2]],
            e_theta: [&eth[0], &eth[1]],
            u: [&u[0], &u[1]],
            v: &v,
            v_hat: &v_hat,
            omega: &omega,
            omega_hat: &omega_hat,
        };
        Self::from_columns(&columns, &columns.errors(), all_finite)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::Evaluation;

    #[test]
    fn settling_time_is_first_time_of_staying_inside() {
        let mk = |t: f64, e: f64| Sample {
            t,
            plant: [0.0; 5],
            // The robot at the origin, heading 0: e1 = x_r.
            controller: Evaluation {
                pose_r: [e, 0.0, 0.0],
                ..Default::default()
            },
        };
        let s = [
            mk(0.0, 1.0),
            mk(1.0, 0.1),
            mk(2.0, 1.0),
            mk(3.0, 0.1),
            mk(4.0, 0.0),
        ];
        let m = Metrics::of(&s);
        assert_eq!(m.settle_e_1e2, Some(4.0));
        assert_eq!(m.settle_e_paper, Some(4.0));
        assert_eq!(m.max_e_last5, Some(1.0));
        assert_eq!(
            m.max_e_after_3_124,
            Some(0.0),
            "3 s is before the paper's 3.124 s"
        );
        assert_eq!(
            m.max_e_theta_after_4_96, None,
            "a 4 s run does not reach 4.96 s"
        );
        let t = [0.0, 1.0, 2.0, 3.0];
        assert_eq!(settling_time(&t, &[1.0, 0.1, 1.0, 0.1], 0.5), Some(3.0));
        assert_eq!(settling_time(&t, &[0.1; 4], 0.5), Some(0.0));
        assert_eq!(settling_time(&t, &[0.1, 0.1, 0.1, 1.0], 0.5), None);
    }

    /// The score of a made-up run: errors (3, 4) m then 0 (RMS position error 5 / sqrt 2), the
    /// voltages 1 and -1 V then a jump to 3 V at 1.5 s.
    #[test]
    fn a_score_is_computed_from_errors_and_voltages() {
        let t = [0.0, 1.0, 1.5, 2.0];
        let e = [
            vec![3.0, 0.0, 0.0, 0.0],
            vec![4.0, 0.0, 0.0, 0.0],
            vec![0.0; 4],
        ];
        let e_max = [4.0, 0.0, 0.0, 0.0];
        let (u1, u2) = ([1.0, 1.0, 1.0, 3.0], [-1.0, -1.0, -1.0, -1.0]);
        let s = Score::of(&t, (&e, &e_max), [&u1, &u2], true);
        assert_eq!(s.rms_e, (25.0_f64 / 4.0).sqrt());
        assert_eq!(s.rms_u, ((1.0 + 1.0 + 1.0 + 5.0) / 4.0_f64).sqrt());
        assert_eq!(s.peak_u, 3.0);
        assert_eq!(s.max_u_jump_after_1s, 2.0);
        assert_eq!(s.settle_e_paper, Some(1.0));
        assert_eq!(
            s.max_e_last5,
            Some(4.0),
            "a 2 s run's last 5 s is all of it"
        );
        assert_eq!(s.stop_time, 2.0);
    }

    /// A 20 s run whose error is 1e-3 but for two peaks, one 0.5 s inside the last 5 s (at
    /// 15.5 s) and a larger one 0.5 s outside it (at 14.5 s): only a window of 5 s gives the
    /// inner peak (4 s gives the background, 6 s the outer peak). The same for the bias.
    fn tail_run() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..=20_000).map(|k| k as f64 * 1e-3).collect();
        let peak = |at: f64, x: f64, bg: f64| -> Vec<f64> {
            t.iter()
                .map(|ti| if (ti - at).abs() < 1e-9 { x } else { bg })
                .collect()
        };
        let e = peak(15.5, 5e-3, 1e-3);
        let outer = peak(14.5, 9e-3, 0.0);
        let e: Vec<f64> = e.iter().zip(&outer).map(|(a, b)| a.max(*b)).collect();
        // The bias: 0.2 from 14.5 s to 15 s (outside), 0 after: the mean over the last 5 s is 0.
        let bias = t
            .iter()
            .map(|ti| if (14.5..15.0).contains(ti) { 0.2 } else { 0.0 })
            .collect();
        (t, e, bias)
    }

    #[test]
    fn the_tail_is_the_last_5_s_exactly() {
        assert_eq!(TAIL_WINDOW, 5.0, "every claim is judged over the last 5 s");
        let (t, e, bias) = tail_run();
        let n = t.len();
        let zeros = vec![0.0; n];
        let errs = [e.clone(), zeros.clone(), zeros.clone()];
        let s = Score::of(&t, (&errs, &e), [&zeros, &zeros], true);
        assert_eq!(s.max_e_last5, Some(5e-3));
        // Metrics from signals: the robot at x = -e (heading 0, the reference at the origin)
        // has e1 = e; e_theta the same; v_hat - v the bias.
        let x: Vec<f64> = e.iter().map(|v| -v).collect();
        let columns = Columns {
            t: &t,
            pose: [&x, &zeros, &zeros],
            pose_r: [&zeros, &zeros, &zeros],
            e_theta: [&e, &zeros],
            u: [&zeros, &zeros],
            v: &zeros,
            v_hat: &bias,
            omega: &zeros,
            omega_hat: &bias,
        };
        let m = Metrics::from_columns(&columns, &columns.errors(), true);
        assert_eq!(m.max_e_last5, Some(5e-3));
        assert_eq!(m.max_e_theta_last5, Some(5e-3));
        assert_eq!((m.bias_v, m.bias_omega), (0.0, 0.0));
    }

    #[test]
    fn a_claim_is_checked_from_its_own_time_and_bound() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let errors = Errors {
            e: [vec![0.0; 5], vec![0.0; 5], vec![0.0; 5]],
            e_max: vec![1.0, 0.5, 0.3, 0.2, 0.25],
            e_theta_max: vec![1.0, 0.1, 0.05, 0.5, 0.01],
        };
        let c = Claim {
            e_bound: 0.3,
            e_from: 2.0,
            e_theta_bound: 0.2,
            e_theta_from: 4.0 + 1e-13,
        };
        let a = Against::of(&t, &errors, c);
        assert_eq!(a.max_e_after, Some(0.3));
        assert_eq!(a.settle_e, Some(2.0));
        assert_eq!(
            a.max_e_theta_after,
            Some(0.01),
            "4 s is within 1e-12 of the claim's time"
        );
        assert_eq!(a.settle_e_theta, Some(4.0));
        assert_eq!(claim("ism").map(|c| c.e_bound), Some(2.42e-2));
        assert_eq!(claim("fast"), None);
    }
}
