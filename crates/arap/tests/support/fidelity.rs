//! How faithfully a picture mesh follows a silhouette, measured
//! independently of the library's own geometry code.
//!
//! - The silhouette's outline is the boundary of the union of its pixel
//!   squares (unit edges between a pixel inside and one outside or off the
//!   picture), sampled at the midpoints of those edges (its corners are
//!   pixelation, not shape).
//! - The mesh's boundary is every edge used by one triangle, sampled every
//!   quarter pixel.
//! - The symmetric Hausdorff distance is the larger of the two one-sided
//!   maxima: the farthest outline sample from the mesh boundary, and the
//!   farthest boundary sample from the outline (pixels).
//! - The IoU compares the pixel centres the mesh covers (point in triangle)
//!   with the silhouette's pixels.

use std::collections::HashMap;

use arap::DVec2;
use arap::picture::PictureMesh;

#[derive(Clone, Copy, Debug)]
pub struct Fidelity {
    /// Symmetric Hausdorff distance between the mesh boundary and the outline (pixels).
    pub hausdorff: f64,
    /// The farthest point of the mesh boundary from the outline.
    pub mesh_to_outline: f64,
    /// The farthest point of the outline from the mesh boundary (a tip cut off shows here).
    pub outline_to_mesh: f64,
    /// Area intersection over union of the mesh and the silhouette (pixel centres).
    pub iou: f64,
    /// The silhouette's pixels the mesh misses: the largest distance of
    /// their centres from the mesh boundary (0: none missed; a tip cut off
    /// shows here).
    pub missed: f64,
    /// The IoU of a perfect outline with the mesher's half-pixel margin:
    /// the silhouette against itself plus half the pixels just outside it.
    pub ideal_iou: f64,
    pub vertices: usize,
    pub triangles: usize,
}

/// Segments bucketed on a square grid for nearest-distance queries.
struct SegmentIndex {
    cell: f64,
    columns: i64,
    rows: i64,
    buckets: Vec<Vec<u32>>,
    segments: Vec<[DVec2; 2]>,
}

fn distance_to_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 { ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0) } else { 0.0 };
    p.distance(a + t * ab)
}

impl SegmentIndex {
    fn new(segments: Vec<[DVec2; 2]>, width: f64, height: f64) -> Self {
        let cell = 4.0;
        let columns = (width / cell).ceil() as i64 + 2;
        let rows = (height / cell).ceil() as i64 + 2;
        let mut buckets = vec![Vec::new(); (columns * rows) as usize];
        for (i, [a, b]) in segments.iter().enumerate() {
            let lo = a.min(*b);
            let hi = a.max(*b);
            let (c0, c1) =
                (((lo.x / cell).floor() as i64 + 1).max(0), ((hi.x / cell).floor() as i64 + 1).min(columns - 1));
            let (r0, r1) =
                (((lo.y / cell).floor() as i64 + 1).max(0), ((hi.y / cell).floor() as i64 + 1).min(rows - 1));
            for r in r0..=r1 {
                for c in c0..=c1 {
                    buckets[(r * columns + c) as usize].push(i as u32);
                }
            }
        }
        Self { cell, columns, rows, buckets, segments }
    }

    /// Distance from `p` to the nearest segment.
    fn distance(&self, p: DVec2) -> f64 {
        let (pc, pr) = ((p.x / self.cell).floor() as i64 + 1, (p.y / self.cell).floor() as i64 + 1);
        let mut best = f64::INFINITY;
        let max_ring = self.columns.max(self.rows);
        for ring in 0..=max_ring {
            for r in pr - ring..=pr + ring {
                for c in pc - ring..=pc + ring {
                    if (r - pr).abs() != ring && (c - pc).abs() != ring {
                        continue;
                    }
                    if r < 0 || c < 0 || r >= self.rows || c >= self.columns {
                        continue;
                    }
                    for &s in &self.buckets[(r * self.columns + c) as usize] {
                        let [a, b] = self.segments[s as usize];
                        best = best.min(distance_to_segment(p, a, b));
                    }
                }
            }
            // Anything unvisited is at least `ring` cells away.
            if best <= ring as f64 * self.cell {
                break;
            }
        }
        best
    }
}

/// The mesh's boundary edges in pixels, y down.
pub fn boundary_segments(mesh: &PictureMesh) -> Vec<[DVec2; 2]> {
    let h = f64::from(mesh.height);
    let mut count: HashMap<(u32, u32), (u32, u32, usize)> = HashMap::new();
    for t in mesh.mesh.triangles() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            count.entry((a.min(b), a.max(b))).or_insert((a, b, 0)).2 += 1;
        }
    }
    let p = mesh.mesh.positions();
    let pixel = |v: u32| DVec2::new(p[v as usize].x, h - p[v as usize].y);
    count.values().filter(|e| e.2 == 1).map(|&(a, b, _)| [pixel(a), pixel(b)]).collect()
}

