//! The layer on its own, with a toy model (an integrator y' = k u with a direct-feedthrough
//! output y + u): state machine, all-or-nothing setters, lazy feedthrough, validation at
//! fmi2ExitInitializationMode, rollback of a diverged step, snapshots, and the panic barrier.

use std::sync::{Arc, Mutex};

use crate::instance::{FmiState, LogSink, Logger};
use crate::snapshot::Snapshot;
use crate::variables::DefaultExperiment;
use crate::{Instance, Model, ModelError, ModelInfo, Status, StepReport, Values, Variable};

const U: u32 = 0;
const Y: u32 = 1;
const Y_PLUS_U: u32 = 2;
const K: u32 = 3;
const LIMIT: u32 = 4;
const MODE: u32 = 0;

static VARS: [Variable; 6] = [
    Variable::input("u", U, 0.0, None, "input"),
    Variable::output("y", Y, None, "integral of k u", &[]),
    Variable::output(
        "y_plus_u",
        Y_PLUS_U,
        None,
        "y + u (direct feedthrough)",
        &["u"],
    ),
    Variable::parameter("k", K, 1.0, None, "gain; 13 is refused at initialisation")
        .bounded(Some(0.0), None),
    Variable::parameter("limit", LIMIT, 100.0, None, "|y| beyond this is divergence"),
    Variable::switch("mode", MODE, 1, 1, 2, "2 = panic in doStep"),
];

static INFO: ModelInfo = ModelInfo {
    model_name: "Toy",
    model_identifier: "toy",
    description: "an integrator",
    version: "0",
    variables: &VARS,
    default_experiment: DefaultExperiment {
        start: 0.0,
        stop: 1.0,
        step: 0.1,
    },
    documentation: "",
};

#[derive(Debug, Clone)]
struct Toy {
    y: f64,
    k: f64,
    limit: f64,
    panic: bool,
}

impl Model for Toy {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn configure(v: &Values, _: f64) -> Result<Self, ModelError> {
        let k = v.real[K as usize];
        if k == 13.0 {
            return Err(ModelError::new("parameter `k` = 13: unlucky"));
        }
        Ok(Toy {
            y: 0.0,
            k,
            limit: v.real[LIMIT as usize],
            panic: v.integer[MODE as usize] == 2,
        })
    }
    fn calculate(&mut self, v: &mut Values) {
        v.real[Y as usize] = self.y;
        v.real[Y_PLUS_U as usize] = self.y + v.real[U as usize];
    }
    fn do_step(&mut self, v: &Values, _t: f64, h: f64) -> Result<StepReport, ModelError> {
        if self.panic {
            panic!("toy panic");
        }
        self.y += self.k * v.real[U as usize] * h;
        Ok(StepReport::default())
    }
    fn health(&self) -> Result<(), String> {
        if self.y.abs() <= self.limit {
            Ok(())
        } else {
            Err(format!("|y| = {} > limit", self.y.abs()))
        }
    }
    fn save_state(&self, out: &mut Vec<f64>) {
        out.push(self.y);
    }
    fn load_state(&mut self, s: &[f64]) -> Result<(), ModelError> {
        self.y = *s.first().ok_or_else(|| ModelError::new("empty"))?;
        Ok(())
    }
}

type Lines = Arc<Mutex<Vec<(Status, String)>>>;

fn toy() -> (Instance<Toy>, Lines) {
    let lines: Lines = Arc::default();
    let sink = lines.clone();
    let log = Logger::new(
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

fn last(l: &Lines) -> String {
    l.lock()
        .unwrap()
        .last()
        .map(|x| x.1.clone())
        .unwrap_or_default()
}

#[test]
fn table_is_valid() {
    INFO.check().unwrap();
    crate::description::model_description(&INFO).unwrap();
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
    assert_eq!(
        i.values().real[U as usize],
        2.0,
        "nothing of the rejected calls was applied"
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
        last(&l).contains("`k` = -1 is outside its range [0, inf]"),
        "{}",
        last(&l)
    );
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
    let (mut t, mut term) = (0.0, false);
    assert_eq!(
        i.real_status(crate::types::FMI2_LAST_SUCCESSFUL_TIME, &mut t),
        Status::Ok
    );
    assert_eq!(
        i.boolean_status(crate::types::FMI2_TERMINATED, &mut term),
        Status::Ok
    );
    assert_eq!((t, term), (1.0, true));
}

#[test]
fn snapshots_round_trip_and_refuse_foreign_buffers() {
    let (mut i, _) = running();
    assert_eq!(i.set(&[U], &[1.0]), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.25), Status::Ok);
    let snap = i.snapshot().unwrap();
    let bytes = snap.serialize("{guid}");
    assert_eq!(i.do_step(0.25, 0.25), Status::Ok);
    let back = Snapshot::<Toy>::deserialize(&bytes, "{guid}", i.values()).unwrap();
    assert_eq!(i.restore(&back), Status::Ok);
    let mut y = [0.0];
    assert_eq!(i.get(&[Y], &mut y), Status::Ok);
    assert_eq!((y[0], i.time()), (0.25, 0.25));
    assert!(Snapshot::<Toy>::deserialize(&bytes, "{other}", i.values()).is_err());
    assert!(Snapshot::<Toy>::deserialize(&bytes[..bytes.len() - 1], "{guid}", i.values()).is_err());
    let mut flipped = bytes.clone();
    flipped[40] ^= 1;
    assert!(Snapshot::<Toy>::deserialize(&flipped, "{guid}", i.values()).is_err());
}

#[test]
fn panic_in_do_step_becomes_fatal_through_the_c_entry_points() {
    use crate::ffi;
    use std::ffi::c_int;
    let cb = crate::testing::silent_callbacks();
    let (_, guid) = crate::description::model_description_xml(&INFO).unwrap();
    let guid = std::ffi::CString::new(guid).unwrap();
    unsafe {
        let c =
            ffi::instantiate::<Toy>(c"t".as_ptr(), 1, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
        assert!(!c.is_null());
        assert_eq!(ffi::set::<Toy, i32>(c, &MODE, 1, &2), 0);
        assert_eq!(ffi::setup_experiment::<Toy>(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(ffi::enter_initialization_mode::<Toy>(c), 0);
        assert_eq!(ffi::exit_initialization_mode::<Toy>(c), 0);
        assert_eq!(ffi::do_step::<Toy>(c, 0.0, 0.1, 1), Status::Fatal as c_int);
        assert_eq!(
            ffi::reset::<Toy>(c),
            Status::Error as c_int,
            "fatal: only free is allowed"
        );
        ffi::free_instance::<Toy>(c);
        // The wrong GUID is refused.
        assert!(
            ffi::instantiate::<Toy>(
                c"t".as_ptr(),
                1,
                c"{x}".as_ptr(),
                std::ptr::null(),
                &cb,
                0,
                0
            )
            .is_null()
        );
    }
}
