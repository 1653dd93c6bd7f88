//! The exchange at a communication point, over any [`Slave`]: a system's connections resolved
//! to value references, in Gauss-Seidel or Jacobi order. The order is one list of calls per
//! scheme ([`Scheme::order`]); this crate's exchange runs it, and [`Wiring::calls`] hands it,
//! with the value references, to a master in another language (`wmr-cosim --plan`).

use crate::System;

/// How a master orders the exchange at a communication point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheme {
    /// Components in order, each reading the inputs fed by those before it: [`Wiring::exchange`].
    GaussSeidel,
    /// All outputs read, then all inputs set, as masters that step every FMU at once do
    /// (libcosim's fixed-step algorithm): a direct-feedthrough output reflects the inputs of the
    /// previous point.
    Jacobi,
    /// Jacobi, then every output read again after the inputs were set (as FMI allows, and as
    /// some engines do to record what the outputs show after the exchange; the inputs set stay
    /// those of the first read).
    JacobiReread,
}

/// One call of an exchange: set component `component`'s inputs fed by components before it
/// (`late` = false) or after it (`late` = true) from the outputs last read, or read its outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Set { component: usize, late: bool },
    Get { component: usize },
}

impl Scheme {
    /// Every scheme, by the name `FromStr` takes.
    pub const ALL: [(&'static str, Scheme); 3] = [
        ("gauss-seidel", Scheme::GaussSeidel),
        ("jacobi", Scheme::Jacobi),
        ("jacobi-reread", Scheme::JacobiReread),
    ];
}

impl Scheme {
    /// The calls of one exchange of `n` components under this scheme, in order.
    pub fn order(self, n: usize) -> Vec<Phase> {
        use Phase::*;
        let gets = (0..n).map(|component| Get { component });
        let sets = (0..n).flat_map(|component| [false, true].map(|late| Set { component, late }));
        match self {
            // Each component gets the inputs of those before it, then is read; inputs fed by
            // later components are set after every component was read.
            Scheme::GaussSeidel => (0..n)
                .flat_map(|component| {
                    [
                        Set {
                            component,
                            late: false,
                        },
                        Get { component },
                    ]
                })
                .chain((0..n).map(|component| Set {
                    component,
                    late: true,
                }))
                .collect(),
            Scheme::Jacobi => gets.chain(sets).collect(),
            Scheme::JacobiReread => gets.clone().chain(sets).chain(gets).collect(),
        }
    }
}

impl std::str::FromStr for Scheme {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Scheme::ALL
            .iter()
            .find(|(name, _)| *name == s)
            .map(|&(_, scheme)| scheme)
            .ok_or_else(|| {
                let names: Vec<_> = Scheme::ALL.iter().map(|(n, _)| *n).collect();
                format!("unknown scheme {s:?} ({})", names.join(", "))
            })
    }
}

/// What a master can do with one FMU instance for the exchange: Real values and steps.
pub trait Slave {
    type Error;
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Self::Error>;
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Self::Error>;
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), Self::Error>;
}

/// The inputs of one component set in one phase: their value references and, per input, the
/// (component, index among that component's outputs) it comes from.
#[derive(Debug, Clone, Default)]
struct Group {
    vrs: Vec<u32>,
    sources: Vec<(usize, usize)>,
    values: Vec<f64>,
}

/// A system's connections resolved to value references: the Gauss-Seidel exchange.
///
/// At a communication point, components are visited in order; each first gets the inputs whose
/// source was visited before it (so a direct-feedthrough output reflects them), then its
/// outputs are read. Inputs fed by a later component are set after every component was read
/// (their values are held over the coming step). Then each component steps.
#[derive(Debug, Clone)]
pub struct Wiring {
    /// Per component: the value references of the outputs read at every point.
    outputs: Vec<Vec<u32>>,
    /// Per component: the outputs' values at the last exchange.
    values: Vec<Vec<f64>>,
    early: Vec<Group>,
    late: Vec<Group>,
    /// [`Scheme::order`] of each scheme, by its index in [`Scheme::ALL`].
    orders: [Vec<Phase>; 3],
}

