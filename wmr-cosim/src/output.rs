//! What a run writes, for both masters (the fmpy master hands its signals to
//! `wmr-cosim --metrics --out DIR`): `signals.csv` (floats as Python's `repr` writes them, the text
//! earlier releases wrote) and `metrics.json` ([`measure`]), all or nothing.

use std::path::{Path, PathBuf};

use wmr_model::metrics::{
    Against, Columns, Errors, Metrics, SECTION_V, Score, claim, position_errors,
};

use crate::{Trace, UsageError};

/// A float as Python's `repr` writes it (shortest round-trip digits; exponent form below 1e-4
/// and from 1e16 on, with a signed two-digit exponent), so both masters write the same CSV text.
pub fn py_repr(x: f64) -> String {
    let s = format!("{x:?}");
    match s.split_once('e') {
        None => s,
        Some((mantissa, exp)) => {
            let (sign, digits) = match exp.strip_prefix('-') {
                Some(d) => ('-', d),
                None => ('+', exp),
            };
            format!("{mantissa}e{sign}{digits:0>2}")
        }
    }
}

pub fn write_csv(trace: &Trace, path: &Path) -> std::io::Result<()> {
    let mut s = String::with_capacity(trace.rows.len() * 22);
    s.push_str("time");
    for n in &trace.names {
        s.push(',');
        s.push_str(n);
    }
    s.push_str("\r\n");
    let w = trace.names.len();
    for (k, t) in trace.t.iter().enumerate() {
        s.push_str(&py_repr(*t));
        for v in &trace.rows[k * w..(k + 1) * w] {
            s.push(',');
            s.push_str(&py_repr(*v));
        }
        s.push_str("\r\n");
    }
    std::fs::write(path, s)
}

/// What `metrics.json` says its e_i are; written into the file only, not into each sweep
/// run's metrics.
pub const E_SOURCE: &str = "plant pose (x, y, phi) against the reference (reference x_r, y_r, phi_r of a reference robot component if the system has one, else controller x_r, y_r, phi_r) at the same communication point, eq. (14)";

/// The signals of `tr` that the metrics read, by name.
struct Signals<'a> {
    t: &'a [f64],
    pose: [Vec<f64>; 3],
    pose_r: [Vec<f64>; 3],
    e_theta: [Vec<f64>; 2],
    u: [Vec<f64>; 2],
    v: [Vec<f64>; 2],
    omega: [Vec<f64>; 2],
    all_finite: bool,
}

/// The reference pose of run `tr`: that of a component `reference` (a reference robot FMU) if
/// the run has one, else the controller's: the pose the reference robot has at the point, in
/// every master order (the controller's echo of its reference inputs shows, in a Jacobi
/// master, the inputs set at the point before).
fn reference_pose(tr: &Trace) -> Result<[Vec<f64>; 3], UsageError> {
    let source = if tr.names.iter().any(|n| n == "reference.x_r") {
        "reference"
    } else {
        "controller"
    };
    let r = |n: &str| tr.column(&format!("{source}.{n}"));
    Ok([r("x_r")?, r("y_r")?, r("phi_r")?])
}

impl<'a> Signals<'a> {
    fn of(tr: &'a Trace) -> Result<Self, UsageError> {
        let col = |n: &str| tr.column(n);
        let c = |n: &str| col(&format!("controller.{n}"));
        Ok(Self {
            t: &tr.t,
            pose: [col("x")?, col("y")?, col("phi")?],
            pose_r: reference_pose(tr)?,
            e_theta: [c("e_v")?, c("e_omega")?],
            u: [c("u1")?, c("u2")?],
            v: [col("v")?, c("v_hat")?],
            omega: [col("omega")?, c("omega_hat")?],
            all_finite: tr.rows.iter().all(|x| x.is_finite()),
        })
    }

    fn columns(&self) -> Columns<'_> {
        let [x, y, phi] = &self.pose;
        let [x_r, y_r, phi_r] = &self.pose_r;
        Columns {
            t: self.t,
            pose: [x, y, phi],
            pose_r: [x_r, y_r, phi_r],
            e_theta: [&self.e_theta[0], &self.e_theta[1]],
            u: [&self.u[0], &self.u[1]],
            v: &self.v[0],
            v_hat: &self.v[1],
            omega: &self.omega[0],
            omega_hat: &self.omega[1],
        }
    }
}

