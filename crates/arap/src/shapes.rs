//! Procedural test and sample meshes: a bar, an annulus, a disk, and a
//! figure. The bundled `assets/*.obj` files are made from these (see
//! `examples/make_assets.rs`), and the tests and benchmarks use them.

use std::f64::consts::TAU;

use glam::DVec2;

use crate::{Error, Mesh};

/// A `width` x `height` rectangle with its lower-left corner at the origin,
/// split into `columns` x `rows` squares of two triangles each.
/// Vertex `r * (columns + 1) + c` is at column `c`, row `r`.
///
/// # Errors
/// [`Error::NoTriangles`] when `columns` or `rows` is 0; as [`Mesh::new`] otherwise.
pub fn bar(width: f64, height: f64, columns: u32, rows: u32) -> Result<Mesh, Error> {
    let stride = columns + 1;
    let positions = (0..=rows)
        .flat_map(|r| {
            (0..=columns).map(move |c| {
                DVec2::new(width * f64::from(c) / f64::from(columns), height * f64::from(r) / f64::from(rows))
            })
        })
        .collect();
    let mut triangles = Vec::with_capacity(2 * (columns * rows) as usize);
    for r in 0..rows {
        for c in 0..columns {
            let v = r * stride + c;
            // Alternate the diagonal so that the mesh has no preferred direction.
            if (r + c) % 2 == 0 {
                triangles.push([v, v + 1, v + stride + 1]);
                triangles.push([v, v + stride + 1, v + stride]);
            } else {
                triangles.push([v, v + 1, v + stride]);
                triangles.push([v + 1, v + stride + 1, v + stride]);
            }
        }
    }
    Mesh::new(positions, triangles)
}

/// A ring centred at the origin between radii `inner` and `outer`, with
/// `rings` rings of `segments` quads each (a mesh with a hole).
/// Vertex `r * segments + s` is on ring `r` (0 = inner) at angle `s / segments · 2π`.
///
/// # Errors
/// As [`Mesh::new`], e.g. for `segments < 3` or `rings == 0`.
pub fn annulus(inner: f64, outer: f64, rings: u32, segments: u32) -> Result<Mesh, Error> {
    let mut positions = Vec::new();
    for r in 0..=rings {
        let radius = inner + (outer - inner) * f64::from(r) / f64::from(rings.max(1));
        for s in 0..segments {
            // Offset every other ring by half a segment for better triangles.
            let angle = TAU * (f64::from(s) + 0.5 * f64::from(r % 2)) / f64::from(segments);
            positions.push(DVec2::from_angle(angle) * radius);
        }
    }
    let mut triangles = Vec::new();
    for r in 0..rings {
        for s in 0..segments {
            let a = r * segments + s;
            let b = r * segments + (s + 1) % segments;
            let c = (r + 1) * segments + s;
            let d = (r + 1) * segments + (s + 1) % segments;
            if r % 2 == 0 {
                triangles.push([a, b, c]);
                triangles.push([b, d, c]);
            } else {
                triangles.push([a, d, c]);
                triangles.push([a, b, d]);
            }
        }
    }
    Mesh::new(positions, triangles)
}

/// A disk of radius `radius` at the origin, roughly `rings` rings deep:
/// ring `r` has `6 r` vertices, so triangles are close to equilateral and the
/// vertex count is `1 + 3 rings (rings + 1)`.
///
/// # Errors
/// [`Error::NoTriangles`] when `rings` is 0.
pub fn disk(radius: f64, rings: u32) -> Result<Mesh, Error> {
    let mut positions = vec![DVec2::ZERO];
    let ring_start = |r: u32| if r == 0 { 0 } else { 1 + 3 * r * (r - 1) };
    for r in 1..=rings {
        for s in 0..6 * r {
            let angle = TAU * f64::from(s) / f64::from(6 * r);
            positions.push(DVec2::from_angle(angle) * radius * f64::from(r) / f64::from(rings));
        }
    }
    let mut triangles = Vec::new();
    for r in 1..=rings {
        let (inner, outer) = (ring_start(r - 1), ring_start(r));
        let (n_inner, n_outer) = (if r == 1 { 1 } else { 6 * (r - 1) }, 6 * r);
        // Walk both rings together, always advancing the one that lags in angle.
        let (mut i, mut o) = (0u32, 0u32);
        while i < n_inner.max(1) * u32::from(r > 1) || o < n_outer {
            let angle_i = f64::from(i + 1) / f64::from(n_inner);
            let angle_o = f64::from(o + 1) / f64::from(n_outer);
            let vi = inner + i % n_inner;
            let vo = outer + o % n_outer;
            if r == 1 || (o < n_outer && angle_o <= angle_i) || i >= n_inner {
                triangles.push([vi, vo, outer + (o + 1) % n_outer]);
                o += 1;
            } else {
                triangles.push([vi, vo, inner + (i + 1) % n_inner]);
                i += 1;
            }
        }
    }
    Mesh::new(positions, triangles)
}

