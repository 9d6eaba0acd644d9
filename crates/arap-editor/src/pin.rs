//! Pins: the points of the mesh the user holds. The type is shared by the
//! document, the picture remesh, the scene file and the restart, so it sits
//! in a module of its own that depends on no other.
//!
//! A pin has a kind ([`PinKind`], as After Effects' Puppet has them): a
//! *position* pin holds its point on `target`; an *advanced* pin also turns
//! the mesh around it by `rotation` (radians, counter-clockwise, mesh
//! coordinates) and scales it by `scale`; a *bend* pin turns and scales
//! without holding a position (its `target` is then only where it was last
//! drawn: the solve decides where it goes). The kind belongs to the solver's
//! pin set (changing it factorises again); target, rotation and scale are
//! per-frame values (right-hand sides only).

use arap::{Handle, PinKind, PinTarget};
use glam::DVec2;

/// The smallest and largest scale a pin can be given by dragging its ring.
pub(crate) const SCALE_RANGE: (f64, f64) = (0.05, 20.0);

/// A pin: a point of the mesh, its kind, and where the user wants it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Pin {
    pub handle: Handle,
    pub kind: PinKind,
    pub target: DVec2,
    /// Radians, counter-clockwise (advanced and bend pins).
    pub rotation: f64,
    /// Finite and positive (advanced and bend pins).
    pub scale: f64,
}

impl Pin {
    /// A position pin at `target`.
    pub fn new(handle: Handle, target: DVec2) -> Self {
        Self { handle, kind: PinKind::Position, target, rotation: 0.0, scale: 1.0 }
    }

    /// The solver's pin (what the factorisation depends on).
    pub fn solver_pin(&self) -> arap::Pin {
        arap::Pin { handle: self.handle, kind: self.kind }
    }

    /// The solver's target for this frame.
    pub fn solver_target(&self) -> PinTarget {
        PinTarget::at(self.target).with_rotation(self.rotation).with_scale(self.scale)
    }
}

/// A kind as the editor names it to people.
pub(crate) fn kind_label(kind: PinKind) -> &'static str {
    match kind {
        PinKind::Position => "Position",
        PinKind::Advanced => "Advanced",
        PinKind::Bend => "Bend",
    }
}

/// Every kind, in the order menus list them.
pub(crate) const KINDS: [PinKind; 3] = [PinKind::Position, PinKind::Advanced, PinKind::Bend];

/// The counter-clockwise angle (radians, in `(-π, π]`) from the direction
/// `from - centre` to `to - centre`, for screen points (y down): turning the
/// pointer counter-clockwise on screen gives a positive angle, as the mesh
/// (y up) sees it.
pub(crate) fn screen_turn(centre: [f32; 2], from: [f32; 2], to: [f32; 2]) -> f64 {
    // Flip y so that the angle is the mesh's (counter-clockwise positive).
    let a = DVec2::new(f64::from(from[0] - centre[0]), f64::from(centre[1] - from[1]));
    let b = DVec2::new(f64::from(to[0] - centre[0]), f64::from(centre[1] - to[1]));
    if a.length_squared() == 0.0 || b.length_squared() == 0.0 {
        return 0.0;
    }
    a.angle_to(b)
}

/// The scale factor of a pointer going from `from` to `to` around `centre`
/// (the ratio of their distances), or 1 when either is at the centre.
pub(crate) fn screen_stretch(centre: [f32; 2], from: [f32; 2], to: [f32; 2]) -> f64 {
    let d = |p: [f32; 2]| f64::from((p[0] - centre[0]).hypot(p[1] - centre[1]));
    let (a, b) = (d(from), d(to));
    if a < 1.0 || !b.is_finite() { 1.0 } else { b / a }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turning_on_screen_is_counter_clockwise_in_the_mesh() {
        let c = [100.0, 100.0];
        // Right of the centre to above it (screen y down): a quarter turn
        // counter-clockwise.
        let a = screen_turn(c, [150.0, 100.0], [100.0, 50.0]);
        assert!((a - std::f64::consts::FRAC_PI_2).abs() < 1e-9, "{a}");
        assert!((screen_turn(c, [150.0, 100.0], [100.0, 150.0]) + std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        assert_eq!(screen_turn(c, c, [0.0, 0.0]), 0.0);
        assert!((screen_stretch(c, [110.0, 100.0], [100.0, 130.0]) - 3.0).abs() < 1e-9);
        assert_eq!(screen_stretch(c, c, [0.0, 0.0]), 1.0);
    }

    #[test]
    fn solver_values() {
        let pin = Pin {
            kind: PinKind::Advanced,
            rotation: 0.5,
            scale: 2.0,
            ..Pin::new(Handle::Vertex(3), DVec2::new(1.0, 2.0))
        };
        assert_eq!(pin.solver_pin(), arap::Pin::advanced(Handle::Vertex(3)));
        let t = pin.solver_target();
        assert_eq!((t.position, t.rotation, t.scale), (DVec2::new(1.0, 2.0), 0.5, 2.0));
    }
}
