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

/// The inside of a mesh's triangles at a point of the picture (mesh coordinates).
fn covers(vertices: &[[f64; 2]], faces: &[[usize; 3]], x: f64, y: f64) -> bool {
    faces.iter().any(|t| {
        let [a, b, c] = t.map(|v| vertices[v]);
        let side = |p: [f64; 2], q: [f64; 2]| (q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0]);
        let (d0, d1, d2) = (side(a, b), side(b, c), side(c, a));
        (d0 >= 0.0 && d1 >= 0.0 && d2 >= 0.0) || (d0 <= 0.0 && d1 <= 0.0 && d2 <= 0.0)
    })
}

fn obj_faces(text: &str) -> Vec<[usize; 3]> {
    text.lines()
        .filter_map(|l| l.strip_prefix("f "))
        .map(|l| {
            let v: Vec<usize> =
                l.split_whitespace().map(|w| w.split('/').next().unwrap().parse::<usize>().unwrap() - 1).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

#[test]
fn the_bundled_drawing_is_meshed_as_the_character_only() {
    let dir = temp_dir("drawing");
    let drawing = assets().join("drawing.jpg");
    let (auto, keep, remove) = (dir.join("auto.obj"), dir.join("keep.obj"), dir.join("remove.obj"));
    let verbose = arap(&["mesh-image", s(&drawing), "-o", s(&auto), "--verbose"]);
    ok(&verbose);
    let log = String::from_utf8_lossy(&verbose.stderr);
    assert!(log.contains("background removed") && log.contains("1 parts"), "{log}");
    ok(&arap(&["mesh-image", s(&drawing), "--background", "keep", "-o", s(&keep)]));
    ok(&arap(&["mesh-image", s(&drawing), "--background", "remove", "--threshold", "0.3", "-o", s(&remove)]));
    let read = |p: &Path| {
        let text = std::fs::read_to_string(p).unwrap();
        (obj_vertices(&text), obj_faces(&text))
    };
    let (h, w) = (768.0, 1024.0);
    for path in [&auto, &remove] {
        let (v, f) = read(path);
        // The paper's corners and the shadowed left edge are not meshed; the
        // figure's enclosed middle (the body, y down 300) and its head are.
        for (x, y) in [(5.0, 5.0), (w - 5.0, h - 5.0), (10.0, h / 2.0), (w - 10.0, 10.0)] {
            assert!(!covers(&v, &f, x, h - y), "{}: paper at ({x}, {y}) is meshed", path.display());
        }
        for (x, y) in [(w / 2.0, 300.0 * 768.0 / 560.0 + 27.0), (w / 2.0, 140.0 * 768.0 / 560.0 + 27.0)] {
            assert!(covers(&v, &f, x, h - y), "{}: the figure at ({x}, {y}) is not meshed", path.display());
        }
    }
    let (v, _) = read(&keep);
    let (lo_x, hi_x) = v.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| (lo.min(p[0]), hi.max(p[0])));
    assert_eq!((lo_x, hi_x), (0.0, w), "keep meshes the whole sheet");
}

#[test]
fn texture_out_writes_the_drawing_cut_out_of_its_paper_and_render_uses_it() {
    let dir = temp_dir("texture-out");
    let drawing = assets().join("drawing.jpg");
    let (mesh, cut, rendered) = (dir.join("d.obj"), dir.join("cut.png"), dir.join("rendered.png"));
    ok(&arap(&["mesh-image", s(&drawing), "-o", s(&mesh), "--texture-out", s(&cut)]));
    let texture = load(&cut);
    assert_eq!(texture.dimensions(), (1024, 768));
    // The paper's corners are transparent, the body's middle opaque.
    for (x, y) in [(5, 5), (1018, 762)] {
        assert_eq!(texture.get_pixel(x, y)[3], 0, "paper at ({x}, {y})");
    }
    assert_eq!(texture.get_pixel(512, (300.0f64 * 768.0 / 560.0 + 27.0) as u32)[3], 255);
    ok(&arap(&["render", s(&mesh), "--texture", s(&cut), "-o", s(&rendered)]));
    let out = load(&rendered);
    // Over black, nothing light outside the figure: the rendered picture's
    // pixels that are not opaque show no paper.
    let paper_like =
        out.pixels().filter(|p| p[3] > 0 && p[3] < 255 && f64::from(p[3]) / 255.0 * f64::from(p[0]) > 120.0).count();
    let edge = out.pixels().filter(|p| p[3] > 0 && p[3] < 255).count();
    assert!(edge > 100 && paper_like * 20 <= edge, "{paper_like} of {edge} edge pixels look like paper");
    // A picture kept whole is its own texture.
    let whole = dir.join("whole.png");
    ok(&arap(&["mesh-image", s(&drawing), "--background", "keep", "-o", s(&mesh), "--texture-out", s(&whole)]));
    assert!(load(&whole).pixels().all(|p| p[3] == 255));
}

/// Meshes the character and lifts its raised hand `lift` pixels, pinning the feet; returns the deformed OBJ.
fn lift_the_hand(dir: &Path, lift: f64) -> (std::path::PathBuf, std::path::PathBuf) {
    let picture = assets().join("character.png");
    let (mesh, bent, handles) = (dir.join("character.obj"), dir.join("bent.obj"), dir.join("handles.json"));
    ok(&arap(&["mesh-image", s(&picture), "--density", "30", "-o", s(&mesh)]));
    let rest = obj_vertices(&std::fs::read_to_string(&mesh).unwrap());
    let h = 512.0;
    let feet = [nearest(&rest, 190.0, h - 470.0), nearest(&rest, 324.0, h - 470.0)];
    let hand = nearest(&rest, 78.0, h - 170.0);
    let json = format!(
        r#"{{ "handles": [ {{ "vertex": {}, "position": [{}, {}] }}, {{ "vertex": {}, "position": [{}, {}] }}, {{ "vertex": {hand}, "position": [{}, {}] }} ] }}"#,
        feet[0],
        rest[feet[0]][0],
        rest[feet[0]][1],
        feet[1],
        rest[feet[1]][0],
        rest[feet[1]][1],
        rest[hand][0],
        rest[hand][1] + lift
    );
    std::fs::write(&handles, json).unwrap();
    ok(&arap(&["deform", s(&mesh), "--handles", s(&handles), "-o", s(&bent)]));
    (mesh, bent)
}

fn opaque_count(image: &RgbaImage) -> usize {
    image.pixels().filter(|p| p[3] >= 128).count()
}

#[test]
fn fit_keeps_a_hand_raised_above_the_frame_and_margin_adds_room() {
    let dir = temp_dir("fit");
    let picture = assets().join("character.png");
    // The hand is about 170 px below the top edge: lifted 260 px, it ends some 90 px above it.
    let (mesh, bent) = lift_the_hand(&dir, 260.0);
    let (cut, fit) = (dir.join("cut.png"), dir.join("fit.png"));
    ok(&arap(&["render", s(&bent), "--texture", s(&picture), "-o", s(&cut)]));
    ok(&arap(&["render", s(&bent), "--texture", s(&picture), "-o", s(&fit), "--fit"]));
    let (cut, fit) = (load(&cut), load(&fit));
    assert_eq!(cut.dimensions(), (512, 512), "the default stays the picture's frame");
    let above = fit.height() - 512;
    assert!(fit.width() >= 512 && above >= 60, "the canvas grew to {} x {}", fit.width(), fit.height());
    // The rows above the picture's frame hold the hand.
    let raised =
        (0..above).flat_map(|y| (0..fit.width()).map(move |x| (x, y))).filter(|&(x, y)| fit.get_pixel(x, y)[3] >= 128);
    assert!(raised.count() > 1000, "no hand above the frame");
    assert!(opaque_count(&fit) > opaque_count(&cut) + 1000);

    // An undeformed render with a margin: the picture, 20 px in from every side.
    let margin = dir.join("margin.png");
    ok(&arap(&["render", s(&mesh), "--texture", s(&picture), "-o", s(&margin), "--margin", "20"]));
    let (source, margin) = (load(&picture), load(&margin));
    assert_eq!(margin.dimensions(), (552, 552));
    let differing =
        source.enumerate_pixels().filter(|(x, y, p)| p[3] >= 128 && margin.get_pixel(x + 20, y + 20) != *p).count();
    assert_eq!(differing, 0);
}

#[test]
fn animate_fit_gives_every_frame_the_canvas_of_the_whole_motion() {
    let dir = temp_dir("animate-fit");
    let picture = assets().join("character.png");
    let (mesh, _) = lift_the_hand(&dir, 0.0);
    let rest = obj_vertices(&std::fs::read_to_string(&mesh).unwrap());
    let hand = nearest(&rest, 78.0, 512.0 - 170.0);
    let foot = nearest(&rest, 190.0, 512.0 - 470.0);
    let key = |t: f64, lift: f64| {
        format!(
            r#"{{ "time": {t}, "handles": [ {{ "vertex": {foot}, "position": [{}, {}] }}, {{ "vertex": {hand}, "position": [{}, {}] }} ] }}"#,
            rest[foot][0],
            rest[foot][1],
            rest[hand][0],
            rest[hand][1] + lift
        )
    };
    let keys = dir.join("keys.json");
    std::fs::write(&keys, format!(r#"{{ "keyframes": [ {}, {} ] }}"#, key(0.0, 0.0), key(1.0, 260.0))).unwrap();
    let (frames, gif) = (dir.join("frames"), dir.join("wave.gif"));
    ok(&arap(&[
        "animate",
        s(&mesh),
        "--keyframes",
        s(&keys),
        "--fps",
        "4",
        "-o",
        s(&frames),
        "--texture",
        s(&picture),
        "--gif",
        s(&gif),
        "--fit",
    ]));
    let first = load(&frames.join("frame_0000.png"));
    let last = load(&frames.join("frame_0004.png"));
    assert_eq!(first.dimensions(), last.dimensions(), "one canvas for every frame");
    assert!(first.height() >= 572, "the canvas holds the last frame's raised hand: {:?}", first.dimensions());
    let above = first.height() - 512;
    let raised = |image: &RgbaImage| {
        (0..above)
            .flat_map(|y| (0..image.width()).map(move |x| (x, y)))
            .filter(|&(x, y)| image.get_pixel(x, y)[3] >= 128)
            .count()
    };
    assert_eq!(raised(&first), 0, "the rest pose is below the frame's top");
    assert!(raised(&last) > 1000, "the last frame's hand is above it");
}

#[test]
fn bad_background_threshold_and_margin_values_give_one_line() {
    let dir = temp_dir("bad-values");
    let drawing = assets().join("drawing.jpg");
    let out = dir.join("out.obj");
    let png = dir.join("out.png");
    let mesh = dir.join("mesh.obj");
    ok(&arap(&["mesh-image", s(&assets().join("two_parts.png")), "-o", s(&mesh)]));
    let texture = assets().join("two_parts.png");
    let cases: Vec<(Vec<&str>, i32, &str)> = vec![
        (vec!["mesh-image", s(&drawing), "--background", "purple", "-o", s(&out)], 2, "purple"),
        (vec!["mesh-image", s(&drawing), "--threshold", "abc", "-o", s(&out)], 2, "abc"),
        (vec!["mesh-image", s(&drawing), "--threshold", "1.5", "-o", s(&out)], 1, "threshold"),
        (vec!["mesh-image", s(&drawing), "--threshold", "NaN", "-o", s(&out)], 1, "threshold"),
        (vec!["render", s(&mesh), "--texture", s(&texture), "-o", s(&png), "--margin=-5"], 1, "margin"),
        (vec!["render", s(&mesh), "--texture", s(&texture), "-o", s(&png), "--margin", "inf"], 1, "margin"),
        (vec!["render", s(&mesh), "--texture", s(&texture), "-o", s(&png), "--margin", "x"], 2, "margin"),
    ];
    for (args, code, expected) in cases {
        let result = arap(&args);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(code), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: expected {expected:?} in {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}
