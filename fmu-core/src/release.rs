//! What every FMU of this workspace says of its release, declared once: the version and the
//! licence are the workspace's (`Cargo.toml`, `[workspace.package]`: every crate, this one
//! included, takes them from there), the copyright is this crate's. Both versions' descriptions
//! and the archive's documentation read them here (FMI 2.0 and FMI 3.0 `fmiModelDescription`:
//! `version`, `copyright`, `license`).

/// The version of the workspace, and so of every FMU built from it.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The licence of every FMU (an SPDX expression: the files LICENSE-MIT and LICENSE-APACHE).
pub const LICENSE: &str = env!("CARGO_PKG_LICENSE");

/// The copyright notice every FMU states.
pub const COPYRIGHT: &str = "Copyright (c) 2026 the wmr-fmu developers";

#[cfg(test)]
mod tests {
    #[test]
    fn the_release_is_the_workspaces() {
        let manifest = include_str!("../../Cargo.toml");
        let package = &manifest[manifest.find("[workspace.package]").unwrap()..];
        let value = |key: &str| {
            let line = package.lines().find(|l| l.starts_with(key)).unwrap();
            line.split('"').nth(1).unwrap().to_string()
        };
        assert_eq!(super::VERSION, value("version"));
        assert_eq!(super::LICENSE, value("license"));
        assert_eq!(super::LICENSE, "MIT OR Apache-2.0");
    }
}
