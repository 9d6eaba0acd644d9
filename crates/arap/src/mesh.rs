//! The validated 2D triangle mesh.

use glam::DVec2;

use crate::Error;
use crate::topology::Topology;

/// The most vertices a [`Mesh`] accepts (about 100 MB of solver data per
/// million vertices; beyond this a refusal is better than running out of memory).
pub const MAX_VERTICES: usize = 4_000_000;
/// The most triangles a [`Mesh`] accepts.
pub const MAX_TRIANGLES: usize = 8_000_000;
/// The largest accepted absolute coordinate. Larger values leave no room for
/// the squares and products the fits need.
pub const MAX_COORDINATE: f64 = 1e100;

/// A triangle is refused as degenerate when twice its area is at most this
/// fraction of the square of its longest edge (an angle of about 1e-12 rad).
const DEGENERATE_RATIO: f64 = 1e-12;

/// A validated 2D triangle mesh: the rest shape to deform.
///
/// Built by [`Mesh::new`], which checks everything the solver relies on, so
/// every `Mesh` value is usable:
/// - coordinates are finite and at most [`MAX_COORDINATE`] in magnitude;
/// - every triangle has three distinct, in-range vertices and non-zero area;
/// - no two triangles have the same three vertices;
/// - every edge is shared by at most two triangles;
/// - triangles are oriented counter-clockwise (y up): clockwise ones are
///   flipped on construction, which changes no geometry.
///
/// Vertices used by no triangle are allowed; they stay where they are unless a
/// handle sits on them (then they follow it, see [`crate::Deformer`]).
#[derive(Debug, Clone)]
pub struct Mesh {
    positions: Vec<DVec2>,
    triangles: Vec<[u32; 3]>,
    topology: Topology,
}

impl Mesh {
    /// Validates and builds a mesh from vertex positions and triangles
    /// (0-based vertex indices).
    ///
    /// # Errors
    /// [`Error::NoTriangles`], [`Error::TooLarge`], [`Error::NonFiniteVertex`],
    /// [`Error::IndexOutOfRange`], [`Error::RepeatedVertex`],
    /// [`Error::DegenerateTriangle`], [`Error::DuplicateTriangle`] or
    /// [`Error::NonManifoldEdge`], naming the first offending element.
    pub fn new(positions: Vec<DVec2>, mut triangles: Vec<[u32; 3]>) -> Result<Self, Error> {
        if positions.len() > MAX_VERTICES {
            return Err(Error::TooLarge { what: "vertices", count: positions.len(), limit: MAX_VERTICES });
        }
        if triangles.len() > MAX_TRIANGLES {
            return Err(Error::TooLarge { what: "triangles", count: triangles.len(), limit: MAX_TRIANGLES });
        }
        if triangles.is_empty() {
            return Err(Error::NoTriangles);
        }
        if let Some(vertex) = positions.iter().position(|p| !is_acceptable_point(*p)) {
            return Err(Error::NonFiniteVertex { vertex });
        }
        for (t, tri) in triangles.iter_mut().enumerate() {
            for &index in tri.iter() {
                if index as usize >= positions.len() {
                    return Err(Error::IndexOutOfRange {
                        triangle: t,
                        index: u64::from(index),
                        vertex_count: positions.len(),
                    });
                }
            }
            let [a, b, c] = *tri;
            if a == b || b == c || a == c {
                return Err(Error::RepeatedVertex { triangle: t });
            }
            let (pa, pb, pc) = (positions[a as usize], positions[b as usize], positions[c as usize]);
            let twice_area = (pb - pa).perp_dot(pc - pa);
            let longest = (pb - pa).length_squared().max((pc - pb).length_squared()).max((pa - pc).length_squared());
            if !(twice_area.abs() > DEGENERATE_RATIO * longest) {
                return Err(Error::DegenerateTriangle { triangle: t });
            }
            if twice_area < 0.0 {
                tri.swap(1, 2);
            }
        }
        check_duplicates(&triangles)?;
        let topology = Topology::new(positions.len(), &triangles)?;
        Ok(Self { positions, triangles, topology })
    }

