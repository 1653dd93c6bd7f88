use super::*;
use crate::math;
use fmu_decl::Declared;

#[test]
fn observer_starts_with_zero_velocity_estimate() {
    let c = Controller::new(ControllerParams::default(), 0.0, [0.1, 0.2, 0.0]).unwrap();
    // docs/paper-notes.md, item 4: z1(0) = -l2 x_tilde(0) = -5, z2(0) = 0.
    assert!((c.state().z[0] + 5.0).abs() < 1e-12);
    assert_eq!(c.state().z[1], 0.0);
    let mut c = c;
    let ev = c.evaluate([0.1, 0.2, 0.0]);
    assert_eq!(ev.estimate[3], 0.0);
    assert_eq!(ev.estimate[4], 0.0);
    assert_eq!(ev.s, [0.0, 0.0], "s(0) = 0 by construction of (29)");
}

/// Eq. (14) and (16) on a hand-computed case: robot at (1, 0, pi/2), reference at t = 0
/// at (0, 0, 0).
#[test]
fn tracking_errors_hand_computed() {
    let p = ControllerParams::default();
    let mut c = Controller::new(p, 0.0, [1.0, 0.0, std::f64::consts::FRAC_PI_2]).unwrap();
    let ev = c.evaluate([1.0, 0.0, std::f64::consts::FRAC_PI_2]);
    // x_r - x = -1, y_r - y = 0, cos phi = 0, sin phi = 1:
    // e1 = -1*0 + 0 = 0, e2 = -(-1)*1 + 0 = 1, e3 = -pi/2.
    assert!(ev.e[0].abs() < 1e-15);
    assert!((ev.e[1] - 1.0).abs() < 1e-15);
    assert!((ev.e[2] + std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    // v_c = v_r cos e3 + k1 (e1 + d - d cos e3) = 0 + 1 * (0 + 0.3 - 0) = 0.3
    // omega_c = omega_r + k3 v_r (e2 - d sin e3) + k2 sin e3 = 1 + 5 (1 + 0.3) - 3 = 4.5
    assert!((ev.vel_c[0] - 0.3).abs() < 1e-12, "{:?}", ev.vel_c);
    assert!((ev.vel_c[1] - 4.5).abs() < 1e-12, "{:?}", ev.vel_c);
}

#[test]
fn the_state_copies_through_its_visit_and_goes_on_the_same() {
    let pose = |k: usize| [0.1 + 1e-3 * k as f64, 0.2, 0.01 * k as f64];
    let mut a = Controller::new(ControllerParams::default(), 0.0, pose(0)).unwrap();
    for k in 0..50 {
        a.step(pose(k), 1e-3);
    }
    let mut b = Controller::new(ControllerParams::default(), 0.0, [0.0; 3]).unwrap();
    let mut saved = a.clone();
    let fields = crate::testing::copy_state(|v| saved.visit_state(v), |v| b.visit_state(v));
    assert_eq!(
        fields,
        1 + 3 + 2 + 2 * 5 + 1 + 6 + 6 + 28 + 2 + RULES6 + RULES5
    );
    assert_eq!((b.state(), b.rules()), (a.state(), a.rules()));
    for k in 50..80 {
        a.step(pose(k), 1e-3);
        b.step(pose(k), 1e-3);
    }
    assert_eq!((b.state(), b.rules()), (a.state(), a.rules()));
}

#[test]
fn every_rule_rejects_its_bad_value() {
    type Edit = fn(&mut ControllerParams);
    let cases: [(&str, Edit); 20] = [
        ("l1", |p| p.l1 = 0.0),
        ("l2", |p| p.l2 = 0.5),
        ("mu2", |p| p.mu[1] = -1.0),
        ("sigma1", |p| p.sigma[0] = 0.0),
        ("alpha1", |p| p.alpha[0] = 0.0),
        ("beta2", |p| p.beta[1] = f64::NAN),
        ("gamma1", |p| p.gamma[0] = 1.0),
        ("gamma2", |p| p.gamma[1] = 0.0),
        ("k11", |p| p.k_lin[0] = 0.0),
        ("k22", |p| p.k_pow[1] = -5.0),
        ("rho", |p| p.rho = 1.5),
        ("eta1", |p| p.eta[0] = 0.0),
        ("varsigma2", |p| p.varsigma[1] = 0.0),
        ("k3", |p| p.kinematic.k3 = 0.0),
        ("fuzzy_width", |p| p.sets.width = 0.0),
        ("fuzzy_c2", |p| p.sets.centres[1] = 2.0),
        ("hgo_eps", |p| p.hgo_eps = 0.0),
        ("s0", |p| p.s0 = -1.0),
        ("m", |p| p.robot.m = 0.0),
        ("v_r", |p| p.reference.v_r = f64::INFINITY),
    ];
    for (name, edit) in cases {
        let mut p = ControllerParams::default();
        edit(&mut p);
        assert_eq!(p.validate().expect_err(name).name, name);
    }
    assert_eq!(SlidingSurface::from_code(3), None);
    assert_eq!(ObserverKind::from_code(0), None);
    assert_eq!(RobustTerm::from_code(2), Some(RobustTerm::BoundaryLayer));
    let mut p = ControllerParams::default();
    let e = p
        .set_named("observer", fmu_decl::Value::Integer(3))
        .unwrap_err();
    assert!(e.contains("`observer`"), "{e}");
    assert_eq!(p, ControllerParams::default());
}

/// With `prefilter` > 0 a change of the measurement reaches the tracking errors (14) multiplied
/// by the filter's gain g = 1 - theta^2; with 0 the measurement enters unfiltered.
#[test]
fn the_prefilter_passes_a_fraction_g_of_a_measurement_change() {
    let h = 1e-3;
    let e1_change = |prefilter: f64| {
        let p = ControllerParams {
            prefilter,
            ..ControllerParams::default()
        };
        let mut c = Controller::new(p, 0.0, [0.0, 0.0, 0.0]).unwrap();
        for k in 0..200 {
            c.step([0.5 * h * k as f64, 0.0, 0.0], h);
        }
        let pose = [0.5 * h * 200.0, 0.0, 0.0];
        let a = c.evaluate(pose).e[0];
        let b = c.evaluate([pose[0] + 1e-6, pose[1], pose[2]]).e[0];
        (b - a) / 1e-6
    };
    let raw = e1_change(0.0);
    assert!(
        (raw + 1.0).abs() < 1e-6,
        "e1 = (x_r - x) cos phi + ...: {raw}"
    );
    let theta = math::exp(-10.0 * h);
    let g = 1.0 - theta * theta;
    let filtered = e1_change(10.0);
    assert!(
        (filtered / raw - g).abs() < 1e-6 * g,
        "{filtered} vs g = {g}"
    );
}
