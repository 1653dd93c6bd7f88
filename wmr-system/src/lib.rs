//! The co-simulated systems of the project, described once (`systems/*.toml`: components,
//! connections, parameter sets, default experiment), and the exchange every Rust master runs
//! over such a description. The fmpy harness sees the same files through `wmr-cosim --describe`
//! and `--plan`.
//!
//! Nothing here knows an FMI version or an importer: a master hands [`Wiring::new`] the value
//! references of its components' variables, and [`Wiring::exchange`] drives any [`Slave`]
//! (module `wiring`).

use std::collections::BTreeMap;
use std::sync::LazyLock;

use serde::Deserialize;

/// A system: components (FMUs by model identifier), connections, parameter sets.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct System {
    pub name: String,
    pub description: String,
    pub experiment: Experiment,
    #[serde(rename = "component")]
    pub components: Vec<Component>,
    #[serde(rename = "connection", default)]
    pub connections: Vec<Connection>,
    #[serde(rename = "parameter_set", default)]
    pub parameter_sets: Vec<ParameterSet>,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
}

/// One FMU instance of a system, in evaluation order.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Component {
    pub name: String,
    /// The model identifier: the FMU is `<fmu>.fmu`.
    pub fmu: String,
    /// Prefix of the component's outputs in recorded signals.
    #[serde(default)]
    pub signal_prefix: String,
}

/// `from = "plant.x"`, `to = "controller.x"`: an output feeds an input.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Connection {
    pub from: String,
    pub to: String,
}

/// A value as a system file or a command line writes it; the master converts it to the
/// variable's declared type.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Literal {
    Boolean(bool),
    Integer(i64),
    Real(f64),
    String(String),
}

impl std::fmt::Display for Literal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Literal::Boolean(b) => write!(f, "{b}"),
            Literal::Integer(i) => write!(f, "{i}"),
            Literal::Real(x) => write!(f, "{x:?}"),
            Literal::String(s) => write!(f, "{s:?}"),
        }
    }
}

impl Literal {
    /// The value as a `--set COMPONENT.NAME=VALUE` item writes it: a text that
    /// [`parse_literal`] reads back as this value (a string that reads as a number or a
    /// boolean cannot be written so, and is written as it is).
    pub fn item_text(&self) -> String {
        match self {
            Literal::String(s) => s.clone(),
            other => other.to_string(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSet {
    pub name: String,
    pub description: String,
    /// "component.variable" -> value.
    pub values: BTreeMap<String, Literal>,
}

/// One value to set on one component's variable before initialisation.
#[derive(Debug, Clone, PartialEq)]
pub struct Binding {
    pub component: usize,
    pub name: String,
    pub value: Literal,
}

static CLOSED_LOOP: LazyLock<System> = LazyLock::new(|| {
    System::from_toml(include_str!("../../systems/wmr_closed_loop.toml"))
        .expect("systems/wmr_closed_loop.toml is valid (tested)")
});

static HIL_LOOP: LazyLock<System> = LazyLock::new(|| {
    System::from_toml(include_str!("../../systems/wmr_hil_loop.toml"))
        .expect("systems/wmr_hil_loop.toml is valid (tested)")
});

static TRAJECTORY_LOOP: LazyLock<System> = LazyLock::new(|| {
    System::from_toml(include_str!("../../systems/wmr_trajectory_loop.toml"))
        .expect("systems/wmr_trajectory_loop.toml is valid (tested)")
});

static TRAJECTORY_HIL_LOOP: LazyLock<System> = LazyLock::new(|| {
    System::from_toml(include_str!("../../systems/wmr_trajectory_hil_loop.toml"))
        .expect("systems/wmr_trajectory_hil_loop.toml is valid (tested)")
});

impl System {
    /// The bench loop on any path: reference robot, plant, sensor, controller.
    pub fn trajectory_hil_loop() -> &'static System {
        &TRAJECTORY_HIL_LOOP
    }

    /// The loop on any path: reference robot, plant, controller (reference = 2).
    pub fn trajectory_loop() -> &'static System {
        &TRAJECTORY_LOOP
    }

    /// The closed loop of section V: plant and controller.
    pub fn closed_loop() -> &'static System {
        &CLOSED_LOOP
    }

    /// The loop on a bench: plant, sensor, controller.
    pub fn hil_loop() -> &'static System {
        &HIL_LOOP
    }

