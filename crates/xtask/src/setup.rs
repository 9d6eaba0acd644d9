//! What a command needs on the machine, put there before the command runs:
//! the wasm32 target (through rustup), the Node packages of the Node and
//! browser tests (`npm ci` when `node_modules` is missing or older than the lock
//! file), and the system packages of the browser and desktop tests
//! (installed with apt-get when running as root on Debian, else a one-line
//! message with the command to run). A fresh clone needs nothing else.

use std::path::Path;
use std::process::Command;
use std::time::SystemTime;

use crate::Result;
use crate::workspace::{Workspace, run_command, shown};

/// What a command needs.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Needs {
    /// The wasm32-unknown-unknown target (web bundle, JavaScript package).
    pub wasm: bool,
    /// Node.js (the JavaScript package's tests and the browser tests).
    pub node: bool,
    /// Chromium and the browser tests' Node packages.
    pub browser: bool,
    /// Xvfb, ImageMagick, xdotool and the GL libraries of the desktop test.
    pub native: bool,
}

/// The target the web builds need.
const WASM_TARGET: &str = "wasm32-unknown-unknown";
/// The oldest Node.js the tests run on (`node --test` with reporters).
const NODE_MAJOR: u32 = 20;
/// The directory of the browser tests' `package.json`.
const BROWSER_TESTS: &str = "tests/browser";
/// The directory of the Node tests' `package.json` (the glTF validator and
/// glTF-Transform, which read the exported files).
const NODE_TESTS: &str = "tests/js";

/// How to tell whether a system package is installed.
#[derive(Clone, Copy, Debug)]
enum Probe {
    /// A program, by name on the `PATH` or by absolute path.
    Program(&'static str),
    /// A library: asked of dpkg (not checked where there is no dpkg).
    Debian,
}

/// A Debian package and how to tell it is there.
#[derive(Clone, Copy, Debug)]
struct Package {
    name: &'static str,
    probe: Probe,
}

/// What the browser tests drive (playwright-core with Debian's Chromium).
const BROWSER_PACKAGES: &[Package] = &[Package { name: "chromium", probe: Probe::Program("chromium") }];

/// What `tests/native/smoke.sh` runs the desktop editor with.
const NATIVE_PACKAGES: &[Package] = &[
    Package { name: "xvfb", probe: Probe::Program("xvfb-run") },
    Package { name: "imagemagick", probe: Probe::Program("/usr/bin/import") },
    Package { name: "xdotool", probe: Probe::Program("xdotool") },
    Package { name: "libgl1-mesa-dri", probe: Probe::Debian },
    Package { name: "libegl1", probe: Probe::Debian },
    Package { name: "libxkbcommon-x11-0", probe: Probe::Debian },
];

/// Puts on the machine what `needs` asks for, or says what to run.
///
/// # Errors
/// One line naming what is missing and the command that installs it.
pub(crate) fn ensure(ws: &Workspace, needs: Needs) -> Result {
    let mut wanted: Vec<Package> = Vec::new();
    if needs.browser {
        wanted.extend(BROWSER_PACKAGES);
    }
    if needs.native {
        wanted.extend(NATIVE_PACKAGES);
    }
    system_packages(&wanted)?;
    if needs.wasm {
        wasm_target(ws)?;
    }
    if needs.node || needs.browser {
        node()?;
    }
    if needs.node {
        node_packages(&ws.path(NODE_TESTS))?;
    }
    if needs.browser {
        node_packages(&ws.path(BROWSER_TESTS))?;
    }
    Ok(())
}

fn succeeds(c: &mut Command) -> bool {
    c.stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null()).status().is_ok_and(|s| s.success())
}

fn on_path(program: &str) -> bool {
    let path = Path::new(program);
    if path.is_absolute() {
        return path.is_file();
    }
    std::env::var_os("PATH").is_some_and(|paths| std::env::split_paths(&paths).any(|dir| dir.join(program).is_file()))
}

