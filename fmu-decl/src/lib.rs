//! Model variables declared once, on the Rust field they map to.
//!
//! A struct derives [`Declared`] and puts one `#[var(...)]` attribute on each field (one per
//! element for an array field, `#[var(flatten)]` for a nested declared block). From that single
//! declaration come the variable table ([`Declared::table`]: name, type, causality, variability,
//! unit, start, bounds, description, dependencies), typed get/set by index, the struct's
//! `Default` (the start values) and a companion `<Struct>Names` value ([`Declared::NAMES`]) that
//! validation code uses to name a variable without repeating its name as a string.
//!
//! The index of a variable is its position in declaration order, nested blocks flattened; an FMI
//! layer uses it as the value reference. Nothing here knows an FMI version: the FMI 2.0 layer
//! (and a later FMI 3.0 one) turns a table into XML rows and C calls.
//!
//! ```
//! use fmu_decl::{Causality, Declared, Value};
//!
//! #[derive(Debug, Clone, PartialEq, Declared)]
//! struct Gains {
//!     /// Proportional gain
//!     #[var(start = 2.0, min = 0.0)]
//!     kp: f64,
//!     #[var(name = "k1", start = 1.0, description = "First filter gain")]
//!     #[var(name = "k2", start = 3.0, description = "Second filter gain")]
//!     k: [f64; 2],
//!     /// Measured value
//!     #[var(input, unit = "m")]
//!     y: f64,
//!     /// Command
//!     #[var(output, unit = "V", depends = ["y"])]
//!     u: f64,
//! }
//!
//! let t = Gains::table();
//! assert_eq!(t.iter().map(|v| v.name).collect::<Vec<_>>(), ["kp", "k1", "k2", "y", "u"]);
//! assert_eq!(t[3].causality, Causality::Input);
//! let mut g = Gains::default();
//! assert_eq!(g.k, [1.0, 3.0]);
//! g.set(2, Value::Real(4.0)).unwrap();
//! assert_eq!(g.get(2), Some(Value::Real(4.0)));
//! assert_eq!(Gains::NAMES.k, ["k1", "k2"]);
//! ```

pub use fmu_decl_derive::Declared;

// The derive names this crate by its path, also inside it.
extern crate self as fmu_decl;

/// The variability a variable has when its declaration names none: fixed for a parameter,
/// continuous for a Real input or output, discrete for the other types.
pub fn default_variability(causality: Causality, kind: Kind) -> Variability {
    match (causality, kind) {
        (Causality::Parameter, _) => Variability::Fixed,
        (_, Kind::Real) => Variability::Continuous,
        _ => Variability::Discrete,
    }
}

/// Causality of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    /// Calculated like an output but not for connecting: the derivatives of the continuous
    /// states.
    Local,
}

impl Causality {
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

/// Variability of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// Set before initialisation only (the default of a parameter).
    Fixed,
    /// A parameter that may also change at communication points.
    Tunable,
    /// Changes at communication points only (the default of Integer, Boolean, String inputs
    /// and outputs).
    Discrete,
    /// The default of Real inputs and outputs.
    Continuous,
}

impl Variability {
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// The type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
        }
    }
}

/// A value read from or written to a variable (strings borrowed: reading one allocates
/// nothing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value<'a> {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(&'a str),
}

impl Value<'_> {
    pub fn kind(&self) -> Kind {
        match self {
            Value::Real(_) => Kind::Real,
            Value::Integer(_) => Kind::Integer,
            Value::Boolean(_) => Kind::Boolean,
            Value::String(_) => Kind::String,
        }
    }

    /// The value as a number for range checks (Real and Integer only).
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::Real(x) => Some(x),
            Value::Integer(i) => Some(i as f64),
            _ => None,
        }
    }

    pub fn to_owned(&self) -> OwnedValue {
        match *self {
            Value::Real(x) => OwnedValue::Real(x),
            Value::Integer(i) => OwnedValue::Integer(i),
            Value::Boolean(b) => OwnedValue::Boolean(b),
            Value::String(s) => OwnedValue::String(s.to_string()),
        }
    }
}

