//! Pictures to meshes and back: coverage of the opaque region, triangle
//! quality, faithful rendering, big and bad input.
#![cfg(feature = "image")]
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod support;

use std::path::Path;

use arap::picture::{
    self, MAX_PICTURE_PIXELS, PictureMesh, PictureMeshOptions, TexturedMesh, View, mesh_from_png_bytes, mesh_from_rgba,
    render_textured,
};
use arap::{DVec2, Error};
use image::{Rgba, RgbaImage};
use support::fidelity::{iou, mesh_coverage};

fn asset(name: &str) -> Vec<u8> {
    std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets").join(name)).unwrap()
}

fn mesh_of(picture: &RgbaImage) -> PictureMesh {
    mesh_from_rgba(picture.width(), picture.height(), picture.as_raw(), &PictureMeshOptions::default(), &mut |_| true)
        .unwrap()
}

fn opaque(picture: &RgbaImage) -> Vec<bool> {
    picture.pixels().map(|p| p[3] >= 128).collect()
}

fn min_angles_deg(mesh: &PictureMesh) -> Vec<f64> {
    let p = mesh.mesh.positions();
    mesh.mesh
        .triangles()
        .iter()
        .map(|t| {
            let q = t.map(|v| p[v as usize]);
            (0..3)
                .map(|k| {
                    let (u, v) = (q[(k + 1) % 3] - q[k], q[(k + 2) % 3] - q[k]);
                    u.angle_to(v).abs().to_degrees()
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

/// PSNR (dB) of `rendered` against `source` over the source's opaque pixels, all four channels.
fn psnr_over_opaque(source: &RgbaImage, rendered: &RgbaImage) -> f64 {
    let (mut sum, mut count) = (0.0, 0usize);
    for (s, r) in source.pixels().zip(rendered.pixels()) {
        if s[3] >= 128 {
            for k in 0..4 {
                sum += (f64::from(s[k]) - f64::from(r[k])).powi(2);
            }
            count += 4;
        }
    }
    let mse = sum / count as f64;
    if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0f64 * 255.0 / mse).log10() }
}

#[test]
fn bundled_pictures_are_covered_well_shaped_and_reproduced() {
    for (name, components) in [("character.png", 1), ("ring.png", 1), ("two_parts.png", 2)] {
        let source = picture::decode_image(&asset(name)).unwrap();
        let mesh = mesh_of(&source);
        assert_eq!((mesh.width, mesh.height), (source.width(), source.height()));

        let overlap = iou(&mesh_coverage(&mesh), &opaque(&source));
        let angles = min_angles_deg(&mesh);
        let good = angles.iter().filter(|&&a| a >= 20.0).count() as f64 / angles.len() as f64;
        let textured = TexturedMesh::from_picture(&mesh);
        let rendered = render_textured(
            &textured,
            mesh.mesh.positions(),
            &source,
            source.width(),
            source.height(),
            &View::picture(source.width(), source.height()),
        )
        .unwrap();
        let psnr = psnr_over_opaque(&source, &rendered);
        eprintln!(
            "{name}: {} vertices, {} triangles, IoU {overlap:.4}, min angle {:.1} deg, {:.2}% >= 20 deg, PSNR {psnr:.1} dB",
            mesh.mesh.vertex_count(),
            mesh.mesh.triangle_count(),
            angles.iter().copied().fold(f64::INFINITY, f64::min),
            100.0 * good
        );
        assert!(overlap >= 0.97, "{name}: IoU {overlap}");
        assert!(good >= 0.99, "{name}: only {:.2}% of triangles have all angles >= 20 degrees", 100.0 * good);
        assert!(psnr >= 30.0, "{name}: PSNR {psnr} dB");
        assert_eq!(mesh.mesh.topology().component_count(), components, "{name}");
        for (uv, p) in mesh.texcoords.iter().zip(mesh.mesh.positions()) {
            assert!((0.0..=1.0).contains(&uv.x) && (0.0..=1.0).contains(&uv.y), "{name}: {uv}");
            assert!(
                (uv.x * f64::from(mesh.width) - p.x).abs() < 1e-9 && (uv.y * f64::from(mesh.height) - p.y).abs() < 1e-9
            );
        }
    }
}

#[test]
fn the_hole_of_the_ring_stays_empty() {
    let source = picture::decode_image(&asset("ring.png")).unwrap();
    let mesh = mesh_of(&source);
    let covered = mesh_coverage(&mesh);
    // The hole has radius 96 around the centre; the mesh reaches in by about the margin.
    for (i, &c) in covered.iter().enumerate() {
        let (x, y) = ((i % 512) as f64 + 0.5 - 256.0, (i / 512) as f64 + 0.5 - 256.0);
        if x.hypot(y) < 92.0 {
            assert!(!c, "pixel ({x}, {y}) from the centre is covered");
        }
    }
    // And the boundary has two loops: the outer edge and the hole's.
    let boundary_edges = mesh.mesh.topology().edges().iter().filter(|e| e.is_boundary()).count();
    assert!(boundary_edges > 20);
}

#[test]
fn density_sets_the_triangle_size() {
    let source = picture::decode_image(&asset("two_parts.png")).unwrap();
    let coarse =
        mesh_from_rgba(512, 512, source.as_raw(), &PictureMeshOptions::default().with_density(20), &mut |_| true)
            .unwrap();
    let fine =
        mesh_from_rgba(512, 512, source.as_raw(), &PictureMeshOptions::default().with_density(80), &mut |_| true)
            .unwrap();
    assert!(
        fine.mesh.vertex_count() > 4 * coarse.mesh.vertex_count() / 2,
        "{} vs {}",
        fine.mesh.vertex_count(),
        coarse.mesh.vertex_count()
    );
    // The larger edges (the 90th percentile) within a factor 2 of longer
    // side / density: the outline keeps its own, finer, vertices whatever
    // the density, and refinement grades from them.
    for (mesh, density) in [(&coarse, 20.0), (&fine, 80.0)] {
        let p = mesh.mesh.positions();
        let mut lengths: Vec<f64> = mesh
            .mesh
            .topology()
            .edges()
            .iter()
            .map(|e| {
                let [a, b] = e.ends();
                p[a as usize].distance(p[b as usize])
            })
            .collect();
        lengths.sort_by(f64::total_cmp);
        let large = lengths[lengths.len() * 9 / 10];
        let target = 512.0 / density;
        assert!(large > 0.5 * target && large < 2.0 * target, "density {density}: p90 edge {large}, target {target}");
    }
}

#[test]
fn progress_is_reported_and_cancelling_stops() {
    let source = picture::decode_image(&asset("character.png")).unwrap();
    let mut seen = Vec::new();
    mesh_from_rgba(512, 512, source.as_raw(), &PictureMeshOptions::default(), &mut |f| {
        seen.push(f);
        true
    })
    .unwrap();
    assert!(seen.len() > 5);
    assert!(seen.windows(2).all(|w| w[0] <= w[1]), "progress goes backwards: {seen:?}");
    assert_eq!(seen.last(), Some(&1.0));
    let mut calls = 0;
    let cancelled = mesh_from_rgba(512, 512, source.as_raw(), &PictureMeshOptions::default(), &mut |_| {
        calls += 1;
        calls < 3
    });
    assert_eq!(cancelled.unwrap_err(), Error::Cancelled);
}

/// A `size × size` picture of a disc, opaque in the middle, with an
/// anti-aliased edge.
fn disc(size: u32) -> Vec<u8> {
    let mut rgba = vec![0u8; 4 * size as usize * size as usize];
    let (c, r) = (f64::from(size) / 2.0, f64::from(size) * 0.45);
    for y in 0..size {
        let dy = f64::from(y) + 0.5 - c;
        if dy.abs() > r + 1.0 {
            continue;
        }
        let row = &mut rgba[4 * (y * size) as usize..4 * ((y + 1) * size) as usize];
        for (x, px) in row.chunks_exact_mut(4).enumerate() {
            let d = (x as f64 + 0.5 - c).hypot(dy) - r;
            let a = (0.5 - d).clamp(0.0, 1.0);
            px.copy_from_slice(&[200, 100, 50, (a * 255.0).round() as u8]);
        }
    }
    rgba
}

#[test]
fn a_huge_picture_is_meshed_from_a_reduced_mask() {
    let size = 8000;
    let rgba = disc(size);
    let mesh = mesh_from_rgba(size, size, &rgba, &PictureMeshOptions::default(), &mut |_| true).unwrap();
    drop(rgba);
    let area: f64 = mesh
        .mesh
        .triangles()
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| mesh.mesh.positions()[v as usize]);
            0.5 * (b - a).perp_dot(c - a)
        })
        .sum();
    let disc_area = std::f64::consts::PI * (0.45 * 8000.0f64).powi(2);
    // Reduced 4 times, the margin grows to 3 px: the mesh is a little larger than the disc.
    assert!(area > disc_area && area < disc_area * 1.01, "area {area} vs {disc_area}");
    assert!(mesh.mesh.vertex_count() < 5000, "{}", mesh.mesh.vertex_count());
}

