//! The C value types of fmi2Get/Set: how each maps to a declared variable's value.

use fmu_decl::{Kind, Value};

use crate::states::Function;

/// fmi2Boolean as its own Rust type (it is a C int, like fmi2Integer), so each C type has one
/// meaning.
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Fmi2Bool(pub std::ffi::c_int);

/// A C value type with its own value-reference space: fmi2Real, fmi2Integer, fmi2Boolean.
pub trait CValue: Copy + 'static {
    const KIND: Kind;
    const GET: Function;
    const SET: Function;
    /// From a value of kind [`CValue::KIND`].
    fn from_value(v: Value<'_>) -> Self;
    /// To a value, or the value and why it is not one ("NaN is not a finite number").
    fn to_value(self) -> Result<Value<'static>, String>;
}

impl CValue for f64 {
    const KIND: Kind = Kind::Real;
    const GET: Function = Function::GetReal;
    const SET: Function = Function::SetReal;
    fn from_value(v: Value<'_>) -> Self {
        match v {
            Value::Real(x) => x,
            _ => f64::NAN,
        }
    }
    fn to_value(self) -> Result<Value<'static>, String> {
        if self.is_finite() {
            Ok(Value::Real(self))
        } else {
            Err(format!("{self} is not a finite number"))
        }
    }
}

impl CValue for i32 {
    const KIND: Kind = Kind::Integer;
    const GET: Function = Function::GetInteger;
    const SET: Function = Function::SetInteger;
    fn from_value(v: Value<'_>) -> Self {
        match v {
            Value::Integer(i) => i,
            _ => 0,
        }
    }
    fn to_value(self) -> Result<Value<'static>, String> {
        Ok(Value::Integer(self))
    }
}

impl CValue for Fmi2Bool {
    const KIND: Kind = Kind::Boolean;
    const GET: Function = Function::GetBoolean;
    const SET: Function = Function::SetBoolean;
    fn from_value(v: Value<'_>) -> Self {
        Fmi2Bool(matches!(v, Value::Boolean(true)) as std::ffi::c_int)
    }
    fn to_value(self) -> Result<Value<'static>, String> {
        match self.0 {
            0 => Ok(Value::Boolean(false)),
            1 => Ok(Value::Boolean(true)),
            b => Err(format!("{b} is neither fmi2True (1) nor fmi2False (0)")),
        }
    }
}

/// A value as a message shows it.
pub fn shown(v: Value<'_>) -> String {
    v.to_owned().to_string()
}
