//! FMU-state snapshots (fmi2GetFMUstate / fmi2SetFMUstate) and their serialised form.
//!
//! Format (little endian, pointer-free), version 4:
//! `b"FMUSTATE"`, u32 format version, u32 GUID length + GUID bytes (ties a buffer to one model
//! and interface version), u8 state, u8 terminated, f64 start time, u8 stop-defined + f64 stop
//! time, f64 time, f64 last successful time, u8 fixed-step-defined + f64 fixed step, f64 earliest
//! time fmi3SetTime may go to, u8 completed-step-defined + f64 its time, f64 clock interval, u8
//! activated + f64 last activation time, u8 set-since-activation, u32 number
//! of variables, then per variable a type tag (0 Real, 1 Integer, 2 Boolean, 3 String) and its
//! value (f64, i32, u8, u32 length + UTF-8), u8 has-model, u32 model state version + u32 length +
//! the model's own typed record, u64 FNV-1a checksum of all preceding bytes.
//! A buffer from another model or version, a truncated or altered one, or one whose contents
//! break the model's declared ranges is refused with the reason.

use fmu_decl::{Declared, Kind, Value, Variable};

use crate::instance::Instance;
use crate::model::{Model, ModelError};
use crate::record::{StateReader, StateWriter};
use crate::states::{FmiState, Function};
use crate::status::Status;

/// The first bytes of every serialised FMU state of this core (either FMI version).
pub const MAGIC: &[u8; 8] = b"FMUSTATE";
pub const FORMAT_VERSION: u32 = 4;

/// A copy of everything an instance is.
#[derive(Debug, Clone)]
pub struct Snapshot<M: Model> {
    pub state: FmiState,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub time: f64,
    pub last_successful_time: f64,
    pub fixed_step: Option<f64>,
    pub earliest_time: f64,
    pub completed_step: Option<f64>,
    pub clock: crate::scheduled::ClockState,
    pub terminated: bool,
    pub vars: M::Vars,
    pub model: Option<M>,
}

/// FNV-1a, 64 bit.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

fn tag(kind: Kind) -> u8 {
    match kind {
        Kind::Real => 0,
        Kind::Integer => 1,
        Kind::Boolean => 2,
        Kind::String => 3,
    }
}

fn write_opt(w: &mut StateWriter, x: Option<f64>) {
    w.bool(x.is_some());
    w.f64(x.unwrap_or(0.0));
}

fn read_opt(r: &mut StateReader, what: &str) -> Result<Option<f64>, ModelError> {
    let defined = r.bool(what)?;
    let x = r.finite(what)?;
    Ok(defined.then_some(x))
}

