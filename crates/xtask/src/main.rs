//! Project automation, run as `cargo xtask <command>` (the alias is in
//! `.cargo/config.toml`):
//!
//! - `dist [--debug]`: builds the web editor into `dist/` (the wasm of
//!   `arap-wasm`, its wasm-bindgen glue made in-process, and `web/`);
//! - `serve [--port P] [--debug]`: `dist`, then serves `dist/` on
//!   `127.0.0.1:P` (default 8080; 0 picks a free port);
//! - `bench [--quick]`: the solver benchmark (`crates/arap/benches/solver.rs`):
//!   our Cholesky against faer and nalgebra-sparse on the ARAP matrices, and
//!   the deformer's drag and pin-change times, ending with a `summary:` line;
//! - `pkg`: builds the solver's JavaScript module (`arap-wasm` without the
//!   editor) into `pkg/` as an npm package for browsers and Node;
//! - `test [--no-browser] [--no-native]`: every check of the project, in
//!   order, stopping at the first failure (the Node tests of the JavaScript
//!   package always run; the browser and Xvfb tests can be skipped).
//!
//! Nothing here downloads anything but the Node tests' npm packages (`npm ci`
//! in `tests/js`, pinned by its `package-lock.json`): wasm-bindgen is a
//! library dependency pinned to the exact `wasm-bindgen` version in `Cargo.lock`.

use std::io::{BufRead as _, BufReader, Read as _, Write as _};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

type Result<T = ()> = std::result::Result<T, String>;

const USAGE: &str = "usage: cargo xtask <command>
  dist [--debug]                     build the web editor into dist/
  serve [--port P] [--debug]         dist, then serve dist/ on 127.0.0.1:P (default 8080)
  pkg                                build the solver's JavaScript package into pkg/
  bench [--quick]                    solver benchmark against faer and nalgebra-sparse (--quick: up to 100k)
  test [--no-browser] [--no-native]  fmt, clippy (native + wasm32), tests, docs, builds, browser and Xvfb tests";

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Err(e) = run(&args) {
        eprintln!("xtask: {e}");
        std::process::exit(1);
    }
}

fn run(args: &[String]) -> Result {
    let (command, rest) = args.split_first().ok_or_else(|| USAGE.to_string())?;
    let flag = |name: &str| rest.iter().any(|a| a == name);
    let known: &[&str] = match command.as_str() {
        "dist" => &["--debug"],
        "pkg" => &[],
        "bench" => &["--quick"],
        "serve" => &["--debug", "--port"],
        "test" => &["--no-browser", "--no-native"],
        "help" | "--help" | "-h" => {
            println!("{USAGE}");
            return Ok(());
        }
        other => return Err(format!("unknown command {other:?}\n{USAGE}")),
    };
    let mut it = rest.iter();
    while let Some(a) = it.next() {
        if !known.contains(&a.as_str()) {
            return Err(format!("unknown option {a:?} for {command}\n{USAGE}"));
        }
        if a == "--port" {
            it.next();
        }
    }
    let ws = Workspace::locate()?;
    match command.as_str() {
        "dist" => ws.dist(flag("--debug")).map(|_| ()),
        "pkg" => ws.pkg().map(|_| ()),
        "bench" => {
            let mut c = ws.cargo();
            c.args(["bench", "-p", "arap", "--bench", "solver", "--"]);
            if flag("--quick") {
                c.arg("--quick");
            }
            run_command(&mut c)
        }
        "serve" => {
            let port = match rest.iter().position(|a| a == "--port") {
                Some(i) => rest
                    .get(i + 1)
                    .and_then(|p| p.parse::<u16>().ok())
                    .ok_or_else(|| "--port needs a number from 0 to 65535".to_string())?,
                None => 8080,
            };
            let dist = ws.dist(flag("--debug"))?;
            let listener = TcpListener::bind(("127.0.0.1", port))
                .map_err(|e| format!("cannot listen on 127.0.0.1:{port}: {e}"))?;
            let addr = listener.local_addr().map_err(|e| e.to_string())?;
            println!("serving http://{addr}/");
            serve(&listener, &dist);
            Ok(())
        }
        "test" => ws.test(!flag("--no-browser"), !flag("--no-native")),
        _ => Err(USAGE.to_string()),
    }
}

/// Paths of the workspace.
struct Workspace {
    root: PathBuf,
    target: PathBuf,
}

