//! A Gauss-Seidel co-simulation master for the two FMUs on the `fmi` crate, with the call order
//! of the fmpy master (`scripts/wmrharness/master.py`), so both give bit-identical signals.
//!
//! Per communication point t_k = k h: read the plant's outputs, set its pose on the controller,
//! read every controller output (the voltages are direct feedthrough of that pose), set the
//! voltages on the plant, then doStep the controller and the plant from t_k by h.

use std::io::Read;
use std::path::{Path, PathBuf};

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use model_description::{ModelDescription, VariableKind};
use wmr_model::closed_loop::{Columns, Metrics};

/// A one-line error for the user (exit code 2).
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// The section V configurations as parameter overrides (as in the fmpy master).
pub fn configuration(name: &str) -> Result<Vec<String>, UsageError> {
    match name {
        "proposed" => Ok(vec![]),
        "ism" => Ok(vec!["controller.sliding_surface=2".into()]),
        "hgo" => Ok(vec!["controller.observer=2".into()]),
        _ => Err(UsageError(format!(
            "unknown configuration {name:?} (one of proposed, ism, hgo)"
        ))),
    }
}

/// A parameter value to set before initialisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
}

/// One FMU: its description (read with this project's reader) and its import.
pub struct Fmu {
    pub md: ModelDescription,
    pub import: Fmi2Import,
}

impl Fmu {
    pub fn open(path: &Path) -> Result<Self, UsageError> {
        let fail = |e: &dyn std::fmt::Display| UsageError(format!("{}: {e}", path.display()));
        let file = std::fs::File::open(path)
            .map_err(|e| fail(&format!("{e} (run scripts/build-fmus first)")))?;
        let mut zip = zip::ZipArchive::new(file).map_err(|e| fail(&e))?;
        let mut xml = String::new();
        zip.by_name("modelDescription.xml")
            .map_err(|e| fail(&e))?
            .read_to_string(&mut xml)
            .map_err(|e| fail(&e))?;
        let md = ModelDescription::from_xml(&xml).map_err(|e| fail(&e))?;
        let import = fmi::import::from_path(path).map_err(|e| fail(&e))?;
        Ok(Self { md, import })
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.md
            .variable(name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.md.model_name))
            .1
            .value_reference
    }

    pub fn outputs(&self) -> Vec<String> {
        self.md
            .model_variables
            .variables
            .iter()
            .filter(|v| v.causality == "output")
            .map(|v| v.name.clone())
            .collect()
    }
}

/// Parses `plant.NAME=VALUE` / `controller.NAME=VALUE` against the two descriptions, keeping the
/// first position of a name that is set twice (the last value wins), as the fmpy master does.
pub fn parse_sets(
    items: &[String],
    plant: &ModelDescription,
    controller: &ModelDescription,
) -> Result<Vec<(bool, String, Value)>, UsageError> {
    let mut out: Vec<(bool, String, Value)> = Vec::new();
    for item in items {
        let bad = |m: String| UsageError(format!("--set {item:?}: {m}"));
        let (key, text) = item
            .split_once('=')
            .ok_or_else(|| bad("expected plant.NAME=VALUE or controller.NAME=VALUE".into()))?;
        let (fmu, name) = key
            .split_once('.')
            .ok_or_else(|| bad("expected plant.NAME=VALUE or controller.NAME=VALUE".into()))?;
        let (is_plant, md) = match fmu {
            "plant" => (true, plant),
            "controller" => (false, controller),
            _ => {
                return Err(bad(
                    "expected plant.NAME=VALUE or controller.NAME=VALUE".into()
                ));
            }
        };
        let var = md
            .variable(name)
            .map(|(_, v)| v)
            .filter(|v| v.causality == "parameter")
            .ok_or_else(|| bad(format!("{fmu} has no parameter named {name:?}")))?;
        let value = match var.kind {
            VariableKind::Integer(_) => Value::Integer(
                text.trim()
                    .parse()
                    .map_err(|_| bad(format!("{text:?} is not an integer")))?,
            ),
            _ => {
                let v: f64 = text
                    .trim()
                    .parse()
                    .map_err(|_| bad(format!("{text:?} is not a number")))?;
                if !v.is_finite() {
                    return Err(bad(format!("{text:?} is not a finite number")));
                }
                Value::Real(v)
            }
        };
        match out.iter_mut().find(|(p, n, _)| *p == is_plant && n == name) {
            Some(slot) => slot.2 = value,
            None => out.push((is_plant, name.to_string(), value)),
        }
    }
    Ok(out)
}

/// Every signal of both FMUs at every communication point: columns "x", "y", "phi", "v",
/// "omega", then "controller.<output>" in model-variable order.
pub struct Trace {
    pub t: Vec<f64>,
    pub names: Vec<String>,
    /// Row-major: one row of `names.len()` values per time.
    pub rows: Vec<f64>,
}

impl Trace {
    pub fn column(&self, name: &str) -> Vec<f64> {
        let j = self
            .names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no signal {name}"));
        self.rows
            .iter()
            .skip(j)
            .step_by(self.names.len())
            .copied()
            .collect()
    }
}

pub const PLANT_OUTPUTS: [&str; 5] = ["x", "y", "phi", "v", "omega"];

fn fmi_err(what: &str) -> impl Fn(fmi::fmi2::Fmi2Error) -> UsageError + '_ {
    move |e| UsageError(format!("{what}: {e}"))
}

fn set(inst: &mut InstanceCS, vr: u32, value: Value) -> Result<(), UsageError> {
    match value {
        Value::Real(v) => inst
            .set_real(&[vr], &[v])
            .map(|_| ())
            .map_err(fmi_err("fmi2SetReal")),
        Value::Integer(v) => inst
            .set_integer(&[vr], &[v])
            .map(|_| ())
            .map_err(fmi_err("fmi2SetInteger")),
    }
}

