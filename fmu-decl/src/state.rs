//! A model's dynamic state, visited field by field.
//!
//! A model writes the layout of its dynamic state once, as one function that hands every field
//! to a [`StateVisitor`] in a fixed order. The same function then serves every use of that
//! layout: a writer visits a copy of the model and records each value, a reader visits a freshly
//! configured model and fills each field from a record, a check ([`all_finite`]) looks at each
//! number. Saving and restoring therefore cannot disagree on a length or a position.
//!
//! ```
//! use fmu_decl::state::{StateVisitor, all_finite};
//!
//! #[derive(Clone, Copy)]
//! struct Filter {
//!     t: f64,
//!     x: [f64; 2],
//!     clipped: bool,
//! }
//!
//! impl Filter {
//!     fn visit(&mut self, v: &mut (impl StateVisitor + ?Sized)) {
//!         v.real("time", &mut self.t);
//!         v.reals("filter state", &mut self.x);
//!         v.flag("clipped", &mut self.clipped);
//!     }
//! }
//!
//! let f = Filter { t: 1.0, x: [2.0, f64::NAN], clipped: true };
//! assert!(!all_finite(|v| f.clone().visit(v)));
//! ```

/// Receives each field of a dynamic state in turn. `what` names the field (a reader's error
/// says which field was missing or malformed). A writer reads the values, a reader writes them.
pub trait StateVisitor {
    /// A number.
    fn real(&mut self, what: &str, x: &mut f64);
    /// A flag.
    fn flag(&mut self, what: &str, x: &mut bool);
    /// A 64-bit word (a random generator's state, a counter).
    fn word(&mut self, what: &str, x: &mut u64);
    /// The number of entries of a list whose entries follow: a writer records `*n`, a reader
    /// sets it and refuses more than `max` (the room the model has for them).
    fn count(&mut self, what: &str, n: &mut usize, max: usize);
    /// Numbers of a fixed count.
    fn reals(&mut self, what: &str, xs: &mut [f64]) {
        for x in xs {
            self.real(what, x);
        }
    }
}

/// Whether every number `visit` hands over is finite (a health check over the same layout the
/// state is saved in).
pub fn all_finite(visit: impl FnOnce(&mut dyn StateVisitor)) -> bool {
    struct Finite(bool);
    impl StateVisitor for Finite {
        fn real(&mut self, _: &str, x: &mut f64) {
            self.0 &= x.is_finite();
        }
        fn flag(&mut self, _: &str, _: &mut bool) {}
        fn word(&mut self, _: &str, _: &mut u64) {}
        fn count(&mut self, _: &str, _: &mut usize, _: usize) {}
    }
    let mut f = Finite(true);
    visit(&mut f);
    f.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Records what it is handed: the names and the numbers, flags as 0 or 1.
    #[derive(Default)]
    struct Recorder(Vec<(String, f64)>);
    impl StateVisitor for Recorder {
        fn real(&mut self, what: &str, x: &mut f64) {
            self.0.push((what.into(), *x));
        }
        fn flag(&mut self, what: &str, x: &mut bool) {
            self.0.push((what.into(), f64::from(u8::from(*x))));
        }
        fn word(&mut self, what: &str, x: &mut u64) {
            self.0.push((what.into(), *x as f64));
        }
        fn count(&mut self, what: &str, n: &mut usize, _: usize) {
            self.0.push((what.into(), *n as f64));
        }
    }

    #[test]
    fn reals_visit_each_number_in_order_and_all_finite_sees_every_one() {
        let mut xs = [1.0, 2.0, 3.0];
        let mut r = Recorder::default();
        r.reals("xs", &mut xs);
        assert_eq!(
            r.0,
            [("xs".into(), 1.0), ("xs".into(), 2.0), ("xs".into(), 3.0)]
        );
        for bad in 0..3 {
            let mut ys = xs;
            ys[bad] = f64::INFINITY;
            assert!(!all_finite(|v| v.reals("ys", &mut ys)), "{bad}");
        }
        assert!(all_finite(|v| v.reals("xs", &mut xs)));
    }
}
