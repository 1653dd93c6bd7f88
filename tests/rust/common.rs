//! Helpers for the tests over the built `.fmu` files (`scripts/build-fmus` makes them; set
//! WMR_FMU_DIR to test another folder).

use std::io::Read;
use std::path::PathBuf;

use model_description::ModelDescription;

pub fn fmu_path(id: &str) -> PathBuf {
    let dir = std::env::var_os("WMR_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu"));
    let p = dir.join(format!("{id}.fmu"));
    assert!(
        p.is_file(),
        "{} is missing: run scripts/build-fmus first",
        p.display()
    );
    p
}

/// The model description inside a `.fmu`, read with this project's own reader.
pub fn description(id: &str) -> ModelDescription {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu_path(id)).unwrap()).unwrap();
    let mut xml = String::new();
    zip.by_name("modelDescription.xml")
        .unwrap()
        .read_to_string(&mut xml)
        .unwrap();
    ModelDescription::from_xml(&xml).unwrap()
}

/// Value reference of the variable `name`.
pub fn vr(md: &ModelDescription, name: &str) -> u32 {
    md.variable(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .1
        .value_reference
}

/// Extracts the shared library of a `.fmu` into a fresh folder and returns its path.
pub fn extract_library(id: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!(
        "wmr-fmu-test-{id}-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu_path(id)).unwrap()).unwrap();
    let mut so = Vec::new();
    zip.by_name(&format!("binaries/linux64/{id}.so"))
        .unwrap()
        .read_to_end(&mut so)
        .unwrap();
    let lib = dir.join(format!("{id}.so"));
    std::fs::write(&lib, so).unwrap();
    (dir, lib)
}
