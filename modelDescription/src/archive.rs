//! Reading a description out of a `.fmu` archive.

/// The text of `modelDescription.xml` inside the `.fmu` archive at `fmu` (either FMI version),
/// or the error naming the archive.
pub fn xml_in_fmu(fmu: &std::path::Path) -> Result<String, String> {
    use std::io::Read;
    let fail = |e: &dyn std::fmt::Display| format!("{}: {e}", fmu.display());
    let file = std::fs::File::open(fmu).map_err(|e| fail(&e))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| fail(&e))?;
    let mut xml = String::new();
    zip.by_name("modelDescription.xml")
        .map_err(|e| fail(&e))?
        .read_to_string(&mut xml)
        .map_err(|e| fail(&e))?;
    Ok(xml)
}
