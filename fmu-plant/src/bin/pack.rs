//! Packs target/<profile>/libwmr_plant.so into OUT_DIR/wmr_plant.fmu (default target/fmu).
fn main() -> std::process::ExitCode {
    fmi2_cs::pack::pack_main::<wmr_plant::WmrPlant>()
}
