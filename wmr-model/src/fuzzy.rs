//! The fuzzy logic system (8)-(9) with singleton fuzzifier, product inference and centre-average
//! defuzzifier, on a full grid of three Gaussian sets per input.
//!
//! Eq. (8) divides a product of memberships by the sum of all such products. With an unbounded
//! input (phi_hat grows with time) every membership underflows and (8) becomes 0/0
//! (docs/paper-notes.md, item 6). On a full grid the denominator factorises,
//! sum_l prod_i mu_{i,l_i}(x_i) = prod_i sum_j mu_{i,j}(x_i), so each basis function is a product
//! of per-input normalised memberships. Those are computed as a softmax of the exponents, which
//! is exact and never underflows to 0/0.

use fmu_decl::Declared;

/// Fuzzy sets per input.
pub const SETS: usize = 3;
/// Rules of the 5-input system g2 (3^5).
pub const RULES5: usize = 243;
/// Rules of the 6-input system g1 (3^6).
pub const RULES6: usize = 729;

/// Gaussian membership functions mu_j(x) = exp(-((x - c_j) / width)^2 / 2) of section V
/// (centres -1.25, 0, 1.25 and width 0.6).
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct FuzzySets {
    #[var(name = "fuzzy_c1", start = -1.25, description = "Centre of the first Gaussian fuzzy set (section V)")]
    #[var(
        name = "fuzzy_c2",
        start = 0.0,
        description = "Centre of the second Gaussian fuzzy set (section V)"
    )]
    #[var(
        name = "fuzzy_c3",
        start = 1.25,
        description = "Centre of the third Gaussian fuzzy set (section V)"
    )]
    pub centres: [f64; SETS],
    /// Width of the Gaussian fuzzy sets (section V)
    #[var(name = "fuzzy_width", start = 0.6, min = crate::params::POSITIVE)]
    pub width: f64,
}

impl FuzzySets {
    /// The raw memberships mu_j(x) (they underflow for large |x|; used by tests and docs).
    pub fn memberships(&self, x: f64) -> [f64; SETS] {
        self.centres
            .map(|c| (-0.5 * ((x - c) / self.width).powi(2)).exp())
    }

    /// mu_j(x) / sum_k mu_k(x), computed from the exponents relative to their maximum, so the
    /// largest term is exp(0) = 1 and the sum is at least 1.
    pub fn normalised(&self, x: f64) -> [f64; SETS] {
        let a = self.centres.map(|c| -0.5 * ((x - c) / self.width).powi(2));
        let max = a[0].max(a[1]).max(a[2]);
        let e = a.map(|ai| (ai - max).exp());
        let inv = 1.0 / (e[0] + e[1] + e[2]);
        e.map(|ei| ei * inv)
    }
}

/// The basis vectors xi_2 (5 inputs, 243 rules) and xi_1 (6 inputs, 729 rules) of eq. (9) at one
/// input point. The 6-input basis is xi_1[3 j + k] = xi_2[j] n6[k]: both share the product chain
/// of the first five inputs (rule index l = (((l1 3 + l2) 3 + l3) 3 + l4) 3 + l5, then l6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Basis {
    pub xi5: [f64; RULES5],
    pub n6: [f64; SETS],
}

impl Default for Basis {
    fn default() -> Self {
        Self {
            xi5: [0.0; RULES5],
            n6: [0.0; SETS],
        }
    }
}

impl Basis {
    /// Evaluates the basis at `inputs` = [x1..x6] (section V: x_hat, y_hat, phi_hat, v_hat,
    /// omega_hat, y_tilde); the 5-input basis uses the first five.
    pub fn evaluate(&mut self, sets: &FuzzySets, inputs: &[f64; 6]) {
        self.xi5[0] = 1.0;
        let mut len = 1;
        for &x in &inputs[..5] {
            let n = sets.normalised(x);
            // Expand in place, from the end, so no entry is overwritten before it is read.
            for idx in (0..len).rev() {
                let b = self.xi5[idx];
                for j in (0..SETS).rev() {
                    self.xi5[idx * SETS + j] = b * n[j];
                }
            }
            len *= SETS;
        }
        self.n6 = sets.normalised(inputs[5]);
    }

    /// xi_1 at rule l of the 6-input system.
    #[inline]
    pub fn xi6(&self, l: usize) -> f64 {
        self.xi5[l / SETS] * self.n6[l % SETS]
    }

    /// theta^T xi_2, eq. (9) for the 5-input system.
    pub fn dot5(&self, theta: &[f64; RULES5]) -> f64 {
        theta.iter().zip(&self.xi5).map(|(t, x)| t * x).sum()
    }

    /// theta^T xi_1, eq. (9) for the 6-input system.
    pub fn dot6(&self, theta: &[f64; RULES6]) -> f64 {
        let [n0, n1, n2] = self.n6;
        theta
            .chunks_exact(SETS)
            .zip(&self.xi5)
            .map(|(t, x)| x * (t[0] * n0 + t[1] * n1 + t[2] * n2))
            .sum()
    }
}

