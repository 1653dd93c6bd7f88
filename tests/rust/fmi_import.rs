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
    let (pmd, cmd) = (description("wmr_plant"), description("wmr_controller"));
    let pi: Fmi2Import = fmi::import::from_path(fmu_path("wmr_plant")).unwrap();
    let ci: Fmi2Import = fmi::import::from_path(fmu_path("wmr_controller")).unwrap();
    let (mut p, mut c) = (instance(&pi, "plant"), instance(&ci, "controller"));
    let pose_p = ["x", "y", "phi"].map(|n| vr(&pmd, n));
    let pose_c = ["x", "y", "phi"].map(|n| vr(&cmd, n));
    let u_p = ["u1", "u2"].map(|n| vr(&pmd, n));
    let u_c = ["u1", "u2"].map(|n| vr(&cmd, n));
    let e = ["e1", "e2", "e3"].map(|n| vr(&cmd, n));
    let (mut pose, mut u) = ([0.0; 3], [0.0; 2]);
    let mut exchange = |p: &mut InstanceCS, c: &mut InstanceCS| {
        p.get_real(&pose_p, &mut pose).unwrap();
        c.set_real(&pose_c, &pose).unwrap();
        c.get_real(&u_c, &mut u).unwrap();
        p.set_real(&u_p, &u).unwrap();
    };
    for f in [&mut p, &mut c] {
        f.setup_experiment(None, 0.0, None).unwrap();
        f.enter_initialization_mode().unwrap();
    }
    exchange(&mut p, &mut c);
    p.exit_initialization_mode().unwrap();
    c.exit_initialization_mode().unwrap();
    let h = 1e-3;
    let mut worst_after_3_5 = 0.0_f64;
    for k in 0..6000 {
        let t = k as f64 * h;
        c.do_step(t, h, true).unwrap();
        p.do_step(t, h, true).unwrap();
        exchange(&mut p, &mut c);
        let mut ev = [0.0; 3];
        c.get_real(&e, &mut ev).unwrap();
        assert!(ev.iter().all(|v| v.is_finite()));
        if t + h >= 3.5 {
            worst_after_3_5 = ev.iter().fold(worst_after_3_5, |m, v| m.max(v.abs()));
        }
    }
    assert!(
        worst_after_3_5 < 2.402e-2,
        "max |e_i| over [3.5 s, 6 s] = {worst_after_3_5}"
    );
}