/// A PNG with a header (IHDR) for `width × height` RGBA but pixel data
/// (IDAT) for almost nothing: what a decoder sees of a huge file before it
/// allocates.
fn png_header(width: u32, height: u32) -> Vec<u8> {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = 0xffff_ffffu32;
        for &b in bytes {
            crc ^= u32::from(b);
            for _ in 0..8 {
                crc = if crc & 1 != 0 { (crc >> 1) ^ 0xedb8_8320 } else { crc >> 1 };
            }
        }
        !crc
    }
    let mut header = width.to_be_bytes().to_vec();
    header.extend(height.to_be_bytes());
    header.extend([8, 6, 0, 0, 0]); // 8 bits, RGBA, deflate, no filter, no interlace
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    // A zlib stream header and one empty stored block: far too little data.
    for (kind, data) in
        [(&b"IHDR"[..], &header[..]), (b"IDAT", &[0x78, 0x01, 0x01, 0x00, 0x00, 0xff, 0xff]), (b"IEND", &[])]
    {
        let mut chunk = kind.to_vec();
        chunk.extend(data);
        png.extend((data.len() as u32).to_be_bytes());
        png.extend(&chunk);
        png.extend(crc32(&chunk).to_be_bytes());
    }
    png
}

#[test]
fn an_oversized_header_is_refused_before_decoding() {
    let err = mesh_from_png_bytes(&png_header(16385, 16384), &PictureMeshOptions::default()).unwrap_err();
    assert_eq!(err, Error::PictureTooLarge { width: 16385, height: 16384, limit: MAX_PICTURE_PIXELS });
    assert_eq!(err.to_string(), "the picture has 16385 x 16384 pixels, more than the limit of 100000000 pixels");
    assert!(matches!(picture::decode_image(&png_header(16384, 16384)), Err(Error::PictureTooLarge { .. })));
    // The same header at an accepted size fails on the missing pixels instead.
    let err = picture::decode_image(&png_header(8000, 8000)).unwrap_err().to_string();
    assert!(err.contains("truncated") || err.contains("corrupt"), "{err}");
}

