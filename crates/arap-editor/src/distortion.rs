//! The distortion view's numbers: per triangle, how far its deformation is
//! from a rotation (the ratio of the singular values of its deformation
//! gradient), and which triangles are turned over: the library's
//! [`TriangleStrain`] (what [`arap::DeformationReport`] sums), kept per
//! triangle for colouring.

use arap::TriangleStrain;
use glam::DVec2;

/// Per-triangle distortion of a pose.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Distortion {
    /// `σ_max / σ_min` of each triangle's deformation gradient (1: rigid or
    /// uniformly scaled), `f32::INFINITY` for a collapsed triangle, and
    /// [`INVERTED`] for one turned over.
    pub ratios: Vec<f32>,
    /// How many triangles are turned over (signed area of the opposite sign
    /// of their rest area, or zero), as [`arap::DeformationReport`] counts them.
    pub inverted: usize,
}

/// The ratio recorded for a turned-over triangle.
pub(crate) const INVERTED: f32 = -1.0;

impl Distortion {
    /// The distortion of `deformed` against `rest` (one position per vertex
    /// each); empty when the lengths differ.
    pub fn new(rest: &[DVec2], triangles: &[[u32; 3]], deformed: &[DVec2]) -> Self {
        if rest.len() != deformed.len() {
            return Self::default();
        }
        let mut out = Self { ratios: Vec::with_capacity(triangles.len()), inverted: 0 };
        for t in triangles {
            let strain = TriangleStrain::new(t.map(|v| rest[v as usize]), t.map(|v| deformed[v as usize]));
            // NaN (a degenerate rest triangle) counts as turned over too.
            let ratio = if strain.is_inverted() {
                out.inverted += 1;
                INVERTED
            } else {
                strain.distortion() as f32
            };
            out.ratios.push(ratio);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arap::DeformationReport;

    #[test]
    fn agrees_with_the_library_report() {
        let mesh = arap::shapes::bar(6.0, 4.0, 6, 4).unwrap();
        let rest = mesh.positions().to_vec();
        // A shear on the left, a fold on the right (x mirrored past 3).
        let deformed: Vec<DVec2> = rest
            .iter()
            .map(|p| if p.x < 3.0 { DVec2::new(p.x + 0.4 * p.y, p.y) } else { DVec2::new(6.0 - p.x, p.y) })
            .collect();
        let ours = Distortion::new(&rest, mesh.triangles(), &deformed);
        let report = DeformationReport::new(&mesh, &deformed).unwrap();
        assert_eq!(ours.inverted, report.inverted_triangles);
        assert!(ours.inverted > 0);
        // Without flips, the largest ratio is the report's (which counts
        // flipped triangles' ratios too).
        let sheared: Vec<DVec2> = rest.iter().map(|p| DVec2::new(p.x + 0.4 * p.y + 0.1 * p.x * p.x, p.y)).collect();
        let ours = Distortion::new(&rest, mesh.triangles(), &sheared);
        let report = DeformationReport::new(&mesh, &sheared).unwrap();
        assert_eq!((ours.inverted, report.inverted_triangles), (0, 0));
        let max = ours.ratios.iter().copied().fold(0.0f32, f32::max);
        assert!(report.max_distortion > 1.2);
        assert!((f64::from(max) - report.max_distortion).abs() < 1e-5 * report.max_distortion, "{max}");
        // The rest pose: every ratio 1, nothing turned over.
        let rest_pose = Distortion::new(&rest, mesh.triangles(), &rest);
        assert_eq!(rest_pose.inverted, 0);
        assert!(rest_pose.ratios.iter().all(|r| (r - 1.0).abs() < 1e-5));
    }
}