    /// Rest positions of the vertices.
    pub fn positions(&self) -> &[DVec2] {
        &self.positions
    }

    /// Triangles as vertex indices, counter-clockwise.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Number of vertices used by no triangle. They are allowed: they keep
    /// their positions unless a handle is on them.
    pub fn unused_vertex_count(&self) -> usize {
        let mut used = vec![false; self.positions.len()];
        for &v in self.triangles.iter().flatten() {
            used[v as usize] = true;
        }
        used.iter().filter(|u| !**u).count()
    }

    /// Edges, their neighbourhoods, and the connected components.
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// The axis-aligned bounding box `(min, max)` of the vertices used by triangles.
    pub fn bounds(&self) -> (DVec2, DVec2) {
        bounds_of(self.triangles.iter().flatten().map(|&v| self.positions[v as usize]))
    }

    /// Length of the bounding box diagonal: the mesh's scale, used for tolerances.
    pub fn diagonal(&self) -> f64 {
        let (min, max) = self.bounds();
        (max - min).length()
    }

    /// The triangle containing `point` (in rest coordinates) and the point's
    /// barycentric weights in it, or `None` when the point is outside the mesh.
    ///
    /// Points on a shared edge report one of the triangles. This is a linear
    /// scan, meant for occasional queries such as a click.
    pub fn locate(&self, point: DVec2) -> Option<(u32, [f64; 3])> {
        let tolerance = 1e-9;
        let mut best: Option<(u32, [f64; 3], f64)> = None;
        for (t, tri) in self.triangles.iter().enumerate() {
            let bary = barycentric(self.triangle_corners(tri), point);
            let worst = bary[0].min(bary[1]).min(bary[2]);
            if worst >= -tolerance && best.is_none_or(|(_, _, w)| worst > w) {
                best = Some((t as u32, bary, worst));
                if worst >= 0.0 {
                    break;
                }
            }
        }
        best.map(|(t, bary, _)| {
            // Clamp the tolerance away so that the weights are a valid handle.
            let clamped = bary.map(|b| b.max(0.0));
            let sum: f64 = clamped.iter().sum();
            (t, clamped.map(|b| b / sum))
        })
    }

    /// The vertex (used by a triangle) nearest to `point`.
    pub fn nearest_vertex(&self, point: DVec2) -> u32 {
        let mut best = (self.triangles[0][0], f64::INFINITY);
        for &v in self.triangles.iter().flatten() {
            let d = self.positions[v as usize].distance_squared(point);
            if d < best.1 {
                best = (v, d);
            }
        }
        best.0
    }

    fn triangle_corners(&self, tri: &[u32; 3]) -> [DVec2; 3] {
        tri.map(|v| self.positions[v as usize])
    }
}

/// Barycentric weights of `p` in the triangle `[a, b, c]`.
pub(crate) fn barycentric([a, b, c]: [DVec2; 3], p: DVec2) -> [f64; 3] {
    let twice_area = (b - a).perp_dot(c - a);
    let wa = (b - p).perp_dot(c - p) / twice_area;
    let wb = (c - p).perp_dot(a - p) / twice_area;
    [wa, wb, 1.0 - wa - wb]
}

/// `(min, max)` of a set of points; `(0, 0)` for none.
pub(crate) fn bounds_of(points: impl Iterator<Item = DVec2>) -> (DVec2, DVec2) {
    let mut min = DVec2::splat(f64::INFINITY);
    let mut max = DVec2::splat(f64::NEG_INFINITY);
    for p in points {
        min = min.min(p);
        max = max.max(p);
    }
    if min.x > max.x { (DVec2::ZERO, DVec2::ZERO) } else { (min, max) }
}

fn is_acceptable_point(p: DVec2) -> bool {
    p.is_finite() && p.x.abs() <= MAX_COORDINATE && p.y.abs() <= MAX_COORDINATE
}