/// One call of an exchange with its value references ([`Wiring::calls`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Call {
    /// Read `vrs` (the component's recorded outputs, in order).
    Get { component: usize, vrs: Vec<u32> },
    /// Set `vrs[j]` to output `sources[j].1` of component `sources[j].0`, as last read.
    Set {
        component: usize,
        vrs: Vec<u32>,
        sources: Vec<(usize, usize)>,
    },
}

impl Wiring {
    /// `outputs[i]`: (name, value reference) of every Real output of component i that a
    /// master reads at every point (at least those connections start from);
    /// `vr(i, name)`: the value reference of component i's variable `name`.
    pub fn new(
        system: &System,
        outputs: Vec<Vec<(String, u32)>>,
        mut vr: impl FnMut(usize, &str) -> Result<u32, String>,
    ) -> Result<Wiring, String> {
        let n = system.components.len();
        if outputs.len() != n {
            return Err(format!("{} output lists for {n} components", outputs.len()));
        }
        let mut early = vec![Group::default(); n];
        let mut late = vec![Group::default(); n];
        for c in &system.connections {
            let (src, out_name) = system.endpoint(&c.from)?;
            let (dst, in_name) = system.endpoint(&c.to)?;
            let k = outputs[src]
                .iter()
                .position(|(name, _)| name == out_name)
                .ok_or_else(|| {
                    format!("connection {} -> {}: no output {out_name:?}", c.from, c.to)
                })?;
            let group = if src < dst {
                &mut early[dst]
            } else {
                &mut late[dst]
            };
            group.vrs.push(vr(dst, in_name)?);
            group.sources.push((src, k));
            group.values.push(0.0);
        }
        let values = outputs.iter().map(|o| vec![0.0; o.len()]).collect();
        Ok(Wiring {
            outputs: outputs
                .into_iter()
                .map(|o| o.into_iter().map(|(_, vr)| vr).collect())
                .collect(),
            values,
            early,
            late,
            orders: Scheme::ALL.map(|(_, scheme)| scheme.order(n)),
        })
    }

    /// One Gauss-Seidel exchange at a communication point (also in initialisation mode);
    /// afterwards [`Wiring::outputs`] holds every component's outputs at this point.
    pub fn exchange<S: Slave>(&mut self, slaves: &mut [S]) -> Result<(), (usize, S::Error)> {
        self.exchange_with(Scheme::GaussSeidel, slaves)
    }

    /// One exchange under `scheme`: the calls of [`Scheme::order`].
    pub fn exchange_with<S: Slave>(
        &mut self,
        scheme: Scheme,
        slaves: &mut [S],
    ) -> Result<(), (usize, S::Error)> {
        let order = &self.orders[scheme as usize];
        for &phase in order {
            match phase {
                Phase::Get { component: i } => slaves[i]
                    .get_real(&self.outputs[i], &mut self.values[i])
                    .map_err(|e| (i, e))?,
                Phase::Set { component: i, late } => {
                    let g = if late {
                        &mut self.late[i]
                    } else {
                        &mut self.early[i]
                    };
                    Self::set_group(g, &self.values, &mut slaves[i]).map_err(|e| (i, e))?;
                }
            }
        }
        Ok(())
    }

    fn set_group<S: Slave>(
        g: &mut Group,
        values: &[Vec<f64>],
        slave: &mut S,
    ) -> Result<(), S::Error> {
        if g.vrs.is_empty() {
            return Ok(());
        }
        for (v, &(c, k)) in g.values.iter_mut().zip(&g.sources) {
            *v = values[c][k];
        }
        slave.set_real(&g.vrs, &g.values)
    }

    /// The calls of one exchange under `scheme` with their value references, for a master
    /// that makes them itself: the calls of [`Scheme::order`], a set without inputs left out.
    pub fn calls(&self, scheme: Scheme) -> Vec<Call> {
        self.orders[scheme as usize]
            .iter()
            .filter_map(|&phase| match phase {
                Phase::Get { component } => Some(Call::Get {
                    component,
                    vrs: self.outputs[component].clone(),
                }),
                Phase::Set { component, late } => {
                    let g = if late {
                        &self.late[component]
                    } else {
                        &self.early[component]
                    };
                    (!g.vrs.is_empty()).then(|| Call::Set {
                        component,
                        vrs: g.vrs.clone(),
                        sources: g.sources.clone(),
                    })
                }
            })
            .collect()
    }

