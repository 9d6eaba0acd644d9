//! Where the workspace is, found at run time from the current directory
//! (not where this program was compiled: a target directory shared by two
//! clones holds one xtask binary for both), and running commands in it.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::Result;

/// Paths of the workspace.
#[derive(Debug)]
pub(crate) struct Workspace {
    pub root: PathBuf,
    pub target: PathBuf,
}

impl Workspace {
    /// The workspace around the current directory, and its target directory,
    /// as cargo sees them (`CARGO_TARGET_DIR`, `.cargo/config.toml`).
    pub fn locate() -> Result<Self> {
        let mut c = cargo_command();
        c.args(["metadata", "--no-deps", "--format-version", "1"]);
        let output = c.output().map_err(|e| format!("cannot run `cargo metadata`: {e}"))?;
        if !output.status.success() {
            return Err(format!(
                "`cargo metadata` failed (run cargo xtask inside the arap workspace): {}",
                String::from_utf8_lossy(&output.stderr).trim()
            ));
        }
        let metadata: serde_json::Value =
            serde_json::from_slice(&output.stdout).map_err(|e| format!("`cargo metadata` printed no JSON: {e}"))?;
        let path = |key: &str| {
            metadata[key].as_str().map(PathBuf::from).ok_or_else(|| format!("`cargo metadata` gave no {key}"))
        };
        let ws = Self { root: path("workspace_root")?, target: path("target_directory")? };
        if !ws.root.join("crates/xtask/Cargo.toml").is_file() {
            return Err(format!("{} is not the arap workspace (it has no crates/xtask)", ws.root.display()));
        }
        Ok(ws)
    }

    /// `cargo`, run in the workspace root.
    pub fn cargo(&self) -> Command {
        let mut c = cargo_command();
        c.current_dir(&self.root);
        c
    }

    /// A command run in the workspace root.
    pub fn command(&self, program: impl AsRef<std::ffi::OsStr>) -> Command {
        let mut c = Command::new(program);
        c.current_dir(&self.root);
        c
    }

    /// A path inside the workspace.
    pub fn path(&self, relative: impl AsRef<Path>) -> PathBuf {
        self.root.join(relative)
    }
}

/// The cargo that runs this program (`CARGO`), else the one on the `PATH`.
fn cargo_command() -> Command {
    Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
}

/// Runs `c`, showing it first; an error when it cannot start or fails.
pub(crate) fn run_command(c: &mut Command) -> Result {
    run_command_with(c, None)
}

/// [`run_command`]; with `on_line`, the command's standard output is read
/// line by line, echoed and handed to `on_line` too.
pub(crate) fn run_command_with(c: &mut Command, on_line: Option<&mut dyn FnMut(&str)>) -> Result {
    use std::io::BufRead as _;
    let shown = shown(c);
    println!("    $ {shown}");
    let cannot = |e: std::io::Error| format!("cannot run `{shown}`: {e}");
    let status = match on_line {
        None => c.status().map_err(cannot)?,
        Some(on_line) => {
            let mut child = c.stdout(std::process::Stdio::piped()).spawn().map_err(cannot)?;
            if let Some(out) = child.stdout.take() {
                for line in std::io::BufReader::new(out).lines() {
                    let line = line.map_err(|e| format!("`{shown}`: {e}"))?;
                    println!("{line}");
                    on_line(&line);
                }
            }
            child.wait().map_err(|e| format!("`{shown}`: {e}"))?
        }
    };
    if status.success() { Ok(()) } else { Err(format!("`{shown}` exited with {status}")) }
}

/// `c` as a person would type it.
pub(crate) fn shown(c: &Command) -> String {
    std::iter::once(c.get_program().to_string_lossy())
        .chain(c.get_args().map(|a| a.to_string_lossy()))
        .collect::<Vec<_>>()
        .join(" ")
}
