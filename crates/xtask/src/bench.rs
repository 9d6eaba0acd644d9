//! `cargo xtask bench`: the solver benchmark, then the same 100k drag frame
//! in Node's wasm, with one `summary:` line holding both.
//!
//! The benchmark (`crates/arap/benches/solver.rs`) writes its 100k disk and
//! handles to a JSON file (`--wasm-case`); `wasm_bench.mjs` builds the same
//! deformer through the JavaScript package (`pkg/`) and times the same
//! frames. Both run on one thread (wasm has no threads here), so
//! `wasm_frame_ratio_native_100k` compares like with like on this host.

use crate::Result;
use crate::setup::{self, Needs};
use crate::workspace::{Workspace, run_command_with};

/// Runs the benchmark (`--quick`: sizes up to 100k) and the wasm frame.
pub(crate) fn bench(ws: &Workspace, quick: bool) -> Result {
    let case = ws.target.join("wasm-bench-100k.json");
    let _ = std::fs::remove_file(&case);
    let mut c = ws.cargo();
    c.args(["bench", "-p", "arap", "--bench", "solver", "--"]);
    if quick {
        c.arg("--quick");
    }
    c.arg("--wasm-case").arg(&case);
    let native = summary_of(run_echoing(&mut c)?.as_deref())?;

    setup::ensure(ws, Needs { wasm: true, node: true, ..Needs::default() })?;
    let pkg = ws.pkg()?;
    let mut node = ws.command("node");
    node.arg(ws.path("crates/xtask/wasm_bench.mjs")).env("ARAP_PKG", &pkg).env("ARAP_WASM_CASE", &case);
    let wasm = summary_of(run_echoing(&mut node)?.as_deref())?;

    let value = |keys: &[(String, f64)], name: &str| keys.iter().find(|(k, _)| k == name).map(|(_, v)| *v);
    let mut keys = native.clone();
    keys.extend(wasm.iter().cloned());
    // The native frame on one thread (the bench's default may use more).
    let native_frame = value(&native, "drag_ms_100k_one_thread").or_else(|| value(&native, "drag_ms_100k"));
    if let (Some(w), Some(n)) = (value(&wasm, "wasm_frame_ms_100k"), native_frame) {
        keys.push(("wasm_frame_ratio_native_100k".into(), w / n));
    }
    let line: Vec<String> = keys.iter().map(|(k, v)| format!("{k}={v:.3}")).collect();
    println!("summary: {}", line.join(" "));
    Ok(())
}

/// Runs `c`, echoing its output, and returns its last `summary:` line.
fn run_echoing(c: &mut std::process::Command) -> Result<Option<String>> {
    let mut summary = None;
    run_command_with(
        c,
        Some(&mut |line: &str| {
            if let Some(rest) = line.strip_prefix("summary: ") {
                summary = Some(rest.to_string());
            }
        }),
    )?;
    Ok(summary)
}

/// The `key=value` pairs of a summary line.
fn summary_of(line: Option<&str>) -> Result<Vec<(String, f64)>> {
    let line = line.ok_or("no `summary:` line in the output")?;
    line.split_whitespace()
        .map(|pair| {
            let (k, v) = pair.split_once('=').ok_or_else(|| format!("bad summary entry {pair:?}"))?;
            let v: f64 = v.parse().map_err(|_| format!("bad summary value {pair:?}"))?;
            Ok((k.to_string(), v))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_lines_are_read_and_bad_ones_refused() {
        let keys = summary_of(Some("drag_ms_100k=11.500 solve_ratio_faer_100k=0.970")).unwrap();
        assert_eq!(keys, vec![("drag_ms_100k".to_string(), 11.5), ("solve_ratio_faer_100k".to_string(), 0.97)]);
        assert!(summary_of(None).is_err());
        assert!(summary_of(Some("drag_ms_100k")).is_err());
        assert!(summary_of(Some("drag_ms_100k=fast")).is_err());
    }
}
