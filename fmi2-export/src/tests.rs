//! The layer on its own, with a toy model (an integrator y' = k u with a direct-feedthrough
//! output y + u, a Boolean and a String): state machine, all-or-nothing setters, lazy
//! feedthrough, validation at fmi2ExitInitializationMode, rollback of a rejected and of a
//! diverged step, snapshots, and the panic barrier.

use std::sync::{Arc, Mutex};

use fmu_decl::{Declared, Unit};

use crate::access::Fmi2Bool;
use fmu_core::logger::{LogSink, Logger};
use fmu_core::snapshot::Snapshot;
use fmu_core::{
    Capabilities, DefaultExperiment, FmiState, Function, Instance, Interface, Model, ModelError,
    ModelInfo, StateVisitor, Status, StepError, StepReport, Version,
};

#[derive(Debug, Clone, PartialEq, Declared)]
struct ToyVars {
    /// input
    #[var(input)]
    u: f64,
    /// integral of k u
    #[var(output)]
    y: f64,
    /// y + u (direct feedthrough)
    #[var(output, depends = ["u"])]
    y_plus_u: f64,
    /// gain; 13 is refused at initialisation
    #[var(start = 1.0, min = 0.0, unit = "1/s")]
    k: f64,
    /// |y| beyond this is divergence
    #[var(start = 100.0)]
    limit: f64,
    /// 2 = panic in doStep
    #[var(start = 1, min = 1, max = 2)]
    mode: i32,
    /// y is frozen while this is false
    #[var(input, start = true)]
    enabled: bool,
    /// a label copied to `echo`
    #[var(start = "toy")]
    label: String,
    /// the label at initialisation
    #[var(output)]
    echo: String,
}

const U: u32 = 0;
const Y: u32 = 1;
const Y_PLUS_U: u32 = 2;
const K: u32 = 3;
const MODE: u32 = 5;
const ENABLED: u32 = 6;
const LABEL: u32 = 7;
const ECHO: u32 = 8;

static INFO: ModelInfo = ModelInfo {
    model_name: "Toy",
    model_identifier: "toy",
    description: "an integrator",
    default_experiment: DefaultExperiment {
        start: 0.0,
        stop: 1.0,
        step: 0.1,
    },
    capabilities: Capabilities::ALL,
    units: &[Unit::new("1/s", [0, 0, -1, 0, 0])],
    documentation: "",
    resources: &[],
};

#[derive(Debug, Clone)]
struct Toy {
    y: f64,
    k: f64,
    limit: f64,
    panic: bool,
    label: String,
}

impl Model for Toy {
    type Vars = ToyVars;
    const STATE_VERSION: u32 = 1;
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn configure(v: &ToyVars, _: f64) -> Result<Self, ModelError> {
        if v.k == 13.0 {
            return Err(ModelError::new("parameter `k` = 13: unlucky"));
        }
        Ok(Toy {
            y: 0.0,
            k: v.k,
            limit: v.limit,
            panic: v.mode == 2,
            label: v.label.clone(),
        })
    }
    fn calculate(&mut self, v: &mut ToyVars) {
        v.y = self.y;
        v.y_plus_u = self.y + v.u;
        if v.echo != self.label {
            v.echo.clone_from(&self.label);
        }
    }
    fn do_step(&mut self, v: &ToyVars, _t: f64, h: f64) -> Result<StepReport, StepError> {
        if self.panic {
            panic!("toy panic");
        }
        if h > 2.0 {
            return Err(StepError::Rejected(format!("h = {h} > 2")));
        }
        if v.enabled {
            self.y += self.k * v.u * h;
        }
        Ok(StepReport::default())
    }
    fn health(&self) -> Result<(), String> {
        if self.y.abs() <= self.limit {
            Ok(())
        } else {
            Err(format!("|y| = {} > limit", self.y.abs()))
        }
    }
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        v.real("y", &mut self.y);
    }
}

