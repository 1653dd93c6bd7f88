//! FMU-state snapshots and their serialised form.
//!
//! Format (little endian, pointer-free), version 1:
//! `b"FMI2CSST"`, u32 format version, u32 GUID length + GUID bytes (ties a buffer to one model
//! and interface version), u8 state, u8 terminated, u8 has-model, f64 start time,
//! u8 stop-defined + f64 stop time, f64 time, f64 last successful time, u32 n + n f64 Reals,
//! u32 n + n i32 Integers, u32 n + n f64 model state, u64 FNV-1a checksum of all preceding bytes.
//! A buffer from another model or version, a truncated or altered one, is refused.

use crate::instance::{FmiState, Values};
use crate::{Model, ModelError};

const MAGIC: &[u8; 8] = b"FMI2CSST";
const FORMAT_VERSION: u32 = 1;

/// A copy of everything an instance is.
#[derive(Debug, Clone)]
pub struct Snapshot<M> {
    pub state: FmiState,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub time: f64,
    pub last_successful_time: f64,
    pub terminated: bool,
    pub values: Values,
    pub model: Option<M>,
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

impl<M: Model> Snapshot<M> {
    pub fn serialize(&self, guid: &str) -> Vec<u8> {
        let mut model_state = Vec::new();
        if let Some(m) = &self.model {
            m.save_state(&mut model_state);
        }
        let mut b = Vec::with_capacity(
            64 + guid.len()
                + 8 * (self.values.real.len() + model_state.len())
                + 4 * self.values.integer.len(),
        );
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        b.extend_from_slice(&(guid.len() as u32).to_le_bytes());
        b.extend_from_slice(guid.as_bytes());
        b.push(self.state.code());
        b.push(self.terminated as u8);
        b.push(self.model.is_some() as u8);
        b.extend_from_slice(&self.start_time.to_le_bytes());
        b.push(self.stop_time.is_some() as u8);
        b.extend_from_slice(&self.stop_time.unwrap_or(0.0).to_le_bytes());
        b.extend_from_slice(&self.time.to_le_bytes());
        b.extend_from_slice(&self.last_successful_time.to_le_bytes());
        b.extend_from_slice(&(self.values.real.len() as u32).to_le_bytes());
        self.values
            .real
            .iter()
            .for_each(|v| b.extend_from_slice(&v.to_le_bytes()));
        b.extend_from_slice(&(self.values.integer.len() as u32).to_le_bytes());
        self.values
            .integer
            .iter()
            .for_each(|v| b.extend_from_slice(&v.to_le_bytes()));
        b.extend_from_slice(&(model_state.len() as u32).to_le_bytes());
        model_state
            .iter()
            .for_each(|v| b.extend_from_slice(&v.to_le_bytes()));
        let sum = fnv1a(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        b
    }

    /// Parses a buffer written by [`Snapshot::serialize`] for the model with `guid` whose value
    /// store has the shape of `template`.
    pub fn deserialize(bytes: &[u8], guid: &str, template: &Values) -> Result<Self, ModelError> {
        let err = |m: &str| ModelError::new(format!("serialized FMU state refused: {m}"));
        if bytes.len() < MAGIC.len() + 12 || &bytes[..8] != MAGIC {
            return Err(err(
                "not an FMU state of this layer (bad magic or too short)",
            ));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        let mut r = Reader { b: body, at: 8 };
        let version = r.u32().ok_or_else(|| err("truncated"))?;
        if version != FORMAT_VERSION {
            return Err(err(&format!(
                "format version {version}, this FMU reads version {FORMAT_VERSION}"
            )));
        }
        if u64::from_le_bytes(sum.try_into().unwrap()) != fnv1a(body) {
            return Err(err("checksum mismatch (truncated or altered buffer)"));
        }
        let n = r.u32().ok_or_else(|| err("truncated"))? as usize;
        let g = r.take(n).ok_or_else(|| err("truncated"))?;
        if g != guid.as_bytes() {
            return Err(err(&format!(
                "it belongs to the model with GUID {} (this one is {guid})",
                String::from_utf8_lossy(g)
            )));
        }
        let trunc = || err("truncated");
        let state = FmiState::from_code(r.u8().ok_or_else(trunc)?)
            .ok_or_else(|| err("invalid instance state"))?;
        let terminated = r.u8().ok_or_else(trunc)? != 0;
        let has_model = r.u8().ok_or_else(trunc)? != 0;
        let start_time = r.f64().ok_or_else(trunc)?;
        let stop_defined = r.u8().ok_or_else(trunc)? != 0;
        let stop = r.f64().ok_or_else(trunc)?;
        let time = r.f64().ok_or_else(trunc)?;
        let last_successful_time = r.f64().ok_or_else(trunc)?;
        let nr = r.u32().ok_or_else(trunc)? as usize;
        if nr != template.real.len() {
            return Err(err("number of Real variables differs from this model's"));
        }
        let real = (0..nr)
            .map(|_| r.f64())
            .collect::<Option<Vec<_>>>()
            .ok_or_else(trunc)?;
        let ni = r.u32().ok_or_else(trunc)? as usize;
        if ni != template.integer.len() {
            return Err(err("number of Integer variables differs from this model's"));
        }
        let integer = (0..ni)
            .map(|_| r.i32())
            .collect::<Option<Vec<_>>>()
            .ok_or_else(trunc)?;
        let nm = r.u32().ok_or_else(trunc)? as usize;
        let model_state = (0..nm.min(body.len() / 8))
            .map(|_| r.f64())
            .collect::<Option<Vec<_>>>()
            .ok_or_else(trunc)?;
        if model_state.len() != nm || r.at != body.len() {
            return Err(err("length mismatch"));
        }
        if ![start_time, stop, time, last_successful_time]
            .iter()
            .all(|t| t.is_finite())
        {
            return Err(err("non-finite time"));
        }
        let values = Values { real, integer };
        let model = if has_model {
            let mut m = M::configure(&values, start_time).map_err(|e| err(&e.0))?;
            m.load_state(&model_state).map_err(|e| err(&e.0))?;
            Some(m)
        } else {
            None
        };
        Ok(Self {
            state,
            start_time,
            stop_time: stop_defined.then_some(stop),
            time,
            last_successful_time,
            terminated,
            values,
            model,
        })
    }
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.at.checked_add(n)?;
        let s = self.b.get(self.at..end)?;
        self.at = end;
        Some(s)
    }
    fn u8(&mut self) -> Option<u8> {
        self.take(1).map(|s| s[0])
    }
    fn u32(&mut self) -> Option<u32> {
        self.take(4)
            .map(|s| u32::from_le_bytes(s.try_into().unwrap()))
    }
    fn i32(&mut self) -> Option<i32> {
        self.take(4)
            .map(|s| i32::from_le_bytes(s.try_into().unwrap()))
    }
    fn f64(&mut self) -> Option<f64> {
        self.take(8)
            .map(|s| f64::from_le_bytes(s.try_into().unwrap()))
    }
}
