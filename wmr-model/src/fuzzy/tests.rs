use super::*;
use crate::math;

/// Eq. (8) evaluated literally: products of raw memberships over their sum.
fn literal_basis(sets: &FuzzySets, inputs: &[f64], rules: usize) -> Vec<f64> {
    let mu: Vec<[f64; SETS]> = inputs.iter().map(|&x| sets.memberships(x)).collect();
    let products: Vec<f64> = (0..rules)
        .map(|l| {
            let mut rest = l;
            let mut p = 1.0;
            for i in (0..inputs.len()).rev() {
                p *= mu[i][rest % SETS];
                rest /= SETS;
            }
            p
        })
        .collect();
    let sum: f64 = products.iter().sum();
    products.iter().map(|p| p / sum).collect()
}

const POINTS: [[f64; 6]; 4] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.3, -0.7, 1.1, 0.5, -1.9, 0.05],
    [2.5, 1.0, -2.0, 0.1, 0.9, -0.4],
    [-1.25, 1.25, 0.0, 3.0, -3.0, 1.0],
];

/// A rule base evaluated at `p` (no pending step).
fn evaluated(p: &[f64; 6]) -> (RuleBase, [f64; 2]) {
    let mut r = RuleBase::new(0.0);
    let g = r.evaluate(&FuzzySets::default(), p);
    (r, g)
}

#[test]
fn basis_equals_literal_eq8_and_sums_to_one() {
    let sets = FuzzySets::default();
    for p in POINTS {
        let (b, _) = evaluated(&p);
        let lit6 = literal_basis(&sets, &p, RULES6);
        let lit5 = literal_basis(&sets, &p[..5], RULES5);
        for (l, lit) in lit6.iter().enumerate() {
            assert!((b.xi6(l) - lit).abs() < 1e-14, "xi1[{l}] at {p:?}");
        }
        for (l, lit) in lit5.iter().enumerate() {
            assert!((b.xi5()[l] - lit).abs() < 1e-14, "xi2[{l}] at {p:?}");
        }
        let s6: f64 = (0..RULES6).map(|l| b.xi6(l)).sum();
        let s5: f64 = b.xi5().iter().sum();
        assert!((s6 - 1.0).abs() < 1e-12 && (s5 - 1.0).abs() < 1e-12);
    }
}

/// Where the literal form underflows to 0/0 (phi_hat = 40 rad), the factorised basis is
/// finite and still sums to 1.
#[test]
fn basis_survives_where_eq8_underflows() {
    let sets = FuzzySets::default();
    let p = [0.0, 0.0, 40.0, 0.0, 0.0, 0.0];
    let lit = literal_basis(&sets, &p, RULES6);
    assert!(
        lit.iter().all(|x| x.is_nan()),
        "literal eq. (8) should be 0/0 here"
    );
    let (b, _) = evaluated(&p);
    let s6: f64 = (0..RULES6).map(|l| b.xi6(l)).sum();
    assert!((s6 - 1.0).abs() < 1e-12);
    assert!(b.xi5().iter().all(|x| x.is_finite() && *x >= 0.0));
}

/// Parameters that differ per rule, so a rule mixed up with another shows.
fn varied() -> ([f64; RULES6], [f64; RULES5]) {
    let mut t6 = [0.0; RULES6];
    for (l, t) in t6.iter_mut().enumerate() {
        *t = math::sin(l as f64 * 0.37);
    }
    let mut t5 = [0.0; RULES5];
    for (l, t) in t5.iter_mut().enumerate() {
        *t = math::cos(l as f64 * 0.11);
    }
    (t6, t5)
}

#[test]
fn theta_goes_in_and_out_in_rule_order() {
    let (t6, t5) = varied();
    let r = RuleBase::from_theta(&t6, &t5);
    let (mut o6, mut o5) = ([0.0; RULES6], [0.0; RULES5]);
    r.write_theta(&mut o6, &mut o5);
    assert_eq!((o6, o5), (t6, t5));
    assert_eq!(
        r.max_abs(),
        t6.iter().chain(&t5).fold(0.0, |m: f64, t| m.max(t.abs()))
    );
}

