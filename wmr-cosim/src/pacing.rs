//! Real-time pacing of a run: communication point k is due at the absolute deadline
//! t0 + k h / speed on the pacer's clock (no drift: every deadline is computed from the start,
//! not from the last step). The master sleeps until shortly before a deadline and spins for the
//! rest, which keeps the lateness to microseconds without holding a core for the whole period.
//! The clock is a parameter ([`Clock`]), so the schedule is tested on a simulated clock that
//! behaves the same on a quiet machine and a loaded one.

use std::cell::Cell;
use std::time::{Duration, Instant};

/// How long before a deadline the master stops sleeping and spins: the scheduler wakes a
/// sleeping thread up to a few tens of microseconds late.
pub const SPIN: Duration = Duration::from_micros(200);

/// What the pacer reads the time from and sleeps on.
pub trait Clock {
    /// The time since the clock's own origin.
    fn now(&self) -> Duration;
    /// Sleeps for at least `d`.
    fn sleep(&self, d: Duration);
}

/// The machine's monotonic clock.
#[derive(Debug, Clone)]
pub struct WallClock(Instant);

impl Default for WallClock {
    fn default() -> Self {
        WallClock(Instant::now())
    }
}

impl Clock for WallClock {
    fn now(&self) -> Duration {
        self.0.elapsed()
    }
    fn sleep(&self, d: Duration) {
        std::thread::sleep(d);
    }
}

/// A simulated clock for tests: every reading advances it by `tick` (time passes while the
/// pacer spins) and every sleep lasts `oversleep` longer than asked (a late wake-up).
#[derive(Debug, Default)]
pub struct SimulatedClock {
    pub now: Cell<Duration>,
    pub tick: Duration,
    pub oversleep: Duration,
}

impl SimulatedClock {
    /// Time spent outside the pacer (the master's work between two points).
    pub fn advance(&self, d: Duration) {
        self.now.set(self.now.get() + d);
    }
}

impl Clock for SimulatedClock {
    fn now(&self) -> Duration {
        let t = self.now.get();
        self.now.set(t + self.tick);
        t
    }
    fn sleep(&self, d: Duration) {
        self.advance(d + self.oversleep);
    }
}

/// The lateness of each communication point and what it adds up to.
#[derive(Debug, Clone)]
pub struct Pacer<C: Clock = WallClock> {
    clock: C,
    start: Duration,
    speed: f64,
    lateness_ns: Vec<u64>,
    misses: usize,
    period: f64,
    last_report: Duration,
    /// When the last point was reached.
    last: Duration,
    progress: bool,
}

impl Pacer {
    /// `speed` simulated seconds per wall-clock second (1 = real time); `h` the step.
    pub fn new(speed: f64, h: f64, points: usize, progress: bool) -> Self {
        Pacer::with_clock(WallClock::default(), speed, h, points, progress)
    }
}

