//! FMI 3.0 Co-Simulation archives in the project's Rust master (wmr-cosim's own FMI 3.0 loader,
//! `wmr-cosim/src/fmi3/`): the closed loop of section V and the bench loop on any path from
//! the FMI 3.0 builds, alone and mixed with the FMI 2.0 ones, give the FMI 2.0 loop's signals
//! to the last bit; a refusal of an FMI 3.0 FMU is an error naming the FMI 3.0 function and
//! carrying the FMU's own reason.
use std::path::PathBuf;
use std::sync::Mutex;

use wmr_cosim::{Fmu, Read, Session, Trace, UsageError, communication_points};
use wmr_fmu_tests::fmu_path;
use wmr_system::{Scheme, System};

/// Held by each test: the unpacking test counts this process's folders, which another test
/// running beside it would add to.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// The FMU `id` of FMI version `v`.
fn path(id: &str, v: u8) -> PathBuf {
    let p = fmu_path(id);
    if v == 3 {
        p.parent().unwrap().join("fmi3").join(format!("{id}.fmu"))
    } else {
        p
    }
}

/// `system` run for `stop` s in parameter set `set` with the items `items`, the FMI version of
/// each component chosen by `version`.
fn run(
    system: &System,
    (set, items): (&str, &[&str]),
    stop: f64,
    version: impl Fn(&str) -> u8,
) -> Result<Trace, UsageError> {
    let fmus: Vec<Fmu> = system
        .components
        .iter()
        .map(|c| Fmu::open(&path(&c.fmu, version(&c.name))))
        .collect::<Result<_, _>>()?;
    let items: Vec<String> = items.iter().map(|i| i.to_string()).collect();
    let bindings = system.bindings(set, &items).map_err(UsageError)?;
    let times = communication_points(system, stop, 1e-3);
    let mut s = Session::start(system, &fmus, &bindings, times.last().copied(), Read::All)?;
    s.record(system, &times, 1e-3, Scheme::GaussSeidel, None)
}

fn bits(t: &Trace) -> Vec<u64> {
    t.rows.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn the_fmi3_builds_give_the_fmi2_loops_signals_bit_for_bit() {
    let _one = ONE_AT_A_TIME.lock().unwrap();
    // The bench loop on a snake, with sensor noise and lost samples: every FMU of the project.
    let bench: &[&str] = &[
        "reference.profile=2",
        "reference.omega_a=0.5",
        "sensor.sigma_xy=0.001",
        "sensor.dropout=0.2",
    ];
    for (system, set) in [
        (System::closed_loop(), ("proposed", &[][..])),
        (System::trajectory_hil_loop(), ("bench_ideal", bench)),
    ] {
        let two = run(system, set, 3.0, |_| 2).unwrap();
        let three = run(system, set, 3.0, |_| 3).unwrap();
        assert_eq!(three.names, two.names);
        assert_eq!(bits(&three), bits(&two), "{}", system.name);
        // Mixed: the controller of one version, every other component of the other.
        let mixed = run(system, set, 3.0, |c| if c == "controller" { 3 } else { 2 }).unwrap();
        assert_eq!(bits(&mixed), bits(&two), "{} mixed", system.name);
    }
}

#[test]
fn an_fmi3_refusal_names_the_fmi3_function_and_the_fmus_reason() {
    let _one = ONE_AT_A_TIME.lock().unwrap();
    let system = System::closed_loop();
    let fmus: Vec<Fmu> = system
        .components
        .iter()
        .map(|c| Fmu::open(&path(&c.fmu, 3)).unwrap())
        .collect();
    let bindings = system
        .bindings("proposed", &["controller.k1=-1".to_string()])
        .unwrap();
    let e = Session::start(system, &fmus, &bindings, None, Read::All)
        .err()
        .expect("k1 = -1 is refused");
    assert!(e.0.starts_with("controller: fmi3"), "{}", e.0);
    assert!(e.0.contains("k1"), "{}", e.0);
}

#[test]
fn an_fmi3_archive_is_unpacked_once_per_open_and_removed_when_dropped() {
    let _one = ONE_AT_A_TIME.lock().unwrap();
    let before = unpacked();
    let fmu = Fmu::open(&path("wmr_sensor", 3)).unwrap();
    assert_eq!(unpacked().len(), before.len() + 1);
    drop(fmu);
    assert_eq!(unpacked(), before);
}

/// The folders this process's FMI 3.0 imports unpacked into.
fn unpacked() -> Vec<PathBuf> {
    let mine = format!("wmr-fmi3-{}-", std::process::id());
    let mut v: Vec<PathBuf> = std::fs::read_dir(std::env::temp_dir())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(&mine))
        .map(|e| e.path())
        .collect();
    v.sort();
    v
}
