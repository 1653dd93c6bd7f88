//! The closed loop of section V as an FMI master wires it: zero-order hold both ways, one
//! communication step h. At each communication point the controller shows its voltages for the
//! plant's pose at that point (held from the last step, or computed there with
//! `output_timing` = 1), the plant holds them over the step, and both advance by h.

use fmu_decl::{Declared, Kind, Value};
use wmr_system::{Literal, System};

use crate::controller::{Controller, ControllerParams, Evaluation};
use crate::plant::{Plant, PlantParams};
use crate::reference::tracking_error;

/// The plant and controller parameters under parameter set `name` of the closed loop's system
/// description (`systems/wmr_closed_loop.toml`: `proposed`, `ism`, `hgo`), applied by variable
/// name through the parameters' declarations, as an FMI master applies them to the FMUs.
pub fn parameter_set(name: &str) -> Result<(PlantParams, ControllerParams), String> {
    let system = System::closed_loop();
    let mut plant = PlantParams::default();
    let mut controller = ControllerParams::default();
    for b in system.bindings(name, &[])? {
        match system.components[b.component].name.as_str() {
            "plant" => apply(&mut plant, &b.name, &b.value)?,
            "controller" => apply(&mut controller, &b.name, &b.value)?,
            other => return Err(format!("the pure-Rust loop has no component {other:?}")),
        }
    }
    Ok((plant, controller))
}

/// Sets the declared variable `name` of `block` from a system file's literal.
fn apply<T: Declared>(block: &mut T, name: &str, value: &Literal) -> Result<(), String> {
    let kind = T::index_of(name)
        .map(|i| T::table()[i].kind)
        .ok_or_else(|| format!("no parameter named `{name}`"))?;
    let v = match (kind, value) {
        (Kind::Real, Literal::Real(x)) => Value::Real(*x),
        (Kind::Real, Literal::Integer(i)) => Value::Real(*i as f64),
        (Kind::Integer, Literal::Integer(i)) => {
            Value::Integer(i32::try_from(*i).map_err(|e| format!("`{name}`: {e}"))?)
        }
        (Kind::Boolean, Literal::Boolean(b)) => Value::Boolean(*b),
        (Kind::String, Literal::String(s)) => Value::String(s),
        _ => return Err(format!("`{name}` = {value}: not a {} value", kind.name())),
    };
    block.set_named(name, v)
}

/// One communication point of the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t: f64,
    /// Plant state [x, y, phi, v, omega].
    pub plant: [f64; 5],
    pub controller: Evaluation,
}

/// Runs the loop from t = 0 to `stop` with communication step `h`; samples every point,
/// including t = 0 and the last one. `Err`: a parameter refused, or the loop diverged.
pub fn run(
    plant: PlantParams,
    controller: ControllerParams,
    h: f64,
    stop: f64,
) -> Result<Vec<Sample>, String> {
    let n = (stop / h).round() as usize;
    let times: Vec<f64> = (0..=n).map(|k| k as f64 * h).collect();
    run_points(plant, controller, &times, &vec![h; n])
}

/// The loop over the communication points `times` (from `times[0]`) with the step sizes `hs`
/// (`hs[k]` from `times[k]`; one fewer than `times`), exactly as a master drives the FMUs: each
/// model is told the communication point before it steps.
pub fn run_points(
    plant: PlantParams,
    controller: ControllerParams,
    times: &[f64],
    hs: &[f64],
) -> Result<Vec<Sample>, String> {
    assert_eq!(hs.len() + 1, times.len(), "one step size per interval");
    let t0 = times[0];
    let mut plant = Plant::new(plant, t0).map_err(|e| e.to_string())?;
    let mut ctrl = Controller::new(controller, t0, plant.pose()).map_err(|e| e.to_string())?;
    let mut out = Vec::with_capacity(times.len());
    for (k, &t) in times.iter().enumerate() {
        let pose = plant.pose();
        let (ev, _) = ctrl.outputs(pose);
        let s = plant.state();
        out.push(Sample {
            t,
            plant: [s[0], s[1], s[2], s[3], s[4]],
            controller: ev,
        });
        let Some(&h) = hs.get(k) else { break };
        ctrl.advance(t, pose, h)
            .map_err(|why| format!("step from t = {t}: {why}"))?;
        plant.set_time(t);
        plant.step(ev.u, h);
    }
    Ok(out)
}

