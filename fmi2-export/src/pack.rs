//! Packing of the FMI 2.0 `.fmu` archive: `modelDescription.xml`, each platform's library
//! under FMI 2.0's folder name (`binaries/linux64/<id>.so`, `binaries/win64/<id>.dll`,
//! `binaries/aarch64-linux/<id>.so`) and `documentation/index.html` generated from the
//! variable table.

use std::path::{Path, PathBuf};

use fmu_core::Model;
use fmu_core::archive::{Binary, Platform, documentation_html, write_fmu};

use crate::description::model_description_xml;

/// Writes `<out_dir>/<model_identifier>.fmu` from the libraries `binaries` and returns its
/// path. Entries have fixed time stamps so the same inputs give the same archive.
pub fn pack<M: Model>(binaries: &[Binary], out_dir: &Path) -> Result<PathBuf, String> {
    let (xml, guid) = model_description_xml::<M>()?;
    let html = documentation_html::<M>(&format!("FMI 2.0 Co-Simulation, GUID <code>{guid}</code>"));
    write_fmu::<M>(binaries, |p: &Platform| p.fmi2_folder, out_dir, &xml, &html)
}

/// Packs the FMI 2.0 archive into `out` and writes `out/<id>.modelDescription.xml` beside it
/// for inspection; returns the archive's path.
pub fn pack_into<M: Model>(binaries: &[Binary], out: &Path) -> Result<PathBuf, String> {
    let fmu = pack::<M>(binaries, out)?;
    let (xml, _) = model_description_xml::<M>()?;
    let xml_path = out.join(format!(
        "{}.modelDescription.xml",
        M::info().model_identifier
    ));
    std::fs::write(&xml_path, xml)
        .map_err(|e| format!("cannot write {}: {e}", xml_path.display()))?;
    Ok(fmu)
}
