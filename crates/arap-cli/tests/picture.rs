//! `arap mesh-image`, `arap deform` and `arap render` as a picture pipeline.
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::path::Path;

mod common;

use common::{arap, assets, obj_vertices, ok, temp_dir};

use image::RgbaImage;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn nearest(vertices: &[[f64; 2]], x: f64, y: f64) -> usize {
    (0..vertices.len())
        .min_by(|&a, &b| {
            let d = |v: [f64; 2]| (v[0] - x).hypot(v[1] - y);
            d(vertices[a]).total_cmp(&d(vertices[b]))
        })
        .unwrap()
}

fn load(path: &Path) -> RgbaImage {
    image::open(path).unwrap().into_rgba8()
}

#[test]
fn a_picture_is_meshed_deformed_and_rendered() {
    let dir = temp_dir("pipeline");
    let picture = assets().join("character.png");
    let (mesh, bent, handles) = (dir.join("character.obj"), dir.join("bent.obj"), dir.join("handles.json"));
    ok(&arap(&["mesh-image", s(&picture), "--density", "30", "-o", s(&mesh)]));
    let text = std::fs::read_to_string(&mesh).unwrap();
    assert!(text.lines().any(|l| l.starts_with("vt ")), "no texture coordinates");
    assert!(text.lines().filter(|l| l.starts_with("f ")).all(|l| l.contains('/')), "faces without vt");
    let rest = obj_vertices(&text);

    // Undeformed, the render is the picture (its opaque part exactly).
    let same = dir.join("same.png");
    ok(&arap(&["render", s(&mesh), "--texture", s(&picture), "-o", s(&same)]));
    let (source, rendered) = (load(&picture), load(&same));
    assert_eq!(rendered.dimensions(), source.dimensions());
    let differing = source.pixels().zip(rendered.pixels()).filter(|(a, b)| a[3] >= 128 && a != b).count();
    assert_eq!(differing, 0, "opaque pixels changed by an undeformed render");

    // Pin the feet, lift the raised hand (at about (78, 170) in the picture, y down) by 100 px.
    let (h, lift) = (512.0, 100.0);
    let feet = [nearest(&rest, 190.0, h - 470.0), nearest(&rest, 324.0, h - 470.0)];
    let hand = nearest(&rest, 78.0, h - 170.0);
    let target = [rest[hand][0], rest[hand][1] + lift];
    let json = format!(
        r#"{{ "handles": [ {{ "vertex": {}, "position": [{}, {}] }}, {{ "vertex": {}, "position": [{}, {}] }}, {{ "vertex": {hand}, "position": [{}, {}] }} ] }}"#,
        feet[0], rest[feet[0]][0], rest[feet[0]][1], feet[1], rest[feet[1]][0], rest[feet[1]][1], target[0], target[1]
    );
    std::fs::write(&handles, json).unwrap();
    ok(&arap(&["deform", s(&mesh), "--handles", s(&handles), "-o", s(&bent)]));
    let moved = dir.join("moved.png");
    ok(&arap(&["render", s(&bent), "--texture", s(&picture), "-o", s(&moved)]));
    let moved = load(&moved);
    // The hand's colour is now about 100 px higher, and its old place is empty.
    let (hx, hy) = (rest[hand][0].round() as u32 + 12, (h - rest[hand][1]).round() as u32);
    let before = source.get_pixel(hx, hy);
    assert!(before[3] == 255, "the hand pixel {hx},{hy} is opaque in the picture");
    assert!(moved.get_pixel(hx, hy)[3] < 128, "the hand's old place is still covered");
    let up = moved.get_pixel(hx, hy - lift as u32);
    assert!(up[3] == 255, "nothing where the hand went");
    let colour_distance: i32 = (0..3).map(|k| (i32::from(up[k]) - i32::from(before[k])).abs()).sum();
    assert!(colour_distance < 90, "the hand went elsewhere: {before:?} vs {up:?}");
    // The feet stay (up to resampling: the pins hold vertices, not pixels).
    let (a, b) = (moved.get_pixel(190, 470), source.get_pixel(190, 470));
    assert!((0..4).map(|k| (i32::from(a[k]) - i32::from(b[k])).abs()).sum::<i32>() < 16, "{a:?} vs {b:?}");

    // A given size scales the same view.
    let small = dir.join("small.png");
    ok(&arap(&["render", s(&mesh), "--texture", s(&picture), "-o", s(&small), "--width", "256"]));
    let small = load(&small);
    assert_eq!(small.dimensions(), (256, 256));
    assert_eq!(small.get_pixel(128, 60)[3], 255, "the head is at half size");
}

