//! How a loop comes back after the events of a bench scenario (a payload, a push, a sensor
//! fault): per event time, the largest tracking error and voltage until the next event, and
//! how long after the event max_i |e_i| is back within a bound for good (docs/bench.md).

/// The loop between one event time and the next (or the end of the run).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Recovery {
    /// The event time (s).
    pub time: f64,
    /// The next event time, or the run's last point (s).
    pub until: f64,
    /// The largest max_i |e_i| in [time, until).
    pub peak_e: f64,
    /// The largest |u1|, |u2| in [time, until) (V).
    pub peak_u: f64,
    /// How long after `time` max_i |e_i| is within the bound to `until` (0: it never left it);
    /// `None`: still outside at `until`.
    pub back_in_bound: Option<f64>,
}

/// The [`Recovery`] after each of the distinct `events` times (sorted), from the points `t`,
/// max_i |e_i| `e_max` and the voltages `u`, against `bound`. An event after the last point has
/// none.
pub fn recoveries(
    t: &[f64],
    e_max: &[f64],
    [u1, u2]: [&[f64]; 2],
    events: &[f64],
    bound: f64,
) -> Vec<Recovery> {
    let last = t.last().copied().unwrap_or(0.0);
    // Within a nanosecond, as the scenario's events are timed.
    let index = |x: f64| t.partition_point(|&ti| ti < x - 1e-9);
    let mut times: Vec<f64> = events.iter().copied().filter(|&x| x <= last).collect();
    times.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    times
        .iter()
        .enumerate()
        .map(|(j, &time)| {
            let until = times.get(j + 1).copied().unwrap_or(last);
            let start = index(time);
            // The last window holds the last point; the others end before the next event.
            let end = match times.get(j + 1) {
                Some(_) => index(until).max(start + 1),
                None => t.len(),
            };
            let window = start..end;
            let peak_e = e_max[window.clone()].iter().copied().fold(0.0, f64::max);
            let peak_u = window
                .clone()
                .map(|k| u1[k].abs().max(u2[k].abs()))
                .fold(0.0, f64::max);
            let back_in_bound = match e_max[window.clone()].iter().rposition(|&e| e > bound) {
                None => Some(0.0),
                Some(i) if window.start + i + 1 < window.end => {
                    Some(t[window.start + i + 1] - time)
                }
                Some(_) => None,
            };
            Recovery {
                time,
                until,
                peak_e,
                peak_u,
                back_in_bound,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_event_is_measured_to_the_next() {
        let t: Vec<f64> = (0..=10).map(|k| k as f64).collect();
        //         0    1    2    3    4    5    6    7    8    9   10
        let e = [0.0, 0.0, 3.0, 2.0, 0.5, 0.5, 4.0, 4.0, 0.2, 0.2, 5.0];
        let u = [1.0, -7.0, 2.0, 2.0, 2.0, 2.0, 2.0, 9.0, 2.0, 2.0, 2.0];
        let zero = [0.0; 11];
        let r = recoveries(&t, &e, [&u, &zero], &[1.0, 1.0, 6.0, 9.5, 20.0], 1.0);
        assert_eq!(r.len(), 3, "one per distinct time within the run: {r:?}");
        assert_eq!((r[0].time, r[0].until, r[0].peak_e), (1.0, 6.0, 3.0));
        assert_eq!(r[0].peak_u, 7.0);
        assert_eq!(r[0].back_in_bound, Some(3.0), "within from t = 4");
        assert_eq!((r[1].until, r[1].peak_u), (9.5, 9.0));
        assert_eq!(r[1].back_in_bound, Some(2.0), "within from t = 8");
        assert_eq!(r[2].back_in_bound, None, "outside at the end");
        let calm = recoveries(&t, &[0.5; 11], [&u, &zero], &[2.0], 1.0);
        assert_eq!(calm[0].back_in_bound, Some(0.0));
    }
}