impl Workspace {
    fn locate() -> Result<Self> {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"))
            .ancestors()
            .nth(2)
            .ok_or("cannot find the workspace root")?
            .to_path_buf();
        let target = match std::env::var_os("CARGO_TARGET_DIR") {
            Some(dir) if !dir.is_empty() => {
                let dir = PathBuf::from(dir);
                if dir.is_absolute() { dir } else { root.join(dir) }
            }
            _ => root.join("target"),
        };
        Ok(Self { root, target })
    }

    fn cargo(&self) -> Command {
        let mut c = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
        c.current_dir(&self.root);
        c
    }

    /// Builds the web editor into `dist/` and returns that directory.
    fn dist(&self, debug: bool) -> Result<PathBuf> {
        let mut build = self.cargo();
        build.args(["build", "-p", "arap-wasm", "--lib", "--target", "wasm32-unknown-unknown"]);
        if !debug {
            build.arg("--release");
        }
        run_command(&mut build)?;
        let profile = if debug { "debug" } else { "release" };
        let wasm = self.target.join("wasm32-unknown-unknown").join(profile).join("arap_wasm.wasm");
        let dist = self.root.join("dist");
        bindgen(&wasm, &dist, debug, false)?;
        let web = self.root.join("web");
        let entries = std::fs::read_dir(&web).map_err(|e| format!("{}: {e}", web.display()))?;
        for entry in entries {
            let entry = entry.map_err(|e| e.to_string())?;
            if entry.file_type().map_err(|e| e.to_string())?.is_file() {
                let to = dist.join(entry.file_name());
                std::fs::copy(entry.path(), &to).map_err(|e| format!("copy to {}: {e}", to.display()))?;
            }
        }
        let bg = dist.join("arap_wasm_bg.wasm");
        let size = std::fs::metadata(&bg).map(|m| m.len()).unwrap_or(0);

        // The integration example: web/examples/, the JavaScript package and a picture.
        let examples = dist.join("examples");
        copy_files(&self.root.join("web/examples"), &examples)?;
        let picture = self.root.join("assets/character.png");
        std::fs::copy(&picture, examples.join("character.png")).map_err(|e| format!("{}: {e}", picture.display()))?;
        let pkg = self.pkg()?;
        copy_files(&pkg, &dist.join("pkg"))?;
        println!("dist: {} ({} wasm: {:.2} MB)", dist.display(), profile, size as f64 / 1e6);
        Ok(dist)
    }

    /// Builds the solver's JavaScript package into `pkg/` and returns that
    /// directory: the wasm-bindgen ES module and TypeScript declarations, a
    /// `node.js` entry that loads the wasm from disk, `package.json` and a README.
    fn pkg(&self) -> Result<PathBuf> {
        let mut build = self.cargo();
        build.args([
            "build",
            "-p",
            "arap-wasm",
            "--lib",
            "--target",
            "wasm32-unknown-unknown",
            "--release",
            "--no-default-features",
        ]);
        run_command(&mut build)?;
        let wasm = self.target.join("wasm32-unknown-unknown/release/arap_wasm.wasm");
        let pkg = self.root.join("pkg");
        bindgen(&wasm, &pkg, false, true)?;
        let write = |name: &str, text: &str| {
            let path = pkg.join(name);
            std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
        };
        write("node.js", PKG_NODE_ENTRY)?;
        write(
            "node.d.ts",
            "export * from './arap_wasm.js';
",
        )?;
        write("package.json", &PKG_JSON.replace("VERSION", env!("CARGO_PKG_VERSION")))?;
        write("README.md", PKG_README)?;
        let size = std::fs::metadata(pkg.join("arap_wasm_bg.wasm")).map(|m| m.len()).unwrap_or(0);
        println!("pkg: {} (wasm: {:.2} MB)", pkg.display(), size as f64 / 1e6);
        Ok(pkg)
    }

