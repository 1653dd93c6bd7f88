//! The reference robot's profiles against (13), their grid, their files and their limits.

use super::*;
use crate::math;

/// (13) at `tau`: central differences of the pose over +-h against v_r, omega_r, within
/// `tol`.
fn assert_13(r: &mut ReferenceRobot, tau: f64, h: f64, d: f64, tol: f64) {
    let (a, m, b) = (r.sample(tau - h), r.sample(tau), r.sample(tau + h));
    let dq = [0, 1, 2].map(|i| (b.pose[i] - a.pose[i]) / (2.0 * h));
    let (s, c) = math::sin_cos(m.pose[2]);
    let want = [
        m.v_r * c - m.omega_r * d * s,
        m.v_r * s + m.omega_r * d * c,
        m.omega_r,
    ];
    for i in 0..3 {
        assert!((dq[i] - want[i]).abs() < tol, "at {tau}: {dq:?} {want:?}");
    }
}

fn robot(p: ProfileParams) -> ReferenceRobot {
    ReferenceRobot::new(Profile::new(p, Files::default()).unwrap())
}

fn params(kind: ProfileKind) -> ProfileParams {
    ProfileParams {
        kind,
        omega_a: 0.8,
        t_omega: 12.0,
        v_a: 0.5,
        t_v: 8.0,
        v_0: 0.3,
        start: StartPose {
            pose: [0.2, -0.1, 0.4],
        },
        ..ProfileParams::default()
    }
}

#[test]
fn the_constant_profile_is_the_controllers_own_reference() {
    let p = ProfileParams::default();
    let mut r = robot(p);
    let internal = Reference::default();
    for tau in [0.0, 1e-3, 2.75, 20.0] {
        assert_eq!(r.sample(tau), internal.sample(tau, 0.3));
    }
}

#[test]
fn the_grid_integrator_meets_the_closed_form_and_a_finer_grid() {
    // A SineSpeed profile without speed variation is a circle: the closed form holds.
    let circle = ProfileParams {
        kind: ProfileKind::SineSpeed,
        v_a: 0.0,
        ..params(ProfileKind::Constant)
    };
    let mut r = robot(circle.clone());
    let exact = Profile::new(circle.clone(), Files::default())
        .unwrap()
        .constant();
    for k in 0..=200 {
        let tau = k as f64 * 0.1;
        let (a, b) = (r.sample(tau).pose, exact.pose(tau, circle.d));
        for i in 0..3 {
            assert!((a[i] - b[i]).abs() < 1e-10, "tau = {tau}: {a:?} {b:?}");
        }
    }
    for kind in [ProfileKind::SineTurn, ProfileKind::SineSpeed] {
        let mut coarse = robot(params(kind));
        let mut fine = ReferenceRobot::with_grid(
            Profile::new(params(kind), Files::default()).unwrap(),
            GRID / 16.0,
        );
        let (a, b) = (coarse.sample(20.0).pose, fine.sample(20.0).pose);
        for i in 0..3 {
            assert!((a[i] - b[i]).abs() < 1e-10, "{kind:?}: {a:?} {b:?}");
        }
    }
}

#[test]
fn an_instant_gives_the_same_bits_whatever_steps_led_there() {
    let p = params(ProfileKind::SineTurn);
    let mut one = robot(p.clone());
    let mut other = robot(p.clone());
    for k in 0..=700 {
        one.sample(k as f64 * 1e-3);
    }
    for k in 0..=140 {
        other.sample(k as f64 * 5e-3);
    }
    assert_eq!(one.sample(0.7), other.sample(0.7));
    // Off the grid, and back to an earlier instant.
    let late = other.sample(0.70037);
    assert_eq!(one.sample(0.70037), late);
    assert_eq!(one.sample(0.1), robot(p).sample(0.1));
}

/// (13) itself: the pose's derivative (central differences) against the velocities.
#[test]
fn every_profile_satisfies_13() {
    for kind in [
        ProfileKind::Constant,
        ProfileKind::SineTurn,
        ProfileKind::SineSpeed,
    ] {
        let p = params(kind);
        let mut r = robot(p.clone());
        let h = 1e-4;
        for k in 1..100 {
            assert_13(&mut r, k as f64 * 0.173, h, p.d, 1e-7);
        }
    }
}

fn table_profile() -> Profile {
    let text = "t, v_r, omega_r\n0, 0, 0\n2, 0.4, 0\n3.0005, 0.4, 0.8\n6, 0.4, 0.8\n7, 0.3, -0.5\n";
    let p = ProfileParams {
        kind: ProfileKind::Table,
        ..ProfileParams::default()
    };
    Profile::new(
        p,
        Files {
            table: Some(Table::parse(text, "t.csv").unwrap()),
            waypoints: None,
        },
    )
    .unwrap()
}

