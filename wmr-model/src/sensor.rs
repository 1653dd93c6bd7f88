//! A pose sensor as a bench has one: white Gaussian noise, a resolution, a transport delay and
//! lost samples, on the true pose [x, y, phi]. Not in the paper; defaults make it an exact copy.
//!
//! The sensor samples at communication points. Point k draws its noise and its loss once (so
//! reading the output twice at a point gives the same value) from a SplitMix64 stream seeded by
//! `seed`: the measurement sequence depends only on the seed and the points. The sample of
//! point k is `quantize(pose_k + noise_k)`, or the previous sample if it is lost. The output at
//! point t is the newest sample taken at or before t - delay (the delay is realised in whole
//! communication steps); before the first such sample, the first sample.

use crate::math;
use fmu_decl::Declared;
use fmu_decl::state::StateVisitor;

use crate::params::{ParamError, check};

/// Sensor parameters (all off by default: the output equals the input).
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct SensorParams {
    /// Standard deviation of the white Gaussian noise on x and y
    #[var(unit = "m", start = 0.0, min = 0.0, variability = "tunable")]
    pub sigma_xy: f64,
    /// Standard deviation of the white Gaussian noise on phi
    #[var(unit = "rad", start = 0.0, min = 0.0, variability = "tunable")]
    pub sigma_phi: f64,
    /// Resolution of x and y (0 = none): the sample is rounded to a multiple of it
    #[var(unit = "m", start = 0.0, min = 0.0, variability = "tunable")]
    pub quantum_xy: f64,
    /// Resolution of phi (0 = none)
    #[var(unit = "rad", start = 0.0, min = 0.0, variability = "tunable")]
    pub quantum_phi: f64,
    /// Transport delay, realised in whole communication steps
    #[var(unit = "s", start = 0.0, min = 0.0, max = 1.0, variability = "tunable")]
    pub delay: f64,
    /// Probability that a sample is lost (the previous one is held)
    #[var(start = 0.0, min = 0.0, max = 1.0, variability = "tunable")]
    pub dropout: f64,
    /// Seed of the noise and loss sequence
    #[var(start = 1, min = 0)]
    pub seed: i32,
}

impl SensorParams {
    pub fn validate(&self) -> Result<(), ParamError> {
        let n = Self::NAMES;
        check::non_negative(n.sigma_xy, self.sigma_xy)?;
        check::non_negative(n.sigma_phi, self.sigma_phi)?;
        check::non_negative(n.quantum_xy, self.quantum_xy)?;
        check::non_negative(n.quantum_phi, self.quantum_phi)?;
        check::non_negative(n.delay, self.delay)?;
        check::non_negative(n.dropout, self.dropout)?;
        if self.dropout > 1.0 {
            return Err(ParamError::new(
                n.dropout,
                self.dropout,
                "must be a probability, <= 1",
            ));
        }
        Ok(())
    }
}

