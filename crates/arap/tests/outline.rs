//! Outlines true to the pixel: at every density, the mesh boundary stays
//! within about a pixel of the silhouette (fine tips included) while the
//! inside stays as coarse as the density asks. The table behind these
//! bounds: `cargo run --release -p arap --features image --example picture_report -- outline`.
#![cfg(feature = "image")]
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod support;

use std::path::Path;

use arap::picture::{self, PictureMeshOptions};
use support::{drawings, fidelity};

/// The largest accepted Hausdorff distance in pixels: the half-pixel
/// margin that covers the anti-aliased fringe, the simplification's
/// outward half pixel, and the half pixel between a pixel edge's midpoint
/// and a smooth outline.
const MAX_HAUSDORFF: f64 = 1.5;
/// The same for the generated spiky shapes, whose rasterised acute concave
/// corners leave single outside pixels joined to the outside only by a
/// corner: too thin for any mesh with a margin to enter (the table shows
/// about 1.8 px there, and 1.2 px elsewhere).
const MAX_HAUSDORFF_SPIKY: f64 = 2.0;
/// The IoU is bounded by the margin: a perfect outline half a pixel beyond
/// the silhouette covers half of the pixels just outside it (`ideal_iou`),
/// which costs thin shapes (long outline, small area) several percent.
const MIN_IOU: f64 = 0.97;
const IOU_BELOW_IDEAL: f64 = 0.015;

fn pictures() -> Vec<(String, image::RgbaImage, f64)> {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let mut out = Vec::new();
    for name in ["character.png", "ring.png", "two_parts.png"] {
        let image = picture::decode_image(&std::fs::read(assets.join(name)).unwrap()).unwrap();
        out.push((name.to_string(), image, MAX_HAUSDORFF));
    }
    for shape in [drawings::star(), drawings::hand(), drawings::hair()] {
        out.push((shape.name.to_string(), shape.image, MAX_HAUSDORFF_SPIKY));
    }
    out
}

#[test]
fn mesh_boundaries_follow_the_silhouette_at_every_density() {
    for (name, image, max_hausdorff) in pictures() {
        let mask: Vec<bool> = image.pixels().map(|p| p[3] >= 128).collect();
        let area = mask.iter().filter(|&&m| m).count() as f64;
        let mut triangles = Vec::new();
        for density in [10, 20, 40, 80] {
            let options = PictureMeshOptions::default().with_density(density);
            let mesh = picture::mesh_from_rgba(image.width(), image.height(), image.as_raw(), &options, &mut |_| true)
                .unwrap();
            let f = fidelity::measure(&mask, image.width(), image.height(), &mesh);
            eprintln!("{name} density {density}: {f:?}");
            assert!(f.hausdorff <= max_hausdorff, "{name} at density {density}: Hausdorff {}", f.hausdorff);
            // Nothing of the silhouette is cut off: no tip, no finger.
            assert_eq!(f.missed, 0.0, "{name} at density {density}: pixels missed");
            let min_iou = MIN_IOU.min(f.ideal_iou - IOU_BELOW_IDEAL);
            assert!(f.iou >= min_iou, "{name} at density {density}: IoU {} (ideal {})", f.iou, f.ideal_iou);
            // Sane sizes: the boundary needs its vertices (and refinement grades
            // from them), the inside no more than the density asks.
            let edge = f64::from(image.width().max(image.height())) / f64::from(density);
            let target = 3f64.sqrt() / 4.0 * edge * edge;
            let boundary = fidelity::boundary_segments(&mesh).len() as f64;
            let budget = 6.0 * boundary + 4.0 * area / target + 50.0;
            assert!((f.triangles as f64) < budget, "{name} at density {density}: {} triangles", f.triangles);
            eprintln!("  {boundary} boundary edges, {} triangles, budget {budget:.0}", f.triangles);
            triangles.push(f.triangles);
        }
        assert!(triangles[0] < triangles[3], "{name}: density 10 is not coarser than 80: {triangles:?}");
    }
}
