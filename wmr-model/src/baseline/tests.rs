use super::*;
use crate::math;
use crate::plant::{Plant, PlantParams, Uncertainty};
use crate::reference::tracking_error;

fn baseline(p: BaselineParams, pose: [f64; 3]) -> Baseline {
    Baseline::new(p, 0.0, pose, ReferenceSample::default()).unwrap()
}

/// The transition matrix is the exact solution of the filter's ODE with the input held: one
/// step of it against 10,000 RK4 steps, at a short and a long step.
#[test]
fn the_differentiator_is_discretised_exactly() {
    let (w, c) = (75.0, 0.3);
    let f = |x: [f64; 2]| [x[1], w * w * (c - x[0]) - 2.0 * FILTER_DAMPING * w * x[1]];
    for h in [1e-3, 0.05] {
        let x0 = [0.1, -2.0];
        let mut x = x0;
        let n = 10_000;
        let dt = h / n as f64;
        let add = |a: [f64; 2], b: [f64; 2], k: f64| [a[0] + k * b[0], a[1] + k * b[1]];
        for _ in 0..n {
            let k1 = f(x);
            let k2 = f(add(x, k1, dt / 2.0));
            let k3 = f(add(x, k2, dt / 2.0));
            let k4 = f(add(x, k3, dt));
            x = [0, 1].map(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        }
        let phi = filter_transition(w, h);
        let exact = [
            c + phi[0][0] * (x0[0] - c) + phi[0][1] * x0[1],
            phi[1][0] * (x0[0] - c) + phi[1][1] * x0[1],
        ];
        assert!((exact[0] - x[0]).abs() < 1e-12, "h={h}: {exact:?} vs {x:?}");
        assert!((exact[1] - x[1]).abs() < 1e-9, "h={h}: {exact:?} vs {x:?}");
    }
}

/// A robot driving straight at 0.3 m/s along a heading of 0.5 rad, turning at 0.2 rad/s
/// measured exactly at each point: after 2 s the estimates are the velocities, to the error of
/// the staircase the held samples make of a ramp (the filter's own lag on a ramp dies out).
#[test]
fn the_estimates_follow_a_moving_robot() {
    let p = BaselineParams::default();
    let mut b = baseline(p, [0.0, 0.0, 0.5]);
    let h = 1e-3;
    let (v, w) = (0.3, 0.2);
    let d = p.robot.d;
    // The robot of (1) at constant v, omega: C's pose in closed form.
    let pose_at = |t: f64| {
        let r = Reference {
            v_r: v,
            omega_r: w,
            start: crate::reference::StartPose {
                pose: [0.0, 0.0, 0.5],
            },
        };
        r.pose(t, d)
    };
    for k in 0..2000 {
        let t = k as f64 * h;
        b.advance(t, pose_at(t), h).unwrap();
    }
    let [v_hat, w_hat] = b.held().vel_hat;
    assert!((v_hat - v).abs() < 2e-3, "v_hat = {v_hat}");
    assert!((w_hat - w).abs() < 2e-4, "omega_hat = {w_hat}");
}

/// Section V's robot: kinematic rate 3 rad/s, bandwidth 15 rad/s, differentiator 75 rad/s, a
/// loop gain of 11.34 rad/s (the filter's lag at 15 rad/s asks for less), ki = kp a12.
#[test]
fn the_design_rule_on_section_vs_robot() {
    let d = BaselineParams::default().design();
    let c = RobotParams::default().coefficients();
    assert_eq!([d.kinematic, d.bandwidth, d.filter], [3.0, 15.0, 75.0]);
    assert!((d.loop_gain - 11.3442).abs() < 1e-4, "{d:?}");
    assert!((d.kp - d.loop_gain * 0.15 / (2.0 * c.a11)).abs() < 1e-15);
    assert!((d.ki - d.kp * c.a12).abs() < 1e-15);
    // No filter lag to make up for when the filter is far away: w_v -> w_b.
    let far = BaselineParams {
        separation: 100.0,
        ..BaselineParams::default()
    };
    let d = far.design();
    assert!((d.loop_gain / d.bandwidth - 1.0).abs() < 0.02, "{d:?}");
    // A robot that turns slowly (25 % more inertia): the angular channel sets the gains.
    let mut heavy = BaselineParams::default();
    heavy.robot.inertia *= 1.25;
    let c = heavy.robot.coefficients();
    assert!(c.a21 * heavy.robot.axle_half < c.a11);
    let d = heavy.design();
    assert!((d.kp - d.loop_gain * 0.15 / (2.0 * c.a21 * 0.75)).abs() < 1e-15);
    assert!((d.ki - d.kp * c.a22).abs() < 1e-15);
}

/// The -3 dB bandwidth of the velocity loops closed around the nominal plant (no uncertainty)
/// at 1 ms, found by bisection over sinusoidal commands of 0.1 (amplitude after 1 s of
/// settling): the true v follows v_c, omega follows omega_c, with the design's bandwidth
/// within 20 % (the rule is continuous-time; the sample of delay and the angular channel's
/// larger loop gain are the differences).
#[test]
fn the_velocity_loops_have_the_designed_bandwidth() {
    let p = BaselineParams::default();
    let design = p.design();
    let plant_params = PlantParams {
        uncertainty: Uncertainty::NONE,
        initial: [0.0; 5],
        ..PlantParams::default()
    };
    let h = 1e-3;
    // The amplitude of the velocity of `channel` under a command 0.1 sin(w t) on it, over 0.1.
    let gain = |w: f64, channel: usize| {
        let mut plant = Plant::new(plant_params, 0.0).unwrap();
        let mut b = baseline(p, [0.0; 3]);
        let mut amplitude = 0.0_f64;
        let steps = ((1.0 + 4.0 * std::f64::consts::TAU / w) / h) as usize;
        for k in 0..steps {
            let t = k as f64 * h;
            let u = b.held().u;
            let s = *plant.state();
            if t > 1.0 {
                amplitude = amplitude.max(s[3 + channel].abs());
            }
            let mut command = [0.0; 2];
            command[channel] = 0.1 * math::sin(w * t);
            b.advance_commanded(t, [s[0], s[1], s[2]], h, command)
                .unwrap();
            plant.step(u, h);
        }
        amplitude / 0.1
    };
    let bandwidth = |channel: usize| {
        let (mut lo, mut hi) = (1.0_f64, 200.0_f64);
        for _ in 0..30 {
            let mid = (lo * hi).sqrt();
            if gain(mid, channel) > std::f64::consts::FRAC_1_SQRT_2 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    };
    let found = [bandwidth(0), bandwidth(1)];
    eprintln!("bandwidths {found:?} rad/s, design {}", design.bandwidth);
    for f in found {
        assert!(
            (f / design.bandwidth - 1.0).abs() < 0.2,
            "{found:?} against {design:?}"
        );
    }
}

/// The anti-windup: with the voltage limit far below what a step asks, the voltage stays
/// clipped, the integrators stop growing, and the loop comes out of the limit without the
/// overshoot a wound-up integrator would give.
#[test]
fn the_integrators_hold_at_the_voltage_limit() {
    let p = BaselineParams {
        u_max: 1.0,
        ..BaselineParams::default()
    };
    let plant_params = PlantParams {
        uncertainty: Uncertainty::NONE,
        initial: [0.0; 5],
        saturate: true,
        u_max: 1.0,
        ..PlantParams::default()
    };
    let mut plant = Plant::new(plant_params, 0.0).unwrap();
    let mut b = baseline(p, [0.0; 3]);
    let h = 1e-3;
    let target = 0.3;
    let mut peak: f64 = 0.0;
    let mut clipped = 0;
    for k in 0..5000 {
        let t = k as f64 * h;
        let u = b.held().u;
        assert!(u.iter().all(|x| x.abs() <= 1.0), "{u:?}");
        clipped += usize::from(b.held().saturated);
        let s = *plant.state();
        b.advance_commanded(t, [s[0], s[1], s[2]], h, [target, 0.0])
            .unwrap();
        plant.step(u, h);
        peak = peak.max(plant.state()[3]);
    }
    assert!(
        clipped > 50,
        "the step should drive the voltage into its limit ({clipped})"
    );
    let v = plant.state()[3];
    assert!((v - target).abs() < 1e-3, "settles at the command: {v}");
    assert!(peak < 1.05 * target, "overshoot {peak}");
    let steady = b.state().integral;
    assert!(steady.iter().all(|z| z.abs() <= 1.0), "{steady:?}");
}

/// Section V's experiment with the baseline in the paper's place: the circle from the paper's
/// initial pose with the lumped uncertainty, 20 s at 1 ms.
#[test]
fn the_baseline_tracks_section_vs_circle() {
    let p = BaselineParams::default();
    let mut plant = Plant::new(PlantParams::default(), 0.0).unwrap();
    let s = *plant.state();
    let mut b = baseline(p, [s[0], s[1], s[2]]);
    let h = 1e-3;
    let mut tail: f64 = 0.0;
    for k in 0..20_000 {
        let t = k as f64 * h;
        let u = b.held().u;
        let s = *plant.state();
        let pose = [s[0], s[1], s[2]];
        if t >= 15.0 {
            let e = tracking_error(p.reference.pose(t, p.robot.d), pose);
            tail = tail.max(e.iter().fold(0.0, |m, x| m.max(x.abs())));
        }
        b.advance(t, pose, h).unwrap();
        plant.step(u, h);
    }
    eprintln!("max |e_i| over the last 5 s: {tail}");
    assert!(tail < crate::metrics::PAPER.e_bound, "{tail}");
}

#[test]
fn the_state_with_a_clipped_voltage_copies_through_its_visit_and_goes_on_the_same() {
    // u_max = 0.5 V clips at once: the saturated flag is set in the held evaluation.
    let p = BaselineParams {
        u_max: 0.5,
        ..Default::default()
    };
    let pose = |k: usize| [0.1, 0.2 + 1e-3 * k as f64, 0.01 * k as f64];
    let mut a = baseline(p, pose(0));
    for k in 0..10 {
        a.advance(k as f64 * 1e-3, pose(k), 1e-3).unwrap();
    }
    assert!(a.held().saturated);
    // A fresh baseline differs in every field: each one must come across.
    let mut b = baseline(p, [0.0; 3]);
    let mut cleared = *b.state();
    cleared.held.saturated = false;
    b.set_state(cleared);
    let mut saved = a.clone();
    let fields = crate::testing::copy_state(|v| saved.visit_state(v), |v| b.visit_state(v));
    assert_eq!(fields, 1 + 6 + 2 + 16 + 1);
    assert_eq!(b.state(), a.state());
    for k in 10..30 {
        let t = k as f64 * 1e-3;
        a.advance(t, pose(k), 1e-3).unwrap();
        b.advance(t, pose(k), 1e-3).unwrap();
        assert_eq!(b.state(), a.state());
    }
}

#[test]
fn health_reads_every_number_of_the_state() {
    let b = baseline(BaselineParams::default(), [0.1, 0.2, 0.0]);
    let mut n = 0;
    loop {
        // The n-th number made NaN: the health check must see it.
        let mut bad = b.clone();
        let mut k = 0;
        let mut state = *bad.state();
        let mut poison = Poison(n, &mut k);
        state.visit(&mut poison);
        if k <= n {
            break;
        }
        bad.set_state(state);
        assert!(
            bad.health().is_err(),
            "number {n} of the state is not checked"
        );
        n += 1;
    }
    assert_eq!(n, 1 + 6 + 2 + 16);
}

/// Sets the n-th number it is handed to NaN, counting them in the second field.
struct Poison<'a>(usize, &'a mut usize);

impl fmu_decl::state::StateVisitor for Poison<'_> {
    fn real(&mut self, _: &str, x: &mut f64) {
        if *self.1 == self.0 {
            *x = f64::NAN;
        }
        *self.1 += 1;
    }
    fn flag(&mut self, _: &str, _: &mut bool) {}
    fn word(&mut self, _: &str, _: &mut u64) {}
    fn count(&mut self, _: &str, _: &mut usize, _: usize) {}
}

#[test]
fn every_rule_names_its_parameter() {
    type Edit = fn(&mut BaselineParams);
    let cases: [(&str, Edit); 5] = [
        ("separation", |p| p.separation = 0.5),
        ("u_max", |p| p.u_max = 0.0),
        ("k2", |p| p.kinematic.k2 = -1.0),
        ("v_r", |p| p.reference.v_r = f64::NAN),
        ("m", |p| p.robot.m = 0.0),
    ];
    for (name, edit) in cases {
        let mut p = BaselineParams::default();
        edit(&mut p);
        assert_eq!(p.validate().unwrap_err().name, name);
    }
    BaselineParams::default().validate().unwrap();
}
