//! Any bytes as a picture to mesh: an error or a valid mesh, never a panic.
#![no_main]

use arap::picture::{PictureMeshOptions, mesh_from_png_bytes};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(picture) = mesh_from_png_bytes(data, &PictureMeshOptions::default()) {
        assert_eq!(picture.texcoords.len(), picture.mesh.vertex_count());
    }
});
