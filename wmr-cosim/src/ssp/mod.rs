//! The systems of `systems/*.toml` as files that system tools open: an SSP 1.0 archive
//! (`SystemStructure.ssd`, the FMUs and one SSV file per parameter set under `resources/`) and
//! an OSP system structure (`OspSystemStructure.xml` beside the FMUs, for libcosim). Written
//! from the system description and the FMUs' own model descriptions, never by hand; read back
//! by [`read_ssp`] so `wmr-cosim --ssp` runs the file the tools run.

use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

use model_description::{ModelDescription, VariableKind};

mod read;
use quick_xml::escape::escape;
pub use read::{SspSystem, read_ssp};
use wmr_system::{Literal, System};

const SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
const OSP: &str = "http://opensimulationplatform.com/MSMI/OSPSystemStructure";

/// The modelDescription.xml inside a `.fmu`.
pub fn read_description(fmu: &Path) -> Result<ModelDescription, String> {
    let xml = model_description::xml_in_fmu(fmu)?;
    ModelDescription::from_xml(&xml).map_err(|e| format!("{}: {e}", fmu.display()))
}

fn type_element(prefix: &str, kind: &VariableKind) -> String {
    match kind {
        VariableKind::Real(r) => match &r.unit {
            Some(u) => format!("<{prefix}:Real unit=\"{}\"/>", escape(u.as_str())),
            None => format!("<{prefix}:Real/>"),
        },
        VariableKind::Integer(_) => format!("<{prefix}:Integer/>"),
        VariableKind::Boolean(_) => format!("<{prefix}:Boolean/>"),
        VariableKind::String(_) => format!("<{prefix}:String/>"),
    }
}

/// One SSV file: the values of parameter set `name`, named `component.variable`.
pub fn ssv(system: &System, name: &str, mds: &[ModelDescription]) -> Result<String, String> {
    let set = system.parameter_set(name)?;
    let mut x = String::new();
    let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        x,
        "<ssv:ParameterSet xmlns:ssv=\"{SSV}\" xmlns:ssc=\"{SSC}\" version=\"1.0\" name=\"{}\">",
        escape(name)
    );
    let _ = writeln!(x, "  <ssv:Parameters>");
    for (key, value) in &set.values {
        let (i, var) = system.endpoint(key)?;
        let (_, v) = mds[i]
            .variable(var)
            .ok_or_else(|| format!("parameter set {name}: {key} is not a variable"))?;
        let typed = match (&v.kind, value) {
            (VariableKind::Real(_), Literal::Real(x)) => format!("<ssv:Real value=\"{x:?}\"/>"),
            (VariableKind::Real(_), Literal::Integer(i)) => {
                format!("<ssv:Real value=\"{:?}\"/>", *i as f64)
            }
            (VariableKind::Integer(_), Literal::Integer(i)) => {
                format!("<ssv:Integer value=\"{i}\"/>")
            }
            (VariableKind::Boolean(_), Literal::Boolean(b)) => {
                format!("<ssv:Boolean value=\"{b}\"/>")
            }
            _ => {
                return Err(format!(
                    "parameter set {name}: {key} = {value} has the wrong type"
                ));
            }
        };
        let _ = writeln!(
            x,
            "    <ssv:Parameter name=\"{}\">{typed}</ssv:Parameter>",
            escape(key.as_str())
        );
    }
    let _ = writeln!(x, "  </ssv:Parameters>");
    let _ = writeln!(x, "</ssv:ParameterSet>");
    Ok(x)
}