impl<M: Model> Snapshot<M> {
    pub fn serialize(&self, guid: &str) -> Vec<u8> {
        let mut b = Vec::with_capacity(256 + 16 * M::Vars::LEN);
        self.write_body(guid, &mut b);
        let sum = fnv1a(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        b
    }

    fn write_body(&self, guid: &str, b: &mut Vec<u8>) {
        b.extend_from_slice(MAGIC);
        let mut w = StateWriter::new(b);
        w.u32(FORMAT_VERSION);
        w.bytes(guid.as_bytes());
        w.u32(self.state.code() as u32);
        w.bool(self.terminated);
        w.f64(self.start_time);
        write_opt(&mut w, self.stop_time);
        w.f64(self.time);
        w.f64(self.last_successful_time);
        write_opt(&mut w, self.fixed_step);
        w.f64(self.earliest_time);
        write_opt(&mut w, self.completed_step);
        w.f64(self.clock.interval);
        write_opt(&mut w, self.clock.last_activation);
        w.bool(self.clock.set_since_activation);
        w.u32(M::Vars::LEN as u32);
        for i in 0..M::Vars::LEN {
            let v = self.vars.get(i).expect("index below LEN");
            w.u8(tag(v.kind()));
            match v {
                Value::Real(x) => w.f64(x),
                Value::Integer(x) => w.i32(x),
                Value::Boolean(x) => w.bool(x),
                Value::String(s) => w.bytes(s.as_bytes()),
            }
        }
        w.bool(self.model.is_some());
        let mut model = Vec::new();
        if let Some(m) = &self.model {
            m.clone().visit_state(&mut StateWriter::new(&mut model));
        }
        w.u32(M::STATE_VERSION);
        w.bytes(&model);
    }

    /// Parses a buffer written by [`Snapshot::serialize`] for the model with `guid`.
    pub fn deserialize(
        bytes: &[u8],
        guid: &str,
        table: &[Variable],
        env: &crate::model::Environment<'_>,
    ) -> Result<Self, ModelError> {
        let err = |m: &str| ModelError::new(format!("serialized FMU state refused: {m}"));
        if bytes.len() < MAGIC.len() + 12 || &bytes[..8] != MAGIC {
            return Err(err(
                "not an FMU state of this layer (bad magic or too short)",
            ));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        let mut r = StateReader::new(&body[8..]);
        let version = r.u32("format version").map_err(|e| err(&e.0))?;
        if version != FORMAT_VERSION {
            return Err(err(&format!(
                "format version {version}, this FMU reads version {FORMAT_VERSION}"
            )));
        }
        if u64::from_le_bytes(sum.try_into().unwrap()) != fnv1a(body) {
            return Err(err("checksum mismatch (truncated or altered buffer)"));
        }
        Self::read_body(&mut r, guid, table, env).map_err(|e| err(&e.0))
    }

    fn read_body(
        r: &mut StateReader,
        guid: &str,
        table: &[Variable],
        env: &crate::model::Environment<'_>,
    ) -> Result<Self, ModelError> {
        let g = r.bytes("GUID")?;
        if g != guid.as_bytes() {
            return Err(ModelError::new(format!(
                "it belongs to the model with GUID (FMI 2.0) or instantiation token (FMI 3.0) {} (this one is {guid}): another model, build or FMI version",
                String::from_utf8_lossy(g)
            )));
        }
        let code = r.u32("instance state")?;
        let state = u8::try_from(code)
            .ok()
            .and_then(FmiState::from_code)
            .ok_or_else(|| ModelError::new(format!("invalid instance state code {code}")))?;
        let terminated = r.bool("terminated flag")?;
        let start_time = r.finite("start time")?;
        let stop_time = read_opt(r, "stop time")?;
        let time = r.finite("time")?;
        let last_successful_time = r.finite("last successful time")?;
        let fixed_step = read_opt(r, "fixed step")?;
        let earliest_time = r.finite("earliest time")?;
        let completed_step = read_opt(r, "completed integrator step")?;
        let interval = r.finite("clock interval")?;
        if interval <= 0.0 {
            return Err(ModelError::new(format!(
                "clock interval {interval} is not positive"
            )));
        }
        let clock = crate::scheduled::ClockState {
            interval,
            last_activation: read_opt(r, "last activation")?,
            set_since_activation: r.bool("set-since-activation flag")?,
        };
        let n = r.u32("number of variables")? as usize;
        if n != M::Vars::LEN {
            return Err(ModelError::new(format!(
                "{n} variables where this model has {}",
                M::Vars::LEN
            )));
        }
        let mut vars = M::Vars::default();
        for (i, var) in table.iter().enumerate() {
            if r.u8("type tag")? != tag(var.kind) {
                return Err(ModelError::new(format!(
                    "variable `{}` is stored with another type",
                    var.name
                )));
            }
            let text;
            let value = match var.kind {
                Kind::Real => Value::Real(r.f64(var.name)?),
                Kind::Integer => Value::Integer(r.i32(var.name)?),
                Kind::Boolean => Value::Boolean(r.bool(var.name)?),
                Kind::String => {
                    text = std::str::from_utf8(r.bytes(var.name)?)
                        .map_err(|_| ModelError::new(format!("`{}` is not UTF-8", var.name)))?;
                    Value::String(text)
                }
            };
            if !var.is_calculated()
                && let Some(x) = value.as_f64()
            {
                if !x.is_finite() {
                    return Err(ModelError::new(format!(
                        "`{}` = {x} is not finite",
                        var.name
                    )));
                }
                if let Some(why) = var.out_of_range(x) {
                    return Err(ModelError::new(why));
                }
            }
            vars.set(i, value)
                .map_err(|e| ModelError::new(format!("`{}`: {e}", var.name)))?;
        }
        let has_model = r.bool("model flag")?;
        let model_version = r.u32("model state version")?;
        if model_version != M::STATE_VERSION {
            return Err(ModelError::new(format!(
                "model state version {model_version}, this FMU reads version {}",
                M::STATE_VERSION
            )));
        }
        let record = r.bytes("model state")?;
        r.finish()?;
        let model = if has_model {
            let mut m = M::configure_in(&vars, start_time, env)?;
            let mut mr = StateReader::new(record);
            m.visit_state(&mut mr);
            mr.finish()?;
            Some(m)
        } else {
            None
        };
        Ok(Self {
            state,
            start_time,
            stop_time,
            time,
            last_successful_time,
            fixed_step,
            earliest_time,
            completed_step,
            clock,
            terminated,
            vars,
            model,
        })
    }
}

impl<M: Model> Instance<M> {
    fn require_state_capability(&mut self, f: Function) -> Result<(), Status> {
        self.require(f)?;
        let caps = M::info().capabilities;
        let provided = match f {
            Function::SerializedFMUstateSize
            | Function::SerializeFMUstate
            | Function::DeSerializeFMUstate => caps.serialize_state,
            _ => caps.get_set_state,
        };
        if provided {
            Ok(())
        } else {
            Err(self.fail(
                Status::Error,
                self.name(f),
                "not provided (canGetAndSetFMUstate / canSerializeFMUstate = false)",
            ))
        }
    }

    /// fmi2GetFMUstate into a new snapshot.
    pub fn snapshot(&mut self) -> Result<Snapshot<M>, Status> {
        let mut snap = Snapshot {
            state: self.state,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            last_successful_time: 0.0,
            fixed_step: None,
            earliest_time: 0.0,
            completed_step: None,
            clock: self.clock,
            terminated: false,
            vars: self.vars.clone(),
            model: None,
        };
        match self.snapshot_into(&mut snap) {
            Status::Ok => Ok(snap),
            s => Err(s),
        }
    }

    /// Overwrites `snap` in place (fmi2GetFMUstate with a non-NULL state): no new allocation
    /// when the sizes match.
    pub fn snapshot_into(&mut self, snap: &mut Snapshot<M>) -> Status {
        if let Err(s) = self.require_state_capability(Function::GetFMUstate) {
            return s;
        }
        self.maybe_panic(Function::GetFMUstate);
        snap.state = self.state;
        snap.start_time = self.start_time;
        snap.stop_time = self.stop_time;
        snap.time = self.time;
        snap.last_successful_time = self.last_successful_time;
        snap.fixed_step = self.fixed_step;
        snap.earliest_time = self.earliest_time;
        snap.completed_step = self.completed_step;
        snap.clock = self.clock;
        snap.terminated = self.terminated;
        snap.vars.clone_from(&self.vars);
        match (&mut snap.model, self.model.as_deref()) {
            (Some(dst), Some(src)) => dst.clone_from(src),
            (dst, src) => *dst = src.cloned(),
        }
        Status::Ok
    }

    /// Why `snap` cannot be this instance's state: taken in a state of the other interface.
    fn foreign_state(&self, snap: &Snapshot<M>) -> Option<String> {
        (!self.interface.has(snap.state)).then(|| {
            format!(
                "the FMU state was taken in state {}, which a {} instance does not have",
                snap.state.name_in(self.version),
                self.interface.name()
            )
        })
    }

    /// fmi2SetFMUstate.
    pub fn restore(&mut self, snap: &Snapshot<M>) -> Status {
        if let Err(s) = self.require_state_capability(Function::SetFMUstate) {
            return s;
        }
        if let Some(why) = self.foreign_state(snap) {
            return self.fail(Status::Error, self.name(Function::SetFMUstate), &why);
        }
        self.maybe_panic(Function::SetFMUstate);
        self.state = snap.state;
        self.start_time = snap.start_time;
        self.stop_time = snap.stop_time;
        self.time = snap.time;
        self.last_successful_time = snap.last_successful_time;
        self.fixed_step = snap.fixed_step;
        self.earliest_time = snap.earliest_time;
        self.completed_step = snap.completed_step;
        self.clock = snap.clock;
        self.terminated = snap.terminated;
        self.vars.clone_from(&snap.vars);
        match (&mut self.model, &snap.model) {
            (Some(dst), Some(src)) => dst.as_mut().clone_from(src),
            (dst, src) => *dst = src.clone().map(Box::new),
        }
        if M::RESTORES_FAILED_STEPS {
            self.backup = None;
        } else {
            match (&mut self.backup, &self.model) {
                (Some(_), Some(_)) => {}
                (b, m) => *b = m.clone(),
            }
        }
        // Outputs are recalculated from the restored state and inputs when next read, except in
        // Clock Activation Mode, where they are those of the last activation (restored with
        // the variables; crate::scheduled) unless an input was set since.
        self.outputs_dirty =
            self.state != FmiState::ClockActivationMode || self.clock.set_since_activation;
        self.config_dirty = self.state == FmiState::InitializationMode;
        Status::Ok
    }

    /// The serialised form of `snap` for this instance's GUID (checks the capability).
    pub fn serialize(&mut self, f: Function, snap: &Snapshot<M>) -> Result<Vec<u8>, Status> {
        self.require_state_capability(f)?;
        Ok(snap.serialize(&self.guid))
    }

    /// fmi2DeSerializeFMUstate: a snapshot from bytes, or the logged reason for refusing them.
    pub fn deserialize(&mut self, bytes: &[u8]) -> Result<Snapshot<M>, Status> {
        const F: Function = Function::DeSerializeFMUstate;
        self.require_state_capability(F)?;
        let snap = Snapshot::deserialize(bytes, &self.guid, &self.table, &self.environment())
            .map_err(|e| self.fail(Status::Error, self.name(F), &e.0))?;
        match self.foreign_state(&snap) {
            None => Ok(snap),
            Some(why) => Err(self.fail(
                Status::Error,
                self.name(F),
                &format!("serialized FMU state refused: {why}"),
            )),
        }
    }
}
