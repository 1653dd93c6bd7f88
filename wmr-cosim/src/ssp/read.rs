//! Reading an SSP archive back into a [`System`] (for `wmr-cosim --ssp`): the SSD's components
//! and connections, every SSV file as a parameter set, the FMUs extracted to a folder.

use std::io::Read;
use std::path::Path;

use wmr_system::{Literal, System};

use super::read_description;

/// A system read back from an SSP file: its description (components, connections, the
/// parameter sets of its SSV files, the default experiment with the FMUs' step) and the folder
/// its FMUs were extracted to (removed on drop).
pub struct SspSystem {
    pub system: System,
    pub fmu_dir: std::path::PathBuf,
}

impl Drop for SspSystem {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.fmu_dir);
    }
}

fn attr(e: &quick_xml::events::BytesStart, name: &str) -> Option<String> {
    e.attributes()
        .flatten()
        .find(|a| a.key.local_name().as_ref() == name)
        .and_then(|a| {
            a.normalized_value(quick_xml::XmlVersion::Implicit1_0)
                .ok()
                .map(|v| v.into_owned())
        })
}

/// Reads an SSP archive written by [`write_system_files`] (or any SSP 1.0 file of FMU
/// components with Real/Integer/Boolean parameter sets).
pub fn read_ssp(path: &Path) -> Result<SspSystem, String> {
    use quick_xml::events::Event;
    let fail = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let file = std::fs::File::open(path).map_err(|e| fail(&e))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| fail(&e))?;
    let mut text = |name: &str| -> Result<String, String> {
        let mut s = String::new();
        zip.by_name(name)
            .map_err(|e| fail(&format!("{name}: {e}")))?
            .read_to_string(&mut s)
            .map_err(|e| fail(&e))?;
        Ok(s)
    };
    let ssd_text = text("SystemStructure.ssd")?;
    let mut system = System {
        name: String::new(),
        description: String::new(),
        experiment: wmr_system::Experiment {
            start: 0.0,
            stop: 1.0,
            step: 0.0,
        },
        components: vec![],
        connections: vec![],
        parameter_sets: vec![],
    };
    // SSV files bound inside a Component (component-level bindings: the names in them are the
    // component's own variables), by source.
    let mut component_bound: Vec<(String, String)> = vec![];
    let mut in_component: Option<String> = None;
    let mut reader = quick_xml::Reader::from_str(&ssd_text);
    loop {
        let event = reader.read_event().map_err(|e| fail(&e))?;
        let opens = matches!(event, Event::Start(_));
        match event {
            Event::Eof => break,
            Event::End(e) if e.local_name().as_ref() == "Component" => in_component = None,
            Event::Start(e) | Event::Empty(e) => match e.local_name().as_ref() {
                "ParameterBinding" => {
                    if let (Some(c), Some(source)) = (&in_component, attr(&e, "source")) {
                        component_bound.push((source, c.clone()));
                    }
                }
                "System" if system.name.is_empty() => {
                    system.name = attr(&e, "name").unwrap_or_default();
                    system.description = attr(&e, "description").unwrap_or_default();
                }
                "Component" => {
                    let name = attr(&e, "name").ok_or_else(|| fail(&"a Component without name"))?;
                    if opens {
                        in_component = Some(name.clone());
                    }
                    let source = attr(&e, "source").unwrap_or_default();
                    let fmu = source
                        .trim_start_matches("resources/")
                        .trim_end_matches(".fmu")
                        .to_string();
                    system.components.push(wmr_system::Component {
                        name,
                        fmu,
                        signal_prefix: String::new(),
                    });
                }
                "SignalPrefix" => {
                    if let Some(c) = system.components.last_mut() {
                        c.signal_prefix = attr(&e, "prefix").unwrap_or_default();
                    }
                }
                "Connection" => {
                    let end = |el: &str, co: &str| -> Result<String, String> {
                        Ok(format!(
                            "{}.{}",
                            attr(&e, el)
                                .ok_or_else(|| fail(&format!("a Connection without {el}")))?,
                            attr(&e, co)
                                .ok_or_else(|| fail(&format!("a Connection without {co}")))?
                        ))
                    };
                    system.connections.push(wmr_system::Connection {
                        from: end("startElement", "startConnector")?,
                        to: end("endElement", "endConnector")?,
                    });
                }
                "DefaultExperiment" => {
                    let num = |n: &str| attr(&e, n).and_then(|v| v.parse::<f64>().ok());
                    system.experiment.start = num("startTime").unwrap_or(0.0);
                    system.experiment.stop = num("stopTime").unwrap_or(1.0);
                }
                _ => {}
            },
            _ => {}
        }
    }
    // The parameter sets: every SSV file of the archive, bound or not.
    let mut set_sources: Vec<String> = zip
        .file_names()
        .filter(|n| n.starts_with("resources/") && n.ends_with(".ssv"))
        .map(str::to_string)
        .collect();
    set_sources.sort();
    let dir = std::env::temp_dir().join(format!("wmr-ssp-{}-{}", std::process::id(), system.name));
    std::fs::create_dir_all(&dir).map_err(|e| fail(&e))?;
    let mut loaded = SspSystem {
        system,
        fmu_dir: dir,
    };
    for c in &loaded.system.components {
        let mut bytes = Vec::new();
        let entry = format!("resources/{}.fmu", c.fmu);
        zip.by_name(&entry)
            .map_err(|e| fail(&format!("{entry}: {e}")))?
            .read_to_end(&mut bytes)
            .map_err(|e| fail(&e))?;
        std::fs::write(loaded.fmu_dir.join(format!("{}.fmu", c.fmu)), bytes)
            .map_err(|e| fail(&e))?;
    }
    for source in set_sources {
        let mut s = String::new();
        zip.by_name(&source)
            .map_err(|e| fail(&e))?
            .read_to_string(&mut s)
            .map_err(|e| fail(&e))?;
        let mut set = parse_ssv(&s).map_err(|e| fail(&format!("{source}: {e}")))?;
        if let Some((_, c)) = component_bound.iter().find(|(src, _)| *src == source) {
            set.values = set
                .values
                .into_iter()
                .map(|(name, v)| (format!("{c}.{name}"), v))
                .collect();
        }
        // One set may be bound in parts, a file per component, under one name.
        match loaded
            .system
            .parameter_sets
            .iter_mut()
            .find(|p| p.name == set.name)
        {
            Some(p) => p.values.extend(set.values),
            None => loaded.system.parameter_sets.push(set),
        }
    }
    // The step: the first FMU's default experiment.
    if let Some(c) = loaded.system.components.first() {
        let md = read_description(&loaded.fmu_dir.join(format!("{}.fmu", c.fmu)))?;
        loaded.system.experiment.step = md
            .default_experiment
            .and_then(|d| d.step_size)
            .unwrap_or(1e-3);
    }
    Ok(loaded)
}

