//! Overlap: which part of the mesh is drawn in front where the deformed
//! mesh overlaps itself.
//!
//! [`OverlapPin`]s paint a per-vertex depth: each pin gives
//! `depth · b(|x - p| / extent)` (the bump of `field.rs`, so a pin's region
//! fades out smoothly), and where pins overlap the contribution of largest
//! magnitude wins (the later pin on a tie). A triangle's depth is the mean
//! of its corners'; [`draw_order`] sorts the triangles by it, stably, so
//! that higher depths are drawn later, in front. Triangles of equal depth
//! (all of them without overlap pins) keep their index order: the order of
//! [`Mesh::triangles`], later triangles drawn over earlier ones.

use crate::field::{paint, validate_pin};
use crate::{Error, Mesh};

/// An overlap pin: brings the mesh around a rest vertex forward (positive
/// depth) or sends it back (negative).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OverlapPin {
    /// The 0-based vertex it stands on (its rest position is the centre).
    pub vertex: u32,
    /// The depth at the centre: higher is drawn in front. Finite.
    pub depth: f64,
    /// The radius, in mesh units, at which its effect has faded to zero.
    pub extent: f64,
}

impl OverlapPin {
    /// Checks the pin (0-based `index` in its list) against `mesh`.
    ///
    /// # Errors
    /// [`Error::BadFieldPin`] for a missing vertex, a depth that is not
    /// finite or an extent that is negative or not finite.
    pub fn validate(&self, index: usize, mesh: &Mesh) -> Result<(), Error> {
        validate_pin("overlap", index, self.vertex, self.extent, mesh)?;
        if !self.depth.is_finite() {
            let message = format!("depth {} is not finite", self.depth);
            return Err(Error::BadFieldPin { field: "overlap", pin: index, message });
        }
        Ok(())
    }
}

/// The depth of every vertex of `mesh` that `pins` paint (0 where none reaches).
///
/// # Errors
/// As [`OverlapPin::validate`], for the first bad pin.
pub fn depth_field(mesh: &Mesh, pins: &[OverlapPin]) -> Result<Vec<f64>, Error> {
    for (i, pin) in pins.iter().enumerate() {
        pin.validate(i, mesh)?;
    }
    let mut field = vec![0.0f64; mesh.vertex_count()];
    paint(mesh, pins.iter().map(|p| (p.vertex, p.extent)), |v, weight, pin| {
        let value = pins[pin].depth * weight;
        if value.abs() >= field[v].abs() {
            field[v] = value;
        }
    });
    Ok(field)
}

/// The order to draw the triangles of `mesh` in (triangle indices, back to
/// front) for the per-vertex `depth` (from [`depth_field`]; empty: no
/// overlap pins, index order).
///
/// # Errors
/// [`Error::FieldLength`] when `depth` is neither empty nor one value per
/// vertex; [`Error::BadField`] for a value that is not finite.
pub fn draw_order(mesh: &Mesh, depth: &[f64]) -> Result<Vec<u32>, Error> {
    let mut order: Vec<u32> = (0..mesh.triangle_count() as u32).collect();
    if depth.is_empty() {
        return Ok(order);
    }
    if depth.len() != mesh.vertex_count() {
        return Err(Error::FieldLength { field: "depth", expected: mesh.vertex_count(), got: depth.len() });
    }
    if let Some(vertex) = depth.iter().position(|d| !d.is_finite()) {
        return Err(Error::BadField { field: "depth", vertex, message: format!("{} is not finite", depth[vertex]) });
    }
    let triangles = mesh.triangles();
    let key = |t: u32| triangles[t as usize].iter().map(|&v| depth[v as usize]).sum::<f64>() / 3.0;
    // `sort_by` is stable: equal depths keep their index order.
    order.sort_by(|&a, &b| key(a).total_cmp(&key(b)));
    Ok(order)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_order_sorts_by_mean_corner_depth_and_keeps_ties_in_index_order() {
        let mesh = crate::shapes::bar(4.0, 1.0, 4, 1).expect("bar");
        assert_eq!(draw_order(&mesh, &[]).unwrap(), (0..8).collect::<Vec<u32>>());
        // A pin at the far end (the last triangles in index order) sends
        // them back, to the start of the drawing order.
        let last = mesh.vertex_count() as u32 - 1;
        let field = depth_field(&mesh, &[OverlapPin { vertex: last, depth: -2.0, extent: 1.5 }]).unwrap();
        assert_eq!(field[last as usize], -2.0);
        let near = field[last as usize - 1]; // one column over: inside the extent
        assert!(near < 0.0 && near > -2.0, "{near}");
        assert_eq!(field[0], 0.0, "outside the extent");
        let order = draw_order(&mesh, &field).unwrap();
        let triangles = mesh.triangles();
        let key = |t: u32| triangles[t as usize].iter().map(|&v| field[v as usize]).sum::<f64>() / 3.0;
        for pair in order.windows(2) {
            let (a, b) = (key(pair[0]), key(pair[1]));
            assert!(a < b || (a == b && pair[0] < pair[1]), "{pair:?}");
        }
        assert_ne!(order, (0..8).collect::<Vec<u32>>(), "the pin sends its corner back");
        assert!(draw_order(&mesh, &[0.0; 3]).is_err());
        let bad = OverlapPin { vertex: 0, depth: f64::INFINITY, extent: 1.0 };
        assert!(depth_field(&mesh, &[bad]).is_err());
    }
}
