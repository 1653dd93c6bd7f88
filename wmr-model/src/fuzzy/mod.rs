//! The fuzzy logic system (8)-(9) with singleton fuzzifier, product inference and centre-average
//! defuzzifier, on a full grid of three Gaussian sets per input.
//!
//! Eq. (8) divides a product of memberships by the sum of all such products. With an unbounded
//! input (phi_hat grows with time) every membership underflows and (8) becomes 0/0
//! (docs/paper-notes.md, item 6). On a full grid the denominator factorises,
//! sum_l prod_i mu_{i,l_i}(x_i) = prod_i sum_j mu_{i,j}(x_i), so each basis function is a product
//! of per-input normalised memberships. Those are computed as a softmax of the exponents, which
//! is exact and never underflows to 0/0.

use crate::math;
use fmu_decl::Declared;

mod simd;
pub use simd::Path;
use simd::{LANES, Pass, Step};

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
            .map(|c| math::exp(-0.5 * math::powi((x - c) / self.width, 2)))
    }

    /// mu_j(x) / sum_k mu_k(x), computed from the exponents relative to their maximum, so the
    /// largest term is exp(0) = 1 (set without calling `exp`) and the sum is at least 1.
    pub fn normalised(&self, x: f64) -> [f64; SETS] {
        let a = self
            .centres
            .map(|c| -0.5 * math::powi((x - c) / self.width, 2));
        let max = a[0].max(a[1]).max(a[2]);
        let e = a.map(|ai| if ai == max { 1.0 } else { math::exp(ai - max) });
        let inv = 1.0 / (e[0] + e[1] + e[2]);
        e.map(|ei| ei * inv)
    }
}

/// Rules of the first four inputs (3^4): the basis of the five-input system is
/// xi_2[3 i + l5] = p4[i] n5[l5], with p4[i] the product of the first four inputs' memberships.
const RULES4: usize = 81;
/// RULES4 padded to whole chunks of lanes.
const PADDED: usize = RULES4.div_ceil(LANES) * LANES;
/// One value per rule of the first four inputs, padded with zeros.
type Block = [f64; PADDED];

/// The larger of `a` and `b`, or NaN if either is (`f64::max` would drop a NaN).
fn max_or_nan(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// An adaptation law of the fuzzy parameters, by what drives it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Law {
    /// theta' = mu y (xi - sigma sign(y) theta), eq. (19), driven by a velocity estimate y.
    Eq19,
    /// theta' = mu (xi e - sigma theta), driven by an output error e, with sigma-modification.
    SigmaModification,
}

/// The adaptation `law` as theta' = gain xi - decay theta: (decay, gain), with gain = mu y and
/// decay = gain sigma sign(y) (eq. 19) or mu sigma (sigma-modification).
fn rate_terms(law: Law, mu: f64, sigma: f64, y: f64) -> (f64, f64) {
    let gain = mu * y;
    let decay = match law {
        Law::Eq19 => gain * sigma * crate::sign(y),
        Law::SigmaModification => mu * sigma,
    };
    (decay, gain)
}

/// One pending forward-Euler step of the adaptation law for one fuzzy system over h, as
/// theta <- theta keep + gain xi: keep = 1 - h decay, gain = h gain of [`rate_terms`].
fn update(law: Law, h: f64, mu: f64, sigma: f64, y: f64) -> (f64, f64) {
    let (decay, gain) = rate_terms(law, mu, sigma, y);
    (1.0 - h * decay, h * gain)
}

/// The two fuzzy systems of (12): the parameters theta_1 (729 rules) and theta_2 (243 rules),
/// the basis of the last evaluation, and the adaptation step (19) not yet applied.
///
/// Rule order (the paper's, and that of [`RuleBase::write_theta`]): l = (((l1 3 + l2) 3 + l3)
/// 3 + l4) 3 + l5 for the five-input system, and 3 l + l6 for the six-input one. The basis is
/// kept as its factors: p4 (the products of the first four inputs' memberships, 81 values),
/// n5 and n6, so xi_2[3 i + l5] = p4[i] n5[l5] and xi_1[3 (3 i + l5) + l6] = xi_2[3 i + l5] n6[l6].
/// The parameters are kept in blocks by (l6, l5) of 81 values over i, so every block and p4 are
/// contiguous streams for wide vector units.
///
/// One sample makes one pass over the rules: [`RuleBase::evaluate`] applies the adaptation
/// step scheduled by the last sample ([`RuleBase::schedule`], with that sample's basis) while
/// it forms the new basis and its dot products g_hat = theta' xi (9).
#[derive(Debug, Clone, Copy)]
pub struct RuleBase {
    /// theta_1 at rule 3 (3 i + l5) + l6 is theta1[l6][l5][i].
    theta1: [[Block; SETS]; SETS],
    /// theta_2 at rule 3 i + l5 is theta2[l5][i].
    theta2: [Block; SETS],
    p4: Block,
    n5: [f64; SETS],
    n6: [f64; SETS],
    pending: Option<Step>,
    /// An upper bound of |theta| over both systems (the health check reads it instead of the
    /// 972 values; see [`RuleBase::within`]).
    bound: f64,
}