/// The unit edges of the silhouette's staircase outline, y down.
pub fn outline_segments(mask: &[bool], width: u32, height: u32) -> Vec<[DVec2; 2]> {
    let (w, h) = (width as i64, height as i64);
    let inside = |x: i64, y: i64| x >= 0 && y >= 0 && x < w && y < h && mask[(y * w + x) as usize];
    let mut out = Vec::new();
    for y in 0..h {
        for x in 0..w {
            if !inside(x, y) {
                continue;
            }
            let (fx, fy) = (x as f64, y as f64);
            if !inside(x - 1, y) {
                out.push([DVec2::new(fx, fy), DVec2::new(fx, fy + 1.0)]);
            }
            if !inside(x + 1, y) {
                out.push([DVec2::new(fx + 1.0, fy), DVec2::new(fx + 1.0, fy + 1.0)]);
            }
            if !inside(x, y - 1) {
                out.push([DVec2::new(fx, fy), DVec2::new(fx + 1.0, fy)]);
            }
            if !inside(x, y + 1) {
                out.push([DVec2::new(fx, fy + 1.0), DVec2::new(fx + 1.0, fy + 1.0)]);
            }
        }
    }
    out
}

/// Which pixel centres the mesh covers (row-major, top row first).
pub fn mesh_coverage(mesh: &PictureMesh) -> Vec<bool> {
    let (w, h) = (mesh.width as usize, mesh.height as usize);
    let mut covered = vec![false; w * h];
    let p = mesh.mesh.positions();
    for t in mesh.mesh.triangles() {
        let [a, b, c] = t.map(|v| p[v as usize]);
        let lo = a.min(b).min(c);
        let hi = a.max(b).max(c);
        // Mesh y up: pixel row r has its centre at y = h - r - 0.5.
        let (c0, c1) = ((lo.x - 0.5).ceil().max(0.0) as usize, ((hi.x - 0.5).floor().max(0.0) as usize).min(w - 1));
        let (r0, r1) = (
            ((h as f64 - hi.y - 0.5).ceil().max(0.0)) as usize,
            ((h as f64 - lo.y - 0.5).floor().max(0.0) as usize).min(h - 1),
        );
        for r in r0..=r1 {
            for col in c0..=c1 {
                let q = DVec2::new(col as f64 + 0.5, h as f64 - r as f64 - 0.5);
                let inside =
                    (b - a).perp_dot(q - a) >= 0.0 && (c - b).perp_dot(q - b) >= 0.0 && (a - c).perp_dot(q - c) >= 0.0;
                if inside {
                    covered[r * w + col] = true;
                }
            }
        }
    }
    covered
}

pub fn iou(a: &[bool], b: &[bool]) -> f64 {
    let both = a.iter().zip(b).filter(|(x, y)| **x && **y).count();
    let either = a.iter().zip(b).filter(|(x, y)| **x || **y).count();
    if either == 0 { 1.0 } else { both as f64 / either as f64 }
}

/// Measures `mesh` against the silhouette `mask` (`width × height`, row-major, top row first).
pub fn measure(mask: &[bool], width: u32, height: u32, mesh: &PictureMesh) -> Fidelity {
    let (w, h) = (f64::from(width), f64::from(height));
    let boundary = boundary_segments(mesh);
    let outline = outline_segments(mask, width, height);
    let outline_samples: Vec<DVec2> = outline.iter().map(|[a, b]| 0.5 * (*a + *b)).collect();
    let mut boundary_samples = Vec::new();
    for [a, b] in &boundary {
        let steps = (a.distance(*b) / 0.25).ceil().max(1.0) as usize;
        boundary_samples.extend((0..=steps).map(|k| a.lerp(*b, k as f64 / steps as f64)));
    }
    let boundary_index = SegmentIndex::new(boundary, w, h);
    let outline_index = SegmentIndex::new(outline, w, h);
    let outline_to_mesh = outline_samples.iter().map(|&p| boundary_index.distance(p)).fold(0.0, f64::max);
    let mesh_to_outline = boundary_samples.iter().map(|&p| outline_index.distance(p)).fold(0.0, f64::max);
    let covered = mesh_coverage(mesh);
    let missed = (0..mask.len())
        .filter(|&i| mask[i] && !covered[i])
        .map(|i| {
            let centre = DVec2::new((i % width as usize) as f64 + 0.5, (i / width as usize) as f64 + 0.5);
            boundary_index.distance(centre)
        })
        .fold(0.0, f64::max);
    let area = mask.iter().filter(|&&m| m).count() as f64;
    let (w_, h_) = (width as i64, height as i64);
    let ring = (0..mask.len())
        .filter(|&i| {
            let (x, y) = ((i as i64) % w_, (i as i64) / w_);
            !mask[i]
                && [(x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)]
                    .iter()
                    .any(|&(a, b)| a >= 0 && b >= 0 && a < w_ && b < h_ && mask[(b * w_ + a) as usize])
        })
        .count() as f64;
    Fidelity {
        hausdorff: outline_to_mesh.max(mesh_to_outline),
        mesh_to_outline,
        outline_to_mesh,
        iou: iou(&covered, mask),
        missed,
        ideal_iou: area / (area + 0.5 * ring),
        vertices: mesh.mesh.vertex_count(),
        triangles: mesh.mesh.triangle_count(),
    }
}