    /// Parses and checks a system file: every connection and binding names a component and a
    /// variable, every input is fed at most once, the experiment is sane.
    pub fn from_toml(text: &str) -> Result<System, String> {
        let s: System = toml::from_str(text).map_err(|e| e.to_string())?;
        let e = s.experiment;
        if !(e.start.is_finite() && e.step > 0.0 && e.stop > e.start) {
            return Err(format!(
                "experiment {e:?}: need finite start < stop and step > 0"
            ));
        }
        for c in &s.connections {
            s.endpoint(&c.from)?;
            s.endpoint(&c.to)?;
            if s.connections.iter().filter(|d| d.to == c.to).count() > 1 {
                return Err(format!("input {} is fed by more than one connection", c.to));
            }
        }
        for p in &s.parameter_sets {
            for key in p.values.keys() {
                s.endpoint(key)
                    .map_err(|e| format!("parameter set {}: {e}", p.name))?;
            }
        }
        Ok(s)
    }

    pub fn component_index(&self, name: &str) -> Option<usize> {
        self.components.iter().position(|c| c.name == name)
    }

    /// "component.variable" -> (component index, variable name).
    pub fn endpoint<'a>(&self, key: &'a str) -> Result<(usize, &'a str), String> {
        let (comp, var) = key
            .split_once('.')
            .filter(|(_, v)| !v.is_empty())
            .ok_or_else(|| format!("{key:?}: expected COMPONENT.VARIABLE"))?;
        let i = self.component_index(comp).ok_or_else(|| {
            format!(
                "{key:?}: no component {comp:?} (components: {})",
                self.component_names()
            )
        })?;
        Ok((i, var))
    }

    fn component_names(&self) -> String {
        let names: Vec<_> = self.components.iter().map(|c| c.name.as_str()).collect();
        names.join(", ")
    }

    /// The parameter set called `name`, or an error listing the sets.
    pub fn parameter_set(&self, name: &str) -> Result<&ParameterSet, String> {
        self.parameter_sets
            .iter()
            .find(|p| p.name == name)
            .ok_or_else(|| {
                let names: Vec<_> = self
                    .parameter_sets
                    .iter()
                    .map(|p| p.name.as_str())
                    .collect();
                format!(
                    "unknown parameter set {name:?} (one of {})",
                    names.join(", ")
                )
            })
    }

    /// The bindings of parameter set `set`, then of the `component.NAME=VALUE` items (a later
    /// value of the same variable replaces an earlier one in place).
    pub fn bindings(&self, set: &str, items: &[String]) -> Result<Vec<Binding>, String> {
        let mut out: Vec<Binding> = Vec::new();
        let mut put = |b: Binding| match out
            .iter_mut()
            .find(|x| x.component == b.component && x.name == b.name)
        {
            Some(slot) => slot.value = b.value,
            None => out.push(b),
        };
        for (key, value) in &self.parameter_set(set)?.values {
            let (component, name) = self.endpoint(key)?;
            put(Binding {
                component,
                name: name.to_string(),
                value: value.clone(),
            });
        }
        for item in items {
            let bad = |m: String| format!("--set {item:?}: {m}");
            let (key, text) = item
                .split_once('=')
                .ok_or_else(|| bad(format!("expected {}.NAME=VALUE", self.component_names())))?;
            let (component, name) = self.endpoint(key).map_err(bad)?;
            put(Binding {
                component,
                name: name.to_string(),
                value: parse_literal(text.trim()),
            });
        }
        Ok(out)
    }
}

/// A command-line value: an integer, a number, true/false, or else a string.
pub fn parse_literal(text: &str) -> Literal {
    if let Ok(i) = text.parse::<i64>() {
        Literal::Integer(i)
    } else if let Ok(x) = text.parse::<f64>() {
        Literal::Real(x)
    } else if let Ok(b) = text.parse::<bool>() {
        Literal::Boolean(b)
    } else {
        Literal::String(text.to_string())
    }
}

mod wiring;

