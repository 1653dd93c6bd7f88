//! The built FMUs imported as a Rust user would, with the `fmi` crate: import, instantiate, set
//! parameters by name, initialise, step, read outputs, and the closed loop through it.
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use wmr_fmu_tests::{description, fmu_path, vr};

fn instance(import: &Fmi2Import, name: &str) -> InstanceCS {
    import
        .instantiate_cs(name, false, true)
        .expect("instantiate")
}

#[test]
fn each_fmu_imports_initialises_and_steps() {
    let md = description("wmr_plant");
    let import: Fmi2Import = fmi::import::from_path(fmu_path("wmr_plant")).unwrap();
    let mut p = instance(&import, "plant");
    p.setup_experiment(None, 0.0, Some(1.0)).unwrap();
    p.set_real(
        &[vr(&md, "m"), vr(&md, "u1"), vr(&md, "u2")],
        &[40.0, 1.0, 1.0],
    )
    .unwrap();
    p.enter_initialization_mode().unwrap();
    p.exit_initialization_mode().unwrap();
    let mut x0 = [0.0; 2];
    p.get_real(&[vr(&md, "x"), vr(&md, "y")], &mut x0).unwrap();
    assert_eq!(x0, [0.1, 0.2]);
    for k in 0..1000 {
        p.do_step(k as f64 * 1e-3, 1e-3, true).unwrap();
    }
    let mut v = [0.0; 2];
    p.get_real(&[vr(&md, "x"), vr(&md, "v")], &mut v).unwrap();
    assert!(v[0] > 0.1 && v[1] > 0.1, "{v:?}");
    // A step beyond stopTime is refused.
    assert!(p.do_step(1.0, 1e-3, true).is_err());
}

#[test]
fn closed_loop_through_the_fmi_crate_converges() {
    // The project's Rust master over the fmi crate, wired by systems/wmr_closed_loop.toml.
    let system = wmr_system::System::closed_loop();
    let fmus: Vec<wmr_cosim::Fmu> = system
        .components
        .iter()
        .map(|c| wmr_cosim::Fmu::open(&fmu_path(&c.fmu)).unwrap())
        .collect();
    let bindings = system.bindings("proposed", &[]).unwrap();
    let mut s =
        wmr_cosim::Session::start(system, &fmus, &bindings, None, wmr_cosim::Read::All).unwrap();
    let ctrl = system.component_index("controller").unwrap();
    let names = &s.read[ctrl];
    let e: Vec<usize> = ["e1", "e2", "e3"]
        .iter()
        .map(|n| names.iter().position(|m| m == n).unwrap())
        .collect();
    let h = 1e-3;
    let mut worst_after_3_5 = 0.0_f64;
    for k in 0..6000 {
        let t = k as f64 * h;
        s.step(t, h).unwrap();
        s.exchange().unwrap();
        let out = s.wiring.outputs(ctrl);
        assert!(out.iter().all(|v| v.is_finite()));
        if t + h >= 3.5 {
            worst_after_3_5 = e.iter().fold(worst_after_3_5, |m, &i| m.max(out[i].abs()));
        }
    }
    assert!(
        worst_after_3_5 < 2.402e-2,
        "max |e_i| over [3.5 s, 6 s] = {worst_after_3_5}"
    );
}
