//! The typed record a model saves its dynamic state in: little-endian values of their own
//! types (an RNG's `u64` stays a `u64`), read back in the same order with every read checked.
//! A model hands its fields to both through one function ([`fmu_decl::state::StateVisitor`]),
//! so the record's layout is written once.

use fmu_decl::state::StateVisitor;

use crate::error::ModelError;

/// Appends typed values to a state buffer.
pub struct StateWriter<'a> {
    buf: &'a mut Vec<u8>,
}

impl<'a> StateWriter<'a> {
    pub fn new(buf: &'a mut Vec<u8>) -> Self {
        Self { buf }
    }
    pub fn f64(&mut self, x: f64) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }
    pub fn u64(&mut self, x: u64) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }
    pub fn u32(&mut self, x: u32) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }
    pub fn i32(&mut self, x: i32) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }
    pub fn bool(&mut self, x: bool) {
        self.buf.push(x as u8);
    }
    pub fn u8(&mut self, x: u8) {
        self.buf.push(x);
    }
    pub fn bytes(&mut self, b: &[u8]) {
        self.u32(b.len() as u32);
        self.buf.extend_from_slice(b);
    }
}

/// A model's fields, visited to be saved: each value is appended.
impl StateVisitor for StateWriter<'_> {
    fn real(&mut self, _: &str, x: &mut f64) {
        self.f64(*x);
    }
    fn flag(&mut self, _: &str, x: &mut bool) {
        self.bool(*x);
    }
    fn word(&mut self, _: &str, x: &mut u64) {
        self.u64(*x);
    }
    fn count(&mut self, _: &str, n: &mut usize, _: usize) {
        self.u32(*n as u32);
    }
}

/// Reads a record written by [`StateWriter`]; every read past the end or of a malformed value
/// is an error naming what was expected.
pub struct StateReader<'a> {
    b: &'a [u8],
    at: usize,
    /// The first error of a visit ([`StateVisitor`] calls return nothing); [`Self::finish`]
    /// reports it.
    failed: Option<ModelError>,
}

impl<'a> StateReader<'a> {
    pub fn new(b: &'a [u8]) -> Self {
        Self {
            b,
            at: 0,
            failed: None,
        }
    }

    /// Keeps the first error of a visit; once one is kept, no more is read.
    fn visited<T>(&mut self, read: impl FnOnce(&mut Self) -> Result<T, ModelError>) -> Option<T> {
        if self.failed.is_some() {
            return None;
        }
        read(self).map_err(|e| self.failed = Some(e)).ok()
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], ModelError> {
        let end = self.at.checked_add(n);
        match end.and_then(|e| self.b.get(self.at..e)) {
            Some(s) => {
                self.at += n;
                Ok(s)
            }
            None => Err(ModelError::new(format!("truncated: {what} missing"))),
        }
    }

    pub fn f64(&mut self, what: &str) -> Result<f64, ModelError> {
        Ok(f64::from_le_bytes(self.take(8, what)?.try_into().unwrap()))
    }
    /// A finite f64 (model states are finite by the health check).
    pub fn finite(&mut self, what: &str) -> Result<f64, ModelError> {
        let x = self.f64(what)?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(ModelError::new(format!("{what} = {x} is not finite")))
        }
    }
    pub fn u64(&mut self, what: &str) -> Result<u64, ModelError> {
        Ok(u64::from_le_bytes(self.take(8, what)?.try_into().unwrap()))
    }
    pub fn u32(&mut self, what: &str) -> Result<u32, ModelError> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().unwrap()))
    }
    pub fn i32(&mut self, what: &str) -> Result<i32, ModelError> {
        Ok(i32::from_le_bytes(self.take(4, what)?.try_into().unwrap()))
    }
    pub fn u8(&mut self, what: &str) -> Result<u8, ModelError> {
        Ok(self.take(1, what)?[0])
    }
    pub fn bool(&mut self, what: &str) -> Result<bool, ModelError> {
        match self.take(1, what)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(ModelError::new(format!("{what}: {b} is not a boolean"))),
        }
    }
    pub fn bytes(&mut self, what: &str) -> Result<&'a [u8], ModelError> {
        let n = self.u32(what)? as usize;
        self.take(n, what)
    }
    /// Ok when every byte was read and no visited field was refused (the first refusal
    /// otherwise).
    pub fn finish(&mut self) -> Result<(), ModelError> {
        if let Some(e) = self.failed.take() {
            return Err(e);
        }
        if self.at == self.b.len() {
            Ok(())
        } else {
            Err(ModelError::new(format!(
                "{} bytes left over after the model state",
                self.b.len() - self.at
            )))
        }
    }
}