type Lines = Arc<Mutex<Vec<(Status, String)>>>;

fn toy() -> (Instance<Toy>, Lines) {
    let lines: Lines = Arc::default();
    let sink = lines.clone();
    let log = Logger::new(
        Version::Fmi2,
        LogSink::Rust(Box::new(move |s, _c, m| {
            sink.lock().unwrap().push((s, m.to_string()))
        })),
        "toy",
        false,
    );
    (Instance::new(log, "{guid}".into()), lines)
}

fn running() -> (Instance<Toy>, Lines) {
    let (mut i, l) = toy();
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    (i, l)
}

/// fmi2GetRealStatus(fmi2LastSuccessfulTime) and fmi2GetBooleanStatus(fmi2Terminated).
fn last_successful_time_and_terminated(i: &mut Instance<Toy>) -> (f64, bool) {
    let (mut t, mut term) = (f64::NAN, false);
    assert_eq!(
        crate::ffi::real_status(i, crate::types::FMI2_LAST_SUCCESSFUL_TIME, &mut t),
        Status::Ok
    );
    assert_eq!(
        crate::ffi::boolean_status(i, crate::types::FMI2_TERMINATED, &mut term),
        Status::Ok
    );
    (t, term)
}

fn last(l: &Lines) -> String {
    l.lock()
        .unwrap()
        .last()
        .map(|x| x.1.clone())
        .unwrap_or_default()
}

#[test]
fn table_is_valid_and_value_references_follow_the_declaration() {
    fmu_core::declaration::check::<Toy>().unwrap();
    let md = crate::description::model_description::<Toy>().unwrap();
    for (name, vr) in [
        ("u", U),
        ("k", K),
        ("mode", MODE),
        ("enabled", ENABLED),
        ("echo", ECHO),
    ] {
        assert_eq!(md.variable(name).unwrap().1.value_reference, vr);
    }
}

#[test]
fn state_machine_refuses_and_names_the_state() {
    let (mut i, l) = toy();
    let mut out = [0.0];
    assert_eq!(i.get(&[Y], &mut out), Status::Error);
    assert!(
        last(&l)
            .starts_with("fmi2GetReal: illegal call sequence: not allowed in state Instantiated"),
        "{}",
        last(&l)
    );
    assert_eq!(i.do_step(0.0, 0.1), Status::Error);
    assert_eq!(i.exit_initialization_mode(), Status::Error);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.state(), FmiState::StepComplete);
    assert_eq!(i.do_step(0.0, 0.1), Status::Ok);
    assert_eq!(i.do_step(0.05, 0.1), Status::Error, "not the FMU's time");
    assert_eq!(i.do_step(0.1, 0.0), Status::Error, "non-positive step");
    assert_eq!(i.terminate(), Status::Ok);
    assert_eq!(i.do_step(0.2, 0.1), Status::Error);
    assert_eq!(i.reset(), Status::Ok);
    assert_eq!(i.state(), FmiState::Instantiated);
}

#[test]
fn setters_are_all_or_nothing_and_checked() {
    let (mut i, l) = running();
    assert_eq!(i.set(&[U], &[2.0]), Status::Ok);
    assert_eq!(i.set(&[U, 99], &[5.0, 1.0]), Status::Error);
    assert!(last(&l).contains("unknown Real value reference 99"));
    assert_eq!(i.set(&[U], &[f64::NAN]), Status::Error);
    assert_eq!(i.set(&[Y], &[1.0]), Status::Error);
    assert!(last(&l).contains("`y` is an output"));
    assert_eq!(i.set(&[K], &[2.0]), Status::Error);
    assert!(last(&l).contains("`k` is a fixed parameter"));
    assert_eq!(i.vars().u, 2.0, "nothing of the rejected calls was applied");
    assert_eq!(i.set(&[MODE], &[1.0]), Status::Error);
    assert!(
        last(&l).contains("unknown Real value reference 5 (it is the Integer variable `mode`)"),
        "{}",
        last(&l)
    );
    // Declared bounds, before initialisation.
    let (mut fresh, l) = toy();
    assert_eq!(fresh.set(&[MODE], &[3]), Status::Error);
    assert!(
        last(&l).contains("`mode` = 3 is outside its range [1, 2]"),
        "{}",
        last(&l)
    );
    assert_eq!(fresh.set(&[K], &[-1.0]), Status::Error);
    assert!(
        last(&l).contains("`k` = -1 is outside its range [0, inf)"),
        "{}",
        last(&l)
    );
}

