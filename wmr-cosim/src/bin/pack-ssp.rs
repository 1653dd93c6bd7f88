//! `pack-ssp [FMU_DIR]`: writes FMU_DIR/wmr_closed_loop.ssp and FMU_DIR/osp/ (the OSP system
//! structure with copies of the FMUs) from `systems/wmr_closed_loop.toml` and the FMUs in
//! FMU_DIR (default target/fmu). `scripts/build-fmus` runs it.
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let dir = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target/fmu"));
    let system = wmr_system::System::closed_loop();
    match wmr_cosim::ssp::write_system_files(system, &dir, &dir) {
        Ok(p) => {
            println!("{}", p.display());
            println!(
                "{}",
                dir.join("osp").join("OspSystemStructure.xml").display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
