//! [`DeformationReport`]: how far a deformation is from rigid, per triangle
//! and in total, from the rest and the deformed positions alone.
//!
//! Per triangle `t` the deformation gradient is `J = F E⁻¹`, `E` and `F` its
//! rest and deformed edge matrices `[p₁ - p₀, p₂ - p₀]`. Split `J` into its
//! conformal and anti-conformal parts (`a, b, c, d` its entries, row-major):
//!
//! ```text
//! Q = ½ |(a + d, c - b)|,   R = ½ |(a - d, c + b)|
//! ```
//!
//! Its singular values are `Q + R` and `|Q - R|`, `det J = Q² - R²`
//! (negative when the triangle is turned over), and the closest rotation to
//! `J` is its conformal part normalised, at squared Frobenius distance
//! `2 (Q - 1)² + 2 R²`.

use glam::DVec2;

use crate::{Error, Mesh};

/// How a deformed mesh differs from its rest pose (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct DeformationReport {
    /// Triangles whose signed area has the opposite sign of their rest
    /// area, or is zero.
    pub inverted_triangles: usize,
    /// The largest ratio of the singular values of a triangle's
    /// deformation gradient (1: only rotated and uniformly scaled), over
    /// the triangles that are not collapsed; infinite when all are.
    pub max_distortion: f64,
    /// The mean over triangles of `|A' / A - 1|`, with `A` the rest area
    /// and `A'` the deformed area signed like it (so a turned-over triangle
    /// counts more than 1): 0 when every area is kept.
    pub mean_area_change: f64,
    /// The as-rigid-as-possible energy `Σ_t A_t |J_t - R_t|²_F` (rest
    /// areas times the squared Frobenius distance of each gradient to its
    /// closest rotation), in squared mesh units.
    pub arap_energy: f64,
}

/// One triangle's figures (see the module docs), from
/// [`TriangleStrain::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct TriangleStrain {
    /// The singular values of the deformation gradient: `Q + R`, then `|Q - R|`.
    pub singular_values: [f64; 2],
    /// Deformed signed area over rest signed area.
    pub area_ratio: f64,
    /// `|J - R|²_F`.
    pub rigidity_error: f64,
}

fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

impl TriangleStrain {
    /// The figures of a triangle with rest corners `p` and deformed corners
    /// `q`. For a degenerate rest triangle (zero area) they are not finite
    /// (NaN or infinite); nothing panics.
    pub fn new(p: [DVec2; 3], q: [DVec2; 3]) -> Self {
        let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
        let (f1, f2) = (q[1] - q[0], q[2] - q[0]);
        let det_e = cross(e1, e2);
        // E⁻¹ = [[e2.y, -e2.x], [-e1.y, e1.x]] / det E; J = F E⁻¹.
        let a = (f1.x * e2.y - f2.x * e1.y) / det_e;
        let b = (-f1.x * e2.x + f2.x * e1.x) / det_e;
        let c = (f1.y * e2.y - f2.y * e1.y) / det_e;
        let d = (-f1.y * e2.x + f2.y * e1.x) / det_e;
        let conformal = 0.5 * (a + d).hypot(c - b);
        let anti = 0.5 * (a - d).hypot(c + b);
        TriangleStrain {
            singular_values: [conformal + anti, (conformal - anti).abs()],
            area_ratio: cross(f1, f2) / det_e,
            rigidity_error: 2.0 * (conformal - 1.0).powi(2) + 2.0 * anti * anti,
        }
    }

    /// `σ_max / σ_min` (1: turned and uniformly scaled only; infinite for
    /// a collapsed triangle).
    pub fn distortion(&self) -> f64 {
        self.singular_values[0] / self.singular_values[1]
    }

    /// Whether the triangle is turned over: its signed area has the
    /// opposite sign of its rest area, or is zero (or the figures are NaN),
    /// as [`DeformationReport::inverted_triangles`] counts them.
    pub fn is_inverted(&self) -> bool {
        !(self.area_ratio > 0.0)
    }
}

impl DeformationReport {
    /// The report of `deformed` (one position per vertex of `mesh`).
    ///
    /// # Errors
    /// [`Error::FieldLength`] when `deformed` does not have one position per
    /// vertex, [`Error::NonFiniteVertex`] for a position that is not finite.
    pub fn new(mesh: &Mesh, deformed: &[DVec2]) -> Result<Self, Error> {
        if deformed.len() != mesh.vertex_count() {
            return Err(Error::FieldLength {
                field: "deformed positions",
                expected: mesh.vertex_count(),
                got: deformed.len(),
            });
        }
        if let Some(vertex) = deformed.iter().position(|p| !p.is_finite()) {
            return Err(Error::NonFiniteVertex { vertex });
        }
        let rest = mesh.positions();
        let mut report = Self { inverted_triangles: 0, max_distortion: 0.0, mean_area_change: 0.0, arap_energy: 0.0 };
        let mut collapsed = 0;
        for t in mesh.triangles() {
            let p = t.map(|v| rest[v as usize]);
            let q = t.map(|v| deformed[v as usize]);
            let strain = TriangleStrain::new(p, q);
            if strain.is_inverted() {
                report.inverted_triangles += 1;
            }
            let [largest, smallest] = strain.singular_values;
            if smallest > 0.0 {
                report.max_distortion = report.max_distortion.max(largest / smallest);
            } else {
                collapsed += 1;
            }
            report.mean_area_change += (strain.area_ratio - 1.0).abs();
            report.arap_energy += 0.5 * cross(p[1] - p[0], p[2] - p[0]).abs() * strain.rigidity_error;
        }
        if collapsed == mesh.triangle_count() {
            report.max_distortion = f64::INFINITY;
        }
        report.mean_area_change /= mesh.triangle_count() as f64;
        Ok(report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rotation_is_free_and_a_shear_has_its_closed_form() {
        let p = [DVec2::ZERO, DVec2::new(2.0, 0.0), DVec2::new(0.5, 1.5)];
        let turn = DVec2::from_angle(0.8);
        let turned = p.map(|x| turn.rotate(x) + DVec2::new(3.0, 1.0));
        let s = TriangleStrain::new(p, turned);
        assert!((s.singular_values[0] - 1.0).abs() < 1e-12 && (s.singular_values[1] - 1.0).abs() < 1e-12);
        assert!(s.rigidity_error < 1e-24 && (s.area_ratio - 1.0).abs() < 1e-12);
        // J = [[2, 1], [0, 1]]: singular values √(3 ± √5), det 2.
        let sheared = p.map(|x| DVec2::new(2.0 * x.x + x.y, x.y));
        let s = TriangleStrain::new(p, sheared);
        let five = 5f64.sqrt();
        assert!((s.singular_values[0] - (3.0 + five).sqrt()).abs() < 1e-12);
        assert!((s.singular_values[1] - (3.0 - five).sqrt()).abs() < 1e-12);
        assert!((s.area_ratio - 2.0).abs() < 1e-12);
        // A mirror: det -1, singular values 1 and 1, distance² to the closest rotation 4.
        let mirrored = p.map(|x| DVec2::new(-x.x, x.y));
        let s = TriangleStrain::new(p, mirrored);
        assert!((s.area_ratio + 1.0).abs() < 1e-12 && (s.rigidity_error - 4.0).abs() < 1e-12);
    }
}