fn png_of(picture: &RgbaImage) -> Vec<u8> {
    let mut bytes = Vec::new();
    picture.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png).unwrap();
    bytes
}

#[test]
fn bad_pictures_give_clear_errors() {
    let options = PictureMeshOptions::default();
    let message = |bytes: &[u8]| mesh_from_png_bytes(bytes, &options).unwrap_err().to_string();

    let good = asset("character.png");
    let truncated = message(&good[..good.len() / 2]);
    assert!(truncated.contains("truncated") || truncated.contains("corrupt"), "{truncated}");
    let mut corrupt = good.clone();
    for b in &mut corrupt[100..400] {
        *b ^= 0x5a;
    }
    let corrupt = message(&corrupt);
    assert!(corrupt.contains("corrupt") || corrupt.contains("truncated"), "{corrupt}");
    assert!(message(b"not a picture at all").contains("not a PNG"));
    assert!(message(b"").contains("not a PNG"));

    let transparent = RgbaImage::from_pixel(64, 48, Rgba([255, 0, 0, 100]));
    assert_eq!(mesh_from_png_bytes(&png_of(&transparent), &options).unwrap_err(), Error::EmptyPicture);
    assert!(Error::EmptyPicture.to_string().contains("no opaque pixels"));

    let wrong_size = mesh_from_rgba(10, 10, &[0; 12], &options, &mut |_| true).unwrap_err().to_string();
    assert!(wrong_size.contains("400 expected"), "{wrong_size}");
    let empty = mesh_from_rgba(0, 10, &[], &options, &mut |_| true).unwrap_err().to_string();
    assert!(empty.contains("empty"), "{empty}");
    let bad_density = PictureMeshOptions::default().with_density(0);
    assert!(matches!(mesh_from_png_bytes(&good, &bad_density), Err(Error::BadOption { option: "density", .. })));
    let nan_margin = PictureMeshOptions::default().with_margin_px(f64::NAN);
    assert!(matches!(mesh_from_png_bytes(&good, &nan_margin), Err(Error::BadOption { option: "margin_px", .. })));
}

#[test]
fn damaged_pictures_never_panic() {
    let good = asset("two_parts.png");
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let options = PictureMeshOptions::default().with_density(10);
    for _ in 0..40 {
        let mut bytes = good.clone();
        for _ in 0..1 + next() % 8 {
            let at = (next() % bytes.len() as u64) as usize;
            bytes[at] = next() as u8;
        }
        let cut = bytes.len() - (next() % 64) as usize;
        // An error or a mesh, never a panic.
        let _ = mesh_from_png_bytes(&bytes[..cut], &options);
    }
}

