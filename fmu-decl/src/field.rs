//! The Rust types a declared variable can be: how each reads and writes its [`Value`].

use crate::{Kind, Value};

/// A Rust type that holds one variable's value: `f64` (Real), `i32` (Integer), `bool`
/// (Boolean), `String` (String), or an enum declared with [`integer_enum!`] (Integer).
pub trait Field {
    const KIND: Kind;
    fn get(&self) -> Value<'_>;
    /// Writes `v`; an error (a value of another type, an invalid enum code) changes nothing.
    fn set(&mut self, v: Value<'_>) -> Result<(), String>;

    /// `s` as Reals, for a Real field (`None` for every other type).
    fn as_reals(s: &[Self]) -> Option<&[f64]>
    where
        Self: Sized,
    {
        let _ = s;
        None
    }

    /// `s` as writable Reals, for a Real field.
    fn as_reals_mut(s: &mut [Self]) -> Option<&mut [f64]>
    where
        Self: Sized,
    {
        let _ = s;
        None
    }
}

fn mismatch(want: Kind, got: &Value<'_>) -> String {
    format!(
        "a {} value given to a {} variable",
        got.kind().name(),
        want.name()
    )
}

impl Field for f64 {
    const KIND: Kind = Kind::Real;
    fn get(&self) -> Value<'_> {
        Value::Real(*self)
    }
    fn set(&mut self, v: Value<'_>) -> Result<(), String> {
        match v {
            Value::Real(x) => {
                *self = x;
                Ok(())
            }
            other => Err(mismatch(Kind::Real, &other)),
        }
    }
    fn as_reals(s: &[f64]) -> Option<&[f64]> {
        Some(s)
    }
    fn as_reals_mut(s: &mut [f64]) -> Option<&mut [f64]> {
        Some(s)
    }
}

impl Field for i32 {
    const KIND: Kind = Kind::Integer;
    fn get(&self) -> Value<'_> {
        Value::Integer(*self)
    }
    fn set(&mut self, v: Value<'_>) -> Result<(), String> {
        match v {
            Value::Integer(x) => {
                *self = x;
                Ok(())
            }
            other => Err(mismatch(Kind::Integer, &other)),
        }
    }
}

impl Field for bool {
    const KIND: Kind = Kind::Boolean;
    fn get(&self) -> Value<'_> {
        Value::Boolean(*self)
    }
    fn set(&mut self, v: Value<'_>) -> Result<(), String> {
        match v {
            Value::Boolean(x) => {
                *self = x;
                Ok(())
            }
            other => Err(mismatch(Kind::Boolean, &other)),
        }
    }
}

impl Field for String {
    const KIND: Kind = Kind::String;
    fn get(&self) -> Value<'_> {
        Value::String(self)
    }
    fn set(&mut self, v: Value<'_>) -> Result<(), String> {
        match v {
            Value::String(s) => {
                self.clear();
                self.push_str(s);
                Ok(())
            }
            other => Err(mismatch(Kind::String, &other)),
        }
    }
}