/// An owned [`Value`]: start values, parameter sets.
#[derive(Debug, Clone, PartialEq)]
pub enum OwnedValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl OwnedValue {
    pub fn as_value(&self) -> Value<'_> {
        match self {
            OwnedValue::Real(x) => Value::Real(*x),
            OwnedValue::Integer(i) => Value::Integer(*i),
            OwnedValue::Boolean(b) => Value::Boolean(*b),
            OwnedValue::String(s) => Value::String(s),
        }
    }
}

impl std::fmt::Display for OwnedValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OwnedValue::Real(x) => write!(f, "{}", number(*x)),
            OwnedValue::Integer(i) => write!(f, "{i}"),
            OwnedValue::Boolean(b) => write!(f, "{b}"),
            OwnedValue::String(s) => write!(f, "{s:?}"),
        }
    }
}

/// A number as people read it in a message: shortest round-trip digits, in exponent form when
/// very large or small (`f64::MIN_POSITIVE` is "2.2250738585072014e-308", not 330 digits).
pub fn number(x: f64) -> String {
    let a = x.abs();
    if x != 0.0 && x.is_finite() && !(1e-4..1e15).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Makes the parameters named `names` among `rows` tunable (`#[var(flatten, tunable = [..])]`).
///
/// # Panics
/// If a name is not that of a parameter among `rows`: a declaration error, found the first
/// time the table is built.
pub fn make_tunable(rows: &mut [Variable], names: &[&str]) {
    for name in names {
        match rows.iter_mut().find(|v| v.name == *name) {
            Some(v) if v.causality == Causality::Parameter => v.variability = Variability::Tunable,
            _ => panic!(
                "tunable = [..] names `{name}`, which is no parameter of the flattened block"
            ),
        }
    }
}

/// One variable of a table.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: &'static str,
    pub kind: Kind,
    pub causality: Causality,
    pub variability: Variability,
    pub unit: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub description: &'static str,
    /// For outputs: the inputs it depends on directly (direct feedthrough).
    pub depends_on: &'static [&'static str],
    /// The start value (from the struct's `Default`); `None` for outputs and locals, which are
    /// calculated.
    pub start: Option<OwnedValue>,
    /// For the derivative of a continuous state: the state's name (the state vector of Model
    /// Exchange is the states in the order of their derivatives, [`continuous_states`]).
    pub derivative_of: Option<&'static str>,
}

impl Variable {
    /// Outputs and locals: written by the model, never set.
    pub fn is_calculated(&self) -> bool {
        matches!(self.causality, Causality::Output | Causality::Local)
    }
}

impl Variable {
    /// The reason why `value` breaks this variable's declared range, if it does.
    pub fn out_of_range(&self, value: f64) -> Option<String> {
        let below = self.min.is_some_and(|m| value < m);
        let above = self.max.is_some_and(|m| value > m);
        (below || above).then(|| {
            // The smallest positive number as a lower bound means "> 0".
            let lo = match self.min {
                None => "(-inf".to_string(),
                Some(m) if m == f64::MIN_POSITIVE => "(0".to_string(),
                Some(m) => format!("[{}", number(m)),
            };
            let hi = self
                .max
                .map_or("inf)".into(), |m| format!("{}]", number(m)));
            format!(
                "`{}` = {} is outside its range {lo}, {hi}",
                self.name,
                number(value)
            )
        })
    }
}