/// A rule base's state before [`RuleBase::schedule`] ([`RuleBase::mark`]).
#[derive(Debug, Clone, Copy)]
pub struct Mark {
    bound: f64,
}

impl PartialEq for RuleBase {
    /// The same parameters (with any pending step applied): the basis is scratch.
    fn eq(&self, other: &Self) -> bool {
        let (mut a1, mut a2) = ([0.0; RULES6], [0.0; RULES5]);
        let (mut b1, mut b2) = ([0.0; RULES6], [0.0; RULES5]);
        self.write_theta(&mut a1, &mut a2);
        other.write_theta(&mut b1, &mut b2);
        a1 == b1 && a2 == b2
    }
}

impl RuleBase {
    /// Every parameter theta0 (section V), no basis yet.
    pub fn new(theta0: f64) -> Self {
        let mut block = [0.0; PADDED];
        block[..RULES4].fill(theta0);
        Self {
            theta1: [[block; SETS]; SETS],
            theta2: [block; SETS],
            p4: [0.0; PADDED],
            n5: [0.0; SETS],
            n6: [0.0; SETS],
            pending: None,
            bound: theta0.abs(),
        }
    }

    /// The parameters from theta_1 and theta_2 in rule order (as [`RuleBase::write_theta`]
    /// writes them).
    pub fn from_theta(theta1: &[f64; RULES6], theta2: &[f64; RULES5]) -> Self {
        let mut r = Self::new(0.0);
        for i in 0..RULES4 {
            for l5 in 0..SETS {
                let j = SETS * i + l5;
                for l6 in 0..SETS {
                    r.theta1[l6][l5][i] = theta1[SETS * j + l6];
                }
                r.theta2[l5][i] = theta2[j];
            }
        }
        r.bound = theta1
            .iter()
            .chain(theta2)
            .fold(0.0, |m, t| max_or_nan(m, t.abs()));
        r
    }

    /// theta_1 and theta_2 in rule order, with the pending adaptation step applied (the same
    /// arithmetic as the next evaluation applies it, so the values are those it will use).
    pub fn write_theta(&self, theta1: &mut [f64; RULES6], theta2: &mut [f64; RULES5]) {
        for i in 0..RULES4 {
            for l5 in 0..SETS {
                let j = SETS * i + l5;
                let xi = self.p4[i] * self.n5[l5];
                for l6 in 0..SETS {
                    let t = self.theta1[l6][l5][i];
                    theta1[SETS * j + l6] = match self.pending {
                        Some(s) => t * s.keep[0] + s.gain[0] * (xi * self.n6[l6]),
                        None => t,
                    };
                }
                let t = self.theta2[l5][i];
                theta2[j] = match self.pending {
                    Some(s) => t * s.keep[1] + s.gain[1] * xi,
                    None => t,
                };
            }
        }
    }

    /// theta_1' and theta_2' of the adaptation `law` driven by `y`, in rule order, at the basis
    /// of the last evaluation (the continuous-time form of [`RuleBase::schedule`]; no step may
    /// be pending, as after an evaluation).
    pub fn write_rates(
        &self,
        law: Law,
        (mu, sigma, y): ([f64; 2], [f64; 2], [f64; 2]),
        rate1: &mut [f64; RULES6],
        rate2: &mut [f64; RULES5],
    ) {
        debug_assert!(
            self.pending.is_none(),
            "rates are taken after an evaluation"
        );
        let [(d1, g1), (d2, g2)] = [0, 1].map(|i| rate_terms(law, mu[i], sigma[i], y[i]));
        for i in 0..RULES4 {
            for l5 in 0..SETS {
                let j = SETS * i + l5;
                let xi = self.p4[i] * self.n5[l5];
                for l6 in 0..SETS {
                    rate1[SETS * j + l6] = g1 * (xi * self.n6[l6]) - d1 * self.theta1[l6][l5][i];
                }
                rate2[j] = g2 * xi - d2 * self.theta2[l5][i];
            }
        }
    }

    /// The largest |theta| (the pending step applied); NaN if a parameter is NaN.
    pub fn max_abs(&self) -> f64 {
        let (mut t1, mut t2) = ([0.0; RULES6], [0.0; RULES5]);
        self.write_theta(&mut t1, &mut t2);
        t1.iter()
            .chain(&t2)
            .fold(0.0, |m, t| max_or_nan(m, t.abs()))
    }

    /// Whether every |theta| <= `limit` (and none is NaN). Reads the bound kept by
    /// [`RuleBase::schedule`]; only when it exceeds `limit` are the values themselves checked.
    pub fn within(&self, limit: f64) -> bool {
        self.bound <= limit || self.max_abs() <= limit
    }

