//! Helpers for afford's end-to-end tests: locating and running the `afford` binary.

use std::path::PathBuf;
use std::process::{Command, Output};

/// The path of the `afford` binary of the profile these tests were built with, building it
/// first if it is not there yet.
pub fn afford_bin() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test> -> target/<profile>
    let profile_dir = exe
        .parent()
        .and_then(|p| p.parent())
        .expect("target/<profile>")
        .to_path_buf();
    let bin = profile_dir.join("afford");
    if !bin.exists() {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.args(["build", "-p", "afford-experiments", "--bin", "afford"]);
        if profile_dir.file_name().is_some_and(|n| n == "release") {
            cmd.arg("--release");
        }
        let status = cmd.status().expect("run cargo build");
        assert!(status.success(), "cargo build of afford failed");
    }
    bin
}

/// Runs `afford` with `args` and returns its output.
pub fn afford(args: &[&str]) -> Output {
    Command::new(afford_bin())
        .args(args)
        .output()
        .expect("run afford")
}
