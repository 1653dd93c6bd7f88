//! fmi2Boolean: a C int, like fmi2Integer, but its own Rust type, so each C type has one
//! meaning and a value other than fmi2True or fmi2False is refused.

use fmu_core::access::CValue;
use fmu_core::states::Function;
use fmu_decl::{Kind, Value};

/// fmi2Boolean as its own Rust type (it is a C int, like fmi2Integer), so each C type has one
/// meaning.
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Fmi2Bool(pub std::ffi::c_int);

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