#[test]
fn booleans_and_strings_are_variables_like_the_others() {
    let (mut i, l) = toy();
    assert_eq!(i.set(&[ENABLED], &[Fmi2Bool(2)]), Status::Error);
    assert!(
        last(&l).contains("`enabled` = 2 is neither fmi2True"),
        "{}",
        last(&l)
    );
    assert_eq!(i.set_strings(&[LABEL], &[Some("bench")]), Status::Ok);
    assert_eq!(i.set_strings(&[LABEL], &[None]), Status::Error);
    assert_eq!(i.set_strings(&[ECHO], &[Some("x")]), Status::Error);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    let mut out = [std::ptr::null(); 2];
    assert_eq!(i.get_strings(&[LABEL, ECHO], &mut out), Status::Ok);
    let text = |p| {
        unsafe { std::ffi::CStr::from_ptr(p) }
            .to_str()
            .unwrap()
            .to_string()
    };
    assert_eq!(
        (text(out[0]), text(out[1])),
        ("bench".into(), "bench".into())
    );
    assert_eq!(
        i.set_strings(&[LABEL], &[Some("late")]),
        Status::Error,
        "a fixed String parameter after initialisation"
    );
    // The Boolean input freezes the integrator.
    assert_eq!(i.set(&[U,], &[1.0]), Status::Ok);
    assert_eq!(i.set(&[ENABLED], &[Fmi2Bool(0)]), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.5), Status::Ok);
    let mut b = [Fmi2Bool(1)];
    assert_eq!(i.get(&[ENABLED], &mut b), Status::Ok);
    assert_eq!(b, [Fmi2Bool(0)]);
    let mut y = [1.0];
    assert_eq!(i.get(&[Y], &mut y), Status::Ok);
    assert_eq!(y, [0.0]);
    // Snapshots keep both.
    let bytes = i.snapshot().unwrap().serialize("{guid}");
    let back =
        Snapshot::<Toy>::deserialize(&bytes, "{guid}", ToyVars::table(), &Default::default())
            .unwrap();
    assert_eq!(back.vars, *i.vars());
    assert_eq!(back.vars.label, "bench");
    assert!(!back.vars.enabled);
}

#[test]
fn the_guard_follows_the_one_table() {
    let (mut i, l) = toy();
    for f in Function::ALL {
        let ours = f.interface().is_none_or(|x| x == Interface::CoSimulation);
        let allowed = ours && f.allowed().contains(&FmiState::Instantiated);
        assert_eq!(i.require(*f).is_ok(), allowed, "{f:?}");
    }
    assert_eq!(
        i.require(Function::GetNominalsOfContinuousStates),
        Err(Status::Error)
    );
    assert!(last(&l).contains(
        "a Model Exchange function, and this instance was instantiated for Co-Simulation"
    ));
    assert_eq!(i.require(Function::DoStep), Err(Status::Error));
    assert!(last(&l).contains(
        "illegal call sequence: not allowed in state Instantiated (allowed in: StepComplete)"
    ));
    assert_eq!(Function::by_name("fmi2DoStep"), Some(Function::DoStep));
    assert_eq!(Function::DoStep.allowed(), [FmiState::StepComplete]);
}

