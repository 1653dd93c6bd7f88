//! The description is a function of the declaration alone: the XML this test build generates
//! equals the one inside the release-built `target/fmu/wmr_controller.fmu` (another build, another
//! profile), byte for byte, and so do the GUIDs.
use std::io::Read;

#[test]
fn two_builds_write_the_same_model_description() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/fmu/wmr_controller.fmu");
    let file = std::fs::File::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (run scripts/build-fmus first)", path.display()));
    let mut packed = String::new();
    zip::ZipArchive::new(file)
        .unwrap()
        .by_name("modelDescription.xml")
        .unwrap()
        .read_to_string(&mut packed)
        .unwrap();
    let (here, guid) =
        fmi2_cs::description::model_description_xml::<wmr_controller::WmrController>().unwrap();
    assert_eq!(here, packed);
    assert!(packed.contains(&format!("guid=\"{guid}\"")));
}
