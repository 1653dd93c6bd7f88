//! Packs target/<profile>/libwmr_sensor.so into OUT_DIR/wmr_sensor.fmu (default target/fmu).
fn main() -> std::process::ExitCode {
    fmi2_cs::pack::pack_main::<wmr_sensor::WmrSensor>()
}