fn parse_ssv(text: &str) -> Result<wmr_system::ParameterSet, String> {
    use quick_xml::events::Event;
    let mut set = wmr_system::ParameterSet {
        name: String::new(),
        description: String::new(),
        values: Default::default(),
    };
    let mut current: Option<String> = None;
    let mut reader = quick_xml::Reader::from_str(text);
    loop {
        match reader.read_event().map_err(|e| e.to_string())? {
            Event::Eof => break,
            Event::Start(e) | Event::Empty(e) => {
                let value = || attr(&e, "value").ok_or("a value without value=");
                match e.local_name().as_ref() {
                    "ParameterSet" => set.name = attr(&e, "name").unwrap_or_default(),
                    "Parameter" => current = attr(&e, "name"),
                    "Real" | "Integer" | "Boolean" => {
                        let name = current.clone().ok_or("a value outside a Parameter")?;
                        let v = value()?;
                        let lit = match e.local_name().as_ref() {
                            "Real" => Literal::Real(v.parse().map_err(|_| format!("{name}: {v}"))?),
                            "Integer" => {
                                Literal::Integer(v.parse().map_err(|_| format!("{name}: {v}"))?)
                            }
                            _ => Literal::Boolean(v == "true" || v == "1"),
                        };
                        set.values.insert(name, lit);
                    }
                    _ => {}
                }
            }
            _ => {}
        }
    }
    Ok(set)
}
