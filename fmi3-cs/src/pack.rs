//! Packing of the FMI 3.0 archive: the same shared library as the FMI 2.0 one (it exports both
//! function sets) under `binaries/x86_64-linux/`, with the FMI 3.0 `modelDescription.xml`.

use std::path::{Path, PathBuf};

use fmu_core::Model;
use fmu_core::archive::{documentation_html, write_fmu};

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

/// [`pack`] into `out`/fmi3, the place of the FMI 3.0 archives beside the FMI 2.0 ones.
pub fn pack_into<M: Model>(library: &Path, out: &Path) -> Result<PathBuf, String> {
    pack::<M>(library, &out.join("fmi3"))
}
