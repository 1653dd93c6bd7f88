//! Packs target/<profile>/libwmr_controller.so into OUT_DIR/wmr_controller.fmu (default target/fmu).
fn main() -> std::process::ExitCode {
    fmi2_cs::pack::pack_main::<wmr_controller::WmrController>()
}
