//! The typed record a model saves its dynamic state in: little-endian values of their own
//! types (an RNG's `u64` stays a `u64`), read back in the same order with every read checked.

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
    /// A length-prefixed list of numbers.
    pub fn f64s(&mut self, xs: &[f64]) {
        self.u32(xs.len() as u32);
        for x in xs {
            self.f64(*x);
        }
    }
}

/// Reads a record written by [`StateWriter`]; every read past the end or of a malformed value
/// is an error naming what was expected.
pub struct StateReader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> StateReader<'a> {
    pub fn new(b: &'a [u8]) -> Self {
        Self { b, at: 0 }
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
    /// A length-prefixed list of finite numbers of exactly `len` entries.
    pub fn f64s(&mut self, len: usize, what: &str) -> Result<Vec<f64>, ModelError> {
        let n = self.u32(what)? as usize;
        if n != len {
            return Err(ModelError::new(format!(
                "{what}: {n} numbers where this model has {len}"
            )));
        }
        (0..n).map(|_| self.finite(what)).collect()
    }
    /// Ok when every byte was read.
    pub fn finish(&self) -> Result<(), ModelError> {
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
