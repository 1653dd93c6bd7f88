//! Packing of the FMI 3.0 archive: the same libraries as the FMI 2.0 one (each exports both
//! function sets) under the FMI 3.0 platform tuples (`binaries/x86_64-linux/`,
//! `x86_64-windows/`, `aarch64-linux/`), with the FMI 3.0 `modelDescription.xml`.

use std::path::{Path, PathBuf};

use fmu_core::Model;
use fmu_core::archive::{
    Binary, Platform, documentation_html, write_description_beside, write_fmu,
};

use crate::description::model_description_xml;

/// Writes `<out_dir>/<model_identifier>.fmu` (FMI 3.0) and `<out_dir>/<id>.modelDescription.xml`.
pub fn pack<M: Model>(binaries: &[Binary], out_dir: &Path) -> Result<PathBuf, String> {
    let (xml, token) = model_description_xml::<M>()?;
    let html = documentation_html::<M>(&format!(
        "FMI 3.0 Co-Simulation, instantiation token <code>{token}</code>"
    ));
    let fmu = write_fmu::<M>(binaries, |p: &Platform| p.tuple, out_dir, &xml, &html)?;
    write_description_beside::<M>(out_dir, &xml)?;
    Ok(fmu)
}

/// [`pack`] into `out`/fmi3, the place of the FMI 3.0 archives beside the FMI 2.0 ones.
pub fn pack_into<M: Model>(binaries: &[Binary], out: &Path) -> Result<PathBuf, String> {
    pack::<M>(binaries, &out.join("fmi3"))
}