#[test]
fn every_bundled_picture_meshes() {
    let dir = temp_dir("bundled");
    for name in ["character", "ring", "two_parts"] {
        let out = dir.join(format!("{name}.obj"));
        ok(&arap(&["mesh-image", s(&assets().join(format!("{name}.png"))), "-o", s(&out)]));
        let text = std::fs::read_to_string(&out).unwrap();
        let uv_ok = text
            .lines()
            .filter_map(|l| l.strip_prefix("vt "))
            .all(|l| l.split_whitespace().map(|x| x.parse::<f64>().unwrap()).all(|x| (0.0..=1.0).contains(&x)));
        assert!(uv_ok, "{name}: texture coordinates outside [0, 1]");
    }
}

#[test]
fn bad_files_give_one_line_naming_the_file() {
    let dir = temp_dir("bad");
    let good_png = std::fs::read(assets().join("character.png")).unwrap();
    let write = |name: &str, bytes: &[u8]| {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        path
    };
    let truncated = write("truncated.png", &good_png[..good_png.len() / 3]);
    let text = write("text.png", b"hello, not a picture\n");
    let mut transparent_png = Vec::new();
    RgbaImage::new(8, 8).write_to(&mut std::io::Cursor::new(&mut transparent_png), image::ImageFormat::Png).unwrap();
    let transparent = write("clear.png", &transparent_png);
    let mesh = dir.join("mesh.obj");
    ok(&arap(&["mesh-image", s(&assets().join("two_parts.png")), "-o", s(&mesh)]));
    let out = dir.join("out");
    let no_uv = assets().join("bar.obj");
    let missing = dir.join("missing.png");
    let ring = assets().join("ring.png");

    let cases: Vec<(Vec<&str>, &Path, &str)> = vec![
        (vec!["mesh-image", s(&truncated), "-o", s(&out)], &truncated, "truncated"),
        (vec!["mesh-image", s(&text), "-o", s(&out)], &text, "not a PNG"),
        (vec!["mesh-image", s(&transparent), "-o", s(&out)], &transparent, "no opaque pixels"),
        (vec!["mesh-image", s(&missing), "-o", s(&out)], &missing, "No such file"),
        (vec!["mesh-image", s(&ring), "--density", "0", "-o", s(&out)], &ring, "density"),
        (vec!["render", s(&no_uv), "--texture", s(&ring), "-o", s(&out)], &no_uv, "texture coordinates"),
        (vec!["render", s(&mesh), "--texture", s(&truncated), "-o", s(&out)], &truncated, "truncated"),
        (vec!["render", s(&mesh), "--texture", s(&text), "-o", s(&out)], &text, "not a PNG"),
        (vec!["render", s(&text), "--texture", s(&ring), "-o", s(&out)], &text, "no triangles"),
        (vec!["render", s(&mesh), "--texture", s(&ring), "-o", s(&out), "--width", "0"], &out, "not possible"),
    ];
    for (args, file, expected) in cases {
        let result = arap(&args);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(1), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        let name = file.file_name().unwrap().to_str().unwrap();
        assert!(stderr.contains(name), "{args:?} does not name {name}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: expected {expected:?} in {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}
