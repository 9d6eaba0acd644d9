//! `cargo xtask test`: every check of the project in order, stopping at the
//! first failure, after setting the machine up for them ([`crate::setup`]).

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use crate::Result;
use crate::setup::{self, Needs};
use crate::workspace::{Workspace, run_command};

/// Which parts of `cargo xtask test` run.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Parts {
    /// The browser tests (Chromium).
    pub browser: bool,
    /// The desktop editor's smoke test (Xvfb).
    pub native: bool,
    /// The set-up of a fresh clone without the wasm32 target (`tests/fresh/clone.sh`).
    pub fresh: bool,
}

/// Runs `f` as a named step, timing it.
fn step(name: &str, f: &mut dyn FnMut() -> Result) -> Result {
    println!("==> {name}");
    let start = Instant::now();
    let result = f();
    let secs = start.elapsed().as_secs_f64();
    match &result {
        Ok(()) => println!("<== {name}: ok ({secs:.1} s)"),
        Err(e) => println!("<== {name}: FAILED after {secs:.1} s: {e}"),
    }
    result.map_err(|e| format!("step \"{name}\" failed: {e}"))
}

impl Workspace {
    pub fn test(&self, parts: Parts) -> Result {
        let total = Instant::now();
        let needs = Needs { wasm: true, node: true, browser: parts.browser, native: parts.native };
        step("set-up", &mut || setup::ensure(self, needs))?;
        let cargo = |args: &[&str]| {
            let mut c = self.cargo();
            c.args(args);
            c
        };
        step("cargo fmt --check", &mut || run_command(&mut cargo(&["fmt", "--all", "--check"])))?;
        step("clippy (native)", &mut || {
            run_command(&mut cargo(&["clippy", "--workspace", "--all-targets", "--", "-D", "warnings"]))
        })?;
        step("clippy (wasm32)", &mut || {
            run_command(&mut cargo(&[
                "clippy",
                "-p",
                "arap",
                "-p",
                "arap-wasm",
                "-p",
                "arap-editor",
                "--target",
                "wasm32-unknown-unknown",
                "--",
                "-D",
                "warnings",
            ]))
        })?;
        step("cargo test", &mut || run_command(&mut cargo(&["test", "--workspace"])))?;
        step("cargo doc (arap)", &mut || {
            let mut c = cargo(&["doc", "-p", "arap", "--no-deps"]);
            c.env("RUSTDOCFLAGS", "-D warnings");
            run_command(&mut c)
        })?;
        step("release build (editor, CLI)", &mut || {
            run_command(&mut cargo(&["build", "--release", "-p", "arap-editor", "-p", "arap-cli"]))
        })?;
        let mut dist = PathBuf::new();
        step("dist", &mut || {
            dist = self.dist(false, false)?;
            Ok(())
        })?;
        let release = self.target.join("release");
        step("JavaScript package tests (Node)", &mut || {
            // `dist` has just built the package into pkg/.
            let mut c = self.command("node");
            c.args(["--test", "--test-reporter=spec", "tests/js/"])
                .env("ARAP_PKG", self.path("pkg"))
                .env("ARAP_BIN", release.join("arap"));
            run_command(&mut c)
        })?;
        if parts.browser {
            step("browser tests", &mut || {
                let mut c = self.command("node");
                c.args(["--test", "--test-reporter=spec", "tests/browser/"])
                    .env("ARAP_DIST", &dist)
                    .env("ARAP_BIN", release.join("arap"));
                run_command(&mut c)
            })?;
        }
        if parts.native {
            step("native smoke test (Xvfb)", &mut || {
                let mut c = self.command("bash");
                c.arg("tests/native/smoke.sh").env("ARAP_EDITOR", release.join("arap-editor"));
                run_command(&mut c)
            })?;
        }
        if parts.fresh {
            step("fresh clone set-up", &mut || {
                let mut c: Command = self.command("bash");
                c.arg("tests/fresh/clone.sh").env("CARGO_TARGET_DIR", &self.target);
                run_command(&mut c)
            })?;
        }
        println!("all checks passed in {:.0} s", total.elapsed().as_secs_f64());
        Ok(())
    }
}