/// SplitMix64: one u64 of state, so an FMU state holds it exactly.
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) with 53 random bits.
fn uniform(state: &mut u64) -> f64 {
    (splitmix64(state) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal number (Box-Muller, one of the pair).
fn normal(state: &mut u64) -> f64 {
    let u1 = 1.0 - uniform(state); // (0, 1]
    let u2 = uniform(state);
    (-2.0 * math::ln(u1)).sqrt() * math::cos(std::f64::consts::TAU * u2)
}

fn quantize(x: f64, q: f64) -> f64 {
    if q > 0.0 { (x / q).round() * q } else { x }
}

/// The most samples the delay line keeps (a delay of 1 s at 1 ms steps is 1000).
pub const DELAY_SAMPLES: usize = 4096;

/// The sensor's dynamic state. `clone_from` reuses the delay line's memory, so the FMI layer's
/// rollback copy before each step allocates nothing.
#[derive(Debug, PartialEq)]
pub struct Sensor {
    p: SensorParams,
    rng: u64,
    /// The current point's time, noise and loss, drawn when the point began.
    t: f64,
    noise: [f64; 3],
    lost: bool,
    /// The sample of the previous point (held when a sample is lost).
    previous: [f64; 3],
    /// Delay line of (time, sample), oldest first, as a ring of fixed capacity.
    line: Vec<(f64, [f64; 3])>,
    head: usize,
    len: usize,
}

impl Clone for Sensor {
    fn clone(&self) -> Self {
        let mut s = Sensor {
            line: Vec::new(),
            ..*self
        };
        s.line.clone_from(&self.line);
        s
    }

    fn clone_from(&mut self, source: &Self) {
        let line = std::mem::take(&mut self.line);
        *self = Sensor { line, ..*source };
        self.line.clone_from(&source.line);
    }
}

impl Sensor {
    /// A sensor whose first point is `t0` with the true pose `pose` (it is held before the first
    /// sample when a lost sample has nothing to hold).
    pub fn new(p: SensorParams, t0: f64, pose: [f64; 3]) -> Result<Self, ParamError> {
        p.validate()?;
        check::finite("startTime", t0)?;
        let capacity = if p.delay > 0.0 { DELAY_SAMPLES } else { 1 };
        let mut s = Sensor {
            p,
            rng: p.seed as u64,
            t: t0,
            noise: [0.0; 3],
            lost: false,
            previous: pose,
            line: vec![(t0, pose); capacity],
            head: 0,
            len: 0,
        };
        s.begin_point(t0);
        s.lost = false; // the first sample always arrives
        Ok(s)
    }

    fn begin_point(&mut self, t: f64) {
        self.t = t;
        let p = &self.p;
        if p.sigma_xy > 0.0 || p.sigma_phi > 0.0 {
            let r = &mut self.rng;
            self.noise = [
                p.sigma_xy * normal(r),
                p.sigma_xy * normal(r),
                p.sigma_phi * normal(r),
            ];
        } else {
            // No noise drawn: none kept from a point before the noise was switched off.
            self.noise = [0.0; 3];
        }
        self.lost = p.dropout > 0.0 && uniform(&mut self.rng) < p.dropout;
    }

    /// The sample of the current point for the true pose `pose`.
    pub fn sample(&self, pose: [f64; 3]) -> [f64; 3] {
        if self.lost {
            return self.previous;
        }
        let q = [self.p.quantum_xy, self.p.quantum_xy, self.p.quantum_phi];
        std::array::from_fn(|i| quantize(pose[i] + self.noise[i], q[i]))
    }

    /// The measurement the sensor outputs at the current point for the true pose `pose`.
    pub fn output(&self, pose: [f64; 3]) -> [f64; 3] {
        if self.p.delay <= 0.0 {
            return self.sample(pose);
        }
        let due = self.t - self.p.delay + 1e-9 * (1.0 + self.t.abs());
        let cap = self.line.len();
        let mut out = if self.len == 0 {
            self.sample(pose)
        } else {
            self.line[self.head].1
        };
        for k in 0..self.len {
            let (ts, v) = self.line[(self.head + k) % cap];
            if ts <= due {
                out = v;
            } else {
                break;
            }
        }
        out
    }

    /// Ends the current point with the true pose `pose` (the last one set there) and begins the
    /// point `t_next`. Allocates nothing.
    pub fn step(&mut self, pose: [f64; 3], t_next: f64) {
        let v = self.sample(pose);
        if self.p.delay > 0.0 {
            let cap = self.line.len();
            if self.len == cap {
                self.head = (self.head + 1) % cap;
                self.len -= 1;
            }
            self.line[(self.head + self.len) % cap] = (self.t, v);
            self.len += 1;
            // Samples older than the one the delay needs are no longer read.
            let due = t_next - self.p.delay + 1e-9 * (1.0 + t_next.abs());
            while self.len > 1 && self.line[(self.head + 1) % cap].0 <= due {
                self.head = (self.head + 1) % cap;
                self.len -= 1;
            }
        }
        self.previous = v;
        self.begin_point(t_next);
    }

    pub fn params(&self) -> &SensorParams {
        &self.p
    }

    /// The parameters `p` from now on, validated as [`Sensor::new`] does: the resolution and
    /// the delay on the present point's output already, the noise and the loss from the next
    /// point (the present point's were drawn when it began). The seed stays the one the
    /// sensor was built with. A delay switched on starts an empty delay line (its room taken
    /// here, not in a step); switched off, the line is emptied. On an error nothing changes.
    pub fn retune(&mut self, p: SensorParams) -> Result<(), ParamError> {
        p.validate()?;
        if (p.delay > 0.0) != (self.p.delay > 0.0) {
            if p.delay > 0.0 && self.line.len() < DELAY_SAMPLES {
                self.line.resize(DELAY_SAMPLES, (self.t, self.previous));
            }
            (self.head, self.len) = (0, 0);
        }
        self.p = SensorParams {
            seed: self.p.seed,
            ..p
        };
        Ok(())
    }

    /// Every field of the dynamic state in one order, the delay line oldest first: FMU states
    /// save and restore the sensor through it (a restore needs a sensor built with the same
    /// parameters, whose delay line has the same room).
    pub fn visit_state(&mut self, v: &mut (impl StateVisitor + ?Sized)) {
        v.word("sensor RNG state", &mut self.rng);
        v.real("sensor point time", &mut self.t);
        v.reals("sensor noise", &mut self.noise);
        v.flag("sensor sample lost", &mut self.lost);
        v.reals("sensor previous sample", &mut self.previous);
        // The ring laid out oldest first, so the record does not depend on where it starts.
        self.line.rotate_left(self.head);
        self.head = 0;
        v.count("sensor delay line length", &mut self.len, self.line.len());
        for (t, sample) in &mut self.line[..self.len] {
            v.real("sensor delay line time", t);
            v.reals("sensor delay line sample", sample);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(p: SensorParams, n: usize, h: f64) -> Vec<[f64; 3]> {
        let pose = |k: usize| [k as f64 * 1e-3, 0.5, k as f64 * 2e-3];
        let mut s = Sensor::new(p, 0.0, pose(0)).unwrap();
        let mut out = vec![];
        for k in 0..n {
            out.push(s.output(pose(k)));
            s.step(pose(k), (k + 1) as f64 * h);
        }
        out
    }

    #[test]
    fn defaults_are_an_exact_copy() {
        let out = run(SensorParams::default(), 50, 1e-3);
        for (k, o) in out.iter().enumerate() {
            assert_eq!(*o, [k as f64 * 1e-3, 0.5, k as f64 * 2e-3]);
        }
    }

    #[test]
    fn delay_is_whole_steps_and_quantum_rounds() {
        let p = SensorParams {
            delay: 3e-3,
            quantum_xy: 1e-2,
            ..Default::default()
        };
        let out = run(p, 20, 1e-3);
        assert_eq!(out[10][0], quantize(7e-3, 1e-2)); // the sample of t = 7 ms at t = 10 ms
        assert_eq!(out[10][2], 14e-3);
        assert_eq!(out[1], out[0], "before the delay: the first sample");
    }

    /// The resolution rounds to the nearest multiple on both sides of zero alike, x and y with
    /// quantum_xy, phi with quantum_phi.
    #[test]
    fn resolution_is_symmetric_and_per_coordinate() {
        let p = SensorParams {
            quantum_xy: 1e-2,
            quantum_phi: 0.1,
            ..Default::default()
        };
        let s = Sensor::new(p, 0.0, [0.0; 3]).unwrap();
        for (pose, measured) in [
            ([0.0149, -0.0149, 0.26], [0.01, -0.01, 0.3]),
            ([-0.0151, 0.0151, -0.26], [-0.02, 0.02, -0.3]),
            ([0.004, -0.004, 0.04], [0.0, 0.0, 0.0]),
        ] {
            let got = s.sample(pose);
            for i in 0..3 {
                assert!((got[i] - measured[i]).abs() < 1e-15, "{pose:?}: {got:?}");
            }
            let mirrored = s.sample(pose.map(|x| -x));
            assert_eq!(mirrored, got.map(|x| -x), "{pose:?}");
        }
    }

    #[test]
    fn noise_has_its_standard_deviation_and_a_seed_repeats_it() {
        let p = SensorParams {
            sigma_xy: 1e-3,
            seed: 7,
            ..Default::default()
        };
        let n = 20_000;
        let out = run(p, n, 1e-3);
        let e: Vec<f64> = out.iter().map(|o| o[1] - 0.5).collect();
        let mean = e.iter().sum::<f64>() / n as f64;
        let sd = (e.iter().map(|x| math::powi(x - mean, 2)).sum::<f64>() / (n - 1) as f64).sqrt();
        // Standard errors: sigma / sqrt(n) = 7e-6 on the mean, sigma / sqrt(2n) = 5e-6 on sd.
        assert!(mean.abs() < 4.0 * 1e-3 / (n as f64).sqrt(), "{mean}");
        assert!(
            (sd - 1e-3).abs() < 4.0 * 1e-3 / (2.0 * n as f64).sqrt(),
            "{sd}"
        );
        assert_eq!(out, run(p, n, 1e-3));
        assert_ne!(out, run(SensorParams { seed: 8, ..p }, n, 1e-3));
    }

    #[test]
    fn a_lost_sample_holds_the_previous_one() {
        let p = SensorParams {
            dropout: 0.5,
            ..Default::default()
        };
        let out = run(p, 1000, 1e-3);
        let held = out.windows(2).filter(|w| w[0] == w[1]).count();
        assert!(
            (400..600).contains(&held),
            "{held} of 999 held at dropout 0.5"
        );
    }

    #[test]
    fn save_and_load_continue_the_same_sequence() {
        let p = SensorParams {
            sigma_xy: 1e-3,
            delay: 2e-3,
            dropout: 0.1,
            ..Default::default()
        };
        let mut a = Sensor::new(p, 0.0, [0.0; 3]).unwrap();
        for k in 0..10 {
            a.step([k as f64, 0.0, 0.0], (k + 1) as f64 * 1e-3);
        }
        let mut b = Sensor::new(p, 0.0, [0.0; 3]).unwrap();
        let mut saved = a.clone();
        crate::testing::copy_state(|v| saved.visit_state(v), |v| b.visit_state(v));
        for k in 10..30 {
            let pose = [k as f64, 1.0, 0.0];
            assert_eq!(a.output(pose), b.output(pose));
            a.step(pose, (k + 1) as f64 * 1e-3);
            b.step(pose, (k + 1) as f64 * 1e-3);
        }
    }
}