#[test]
fn tiny_and_thin_pictures_give_sensible_meshes() {
    let options = PictureMeshOptions::default();
    // 1 x 1, opaque: a small mesh inside the pixel.
    let one = mesh_from_png_bytes(&png_of(&RgbaImage::from_pixel(1, 1, Rgba([9, 9, 9, 255]))), &options).unwrap();
    assert!(one.mesh.triangle_count() >= 1);
    assert!(one.mesh.positions().iter().all(|p| (0.0..=1.0).contains(&p.x) && (0.0..=1.0).contains(&p.y)));
    // A strip one pixel high, longer than the traced mask (so reduced): the whole strip.
    let strip = mesh_from_png_bytes(&png_of(&RgbaImage::from_pixel(5000, 1, Rgba([9, 9, 9, 255]))), &options).unwrap();
    assert_eq!(strip.mesh.bounds(), (DVec2::ZERO, DVec2::new(5000.0, 1.0)));
    // 1 x 1, transparent.
    let none = mesh_from_png_bytes(&png_of(&RgbaImage::new(1, 1)), &options).unwrap_err();
    assert_eq!(none, Error::EmptyPicture);

    // Only 1-px lines: a grid and a diagonal. The mesh is a band around them.
    let mut lines = RgbaImage::new(200, 120);
    for (x, y, p) in lines.enumerate_pixels_mut() {
        if x % 40 == 5 || y % 40 == 5 || x == y {
            *p = Rgba([0, 0, 0, 255]);
        }
    }
    let mesh = mesh_from_png_bytes(&png_of(&lines), &options).unwrap();
    let covered = mesh_coverage(&mesh);
    let line_pixels = opaque(&lines);
    let missed = line_pixels.iter().zip(&covered).filter(|(l, c)| **l && !**c).count();
    assert_eq!(missed, 0, "line pixels not covered");
    let extra = covered.iter().zip(&line_pixels).filter(|(c, l)| **c && !**l).count();
    assert!(extra < 3 * line_pixels.iter().filter(|l| **l).count(), "the band is too wide: {extra}");

    // No alpha channel at all: the whole picture.
    let rgb = image::RgbImage::from_pixel(30, 20, image::Rgb([1, 2, 3]));
    let mut bytes = Vec::new();
    rgb.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png).unwrap();
    let whole = mesh_from_png_bytes(&bytes, &options).unwrap();
    let (lo, hi) = whole.mesh.bounds();
    assert_eq!((lo, hi), (DVec2::ZERO, DVec2::new(30.0, 20.0)));
}

/// Prints meshing and rendering times. Run with
/// `cargo test --release -p arap --features image --test picture -- --ignored --nocapture`.
#[test]
#[ignore = "a timing report, not a check"]
fn timing_report() {
    use std::time::Instant;
    for size in [1000, 8000] {
        let rgba = disc(size);
        let start = Instant::now();
        let mesh = mesh_from_rgba(size, size, &rgba, &PictureMeshOptions::default(), &mut |_| true).unwrap();
        eprintln!(
            "mesh {size} x {size} disc: {:.1} ms, {} vertices",
            start.elapsed().as_secs_f64() * 1e3,
            mesh.mesh.vertex_count()
        );
    }
    let source = picture::decode_image(&asset("character.png")).unwrap();
    for density in [40, 160] {
        let options = PictureMeshOptions::default().with_density(density);
        let start = Instant::now();
        let mesh = mesh_from_rgba(512, 512, source.as_raw(), &options, &mut |_| true).unwrap();
        let meshed = start.elapsed();
        let textured = TexturedMesh::from_picture(&mesh);
        let view = View::picture(512, 512);
        // A deformed pose: a shear and a wave, so triangles are not where the texture is.
        let positions: Vec<DVec2> = mesh
            .mesh
            .positions()
            .iter()
            .map(|p| DVec2::new(p.x + 0.2 * (p.y - 256.0) + 20.0 * (p.y / 40.0).sin(), p.y))
            .collect();
        let mut frame = RgbaImage::new(512, 512);
        let runs = 20;
        let start = Instant::now();
        for _ in 0..runs {
            frame.fill(0);
            textured.draw(&positions, &source, &view, &mut frame).unwrap();
        }
        let per_frame = start.elapsed().as_secs_f64() * 1e3 / f64::from(runs);
        let mut big = RgbaImage::new(4096, 4096);
        let start = Instant::now();
        textured.draw(&positions, &source, &view, &mut big).unwrap();
        eprintln!(
            "character density {density}: {} vertices, {} triangles, meshed in {:.1} ms; 512 x 512 frame {per_frame:.2} ms; 4096 x 4096 frame {:.1} ms",
            mesh.mesh.vertex_count(),
            mesh.mesh.triangle_count(),
            meshed.as_secs_f64() * 1e3,
            start.elapsed().as_secs_f64() * 1e3
        );
    }
}