/// SystemStructure.ssd: components with every input, output and parameter as a connector, the
/// connections, the units, the default experiment, and a binding of the first parameter set
/// only (a tool applies every binding of an SSD, so the others are picked by the user).
pub fn ssd(system: &System, mds: &[ModelDescription]) -> String {
    let mut x = String::new();
    let name = escape(system.name.as_str());
    let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        x,
        "<ssd:SystemStructureDescription xmlns:ssd=\"{SSD}\" xmlns:ssc=\"{SSC}\" version=\"1.0\" name=\"{name}\" generationTool=\"wmr-cosim {}\">",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        x,
        "  <ssd:System name=\"{name}\" description=\"{}\">",
        escape(system.description.as_str())
    );
    if let Some(first) = system.parameter_sets.first() {
        let _ = writeln!(x, "    <ssd:ParameterBindings>");
        let _ = writeln!(
            x,
            "      <ssd:ParameterBinding source=\"resources/{}.ssv\"/>",
            escape(first.name.as_str())
        );
        let _ = writeln!(x, "    </ssd:ParameterBindings>");
    }
    let _ = writeln!(x, "    <ssd:Elements>");
    for (c, md) in system.components.iter().zip(mds) {
        let _ = writeln!(
            x,
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{}.fmu\">",
            escape(c.name.as_str()),
            escape(c.fmu.as_str())
        );
        let _ = writeln!(x, "        <ssd:Connectors>");
        for v in &md.model_variables.variables {
            if !matches!(v.causality.as_str(), "input" | "output" | "parameter") {
                continue;
            }
            let _ = writeln!(
                x,
                "          <ssd:Connector name=\"{}\" kind=\"{}\">{}</ssd:Connector>",
                escape(v.name.as_str()),
                v.causality,
                type_element("ssc", &v.kind)
            );
        }
        let _ = writeln!(x, "        </ssd:Connectors>");
        // How this project's masters name the component's outputs in recorded signals.
        let _ = writeln!(
            x,
            "        <ssd:Annotations><ssc:Annotation type=\"org.wmr-fmu.signals\"><wmr:SignalPrefix xmlns:wmr=\"urn:wmr-fmu:signals\" prefix=\"{}\"/></ssc:Annotation></ssd:Annotations>",
            escape(c.signal_prefix.as_str())
        );
        let _ = writeln!(x, "      </ssd:Component>");
    }
    let _ = writeln!(x, "    </ssd:Elements>");
    let _ = writeln!(x, "    <ssd:Connections>");
    for conn in &system.connections {
        let (a, av) = system.endpoint(&conn.from).expect("checked at load");
        let (b, bv) = system.endpoint(&conn.to).expect("checked at load");
        let _ = writeln!(
            x,
            "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>",
            escape(system.components[a].name.as_str()),
            escape(av),
            escape(system.components[b].name.as_str()),
            escape(bv)
        );
    }
    let _ = writeln!(x, "    </ssd:Connections>");
    let _ = writeln!(x, "  </ssd:System>");
    let mut units: Vec<&model_description::Unit> = Vec::new();
    for md in mds {
        for u in md.unit_definitions.iter().flat_map(|d| &d.units) {
            if !units.iter().any(|v| v.name == u.name) {
                units.push(u);
            }
        }
    }
    if !units.is_empty() {
        let _ = writeln!(x, "  <ssd:Units>");
        for u in units {
            let b = &u.base_unit;
            let mut attrs = String::new();
            for (n, e) in [
                ("kg", b.kg),
                ("m", b.m),
                ("s", b.s),
                ("A", b.a),
                ("rad", b.rad),
            ] {
                if e != 0 {
                    let _ = write!(attrs, " {n}=\"{e}\"");
                }
            }
            let _ = writeln!(
                x,
                "    <ssc:Unit name=\"{}\"><ssc:BaseUnit{attrs}/></ssc:Unit>",
                escape(u.name.as_str())
            );
        }
        let _ = writeln!(x, "  </ssd:Units>");
    }
    let e = system.experiment;
    let _ = writeln!(
        x,
        "  <ssd:DefaultExperiment startTime=\"{:?}\" stopTime=\"{:?}\"/>",
        e.start, e.stop
    );
    let _ = writeln!(x, "</ssd:SystemStructureDescription>");
    x
}