/// Refuses two triangles with the same vertex set, whatever their order.
fn check_duplicates(triangles: &[[u32; 3]]) -> Result<(), Error> {
    let mut keyed: Vec<([u32; 3], u32)> = triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| {
            let mut key = *tri;
            key.sort_unstable();
            (key, t as u32)
        })
        .collect();
    keyed.sort_unstable();
    for pair in keyed.windows(2) {
        if pair[0].0 == pair[1].0 {
            let (first, later) = (pair[0].1.min(pair[1].1), pair[0].1.max(pair[1].1));
            return Err(Error::DuplicateTriangle { triangle: later as usize, first: first as usize });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> (Vec<DVec2>, Vec<[u32; 3]>) {
        let p = vec![DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(1.0, 1.0), DVec2::new(0.0, 1.0)];
        (p, vec![[0, 1, 2], [0, 2, 3]])
    }

    #[test]
    fn valid_square_builds_and_orients_counter_clockwise() {
        let (p, _) = square();
        let mesh = Mesh::new(p, vec![[0, 2, 1], [0, 2, 3]]).unwrap();
        for tri in mesh.triangles() {
            let [a, b, c] = tri.map(|v| mesh.positions()[v as usize]);
            assert!((b - a).perp_dot(c - a) > 0.0);
        }
        assert_eq!(mesh.triangles()[0], [0, 1, 2]);
        assert!((mesh.diagonal() - 2f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn bad_meshes_are_refused_with_the_right_error() {
        let (p, t) = square();
        assert_eq!(Mesh::new(p.clone(), vec![]).unwrap_err(), Error::NoTriangles);
        let mut nan = p.clone();
        nan[2].x = f64::NAN;
        assert_eq!(Mesh::new(nan, t.clone()).unwrap_err(), Error::NonFiniteVertex { vertex: 2 });
        let mut huge = p.clone();
        huge[1].y = 1e300;
        assert_eq!(Mesh::new(huge, t.clone()).unwrap_err(), Error::NonFiniteVertex { vertex: 1 });
        assert!(matches!(
            Mesh::new(p.clone(), vec![[0, 1, 7]]).unwrap_err(),
            Error::IndexOutOfRange { triangle: 0, index: 7, vertex_count: 4 }
        ));
        assert_eq!(Mesh::new(p.clone(), vec![[0, 1, 1]]).unwrap_err(), Error::RepeatedVertex { triangle: 0 });
        let mut line = p.clone();
        line[2] = DVec2::new(2.0, 0.0);
        assert_eq!(Mesh::new(line, vec![[0, 2, 3], [0, 1, 2]]).unwrap_err(), Error::DegenerateTriangle { triangle: 1 });
        assert_eq!(
            Mesh::new(p.clone(), vec![[0, 1, 2], [0, 2, 3], [2, 0, 1]]).unwrap_err(),
            Error::DuplicateTriangle { triangle: 2, first: 0 }
        );
        let mut fan = p.clone();
        fan.push(DVec2::new(0.5, -1.0));
        assert_eq!(
            Mesh::new(fan, vec![[0, 1, 2], [0, 1, 3], [0, 1, 4]]).unwrap_err(),
            Error::NonManifoldEdge { vertices: [0, 1], triangles: 3 }
        );
    }

    #[test]
    fn tiny_but_well_shaped_triangles_are_accepted() {
        let s = 1e-9;
        let p = vec![DVec2::new(0.0, 0.0), DVec2::new(s, 0.0), DVec2::new(0.0, s)];
        assert!(Mesh::new(p, vec![[0, 1, 2]]).is_ok());
    }

    #[test]
    fn locate_finds_the_containing_triangle() {
        let (p, t) = square();
        let mesh = Mesh::new(p, t).unwrap();
        let point = DVec2::new(0.7, 0.2);
        let (tri, bary) = mesh.locate(point).unwrap();
        let corners = mesh.triangles()[tri as usize].map(|v| mesh.positions()[v as usize]);
        let back = corners[0] * bary[0] + corners[1] * bary[1] + corners[2] * bary[2];
        assert!(back.distance(point) < 1e-12);
        assert!(mesh.locate(DVec2::new(1.5, 0.5)).is_none());
        assert_eq!(mesh.nearest_vertex(DVec2::new(0.9, 1.2)), 2);
    }
}
