//! Classical fourth-order Runge-Kutta at a fixed step over a state vector of any length: the
//! solver of the continuous-time closed loop, in the pure-Rust loop and in a Model Exchange
//! master. A fixed step keeps the result comparable with the sampled loop at the same step and
//! free of step-size control across the sign switches of (32)-(33).

/// The stages of one step, allocated once for a state of `n` values.
#[derive(Debug, Clone)]
pub struct Rk4 {
    k: [Vec<f64>; 4],
    stage: Vec<f64>,
}

impl Rk4 {
    pub fn new(n: usize) -> Self {
        Self {
            k: std::array::from_fn(|_| vec![0.0; n]),
            stage: vec![0.0; n],
        }
    }

    /// One step of x' = f(t, x) from (`t`, `x`) by `h`, `f(t, x, dx)` writing the derivative
    /// into `dx`; an `Err` of `f` ends the step with `x` unchanged.
    pub fn step<E>(
        &mut self,
        t: f64,
        x: &mut [f64],
        h: f64,
        mut f: impl FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    ) -> Result<(), E> {
        let [k1, k2, k3, k4] = &mut self.k;
        let stage = &mut self.stage;
        let combine = |stage: &mut [f64], k: &[f64], a: f64| {
            for ((s, &x), &k) in stage.iter_mut().zip(x.iter()).zip(k) {
                *s = x + a * k;
            }
        };
        f(t, x, k1)?;
        combine(stage, k1, 0.5 * h);
        f(t + 0.5 * h, stage, k2)?;
        combine(stage, k2, 0.5 * h);
        f(t + 0.5 * h, stage, k3)?;
        combine(stage, k3, h);
        f(t + h, stage, k4)?;
        for (i, x) in x.iter_mut().enumerate() {
            *x += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math;

    /// x' = -x and y' = cos t: the error of 100 steps over [0, 1] is fourth order.
    #[test]
    fn integrates_to_fourth_order() {
        let error = |n: usize| {
            let mut rk = Rk4::new(2);
            let mut x = [1.0, 0.0];
            let h = 1.0 / n as f64;
            for k in 0..n {
                rk.step(k as f64 * h, &mut x, h, |t, x, dx| {
                    dx[0] = -x[0];
                    dx[1] = math::cos(t);
                    Ok::<(), ()>(())
                })
                .unwrap();
            }
            ((x[0] - math::exp(-1.0f64)).abs()).max((x[1] - math::sin(1.0f64)).abs())
        };
        let (e1, e2) = (error(50), error(100));
        assert!(e2 < 1e-9, "{e2}");
        assert!(
            (e1 / e2 - 16.0).abs() < 1.0,
            "order: {}",
            math::log2(e1 / e2)
        );
    }

    #[test]
    fn an_error_leaves_the_state_unchanged() {
        let mut rk = Rk4::new(1);
        let mut x = [2.0];
        let mut calls = 0;
        let r = rk.step(0.0, &mut x, 0.1, |_, _, dx| {
            calls += 1;
            dx[0] = 1.0;
            if calls == 3 { Err("stage 3") } else { Ok(()) }
        });
        assert_eq!((r, x), (Err("stage 3"), [2.0]));
    }
}
