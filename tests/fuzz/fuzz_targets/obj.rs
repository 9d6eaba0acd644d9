//! Any bytes as an OBJ file: an error or a mesh that deforms, never a panic.
#![no_main]

use arap::io::obj::{read_obj, write_obj};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(obj) = read_obj(data) {
        // What was read writes back and reads again as the same mesh.
        let text = write_obj(&obj, obj.mesh.positions());
        let again = read_obj(text.as_bytes()).expect("a written OBJ reads back");
        assert_eq!(again.mesh.triangles(), obj.mesh.triangles());
        assert_eq!(again.mesh.vertex_count(), obj.mesh.vertex_count());
    }
});
