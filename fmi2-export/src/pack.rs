//! Packing of the FMI 2.0 `.fmu` archive: `modelDescription.xml`, each platform's library
//! under FMI 2.0's folder name (`binaries/linux64/<id>.so`, `binaries/win64/<id>.dll`,
//! `binaries/aarch64-linux/<id>.so`) and `documentation/index.html` generated from the
//! variable table.

use std::path::{Path, PathBuf};

use fmu_core::Model;
use fmu_core::archive::{
    Binary, Platform, documentation_html, write_description_beside, write_fmu,
};

use crate::description::model_description_xml;

/// Writes `<out_dir>/<model_identifier>.fmu` from the libraries `binaries` and
/// `<out_dir>/<id>.modelDescription.xml` beside it for inspection; returns the archive's path.
/// Entries have fixed time stamps so the same inputs give the same archive.
pub fn pack<M: Model>(binaries: &[Binary], out_dir: &Path) -> Result<PathBuf, String> {
    let (xml, guid) = model_description_xml::<M>()?;
    let html = documentation_html::<M>(&format!("FMI 2.0 Co-Simulation, GUID <code>{guid}</code>"));
    let fmu = write_fmu::<M>(binaries, |p: &Platform| p.fmi2_folder, out_dir, &xml, &html)?;
    write_description_beside::<M>(out_dir, &xml)?;
    Ok(fmu)
}

/// [`pack`] into `out`, the place of the FMI 2.0 archives.
pub fn pack_into<M: Model>(binaries: &[Binary], out: &Path) -> Result<PathBuf, String> {
    pack::<M>(binaries, out)
}