impl<C: Clock> Pacer<C> {
    /// [`Pacer::new`] on `clock`.
    pub fn with_clock(clock: C, speed: f64, h: f64, points: usize, progress: bool) -> Self {
        let now = clock.now();
        Pacer {
            clock,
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

    pub fn clock(&self) -> &C {
        &self.clock
    }

    /// When simulated time `t` (from the run's start `t0`) is due on the pacer's clock: the
    /// start plus (t - t0) / speed, whatever happened at the points before.
    pub fn deadline(&self, t: f64, t0: f64) -> Duration {
        self.start + Duration::from_secs_f64(((t - t0) / self.speed).max(0.0))
    }

    /// Waits until the deadline of simulated time `t` (from the run's start `t0`), then records
    /// how late it is. A point more than a tenth of a period late is a deadline miss.
    pub fn wait(&mut self, t: f64, t0: f64) {
        if self.lateness_ns.is_empty() {
            // The clock starts at the first point, after the instances were set up.
            let now = self.clock.now();
            self.start =
                now.saturating_sub(Duration::from_secs_f64(((t - t0) / self.speed).max(0.0)));
            self.last_report = self.start;
        }
        let deadline = self.deadline(t, t0);
        let now = self.clock.now();
        if deadline > now + SPIN {
            self.clock.sleep(deadline - now - SPIN);
        }
        let mut reached = self.clock.now();
        while reached < deadline {
            std::hint::spin_loop();
            reached = self.clock.now();
        }
        let late = reached - deadline;
        if late.as_secs_f64() > 0.1 * self.period {
            self.misses += 1;
        }
        self.last = reached;
        self.lateness_ns.push(late.as_nanos() as u64);
        if self.progress && reached.saturating_sub(self.last_report) >= Duration::from_secs(1) {
            self.last_report = reached;
            eprintln!("{}", self.summary(t - t0));
        }
    }

    /// The run was paused for `d` of the pacer's clock: every later deadline moves by it, so a
    /// pause costs no deadline.
    pub fn paused_for(&mut self, d: Duration) {
        self.start += d;
        self.last_report += d;
    }

    /// The deadline misses so far.
    pub fn misses(&self) -> usize {
        self.misses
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

#[cfg(test)]
mod tests {
    use super::*;

    const US: Duration = Duration::from_micros(1);

    /// Paces `points` points of step `h` at `speed` on a clock that wakes `oversleep` late,
    /// with `work` spent between points; the pacer afterwards.
    fn paced(
        speed: f64,
        h: f64,
        points: usize,
        oversleep: Duration,
        work: Duration,
    ) -> Pacer<SimulatedClock> {
        let clock = SimulatedClock {
            now: Cell::new(Duration::from_secs(5)),
            tick: Duration::from_nanos(100),
            oversleep,
        };
        let mut p = Pacer::with_clock(clock, speed, h, points, false);
        let t0 = 2.0;
        for k in 0..points {
            p.clock().advance(work);
            p.wait(t0 + k as f64 * h, t0);
        }
        p
    }

    /// The k-th point is reached at start + k h / speed plus one wake-up's lateness at most,
    /// after any number of late wake-ups: lateness does not add up.
    #[test]
    fn deadlines_come_from_the_start_and_do_not_drift() {
        for (speed, h) in [(1.0, 1e-3), (2.0, 1e-3), (0.5, 5e-3)] {
            let points = 2000;
            // Woken 50 us after the deadline each time (250 us late, SPIN early).
            let oversleep = SPIN + 50 * US;
            let p = paced(speed, h, points, oversleep, 50 * US);
            let due = p.deadline(2.0 + (points - 1) as f64 * h, 2.0);
            assert_eq!(
                due - p.start,
                Duration::from_secs_f64((points - 1) as f64 * h / speed)
            );
            let reached = p.last;
            assert!(reached >= due, "x{speed}: reached before the deadline");
            assert!(
                reached - due < 52 * US,
                "x{speed}, h = {h}: the last point is {:?} late: the schedule drifted",
                reached - due
            );
            // Every point after the first is late by the wake-up only.
            assert!(
                p.lateness_ns[1..]
                    .iter()
                    .all(|&ns| (49_000..52_000).contains(&ns))
            );
        }
    }

    /// A point later than a tenth of a period is a miss; a wake-up within it is not.
    #[test]
    fn misses_are_points_later_than_a_tenth_of_a_period() {
        // 1 ms period: a wake-up up to SPIN late is absorbed by the spin; 80 us past the
        // deadline is within a tenth of the period, 150 us is not.
        assert_eq!(paced(1.0, 1e-3, 500, SPIN, 50 * US).misses(), 0);
        assert_eq!(paced(1.0, 1e-3, 500, SPIN + 80 * US, 50 * US).misses(), 0);
        let late = paced(1.0, 1e-3, 500, SPIN + 150 * US, 50 * US);
        // The first point starts the clock and is on time; every later one sleeps.
        assert_eq!(late.misses(), 499);
        // Work longer than the period makes every point after the first late.
        let slow = paced(1.0, 1e-3, 100, Duration::ZERO, 1500 * US);
        assert_eq!(slow.misses(), 99);
        assert!(
            slow.summary(0.1)
                .contains("100 points, 99 deadline misses (> 100 us late)")
        );
    }

    /// No sleep when the deadline is within the spin window: the pacer spins instead.
    #[test]
    fn short_waits_spin_instead_of_sleeping() {
        // A period of 150 us (h = 150 us at real time) is under SPIN: no sleep, so the
        // oversleep never happens and no point is late by more than a clock tick.
        let p = paced(1.0, 150e-6, 1000, Duration::from_millis(5), 10 * US);
        assert_eq!(p.misses(), 0);
        assert!(p.lateness_ns.iter().all(|&ns| ns <= 200));
    }
}