/// A gingerbread-like figure (head, body, arms, legs) about 2 units tall,
/// meshed as the squares of a grid whose centres are inside the figure:
/// `cells` squares across its height.
///
/// # Errors
/// As [`Mesh::new`] (only for absurd `cells`).
pub fn figure(cells: u32) -> Result<Mesh, Error> {
    let capsule = |p: DVec2, a: DVec2, b: DVec2, r: f64| {
        let ab = b - a;
        let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
        p.distance(a + ab * t) <= r
    };
    let inside = |p: DVec2| {
        p.distance(DVec2::new(0.0, 1.55)) <= 0.32 // head
            || capsule(p, DVec2::new(0.0, 0.25), DVec2::new(0.0, 1.05), 0.3) // body
            || capsule(p, DVec2::new(-0.15, 0.95), DVec2::new(-0.85, 0.85), 0.13) // arms
            || capsule(p, DVec2::new(0.15, 0.95), DVec2::new(0.85, 0.85), 0.13)
            || capsule(p, DVec2::new(-0.12, 0.2), DVec2::new(-0.35, -0.35), 0.14) // legs
            || capsule(p, DVec2::new(0.12, 0.2), DVec2::new(0.35, -0.35), 0.14)
    };
    let (min, max) = (DVec2::new(-1.0, -0.5), DVec2::new(1.0, 1.9));
    let cell = (max.y - min.y) / f64::from(cells.max(1));
    from_mask(min, cell, ((max.x - min.x) / cell).ceil() as u32, cells, inside)
}

/// Meshes the grid squares (of size `cell`, from `origin`, `columns` x `rows`)
/// whose centre satisfies `inside`, keeping only the vertices they use.
fn from_mask(origin: DVec2, cell: f64, columns: u32, rows: u32, inside: impl Fn(DVec2) -> bool) -> Result<Mesh, Error> {
    let stride = columns + 1;
    let mut index = vec![u32::MAX; (stride * (rows + 1)) as usize];
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    let mut vertex = |c: u32, r: u32, positions: &mut Vec<DVec2>| {
        let slot = &mut index[(r * stride + c) as usize];
        if *slot == u32::MAX {
            *slot = positions.len() as u32;
            positions.push(origin + DVec2::new(f64::from(c), f64::from(r)) * cell);
        }
        *slot
    };
    for r in 0..rows {
        for c in 0..columns {
            let centre = origin + (DVec2::new(f64::from(c), f64::from(r)) + 0.5) * cell;
            if inside(centre) {
                let a = vertex(c, r, &mut positions);
                let b = vertex(c + 1, r, &mut positions);
                let d = vertex(c, r + 1, &mut positions);
                let e = vertex(c + 1, r + 1, &mut positions);
                triangles.push([a, b, e]);
                triangles.push([a, e, d]);
            }
        }
    }
    Mesh::new(positions, triangles)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_have_the_expected_sizes() {
        let b = bar(4.0, 1.0, 8, 2).unwrap();
        assert_eq!((b.vertex_count(), b.triangle_count()), (27, 32));
        let a = annulus(0.5, 1.0, 3, 24).unwrap();
        assert_eq!((a.vertex_count(), a.triangle_count()), (96, 144));
        assert_eq!(a.topology().component_count(), 1);
        let d = disk(1.0, 5).unwrap();
        assert_eq!(d.vertex_count(), 1 + 3 * 5 * 6);
        // Euler: a disk has V - E + F = 1.
        let euler = d.vertex_count() as i64 - d.topology().edges().len() as i64 + d.triangle_count() as i64;
        assert_eq!(euler, 1);
        let f = figure(40).unwrap();
        assert_eq!(f.topology().component_count(), 1);
        assert!(f.vertex_count() > 500, "{}", f.vertex_count());
    }
}
