//! What every version's `.fmu` archive holds alike: the documentation page generated from the
//! variable table, the platforms and their folders, the zip with fixed time stamps (written
//! beside and moved into place), and the command line of the crates' `pack` binaries.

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

/// A platform an archive carries a binary for. Every archive carries all of [`PLATFORMS`]
/// unless its packer is told otherwise (`scripts/build-fmus`, `WMR_PLATFORMS`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Platform {
    /// The FMI 3.0 platform tuple (FMI 3.0, 2.5.1.4.1): the folder under `binaries/` of an
    /// FMI 3.0 archive, and the platform's name on the project's command lines.
    pub tuple: &'static str,
    /// The folder under `binaries/` of an FMI 2.0 archive. FMI 2.0 names x86 Windows and Linux
    /// (`win64`, `linux64`); for any other platform FMI 2.0.4 and later say to use the FMI 3.0
    /// platform tuple, which is what the Reference FMUs do for their ARM binaries.
    pub fmi2_folder: &'static str,
    /// The Rust target the library is built for.
    pub rust_target: &'static str,
    /// The file name extension of a shared library there.
    pub extension: &'static str,
    /// The prefix cargo gives a `cdylib` there (`lib` on Linux, none on Windows).
    cargo_prefix: &'static str,
}

/// The build machine's own platform: its library is built by the machine's toolchain beside
/// the `pack` binary.
pub const NATIVE: Platform = Platform {
    tuple: "x86_64-linux",
    fmi2_folder: "linux64",
    rust_target: "x86_64-unknown-linux-gnu",
    extension: "so",
    cargo_prefix: "lib",
};

/// Every platform an archive carries a binary for, the native one first.
pub const PLATFORMS: [Platform; 3] = [
    NATIVE,
    Platform {
        tuple: "x86_64-windows",
        fmi2_folder: "win64",
        rust_target: "x86_64-pc-windows-gnu",
        extension: "dll",
        cargo_prefix: "",
    },
    Platform {
        tuple: "aarch64-linux",
        fmi2_folder: "aarch64-linux",
        rust_target: "aarch64-unknown-linux-gnu",
        extension: "so",
        cargo_prefix: "lib",
    },
];

/// Where `scripts/build-fmus` builds the other platforms' libraries, under cargo's target
/// directory: `target/cross/<rust target>/release/`.
pub const CROSS_TARGET_DIR: &str = "cross";

impl Platform {
    /// The platform of an FMI 3.0 platform tuple, or an error listing the known ones.
    pub fn from_tuple(tuple: &str) -> Result<Platform, String> {
        PLATFORMS
            .iter()
            .find(|p| p.tuple == tuple)
            .copied()
            .ok_or_else(|| {
                let known: Vec<&str> = PLATFORMS.iter().map(|p| p.tuple).collect();
                format!("unknown platform `{tuple}` (known: {})", known.join(", "))
            })
    }

    /// The library's file name in an archive: `<id>.so` or `<id>.dll`.
    pub fn binary_name(&self, model_identifier: &str) -> String {
        format!("{model_identifier}.{}", self.extension)
    }

    /// The library's file name as cargo writes it.
    pub fn cargo_name(&self, model_identifier: &str) -> String {
        format!(
            "{}{}",
            self.cargo_prefix,
            self.binary_name(model_identifier)
        )
    }
}

/// One binary of an archive: the platform and the shared library's bytes.
pub struct Binary {
    pub platform: Platform,
    pub bytes: Vec<u8>,
}