#[test]
fn a_step_the_model_cannot_take_is_discarded_and_the_instance_goes_on() {
    let (mut i, l) = running();
    assert_eq!(i.set(&[U], &[1.0]), Status::Ok);
    assert_eq!(i.do_step(0.0, 3.0), Status::Discard);
    assert!(last(&l).contains("not taken: h = 3 > 2"), "{}", last(&l));
    assert_eq!(last_successful_time_and_terminated(&mut i), (0.0, false));
    assert_eq!(i.do_step(0.0, 1.0), Status::Ok, "a shorter retry works");
    assert_eq!(i.time(), 1.0);
}

#[test]
fn direct_feedthrough_is_lazy_and_current() {
    let (mut i, _) = running();
    let mut out = [0.0; 2];
    assert_eq!(i.set(&[U], &[2.0]), Status::Ok);
    assert_eq!(i.get(&[Y, Y_PLUS_U], &mut out), Status::Ok);
    assert_eq!(out, [0.0, 2.0]);
    assert_eq!(i.do_step(0.0, 0.5), Status::Ok);
    assert_eq!(i.set(&[U], &[-1.0]), Status::Ok);
    assert_eq!(i.get(&[Y, Y_PLUS_U], &mut out), Status::Ok);
    assert_eq!(
        out,
        [1.0, 0.0],
        "y = k u h = 1, and y + u uses the u set after the step"
    );
}

#[test]
fn invalid_parameter_is_refused_at_exit_and_can_be_fixed() {
    let (mut i, l) = toy();
    assert_eq!(i.set(&[K], &[13.0]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Error);
    assert!(last(&l).contains("parameter `k` = 13"));
    assert_eq!(i.state(), FmiState::InitializationMode);
    assert_eq!(i.set(&[K], &[3.0]), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
}

#[test]
fn diverged_step_is_rolled_back_with_discard() {
    let (mut i, l) = running();
    assert_eq!(i.set(&[U], &[1.0]), Status::Ok);
    assert_eq!(i.do_step(0.0, 1.0), Status::Ok);
    assert_eq!(i.set(&[U], &[1e6]), Status::Ok);
    assert_eq!(i.do_step(1.0, 1.0), Status::Discard);
    assert!(last(&l).contains("rolled back to t = 1"), "{}", last(&l));
    let mut y = [0.0];
    assert_eq!(i.get(&[Y], &mut y), Status::Ok);
    assert_eq!(y, [1.0]);
    assert_eq!(last_successful_time_and_terminated(&mut i), (1.0, true));
}

#[test]
fn snapshots_round_trip_and_refuse_foreign_buffers() {
    let (mut i, _) = running();
    assert_eq!(i.set(&[U], &[1.0]), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.25), Status::Ok);
    let snap = i.snapshot().unwrap();
    let bytes = snap.serialize("{guid}");
    assert_eq!(i.do_step(0.25, 0.25), Status::Ok);
    let back =
        Snapshot::<Toy>::deserialize(&bytes, "{guid}", ToyVars::table(), &Default::default())
            .unwrap();
    assert_eq!(i.restore(&back), Status::Ok);
    let mut y = [0.0];
    assert_eq!(i.get(&[Y], &mut y), Status::Ok);
    assert_eq!((y[0], i.time()), (0.25, 0.25));
    assert!(
        Snapshot::<Toy>::deserialize(&bytes, "{other}", ToyVars::table(), &Default::default())
            .is_err()
    );
    assert!(
        Snapshot::<Toy>::deserialize(
            &bytes[..bytes.len() - 1],
            "{guid}",
            ToyVars::table(),
            &Default::default()
        )
        .is_err()
    );
    let mut flipped = bytes.clone();
    flipped[40] ^= 1;
    assert!(
        Snapshot::<Toy>::deserialize(&flipped, "{guid}", ToyVars::table(), &Default::default())
            .is_err()
    );
}

/// Through the C entry points: the panic barrier, resource locations, the instantiation token.
mod c_boundary;