/// OspSystemStructure.xml: the components (FMUs beside the file), the connections, the base
/// step size, and initial values of the first parameter set.
pub fn osp(system: &System, mds: &[ModelDescription]) -> Result<String, String> {
    let mut x = String::new();
    let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(x, "<OspSystemStructure xmlns=\"{OSP}\" version=\"0.1\">");
    let e = system.experiment;
    let _ = writeln!(x, "  <StartTime>{:?}</StartTime>", e.start);
    let _ = writeln!(x, "  <BaseStepSize>{:?}</BaseStepSize>", e.step);
    let _ = writeln!(x, "  <Algorithm>fixedStep</Algorithm>");
    let _ = writeln!(x, "  <Simulators>");
    let first = system.parameter_sets.first();
    for (i, c) in system.components.iter().enumerate() {
        let _ = writeln!(
            x,
            "    <Simulator name=\"{}\" source=\"{}.fmu\">",
            escape(c.name.as_str()),
            escape(c.fmu.as_str())
        );
        let values: Vec<(&str, &Literal)> = first
            .into_iter()
            .flat_map(|p| &p.values)
            .filter_map(|(k, v)| {
                let (j, var) = system.endpoint(k).ok()?;
                (j == i).then_some((var, v))
            })
            .collect();
        if !values.is_empty() {
            let _ = writeln!(x, "      <InitialValues>");
            for (var, v) in values {
                let (_, sv) = mds[i]
                    .variable(var)
                    .ok_or_else(|| format!("{var} is not a variable of {}", c.name))?;
                let typed = match (&sv.kind, v) {
                    (VariableKind::Integer(_), Literal::Integer(n)) => {
                        format!("<Integer value=\"{n}\"/>")
                    }
                    (VariableKind::Real(_), Literal::Real(r)) => format!("<Real value=\"{r:?}\"/>"),
                    (VariableKind::Real(_), Literal::Integer(n)) => {
                        format!("<Real value=\"{:?}\"/>", *n as f64)
                    }
                    (VariableKind::Boolean(_), Literal::Boolean(b)) => {
                        format!("<Boolean value=\"{b}\"/>")
                    }
                    _ => return Err(format!("{var} = {v}: wrong type")),
                };
                let _ = writeln!(
                    x,
                    "        <InitialValue variable=\"{}\">{typed}</InitialValue>",
                    escape(var)
                );
            }
            let _ = writeln!(x, "      </InitialValues>");
        }
        let _ = writeln!(x, "    </Simulator>");
    }
    let _ = writeln!(x, "  </Simulators>");
    let _ = writeln!(x, "  <Connections>");
    for conn in &system.connections {
        let (a, av) = system.endpoint(&conn.from)?;
        let (b, bv) = system.endpoint(&conn.to)?;
        let _ = writeln!(
            x,
            "    <VariableConnection><Variable simulator=\"{}\" name=\"{}\"/><Variable simulator=\"{}\" name=\"{}\"/></VariableConnection>",
            escape(system.components[a].name.as_str()),
            escape(av),
            escape(system.components[b].name.as_str()),
            escape(bv)
        );
    }
    let _ = writeln!(x, "  </Connections>");
    let _ = writeln!(x, "</OspSystemStructure>");
    Ok(x)
}

/// Writes `<out>/<system>.ssp` and, with `osp_dir`, an OspSystemStructure.xml there beside
/// copies of the FMUs, from the FMUs in `fmu_dir`; returns the SSP's path.
pub fn write_system_files(
    system: &System,
    fmu_dir: &Path,
    out: &Path,
    osp_dir: Option<&Path>,
) -> Result<std::path::PathBuf, String> {
    let paths: Vec<_> = system
        .components
        .iter()
        .map(|c| fmu_dir.join(format!("{}.fmu", c.fmu)))
        .collect();
    let mds = paths
        .iter()
        .map(|p| read_description(p))
        .collect::<Result<Vec<_>, _>>()?;
    let io = |p: &Path, e: &dyn std::fmt::Display| format!("{}: {e}", p.display());
    let ssp = out.join(format!("{}.ssp", system.name));
    let tmp = out.join(format!(".{}.ssp.partial", system.name));
    let file = std::fs::File::create(&tmp).map_err(|e| io(&tmp, &e))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default());
    let mut entries: Vec<(String, Vec<u8>)> =
        vec![("SystemStructure.ssd".into(), ssd(system, &mds).into_bytes())];
    for (c, p) in system.components.iter().zip(&paths) {
        let bytes = std::fs::read(p).map_err(|e| io(p, &e))?;
        entries.push((format!("resources/{}.fmu", c.fmu), bytes));
    }
    for set in &system.parameter_sets {
        entries.push((
            format!("resources/{}.ssv", set.name),
            ssv(system, &set.name, &mds)?.into_bytes(),
        ));
    }
    for (name, data) in entries {
        zip.start_file(name.as_str(), opts)
            .map_err(|e| io(&tmp, &e))?;
        zip.write_all(&data).map_err(|e| io(&tmp, &e))?;
    }
    zip.finish().map_err(|e| io(&tmp, &e))?;
    std::fs::rename(&tmp, &ssp).map_err(|e| io(&ssp, &e))?;
    let Some(osp_dir) = osp_dir else {
        return Ok(ssp);
    };
    std::fs::create_dir_all(osp_dir).map_err(|e| io(osp_dir, &e))?;
    for (c, p) in system.components.iter().zip(&paths) {
        let dst = osp_dir.join(format!("{}.fmu", c.fmu));
        std::fs::copy(p, &dst).map_err(|e| io(&dst, &e))?;
    }
    let osp_file = osp_dir.join("OspSystemStructure.xml");
    std::fs::write(&osp_file, osp(system, &mds)?).map_err(|e| io(&osp_file, &e))?;
    Ok(ssp)
}
