//! What the command-line tests share: running the built binary, its standard error, and a
//! temporary folder per test file.

// Each test file includes this module and uses part of it.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs the built `curvest` with `args`.
pub fn curvest(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_curvest"))
        .args(args)
        .output()
        .expect("run curvest")
}

/// The run's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `curvest-TAG-PID` in the system's temporary folder, created if missing.
pub fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("curvest-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}
