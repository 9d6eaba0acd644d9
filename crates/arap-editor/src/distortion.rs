//! The distortion view's numbers: per triangle, how far its deformation is
//! from a rotation (the ratio of the singular values of its deformation
//! gradient), and how many triangles are turned over, as the library's
//! [`arap::TriangleStrain`] (what [`arap::DeformationReport`] sums) has them.
//!
//! The count is taken after every solve; the ratios only while the view
//! draws them. Both are written out here rather than through
//! `TriangleStrain`, which also computes the strain's size (two `hypot`s
//! and five divisions per triangle, a few milliseconds of a 100k-vertex
//! drag frame in wasm, for numbers the frame does not show).

use glam::DVec2;

/// The ratio given for a turned-over triangle.
pub(crate) const INVERTED: f32 = -1.0;

fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// How many triangles of `deformed` are turned over against `rest` (one
/// position per vertex each; 0 when the lengths differ): the signed area of
/// the opposite sign of the rest area, or zero, or not a number (a
/// degenerate rest triangle), as [`arap::TriangleStrain::is_inverted`].
pub(crate) fn inverted_count(rest: &[DVec2], triangles: &[[u32; 3]], deformed: &[DVec2]) -> usize {
    if rest.len() != deformed.len() {
        return 0;
    }
    let corners = |points: &[DVec2], t: &[u32; 3]| t.map(|v| points.get(v as usize).copied().unwrap_or(DVec2::NAN));
    triangles
        .iter()
        .filter(|t| {
            let (p, q) = (corners(rest, t), corners(deformed, t));
            let area_ratio = cross(q[1] - q[0], q[2] - q[0]) / cross(p[1] - p[0], p[2] - p[0]);
            !(area_ratio > 0.0)
        })
        .count()
}

/// `σ_max / σ_min` of the deformation gradient `J` taking the rest corners
/// `p` to the deformed corners `q` (1: turned and uniformly scaled only;
/// infinite for a collapsed triangle), or [`INVERTED`] for a turned-over one.
///
/// `J = F E⁻¹` with `E`, `F` the edge matrices; `J`'s singular values are
/// `Q ± R` with `Q = |(a + d, c − b)| / 2` its conformal part and
/// `R = |(a − d, c + b)| / 2` the rest. The ratio does not change when `J`
/// is scaled, so `J · det E = F · adj(E)` does, without the divisions.
pub(crate) fn ratio(p: [DVec2; 3], q: [DVec2; 3]) -> f32 {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let (f1, f2) = (q[1] - q[0], q[2] - q[0]);
    let det_e = cross(e1, e2);
    if !(cross(f1, f2) / det_e > 0.0) {
        return INVERTED;
    }
    let a = f1.x * e2.y - f2.x * e1.y;
    let b = -f1.x * e2.x + f2.x * e1.x;
    let c = f1.y * e2.y - f2.y * e1.y;
    let d = -f1.y * e2.x + f2.y * e1.x;
    let conformal = ((a + d) * (a + d) + (c - b) * (c - b)).sqrt();
    let anti = ((a - d) * (a - d) + (c + b) * (c + b)).sqrt();
    ((conformal + anti) / (conformal - anti).abs()) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use arap::{DeformationReport, TriangleStrain};

    fn ratios(rest: &[DVec2], triangles: &[[u32; 3]], deformed: &[DVec2]) -> Vec<f32> {
        let at = |points: &[DVec2], t: &[u32; 3]| t.map(|v| points[v as usize]);
        triangles.iter().map(|t| ratio(at(rest, t), at(deformed, t))).collect()
    }

    #[test]
    fn agrees_with_the_library_report() {
        let mesh = arap::shapes::bar(6.0, 4.0, 6, 4).unwrap();
        let rest = mesh.positions().to_vec();
        // A shear on the left, a fold on the right (x mirrored past 3).
        let deformed: Vec<DVec2> = rest
            .iter()
            .map(|p| if p.x < 3.0 { DVec2::new(p.x + 0.4 * p.y, p.y) } else { DVec2::new(6.0 - p.x, p.y) })
            .collect();
        let inverted = inverted_count(&rest, mesh.triangles(), &deformed);
        let report = DeformationReport::new(&mesh, &deformed).unwrap();
        assert_eq!(inverted, report.inverted_triangles);
        assert!(inverted > 0);
        let flipped = ratios(&rest, mesh.triangles(), &deformed).iter().filter(|&&r| r == INVERTED).count();
        assert_eq!(flipped, inverted);
        // Without flips, the largest ratio is the report's (which counts
        // flipped triangles' ratios too).
        let sheared: Vec<DVec2> = rest.iter().map(|p| DVec2::new(p.x + 0.4 * p.y + 0.1 * p.x * p.x, p.y)).collect();
        let report = DeformationReport::new(&mesh, &sheared).unwrap();
        assert_eq!((inverted_count(&rest, mesh.triangles(), &sheared), report.inverted_triangles), (0, 0));
        let max = ratios(&rest, mesh.triangles(), &sheared).into_iter().fold(0.0f32, f32::max);
        assert!(report.max_distortion > 1.2);
        assert!((f64::from(max) - report.max_distortion).abs() < 1e-5 * report.max_distortion, "{max}");
        // The rest pose: every ratio 1, nothing turned over.
        assert_eq!(inverted_count(&rest, mesh.triangles(), &rest), 0);
        assert!(ratios(&rest, mesh.triangles(), &rest).iter().all(|r| (r - 1.0).abs() < 1e-5));
    }

    #[test]
    fn each_ratio_is_the_strains_at_any_scale_and_orientation() {
        let p = [DVec2::new(0.0, 0.0), DVec2::new(2.0, 0.1), DVec2::new(0.3, 1.5)];
        for (scale, turn, stretch) in [(1.0, 0.0, 1.0), (1e-6, 2.0, 3.0), (1e6, -1.0, 0.2), (1.0, 3.0, 1.7)] {
            let (s, c) = f64::sin_cos(turn);
            let q = p.map(|v| {
                let v = DVec2::new(v.x * stretch, v.y);
                DVec2::new(c * v.x - s * v.y, s * v.x + c * v.y) * scale
            });
            let expected = TriangleStrain::new(p, q).distortion();
            let got = f64::from(ratio(p, q));
            assert!((got - expected).abs() < 1e-5 * expected, "{got} {expected}");
            // Clockwise rest corners: the same ratio.
            let (pr, qr) = ([p[0], p[2], p[1]], [q[0], q[2], q[1]]);
            assert!((f64::from(ratio(pr, qr)) - expected).abs() < 1e-5 * expected);
        }
        // A mirror turns it over, and so does a collapse (zero area); from
        // a degenerate rest triangle the ratio is not finite, as the
        // library's.
        let mirrored = p.map(|v| DVec2::new(-v.x, v.y));
        assert_eq!(ratio(p, mirrored), INVERTED);
        assert_eq!(ratio(p, [p[0], p[1], p[1]]), INVERTED);
        let degenerate = [p[0], p[1], p[1]];
        assert!(!f64::from(ratio(degenerate, p)).is_finite());
        assert!(!TriangleStrain::new(degenerate, p).distortion().is_finite());
        assert_eq!(
            inverted_count(&degenerate, &[[0, 1, 2]], &p),
            usize::from(TriangleStrain::new(degenerate, p).is_inverted())
        );
        let nan = [DVec2::NAN, p[1], p[2]];
        assert_eq!(inverted_count(&nan, &[[0, 1, 2]], &p), 1);
        assert_eq!(inverted_count(&p, &[[0, 1, 7]], &p), 1, "a bad index counts, never panics");
    }
}
