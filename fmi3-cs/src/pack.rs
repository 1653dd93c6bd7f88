//! Packing of the FMI 3.0 archive: the same shared library as the FMI 2.0 one (it exports both
//! function sets) under `binaries/x86_64-linux/`, with the FMI 3.0 `modelDescription.xml`.

use std::path::{Path, PathBuf};

use fmi2_cs::Model;
use fmi2_cs::pack::{
    documentation_html, library_beside_executable, out_dir_argument, pack_into, report, write_fmu,
};

use crate::description::model_description_xml;

/// Writes `<out_dir>/<model_identifier>.fmu` (FMI 3.0) and `<out_dir>/<id>.modelDescription.xml`.
pub fn pack<M: Model>(library: &Path, out_dir: &Path) -> Result<PathBuf, String> {
    let (xml, token) = model_description_xml::<M>()?;
    let html = documentation_html::<M>(&format!(
        "FMI 3.0 Co-Simulation, instantiation token <code>{token}</code>"
    ));
    let fmu = write_fmu::<M>(library, out_dir, &xml, "x86_64-linux", &html)?;
    let xml_path = out_dir.join(format!(
        "{}.modelDescription.xml",
        M::info().model_identifier
    ));
    std::fs::write(&xml_path, xml)
        .map_err(|e| format!("cannot write {}: {e}", xml_path.display()))?;
    Ok(fmu)
}

/// The command line of each FMU crate's `pack` binary: `pack [OUT_DIR]` packs the shared
/// library beside the executable as FMI 2.0 into OUT_DIR (default `target/fmu`) and as FMI 3.0
/// into OUT_DIR/fmi3.
pub fn pack_main<M: Model>() -> std::process::ExitCode {
    let out = out_dir_argument();
    report(library_beside_executable::<M>().and_then(|lib| {
        Ok(vec![
            pack_into::<M>(&lib, &out)?,
            pack::<M>(&lib, &out.join("fmi3"))?,
        ])
    }))
}
