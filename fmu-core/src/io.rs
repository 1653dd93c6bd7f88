//! fmi2Get* and fmi2Set* of an instance: every value reference, type, causality, variability
//! and value is checked against the model's declared table before anything is read or written,
//! so a refused call changes nothing.

use std::ffi::CString;

use fmu_decl::{Causality, Declared, Kind, Value, Variability, Variable};

use crate::access::CValue;
use crate::instance::Instance;
use crate::model::Model;
use crate::states::{FmiState, Function, Version};
use crate::status::Status;

/// The row of value reference `vr` if it is a variable of type `kind`, else the message.
fn row_of(vr: u32, kind: Kind, table: &[Variable]) -> Result<&Variable, String> {
    match table.get(vr as usize) {
        Some(v) if v.kind == kind => Ok(v),
        Some(v) => Err(format!(
            "unknown {} value reference {vr} (it is the {} variable `{}`)",
            kind.name(),
            v.kind.name(),
            v.name
        )),
        None => Err(format!("unknown {} value reference {vr}", kind.name())),
    }
}

impl<M: Model> Instance<M> {
    /// Why a variable without a start value cannot be read now (in Instantiated, where FMI 3.0
    /// allows reading start values only).
    pub fn no_start_value(&self, name: &str) -> String {
        format!(
            "`{name}` has no start value to read in state {} (it is calculated from {} on)",
            self.state.name_in(self.version),
            self.name(Function::EnterInitializationMode)
        )
    }

    /// Checks every reference of a get; refreshes outputs if one is asked for.
    fn prepare_get(&mut self, f: Function, kind: Kind, vrs: &[u32]) -> Result<(), Status> {
        self.require(f)?;
        if let Some(why) = self.get_refusal() {
            return Err(self.fail(Status::Error, self.name(f), &why));
        }
        let table = self.table.clone();
        let (mut needs_outputs, mut needs_derivatives, mut needs_states) = (false, false, false);
        for &vr in vrs {
            let why = match row_of(vr, kind, &table) {
                Ok(v) if self.state == FmiState::Instantiated && v.start.is_none() => {
                    self.no_start_value(v.name)
                }
                Ok(v) => {
                    needs_outputs |= v.is_calculated();
                    needs_derivatives |= v.derivative_of.is_some();
                    needs_states |= self.state_position[vr as usize].is_some();
                    continue;
                }
                Err(msg) => msg,
            };
            return Err(self.fail(Status::Error, self.name(f), &why));
        }
        self.maybe_panic(f);
        if needs_derivatives {
            self.refresh_derivatives(f)?;
        } else if needs_outputs {
            self.refresh_outputs(f)?;
        }
        if needs_states {
            self.refresh_states(f)?;
        }
        Ok(())
    }

