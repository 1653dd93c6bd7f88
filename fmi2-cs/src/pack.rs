//! Packing of the FMI 2.0 `.fmu` archive: `modelDescription.xml`, `binaries/linux64/<id>.so` and
//! `documentation/index.html` generated from the variable table.

use std::path::{Path, PathBuf};

use fmu_core::Model;
use fmu_core::archive::{documentation_html, write_fmu};

use crate::description::model_description_xml;

/// Writes `<out_dir>/<model_identifier>.fmu` from the shared library at `library` and returns
/// its path. Entries have fixed time stamps so the same inputs give the same archive.
pub fn pack<M: Model>(library: &Path, out_dir: &Path) -> Result<PathBuf, String> {
    let (xml, guid) = model_description_xml::<M>()?;
    let html = documentation_html::<M>(&format!("FMI 2.0 Co-Simulation, GUID <code>{guid}</code>"));
    write_fmu::<M>(library, out_dir, &xml, "linux64", &html)
}

/// Packs the FMI 2.0 archive into `out` and writes `out/<id>.modelDescription.xml` beside it
/// for inspection; returns the archive's path.
pub fn pack_into<M: Model>(library: &Path, out: &Path) -> Result<PathBuf, String> {
    let fmu = pack::<M>(library, out)?;
    let (xml, _) = model_description_xml::<M>()?;
    let xml_path = out.join(format!(
        "{}.modelDescription.xml",
        M::info().model_identifier
    ));
    std::fs::write(&xml_path, xml)
        .map_err(|e| format!("cannot write {}: {e}", xml_path.display()))?;
    Ok(fmu)
}