/// Makes a fieldless enum an Integer variable: `code()`, `from_code()` and [`Field`].
///
/// `integer_enum!(Mode { Fast = 1, Exact = 2 })` for an enum already defined with those
/// discriminants. Declare the variable's `min` and `max` to match, so an importer's out-of-range
/// value is refused with the range in the message before it reaches `from_code`.
#[macro_export]
macro_rules! integer_enum {
    ($t:ident { $($v:ident = $n:literal),+ $(,)? }) => {
        impl $t {
            /// The Integer encoding of this choice.
            pub fn code(self) -> i32 {
                self as i32
            }
            /// Decodes an Integer, or says which codes exist.
            pub fn from_code(code: i32) -> Option<Self> {
                match code {
                    $($n => Some($t::$v),)+
                    _ => None,
                }
            }
        }
        impl $crate::Field for $t {
            const KIND: $crate::Kind = $crate::Kind::Integer;
            fn get(&self) -> $crate::Value<'_> {
                $crate::Value::Integer(self.code())
            }
            fn set(&mut self, v: $crate::Value<'_>) -> Result<(), String> {
                match v {
                    $crate::Value::Integer(c) => match Self::from_code(c) {
                        Some(x) => {
                            *self = x;
                            Ok(())
                        }
                        None => Err(format!(
                            concat!("{} is not one of the codes ", $(stringify!($n), " "),+),
                            c
                        )),
                    },
                    other => Err(format!("a {} value given to an Integer variable", other.kind().name())),
                }
            }
        }
    };
}

/// A block of variables declared with `#[derive(Declared)]`.
pub trait Declared: Clone + Default + Sized + 'static {
    /// The number of variables, nested blocks included.
    const LEN: usize;
    /// The variables' names, shaped like the struct (a `<Struct>Names` value).
    type Names: Copy + 'static;
    const NAMES: Self::Names;

    /// Appends the rows in declaration order, without start values.
    fn rows(out: &mut Vec<Variable>);

    /// The value of variable `index` (`None` past the end). Allocates nothing.
    fn get(&self, index: usize) -> Option<Value<'_>>;

    /// Writes variable `index`; an error (unknown index, another type, an invalid enum code)
    /// names what was wrong and changes nothing.
    fn set(&mut self, index: usize, value: Value<'_>) -> Result<(), String>;

    /// The Real variables that one field holds from variable `index` on (the rest of an
    /// `f64` array, or one `f64`), to copy runs of them at once; `None` if `index` is no Real.
    fn reals(&self, index: usize) -> Option<&[f64]>;

    /// [`Declared::reals`], writable.
    fn reals_mut(&mut self, index: usize) -> Option<&mut [f64]>;

    /// The full table, start values included, built once per type.
    fn table() -> &'static [Variable];

    /// The index of the variable called `name`.
    fn index_of(name: &str) -> Option<usize> {
        Self::table().iter().position(|v| v.name == name)
    }

    /// Writes the variable called `name` (parameter sets, command lines).
    fn set_named(&mut self, name: &str, value: Value<'_>) -> Result<(), String> {
        let i = Self::index_of(name).ok_or_else(|| format!("no variable named `{name}`"))?;
        self.set(i, value).map_err(|e| format!("`{name}`: {e}"))
    }
}

/// Builds the table of `T` from its rows and the start values of `T::default()` (used by the
/// derived [`Declared::table`]).
pub fn build_table<T: Declared>() -> Vec<Variable> {
    let mut rows = Vec::with_capacity(T::LEN);
    T::rows(&mut rows);
    let defaults = T::default();
    for (i, row) in rows.iter_mut().enumerate() {
        if !row.is_calculated() {
            row.start = defaults.get(i).map(|v| v.to_owned());
        }
    }
    rows
}

mod check;
mod field;
pub use check::{check_table, continuous_states};
pub use field::Field;
pub mod state;

#[cfg(test)]
mod tests;

/// A unit with its exponents of the SI base units, as unit definitions declare it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Unit {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub a: i32,
    pub rad: i32,
}

impl Unit {
    /// `Unit::new("V", [1, 2, -3, -1, 0])`: exponents of kg, m, s, A, rad.
    pub const fn new(name: &'static str, [kg, m, s, a, rad]: [i32; 5]) -> Self {
        Self {
            name,
            kg,
            m,
            s,
            a,
            rad,
        }
    }
}