/// What is measured of a run: its metrics ([`Metrics`], under the keys of `metrics.json`), and
/// with a claim of section V the run against it.
pub struct Measured {
    pub metrics: serde_json::Value,
    pub errors: Errors,
}

/// The metrics of run `tr`, and with `against` (a configuration of section V, see
/// `wmr_model::metrics::SECTION_V`) four more keys: the run against that configuration's claim.
pub fn measure(tr: &Trace, against: Option<&str>) -> Result<Measured, UsageError> {
    let signals = Signals::of(tr)?;
    let columns = signals.columns();
    let errors = columns.errors();
    let m = Metrics::from_columns(&columns, &errors, signals.all_finite);
    let mut json = serde_json::json!({
        "stop_time": m.stop_time,
        "samples": m.samples,
        "settle_e_paper_bound": m.settle_e_paper,
        "settle_e_1e-2": m.settle_e_1e2,
        "settle_e_theta_paper_bound": m.settle_e_theta_paper,
        "settle_e_theta_1e-2": m.settle_e_theta_1e2,
        "max_e_theta_after_4.96s": m.max_e_theta_after_4_96,
        "max_e_after_3.124s": m.max_e_after_3_124,
        "max_e_last_5s": m.max_e_last5,
        "max_e_theta_last_5s": m.max_e_theta_last5,
        "u1_range": m.u1_range,
        "u2_range": m.u2_range,
        "max_u_jump_after_1s": m.max_u_jump_after_1s,
        "bias_v_hat_minus_v_last_5s": m.bias_v,
        "bias_omega_hat_minus_omega_last_5s": m.bias_omega,
        "all_finite": m.all_finite,
    });
    if let Some(name) = against {
        let known = || SECTION_V.map(|(n, _)| n).join(", ");
        let claim = claim(name).ok_or_else(|| {
            UsageError(format!(
                "--against {name:?}: section V reports no such configuration (one of {})",
                known()
            ))
        })?;
        let a = Against::of(signals.t, &errors, claim);
        json["max_e_after_paper_time"] = a.max_e_after.into();
        json["max_e_theta_after_paper_time"] = a.max_e_theta_after.into();
        json["settle_e_into_paper_bound_of_this_config"] = a.settle_e.into();
        json["settle_e_theta_into_paper_bound_of_this_config"] = a.settle_e_theta.into();
    }
    Ok(Measured {
        metrics: json,
        errors,
    })
}

/// The score of run `tr` ([`Score`]): what is measured of any controller, from the plant's pose,
/// the reference pose and the controller's `u1`, `u2` alone (the scorecard's numbers).
pub fn score(tr: &Trace) -> Result<serde_json::Value, UsageError> {
    let pose = [tr.column("x")?, tr.column("y")?, tr.column("phi")?];
    let pose_r = reference_pose(tr)?;
    let u = [tr.column("controller.u1")?, tr.column("controller.u2")?];
    let (e, e_max) = position_errors(
        [&pose[0], &pose[1], &pose[2]],
        [&pose_r[0], &pose_r[1], &pose_r[2]],
    );
    let finite = |c: &[Vec<f64>]| c.iter().flatten().all(|x| x.is_finite());
    let all_finite = finite(&pose) && finite(&pose_r) && finite(&u);
    let s = Score::of(&tr.t, (&e, &e_max), [&u[0], &u[1]], all_finite);
    Ok(serde_json::json!({
        "stop_time": s.stop_time,
        "max_e_last_5s": s.max_e_last5,
        "settle_e_paper_bound": s.settle_e_paper,
        "rms_e": s.rms_e,
        "rms_u": s.rms_u,
        "peak_u": s.peak_u,
        "max_u_jump_after_1s": s.max_u_jump_after_1s,
        "all_finite": s.all_finite,
    }))
}

