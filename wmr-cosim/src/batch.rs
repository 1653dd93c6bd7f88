//! `wmr-cosim --batch`: many runs of one system over one set of instances, for sweeps.
//!
//! The FMUs are loaded and instantiated once; every run after the first starts with
//! fmi2Reset. Requests come one JSON object a line on standard input, answers one JSON object
//! a line on standard output, in order:
//!
//! ```text
//! {"id": 7, "parameter_set": "proposed", "set": ["plant.m=30.5"], "stop": 20, "step": 0.001}
//! {"id": 7, "status": "ok", "message": null, "t_end": 20.0, "metrics": {...}}
//! ```
//!
//! `id` is echoed as given; `set`, `stop` (20), `step` (1e-3), `scheme` ("gauss-seidel") and
//! `measure` ("metrics": those of `metrics.json`; "score": those of any controller,
//! `output::score`) may be left out. A run that cannot be done is an answer, never the end of the batch:
//!
//! | status | meaning |
//! |---|---|
//! | `ok` | ran to the stop time; `metrics` are those of `metrics.json` |
//! | `refused` | a value or option was refused before the run started (`t_end` null) |
//! | `discarded` | an FMU returned fmi2Discard at `t_end` (it could not take the step) |
//! | `error` | an FMU returned fmi2Error or worse at `t_end` |
//! | `invalid` | the request line was not a request |

use std::io::{BufRead, Write};

use serde_json::{Value as Json, json};
use wmr_system::{Scheme, System};

use crate::{Fmu, Read, Session, UsageError, metrics, prepare, score};

/// One request, parsed.
struct Request {
    parameter_set: String,
    sets: Vec<String>,
    stop: f64,
    step: f64,
    scheme: Scheme,
    /// The scorecard's numbers ([`score`]) instead of the metrics.
    score: bool,
}

fn parse(v: &Json) -> Result<Request, String> {
    let obj = v.as_object().ok_or("a request is a JSON object")?;
    for key in obj.keys() {
        let known = [
            "id",
            "parameter_set",
            "set",
            "stop",
            "step",
            "scheme",
            "measure",
        ];
        if !known.contains(&key.as_str()) {
            return Err(format!("unknown field {key:?}"));
        }
    }
    let number = |key: &str, default: f64| match obj.get(key) {
        None => Ok(default),
        Some(x) => x.as_f64().ok_or(format!("{key:?} must be a number")),
    };
    let text = |key: &str, default: &str| match obj.get(key) {
        None => Ok(default.to_string()),
        Some(x) => x
            .as_str()
            .map(str::to_string)
            .ok_or(format!("{key:?} must be a string")),
    };
    let sets = match obj.get("set") {
        None => vec![],
        Some(Json::Array(items)) => items
            .iter()
            .map(|x| x.as_str().map(str::to_string))
            .collect::<Option<_>>()
            .ok_or("\"set\" must be a list of \"COMPONENT.NAME=VALUE\" strings")?,
        Some(_) => return Err("\"set\" must be a list of \"COMPONENT.NAME=VALUE\" strings".into()),
    };
    Ok(Request {
        parameter_set: text("parameter_set", "proposed")?,
        sets,
        stop: number("stop", 20.0)?,
        step: number("step", 1e-3)?,
        scheme: text("scheme", "gauss-seidel")?.parse()?,
        score: match text("measure", "metrics")?.as_str() {
            "metrics" => false,
            "score" => true,
            other => {
                return Err(format!(
                    "\"measure\" is \"metrics\" or \"score\", not {other:?}"
                ));
            }
        },
    })
}

/// The runs of one batch process: the instances, made at the first run and reset after.
pub struct Batch<'a> {
    system: &'a System,
    fmus: &'a [Fmu],
    session: Option<Session>,
}

impl<'a> Batch<'a> {
    pub fn new(system: &'a System, fmus: &'a [Fmu]) -> Self {
        Self {
            system,
            fmus,
            session: None,
        }
    }

    /// The instances, ready for a new run: reset (or instantiated anew when a reset fails).
    fn fresh(&mut self) -> Result<&mut Session, UsageError> {
        if let Some(s) = self.session.as_mut()
            && s.reset().is_err()
        {
            self.session = None;
        }
        if self.session.is_none() {
            self.session = Some(Session::new(self.system, self.fmus, Read::All)?);
        }
        Ok(self.session.as_mut().expect("made above"))
    }

    /// One run: the answer's status, message, time reached and metrics.
    pub fn run(&mut self, line: &str) -> Json {
        let request = serde_json::from_str::<Json>(line);
        let id = request
            .as_ref()
            .ok()
            .and_then(|v| v.get("id").cloned())
            .unwrap_or(Json::Null);
        let answer = |status: &str, message: Option<String>, t_end: Option<f64>, metrics: Json| {
            let mut a = json!({"id": id, "status": status});
            a["message"] = json!(message);
            a["t_end"] = json!(t_end);
            a["metrics"] = metrics;
            a
        };
        let r = match request.map_err(|e| e.to_string()).and_then(|v| parse(&v)) {
            Ok(r) => r,
            Err(e) => {
                return answer(
                    "invalid",
                    Some(format!("bad request: {e}")),
                    None,
                    Json::Null,
                );
            }
        };
        let system = self.system;
        let fmus = self.fmus;
        let prepared = (|| {
            let (bindings, times) = prepare(system, r.stop, r.step, &r.parameter_set, &r.sets)?;
            let s = self.fresh()?;
            s.initialize(system, fmus, &bindings, times.last().copied())?;
            Ok::<_, UsageError>(times)
        })();
        let times = match prepared {
            Ok(t) => t,
            Err(e) => return answer("refused", Some(e.0), None, Json::Null),
        };
        let s = self.session.as_mut().expect("initialised above");
        match s.record(system, &times, r.step, r.scheme, None) {
            Ok(trace) => {
                s.terminate();
                let measured = if r.score {
                    score(&trace)
                } else {
                    metrics(&trace)
                };
                match measured {
                    Ok(m) => answer("ok", None, Some(s.time), m),
                    Err(e) => answer("error", Some(e.0), Some(s.time), Json::Null),
                }
            }
            Err(e) => {
                let status = if s.discarded() { "discarded" } else { "error" };
                answer(status, Some(e.0), Some(s.time), Json::Null)
            }
        }
    }
}

/// Answers every request line of `input` on `output` (flushed after each), until the input
/// ends. Blank lines are skipped.
pub fn serve(
    system: &System,
    fmus: &[Fmu],
    input: impl BufRead,
    mut output: impl Write,
) -> std::io::Result<()> {
    let mut batch = Batch::new(system, fmus);
    for line in input.lines() {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let answer = batch.run(&line);
        writeln!(output, "{answer}")?;
        output.flush()?;
    }
    Ok(())
}
