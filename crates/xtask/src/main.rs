//! Project automation, run as `cargo xtask <command>` (the alias is in
//! `.cargo/config.toml`) from anywhere in the workspace:
//!
//! - `dist [--debug] [--profiling]`: builds the web editor into `dist/` (the
//!   wasm of `arap-wasm`, its wasm-bindgen glue made in-process, and `web/`;
//!   `--profiling`: a release build that keeps the function names);
//! - `serve [--port P] [--debug] [--profiling]`: `dist`, then serves `dist/` on
//!   `127.0.0.1:P` (default 8080; 0 picks a free port);
//! - `pkg`: builds the solver's JavaScript module (`arap-wasm` without the
//!   editor) into `pkg/` as an npm package for browsers and Node;
//! - `bench [--quick]`: the solver benchmark (`crates/arap/benches/solver.rs`):
//!   our Cholesky against faer and nalgebra-sparse on the ARAP matrices, and
//!   the deformer's drag and pin-change times; then the same 100k drag frame
//!   in Node's wasm (`bench.rs`); it ends with a `summary:` line of both;
//! - `setup [--no-browser] [--no-native]`: puts on the machine what `test` needs;
//! - `test [--no-browser] [--no-native] [--no-fresh]`: `setup`, then every
//!   check of the project, in order, stopping at the first failure.
//!
//! `dist`, `serve`, `pkg` and `test` set the machine up first (`setup.rs`):
//! the wasm32 target, the browser tests' Node packages and the system
//! packages the tests drive, so that they work on a fresh clone. Nothing
//! else is downloaded: wasm-bindgen is a library dependency pinned to the
//! exact `wasm-bindgen` version in `Cargo.lock`.
//!
//! - `workspace.rs`: the workspace found at run time, and running commands;
//! - `setup.rs`: what the commands need on the machine;
//! - `bundle.rs`: `dist/` and `pkg/`; `serve.rs`: the file server;
//! - `bench.rs`: `bench`, native and wasm;
//! - `checks.rs`: the steps of `test`.

use std::net::TcpListener;

mod bench;
mod bundle;
mod checks;
mod serve;
mod setup;
mod workspace;

use setup::Needs;
use workspace::Workspace;

type Result<T = ()> = std::result::Result<T, String>;

const USAGE: &str = "usage: cargo xtask <command>
  dist [--debug] [--profiling]                  build the web editor into dist/ (--profiling: release, with names)
  serve [--port P] [--debug] [--profiling]      dist, then serve dist/ on 127.0.0.1:P (default 8080)
  pkg                                           build the solver's JavaScript package into pkg/
  bench [--quick]                               solver benchmark against faer and nalgebra-sparse (--quick: up to 100k)
  setup [--no-browser] [--no-native]            install what the tests need (wasm32 target, Node and system packages)
  test [--no-browser] [--no-native] [--no-fresh]
                                                setup, then fmt, clippy (native + wasm32), tests, docs, builds,
                                                browser and Xvfb tests, and the set-up of a fresh clone";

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
        "dist" => &["--debug", "--profiling"],
        "pkg" => &[],
        "bench" => &["--quick"],
        "serve" => &["--debug", "--profiling", "--port"],
        "setup" => &["--no-browser", "--no-native"],
        "test" => &["--no-browser", "--no-native", "--no-fresh"],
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
    println!("xtask: workspace {}", ws.root.display());
    let web = Needs { wasm: true, ..Needs::default() };
    match command.as_str() {
        "dist" => {
            setup::ensure(&ws, web)?;
            ws.dist(flag("--debug"), flag("--profiling")).map(|_| ())
        }
        "pkg" => {
            setup::ensure(&ws, web)?;
            ws.pkg().map(|_| ())
        }
        "bench" => bench::bench(&ws, flag("--quick")),
        "serve" => {
            let port = match rest.iter().position(|a| a == "--port") {
                Some(i) => rest
                    .get(i + 1)
                    .and_then(|p| p.parse::<u16>().ok())
                    .ok_or_else(|| "--port needs a number from 0 to 65535".to_string())?,
                None => 8080,
            };
            setup::ensure(&ws, web)?;
            let dist = ws.dist(flag("--debug"), flag("--profiling"))?;
            let listener = TcpListener::bind(("127.0.0.1", port))
                .map_err(|e| format!("cannot listen on 127.0.0.1:{port}: {e}"))?;
            let addr = listener.local_addr().map_err(|e| e.to_string())?;
            println!("serving http://{addr}/");
            serve::serve(&listener, &dist);
            Ok(())
        }
        "setup" => {
            let needs = Needs { wasm: true, node: true, browser: !flag("--no-browser"), native: !flag("--no-native") };
            setup::ensure(&ws, needs)?;
            println!("setup: ready");
            Ok(())
        }
        "test" => ws.test(checks::Parts {
            browser: !flag("--no-browser"),
            native: !flag("--no-native"),
            fresh: !flag("--no-fresh"),
        }),
        _ => Err(USAGE.to_string()),
    }
}
