//! The closed loop of section V as an FMI master wires it: zero-order hold both ways, one
//! communication step h. At each communication point the controller's voltages are computed
//! from the plant's pose at that same point (direct feedthrough), then both advance by h.

use crate::controller::{Controller, ControllerParams, Evaluation, ObserverKind, SlidingSurface};
use crate::params::ParamError;
use crate::plant::{Plant, PlantParams};

/// The three configurations of section V.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Configuration {
    /// ITSMC (29) with the adaptive fuzzy observer (10).
    Proposed,
    /// Comparison 1: the conventional integral sliding surface.
    Ism,
    /// Comparison 2: the high-gain observer.
    Hgo,
}

impl Configuration {
    pub const ALL: [Configuration; 3] = [Self::Proposed, Self::Ism, Self::Hgo];

    pub fn name(self) -> &'static str {
        match self {
            Self::Proposed => "proposed",
            Self::Ism => "ism",
            Self::Hgo => "hgo",
        }
    }

    /// The controller parameters of this configuration (section V defaults otherwise).
    pub fn controller(self) -> ControllerParams {
        let mut p = ControllerParams::default();
        match self {
            Self::Proposed => {}
            Self::Ism => p.sliding_surface = SlidingSurface::ConventionalIntegral,
            Self::Hgo => p.observer = ObserverKind::HighGain,
        }
        p
    }
}

/// One communication point of the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t: f64,
    /// Plant state [x, y, phi, v, omega].
    pub plant: [f64; 5],
    pub controller: Evaluation,
}

/// Runs the loop from t = 0 to `stop` with communication step `h`; samples every point,
/// including t = 0 and the last one.
pub fn run(
    plant: PlantParams,
    controller: ControllerParams,
    h: f64,
    stop: f64,
) -> Result<Vec<Sample>, ParamError> {
    let mut plant = Plant::new(plant, 0.0)?;
    let mut ctrl = Controller::new(controller, 0.0, plant.pose())?;
    let n = (stop / h).round() as usize;
    let mut out = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let pose = plant.pose();
        let ev = ctrl.evaluate(pose);
        let s = plant.state();
        out.push(Sample {
            t: k as f64 * h,
            plant: [s[0], s[1], s[2], s[3], s[4]],
            controller: ev,
        });
        if k == n {
            break;
        }
        ctrl.step(pose, h);
        plant.step(ev.u, h);
    }
    Ok(out)
}

/// Numbers the paper reports, and a few more, computed from a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// First time after which max_i |e_i| stays below 2.402e-2 (the paper's bound), if it does.
    pub settle_e_paper: Option<f64>,
    /// First time after which max_i |e_i| stays below 1e-2.
    pub settle_e_1e2: Option<f64>,
    /// First time after which max_i |e_theta_i| stays below 5.909e-4.
    pub settle_e_theta_paper: Option<f64>,
    /// max_i |e_theta_i| over [4.96 s, end].
    pub max_e_theta_after_4_96: f64,
    /// max_i |e_i| over the last 5 s.
    pub max_e_last5: f64,
    /// max_i |e_theta_i| over the last 5 s.
    pub max_e_theta_last5: f64,
    pub u1_range: [f64; 2],
    pub u2_range: [f64; 2],
    /// Largest change of u1 or u2 between consecutive samples after t = 1 s (chattering).
    pub max_u_jump_after_1s: f64,
    /// Mean of v_hat - v and omega_hat - omega over the last 5 s (observer bias).
    pub bias_v: f64,
    pub bias_omega: f64,
    /// True when every recorded signal is finite.
    pub all_finite: bool,
}

/// First time after which `value(sample) <= bound` holds to the end.
pub fn settling_time(
    samples: &[Sample],
    bound: f64,
    value: impl Fn(&Sample) -> f64,
) -> Option<f64> {
    match samples.iter().rposition(|s| value(s) > bound) {
        None => samples.first().map(|s| s.t),
        Some(i) if i + 1 < samples.len() => Some(samples[i + 1].t),
        Some(_) => None,
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

impl Metrics {
    pub fn of(samples: &[Sample]) -> Self {
        let end = samples.last().map_or(0.0, |s| s.t);
        let e = |s: &Sample| max_abs(&s.controller.e);
        let eth = |s: &Sample| max_abs(&s.controller.e_theta);
        let over = |from: f64, f: &dyn Fn(&Sample) -> f64| {
            samples
                .iter()
                .filter(|s| s.t >= from - 1e-12)
                .map(f)
                .fold(0.0, f64::max)
        };
        let range = |i: usize| {
            samples
                .iter()
                .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], s| {
                    [lo.min(s.controller.u[i]), hi.max(s.controller.u[i])]
                })
        };
        let jump = samples
            .windows(2)
            .filter(|w| w[0].t >= 1.0)
            .map(|w| {
                max_abs(&[
                    w[1].controller.u[0] - w[0].controller.u[0],
                    w[1].controller.u[1] - w[0].controller.u[1],
                ])
            })
            .fold(0.0, f64::max);
        let tail: Vec<&Sample> = samples
            .iter()
            .filter(|s| s.t >= end - 5.0 - 1e-12)
            .collect();
        let mean = |f: &dyn Fn(&Sample) -> f64| {
            tail.iter().map(|s| f(s)).sum::<f64>() / tail.len().max(1) as f64
        };
        let all_finite = samples.iter().all(|s| {
            let c = &s.controller;
            s.plant
                .iter()
                .chain(&c.u)
                .chain(&c.pose_r)
                .chain(&c.estimate)
                .chain(&c.e)
                .chain(&c.e_theta)
                .chain(&c.s)
                .chain(&c.vel_c)
                .all(|v| v.is_finite())
        });
        Self {
            settle_e_paper: settling_time(samples, 2.402e-2, e),
            settle_e_1e2: settling_time(samples, 1e-2, e),
            settle_e_theta_paper: settling_time(samples, 5.909e-4, eth),
            max_e_theta_after_4_96: over(4.96, &eth),
            max_e_last5: over(end - 5.0, &e),
            max_e_theta_last5: over(end - 5.0, &eth),
            u1_range: range(0),
            u2_range: range(1),
            max_u_jump_after_1s: jump,
            bias_v: mean(&|s| s.controller.estimate[3] - s.plant[3]),
            bias_omega: mean(&|s| s.controller.estimate[4] - s.plant[4]),
            all_finite,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settling_time_is_first_time_of_staying_inside() {
        let mk = |t: f64, e: f64| Sample {
            t,
            plant: [0.0; 5],
            controller: Evaluation {
                e: [e, 0.0, 0.0],
                ..Default::default()
            },
        };
        let s = [
            mk(0.0, 1.0),
            mk(1.0, 0.1),
            mk(2.0, 1.0),
            mk(3.0, 0.1),
            mk(4.0, 0.0),
        ];
        assert_eq!(
            settling_time(&s, 0.5, |s| s.controller.e[0].abs()),
            Some(3.0)
        );
        assert_eq!(
            settling_time(&s, 2.0, |s| s.controller.e[0].abs()),
            Some(0.0)
        );
        let s = [mk(0.0, 0.0), mk(1.0, 1.0)];
        assert_eq!(settling_time(&s, 0.5, |s| s.controller.e[0].abs()), None);
    }
}
