//! The continuous-time closed loop of section V from the two Model Exchange FMUs
//! (`wmr-cosim --interface me`): the same bits as the pure-Rust continuous-time loop, the
//! numbers of an independent simulation, and the Co-Simulation loop at 0.1 ms within 2 %.
use wmr_cosim::{Trace, metrics, model_exchange, run};
use wmr_fmu_tests::fmus_of;
use wmr_model::closed_loop::{parameter_set, run_continuous};
use wmr_system::{Scheme, System};

fn me_loop(step: f64, sets: &[&str]) -> Result<Trace, String> {
    let system = System::closed_loop();
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    model_exchange::run(system, &fmus_of(system), 20.0, step, "proposed", &sets).map_err(|e| e.0)
}

fn metric(t: &Trace, name: &str) -> f64 {
    metrics(t).unwrap()[name].as_f64().unwrap()
}

#[test]
fn the_fmus_in_model_exchange_are_the_continuous_time_loop_to_the_last_bit() {
    let trace = me_loop(1e-3, &[]).unwrap();
    let (plant, controller) = parameter_set("proposed").unwrap();
    let pure = run_continuous(plant, controller, 1e-3, 20.0).unwrap();
    assert_eq!(trace.t.len(), pure.len());
    let w = trace.names.len();
    let col = |name: &str| trace.names.iter().position(|n| n == name).unwrap();
    let (x, omega, u1) = (col("x"), col("omega"), col("controller.u1"));
    for (row, s) in trace.rows.chunks(w).zip(&pure) {
        assert_eq!(row[x].to_bits(), s.plant[0].to_bits(), "x at t = {}", s.t);
        assert_eq!(
            row[omega].to_bits(),
            s.plant[4].to_bits(),
            "omega at t = {}",
            s.t
        );
        assert_eq!(
            row[u1].to_bits(),
            s.controller.u[0].to_bits(),
            "u1 at t = {}",
            s.t
        );
    }
    // The independent simulation of the continuous-time loop: 0.01948, 1.8925e-3, 3.123 s.
    let e = metric(&trace, "max_e_last_5s");
    let eth = metric(&trace, "max_e_theta_after_4.96s");
    assert!((e / 0.01948 - 1.0).abs() < 0.02, "max |e_i| last 5 s = {e}");
    assert!(
        (eth / 1.8925e-3 - 1.0).abs() < 0.02,
        "max |e_theta| = {eth}"
    );
    let settle = metric(&trace, "settle_e_paper_bound");
    assert!((settle - 3.123).abs() < 1.5e-3, "{settle}");
}

/// The Co-Simulation loop at 0.1 ms (one sample of delay, Euler updates) against the
/// continuous-time loop at 1 ms: within 2 % on both tail maxima.
#[test]
fn the_co_simulation_loop_at_a_tenth_of_a_millisecond_is_within_two_percent() {
    let system = System::closed_loop();
    let cs = run(
        system,
        &fmus_of(system),
        20.0,
        1e-4,
        Scheme::GaussSeidel,
        "proposed",
        &[],
    )
    .unwrap();
    let me = me_loop(1e-3, &[]).unwrap();
    for name in ["max_e_last_5s", "max_e_theta_after_4.96s"] {
        let (a, b) = (metric(&cs, name), metric(&me, name));
        assert!(
            (a / b - 1.0).abs() < 0.02,
            "{name}: Co-Simulation {a}, Model Exchange {b}"
        );
    }
}

#[test]
fn what_the_master_cannot_run_is_refused_naming_it() {
    // The sensor is sampled by nature: Co-Simulation only.
    let hil = System::hil_loop();
    let e = model_exchange::run(hil, &fmus_of(hil), 1.0, 1e-3, "bench_ideal", &[]).unwrap_err();
    assert!(
        e.0.contains("sensor") && e.0.contains("no Model Exchange"),
        "{}",
        e.0
    );
    // Remark 4's boundary layer has no continuous form: the controller refuses it.
    let e = me_loop(1e-3, &["controller.robust_term=2"]).unwrap_err();
    assert!(e.contains("robust_term"), "{e}");
    // The controller first: its pose would be set after its voltages were read, and they
    // depend on it (direct feedthrough): the exchange would hand the plant stale voltages.
    let text = std::fs::read_to_string(format!(
        "{}/../systems/wmr_closed_loop.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let (head, rest) = text.split_once("[[component]]").unwrap();
    let (plant, controller) = rest.split_once("[[component]]").unwrap();
    let (controller, tail) = controller.split_once("[[connection]]").unwrap();
    let swapped =
        format!("{head}[[component]]{controller}[[component]]{plant}[[connection]]{tail}");
    let reordered = System::from_toml(&swapped).unwrap();
    assert_eq!(reordered.components[0].name, "controller");
    let e = model_exchange::run(&reordered, &fmus_of(&reordered), 1.0, 1e-3, "proposed", &[])
        .unwrap_err();
    assert!(
        e.0.contains(
            "controller's output u1 depends on its input x, which is set after controller is read"
        ),
        "{}",
        e.0
    );
    // A diverging run stops where it happened, naming the time and the FMU's reason.
    let e = me_loop(1e-3, &["controller.l1=1e9"]).unwrap_err();
    assert!(e.contains("in the step from t = 0: controller"), "{e}");
}