    /// fmi2GetReal, fmi2GetInteger, fmi2GetBoolean.
    pub fn get<T: CValue>(&mut self, vrs: &[u32], out: &mut [T]) -> Status {
        if let Err(s) = self.prepare_get(T::GET, T::KIND, vrs) {
            return s;
        }
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = T::from_value(self.vars.get(vr as usize).expect("checked reference"));
        }
        Status::Ok
    }

    /// fmi2GetString: the pointers stay valid until the next fmi2GetString of this instance.
    pub fn get_strings(&mut self, vrs: &[u32], out: &mut [*const std::ffi::c_char]) -> Status {
        if let Err(s) = self.prepare_get(Function::GetString, Kind::String, vrs) {
            return s;
        }
        self.strings.clear();
        for &vr in vrs {
            let s = match self.vars.get(vr as usize) {
                Some(Value::String(s)) => s,
                _ => "",
            };
            self.strings
                .push(CString::new(s.replace('\0', "?")).unwrap_or_default());
        }
        for (o, s) in out.iter_mut().zip(&self.strings) {
            *o = s.as_ptr();
        }
        Status::Ok
    }

    /// Whether fmi3SetFloat64 may set continuous states now: FMI 3.0 allows it in Event Mode
    /// (section 2.3.5, states with reinit = false, which all of this layer's are) and
    /// Continuous-Time Mode (section 3.2.1); FMI 2.0 sets states only through
    /// fmi2SetContinuousStates.
    fn states_settable(&self) -> bool {
        self.version == Version::Fmi3
            && matches!(
                self.state,
                FmiState::EventMode | FmiState::ContinuousTimeMode
            )
    }

    /// The reason why `var` (value reference `vr`) may not be set to `value` now, if any.
    fn settable(&self, vr: usize, var: &Variable, value: Value<'_>) -> Option<String> {
        if self.state_position[vr].is_some() && self.states_settable() {
            return value.as_f64().and_then(|x| var.out_of_range(x));
        }
        let continuous_time = match self.version {
            Version::Fmi2 => "in ContinuousTimeMode only those can be set (FMI 2.0 section 3.2.3)",
            Version::Fmi3 => {
                "in ContinuousTimeMode only those and continuous states can be set (FMI 3.0 section 3.2.1)"
            }
        };
        match var.causality {
            Causality::Output | Causality::Local => {
                return Some(format!(
                    "`{}` is {} and cannot be set",
                    var.name,
                    if var.causality == Causality::Output {
                        "an output"
                    } else {
                        "a local variable"
                    }
                ));
            }
            _ if self.state == FmiState::ContinuousTimeMode
                && !(var.causality == Causality::Input
                    && var.variability == Variability::Continuous) =>
            {
                return Some(format!(
                    "`{}` is not a continuous-time input: {continuous_time}; set it in EventMode",
                    var.name
                ));
            }
            Causality::Parameter
                if var.variability == Variability::Fixed
                    && !matches!(
                        self.state,
                        FmiState::Instantiated | FmiState::InitializationMode
                    ) =>
            {
                return Some(format!(
                    "`{}` is a fixed parameter: set it before {} (or after {})",
                    var.name,
                    self.name(Function::ExitInitializationMode),
                    self.name(Function::Reset)
                ));
            }
            _ => {}
        }
        value.as_f64().and_then(|x| var.out_of_range(x))
    }

    /// Checks every (reference, value) pair of a set; Ok(true) when a parameter is among them.
    fn check_set<'v>(
        &mut self,
        f: Function,
        kind: Kind,
        pairs: impl Iterator<Item = (u32, Result<Value<'v>, String>)>,
    ) -> Result<bool, Status> {
        self.require(f)?;
        let table = self.table.clone();
        let mut parameter = false;
        for (vr, value) in pairs {
            let why = match (row_of(vr, kind, &table), value) {
                (Err(msg), _) => Some(msg),
                (Ok(var), Err(bad)) => Some(format!("`{}` = {bad}", var.name)),
                (Ok(var), Ok(v)) => {
                    parameter |= var.causality == Causality::Parameter;
                    self.settable(vr as usize, var, v)
                }
            };
            if let Some(why) = why {
                return Err(self.fail(Status::Error, self.name(f), &why));
            }
        }
        Ok(parameter)
    }

    /// The variables as they are, if a set that touches a parameter (`parameter`) is one of a
    /// running instance: the tunable parameters it sets are then applied to the model
    /// ([`Instance::retune`]), and put back if the model refuses them.
    fn retuning(&self, parameter: bool) -> Option<M::Vars> {
        let running = !matches!(
            self.state,
            FmiState::Instantiated | FmiState::InitializationMode
        );
        (parameter && running && self.model.is_some()).then(|| self.vars.clone())
    }

    /// [`Model::retune`] with the values just written, for a set [`Instance::retuning`] saw;
    /// if the model refuses them, the variables of `before` come back and the set is an error
    /// naming the rule.
    fn retune(&mut self, f: Function, before: Option<M::Vars>) -> Result<(), Status> {
        let (Some(before), Some(model)) = (before, self.model.as_mut()) else {
            return Ok(());
        };
        match model.retune(&self.vars) {
            Ok(()) => {
                // The step's rollback copy takes the model's shape now, so that the next
                // step's copy into it allocates nothing (a sensor's delay line that grew).
                if let Some(backup) = self.backup.as_mut() {
                    backup.clone_from(model);
                }
                Ok(())
            }
            Err(e) => {
                self.vars = before;
                Err(self.fail(Status::Error, self.name(f), &e.0))
            }
        }
    }

    fn after_set(&mut self, f: Function, touched_parameter: bool) {
        self.outputs_dirty = true;
        self.note_set();
        if self.state == FmiState::InitializationMode || touched_parameter {
            self.config_dirty = true;
        }
        self.maybe_panic(f);
    }

    /// fmi2SetReal, fmi2SetInteger, fmi2SetBoolean and their FMI 3.0 counterparts; all or
    /// nothing. Continuous states among them (FMI 3.0 Model Exchange) go into the model's state
    /// vector first, which the model may refuse as a whole.
    pub fn set<T: CValue>(&mut self, vrs: &[u32], vals: &[T]) -> Status {
        let pairs = vrs.iter().zip(vals).map(|(&vr, &v)| (vr, v.to_value()));
        let parameter = match self.check_set(T::SET, T::KIND, pairs) {
            Ok(p) => p,
            Err(s) => return s,
        };
        if self.states_settable()
            && vrs
                .iter()
                .any(|&vr| self.state_position[vr as usize].is_some())
        {
            let s = self.set_some_states(T::SET, vrs, vals);
            if s != Status::Ok {
                return s;
            }
        }
        let before = self.retuning(parameter);
        for (&vr, &v) in vrs.iter().zip(vals) {
            if self.state_position[vr as usize].is_some() {
                continue;
            }
            let value = v.to_value().expect("checked value");
            if let Err(e) = self.vars.set(vr as usize, value) {
                // The declaration's bounds admit a value its field refuses: a bug of the model.
                panic!("value reference {vr} passed the checks but was refused: {e}");
            }
        }
        if let Err(s) = self.retune(T::SET, before) {
            return s;
        }
        self.after_set(T::SET, parameter);
        Status::Ok
    }

    /// fmi2SetString; all or nothing. A NULL string is refused.
    pub fn set_strings(&mut self, vrs: &[u32], vals: &[Option<&str>]) -> Status {
        let pairs = vrs.iter().zip(vals).map(|(&vr, v)| {
            (
                vr,
                v.map(Value::String)
                    .ok_or_else(|| "NULL or not UTF-8 (give \"\" for an empty string)".to_string()),
            )
        });
        let parameter = match self.check_set(Function::SetString, Kind::String, pairs) {
            Ok(p) => p,
            Err(s) => return s,
        };
        let before = self.retuning(parameter);
        for (&vr, v) in vrs.iter().zip(vals) {
            let value = Value::String(v.expect("checked value"));
            if let Err(e) = self.vars.set(vr as usize, value) {
                panic!("value reference {vr} passed the checks but was refused: {e}");
            }
        }
        if let Err(s) = self.retune(Function::SetString, before) {
            return s;
        }
        self.after_set(Function::SetString, parameter);
        Status::Ok
    }
}
