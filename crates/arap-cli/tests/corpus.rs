//! Runs `arap` over the bad-input corpus (`tests/data/bad/`, made by
//! `tests/data/make_bad.py`) and checks each defined outcome: exit code,
//! a one-line message naming the file, no panic, under 10 s and 1 GiB.
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

mod common;

use common::temp_dir;

const TIME_LIMIT: Duration = Duration::from_secs(10);
/// Address-space limit for each run, in KiB (1 GiB).
const MEMORY_LIMIT_KIB: u64 = 1 << 20;

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/bad")
}

/// Runs `arap ARGS` under a 1 GiB address-space limit, timed.
fn run_limited(args: &[&str]) -> (Output, Duration) {
    let start = Instant::now();
    let output = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {MEMORY_LIMIT_KIB} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_arap"))
        .args(args)
        .output()
        .unwrap();
    (output, start.elapsed())
}

struct Case {
    command: String,
    input: PathBuf,
    extra: Option<PathBuf>,
    exit: Option<i32>,
    text: String,
}

fn run_case(case: &Case, out_dir: &Path) -> Result<String, String> {
    let output = out_dir.join("out");
    let frames = out_dir.join("frames");
    let (input, out) = (case.input.to_str().unwrap(), output.to_str().unwrap());
    let args: Vec<&str> = match case.command.as_str() {
        "deform" => vec!["deform", input, "--handles", case.extra.as_ref().unwrap().to_str().unwrap(), "-o", out],
        "mesh-image" => vec!["mesh-image", input, "-o", out],
        "animate" => {
            vec![
                "animate",
                input,
                "--keyframes",
                case.extra.as_ref().unwrap().to_str().unwrap(),
                "--fps",
                "4",
                "-o",
                frames.to_str().unwrap(),
            ]
        }
        other => return Err(format!("unknown command {other}")),
    };
    let (result, elapsed) = run_limited(&args);
    let stderr = String::from_utf8_lossy(&result.stderr).into_owned();
    let code = result.status.code();
    let name = |p: &Path| p.file_name().unwrap().to_string_lossy().into_owned();
    let summary = format!("exit {code:?} in {elapsed:.2?}: {}", stderr.trim_end());
    if stderr.contains("panicked") || code.is_none() {
        return Err(format!("crashed: {summary}"));
    }
    if elapsed > TIME_LIMIT {
        return Err(format!("too slow: {summary}"));
    }
    match (case.exit, code) {
        (Some(want), Some(got)) if want != got => return Err(format!("expected exit {want}: {summary}")),
        (None, Some(got)) if got != 0 && got != 1 => return Err(format!("expected exit 0 or 1: {summary}")),
        _ => {}
    }
    if code == Some(1) {
        if stderr.trim_end().lines().count() != 1 {
            return Err(format!("not one line: {summary}"));
        }
        let files = [Some(&case.input), case.extra.as_ref()];
        if !files.iter().flatten().any(|f| stderr.contains(&name(f))) {
            return Err(format!("message names no file: {summary}"));
        }
    }
    if !stderr.contains(&case.text) {
        return Err(format!("message lacks {:?}: {summary}", case.text));
    }
    Ok(summary)
}

fn cases() -> Vec<Case> {
    let manifest = std::fs::read_to_string(corpus().join("cases.tsv")).unwrap();
    manifest
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|line| {
            let f: Vec<&str> = line.split('\t').collect();
            Case {
                command: f[0].into(),
                input: corpus().join(f[1]),
                extra: (!f[2].is_empty()).then(|| corpus().join(f[2])),
                exit: f[3].parse().ok(),
                text: f.get(4).copied().unwrap_or("").into(),
            }
        })
        .collect()
}

#[test]
fn every_corpus_case_has_its_defined_outcome() {
    let all = cases();
    assert!(all.len() >= 40, "the corpus has {} cases", all.len());
    let dir = temp_dir("corpus");
    let mut failures = Vec::new();
    for case in &all {
        match run_case(case, &dir) {
            Ok(summary) => eprintln!("ok   {}: {summary}", case.input.display()),
            Err(why) => failures.push(format!("{}: {why}", case.input.display())),
        }
    }
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), all.len(), failures.join("\n"));
}

#[test]
fn huge_inputs_are_refused_quickly_within_memory() {
    let dir = temp_dir("corpus");
    // 10 million vertices: over the 4 million limit.
    let big_mesh = dir.join("ten_million.obj");
    {
        let mut file = std::io::BufWriter::new(std::fs::File::create(&big_mesh).unwrap());
        for _ in 0..10_000_000 {
            file.write_all(b"v 0 0 0\n").unwrap();
        }
        file.write_all(b"f 1 2 3\n").unwrap();
    }
    let handles = corpus().join("two.json");
    let case = Case {
        command: "deform".into(),
        input: big_mesh.clone(),
        extra: Some(handles),
        exit: Some(1),
        text: "too many vertices".into(),
    };
    run_case(&case, &dir).unwrap();
    std::fs::remove_file(&big_mesh).unwrap();

    // A million handles: over the 100 000 limit.
    let million = dir.join("million_handles.json");
    let entries = vec![r#"{"vertex": 0, "position": [0, 0]}"#; 1_000_000].join(",");
    std::fs::write(&million, format!("{{\"handles\": [{entries}]}}")).unwrap();
    let case = Case {
        command: "deform".into(),
        input: corpus().join("grid.obj"),
        extra: Some(million),
        exit: Some(1),
        text: "too many handles".into(),
    };
    run_case(&case, &dir).unwrap();
}

#[test]
fn a_16k_picture_is_refused_from_its_header() {
    // 16384 x 16384 RGBA is 1 GiB decoded: over MAX_PICTURE_PIXELS (100 M),
    // so it must be refused before decoding, inside the 1 GiB limit. The file
    // is a real, complete PNG (streamed row by row: opaque bottom half).
    const SIDE: u32 = 16_384;
    let dir = temp_dir("corpus");
    let path = dir.join("huge_16k.png");
    {
        let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        let mut encoder = png::Encoder::new(file, SIDE, SIDE);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Fastest);
        let mut writer = encoder.write_header().unwrap();
        let mut stream = writer.stream_writer().unwrap();
        let transparent = vec![0u8; SIDE as usize * 4];
        let opaque = vec![255u8; SIDE as usize * 4];
        for row in 0..SIDE {
            stream.write_all(if row < SIDE / 2 { &transparent } else { &opaque }).unwrap();
        }
        stream.finish().unwrap();
    }
    let case = Case {
        command: "mesh-image".into(),
        input: path.clone(),
        extra: None,
        exit: Some(1),
        text: "the picture has 16384 x 16384 pixels, more than the limit of 100000000 pixels".into(),
    };
    let result = run_case(&case, &dir);
    std::fs::remove_file(&path).unwrap();
    eprintln!("16k picture: {}", result.unwrap());
}