/// One forward-Euler step of the adaptation law (19) for one fuzzy system:
/// theta' = mu y (xi - sigma sign(y) theta), with y the velocity estimate that drives it.
/// Written as theta <- theta (1 - h mu y sigma sign(y)) + h mu y xi.
#[inline]
fn adapt(theta: &mut [f64], xi: impl Iterator<Item = f64>, h: f64, mu: f64, sigma: f64, y: f64) {
    let gain = h * mu * y;
    let keep = 1.0 - gain * sigma * crate::sign(y);
    for (th, x) in theta.iter_mut().zip(xi) {
        *th = *th * keep + gain * x;
    }
}

impl Basis {
    /// Adaptation (19) of theta_1 (729 rules) with this basis as xi_1.
    pub fn adapt6(&self, theta: &mut [f64; RULES6], h: f64, mu: f64, sigma: f64, y: f64) {
        let [n0, n1, n2] = self.n6;
        let xi = self.xi5.iter().flat_map(|x| [x * n0, x * n1, x * n2]);
        adapt(theta, xi, h, mu, sigma, y);
    }

    /// Adaptation (19) of theta_2 (243 rules) with this basis as xi_2.
    pub fn adapt5(&self, theta: &mut [f64; RULES5], h: f64, mu: f64, sigma: f64, y: f64) {
        adapt(theta, self.xi5.iter().copied(), h, mu, sigma, y);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn basis_equals_literal_eq8_and_sums_to_one() {
        let sets = FuzzySets::default();
        let mut b = Basis::default();
        for p in POINTS {
            b.evaluate(&sets, &p);
            let lit6 = literal_basis(&sets, &p, RULES6);
            let lit5 = literal_basis(&sets, &p[..5], RULES5);
            for (l, lit) in lit6.iter().enumerate() {
                assert!((b.xi6(l) - lit).abs() < 1e-14, "xi1[{l}] at {p:?}");
            }
            for (l, lit) in lit5.iter().enumerate() {
                assert!((b.xi5[l] - lit).abs() < 1e-14, "xi2[{l}] at {p:?}");
            }
            let s6: f64 = (0..RULES6).map(|l| b.xi6(l)).sum();
            let s5: f64 = b.xi5.iter().sum();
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
        let mut b = Basis::default();
        b.evaluate(&sets, &p);
        let s6: f64 = (0..RULES6).map(|l| b.xi6(l)).sum();
        assert!((s6 - 1.0).abs() < 1e-12);
        assert!(b.xi5.iter().all(|x| x.is_finite() && *x >= 0.0));
    }

    #[test]
    fn adaptation_is_one_euler_step_of_eq19() {
        let sets = FuzzySets::default();
        let mut b = Basis::default();
        b.evaluate(&sets, &POINTS[2]);
        let (h, mu, sigma) = (1e-3, 0.5, 0.1);
        for y in [0.7, -0.3, 0.0] {
            let mut t6 = [0.01; RULES6];
            let mut t5 = [0.02; RULES5];
            b.adapt6(&mut t6, h, mu, sigma, y);
            b.adapt5(&mut t5, h, mu, sigma, y);
            let sgn = crate::sign(y);
            for (l, th) in t6.iter().enumerate() {
                let want = 0.01 + h * mu * y * (b.xi6(l) - sigma * sgn * 0.01);
                assert!((th - want).abs() < 1e-16, "theta1[{l}] for y = {y}");
            }
            for (l, (th, xi)) in t5.iter().zip(&b.xi5).enumerate() {
                let want = 0.02 + h * mu * y * (xi - sigma * sgn * 0.02);
                assert!((th - want).abs() < 1e-16, "theta2[{l}] for y = {y}");
            }
        }
    }

    #[test]
    fn dot_products_match_explicit_sums() {
        let sets = FuzzySets::default();
        let mut b = Basis::default();
        b.evaluate(&sets, &POINTS[1]);
        let mut theta6 = [0.0; RULES6];
        for (l, t) in theta6.iter_mut().enumerate() {
            *t = (l as f64 * 0.37).sin();
        }
        let mut theta5 = [0.0; RULES5];
        for (l, t) in theta5.iter_mut().enumerate() {
            *t = (l as f64 * 0.11).cos();
        }
        let e6: f64 = (0..RULES6).map(|l| theta6[l] * b.xi6(l)).sum();
        let e5: f64 = (0..RULES5).map(|l| theta5[l] * b.xi5[l]).sum();
        assert!((b.dot6(&theta6) - e6).abs() < 1e-13);
        assert!((b.dot5(&theta5) - e5).abs() < 1e-13);
        // A constant theta gives that constant (the basis is a partition of unity).
        assert!((b.dot6(&[0.01; RULES6]) - 0.01).abs() < 1e-15);
    }
}
