//! Helpers shared by the CLI's integration tests.
#![allow(dead_code, clippy::unwrap_used)] // each test file uses some of them

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `arap` binary built for these tests.
pub fn arap(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_arap")).args(args).output().expect("run arap")
}

/// Runs `arap deform MESH --handles HANDLES -o OUT`, then `extra` arguments.
pub fn deform(mesh: &Path, handles: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args =
        vec!["deform", mesh.to_str().unwrap(), "--handles", handles.to_str().unwrap(), "-o", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    arap(&args)
}

/// Asserts that a run of `arap` succeeded, showing its stderr if not.
pub fn ok(output: &Output) {
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
}

/// The repository's `assets/` folder.
pub fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets")
}

/// A scratch folder of this test process.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("arap-cli-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The `x, y` of every `v` line of an OBJ text.
pub fn obj_vertices(text: &str) -> Vec<[f64; 2]> {
    text.lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let mut w = l.split_whitespace().map(|x| x.parse::<f64>().unwrap());
            [w.next().unwrap(), w.next().unwrap()]
        })
        .collect()
}
