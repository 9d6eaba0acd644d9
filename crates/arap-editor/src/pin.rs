//! Pins: the points of the mesh the user holds. The type is shared by the
//! document, the picture remesh, the scene file and the restart, so it sits
//! in a module of its own that depends on no other.

use arap::Handle;
use glam::DVec2;

/// A pin: a point of the mesh and where the user wants it.
#[derive(Clone, Debug)]
pub(crate) struct Pin {
    pub handle: Handle,
    pub target: DVec2,
}