/// A model's fields, visited to be restored: each is read from the record, numbers finite (a
/// model's states are, by its health check), flags 0 or 1, counts at most their room. The first
/// refusal stops the reading and is [`StateReader::finish`]'s error; the fields it did not reach
/// keep their values (the layer then drops the half-restored model).
impl StateVisitor for StateReader<'_> {
    fn real(&mut self, what: &str, x: &mut f64) {
        if let Some(v) = self.visited(|r| r.finite(what)) {
            *x = v;
        }
    }
    fn flag(&mut self, what: &str, x: &mut bool) {
        if let Some(v) = self.visited(|r| r.bool(what)) {
            *x = v;
        }
    }
    fn word(&mut self, what: &str, x: &mut u64) {
        if let Some(v) = self.visited(|r| r.u64(what)) {
            *x = v;
        }
    }
    fn count(&mut self, what: &str, n: &mut usize, max: usize) {
        let read = self.visited(|r| {
            let k = r.u32(what)? as usize;
            if k > max {
                Err(ModelError::new(format!(
                    "{what}: {k} entries where this model has room for {max}"
                )))
            } else {
                Ok(k)
            }
        });
        // After a refusal the entries are not read: none follow.
        *n = read.unwrap_or(0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, PartialEq)]
    struct S {
        t: f64,
        x: [f64; 2],
        on: bool,
        rng: u64,
        line: Vec<f64>,
    }

    impl S {
        fn visit(&mut self, v: &mut dyn StateVisitor) {
            v.real("t", &mut self.t);
            v.reals("x", &mut self.x);
            v.flag("on", &mut self.on);
            v.word("rng", &mut self.rng);
            let mut n = self.line.len();
            v.count("line", &mut n, 4);
            self.line.resize(n, 0.0);
            v.reals("line entry", &mut self.line);
        }
    }

    fn sample() -> S {
        S {
            t: 0.5,
            x: [1.0, -2.0],
            on: true,
            rng: u64::MAX - 3,
            line: vec![7.0, 8.0, 9.0],
        }
    }

    fn saved(s: &S) -> Vec<u8> {
        let mut b = Vec::new();
        s.clone().visit(&mut StateWriter::new(&mut b));
        b
    }

    fn restored(b: &[u8]) -> Result<S, ModelError> {
        let mut s = S {
            t: 0.0,
            x: [0.0; 2],
            on: false,
            rng: 0,
            line: Vec::new(),
        };
        let mut r = StateReader::new(b);
        s.visit(&mut r);
        r.finish().map(|()| s)
    }

    #[test]
    fn one_visit_saves_and_restores_every_field() {
        let s = sample();
        let b = saved(&s);
        assert_eq!(b.len(), 8 + 16 + 1 + 8 + 4 + 24);
        assert_eq!(restored(&b).unwrap(), s);
    }

    #[test]
    fn a_restore_names_the_first_field_it_refuses() {
        let b = saved(&sample());
        let why = |b: &[u8]| restored(b).unwrap_err().0;
        assert_eq!(why(&b[..b.len() - 1]), "truncated: line entry missing");
        let mut nan = b.clone();
        nan[8..16].copy_from_slice(&f64::NAN.to_le_bytes());
        assert_eq!(why(&nan), "x = NaN is not finite");
        let mut flag = b.clone();
        flag[24] = 2;
        assert_eq!(why(&flag), "on: 2 is not a boolean");
        let mut count = b.clone();
        count[33..37].copy_from_slice(&5u32.to_le_bytes());
        assert_eq!(
            why(&count),
            "line: 5 entries where this model has room for 4"
        );
        let mut longer = b.clone();
        longer.push(0);
        assert_eq!(why(&longer), "1 bytes left over after the model state");
    }
}
