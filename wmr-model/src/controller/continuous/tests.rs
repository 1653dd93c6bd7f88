use super::*;
use crate::controller::{ObserverKind, OutputTiming};

/// A pose that wanders like the robot's first second on the circle.
fn pose_at(k: usize) -> [f64; 3] {
    let t = k as f64 * 1e-3;
    [0.1 + 0.4 * t, 0.2 + 0.1 * t * t, 0.3 * t]
}

fn params(observer: ObserverKind) -> ControllerParams {
    ControllerParams {
        observer,
        output_timing: OutputTiming::Feedthrough,
        ..ControllerParams::default()
    }
}

fn states(c: &Controller) -> Box<[f64; CONTINUOUS_LEN]> {
    let mut x = Box::new([0.0; CONTINUOUS_LEN]);
    c.write_continuous_states(&mut x);
    x
}

/// The derivatives are the right-hand sides of the sampled controller's Euler update: one
/// explicit Euler step of the continuous-time controller is one sample of the sampled one
/// (`output_timing` = 1), to rounding, for either observer.
#[test]
fn an_euler_step_of_the_derivatives_is_one_sample() {
    for observer in [ObserverKind::AdaptiveFuzzy, ObserverKind::HighGain] {
        let p = params(observer);
        let input = p.reference.sample(0.0, p.robot.d);
        let mut sampled = Controller::following(p, 0.0, pose_at(0), input).unwrap();
        let mut cont = Controller::continuous(p, 0.0, pose_at(0), input).unwrap();
        let h = 1e-3;
        let mut dx = Box::new([0.0; CONTINUOUS_LEN]);
        for k in 0..50 {
            let pose = pose_at(k);
            let (a, b) = (sampled.outputs(pose).0.u, cont.outputs(pose).0.u);
            assert!(
                (a[0] - b[0]).abs() + (a[1] - b[1]).abs() < 1e-12,
                "k = {k}: {a:?} {b:?}"
            );
            sampled.step(pose, h);
            cont.derivatives(pose, &mut dx);
            let mut x = states(&cont);
            x.iter_mut().zip(dx.iter()).for_each(|(x, d)| *x += h * d);
            cont.set_continuous_states(&x);
            cont.set_time((k + 1) as f64 * h);
        }
        let (a, b) = (states(&sampled), states(&cont));
        for (i, (a, b)) in a.iter().zip(b.iter()).enumerate() {
            assert!(
                (a - b).abs() <= 1e-12 * a.abs().max(1.0),
                "{observer:?}: state {i}: sampled {a}, continuous {b}"
            );
        }
        // The unused observer's states do not move.
        let unused = match observer {
            ObserverKind::AdaptiveFuzzy => 11..17,
            ObserverKind::HighGain => 3..5,
        };
        assert!(dx[unused].iter().all(|&d| d == 0.0));
    }
}

#[test]
fn states_round_trip_bit_for_bit() {
    let p = params(ObserverKind::AdaptiveFuzzy);
    let mut c = Controller::continuous(p, 0.0, pose_at(0), p.reference.sample(0.0, 0.3)).unwrap();
    let mut dx = Box::new([0.0; CONTINUOUS_LEN]);
    c.derivatives(pose_at(3), &mut dx);
    let mut x = states(&c);
    for (i, x) in x.iter_mut().enumerate() {
        *x += 1e-3 * dx[i] + 1e-9 * i as f64;
    }
    c.set_continuous_states(&x);
    assert_eq!(states(&c)[..], x[..]);
    let before = c.outputs(pose_at(3)).0;
    c.derivatives(pose_at(3), &mut dx);
    assert_eq!(
        c.outputs(pose_at(3)).0,
        before,
        "derivatives change no output"
    );
}

/// The continuous prefilter at rest on the measurement does not move; off the measurement it
/// pulls towards it with 2 omega on p and omega^2 on q, and the controller uses its state.
#[test]
fn the_continuous_prefilter_is_the_limit_of_the_sampled_one() {
    let p = ControllerParams {
        prefilter: 20.0,
        ..params(ObserverKind::AdaptiveFuzzy)
    };
    let pose = pose_at(0);
    let mut c = Controller::continuous(p, 0.0, pose, p.reference.sample(0.0, 0.3)).unwrap();
    let mut dx = Box::new([0.0; CONTINUOUS_LEN]);
    c.derivatives(pose, &mut dx);
    assert_eq!(dx[17..23], [0.0; 6]);
    let moved = [pose[0] + 0.01, pose[1], pose[2]];
    let e1 = c.outputs(pose).0.e;
    assert_eq!(
        c.outputs(moved).0.e,
        e1,
        "the pose reaches the controller through p"
    );
    c.derivatives(moved, &mut dx);
    assert!((dx[17] - 2.0 * 20.0 * 0.01).abs() < 1e-12 && (dx[20] - 400.0 * 0.01).abs() < 1e-10);
}

#[test]
fn remarks_4_boundary_layer_is_refused_naming_robust_term() {
    let p = ControllerParams {
        robust_term: RobustTerm::BoundaryLayer,
        ..ControllerParams::default()
    };
    let e = Controller::continuous(p, 0.0, pose_at(0), p.reference.sample(0.0, 0.3)).unwrap_err();
    assert_eq!((e.name, e.value), ("robust_term", 2.0));
    assert!(e.rule.contains("s_i'"), "{}", e.rule);
}

/// With `output_timing` = 2 the continuous-time controller still shows the evaluation of the
/// present pose (nothing is held in continuous time).
#[test]
fn nothing_is_held_in_continuous_time() {
    let p = ControllerParams::default();
    assert_eq!(p.output_timing, OutputTiming::Delayed);
    let mut c = Controller::continuous(p, 0.0, pose_at(0), p.reference.sample(0.0, 0.3)).unwrap();
    let moved = [0.2, 0.2, 0.1];
    let held = c.outputs(moved).0;
    assert_eq!(held, c.evaluate(moved));
    assert!(c.is_continuous());
}
