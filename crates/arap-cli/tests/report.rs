//! `arap deform --report`: the report's figures against the output's own
//! geometry, computed here from the OBJ files.
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod common;

use common::{assets, deform, obj_vertices, ok, temp_dir};

/// The 0-based vertex triples of every `f` line (triangles).
fn obj_faces(text: &str) -> Vec<[usize; 3]> {
    text.lines()
        .filter_map(|l| l.strip_prefix("f "))
        .map(|l| {
            let v: Vec<usize> =
                l.split_whitespace().map(|c| c.split('/').next().unwrap().parse::<usize>().unwrap() - 1).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

fn signed_area(p: &[[f64; 2]], t: [usize; 3]) -> f64 {
    let (a, b, c) = (p[t[0]], p[t[1]], p[t[2]]);
    0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
}

fn report(mesh: &std::path::Path, handles: &str, name: &str, mode: &str) -> (serde_json::Value, usize) {
    let dir = temp_dir(name);
    let (h, out, report) = (dir.join("h.json"), dir.join("out.obj"), dir.join("report.json"));
    std::fs::write(&h, handles).unwrap();
    ok(&deform(mesh, &h, &out, &["--report", report.to_str().unwrap(), "--mode", mode]));
    let value: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let rest_text = std::fs::read_to_string(mesh).unwrap();
    let (rest, faces) = (obj_vertices(&rest_text), obj_faces(&rest_text));
    let deformed = obj_vertices(&std::fs::read_to_string(&out).unwrap());
    let inverted = faces
        .iter()
        .filter(|&&t| {
            let (before, after) = (signed_area(&rest, t), signed_area(&deformed, t));
            after == 0.0 || after.signum() != before.signum()
        })
        .count();
    (value, inverted)
}

#[test]
fn the_inverted_count_is_the_outputs_own() {
    let bar = assets().join("bar.obj");
    // The left end's top corner pulled below its bottom one while the right
    // end stays: the left end is mirrored, which no rotation gives, so
    // triangles there turn over.
    let folding = r#"{"handles": [{"vertex": 0, "position": [0, 0]}, {"vertex": 264, "position": [0, -1]},
        {"vertex": 32, "position": [4, 0]}]}"#;
    let (value, inverted) = report(&bar, folding, "report-fold", "normal");
    assert_eq!(value["inverted_triangles"].as_u64().unwrap() as usize, inverted, "{value}");
    assert!(inverted > 0, "the case folds: {value}");
    assert!(value["max_distortion"].as_f64().unwrap() > 1.0);
    assert!(value["arap_energy"].as_f64().unwrap() > 0.0);
    // At rest: nothing inverted, no distortion, no area change, no energy.
    let rest = r#"{"handles": [{"vertex": 0, "position": [0, 0]}, {"vertex": 264, "position": [0, 1]}]}"#;
    let (value, inverted) = report(&bar, rest, "report-rest", "normal");
    assert_eq!((value["inverted_triangles"].as_u64().unwrap(), inverted), (0, 0));
    assert!((value["max_distortion"].as_f64().unwrap() - 1.0).abs() < 1e-6, "{value}");
    assert!(value["mean_area_change"].as_f64().unwrap() < 1e-6, "{value}");
    assert!(value["arap_energy"].as_f64().unwrap() < 1e-9, "{value}");
}