/// The table profile: (13) by central differences (away from the rows, where omega_r has
/// a kink), the same bits whatever the steps, and a finer grid agreeing (the quadrature is
/// split at the rows, so a row inside a grid step costs no accuracy).
#[test]
fn the_table_profile_satisfies_13_across_its_rows() {
    let mut r = ReferenceRobot::new(table_profile());
    let d = 0.3;
    let h = 1e-4;
    for k in 1..90 {
        let tau = k as f64 * 0.0917;
        if table_profile()
            .knots()
            .iter()
            .any(|x| (x - tau).abs() < 2.0 * h)
        {
            continue;
        }
        assert_13(&mut r, tau, h, d, 1e-7);
    }
    let mut fine = ReferenceRobot::with_grid(table_profile(), GRID / 16.0);
    let (a, b) = (r.sample(9.0).pose, fine.sample(9.0).pose);
    for i in 0..3 {
        assert!((a[i] - b[i]).abs() < 1e-10, "{a:?} {b:?}");
    }
    let mut coarse = ReferenceRobot::new(table_profile());
    for k in 0..=1800 {
        coarse.sample(k as f64 * 5e-3);
    }
    assert_eq!(
        coarse.sample(9.0),
        ReferenceRobot::new(table_profile()).sample(9.0)
    );
}

fn waypoint_profile(text: &str, omega_max: f64) -> Result<Profile, String> {
    let p = ProfileParams {
        kind: ProfileKind::Waypoints,
        omega_max,
        ..ProfileParams::default()
    };
    let w = Waypoints::parse(text, "w.csv", p.v_cruise, p.a_max)?;
    Profile::new(
        p,
        Files {
            table: None,
            waypoints: Some(w),
        },
    )
}

/// Profile 5 in closed form: (13) by central differences along a lap, and a path whose
/// curvature needs more turn rate than the robot has refused, naming the waypoints.
#[test]
fn the_waypoint_profile_satisfies_13_and_respects_the_turn_rate_limit() {
    let lap = "0, 0\n2, 0\n3, 1\n2, 2\n0, 2\n-1, 1\n0, 0\n";
    let mut r = ReferenceRobot::new(waypoint_profile(lap, 5.0).unwrap());
    let (d, h) = (0.3, 1e-5);
    for k in 1..200 {
        let tau = k as f64 * 0.137;
        assert_13(&mut r, tau, h, d, 1e-6);
    }
    let tight = "0, 0\n1, 0\n1.05, 0.05\n1.05, 1\n";
    let e = waypoint_profile(tight, 0.5).unwrap_err();
    assert!(
        e.starts_with("w.csv lines 1-2: the path's radius of 0.66"),
        "{e}"
    );
    assert!(e.contains("beyond omega_max = 0.5 rad/s"), "{e}");
}

#[test]
fn a_profile_beyond_the_robots_limits_is_refused() {
    let fast = ProfileParams {
        kind: ProfileKind::SineSpeed,
        v_0: 1.5,
        v_a: 0.6,
        ..ProfileParams::default()
    };
    let e = Profile::new(fast, Files::default()).unwrap_err();
    assert_eq!(
        e,
        "profile 3: |v_r| reaches 2.1 m/s, beyond `v_max` = 2 m/s"
    );
    let p = ProfileParams {
        kind: ProfileKind::Table,
        omega_max: 0.5,
        ..ProfileParams::default()
    };
    let tab = Table::parse("0, 0, 0\n1, 0.2, 0.7\n", "turns.csv").unwrap();
    let e = Profile::new(
        p.clone(),
        Files {
            table: Some(tab),
            waypoints: None,
        },
    )
    .unwrap_err();
    assert_eq!(
        e,
        "turns.csv line 2: |omega_r| = 0.7 rad/s exceeds omega_max = 0.5 rad/s"
    );
    assert_eq!(
        Profile::new(p, Files::default()).unwrap_err(),
        "profile = 4 needs the table `speed_table.csv`"
    );
}

#[test]
fn bad_parameters_are_named() {
    let bad = ProfileParams {
        t_omega: 0.0,
        ..ProfileParams::default()
    };
    let e = Profile::new(bad, Files::default()).unwrap_err();
    assert!(e.starts_with("parameter `T_omega` = 0"), "{e}");
    let bad = ProfileParams {
        v_a: f64::NAN,
        ..ProfileParams::default()
    };
    let e = Profile::new(bad, Files::default()).unwrap_err();
    assert!(e.starts_with("parameter `v_a` = NaN"), "{e}");
}
