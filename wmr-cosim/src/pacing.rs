//! Real-time pacing of a run: communication point k is due at the absolute wall-clock deadline
//! t0 + k h / speed (no drift: every deadline is computed from the start, not from the last
//! step). The master sleeps until shortly before a deadline and spins for the rest, which keeps
//! the lateness to microseconds without holding a core for the whole period.

use std::time::{Duration, Instant};

/// How long before a deadline the master stops sleeping and spins: the scheduler wakes a
/// sleeping thread up to a few tens of microseconds late.
pub const SPIN: Duration = Duration::from_micros(200);

/// The lateness of each communication point and what it adds up to.
#[derive(Debug, Clone)]
pub struct Pacer {
    start: Instant,
    speed: f64,
    lateness_ns: Vec<u64>,
    misses: usize,
    period: f64,
    last_report: Instant,
    /// When the last point was reached.
    last: Instant,
    progress: bool,
}

impl Pacer {
    /// `speed` simulated seconds per wall-clock second (1 = real time); `h` the step.
    pub fn new(speed: f64, h: f64, points: usize, progress: bool) -> Self {
        let now = Instant::now();
        Pacer {
            start: now,
            speed,
            lateness_ns: Vec::with_capacity(points),
            misses: 0,
            period: h / speed,
            last_report: now,
            last: now,
            progress,
        }
    }

    /// Waits until the deadline of simulated time `t` (from the run's start `t0`), then records
    /// how late it is. A point more than a tenth of a period late is a deadline miss.
    pub fn wait(&mut self, t: f64, t0: f64) {
        if self.lateness_ns.is_empty() {
            // The clock starts at the first point, after the instances were set up.
            self.start = Instant::now() - Duration::from_secs_f64(((t - t0) / self.speed).max(0.0));
            self.last_report = self.start;
        }
        let deadline = self.start + Duration::from_secs_f64(((t - t0) / self.speed).max(0.0));
        let now = Instant::now();
        if deadline > now + SPIN {
            std::thread::sleep(deadline - now - SPIN);
        }
        while Instant::now() < deadline {
            std::hint::spin_loop();
        }
        let late = Instant::now().saturating_duration_since(deadline);
        if late.as_secs_f64() > 0.1 * self.period {
            self.misses += 1;
        }
        self.last = Instant::now();
        self.lateness_ns.push(late.as_nanos() as u64);
        if self.progress && self.last_report.elapsed() >= Duration::from_secs(1) {
            self.last_report = Instant::now();
            eprintln!("{}", self.summary(t - t0));
        }
    }

    /// "N points, M deadline misses, lateness p50 .. max, achieved rate".
    pub fn summary(&self, simulated: f64) -> String {
        let mut ns = self.lateness_ns.clone();
        ns.sort_unstable();
        let q = |p: f64| {
            if ns.is_empty() {
                0.0
            } else {
                ns[((ns.len() as f64 * p).ceil() as usize).clamp(1, ns.len()) - 1] as f64 / 1e3
            }
        };
        let wall = (self.last - self.start).as_secs_f64();
        format!(
            "real time x{}: {} points, {} deadline misses (> {:.0} us late), lateness p50 {:.1} us, p99 {:.1} us, p99.9 {:.1} us, max {:.1} us; {simulated:.3} s simulated in {wall:.3} s of wall time (rate x{:.4})",
            self.speed,
            ns.len(),
            self.misses,
            0.1 * self.period * 1e6,
            q(0.5),
            q(0.99),
            q(0.999),
            ns.last().copied().unwrap_or(0) as f64 / 1e3,
            simulated / wall
        )
    }
}
