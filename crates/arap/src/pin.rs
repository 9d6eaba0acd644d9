//! Pins: a handle of the mesh with a kind ([`PinKind`]), and what a frame
//! asks of it ([`PinTarget`]).
//!
//! A *position* pin holds its point on a target (the classic handle). An
//! *advanced* pin also turns and scales the mesh around it: its target
//! carries a rotation (radians, counter-clockwise) and a scale. A *bend*
//! pin turns and scales the mesh around it without holding a position: it
//! goes wherever the rest of the solve puts it. The kind belongs to the pin
//! set (changing it may refactor, like adding a pin); the position, rotation
//! and scale are per-frame values (changing them only changes right-hand
//! sides). `docs/method.md` says how rotations enter both steps.

use glam::DVec2;

use crate::{Error, Handle};

/// What a pin holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum PinKind {
    /// Its point sits on the target position (rotation and scale ignored).
    #[default]
    Position,
    /// Its point sits on the target position and the mesh around it turns
    /// by the target's rotation and scales by its scale.
    Advanced,
    /// The mesh around it turns and scales; its position is free (the
    /// target position is ignored).
    Bend,
}

impl PinKind {
    /// True when the pin prescribes a position (position and advanced pins).
    pub fn holds_position(self) -> bool {
        matches!(self, Self::Position | Self::Advanced)
    }

    /// True when the pin prescribes a rotation and scale (advanced and bend pins).
    pub fn holds_rotation(self) -> bool {
        matches!(self, Self::Advanced | Self::Bend)
    }

    /// The name used in files and on the command line: `position`, `advanced`, `bend`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Position => "position",
            Self::Advanced => "advanced",
            Self::Bend => "bend",
        }
    }

    /// The kind of a [`PinKind::name`], or `None`.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Position, Self::Advanced, Self::Bend].into_iter().find(|k| k.name() == name)
    }
}

/// A point of the mesh and what kind of pin holds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pin {
    /// Which point of the mesh.
    pub handle: Handle,
    /// What it holds.
    pub kind: PinKind,
}

impl Pin {
    /// A position pin (what a plain [`Handle`] is).
    pub fn position(handle: Handle) -> Self {
        Self { handle, kind: PinKind::Position }
    }

    /// An advanced pin: position, rotation and scale.
    pub fn advanced(handle: Handle) -> Self {
        Self { handle, kind: PinKind::Advanced }
    }

    /// A bend pin: rotation and scale only.
    pub fn bend(handle: Handle) -> Self {
        Self { handle, kind: PinKind::Bend }
    }
}

impl From<Handle> for Pin {
    fn from(handle: Handle) -> Self {
        Self::position(handle)
    }
}

/// Where a pin should be in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinTarget {
    /// Target position in mesh coordinates (ignored for bend pins).
    pub position: DVec2,
    /// Rotation of the mesh around the pin, radians counter-clockwise
    /// (ignored for position pins). Must be finite.
    pub rotation: f64,
    /// Scale of the mesh around the pin (ignored for position pins). Must be
    /// finite and positive.
    pub scale: f64,
}

impl PinTarget {
    /// A target position with no rotation and scale 1.
    pub fn at(position: DVec2) -> Self {
        Self { position, rotation: 0.0, scale: 1.0 }
    }

    /// Sets [`PinTarget::rotation`].
    #[must_use]
    pub fn with_rotation(mut self, rotation: f64) -> Self {
        self.rotation = rotation;
        self
    }

    /// Sets [`PinTarget::scale`].
    #[must_use]
    pub fn with_scale(mut self, scale: f64) -> Self {
        self.scale = scale;
        self
    }

    /// The similarity `scale · e^{i rotation}` as `(cos, sin)` times scale:
    /// the complex number a rest edge near the pin is multiplied by.
    pub(crate) fn similarity(&self) -> DVec2 {
        DVec2::new(self.rotation.cos(), self.rotation.sin()) * self.scale
    }

    /// Checks the values a pin of `kind` uses; `index` is its place in the list.
    ///
    /// # Errors
    /// [`Error::NonFiniteTarget`] for a non-finite position of a pin that
    /// holds one; [`Error::BadPinTarget`] for a non-finite rotation or a
    /// scale that is not finite and positive on a pin that turns.
    pub fn validate(&self, index: usize, kind: PinKind) -> Result<(), Error> {
        if kind.holds_position() && !self.position.is_finite() {
            return Err(Error::NonFiniteTarget { handle: index });
        }
        if kind.holds_rotation() {
            if !self.rotation.is_finite() {
                return Err(Error::BadPinTarget {
                    pin: index,
                    message: format!("its rotation {} is not a finite number of radians", self.rotation),
                });
            }
            if !(self.scale.is_finite() && self.scale > 0.0) {
                return Err(Error::BadPinTarget {
                    pin: index,
                    message: format!("its scale {} must be a finite number above 0", self.scale),
                });
            }
        }
        Ok(())
    }
}

impl From<DVec2> for PinTarget {
    fn from(position: DVec2) -> Self {
        Self::at(position)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_round_trip_their_names() {
        for kind in [PinKind::Position, PinKind::Advanced, PinKind::Bend] {
            assert_eq!(PinKind::from_name(kind.name()), Some(kind));
        }
        assert_eq!(PinKind::from_name("starch"), None);
        assert!(PinKind::Advanced.holds_position() && PinKind::Advanced.holds_rotation());
        assert!(!PinKind::Bend.holds_position() && !PinKind::Position.holds_rotation());
    }

    #[test]
    fn bad_values_are_refused_only_where_used() {
        let t = PinTarget::at(DVec2::ZERO);
        assert_eq!(t.with_rotation(f64::NAN).validate(0, PinKind::Position), Ok(()));
        assert!(matches!(
            t.with_rotation(f64::NAN).validate(2, PinKind::Bend),
            Err(Error::BadPinTarget { pin: 2, .. })
        ));
        for scale in [0.0, -1.0, f64::INFINITY, f64::NAN] {
            let error = t.with_scale(scale).validate(1, PinKind::Advanced).unwrap_err();
            assert!(error.to_string().contains("scale"), "{error}");
        }
        let nowhere = PinTarget::at(DVec2::new(f64::NAN, 0.0));
        assert_eq!(nowhere.validate(0, PinKind::Bend), Ok(()));
        assert_eq!(nowhere.validate(3, PinKind::Advanced), Err(Error::NonFiniteTarget { handle: 3 }));
        let s = t.with_rotation(std::f64::consts::FRAC_PI_2).with_scale(2.0).similarity();
        assert!((s - DVec2::new(0.0, 2.0)).length() < 1e-12);
    }
}
