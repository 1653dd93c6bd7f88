//! The controller's measurement prefilter (not in the paper): a critically damped alpha-beta
//! (g-h) tracking filter on each measured coordinate x, y, phi, run once per sample before the
//! controller uses the pose (docs/paper-notes.md, "A prefilter for a noisy pose").
//!
//! Per coordinate, with the filtered value p and rate q of the last sample and the time dt since
//! it: the prediction p- = p + dt q, the innovation r = c - p- of the measurement c, then
//! p+ = p- + g r, q+ = q + (h_gain / dt) r, with the critically damped gains
//! g = 1 - theta^2, h_gain = (1 - theta)^2, theta = exp(-omega dt) (both poles of the error
//! dynamics at theta, inside the unit circle at any dt: stable at every step). It follows a
//! ramp (phi on a circle, a straight run) without steady-state lag; a constant acceleration a
//! lags by a / omega^2 in the continuous limit p' = q + 2 omega r, q' = omega^2 r.

use crate::math;

/// One sample of the filter: the filtered pose handed to the controller, and what its state
/// becomes when the sample is committed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// p+, the pose the controller uses at this sample.
    pub pose: [f64; 3],
    /// q+, the rate estimate after this sample.
    pub rate: [f64; 3],
}

/// Gains (g, h_gain / dt) for bandwidth `omega` [rad/s] over `dt` [s]; (0, 0) when dt = 0
/// (the first sample: the filter state is the initial measurement).
fn gains(omega: f64, dt: f64) -> (f64, f64) {
    if dt <= 0.0 {
        return (0.0, 0.0);
    }
    let theta = math::exp(-omega * dt);
    let one_minus = 1.0 - theta;
    (one_minus * (1.0 + theta), one_minus * one_minus / dt)
}

/// The filter's sample for the measurement `meas`, from its state (`pose`, `rate`) `dt` seconds
/// after the last sample.
pub fn sample(omega: f64, dt: f64, pose: [f64; 3], rate: [f64; 3], meas: [f64; 3]) -> Sample {
    let (g, k) = gains(omega, dt);
    let mut out = Sample { pose, rate };
    for c in 0..3 {
        let predicted = pose[c] + dt * rate[c];
        let r = meas[c] - predicted;
        out.pose[c] = predicted + g * r;
        out.rate[c] = rate[c] + k * r;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs the filter over `n` samples of `f` at step `h` from rest at f(0).
    fn run(omega: f64, h: f64, n: usize, f: impl Fn(f64) -> [f64; 3]) -> Sample {
        let mut s = Sample {
            pose: f(0.0),
            rate: [0.0; 3],
        };
        for k in 1..=n {
            s = sample(omega, h, s.pose, s.rate, f(k as f64 * h));
        }
        s
    }

    #[test]
    fn follows_a_ramp_without_lag() {
        let ramp = |t: f64| [0.5 * t, -0.2 * t + 1.0, t];
        let s = run(20.0, 1e-3, 3000, ramp);
        let want = ramp(3.0);
        for (got, want) in s.pose.iter().zip(want) {
            assert!((got - want).abs() < 1e-9, "{:?}", s.pose);
        }
        assert!((s.rate[0] - 0.5).abs() < 1e-9 && (s.rate[2] - 1.0).abs() < 1e-9);
    }

    #[test]
    fn lags_a_constant_acceleration_by_a_over_omega_squared() {
        let (a, omega) = (0.5, 20.0);
        let s = run(omega, 1e-4, 20_000, |t| [0.5 * a * t * t, 0.0, 0.0]);
        let lag = 0.5 * a * math::powi(2.0_f64, 2) - s.pose[0];
        let want = a / (omega * omega);
        assert!((lag - want).abs() < 0.02 * want, "lag {lag}, want {want}");
    }

    #[test]
    fn passes_a_fraction_g_of_a_measurement_step() {
        let (omega, h) = (20.0, 1e-3);
        let s = sample(omega, h, [0.0; 3], [0.0; 3], [1.0, 0.0, 0.0]);
        let theta = math::exp(-omega * h);
        assert!((s.pose[0] - (1.0 - theta * theta)).abs() < 1e-15);
        assert!(s.pose[0] < 0.04);
        // The first sample (dt = 0) keeps the state.
        let first = sample(omega, 0.0, [1.0, 2.0, 3.0], [0.0; 3], [9.0; 3]);
        assert_eq!(first.pose, [1.0, 2.0, 3.0]);
        assert_eq!(first.rate, [0.0; 3]);
    }

    #[test]
    fn settles_at_any_step() {
        // Both poles at theta = exp(-omega h) < 1: a step of the measurement settles even where
        // a forward-Euler filter of the same bandwidth (stable only for h < 2 / omega) diverges.
        for h in [1e-3, 1e-2, 0.1, 1.0] {
            let mut s = Sample {
                pose: [0.0; 3],
                rate: [0.0; 3],
            };
            for _ in 0..5000 {
                s = sample(20.0, h, s.pose, s.rate, [1.0; 3]);
            }
            assert!(
                (s.pose[0] - 1.0).abs() < 1e-9 && s.rate[0].abs() < 1e-9,
                "h = {h}: {s:?}"
            );
        }
    }
}
