//! `arap render --handles`: the overlap list decides which part is drawn in
//! front where parts overlap, and changes no other pixel.
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod common;

use std::path::Path;

use common::{arap, ok, temp_dir};
use image::{Rgba, RgbaImage};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Two squares of 20 x 20 mesh units (= pixels of the 30 x 30 texture)
/// overlapping in `[10, 20]²`: A (vertices 0-3) textured red, B (4-7) blue.
const TWO_SQUARES: &str = "\
v 0 0 0\nv 20 0 0\nv 20 20 0\nv 0 20 0\n\
v 10 10 0\nv 30 10 0\nv 30 30 0\nv 10 30 0\n\
vt 0.1 0.5\nvt 0.9 0.5\n\
f 1/1 2/1 3/1\nf 1/1 3/1 4/1\nf 5/2 6/2 7/2\nf 5/2 7/2 8/2\n";

fn texture() -> RgbaImage {
    RgbaImage::from_fn(30, 30, |x, _| if x < 15 { Rgba([255, 0, 0, 255]) } else { Rgba([0, 0, 255, 255]) })
}

fn render(dir: &Path, name: &str, handles: Option<&str>) -> RgbaImage {
    let (mesh, picture, out) = (dir.join("squares.obj"), dir.join("texture.png"), dir.join(format!("{name}.png")));
    let mut args = vec!["render", s(&mesh), "--texture", s(&picture), "-o", s(&out)];
    let handles_path = dir.join(format!("{name}.json"));
    if let Some(json) = handles {
        std::fs::write(&handles_path, json).unwrap();
        args.extend(["--handles", s(&handles_path)]);
    }
    ok(&arap(&args));
    image::open(&out).unwrap().to_rgba8()
}

#[test]
fn overlap_depth_changes_the_pixels_where_parts_overlap_and_nowhere_else() {
    let dir = temp_dir("overlap");
    std::fs::write(dir.join("squares.obj"), TWO_SQUARES).unwrap();
    texture().save(dir.join("texture.png")).unwrap();
    // Extent 0: a pin paints its own vertex, so only its square's triangles rise.
    let a_front =
        render(&dir, "a_front", Some(r#"{"handles": [], "overlap": [{"vertex": 0, "depth": 1, "extent": 0}]}"#));
    let b_front =
        render(&dir, "b_front", Some(r#"{"handles": [], "overlap": [{"vertex": 4, "depth": 1, "extent": 0}]}"#));
    let plain = render(&dir, "plain", None);
    let no_list = render(&dir, "no_list", Some(r#"{"handles": []}"#));
    assert_eq!(plain, no_list, "a file without overlap pins keeps the index order");
    assert_eq!(plain, b_front, "index order draws the later square (B) in front");

    // Image rows run down: mesh y in [10, 20] is rows 10..20 as well (30 - y).
    let inside = |x: u32, y: u32| (10..20).contains(&x) && (10..20).contains(&y);
    let mut changed = 0;
    for (x, y, a) in a_front.enumerate_pixels() {
        let b = b_front.get_pixel(x, y);
        if a != b {
            changed += 1;
            assert!(inside(x, y), "pixel ({x}, {y}) outside the overlap changed: {a:?} vs {b:?}");
        } else {
            assert!(!inside(x, y) || a[3] == 0, "pixel ({x}, {y}) in the overlap did not change");
        }
    }
    assert_eq!(changed, 100, "every overlap pixel changes");
    assert_eq!(*a_front.get_pixel(15, 15), Rgba([255, 0, 0, 255]), "A (red) in front");
    assert_eq!(*b_front.get_pixel(15, 15), Rgba([0, 0, 255, 255]), "B (blue) in front");
    // A negative depth on B sends it back: the same picture as A in front.
    let b_back =
        render(&dir, "b_back", Some(r#"{"handles": [], "overlap": [{"vertex": 4, "depth": -1, "extent": 0}]}"#));
    assert_eq!(b_back, a_front);
}

#[test]
fn a_bad_overlap_list_is_one_line_naming_the_file() {
    let dir = temp_dir("overlap-bad");
    std::fs::write(dir.join("squares.obj"), TWO_SQUARES).unwrap();
    texture().save(dir.join("texture.png")).unwrap();
    let handles = dir.join("bad.json");
    std::fs::write(&handles, r#"{"handles": [], "overlap": [{"vertex": 8, "depth": 1, "extent": 1}]}"#).unwrap();
    let (mesh, picture, out) = (dir.join("squares.obj"), dir.join("texture.png"), dir.join("out.png"));
    let run = arap(&["render", s(&mesh), "--texture", s(&picture), "-o", s(&out), "--handles", s(&handles)]);
    assert_eq!(run.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("bad.json") && stderr.contains("overlap entry 0: vertex 8 does not exist"), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1);
}
