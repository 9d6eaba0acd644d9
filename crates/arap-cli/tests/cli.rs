//! Runs the `arap` binary on good and bad files.
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod common;

use common::{arap, assets, deform, obj_vertices, temp_dir};

#[test]
fn deforms_every_bundled_asset_and_keeps_the_faces() {
    let dir = temp_dir("assets");
    for name in ["figure", "annulus", "bar"] {
        let mesh = assets().join(format!("{name}.obj"));
        let handles = assets().join(format!("{name}.handles.json"));
        let out = dir.join(format!("{name}.obj"));
        let result = deform(&mesh, &handles, &out, &[]);
        assert!(result.status.success(), "{name}: {}", String::from_utf8_lossy(&result.stderr));
        let input = std::fs::read_to_string(&mesh).unwrap();
        let output = std::fs::read_to_string(&out).unwrap();
        let faces = |t: &str| t.lines().filter(|l| l.starts_with("f ")).map(str::to_owned).collect::<Vec<_>>();
        assert_eq!(faces(&input), faces(&output), "{name}: faces changed");
        let (before, after) = (obj_vertices(&input), obj_vertices(&output));
        assert_eq!(before.len(), after.len());
        let moved = before.iter().zip(&after).filter(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]) > 1e-3).count();
        assert!(moved > before.len() / 4, "{name}: only {moved} vertices moved");
    }
}

#[test]
fn threads_change_nothing_but_the_speed() {
    // A disk of about 30 000 vertices: large enough to be shared out.
    let dir = temp_dir("threads");
    let mesh = arap::shapes::disk(1.0, 100).unwrap();
    let mesh_path = dir.join("disk.obj");
    let obj = arap::io::obj::ObjMesh::from_mesh(mesh.clone(), None).unwrap();
    std::fs::write(&mesh_path, arap::io::obj::write_obj(&obj, mesh.positions())).unwrap();
    let v = |x: f64, y: f64| mesh.nearest_vertex(arap::DVec2::new(x, y));
    let handles = format!(
        r#"{{"handles": [{{"vertex": {}, "position": [0.9, 0.4]}}, {{"vertex": {}, "position": [-0.7, 0.0]}}]}}"#,
        v(0.7, 0.0),
        v(-0.7, 0.0)
    );
    let handles_path = dir.join("handles.json");
    std::fs::write(&handles_path, handles).unwrap();
    let mut results = Vec::new();
    for threads in ["1", "2", "0"] {
        let out = dir.join(format!("out{threads}.obj"));
        let run = deform(&mesh_path, &handles_path, &out, &["--threads", threads]);
        assert!(run.status.success(), "--threads {threads}: {}", String::from_utf8_lossy(&run.stderr));
        results.push(obj_vertices(&std::fs::read_to_string(&out).unwrap()));
    }
    for other in &results[1..] {
        let worst = results[0].iter().zip(other).map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1])).fold(0.0, f64::max);
        assert!(worst < 1e-8, "threads moved a vertex by {worst:e}");
    }
    let moved = results[0].iter().zip(mesh.positions()).filter(|(a, b)| (a[0] - b.x).hypot(a[1] - b.y) > 1e-2).count();
    assert!(moved > 1000, "a real deformation ({moved} vertices moved)");
    let bad = arap(&["deform", "m.obj", "--handles", "h.json", "-o", "o.obj", "--threads", "many"]);
    assert_eq!(bad.status.code(), Some(2), "a bad thread count is a usage error");
}

/// Each case: file name, mesh text, handles text, and a word the message must contain.
const BAD_CASES: &[(&str, &str, &str, &str)] = &[
    ("empty.obj", "", r#"{"handles": []}"#, "no triangles"),
    ("garbage.obj", "\u{0}\u{1}\u{2}garbage", r#"{"handles": []}"#, "not a text file"),
    ("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", r#"{"handles": []}"#, "line 2"),
    ("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", r#"{"handles": []}"#, "only 3"),
    ("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", r#"{"handles": []}"#, "no triangles"),
    (
        "ok.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        r#"{"handles": [{"vertex": 7, "position": [0, 0]}]}"#,
        "vertex 7",
    ),
    ("ok.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "{not json", "handles JSON"),
];

#[test]
fn bad_input_exits_non_zero_with_one_line_naming_the_file() {
    let dir = temp_dir("bad");
    for (i, (name, mesh, handles, expected)) in BAD_CASES.iter().enumerate() {
        let mesh_path = dir.join(format!("{i}-{name}"));
        let handles_path = dir.join(format!("{i}-handles.json"));
        std::fs::write(&mesh_path, mesh).unwrap();
        std::fs::write(&handles_path, handles).unwrap();
        let out = dir.join("out.obj");
        let result = deform(&mesh_path, &handles_path, &out, &[]);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(1), "{name}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{name}: {stderr}");
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        assert!(stderr.contains(expected), "{name}: {stderr}");
        let named = if expected.contains("JSON") || expected.contains("vertex 7") { &handles_path } else { &mesh_path };
        assert!(stderr.contains(named.file_name().unwrap().to_str().unwrap()), "{name}: {stderr}");
    }
    let missing = arap(&["deform", "/nonexistent/mesh.obj", "--handles", "x.json", "-o", "y.obj"]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/mesh.obj"));
    assert_eq!(arap(&["deform"]).status.code(), Some(2), "usage errors exit 2");
}

#[test]
fn the_mode_comes_from_the_flag_or_the_file() {
    let dir = temp_dir("modes");
    let mesh = assets().join("bar.obj");
    let plain = std::fs::read_to_string(assets().join("bar.handles.json")).unwrap();
    let with_mode = plain.replacen('{', r#"{ "mode": "distort", "#, 1);
    let (plain_path, mode_path) = (dir.join("plain.json"), dir.join("mode.json"));
    std::fs::write(&plain_path, &plain).unwrap();
    std::fs::write(&mode_path, &with_mode).unwrap();
    let run = |handles: &std::path::Path, name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let result = deform(&mesh, handles, &out, extra);
        assert!(result.status.success(), "{name}: {}", String::from_utf8_lossy(&result.stderr));
        obj_vertices(&std::fs::read_to_string(out).unwrap())
    };
    let normal = run(&plain_path, "normal.obj", &[]);
    let distort = run(&plain_path, "distort.obj", &["--mode", "distort"]);
    let rigid = run(&plain_path, "rigid.obj", &["--mode", "rigid"]);
    assert_ne!(normal, distort);
    assert_ne!(normal, rigid);
    assert_eq!(run(&mode_path, "file.obj", &[]), distort, "the file's mode");
    assert_eq!(run(&mode_path, "flag.obj", &["--mode", "normal"]), normal, "the flag wins");
    let bad = deform(&mesh, &plain_path, &dir.join("bad.obj"), &["--mode", "stiff"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown mode"));
}
