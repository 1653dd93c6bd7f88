//! Packs target/<profile>/libwmr_plant.so into OUT_DIR/wmr_plant.fmu (default target/fmu), and as FMI 3.0 into OUT_DIR/fmi3.
fn main() -> std::process::ExitCode {
    type M = wmr_plant::WmrPlant;
    fmu_core::archive::pack_main::<M>(&[
        fmi2_export::pack::pack_into::<M>,
        fmi3_export::pack::pack_into::<M>,
    ])
}