    fn test(&self, browser: bool, native: bool) -> Result {
        let total = Instant::now();
        let step = |name: &str, f: &mut dyn FnMut() -> Result| -> Result {
            println!("==> {name}");
            let start = Instant::now();
            let result = f();
            let secs = start.elapsed().as_secs_f64();
            match &result {
                Ok(()) => println!("<== {name}: ok ({secs:.1} s)"),
                Err(e) => println!("<== {name}: FAILED after {secs:.1} s: {e}"),
            }
            result.map_err(|e| format!("step \"{name}\" failed: {e}"))
        };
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
            dist = self.dist(false)?;
            Ok(())
        })?;
        let release = self.target.join("release");
        step("JavaScript package tests (Node)", &mut || {
            // The glTF tests' npm packages (validator, glTF-Transform), exactly as locked.
            let js = self.root.join("tests/js");
            run_command(Command::new("npm").current_dir(&js).args([
                "ci",
                "--no-audit",
                "--no-fund",
                "--loglevel=error",
            ]))?;
            // `dist` has just built the package into pkg/.
            let pkg = self.root.join("pkg");
            let mut c = Command::new("node");
            c.current_dir(&self.root)
                .args(["--test", "--test-reporter=spec", "tests/js/"])
                .env("ARAP_PKG", &pkg)
                .env("ARAP_BIN", release.join("arap"));
            run_command(&mut c)
        })?;
        if browser {
            step("browser tests", &mut || {
                let dir = self.root.join("tests/browser");
                if !dir.join("node_modules/playwright-core").exists() {
                    return Err(format!("run `npm install` in {} first", dir.display()));
                }
                let mut c = Command::new("node");
                c.current_dir(&self.root)
                    .args(["--test", "--test-reporter=spec", "tests/browser/"])
                    .env("ARAP_DIST", &dist)
                    .env("ARAP_BIN", release.join("arap"));
                run_command(&mut c)
            })?;
        }
        if native {
            step("native smoke test (Xvfb)", &mut || {
                let mut c = Command::new("bash");
                c.current_dir(&self.root).arg("tests/native/smoke.sh").env("ARAP_EDITOR", release.join("arap-editor"));
                run_command(&mut c)
            })?;
        }
        println!("all checks passed in {:.0} s", total.elapsed().as_secs_f64());
        Ok(())
    }
}

/// Node entry of the package: instantiates the wasm from the file beside it,
/// so `import { Deformer } from 'arap'` works without `init()`.
const PKG_NODE_ENTRY: &str = "// Node entry: loads the wasm from disk, then re-exports the API.
import { readFileSync } from 'node:fs';
import init from './arap_wasm.js';

await init({ module_or_path: readFileSync(new URL('./arap_wasm_bg.wasm', import.meta.url)) });

export * from './arap_wasm.js';
";

const PKG_JSON: &str = r#"{
  "name": "arap",
  "version": "VERSION",
  "description": "As-rigid-as-possible 2D shape deformation (Igarashi et al.), compiled from Rust to WebAssembly",
  "license": "MIT OR Apache-2.0",
  "type": "module",
  "main": "./node.js",
  "types": "./arap_wasm.d.ts",
  "exports": {
    ".": {
      "node": { "types": "./node.d.ts", "default": "./node.js" },
      "types": "./arap_wasm.d.ts",
      "default": "./arap_wasm.js"
    }
  },
  "files": ["arap_wasm.js", "arap_wasm.d.ts", "arap_wasm_bg.wasm", "arap_wasm_bg.wasm.d.ts", "node.js", "node.d.ts", "README.md"],
  "engines": { "node": ">=20" }
}
"#;

const PKG_README: &str = r#"# arap

As-rigid-as-possible deformation of 2D triangle meshes (Igarashi, Moscovich &
Hughes 2005, in the two-step form of Igarashi & Igarashi 2009), compiled from
Rust to WebAssembly. Pin points of a mesh, move them, and the mesh follows
while every part keeps its shape.

## In a browser (ES module)

```js
import init, { Deformer } from './arap_wasm.js';
await init(); // fetches arap_wasm_bg.wasm next to the script

const positions = new Float64Array([0, 0, 1, 0, 1, 1, 0, 1]); // x, y per vertex
const triangles = new Uint32Array([0, 1, 2, 0, 2, 3]);
const deformer = new Deformer(positions, triangles);
deformer.setHandles(new Uint32Array([0, 2]));                  // pin vertices 0 and 2
const out = new Float64Array(2 * deformer.vertexCount);
deformer.solveInto(new Float64Array([0, 0, 1.5, 1.2]), out);   // one x, y per handle, every frame
deformer.free();
```

## In Node 20

```js
import { Deformer } from 'arap'; // the node entry loads the wasm itself
const d = Deformer.fromObj(objText);
d.setHandlesJson(handlesJson);   // {"handles": [{"vertex": 3, "position": [1, 2]}, ...]}
const out = d.solve(d.currentTargets());
```

Also: `setPointHandles(triangles, bary)` for pins inside triangles,
`locate(x, y)` to find the triangle under a point, `meshPicture(pngBytes,
density)` to mesh a picture's opaque region (positions, triangles and
texture coordinates), `memoryBytes()`. Every failure (a bad mesh, a missing
vertex, NaN targets, a freed object) throws an `Error` with a readable
message. Types are in `arap_wasm.d.ts`.
"#;

