//! The variable table: one row per FMI variable. It is the single source of truth for the
//! binary (value references, start values, checks) and for `modelDescription.xml`.

/// FMI 2.0 causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
}

impl Causality {
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
        }
    }
}

/// FMI 2.0 variability (the ones these FMUs use).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// Set before initialisation only.
    Fixed,
    /// Changes at communication points only (inputs of type Integer).
    Discrete,
    Continuous,
}

impl Variability {
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// Type and start value of a variable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    /// A Real with this start value (`None` for calculated outputs).
    Real(Option<f64>),
    Integer(i32),
}

/// One row of a variable table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variable {
    pub name: &'static str,
    /// Value reference, dense per type (0, 1, 2, ... among the Reals, and among the Integers).
    pub vr: u32,
    pub causality: Causality,
    pub variability: Variability,
    pub start: Start,
    pub unit: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub description: &'static str,
    /// For outputs: the names of the inputs it depends on directly (FMI `dependencies`).
    pub depends_on: &'static [&'static str],
}

impl Variable {
    /// A Real parameter (fixed, initial exact).
    pub const fn parameter(
        name: &'static str,
        vr: u32,
        start: f64,
        unit: Option<&'static str>,
        description: &'static str,
    ) -> Self {
        Self {
            name,
            vr,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            start: Start::Real(Some(start)),
            unit,
            min: None,
            max: None,
            description,
            depends_on: &[],
        }
    }

    /// An Integer parameter (a variant switch) taking values `min..=max`.
    pub const fn switch(
        name: &'static str,
        vr: u32,
        start: i32,
        min: i32,
        max: i32,
        description: &'static str,
    ) -> Self {
        Self {
            name,
            vr,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            start: Start::Integer(start),
            unit: None,
            min: Some(min as f64),
            max: Some(max as f64),
            description,
            depends_on: &[],
        }
    }

    /// A continuous Real input.
    pub const fn input(
        name: &'static str,
        vr: u32,
        start: f64,
        unit: Option<&'static str>,
        description: &'static str,
    ) -> Self {
        Self {
            name,
            vr,
            causality: Causality::Input,
            variability: Variability::Continuous,
            start: Start::Real(Some(start)),
            unit,
            min: None,
            max: None,
            description,
            depends_on: &[],
        }
    }

    /// A continuous Real output depending directly on the inputs `depends_on`.
    pub const fn output(
        name: &'static str,
        vr: u32,
        unit: Option<&'static str>,
        description: &'static str,
        depends_on: &'static [&'static str],
    ) -> Self {
        Self {
            name,
            vr,
            causality: Causality::Output,
            variability: Variability::Continuous,
            start: Start::Real(None),
            unit,
            min: None,
            max: None,
            description,
            depends_on,
        }
    }

    /// The same variable with bounds.
    pub const fn bounded(mut self, min: Option<f64>, max: Option<f64>) -> Self {
        self.min = min;
        self.max = max;
        self
    }

    pub fn is_real(&self) -> bool {
        matches!(self.start, Start::Real(_))
    }
}

/// The default experiment of the model description.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperiment {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
}

/// Everything static about a model.
#[derive(Debug, Clone, Copy)]
pub struct ModelInfo {
    pub model_name: &'static str,
    /// Also the name of the shared library and of the .fmu file.
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub version: &'static str,
    pub variables: &'static [Variable],
    pub default_experiment: DefaultExperiment,
    /// HTML fragment for documentation/index.html: the model's equations.
    pub documentation: &'static str,
}

impl ModelInfo {
    /// The Real variables indexed by value reference, and likewise the Integers.
    pub fn by_type(&self) -> (Vec<&'static Variable>, Vec<&'static Variable>) {
        let mut reals: Vec<&Variable> = self.variables.iter().filter(|v| v.is_real()).collect();
        let mut ints: Vec<&Variable> = self.variables.iter().filter(|v| !v.is_real()).collect();
        reals.sort_by_key(|v| v.vr);
        ints.sort_by_key(|v| v.vr);
        (reals, ints)
    }

    /// The names of the Real variables with value references `vrs`, in that order.
    pub fn real_names(&self, vrs: std::ops::RangeInclusive<u32>) -> Vec<&'static str> {
        let (reals, _) = self.by_type();
        vrs.filter_map(|k| reals.get(k as usize).map(|v| v.name))
            .collect()
    }

    /// Checks the table's invariants: unique names, dense value references per type, start
    /// values inside bounds, dependencies naming inputs. Tests of every model call it.
    pub fn check(&self) -> Result<(), String> {
        let mut names = std::collections::HashSet::new();
        for v in self.variables {
            if !names.insert(v.name) {
                return Err(format!("variable name `{}` appears twice", v.name));
            }
            if v.description.is_empty() {
                return Err(format!("variable `{}` has no description", v.name));
            }
        }
        let (reals, ints) = self.by_type();
        for (kind, list) in [("Real", &reals), ("Integer", &ints)] {
            for (i, v) in list.iter().enumerate() {
                if v.vr as usize != i {
                    return Err(format!(
                        "{kind} value references are not dense: `{}` has {} at position {i}",
                        v.name, v.vr
                    ));
                }
            }
        }
        for v in self.variables {
            let start = match v.start {
                Start::Real(s) => s,
                Start::Integer(i) => Some(i as f64),
            };
            if let Some(s) = start
                && (v.min.is_some_and(|m| s < m) || v.max.is_some_and(|m| s > m))
            {
                return Err(format!("start value of `{}` is outside its bounds", v.name));
            }
            for dep in v.depends_on {
                let ok = self
                    .variables
                    .iter()
                    .any(|w| w.name == *dep && w.causality == Causality::Input);
                if !ok {
                    return Err(format!(
                        "`{}` depends on `{dep}`, which is not an input",
                        v.name
                    ));
                }
            }
            if v.causality != Causality::Output && !v.depends_on.is_empty() {
                return Err(format!(
                    "`{}` is not an output but declares dependencies",
                    v.name
                ));
            }
        }
        Ok(())
    }
}
