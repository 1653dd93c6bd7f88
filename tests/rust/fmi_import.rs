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

/// The plant `p` of either interface initialised for 1 s under u1 = u2 = 1 V with mass `m`,
/// the disturbance and Coulomb friction off.
fn initialise_for_one_second(
    p: &mut impl Common,
    md: &model_description::ModelDescription,
    m: f64,
) {
    p.setup_experiment(None, 0.0, Some(1.0)).unwrap();
    let names = ["m", "c_c", "A_d", "u1", "u2"];
    let vrs: Vec<u32> = names.iter().map(|n| vr(md, n)).collect();
    p.set_real(&vrs, &[m, 0.0, 0.0, 1.0, 1.0]).unwrap();
    Common::enter_initialization_mode(p).unwrap();
    Common::exit_initialization_mode(p).unwrap();
}

/// The plant for 1 s under u1 = u2 = 1 V with mass `m`, the disturbance and Coulomb friction
/// off (c_c = A_d = 0, viscous c_v kept): (x, v) at the end.
fn plant_after_one_second(m: f64) -> [f64; 2] {
    let md = description("wmr_plant");
    let import: Fmi2Import = fmi::import::from_path(fmu_path("wmr_plant")).unwrap();
    let mut p = instance(&import, "plant");
    initialise_for_one_second(&mut p, &md, m);
    let mut x0 = [0.0; 2];
    p.get_real(&[vr(&md, "x"), vr(&md, "y")], &mut x0).unwrap();
    assert_eq!(x0, [0.1, 0.2], "the initial pose of section V");
    for k in 0..1000 {
        p.do_step(k as f64 * 1e-3, 1e-3, true).unwrap();
    }
    let mut out = [0.0; 2];
    p.get_real(&[vr(&md, "x"), vr(&md, "v")], &mut out).unwrap();
    // A step beyond stopTime is refused.
    assert!(p.do_step(1.0, 1e-3, true).is_err());
    out
}

/// Eq. (4) with omega = 0, phi = 0: v' = c_v v + a11 (u1 + u2) - a12 v, x' = v, from v = 0,
/// x = 0.1; in closed form after 1 s.
fn eq_4_after_one_second(m: f64) -> [f64; 2] {
    let (n, k_t, k_b, r_a, r, c_v) = (20.0, 0.2639, 0.019, 1.6, 0.15, 0.8);
    let a11 = n * k_t / (r_a * m * r);
    let a12 = 2.0 * n * n * k_t * k_b / (r_a * m * r * r);
    let (a, b) = (a12 - c_v, 2.0 * a11);
    let t: f64 = 1.0;
    let v = b / a * (1.0 - (-a * t).exp());
    let x = 0.1 + b / a * (t - (1.0 - (-a * t).exp()) / a);
    [x, v]
}