/// Numbers the paper reports, and a few more, computed from a run. The definitions are those of
/// the fmpy harness (`src/wmrharness/metrics.py`); a window the run does not reach gives
/// `None`. The position errors e_i are those of the plant's pose against the reference at the
/// same communication point (14); e_theta_i, the voltages and the estimates are the
/// controller's outputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    pub stop_time: f64,
    pub samples: usize,
    /// First time after which max_i |e_i| stays below 2.402e-2 (the paper's bound), if it does.
    /// Here and below, e_i of the plant's pose against the reference at the same point.
    pub settle_e_paper: Option<f64>,
    /// First time after which max_i |e_i| stays below 1e-2.
    pub settle_e_1e2: Option<f64>,
    /// First time after which max_i |e_theta_i| stays below 5.909e-4.
    pub settle_e_theta_paper: Option<f64>,
    /// First time after which max_i |e_theta_i| stays below 1e-2.
    pub settle_e_theta_1e2: Option<f64>,
    /// max_i |e_theta_i| over [4.96 s, end].
    pub max_e_theta_after_4_96: Option<f64>,
    /// max_i |e_i| over [3.124 s, end].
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

/// First time after which `value <= bound` holds to the end.
pub fn settling_time(t: &[f64], value: &[f64], bound: f64) -> Option<f64> {
    match value.iter().rposition(|v| *v > bound) {
        None => t.first().copied(),
        Some(i) if i + 1 < t.len() => Some(t[i + 1]),
        Some(_) => None,
    }
}

fn max_abs_of(cols: &[&[f64]], k: usize) -> f64 {
    cols.iter().fold(0.0, |m, c| m.max(c[k].abs()))
}

impl Metrics {
    /// From signal columns; `all_finite` says whether every recorded signal was finite.
    pub fn from_columns(c: &Columns, all_finite: bool) -> Self {
        let t = c.t;
        let n = t.len();
        // The tracking errors (14) of the robot itself, whatever the controller measured or
        // when it computed its own e_i.
        let e: Vec<f64> = (0..n)
            .map(|k| {
                let at = |p: &[&[f64]; 3]| [p[0][k], p[1][k], p[2][k]];
                let e = tracking_error(at(&c.pose_r), at(&c.pose));
                e.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
            })
            .collect();
        let eth: Vec<f64> = (0..n).map(|k| max_abs_of(&c.e_theta, k)).collect();
        let end = t.last().copied().unwrap_or(0.0);
        let last5 = |ti: f64| ti >= end - 5.0 - 1e-12;
        let max_where = |v: &[f64], keep: &dyn Fn(f64) -> bool| {
            v.iter()
                .zip(t)
                .filter(|(_, ti)| keep(**ti))
                .map(|(x, _)| *x)
                .reduce(f64::max)
        };
        let range = |u: &[f64]| {
            u.iter()
                .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], x| {
                    [lo.min(*x), hi.max(*x)]
                })
        };
        let [u1, u2] = c.u;
        let jump = (0..n.saturating_sub(1))
            .filter(|&k| t[k] >= 1.0)
            .map(|k| (u1[k + 1] - u1[k]).abs().max((u2[k + 1] - u2[k]).abs()))
            .fold(0.0, f64::max);
        let mean_last5 = |a: &[f64], b: &[f64]| {
            let d: Vec<f64> = (0..n)
                .filter(|&k| last5(t[k]))
                .map(|k| a[k] - b[k])
                .collect();
            d.iter().sum::<f64>() / d.len().max(1) as f64
        };
        Self {
            stop_time: end,
            samples: n,
            settle_e_paper: settling_time(t, &e, 2.402e-2),
            settle_e_1e2: settling_time(t, &e, 1e-2),
            settle_e_theta_paper: settling_time(t, &eth, 5.909e-4),
            settle_e_theta_1e2: settling_time(t, &eth, 1e-2),
            max_e_theta_after_4_96: max_where(&eth, &|ti| ti >= 4.96 - 1e-12),
            max_e_after_3_124: max_where(&e, &|ti| ti >= 3.124 - 1e-12),
            max_e_last5: max_where(&e, &last5),
            max_e_theta_last5: max_where(&eth, &last5),
            u1_range: range(u1),
            u2_range: range(u2),
            max_u_jump_after_1s: jump,
            bias_v: mean_last5(c.v_hat, c.v),
            bias_omega: mean_last5(c.omega_hat, c.omega),
            all_finite,
        }
    }

    /// From the samples of [`run`].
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
        Self::from_columns(&columns, all_finite)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
            m.max_e_theta_after_4_96, None,
            "a 4 s run does not reach 4.96 s"
        );
        let t = [0.0, 1.0, 2.0, 3.0];
        assert_eq!(settling_time(&t, &[1.0, 0.1, 1.0, 0.1], 0.5), Some(3.0));
        assert_eq!(settling_time(&t, &[0.1; 4], 0.5), Some(0.0));
        assert_eq!(settling_time(&t, &[0.1, 0.1, 0.1, 1.0], 0.5), None);
    }
}