/// The metrics of run `tr` ([`measure`] without a claim).
pub fn metrics(tr: &Trace) -> Result<serde_json::Value, UsageError> {
    measure(tr, None).map(|m| m.metrics)
}

/// The claims of section V as JSON: configuration -> e_bound, e_from, e_theta_bound,
/// e_theta_from.
pub fn claims() -> serde_json::Value {
    SECTION_V
        .iter()
        .map(|(name, c)| {
            let c = serde_json::json!({
                "e_bound": c.e_bound, "e_from": c.e_from,
                "e_theta_bound": c.e_theta_bound, "e_theta_from": c.e_theta_from,
            });
            (name.to_string(), c)
        })
        .collect::<serde_json::Map<_, _>>()
        .into()
}

/// What a run whose controller has not the paper's diagnostics (`e_v`, `e_omega`, `v_hat`,
/// `omega_hat`: a controller of the user's own, in the controller's place) is measured by: the
/// [`score`], from the pose, the reference and the voltages every controller has. Any other
/// missing signal, or a claim of section V to compare with, is [`measure`]'s error.
fn measure_any_controller(trace: &Trace, against: Option<&str>) -> Result<Measured, UsageError> {
    let full = measure(trace, against);
    let diagnostics = ["e_v", "e_omega", "v_hat", "omega_hat"];
    let lacks = |n: &str| !trace.names.iter().any(|s| *s == format!("controller.{n}"));
    if full.is_ok() || against.is_some() || !diagnostics.iter().any(|n| lacks(n)) {
        return full;
    }
    let mut metrics = score(trace)?;
    metrics["measured_by"] = "the scorecard's score: the controller has not the paper's diagnostics (e_v, e_omega, v_hat, omega_hat)".into();
    let pose = [trace.column("x")?, trace.column("y")?, trace.column("phi")?];
    let pose_r = reference_pose(trace)?;
    let (e, e_max) = position_errors(
        [&pose[0], &pose[1], &pose[2]],
        [&pose_r[0], &pose_r[1], &pose_r[2]],
    );
    let e_theta_max = vec![f64::NAN; e_max.len()];
    Ok(Measured {
        metrics,
        errors: Errors {
            e,
            e_max,
            e_theta_max,
        },
    })
}

/// Writes `signals.csv` and `metrics.json` into `out`, all or nothing (a temporary folder beside
/// it is renamed into place). `against` as [`measure`]'s; a controller without the paper's
/// diagnostics is measured by its score ([`measure_any_controller`]), so its run is kept.
pub fn write_run(trace: &Trace, out: &Path, against: Option<&str>) -> Result<Measured, UsageError> {
    let mut measured = measure_any_controller(trace, against)?;
    let m = &mut measured.metrics;
    let io = |e: std::io::Error| UsageError(format!("{}: {e}", out.display()));
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    std::fs::create_dir_all(&parent).map_err(io)?;
    let tmp = parent.join(format!(".partial-wmr-cosim-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).map_err(io)?;
    m["e_source"] = E_SOURCE.into();
    let result = write_csv(trace, &tmp.join("signals.csv")).and_then(|_| {
        std::fs::write(
            tmp.join("metrics.json"),
            serde_json::to_string_pretty(m).unwrap(),
        )
    });
    if let Err(e) = result {
        let _ = std::fs::remove_dir_all(&tmp);
        return Err(io(e));
    }
    if out.is_dir() {
        std::fs::remove_dir_all(out).map_err(io)?;
    }
    std::fs::rename(&tmp, out).map_err(io)?;
    Ok(measured)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_are_written_as_python_repr() {
        let cases = [
            (0.0, "0.0"),
            (-0.0, "-0.0"),
            (1.0, "1.0"),
            (0.1, "0.1"),
            (1e-4, "0.0001"),
            (1e-5, "1e-05"),
            (1.5e-7, "1.5e-07"),
            (1e16, "1e+16"),
            (123456789.0, "123456789.0"),
            (2.5e-300, "2.5e-300"),
            (-3.25e21, "-3.25e+21"),
        ];
        for (x, want) in cases {
            assert_eq!(py_repr(x), want, "{x}");
        }
    }
}
