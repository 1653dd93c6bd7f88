//! The C value types of the getters and setters (f64 and i32 in both versions; each version's
//! Boolean is its layer's own type): how each maps to a declared variable's value.

use fmu_decl::{Declared, Kind, Value, Variable};

use crate::model::Model;
use crate::states::Function;

/// A C value type with its own value-reference space: fmi2Real / fmi3Float64, fmi2Integer /
/// fmi3Int32, and each version's Boolean.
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

/// A value as a message shows it.
pub fn shown(v: Value<'_>) -> String {
    v.to_owned().to_string()
}

/// A calculated value kept to be put back.
#[derive(Debug, Clone)]
pub(crate) enum Kept {
    None,
    Real(f64),
    Integer(i32),
    Boolean(bool),
    /// Its buffer is reused: a String output allocates only when it outgrows it.
    String(String),
}

/// Keeps the values of the variables `refs` of `vars` in `kept` (without allocating, but for a
/// String longer than any kept before).
pub(crate) fn keep<V: fmu_decl::Declared>(refs: &[usize], vars: &V, kept: &mut [Kept]) {
    for (k, &i) in kept.iter_mut().zip(refs) {
        match (vars.get(i), &mut *k) {
            (Some(Value::String(s)), Kept::String(buf)) => {
                buf.clear();
                buf.push_str(s);
            }
            (Some(Value::String(s)), _) => *k = Kept::String(s.to_string()),
            (Some(Value::Real(x)), _) => *k = Kept::Real(x),
            (Some(Value::Integer(x)), _) => *k = Kept::Integer(x),
            (Some(Value::Boolean(x)), _) => *k = Kept::Boolean(x),
            (None, _) => *k = Kept::None,
        }
    }
}

/// Puts the values [`keep`] kept back into `vars`.
pub(crate) fn put_back<V: fmu_decl::Declared>(refs: &[usize], vars: &mut V, kept: &[Kept]) {
    for (k, &i) in kept.iter().zip(refs) {
        let value = match k {
            Kept::Real(x) => Value::Real(*x),
            Kept::Integer(x) => Value::Integer(*x),
            Kept::Boolean(x) => Value::Boolean(*x),
            Kept::String(s) => Value::String(s),
            Kept::None => continue,
        };
        vars.set(i, value)
            .expect("a kept value has its variable's type");
    }
}

/// The message for the first output of `vars` that is a non-finite Real, if any.
pub(crate) fn non_finite_output<M: Model>(
    table: &[Variable],
    outputs: &[usize],
    vars: &M::Vars,
) -> Option<String> {
    outputs.iter().find_map(|&i| {
        let v = &table[i];
        let bad = matches!(vars.get(i), Some(Value::Real(x)) if !x.is_finite());
        bad.then(|| {
            format!(
                "output `{}` evaluated to {} for the present inputs; not handed on",
                v.name,
                shown(vars.get(i).unwrap())
            )
        })
    })
}