/// Writes `<out_dir>/<model_identifier>.fmu` with `xml` as modelDescription.xml, each of
/// `binaries` as `binaries/<folder>/<id>.<so|dll>` (`folder` names a platform's folder in this
/// FMI version), `html` as the documentation and the model's resources under `resources/`
/// (written beside and moved into place, so a reader never sees half an archive). Every entry
/// has a fixed time stamp, so the same inputs give the same archive.
pub fn write_fmu<M: Model>(
    binaries: &[Binary],
    folder: fn(&Platform) -> &'static str,
    out_dir: &Path,
    xml: &str,
    html: &str,
) -> Result<PathBuf, String> {
    let info = M::info();
    if binaries.is_empty() {
        return Err(format!("{}: no binary to pack", info.model_identifier));
    }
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
    let mut entries: Vec<(String, &[u8])> = vec![("modelDescription.xml".into(), xml.as_bytes())];
    entries.extend(binaries.iter().map(|b| {
        (
            format!(
                "binaries/{}/{}",
                folder(&b.platform),
                b.platform.binary_name(info.model_identifier)
            ),
            b.bytes.as_slice(),
        )
    }));
    entries.push(("documentation/index.html".into(), html.as_bytes()));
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

/// Writes `xml` as `<out_dir>/<model_identifier>.modelDescription.xml`, the copy beside each
/// archive for inspection.
pub fn write_description_beside<M: Model>(out_dir: &Path, xml: &str) -> Result<(), String> {
    let path = out_dir.join(format!(
        "{}.modelDescription.xml",
        M::info().model_identifier
    ));
    std::fs::write(&path, xml).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The shared library of `M` for `platform`, as `scripts/build-fmus` leaves it: the native one
/// beside the running executable (cargo's `target/release`), the others under
/// `target/cross/<rust target>/release/`.
pub fn library_path<M: Model>(platform: &Platform) -> Result<PathBuf, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot locate the executable: {e}"))?;
    let beside = exe
        .parent()
        .ok_or_else(|| "cannot locate the executable's directory".to_string())?;
    let name = platform.cargo_name(M::info().model_identifier);
    if *platform == NATIVE {
        return Ok(beside.join(name));
    }
    let target = beside.parent().ok_or_else(|| {
        format!(
            "{} has no parent (cargo's target directory)",
            beside.display()
        )
    })?;
    Ok(target
        .join(CROSS_TARGET_DIR)
        .join(platform.rust_target)
        .join("release")
        .join(name))
}

/// Reads the library of `M` for each of `platforms` ([`library_path`]); a missing one is an
/// error that says how to build it.
pub fn read_binaries<M: Model>(platforms: &[Platform]) -> Result<Vec<Binary>, String> {
    platforms
        .iter()
        .map(|p| {
            let path = library_path::<M>(p)?;
            let bytes = std::fs::read(&path).map_err(|e| {
                format!(
                    "no {} library at {} ({e}): scripts/build-fmus builds it (WMR_PLATFORMS=native packs only {})",
                    p.tuple,
                    path.display(),
                    NATIVE.tuple
                )
            })?;
            Ok(Binary {
                platform: *p,
                bytes,
            })
        })
        .collect()
}

/// The command line of a `pack` binary: `pack [OUT_DIR] [--platforms TUPLE,...]`: the output
/// folder (default `target/fmu`) and the platforms to pack (default all of [`PLATFORMS`]).
pub fn pack_arguments() -> Result<(PathBuf, Vec<Platform>), String> {
    parse_pack_arguments(std::env::args().skip(1))
}

fn parse_pack_arguments(
    mut args: impl Iterator<Item = String>,
) -> Result<(PathBuf, Vec<Platform>), String> {
    let mut out = None;
    let mut platforms = PLATFORMS.to_vec();
    while let Some(arg) = args.next() {
        if arg == "--platforms" {
            let list = args
                .next()
                .ok_or_else(|| "--platforms needs a comma-separated list".to_string())?;
            platforms = list
                .split(',')
                .map(|t| Platform::from_tuple(t.trim()))
                .collect::<Result<_, _>>()?;
        } else if arg.starts_with("--") {
            return Err(format!(
                "unknown option `{arg}` (usage: pack [OUT_DIR] [--platforms TUPLE,...])"
            ));
        } else if out.replace(PathBuf::from(&arg)).is_some() {
            return Err(format!("a second output folder `{arg}`"));
        }
    }
    if platforms.is_empty() {
        return Err("--platforms names no platform".into());
    }
    Ok((
        out.unwrap_or_else(|| PathBuf::from("target/fmu")),
        platforms,
    ))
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

/// One FMI version's packer: writes that version's archive of the binaries into the output
/// folder, and returns the archive's path.
pub type Packer = fn(&[Binary], &Path) -> Result<PathBuf, String>;

/// The `main` of an FMU crate's `pack` binary ([`pack_arguments`]): packs the libraries of
/// the chosen platforms with each of `packers` (one per FMI version).
pub fn pack_main<M: Model>(packers: &[Packer]) -> std::process::ExitCode {
    report(pack_arguments().and_then(|(out, platforms)| {
        let binaries = read_binaries::<M>(&platforms)?;
        packers.iter().map(|pack| pack(&binaries, &out)).collect()
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<(PathBuf, Vec<Platform>), String> {
        parse_pack_arguments(args.iter().map(|s| s.to_string()))
    }

    #[test]
    fn every_platform_unless_told() {
        let (out, platforms) = parse(&[]).unwrap();
        assert_eq!(out, PathBuf::from("target/fmu"));
        assert_eq!(platforms, PLATFORMS.to_vec());
        let (out, platforms) = parse(&["o", "--platforms", "x86_64-linux"]).unwrap();
        assert_eq!((out, platforms), (PathBuf::from("o"), vec![NATIVE]));
    }

    #[test]
    fn names_what_it_refuses() {
        let e = parse(&["--platforms", "x86_64-linux,sparc-solaris"]).unwrap_err();
        assert!(
            e.contains("sparc-solaris") && e.contains("aarch64-linux"),
            "{e}"
        );
        assert!(parse(&["--platforms"]).unwrap_err().contains("list"));
        assert!(parse(&["a", "b"]).unwrap_err().contains("second"));
        assert!(parse(&["--fast"]).unwrap_err().contains("--fast"));
    }

    #[test]
    fn folder_names_follow_each_version() {
        let names: Vec<_> = PLATFORMS
            .iter()
            .map(|p| {
                (
                    p.fmi2_folder,
                    p.tuple,
                    p.cargo_name("m"),
                    p.binary_name("m"),
                )
            })
            .collect();
        assert_eq!(
            names,
            [
                ("linux64", "x86_64-linux", "libm.so".into(), "m.so".into()),
                ("win64", "x86_64-windows", "m.dll".into(), "m.dll".into()),
                (
                    "aarch64-linux",
                    "aarch64-linux",
                    "libm.so".into(),
                    "m.so".into()
                ),
            ]
        );
    }
}
