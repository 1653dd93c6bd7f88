//! `pack-ssp [FMU_DIR]`: writes FMU_DIR/wmr_closed_loop.ssp and FMU_DIR/osp/ (the OSP system
//! structure with copies of the FMUs) from `systems/wmr_closed_loop.toml`, FMU_DIR/osp_trajectory/
//! from `systems/wmr_trajectory_loop.toml`, FMU_DIR/wmr_trajectory_hil_loop.ssp, and
//! FMU_DIR/wmr_hil_loop.ssp and FMU_DIR/wmr_trajectory_loop.ssp from `systems/wmr_hil_loop.toml`
//! and `systems/wmr_trajectory_loop.toml`, with the FMUs in FMU_DIR (default target/fmu).
//! `scripts/build-fmus` runs it.
use std::path::PathBuf;
use std::process::ExitCode;

use wmr_cosim::ssp::write_system_files;
use wmr_system::System;

fn main() -> ExitCode {
    let dir = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target/fmu"));
    let osp = dir.join("osp");
    let osp_trajectory = dir.join("osp_trajectory");
    let written = write_system_files(System::closed_loop(), &dir, &dir, Some(&osp)).and_then(|a| {
        Ok([
            a,
            write_system_files(System::hil_loop(), &dir, &dir, None)?,
            write_system_files(System::trajectory_loop(), &dir, &dir, Some(&osp_trajectory))?,
            write_system_files(System::trajectory_hil_loop(), &dir, &dir, None)?,
        ])
    });
    match written {
        Ok(paths) => {
            for p in paths {
                println!("{}", p.display());
            }
            for d in [&osp, &osp_trajectory] {
                println!("{}", d.join("OspSystemStructure.xml").display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