    /// Every component steps from `t` by `h`, in order.
    pub fn step<S: Slave>(slaves: &mut [S], t: f64, h: f64) -> Result<(), (usize, S::Error)> {
        for (i, slave) in slaves.iter_mut().enumerate() {
            slave.do_step(t, h).map_err(|e| (i, e))?;
        }
        Ok(())
    }

    /// Component i's outputs at the last exchange, in the order given to [`Wiring::new`].
    pub fn outputs(&self, i: usize) -> &[f64] {
        &self.values[i]
    }

    /// Where the input `vr` of component `i` comes from: (component, index among its outputs),
    /// or `None` for an input no connection feeds.
    pub fn source(&self, i: usize, vr: u32) -> Option<(usize, usize)> {
        [&self.early[i], &self.late[i]].into_iter().find_map(|g| {
            let j = g.vrs.iter().position(|&v| v == vr)?;
            Some(g.sources[j])
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The orders by name, and `orders` indexed as `Scheme::ALL`.
    #[test]
    fn each_scheme_has_its_order() {
        use Phase::*;
        for (i, (_, scheme)) in Scheme::ALL.iter().enumerate() {
            assert_eq!(*scheme as usize, i);
        }
        let (s0, s1) = (
            |late| Set { component: 0, late },
            |late| Set { component: 1, late },
        );
        let (g0, g1) = (Get { component: 0 }, Get { component: 1 });
        assert_eq!(
            Scheme::GaussSeidel.order(2),
            [s0(false), g0, s1(false), g1, s0(true), s1(true)]
        );
        let jacobi = [g0, g1, s0(false), s0(true), s1(false), s1(true)];
        assert_eq!(Scheme::Jacobi.order(2), jacobi);
        assert_eq!(
            Scheme::JacobiReread.order(2),
            [&jacobi[..], &[g0, g1]].concat()
        );
    }

    /// Two toy slaves: a source whose output is its input + 1 after each step, and a gain
    /// with direct feedthrough; the exchange sets early inputs before reading.
    #[test]
    fn exchange_follows_gauss_seidel_order() {
        struct Toy {
            input: f64,
            state: f64,
            feedthrough: bool,
            log: Vec<String>,
        }
        impl Slave for Toy {
            type Error = String;
            fn get_real(&mut self, _: &[u32], out: &mut [f64]) -> Result<(), String> {
                out[0] = if self.feedthrough {
                    2.0 * self.input
                } else {
                    self.state
                };
                self.log.push(format!("get {}", out[0]));
                Ok(())
            }
            fn set_real(&mut self, _: &[u32], v: &[f64]) -> Result<(), String> {
                self.input = v[0];
                self.log.push(format!("set {}", v[0]));
                Ok(())
            }
            fn do_step(&mut self, _: f64, _: f64) -> Result<(), String> {
                self.state = self.input + 1.0;
                Ok(())
            }
        }
        let s = System::from_toml(
            "name='t'\ndescription='d'\n[experiment]\nstart=0.0\nstop=1.0\nstep=0.5\n\
             [[component]]\nname='a'\nfmu='a'\n[[component]]\nname='b'\nfmu='b'\n\
             [[connection]]\nfrom='a.y'\nto='b.u'\n[[connection]]\nfrom='b.y'\nto='a.u'\n",
        )
        .unwrap();
        let outs = vec![vec![("y".to_string(), 0)], vec![("y".to_string(), 0)]];
        let mut w = Wiring::new(&s, outs, |_, _| Ok(0)).unwrap();
        let toy = |f| Toy {
            input: 0.0,
            state: 0.0,
            feedthrough: f,
            log: vec![],
        };
        let mut slaves = [toy(false), toy(true)];
        w.exchange(&mut slaves).unwrap();
        Wiring::step(&mut slaves, 0.0, 0.5).unwrap();
        w.exchange(&mut slaves).unwrap();
        // b reads a's output at the same point; a gets b's output after both were read.
        assert_eq!(slaves[1].log, ["set 0", "get 0", "set 1", "get 2"]);
        assert_eq!(slaves[0].log, ["get 0", "set 0", "get 1", "set 2"]);
        assert_eq!(w.outputs(1), [2.0]);
    }
}
