//! Starch: a per-vertex stiffness in `[0, 1]` that makes regions of the
//! mesh keep their shape while the rest bends, and the starch pins that
//! paint it.
//!
//! The deformer takes the field itself ([`Deformer::set_stiffness`]); an
//! edge's weight in both steps' edge energies is `1 + K s_edge` with
//! `K =` [`STARCH_STIFFNESS`] and `s_edge` the mean of its ends' stiffness
//! (`docs/method.md`). [`starch_field`] paints the field from
//! [`StarchPin`]s: each pin gives `amount · b(|x - p| / extent)` (the bump of
//! `field.rs`), and where pins overlap the largest value wins.
//!
//! [`Deformer::set_stiffness`]: crate::Deformer::set_stiffness

use crate::field::{paint, validate_pin};
use crate::{Error, Mesh};

/// `K`: an edge of stiffness 1 weighs `1 + K` times a plain edge in both
/// steps' energies. 50 makes a fully starched region bend about fifty times
/// less than its surroundings while the matrices stay well conditioned
/// (their condition number grows by at most `1 + K`).
pub const STARCH_STIFFNESS: f64 = 50.0;

/// A starch pin: stiffens the mesh around a rest vertex.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StarchPin {
    /// The 0-based vertex it stands on (its rest position is the centre).
    pub vertex: u32,
    /// The stiffness at the centre, in `[0, 1]` (0: no effect, 1: as stiff
    /// as [`STARCH_STIFFNESS`] allows).
    pub amount: f64,
    /// The radius, in mesh units, at which its effect has faded to zero.
    pub extent: f64,
}

impl StarchPin {
    /// Checks the pin (0-based `index` in its list) against `mesh`.
    ///
    /// # Errors
    /// [`Error::BadFieldPin`] for a missing vertex, an amount outside `[0, 1]`
    /// (or NaN) or an extent that is negative or not finite.
    pub fn validate(&self, index: usize, mesh: &Mesh) -> Result<(), Error> {
        validate_pin("starch", index, self.vertex, self.extent, mesh)?;
        if !(0.0..=1.0).contains(&self.amount) {
            let message = format!("amount {} is outside [0, 1]", self.amount);
            return Err(Error::BadFieldPin { field: "starch", pin: index, message });
        }
        Ok(())
    }
}

/// The stiffness field (one value in `[0, 1]` per vertex of `mesh`) that
/// `pins` paint: 0 where no pin reaches.
///
/// # Errors
/// As [`StarchPin::validate`], for the first bad pin.
pub fn starch_field(mesh: &Mesh, pins: &[StarchPin]) -> Result<Vec<f64>, Error> {
    for (i, pin) in pins.iter().enumerate() {
        pin.validate(i, mesh)?;
    }
    let mut field = vec![0.0f64; mesh.vertex_count()];
    paint(mesh, pins.iter().map(|p| (p.vertex, p.extent)), |v, weight, pin| {
        field[v] = field[v].max(pins[pin].amount * weight);
    });
    Ok(field)
}

/// Checks a stiffness field for `vertex_count` vertices: what
/// [`Deformer::set_stiffness`](crate::Deformer::set_stiffness) and
/// [`Deformer::new_with_stiffness`](crate::Deformer::new_with_stiffness)
/// accept, for a caller that must know before it has a deformer.
///
/// # Errors
/// [`Error::FieldLength`] for the wrong length, [`Error::BadField`] for an
/// entry that is NaN or outside `[0, 1]`.
pub fn validate_stiffness(field: &[f64], vertex_count: usize) -> Result<(), Error> {
    if field.len() != vertex_count {
        return Err(Error::FieldLength { field: "stiffness", expected: vertex_count, got: field.len() });
    }
    match field.iter().position(|s| !(0.0..=1.0).contains(s)) {
        Some(vertex) => Err(Error::BadField {
            field: "stiffness",
            vertex,
            message: format!("{} is not a number in [0, 1]", field[vertex]),
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pins_paint_the_largest_bump_and_bad_pins_are_refused() {
        let mesh = crate::shapes::bar(10.0, 2.0, 10, 2).expect("bar");
        let centre = 5;
        let field = starch_field(&mesh, &[StarchPin { vertex: centre, amount: 0.8, extent: 3.0 }]).unwrap();
        assert_eq!(field[centre as usize], 0.8);
        let p = mesh.positions()[centre as usize];
        for (v, q) in mesh.positions().iter().enumerate() {
            let want = 0.8 * crate::field::falloff(p.distance(*q), 3.0);
            assert_eq!(field[v], want);
        }
        let two =
            [StarchPin { vertex: 0, amount: 0.3, extent: 1.0 }, StarchPin { vertex: 0, amount: 0.6, extent: 1.0 }];
        assert_eq!(starch_field(&mesh, &two).unwrap()[0], 0.6);
        for bad in [
            StarchPin { vertex: 9999, amount: 0.5, extent: 1.0 },
            StarchPin { vertex: 0, amount: 1.5, extent: 1.0 },
            StarchPin { vertex: 0, amount: f64::NAN, extent: 1.0 },
            StarchPin { vertex: 0, amount: 0.5, extent: -1.0 },
            StarchPin { vertex: 0, amount: 0.5, extent: f64::INFINITY },
        ] {
            assert!(matches!(starch_field(&mesh, &[bad]), Err(Error::BadFieldPin { field: "starch", pin: 0, .. })));
        }
        assert!(matches!(validate_stiffness(&[0.0; 3], 4), Err(Error::FieldLength { .. })));
        assert!(matches!(validate_stiffness(&[0.0, f64::NAN], 2), Err(Error::BadField { vertex: 1, .. })));
        assert!(matches!(validate_stiffness(&[0.0, 1.0001], 2), Err(Error::BadField { vertex: 1, .. })));
    }
}