pub use wiring::{Call, Phase, Scheme, Slave, Wiring};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_closed_loop_file_is_valid() {
        let s = System::closed_loop();
        assert_eq!(s.components.len(), 2);
        assert_eq!(s.connections.len(), 5);
        let names: Vec<_> = s.parameter_sets.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "proposed",
                "ism",
                "hgo",
                "output_error",
                "long_step",
                "pose_noise",
                "recommended"
            ]
        );
        let b = s.bindings("ism", &["controller.l2=40".into()]).unwrap();
        assert_eq!(b[0].name, "sliding_surface");
        assert_eq!(b[0].value, Literal::Integer(2));
        assert_eq!(b[1].value, Literal::Integer(40));
    }

    #[test]
    fn the_trajectory_loop_file_is_valid() {
        let s = System::trajectory_loop();
        assert_eq!(s.components[0].fmu, "wmr_reference");
        assert_eq!(s.connections.len(), 10);
        for p in &s.parameter_sets {
            let b = s.bindings(&p.name, &[]).unwrap();
            assert!(
                b.iter()
                    .any(|b| b.name == "reference" && b.value == Literal::Integer(2)),
                "{}",
                p.name
            );
        }
    }

    /// The set `recommended` is written in both loops (a user of either finds it by name); its
    /// controller values are one setting, so the two must not drift apart.
    #[test]
    fn both_loops_recommend_the_same_controller_values() {
        let closed = &System::closed_loop()
            .parameter_set("recommended")
            .unwrap()
            .values;
        let mut on_paths = System::trajectory_loop()
            .parameter_set("recommended")
            .unwrap()
            .values
            .clone();
        assert_eq!(
            on_paths.remove("controller.reference"),
            Some(Literal::Integer(2))
        );
        assert_eq!(&on_paths, closed);
    }

    #[test]
    fn the_trajectory_hil_loop_file_is_valid_and_takes_the_trajectory_loops_paths() {
        let bench = System::trajectory_hil_loop();
        assert_eq!(bench.connections.len(), 13);
        for p in &System::trajectory_loop().parameter_sets {
            let items: Vec<String> = p
                .values
                .iter()
                .map(|(k, v)| format!("{k}={}", v.item_text()))
                .collect();
            bench.bindings("bench_ideal", &items).unwrap();
        }
    }

    #[test]
    fn the_hil_loop_file_is_valid() {
        let s = System::hil_loop();
        assert_eq!(s.components.len(), 3);
        assert_eq!(s.connections.len(), 8);
        let b = s.bindings("saturated_12V", &[]).unwrap();
        assert!(
            b.iter()
                .any(|b| b.name == "saturate" && b.value == Literal::Boolean(true))
        );
    }

    #[test]
    fn bad_files_and_items_are_named() {
        let base = include_str!("../../systems/wmr_closed_loop.toml");
        let broken = base.replace("to = \"controller.x\"", "to = \"ctrl.x\"");
        assert!(
            System::from_toml(&broken)
                .unwrap_err()
                .contains("no component \"ctrl\"")
        );
        let twice = base.replace("to = \"controller.y\"", "to = \"controller.x\"");
        assert!(
            System::from_toml(&twice)
                .unwrap_err()
                .contains("more than one")
        );
        let s = System::closed_loop();
        assert!(
            s.bindings("nope", &[])
                .unwrap_err()
                .contains("one of proposed, ism, hgo")
        );
        assert!(
            s.bindings("proposed", &["plant.m".into()])
                .unwrap_err()
                .contains("NAME=VALUE")
        );
        assert_eq!(parse_literal("1.5"), Literal::Real(1.5));
        assert_eq!(parse_literal("true"), Literal::Boolean(true));
        assert_eq!(parse_literal("abc"), Literal::String("abc".into()));
    }

    #[test]
    fn an_item_text_reads_back_as_its_value() {
        let values = [
            Literal::Boolean(false),
            Literal::Integer(-3),
            Literal::Real(40.0),
            Literal::Real(1e-5),
            Literal::Real(0.1 + 0.2),
            Literal::String("tables/aisle.csv".into()),
        ];
        for v in values {
            assert_eq!(parse_literal(&v.item_text()), v, "{}", v.item_text());
        }
        for p in &System::hil_loop().parameter_sets {
            for v in p.values.values() {
                assert_eq!(parse_literal(&v.item_text()), *v, "{}", p.name);
            }
        }
    }
}
