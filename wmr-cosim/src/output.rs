//! What a run writes: `signals.csv` as the same text the fmpy master writes (Python's float
//! `repr`), and `metrics.json` with the keys of the fmpy harness, all or nothing.

use std::path::{Path, PathBuf};

use wmr_model::closed_loop::{Columns, Metrics};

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

/// What `metrics.json` says its e_i are (the text of the fmpy harness's `metrics.E_SOURCE`);
/// written into the file only, not into each sweep run's metrics.
pub const E_SOURCE: &str = "plant pose (x, y, phi) against the reference (controller x_r, y_r, phi_r) at the same communication point, eq. (14)";

/// The metrics of `wmr_model::closed_loop::Metrics`, under the keys of the fmpy harness's
/// `metrics.json`.
pub fn metrics(tr: &Trace) -> serde_json::Value {
    let col = |n: &str| tr.column(n);
    let c = |n: &str| col(&format!("controller.{n}"));
    let (x, y, phi) = (col("x"), col("y"), col("phi"));
    let (x_r, y_r, phi_r) = (c("x_r"), c("y_r"), c("phi_r"));
    let (ev, ew, u1, u2) = (c("e_v"), c("e_omega"), c("u1"), c("u2"));
    let (v, v_hat, omega, omega_hat) = (col("v"), c("v_hat"), col("omega"), c("omega_hat"));
    let columns = Columns {
        t: &tr.t,
        pose: [&x, &y, &phi],
        pose_r: [&x_r, &y_r, &phi_r],
        e_theta: [&ev, &ew],
        u: [&u1, &u2],
        v: &v,
        v_hat: &v_hat,
        omega: &omega,
        omega_hat: &omega_hat,
    };
    let m = Metrics::from_columns(&columns, tr.rows.iter().all(|x| x.is_finite()));
    serde_json::json!({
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
    })
}

/// Writes `signals.csv` and `metrics.json` into `out`, all or nothing (a temporary folder beside
/// it is renamed into place).
pub fn write_run(trace: &Trace, out: &Path) -> Result<serde_json::Value, UsageError> {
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
    let mut m = metrics(trace);
    m["e_source"] = E_SOURCE.into();
    let result = write_csv(trace, &tmp.join("signals.csv")).and_then(|_| {
        std::fs::write(
            tmp.join("metrics.json"),
            serde_json::to_string_pretty(&m).unwrap(),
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
    Ok(m)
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