/// Empties `out` and writes the wasm-bindgen ES module (target `web`) of
/// `wasm` into it, in-process with the library pinned to the crate's version.
fn bindgen(wasm: &Path, out: &Path, debug: bool, typescript: bool) -> Result {
    if out.exists() {
        std::fs::remove_dir_all(out).map_err(|e| format!("cannot clear {}: {e}", out.display()))?;
    }
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    wasm_bindgen_cli_support::Bindgen::new()
        .input_path(wasm)
        .web(true)
        .map_err(|e| format!("wasm-bindgen: {e:#}"))?
        // Without this, `init()` with no argument cannot find the .wasm.
        .omit_default_module_path(false)
        .debug(debug)
        .typescript(typescript)
        .generate(out)
        .map_err(|e| format!("wasm-bindgen on {}: {e:#}", wasm.display()))
}

/// Copies the files (not folders) of `from` into `to`, creating it.
fn copy_files(from: &Path, to: &Path) -> Result {
    std::fs::create_dir_all(to).map_err(|e| format!("cannot create {}: {e}", to.display()))?;
    for entry in std::fs::read_dir(from).map_err(|e| format!("{}: {e}", from.display()))? {
        let entry = entry.map_err(|e| e.to_string())?;
        if entry.file_type().map_err(|e| e.to_string())?.is_file() {
            let target = to.join(entry.file_name());
            std::fs::copy(entry.path(), &target).map_err(|e| format!("copy to {}: {e}", target.display()))?;
        }
    }
    Ok(())
}

fn run_command(c: &mut Command) -> Result {
    let shown = format!(
        "{} {}",
        c.get_program().to_string_lossy(),
        c.get_args().map(|a| a.to_string_lossy()).collect::<Vec<_>>().join(" ")
    );
    println!("    $ {shown}");
    let status = c.status().map_err(|e| format!("cannot run `{shown}`: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("`{shown}` exited with {status}")) }
}

/// Serves the files under `root` forever (one thread per connection).
fn serve(listener: &TcpListener, root: &Path) {
    for stream in listener.incoming() {
        let Ok(stream) = stream else { continue };
        let root = root.to_path_buf();
        std::thread::spawn(move || {
            if let Err(e) = respond(stream, &root) {
                eprintln!("serve: {e}");
            }
        });
    }
}

fn respond(mut stream: TcpStream, root: &Path) -> std::io::Result<()> {
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut request = String::new();
    reader.read_line(&mut request)?;
    // Skip the headers.
    let mut line = String::new();
    while reader.read_line(&mut line)? > 2 {
        line.clear();
    }
    let mut parts = request.split_whitespace();
    let (method, target) = (parts.next().unwrap_or(""), parts.next().unwrap_or("/"));
    let path = target.split(['?', '#']).next().unwrap_or("/");
    let relative = if path.ends_with('/') { format!("{path}index.html") } else { path.to_string() };
    let safe = !relative.split('/').any(|c| c == "..") && !relative.contains('\\');
    let file = root.join(relative.trim_start_matches('/'));
    let (status, mime, body) = match (method, safe) {
        ("GET" | "HEAD", true) => match std::fs::File::open(&file).and_then(|mut f| {
            let mut body = Vec::new();
            f.read_to_end(&mut body).map(|_| body)
        }) {
            Ok(body) => ("200 OK", mime(&file), body),
            Err(_) => ("404 Not Found", "text/plain; charset=utf-8", b"not found\n".to_vec()),
        },
        ("GET" | "HEAD", false) => ("403 Forbidden", "text/plain; charset=utf-8", b"forbidden\n".to_vec()),
        _ => ("405 Method Not Allowed", "text/plain; charset=utf-8", b"method not allowed\n".to_vec()),
    };
    write!(
        stream,
        "HTTP/1.1 {status}\r\nContent-Type: {mime}\r\nContent-Length: {}\r\nCache-Control: no-cache\r\nConnection: close\r\n\r\n",
        body.len()
    )?;
    if method != "HEAD" {
        stream.write_all(&body)?;
    }
    stream.flush()
}

fn mime(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()).unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "wasm" => "application/wasm",
        "css" => "text/css; charset=utf-8",
        "json" => "application/json",
        "png" => "image/png",
        "jpg" | "jpeg" => "image/jpeg",
        "svg" => "image/svg+xml",
        "ico" => "image/x-icon",
        "obj" | "mtl" | "txt" => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}