    /// xi_2 of the last evaluation, in rule order.
    pub fn xi5(&self) -> [f64; RULES5] {
        std::array::from_fn(|j| self.p4[j / SETS] * self.n5[j % SETS])
    }

    /// xi_1 at rule l of the 6-input system, for the last evaluation.
    pub fn xi6(&self, l: usize) -> f64 {
        let j = l / SETS;
        self.p4[j / SETS] * self.n5[j % SETS] * self.n6[l % SETS]
    }

    /// What [`RuleBase::schedule`] changes, to undo it with [`RuleBase::undo_schedule`]; `None`
    /// while a step is pending (a schedule would apply it first, which cannot be undone this way).
    pub fn mark(&self) -> Option<Mark> {
        self.pending.is_none().then_some(Mark { bound: self.bound })
    }

    /// Back to the `mark`: the scheduled step dropped, the bound as it was.
    pub fn undo_schedule(&mut self, mark: Mark) {
        self.pending = None;
        self.bound = mark.bound;
    }

    /// Schedules one forward-Euler step of the adaptation `law` over h, driven by `y` (for
    /// eq. 19 [v_hat, omega_hat]), with the basis of the last evaluation as xi; it is applied
    /// by the next evaluation (or by [`RuleBase::write_theta`]).
    pub fn schedule(&mut self, law: Law, h: f64, mu: [f64; 2], sigma: [f64; 2], y: [f64; 2]) {
        if self.pending.is_some() {
            // Two steps with no evaluation between them: apply the first before the second.
            let (mut t1, mut t2) = ([0.0; RULES6], [0.0; RULES5]);
            self.write_theta(&mut t1, &mut t2);
            let basis = (self.p4, self.n5, self.n6);
            *self = Self::from_theta(&t1, &t2);
            (self.p4, self.n5, self.n6) = basis;
        }
        let [(k1, g1), (k2, g2)] = [0, 1].map(|i| update(law, h, mu[i], sigma[i], y[i]));
        // |theta keep + gain xi| <= |theta| |keep| + |gain|, since 0 <= xi <= 1; the factor
        // covers the roundings of both expressions. A NaN makes the bound NaN (f64::max would
        // drop it), so the check looks at the values.
        let grown = [(k1, g1), (k2, g2)].iter().fold(0.0, |b, (k, g)| {
            max_or_nan(b, self.bound * k.abs() + g.abs())
        });
        self.bound = grown * (1.0 + 1e-14);
        self.pending = Some(Step {
            keep: [k1, k2],
            gain: [g1, g2],
        });
    }

    /// The basis at `inputs` = [x1..x6] (section V: x_hat, y_hat, phi_hat, v_hat, omega_hat,
    /// y_tilde; xi_2 uses the first five), the pending adaptation step applied, and
    /// [g_hat_1, g_hat_2] = [theta_1' xi_1, theta_2' xi_2] (eq. 9, 12), on the detected path.
    pub fn evaluate(&mut self, sets: &FuzzySets, inputs: &[f64; 6]) -> [f64; 2] {
        self.evaluate_on(Path::detected(), sets, inputs)
    }

    /// [`RuleBase::evaluate`] on the given path (the baseline path if the host lacks it).
    pub fn evaluate_on(&mut self, path: Path, sets: &FuzzySets, inputs: &[f64; 6]) -> [f64; 2] {
        self.evaluate_with(sets, inputs, |p, step| simd::pass(path, p, step))
    }

    fn evaluate_with(
        &mut self,
        sets: &FuzzySets,
        inputs: &[f64; 6],
        pass: impl FnOnce(Pass, Option<Step>) -> [f64; 4],
    ) -> [f64; 2] {
        // p4 at the new point, expanded from the front input on, so each value is
        // ((n1 n2) n3) n4 (and xi_2 = p4 n5, in the pass).
        let mut p4 = [0.0; PADDED];
        p4[0] = 1.0;
        let mut len = 1;
        for &x in &inputs[..4] {
            let n = sets.normalised(x);
            for idx in (0..len).rev() {
                let b = p4[idx];
                for j in (0..SETS).rev() {
                    p4[idx * SETS + j] = b * n[j];
                }
            }
            len *= SETS;
        }
        let n5 = sets.normalised(inputs[4]);
        let n6 = sets.normalised(inputs[5]);
        let rules = Pass {
            theta1: &mut self.theta1,
            theta2: &mut self.theta2,
            old: (&self.p4, self.n5, self.n6),
            new: (&p4, n5),
        };
        let sums = pass(rules, self.pending.take());
        (self.p4, self.n5, self.n6) = (p4, n5, n6);
        [n6[0] * sums[0] + n6[1] * sums[1] + n6[2] * sums[2], sums[3]]
    }
}

#[cfg(test)]
mod tests;