#[test]
fn adaptation_is_one_euler_step_of_eq19() {
    let (h, mu, sigma) = (1e-3, 0.5, 0.1);
    for y in [0.7, -0.3, 0.0] {
        let mut r = RuleBase::from_theta(&[0.01; RULES6], &[0.02; RULES5]);
        r.evaluate(&FuzzySets::default(), &POINTS[2]);
        r.schedule(Law::Eq19, h, [mu; 2], [sigma; 2], [y, y]);
        let (mut t6, mut t5) = ([0.0; RULES6], [0.0; RULES5]);
        r.write_theta(&mut t6, &mut t5);
        let sgn = crate::sign(y);
        for (l, th) in t6.iter().enumerate() {
            let want = 0.01 + h * mu * y * (r.xi6(l) - sigma * sgn * 0.01);
            assert!((th - want).abs() < 1e-16, "theta1[{l}] for y = {y}");
        }
        for (l, (th, xi)) in t5.iter().zip(r.xi5()).enumerate() {
            let want = 0.02 + h * mu * y * (xi - sigma * sgn * 0.02);
            assert!((th - want).abs() < 1e-16, "theta2[{l}] for y = {y}");
        }
        // The next evaluation applies exactly the step written out above.
        r.evaluate(&FuzzySets::default(), &POINTS[1]);
        let (mut a6, mut a5) = ([0.0; RULES6], [0.0; RULES5]);
        r.write_theta(&mut a6, &mut a5);
        assert_eq!((a6, a5), (t6, t5));
    }
}

#[test]
fn g_hat_matches_explicit_sums() {
    let (t6, t5) = varied();
    let mut r = RuleBase::from_theta(&t6, &t5);
    let g = r.evaluate(&FuzzySets::default(), &POINTS[1]);
    let e6: f64 = (0..RULES6).map(|l| t6[l] * r.xi6(l)).sum();
    let e5: f64 = (0..RULES5).map(|l| t5[l] * r.xi5()[l]).sum();
    assert!((g[0] - e6).abs() < 1e-13 && (g[1] - e5).abs() < 1e-13);
    // A constant theta gives that constant (the basis is a partition of unity).
    let mut c = RuleBase::new(0.01);
    let g = c.evaluate(&FuzzySets::default(), &POINTS[1]);
    assert!((g[0] - 0.01).abs() < 1e-15 && (g[1] - 0.01).abs() < 1e-15);
}

/// Every path gives the same bits: g_hat and the parameters after many samples, from
/// parameters that differ per rule, with steps driven both ways.
#[test]
fn every_path_gives_the_same_bits() {
    let sets = FuzzySets::default();
    let (t6, t5) = varied();
    // Each path the host has, and the plain lanes.
    let paths: Vec<Option<Path>> = [Some(Path::Baseline), Some(Path::Avx2), None]
        .into_iter()
        .filter(|p| p.is_none_or(Path::available))
        .collect();
    let mut runs = paths
        .iter()
        .map(|_| RuleBase::from_theta(&t6, &t5))
        .collect::<Vec<_>>();
    for k in 0..200 {
        let q = k as f64 * 0.05;
        let inputs = [
            math::sin(q),
            math::cos(1.3 * q),
            q,
            0.5 * math::cos(q),
            -math::sin(0.7 * q),
            0.02 * math::sin(q),
        ];
        let gs: Vec<[f64; 2]> = runs
            .iter_mut()
            .zip(&paths)
            .map(|(r, p)| match p {
                Some(p) => r.evaluate_on(*p, &sets, &inputs),
                None => r.evaluate_with(&sets, &inputs, simd::pass_plain),
            })
            .collect();
        for g in &gs {
            assert_eq!(
                g.map(f64::to_bits),
                gs[0].map(f64::to_bits),
                "g_hat at sample {k}"
            );
        }
        for r in &mut runs {
            r.schedule(
                Law::Eq19,
                1e-3,
                [0.5, 0.7],
                [0.1, 0.2],
                [inputs[3], inputs[4]],
            );
        }
    }
    let written: Vec<_> = runs
        .iter()
        .map(|r| {
            let (mut a, mut b) = ([0.0; RULES6], [0.0; RULES5]);
            r.write_theta(&mut a, &mut b);
            (a.map(f64::to_bits), b.map(f64::to_bits))
        })
        .collect();
    assert!(written.iter().all(|w| *w == written[0]));
    eprintln!("paths compared: {paths:?}");
}

#[test]
fn the_bound_covers_every_parameter_and_a_nan_is_never_within() {
    let (t6, t5) = varied();
    let mut r = RuleBase::from_theta(&t6, &t5);
    let sets = FuzzySets::default();
    for k in 0..500 {
        r.evaluate(&sets, &POINTS[k % 4]);
        r.schedule(Law::Eq19, 1e-3, [0.5; 2], [0.1; 2], [3.0, -2.0]);
        assert!(r.max_abs() <= r.bound, "sample {k}");
    }
    assert!(r.within(1.0 + 1e-9) && !r.within(0.5));
    r.schedule(Law::Eq19, 1e-3, [0.5; 2], [0.1; 2], [f64::NAN, 0.0]);
    assert!(!r.within(1e9));
}