fn installed(package: &Package) -> bool {
    match package.probe {
        // The browser tests take Chromium from $CHROMIUM when it is set.
        Probe::Program("chromium") if std::env::var_os("CHROMIUM").is_some() => {
            std::env::var_os("CHROMIUM").is_some_and(|p| Path::new(&p).is_file())
        }
        Probe::Program(program) => on_path(program),
        Probe::Debian => !on_path("dpkg") || succeeds(Command::new("dpkg").args(["-s", package.name])),
    }
}

/// What to do about missing system packages.
#[derive(Debug, PartialEq, Eq)]
enum Plan {
    Nothing,
    Install(Vec<&'static str>),
    Stop(String),
}

/// The plan for `missing` packages, for a user who is root or not, on a
/// system with apt-get or not.
fn plan(missing: &[&'static str], root: bool, apt: bool) -> Plan {
    if missing.is_empty() {
        return Plan::Nothing;
    }
    let list = missing.join(" ");
    let skip = "or leave their tests out with --no-browser / --no-native";
    match (apt, root) {
        (true, true) => Plan::Install(missing.to_vec()),
        (true, false) => Plan::Stop(format!(
            "missing system packages {}: run `sudo apt-get install -y --no-install-recommends {list}` ({skip})",
            missing.join(", ")
        )),
        (false, _) => Plan::Stop(format!(
            "missing system packages {} (Debian's names): install them with your package manager ({skip})",
            missing.join(", ")
        )),
    }
}

fn is_root() -> bool {
    Command::new("id").arg("-u").output().is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

fn system_packages(wanted: &[Package]) -> Result {
    let missing: Vec<&'static str> = wanted.iter().filter(|p| !installed(p)).map(|p| p.name).collect();
    match plan(&missing, is_root(), on_path("apt-get")) {
        Plan::Nothing => Ok(()),
        Plan::Stop(message) => Err(message),
        Plan::Install(packages) => {
            println!("setup: installing {} with apt-get", packages.join(", "));
            let apt = |args: &[&str]| {
                let mut c = Command::new("apt-get");
                c.env("DEBIAN_FRONTEND", "noninteractive").args(args);
                c
            };
            run_command(&mut apt(&["update", "-qq"]))?;
            let mut install = apt(&["install", "-y", "-qq", "--no-install-recommends"]);
            install.args(&packages);
            run_command(&mut install)?;
            let still: Vec<&str> = wanted.iter().filter(|p| !installed(p)).map(|p| p.name).collect();
            if still.is_empty() { Ok(()) } else { Err(format!("apt-get did not install {}", still.join(", "))) }
        }
    }
}

/// Whether the toolchain that builds the workspace has the wasm32 target's
/// standard library.
fn has_wasm_target(ws: &Workspace) -> Result<bool> {
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let mut c = ws.command(rustc);
    c.args(["--print", "target-libdir", "--target", WASM_TARGET]);
    let output = c.output().map_err(|e| format!("cannot run `{}`: {e}", shown(&c)))?;
    if !output.status.success() {
        return Ok(false);
    }
    let dir = String::from_utf8_lossy(&output.stdout).trim().to_string();
    let has_core = std::fs::read_dir(&dir).into_iter().flatten().filter_map(std::result::Result::ok).any(|e| {
        let name = e.file_name();
        let name = name.to_string_lossy();
        name.starts_with("libcore-") && name.ends_with(".rlib")
    });
    Ok(has_core)
}

fn wasm_target(ws: &Workspace) -> Result {
    if has_wasm_target(ws)? {
        return Ok(());
    }
    let command = format!("rustup target add {WASM_TARGET}");
    if !on_path("rustup") {
        return Err(format!("the {WASM_TARGET} target is missing: run `{command}` (or add it to your Rust toolchain)"));
    }
    println!("setup: the {WASM_TARGET} target is missing: adding it");
    // In the workspace, so that rustup adds it to the toolchain rust-toolchain.toml names.
    run_command(ws.command("rustup").args(["target", "add", WASM_TARGET]))?;
    if has_wasm_target(ws)? { Ok(()) } else { Err(format!("`{command}` did not install the target")) }
}

/// The major version in `node --version`'s answer (`v20.11.1`).
fn node_major(version: &str) -> Option<u32> {
    version.trim().strip_prefix('v')?.split('.').next()?.parse().ok()
}

fn node() -> Result {
    let version = Command::new("node").arg("--version").output().ok().filter(|o| o.status.success());
    let version = version.map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    match version.as_deref().and_then(node_major) {
        Some(major) if major >= NODE_MAJOR => Ok(()),
        _ => Err(format!(
            "the JavaScript and browser tests need Node.js {NODE_MAJOR} or later ({}): install it \
             (https://nodejs.org, or `apt-get install nodejs npm` where the distribution has {NODE_MAJOR}+), \
             then run this again",
            version.map_or("`node` is not on the PATH".to_string(), |v| format!("this machine has {v}"))
        )),
    }
}

fn modified(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

/// Whether `dir`'s `node_modules` is missing or older than its lock file.
/// npm writes `node_modules/.package-lock.json` at every install.
fn node_packages_stale(dir: &Path) -> bool {
    let installed = modified(&dir.join("node_modules/.package-lock.json"));
    let lock = modified(&dir.join("package-lock.json"));
    match (installed, lock) {
        (None, _) => true,
        (Some(installed), Some(lock)) => installed < lock,
        (Some(_), None) => false,
    }
}

fn node_packages(dir: &Path) -> Result {
    if !node_packages_stale(dir) {
        return Ok(());
    }
    println!("setup: installing the Node packages of {}", dir.display());
    let mut npm = Command::new("npm");
    npm.current_dir(dir).args(["ci", "--no-audit", "--no-fund", "--loglevel=error"]);
    run_command(&mut npm).map_err(|e| format!("{e} (npm comes with Node.js)"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plans_for_missing_packages() {
        assert_eq!(plan(&[], false, true), Plan::Nothing);
        assert_eq!(plan(&["chromium", "xvfb"], true, true), Plan::Install(vec!["chromium", "xvfb"]));
        let Plan::Stop(message) = plan(&["chromium", "xvfb"], false, true) else { panic!("not root: stop") };
        assert!(message.contains("`sudo apt-get install -y --no-install-recommends chromium xvfb`"), "{message}");
        assert!(!message.contains('\n'));
        let Plan::Stop(message) = plan(&["xdotool"], true, false) else { panic!("no apt-get: stop") };
        assert!(message.contains("xdotool") && message.contains("package manager"), "{message}");
    }

    #[test]
    fn node_versions() {
        assert_eq!(node_major("v20.20.2\n"), Some(20));
        assert_eq!(node_major("v8.1.0"), Some(8));
        assert_eq!(node_major("20.1"), None);
    }

    #[test]
    fn node_packages_are_stale_when_missing_or_older_than_the_lock() {
        let dir = std::env::temp_dir().join(format!("xtask-npm-{}", std::process::id()));
        let modules = dir.join("node_modules");
        std::fs::create_dir_all(&modules).unwrap();
        let lock = dir.join("package-lock.json");
        std::fs::write(&lock, "{}").unwrap();
        assert!(node_packages_stale(&dir), "no install yet");
        let marker = modules.join(".package-lock.json");
        std::fs::write(&marker, "{}").unwrap();
        let set = |path: &Path, secs: u64| {
            let time = SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(secs);
            std::fs::File::options().write(true).open(path).unwrap().set_modified(time).unwrap();
        };
        set(&lock, 2_000_000_000);
        set(&marker, 1_000_000_000);
        assert!(node_packages_stale(&dir), "the lock file changed after the install");
        set(&marker, 2_000_000_001);
        assert!(!node_packages_stale(&dir));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