/// Runs the loop from 0 to `stop` with communication step `step`.
pub fn run(
    plant: &Fmu,
    ctrl: &Fmu,
    stop: f64,
    step: f64,
    sets: &[String],
) -> Result<Trace, UsageError> {
    if !(step.is_finite() && step > 0.0) {
        return Err(UsageError(format!(
            "--step {step}: the communication step must be a positive number"
        )));
    }
    if !(stop.is_finite() && stop > 0.0) {
        return Err(UsageError(format!(
            "--stop {stop}: the stop time must be a positive number"
        )));
    }
    let overrides = parse_sets(sets, &plant.md, &ctrl.md)?;
    let n = (stop / step).round_ties_even() as usize;
    let times: Vec<f64> = (0..=n).map(|k| k as f64 * step).collect();
    let mut p = plant
        .import
        .instantiate_cs("plant", false, true)
        .map_err(|e| UsageError(format!("plant: {e}")))?;
    let mut c = ctrl
        .import
        .instantiate_cs("controller", false, true)
        .map_err(|e| UsageError(format!("controller: {e}")))?;
    let ctrl_out = ctrl.outputs();
    let vr_plant_out: Vec<u32> = PLANT_OUTPUTS.iter().map(|n| plant.vr(n)).collect();
    let vr_pose_p: Vec<u32> = vr_plant_out[..3].to_vec();
    let vr_u_p = [plant.vr("u1"), plant.vr("u2")];
    let vr_pose_c = [ctrl.vr("x"), ctrl.vr("y"), ctrl.vr("phi")];
    let vr_u_c = [ctrl.vr("u1"), ctrl.vr("u2")];
    let vr_ctrl_out: Vec<u32> = ctrl_out.iter().map(|n| ctrl.vr(n)).collect();
    let (i_u1, i_u2) = (
        ctrl_out.iter().position(|n| n == "u1").unwrap(),
        ctrl_out.iter().position(|n| n == "u2").unwrap(),
    );

    let stop_time = *times.last().unwrap();
    for f in [&mut p, &mut c] {
        f.setup_experiment(None, 0.0, Some(stop_time))
            .map_err(fmi_err("fmi2SetupExperiment"))?;
    }
    for (is_plant, name, value) in &overrides {
        let (inst, fmu) = if *is_plant {
            (&mut p, plant)
        } else {
            (&mut c, ctrl)
        };
        set(inst, fmu.vr(name), *value)?;
    }
    for f in [&mut p, &mut c] {
        f.enter_initialization_mode()
            .map_err(fmi_err("fmi2EnterInitializationMode"))?;
    }
    let mut pose = [0.0; 3];
    let mut u = [0.0; 2];
    p.get_real(&vr_pose_p, &mut pose)
        .map_err(fmi_err("plant fmi2GetReal"))?;
    c.set_real(&vr_pose_c, &pose)
        .map_err(fmi_err("controller fmi2SetReal"))?;
    c.get_real(&vr_u_c, &mut u)
        .map_err(fmi_err("controller fmi2GetReal"))?;
    p.set_real(&vr_u_p, &u)
        .map_err(fmi_err("plant fmi2SetReal"))?;
    for f in [&mut p, &mut c] {
        f.exit_initialization_mode()
            .map_err(fmi_err("fmi2ExitInitializationMode"))?;
    }

    let width = PLANT_OUTPUTS.len() + ctrl_out.len();
    let mut rows = vec![0.0; times.len() * width];
    for (k, &t) in times.iter().enumerate() {
        let row = &mut rows[k * width..(k + 1) * width];
        let (prow, crow) = row.split_at_mut(PLANT_OUTPUTS.len());
        p.get_real(&vr_plant_out, prow)
            .map_err(fmi_err("plant fmi2GetReal"))?;
        c.set_real(&vr_pose_c, &prow[..3])
            .map_err(fmi_err("controller fmi2SetReal"))?;
        c.get_real(&vr_ctrl_out, crow)
            .map_err(fmi_err("controller fmi2GetReal"))?;
        if k + 1 == times.len() {
            break;
        }
        p.set_real(&vr_u_p, &[crow[i_u1], crow[i_u2]])
            .map_err(fmi_err("plant fmi2SetReal"))?;
        c.do_step(t, step, true)
            .map_err(fmi_err("controller fmi2DoStep"))?;
        p.do_step(t, step, true)
            .map_err(fmi_err("plant fmi2DoStep"))?;
    }
    let _ = p.terminate();
    let _ = c.terminate();
    let mut names: Vec<String> = PLANT_OUTPUTS.iter().map(|s| s.to_string()).collect();
    names.extend(ctrl_out.iter().map(|n| format!("controller.{n}")));
    Ok(Trace {
        t: times,
        names,
        rows,
    })
}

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

/// The metrics of `wmr_model::closed_loop::Metrics`, under the keys of the fmpy harness's
/// `metrics.json`.
pub fn metrics(tr: &Trace) -> serde_json::Value {
    let col = |n: &str| tr.column(n);
    let c = |n: &str| col(&format!("controller.{n}"));
    let (e1, e2, e3) = (c("e1"), c("e2"), c("e3"));
    let (ev, ew, u1, u2) = (c("e_v"), c("e_omega"), c("u1"), c("u2"));
    let (v, v_hat, omega, omega_hat) = (col("v"), c("v_hat"), col("omega"), c("omega_hat"));
    let columns = Columns {
        t: &tr.t,
        e: [&e1, &e2, &e3],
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
    let m = metrics(trace);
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
