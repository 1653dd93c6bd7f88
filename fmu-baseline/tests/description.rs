//! The description is a function of the declaration alone: the XML this test build generates
//! equals the one inside the release-built `target/fmu/wmr_baseline.fmu`, byte for byte.

#[test]
fn two_builds_write_the_same_model_description() {
    let packed =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/fmu/wmr_baseline.fmu");
    fmi2_export::testing::assert_packed_description_is_generated::<wmr_baseline::WmrBaseline>(
        &packed,
    );
}
