//! Packs target/<profile>/libwmr_plant.so into OUT_DIR/wmr_plant.fmu (default target/fmu), and as FMI 3.0 into OUT_DIR/fmi3.
fn main() -> std::process::ExitCode {
    fmi3_cs::pack::pack_main::<wmr_plant::WmrPlant>()
}
