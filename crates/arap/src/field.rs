//! Per-vertex fields painted by pins (starch, overlap depth): a value at a
//! rest vertex that fades smoothly to nothing at a distance `extent`.
//!
//! The falloff is the C² bump `b(r) = (1 - r²)³` for `r = |x - p| / extent < 1`
//! and 0 beyond: `b(0) = 1`, and `b`, `b'` and `b''` all vanish at `r = 1`,
//! so a painted region has no visible edge (After Effects' starch has one).
//! An `extent` of 0 paints the pin's own vertex only.

use glam::DVec2;

use crate::{Error, Mesh};

/// The bump `(1 - r²)³` at `distance / extent`, 0 from `extent` on; an
/// `extent` of 0 gives 1 at distance 0 only.
pub(crate) fn falloff(distance: f64, extent: f64) -> f64 {
    if extent <= 0.0 {
        return if distance == 0.0 { 1.0 } else { 0.0 };
    }
    let r2 = (distance / extent).powi(2);
    if r2 >= 1.0 { 0.0 } else { (1.0 - r2).powi(3) }
}

/// Checks what every field pin shares: its vertex exists and its extent is
/// finite and not negative. `field` names the list ("starch", "overlap").
pub(crate) fn validate_pin(
    field: &'static str,
    pin: usize,
    vertex: u32,
    extent: f64,
    mesh: &Mesh,
) -> Result<(), Error> {
    if vertex as usize >= mesh.vertex_count() {
        let message = format!("vertex {vertex} does not exist (the mesh has {} vertices)", mesh.vertex_count());
        return Err(Error::BadFieldPin { field, pin, message });
    }
    if !extent.is_finite() || extent < 0.0 {
        return Err(Error::BadFieldPin { field, pin, message: format!("extent {extent} is not a finite number >= 0") });
    }
    Ok(())
}

/// Calls `paint(vertex, weight, pin)` for every vertex within `extent` of
/// each pin's rest vertex, `weight` its falloff. Costs O(pins x vertices):
/// a field is painted when pins change, not per frame.
pub(crate) fn paint(mesh: &Mesh, pins: impl Iterator<Item = (u32, f64)>, mut paint: impl FnMut(usize, f64, usize)) {
    let positions: &[DVec2] = mesh.positions();
    for (pin, (vertex, extent)) in pins.enumerate() {
        let centre = positions[vertex as usize];
        for (v, p) in positions.iter().enumerate() {
            let weight = falloff(p.distance(centre), extent);
            if weight > 0.0 {
                paint(v, weight, pin);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bump_is_one_at_the_centre_and_flat_at_its_edge() {
        assert_eq!(falloff(0.0, 2.0), 1.0);
        assert_eq!(falloff(2.0, 2.0), 0.0);
        assert_eq!(falloff(3.0, 2.0), 0.0);
        // (1 - 0.25)³ at half the extent.
        assert!((falloff(1.0, 2.0) - 0.421_875).abs() < 1e-15);
        // Slope and curvature vanish at the edge: finite differences there.
        let h = 1e-4;
        let slope = (falloff(2.0, 2.0) - falloff(2.0 - h, 2.0)) / h;
        assert!(slope.abs() < 1e-6, "{slope}");
        assert_eq!(falloff(0.0, 0.0), 1.0);
        assert_eq!(falloff(1e-9, 0.0), 0.0);
    }
}
