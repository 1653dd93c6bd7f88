//! The controller's update from one sample to the next: one forward-Euler step of the observer
//! (10) (or the high-gain observer), the adaptation law, the integral of (29), the adaptation
//! (33) or Remark 4, the filter (57) and the prefilter, with the undo of a step that diverges.

use super::{Controller, ObserverKind, OutputTiming, RobustTerm, Sample};
use crate::controller_params::Adaptation;
use crate::controller_state::Evaluation;
use crate::fuzzy::Law;

/// The time derivatives of the controller's states at one evaluation (only those of the
/// observer in use are set), and the adaptation law of its fuzzy parameters with the signals
/// that drive it.
#[derive(Debug, Clone, Copy)]
pub(super) struct Rates {
    pub pose_hat: [f64; 3],
    pub z: [f64; 2],
    pub hgo_p: [f64; 3],
    pub hgo_q: [f64; 3],
    pub integral: [f64; 2],
    pub d2_hat: [f64; 2],
    pub filt: [f64; 2],
    pub law: Law,
    pub drive: [f64; 2],
}

impl Default for Rates {
    fn default() -> Self {
        Self {
            pose_hat: [0.0; 3],
            z: [0.0; 2],
            hgo_p: [0.0; 3],
            hgo_q: [0.0; 3],
            integral: [0.0; 2],
            d2_hat: [0.0; 2],
            filt: [0.0; 2],
            law: Law::Eq19,
            drive: [0.0; 2],
        }
    }
}
use crate::sign;

impl Controller {
    /// What the controller shows at the present communication point, the measurement `pose`
    /// set there: the evaluation (voltages (34) and every diagnostic) and d2hat_i (33). With
    /// `output_timing` = 1 the evaluation for `pose`; with 2 the one made in the last step (from
    /// the pose at its start), with the reference pose (13) of the present instant. Reading
    /// changes nothing that a later step or output uses: the cache it fills holds the same
    /// evaluation a step would compute, and the fuzzy parameters it brings up to date keep their
    /// values.
    /// The continuous-time controller shows the evaluation for `pose`.
    pub fn outputs(&mut self, pose: [f64; 3]) -> (Evaluation, [f64; 2]) {
        match self.p.output_timing {
            _ if self.continuous => (self.evaluate(pose), self.state.d2_hat),
            OutputTiming::Feedthrough => (self.evaluate(pose), self.state.d2_hat),
            OutputTiming::Delayed => {
                let mut ev = self.state.held;
                ev.pose_r = self.reference_pose();
                (ev, self.state.held_d2_hat)
            }
        }
    }

