//! The web builds: `dist/` (the editor's page, its wasm and the JavaScript
//! package's example) and `pkg/` (the solver's npm package), with
//! wasm-bindgen run in-process at the exact version in Cargo.lock.

use std::path::{Path, PathBuf};

use crate::Result;
use crate::workspace::{Workspace, run_command};

impl Workspace {
    /// Builds the web editor into `dist/` and returns that directory. A
    /// `profiling` release build keeps the function names, for a browser's
    /// CPU profile (`debug` keeps them too).
    pub fn dist(&self, debug: bool, profiling: bool) -> Result<PathBuf> {
        let mut build = self.cargo();
        build.args(["build", "-p", "arap-wasm", "--lib", "--target", "wasm32-unknown-unknown"]);
        if !debug {
            build.arg("--release");
        }
        run_command(&mut build)?;
        let profile = if debug { "debug" } else { "release" };
        let wasm = self.target.join("wasm32-unknown-unknown").join(profile).join("arap_wasm.wasm");
        let dist = self.path("dist");
        bindgen(&wasm, &dist, Names { debug, keep: debug || profiling }, false)?;
        let web = self.path("web");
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
        copy_files(&self.path("web/examples"), &examples)?;
        let picture = self.path("assets/character.png");
        std::fs::copy(&picture, examples.join("character.png")).map_err(|e| format!("{}: {e}", picture.display()))?;
        let pkg = self.pkg()?;
        copy_files(&pkg, &dist.join("pkg"))?;
        println!("dist: {} ({} wasm: {:.2} MB)", dist.display(), profile, size as f64 / 1e6);
        Ok(dist)
    }

    /// Builds the solver's JavaScript package into `pkg/` and returns that
    /// directory: the wasm-bindgen ES module and TypeScript declarations, a
    /// `node.js` entry that loads the wasm from disk, `package.json` and a README.
    pub fn pkg(&self) -> Result<PathBuf> {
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
        let pkg = self.path("pkg");
        bindgen(&wasm, &pkg, Names { debug: false, keep: false }, true)?;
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

/// What a bundle keeps for debugging.
struct Names {
    /// wasm-bindgen's debug glue and the DWARF sections.
    debug: bool,
    /// The function names (the `name` section).
    keep: bool,
}

/// Empties `out` and writes the wasm-bindgen ES module (target `web`) of
/// `wasm` into it, in-process with the library pinned to the crate's version.
/// A release build loses the function names (the `name` section, 8% of the
/// editor's module; a panic's message and place are kept, only a console
/// stack shows numbers instead of names) and wasm-bindgen drops DWARF.
fn bindgen(wasm: &Path, out: &Path, names: Names, typescript: bool) -> Result {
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
        .debug(names.debug)
        .remove_name_section(!names.keep)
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