/// The same second through the plant's Model Exchange interface, integrated here with classical
/// RK4 at 1 ms: the `fmi` crate's Model Exchange import, and the derivatives of eq. (4).
fn plant_model_exchange_after_one_second(m: f64) -> [f64; 2] {
    use fmi::fmi2::instance::ModelExchange;

    let md = description("wmr_plant");
    let import: Fmi2Import = fmi::import::from_path(fmu_path("wmr_plant")).unwrap();
    let mut p = import
        .instantiate_me("plant", false, true)
        .expect("instantiate for ME");
    initialise_for_one_second(&mut p, &md, m);
    let mut flags = fmi::EventFlags::default();
    p.new_discrete_states(&mut flags).unwrap();
    assert!(!flags.discrete_states_need_update && !flags.terminate_simulation);
    p.enter_continuous_time_mode().unwrap();
    let mut x = [0.0; 5];
    p.get_continuous_states(&mut x).unwrap();
    let mut rhs = |t: f64, x: &[f64; 5]| {
        let mut dx = [0.0; 5];
        p.set_time(t).unwrap();
        p.set_continuous_states(x).unwrap();
        p.get_derivatives(&mut dx).unwrap();
        dx
    };
    let h = 1e-3;
    let add =
        |x: &[f64; 5], k: &[f64; 5], a: f64| std::array::from_fn::<f64, 5, _>(|i| x[i] + a * k[i]);
    for n in 0..1000 {
        let t = n as f64 * h;
        let k1 = rhs(t, &x);
        let k2 = rhs(t + h / 2.0, &add(&x, &k1, h / 2.0));
        let k3 = rhs(t + h / 2.0, &add(&x, &k2, h / 2.0));
        let k4 = rhs(t + h, &add(&x, &k3, h));
        x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    p.set_time(1.0).unwrap();
    p.set_continuous_states(&x).unwrap();
    let (mut event, mut stop) = (true, true);
    p.completed_integrator_step(true, &mut event, &mut stop)
        .unwrap();
    assert!(!event && !stop);
    let mut out = [0.0; 2];
    p.get_real(&[vr(&md, "x"), vr(&md, "v")], &mut out).unwrap();
    out
}

#[test]
fn the_plant_imports_for_model_exchange_and_its_derivatives_are_eq_4() {
    for m in [32.0, 40.0] {
        let (got, want) = (
            plant_model_exchange_after_one_second(m),
            eq_4_after_one_second(m),
        );
        for (g, w) in got.iter().zip(want) {
            assert!(
                (g - w).abs() < 1e-9,
                "m = {m}: {got:?} against eq. (4) {want:?}"
            );
        }
    }
}

#[test]
fn the_plant_imports_steps_and_its_mass_acts_as_eq_4_says() {
    for m in [32.0, 40.0] {
        let (got, want) = (plant_after_one_second(m), eq_4_after_one_second(m));
        for (g, w) in got.iter().zip(want) {
            // RK4 in sub-steps of 0.25 ms: error far below 1e-9 on this linear system.
            assert!(
                (g - w).abs() < 1e-9,
                "m = {m}: {got:?} against eq. (4) {want:?}"
            );
        }
    }
    // And the mass matters: the heavier robot accelerates less (x after 1 s: 0.434 against
    // 0.413), though, less damped (the uncertainty is not scaled by m in eq. 4 as written), it
    // reaches nearly the same speed by then.
    let (light, heavy) = (plant_after_one_second(32.0), plant_after_one_second(40.0));
    assert!(light[0] > heavy[0] + 0.01, "{light:?} {heavy:?}");
}

#[test]
fn the_controller_imports_steps_and_its_nominal_mass_changes_its_voltages() {
    let md = description("wmr_controller");
    let import: Fmi2Import = fmi::import::from_path(fmu_path("wmr_controller")).unwrap();
    let voltages = |m: f64| {
        let mut c = instance(&import, "controller");
        c.setup_experiment(None, 0.0, None).unwrap();
        c.set_real(&[vr(&md, "m")], &[m]).unwrap();
        c.enter_initialization_mode().unwrap();
        c.set_real(&[vr(&md, "x"), vr(&md, "y")], &[0.1, 0.2])
            .unwrap();
        c.exit_initialization_mode().unwrap();
        for k in 0..100 {
            c.do_step(k as f64 * 1e-3, 1e-3, true).unwrap();
        }
        let mut u = [0.0; 2];
        c.get_real(&[vr(&md, "u1"), vr(&md, "u2")], &mut u).unwrap();
        assert!(u.iter().all(|x| x.is_finite()), "{u:?}");
        u
    };
    let (a, b) = (voltages(32.0), voltages(40.0));
    // U = [...] / a11 with a11 ~ 1/m: the nominal mass scales the control effort.
    assert!(a != b, "the nominal mass changed nothing: {a:?}");
    assert!((b[0] + b[1]).abs() > (a[0] + a[1]).abs(), "{a:?} {b:?}");
}

#[test]
fn closed_loop_through_the_fmi_crate_converges() {
    // The project's Rust master over the fmi crate, wired by systems/wmr_closed_loop.toml.
    let system = wmr_system::System::closed_loop();
    let fmus = wmr_fmu_tests::fmus_of(system);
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