    /// One communication step from the master's time `t` by `h`, with the measurement `pose`
    /// set at `t`; the plant holds the voltages [`Controller::outputs`] showed at `t` over it.
    /// `output_timing` = 1: the observer integrates the voltages for `pose`; 2: it integrates
    /// the held voltages, and the evaluation for `pose` is held from `t + h` on. Nothing here
    /// depends on whether or how often the outputs were read. On `Err` (the step diverged) the
    /// controller is exactly as before the call.
    pub fn advance(&mut self, t: f64, pose: [f64; 3], h: f64) -> Result<(), &'static str> {
        match self.p.output_timing {
            OutputTiming::Feedthrough => self.try_step_applied(t, pose, h, None).map(drop),
            OutputTiming::Delayed => {
                let (u, d2_hat) = (self.state.held.u, self.state.d2_hat);
                let ev = self.try_step_applied(t, pose, h, Some(u))?;
                self.state.held = ev;
                self.state.held_d2_hat = d2_hat;
                Ok(())
            }
        }
    }

    /// One sample: evaluates at the current instant with the measurement `pose`, then advances
    /// every state by one forward-Euler step of length `h` (the voltages are held over it).
    /// Returns the evaluation the held voltages came from.
    pub fn step(&mut self, pose: [f64; 3], h: f64) -> Evaluation {
        self.step_applied(pose, h, None)
    }

    /// [`Controller::step_applied`] for a master stepping from its time `t`, undone if it leaves
    /// a state out of range: then `Err` with the reason [`Controller::health`] gives, and the
    /// controller exactly as it was before the call (the evaluation's pass over the rules may
    /// have applied the last sample's adaptation step, which changes how the parameters are
    /// stored, not their values).
    ///
    /// The step continues from the evaluation at the controller's own clock (which may differ
    /// from `t` in the last bits when the master computes its points as k h), and the clock
    /// then takes the master's `t + h`.
    fn try_step_applied(
        &mut self,
        t: f64,
        pose: [f64; 3],
        h: f64,
        applied: Option<[f64; 2]>,
    ) -> Result<Evaluation, &'static str> {
        let before = self.state;
        self.evaluate(pose);
        let mark = self
            .rules
            .mark()
            .expect("an evaluation leaves no step pending");
        let ev = self.step_applied(pose, h, applied);
        if let Err(why) = self.health() {
            self.state = before;
            self.rules.undo_schedule(mark);
            self.cache = None;
            return Err(why);
        }
        self.state.t = t + h;
        Ok(ev)
    }

    /// [`Controller::step`] when the plant holds other voltages over this step than the ones
    /// computed for `pose` (`output_timing` = 2: those of the last step): the observer (10)
    /// integrates the voltages `applied` = [u1, u2], i.e. U1 = u1 + u2, U2 = u1 - u2 by (34).
    /// `None`, or the voltages of `pose` themselves, is [`Controller::step`] exactly.
    fn step_applied(&mut self, pose: [f64; 3], h: f64, applied: Option<[f64; 2]>) -> Evaluation {
        let (ev, sample) = self.evaluated(pose);
        let big_u = match applied {
            Some(u) if u != ev.u => [u[0] + u[1], u[0] - u[1]],
            _ => ev.big_u,
        };
        let r = self.rates(&ev, &sample, big_u, self.sampled_s_dot(ev.s));
        let p = self.p;
        let st = &mut self.state;
        if let Some(f) = sample.prefiltered {
            st.pf_pose = f.pose;
            st.pf_rate = f.rate;
        }
        let euler = |x: &mut [f64], dx: &[f64]| x.iter_mut().zip(dx).for_each(|(x, d)| *x += h * d);
        match p.observer {
            ObserverKind::AdaptiveFuzzy => {
                euler(&mut st.pose_hat, &r.pose_hat);
                euler(&mut st.z, &r.z);
            }
            ObserverKind::HighGain => {
                euler(&mut st.hgo_p, &r.hgo_p);
                euler(&mut st.hgo_q, &r.hgo_q);
            }
        }
        // The adaptation law, with this sample's basis; the next evaluation applies it in its
        // pass over the rules.
        self.rules.schedule(r.law, h, p.mu, p.sigma, r.drive);
        euler(&mut st.integral, &r.integral);
        euler(&mut st.d2_hat, &r.d2_hat);
        euler(&mut st.filt, &r.filt);
        st.s_prev = ev.s;
        st.t_prev = st.t;
        st.t += h;
        self.cache = None;
        ev
    }

    /// Remark 4's s_i' for the sliding variables `s` of the present sample: the backward
    /// difference of s_i between the last two samples (0 at the first).
    pub(super) fn sampled_s_dot(&self, s: [f64; 2]) -> [f64; 2] {
        let dt = self.state.t - self.state.t_prev;
        [0, 1].map(|i| {
            if dt > 0.0 {
                (s[i] - self.state.s_prev[i]) / dt
            } else {
                0.0
            }
        })
    }

    /// The time derivatives of the observer, the integral of (29), d2hat_i and the filter (57)
    /// at the evaluation `ev` of `sample`, with the voltages `big_u` = [U1, U2] applied and
    /// `s_dot` the estimate of s_i' Remark 4 uses; and the adaptation law with what drives it.
    /// The Euler update of a sample and Model Exchange's derivatives both come from here.
    pub(super) fn rates(
        &self,
        ev: &Evaluation,
        sample: &Sample,
        big_u: [f64; 2],
        s_dot: [f64; 2],
    ) -> Rates {
        let p = &self.p;
        let d = p.robot.d;
        let [x, y, phi] = sample.pose;
        let (sp, cp) = sample.phi;
        let [xt, yt, pt] = ev.tilde;
        let [vh, wh] = [ev.estimate[3], ev.estimate[4]];
        let (s3, c3) = sample.e3;
        let st = &self.state;
        let mut r = Rates::default();
        match p.observer {
            ObserverKind::AdaptiveFuzzy => {
                // Eq. (10) with phi_1, phi_2 of (18).
                let phi1 = xt - (ev.e[0] + d - d * c3);
                let phi2 = yt * d + pt - s3 / p.kinematic.k3;
                r.pose_hat = [
                    vh * cp - wh * d * sp + p.l1 * xt * cp - p.l1 * yt * sp,
                    vh * sp + wh * d * cp + p.l1 * xt * sp + p.l1 * yt * cp,
                    wh + p.l1 * pt,
                ];
                r.z = [
                    ev.g_hat[0] + self.a11 * big_u[0] + p.l1 * p.l2 * xt + phi1,
                    ev.g_hat[1] + self.a21 * big_u[1] + p.l1 * p.l2 * pt + phi2,
                ];
            }
            ObserverKind::HighGain => {
                let eps = p.hgo_eps;
                for (c, meas) in [x, y, phi].into_iter().enumerate() {
                    let innov = meas - st.hgo_p[c];
                    r.hgo_p[c] = st.hgo_q[c] + 2.0 / eps * innov;
                    r.hgo_q[c] = innov / (eps * eps);
                }
            }
        }
        // Eq. (19) is driven by v_hat and omega_hat; the output-error law by x_tilde and
        // phi_tilde, the errors the observer (10) is corrected with.
        (r.law, r.drive) = match p.adaptation {
            Adaptation::PaperEq19 => (Law::Eq19, [vh, wh]),
            Adaptation::OutputError => (Law::SigmaModification, [xt, pt]),
        };
        for (i, s_dot) in s_dot.into_iter().enumerate() {
            // Integral of (29).
            r.integral[i] = ev.e_pow[i];
            // Adaptation (33) or Remark 4.
            let s = ev.s[i];
            r.d2_hat[i] = match p.robust_term {
                RobustTerm::Sign => p.varsigma[i] * s.abs(),
                RobustTerm::BoundaryLayer if st.d2_hat[i] > p.delta[i] => {
                    p.varsigma[i] * s.abs() * sign(s * s_dot)
                }
                RobustTerm::BoundaryLayer => p.varsigma[i] * p.delta[i],
            };
            // Filter (57).
            r.filt[i] = (ev.vel_c[i] - st.filt[i]) / p.alpha[i];
        }
        r
    }

    /// `Err` with a reason when a state is no longer finite or has left any physical range
    /// (|value| > 1e9): the loop has diverged.
    pub fn health(&self) -> Result<(), &'static str> {
        let s = &self.state;
        let small = [s.pose_hat, s.hgo_p, s.hgo_q, s.pf_pose, s.pf_rate]
            .iter()
            .flatten()
            .chain(&s.z)
            .chain(&s.integral)
            .chain(&s.d2_hat)
            .chain(&s.filt)
            .all(|v| v.abs() <= 1e9);
        if small && self.rules.within(1e9) {
            Ok(())
        } else {
            Err("a controller state is not finite or exceeds 1e9 in magnitude (the loop diverged)")
        }
    }
}
