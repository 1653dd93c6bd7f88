//! The transcendental functions of the models, from one implementation on every platform.
//!
//! `f64::sin`, `exp`, `powf` and the like call the platform's C library, and the C libraries
//! of Linux (glibc), Windows (msvcrt) and other systems round some results differently in the
//! last bit. A closed loop of thousands of steps carries such a bit into every later signal, so
//! an FMU built for Windows would not reproduce the Linux run. These functions come from the
//! `libm` crate (a port of musl's, pure Rust), the same code on every target; `sqrt`, `abs`,
//! `floor` and the other exactly rounded operations need no such care. `wmr-model/clippy.toml`
//! refuses the platform's functions in this crate.

/// sin x.
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// cos x.
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// (sin x, cos x).
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// e^x.
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// The natural logarithm.
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// The base-2 logarithm.
pub fn log2(x: f64) -> f64 {
    libm::log2(x)
}

/// x^y.
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// The angle of (x, y), in (-pi, pi].
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// sqrt(x^2 + y^2) without overflow.
pub fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}

/// x^n by repeated squaring, in a fixed order of products. (`f64::powi` is LLVM's `powi`,
/// whose order of multiplications the compiler may choose, so two compilers may differ.)
pub fn powi(x: f64, n: i32) -> f64 {
    let mut bits = n.unsigned_abs();
    let mut square = x;
    let mut product = 1.0;
    loop {
        if bits & 1 == 1 {
            product *= square;
        }
        bits >>= 1;
        if bits == 0 {
            break;
        }
        square *= square;
    }
    if n < 0 { 1.0 / product } else { product }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn powers_are_repeated_products() {
        assert_eq!(powi(3.0, 0), 1.0);
        assert_eq!(powi(3.0, 1), 3.0);
        assert_eq!(powi(3.0, 4), 81.0);
        assert_eq!(powi(2.0, -3), 0.125);
        let x = 1.1_f64;
        assert_eq!(powi(x, 3), x * (x * x));
        assert_eq!(powi(x, 2), x * x);
    }

    #[test]
    fn agrees_with_the_platform_to_a_few_ulps() {
        for k in 0..200 {
            let x = -7.0 + 0.07 * k as f64;
            #[allow(clippy::disallowed_methods)]
            let platform = [
                x.sin(),
                x.cos(),
                x.exp(),
                x.abs().ln(),
                x.atan2(0.3),
                x.hypot(2.0),
            ];
            let ours = [
                sin(x),
                cos(x),
                exp(x),
                ln(x.abs()),
                atan2(x, 0.3),
                hypot(x, 2.0),
            ];
            for (p, o) in platform.iter().zip(ours) {
                assert!(
                    (p - o).abs() <= 2.0 * f64::EPSILON * p.abs(),
                    "x = {x}: {p} vs {o}"
                );
            }
            assert_eq!(sin_cos(x), (sin(x), cos(x)));
        }
    }
}
