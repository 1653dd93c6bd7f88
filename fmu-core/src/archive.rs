//! What every version's `.fmu` archive holds alike: the documentation page generated from the
//! variable table, the zip with fixed time stamps (written beside and moved into place), and
//! the command line of the crates' `pack` binaries.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::model::Model;

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// documentation/index.html: the model, its equations and every variable. `interface` says
/// which FMI version and identity (GUID or instantiation token) the archive has.
pub fn documentation_html<M: Model>(interface: &str) -> String {
    let info = M::info();
    let mut rows = String::new();
    for (vr, v) in fmu_decl::build_table::<M::Vars>().iter().enumerate() {
        let start = v.start.as_ref().map(|s| s.to_string()).unwrap_or_default();
        let ty = v.kind.name();
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{ty}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            escape(v.name),
            vr,
            v.causality.as_str(),
            v.unit.unwrap_or(""),
            escape(&start),
            escape(v.description),
            escape(&v.depends_on.join(", ")),
        ));
    }
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{name}</title>\n<style>body{{font-family:sans-serif;max-width:60em;margin:auto}}td,th{{border-bottom:1px solid #ccc;padding:2px 6px;text-align:left}}</style></head><body>\n<h1>{name} <small>({id}.fmu, version {ver})</small></h1>\n<p>{desc}</p>\n<p>{interface}. Default experiment: {t0} s to {t1} s, step {h} s.</p>\n{doc}\n<h2>Variables</h2>\n<table><tr><th>name</th><th>value reference</th><th>causality</th><th>type</th><th>unit</th><th>start</th><th>description</th><th>direct feedthrough from</th></tr>\n{rows}</table>\n</body></html>\n",
        name = escape(info.model_name),
        id = info.model_identifier,
        ver = crate::release::VERSION,
        desc = escape(info.description),
        t0 = info.default_experiment.start,
        t1 = info.default_experiment.stop,
        h = info.default_experiment.step,
        doc = info.documentation,
    )
}

/// Writes `<out_dir>/<model_identifier>.fmu` with `xml` as modelDescription.xml, the shared
/// library at `library` as `binaries/<platform>/<id>.so`, `html` as the documentation and the
/// model's resources under `resources/` (written beside and moved into place, so a reader
/// never sees half an archive).
pub fn write_fmu<M: Model>(
    library: &Path,
    out_dir: &Path,
    xml: &str,
    platform: &str,
    html: &str,
) -> Result<PathBuf, String> {
    let info = M::info();
    let so =
        std::fs::read(library).map_err(|e| format!("cannot read {}: {e}", library.display()))?;
    std::fs::create_dir_all(out_dir)
        .map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let path = out_dir.join(format!("{}.fmu", info.model_identifier));
    let tmp = out_dir.join(format!(".{}.fmu.partial", info.model_identifier));
    let file =
        std::fs::File::create(&tmp).map_err(|e| format!("cannot create {}: {e}", tmp.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default());
    let mut entries: Vec<(String, &[u8])> = vec![
        ("modelDescription.xml".into(), xml.as_bytes()),
        (
            format!("binaries/{platform}/{}.so", info.model_identifier),
            &so,
        ),
        ("documentation/index.html".into(), html.as_bytes()),
    ];
    entries.extend(
        info.resources
            .iter()
            .map(|(name, data)| (format!("resources/{name}"), *data)),
    );
    for (name, data) in entries {
        zip.start_file(name.as_str(), opts)
            .map_err(|e| format!("zip {name}: {e}"))?;
        zip.write_all(data)
            .map_err(|e| format!("zip {name}: {e}"))?;
    }
    zip.finish().map_err(|e| format!("zip: {e}"))?;
    std::fs::rename(&tmp, &path)
        .map_err(|e| format!("cannot move {} into place: {e}", tmp.display()))?;
    Ok(path)
}

/// The shared library of `M` beside the running executable (cargo's target directory).
pub fn library_beside_executable<M: Model>() -> Result<PathBuf, String> {
    let info = M::info();
    std::env::current_exe()
        .ok()
        .and_then(|e| {
            e.parent()
                .map(|d| d.join(format!("lib{}.so", info.model_identifier)))
        })
        .ok_or_else(|| "cannot locate the executable's directory".to_string())
}

/// The output folder of a `pack` binary: its first argument, or `target/fmu`.
pub fn out_dir_argument() -> PathBuf {
    std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target/fmu"))
}

/// Prints each path of `result` or the error; the exit code says which.
pub fn report(result: Result<Vec<PathBuf>, String>) -> std::process::ExitCode {
    match result {
        Ok(paths) => {
            for p in paths {
                println!("{}", p.display());
            }
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::from(1)
        }
    }
}

/// One FMI version's packer: writes that version's archive of the shared library (first
/// argument) into the output folder (second), and returns the archive's path.
pub type Packer = fn(&Path, &Path) -> Result<PathBuf, String>;

/// The command line of an FMU crate's `pack` binary: `pack [OUT_DIR]` packs the shared library
/// beside the executable with each of `packers` (one per FMI version) into OUT_DIR (default
/// `target/fmu`).
pub fn pack_main<M: Model>(packers: &[Packer]) -> std::process::ExitCode {
    let out = out_dir_argument();
    report(
        library_beside_executable::<M>()
            .and_then(|lib| packers.iter().map(|pack| pack(&lib, &out)).collect()),
    )
}
