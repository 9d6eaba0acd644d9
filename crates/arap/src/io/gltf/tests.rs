use gltf_json as json;

use super::*;

/// A `.glb` read back: its JSON through `gltf-json`'s deserialiser (with the
/// crate's own validation) and accessors read from the BIN chunk by the
/// specification's rules, independently of the writer's code.
struct Glb {
    root: json::Root,
    bin: Vec<u8>,
}

impl Glb {
    fn parse(bytes: &[u8]) -> Self {
        let u32_at = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        assert_eq!(&bytes[0..4], b"glTF");
        assert_eq!(u32_at(4), 2);
        assert_eq!(u32_at(8), bytes.len());
        let json_length = u32_at(12);
        assert_eq!(&bytes[16..20], b"JSON");
        assert_eq!(json_length % 4, 0);
        let json_bytes = &bytes[20..20 + json_length];
        let bin_at = 20 + json_length;
        let bin_length = u32_at(bin_at);
        assert_eq!(&bytes[bin_at + 4..bin_at + 8], b"BIN\0");
        assert_eq!(bin_at + 8 + bin_length, bytes.len());
        let root = json::Root::from_slice(json_bytes).unwrap();
        let mut problems = Vec::new();
        json::validation::Validate::validate(&root, &root, json::Path::new, &mut |path, error| {
            problems.push(format!("{}: {error:?}", path()));
        });
        assert!(problems.is_empty(), "{problems:?}");
        assert_eq!(root.buffers[0].byte_length.0 as usize, bin_length);
        Self { root, bin: bytes[bin_at + 8..].to_vec() }
    }

    fn json(&self) -> serde_json::Value {
        self.root.to_value().unwrap()
    }

    /// An accessor's components as f64 (float or unsigned int components).
    fn read(&self, index: usize) -> Vec<f64> {
        let accessor = &self.root.accessors[index];
        let view = &self.root.buffer_views[accessor.buffer_view.unwrap().value()];
        let start = view.byte_offset.map_or(0, |o| o.0 as usize) + accessor.byte_offset.map_or(0, |o| o.0 as usize);
        let components = match accessor.type_.as_ref().unwrap() {
            json::accessor::Type::Scalar => 1,
            json::accessor::Type::Vec2 => 2,
            json::accessor::Type::Vec3 => 3,
            other => panic!("{other:?}"),
        };
        let n = accessor.count.0 as usize * components;
        // A stride, where the writer states one, must be the tight one: this
        // reader (like the writer) packs elements end to end.
        if let Some(stride) = view.byte_stride {
            assert_eq!(stride.0, 4 * components, "only tightly packed views");
        }
        assert!(start + 4 * n <= view.byte_offset.map_or(0, |o| o.0 as usize) + view.byte_length.0 as usize);
        let word = |k: usize| self.bin[start + 4 * k..start + 4 * k + 4].try_into().unwrap();
        match accessor.component_type.as_ref().unwrap().0 {
            json::accessor::ComponentType::F32 => (0..n).map(|k| f64::from(f32::from_le_bytes(word(k)))).collect(),
            json::accessor::ComponentType::U32 => (0..n).map(|k| f64::from(u32::from_le_bytes(word(k)))).collect(),
            other => panic!("{other:?}"),
        }
    }

    /// The positions a viewer shows at `time`: rest plus the weighted targets
    /// of the STEP key at or before `time`.
    fn positions_at(&self, time: f64) -> Vec<DVec2> {
        let primitive = &self.root.meshes[0].primitives[0];
        let position = primitive.attributes[&json::validation::Checked::Valid(json::mesh::Semantic::Positions)];
        let rest = self.read(position.value());
        let sampler = &self.root.animations[0].samplers[0];
        let times = self.read(sampler.input.value());
        let weights = self.read(sampler.output.value());
        let targets = primitive.targets.as_ref().unwrap();
        let key = times.partition_point(|&t| t <= time).max(1) - 1;
        let mut out: Vec<DVec2> = rest.chunks(3).map(|p| DVec2::new(p[0], p[1])).collect();
        for (t, target) in targets.iter().enumerate() {
            let w = weights[key * targets.len() + t];
            if w != 0.0 {
                let d = self.read(target.positions.unwrap().value());
                for (p, d) in out.iter_mut().zip(d.chunks(3)) {
                    *p += w * DVec2::new(d[0], d[1]);
                    assert_eq!(d[2], 0.0);
                }
            }
        }
        out
    }

    fn indices(&self) -> Vec<u32> {
        self.read(self.root.meshes[0].primitives[0].indices.unwrap().value()).iter().map(|&i| i as u32).collect()
    }
}

/// A 3 x 2 grid of squares (12 vertices, 12 triangles) plus one vertex no
/// triangle uses.
fn grid() -> Mesh {
    let mut positions: Vec<DVec2> =
        (0..12).map(|v| DVec2::new(f64::from(v % 4) * 10.0 + 100.0, f64::from(v / 4) * 10.0 - 50.0)).collect();
    positions.push(DVec2::new(500.0, 500.0));
    let mut triangles = Vec::new();
    for r in 0..2 {
        for c in 0..3 {
            let v = r * 4 + c;
            triangles.push([v, v + 1, v + 5]);
            triangles.push([v, v + 5, v + 4]);
        }
    }
    Mesh::new(positions, triangles).unwrap()
}

/// Frame `k`'s positions: a bend growing with `k`, then held for the last frames.
fn frame(mesh: &Mesh, k: usize) -> Vec<DVec2> {
    let s = k.min(5) as f64 * 0.1;
    mesh.positions().iter().map(|p| DVec2::new(p.x + s * (p.y + 50.0).powi(2) / 7.0, p.y - s * p.x.sqrt())).collect()
}

fn fake_png() -> GltfTexture {
    GltfTexture::from_encoded(b"\x89PNG\r\n\x1a\nnot really".to_vec()).unwrap()
}

#[test]
fn untextured_export_replays_the_frames_to_f32_precision() {
    let mesh = grid();
    let fps = 24.0;
    let mut writer = GltfWriter::new(&mesh, fps, &GltfOptions::default()).unwrap();
    let frames: Vec<Vec<DVec2>> = (0..9).map(|k| frame(&mesh, k)).collect();
    for f in &frames {
        writer.add_frame(f).unwrap();
    }
    // Frames 5..8 repeat frame 5.
    assert_eq!((writer.frame_count(), writer.target_count(), writer.gltf_vertex_count()), (9, 6, 12));
    let estimate = writer.estimated_bytes();
    let bytes = writer.finish().unwrap();
    assert!(bytes.len() as u64 <= estimate, "{} > {estimate}", bytes.len());
    let glb = Glb::parse(&bytes);
    let primitive = &glb.root.meshes[0].primitives[0];
    assert_eq!(primitive.attributes.len(), 1, "no TEXCOORD_0 without a texture");
    assert!(glb.root.textures.is_empty() && glb.root.images.is_empty());
    // The unused vertex 12 is left out, the order kept: glTF vertex v is mesh vertex v.
    assert_eq!(glb.indices(), mesh.triangles().iter().flatten().copied().collect::<Vec<_>>());
    let times = glb.read(glb.root.animations[0].samplers[0].input.value());
    for (k, f) in frames.iter().enumerate() {
        assert_eq!(times[k], f64::from((k as f64 / fps) as f32));
        let shown = glb.positions_at(times[k]);
        for (v, p) in shown.iter().enumerate() {
            // f32 rest plus f32 displacement: within a few ulps of the coordinates (~400).
            assert!(p.distance(f[v]) < 1e-4, "frame {k}, vertex {v}: {p} vs {}", f[v]);
        }
    }
    let value = glb.json();
    assert_eq!(value["animations"][0]["samplers"][0]["interpolation"], "STEP");
    assert_eq!(value["materials"][0]["alphaMode"], "OPAQUE");
    assert_eq!(value["materials"][0]["doubleSided"], true);
    assert!(value["materials"][0]["extensions"]["KHR_materials_unlit"].is_object());
    assert_eq!(value["extensionsUsed"][0], "KHR_materials_unlit");
    assert_eq!(value["meshes"][0]["extras"]["targetNames"][5], "frame_0005");
    assert_eq!(value["meshes"][0]["weights"][0], 1.0);
    // The target accessors' bounds are the data's.
    let first = primitive.targets.as_ref().unwrap()[1].positions.unwrap().value();
    let data = glb.read(first);
    let max_x = data.chunks(3).map(|d| d[0]).fold(f64::MIN, f64::max);
    assert_eq!(glb.root.accessors[first].max.as_ref().unwrap()[0].as_f64().unwrap(), max_x);
}

#[test]
fn textured_export_splits_seams_and_flips_v() {
    let mesh = grid();
    // Per-corner coordinates: every triangle of the right column gets its own
    // copy of its corners' coordinates (a seam along x = 120).
    let mut texcoords: Vec<DVec2> =
        (0..13).map(|v| DVec2::new(f64::from(v % 4) / 3.0, f64::from(v / 4) / 2.0)).collect();
    let mut corners: Vec<[u32; 3]> = mesh.triangles().to_vec();
    for (t, tri) in mesh.triangles().iter().enumerate() {
        if t % 6 >= 4 {
            corners[t] = tri.map(|v| {
                texcoords.push(texcoords[v as usize] * 0.5);
                (texcoords.len() - 1) as u32
            });
        }
    }
    let options = GltfOptions::default().with_name("bend").with_base_color([1.0, 0.5, 0.25, 1.0]);
    let mut writer = GltfWriter::textured(&mesh, &texcoords, Some(&corners), fake_png(), 30.0, &options).unwrap();
    let frames: Vec<Vec<DVec2>> = (0..4).map(|k| frame(&mesh, k)).collect();
    for f in &frames {
        writer.add_frame(f).unwrap();
    }
    let glb = Glb::parse(&writer.finish().unwrap());
    let primitive = &glb.root.meshes[0].primitives[0];
    let uv_accessor = primitive.attributes[&json::validation::Checked::Valid(json::mesh::Semantic::TexCoords(0))];
    let uv = glb.read(uv_accessor.value());
    let indices = glb.indices();
    let times = glb.read(glb.root.animations[0].samplers[0].input.value());
    for (k, f) in frames.iter().enumerate() {
        let shown = glb.positions_at(times[k]);
        for (t, (tri, corner)) in mesh.triangles().iter().zip(&corners).enumerate() {
            for c in 0..3 {
                let g = indices[3 * t + c] as usize;
                assert!(shown[g].distance(f[tri[c] as usize]) < 1e-4, "frame {k}, triangle {t}");
                let want = texcoords[corner[c] as usize];
                assert_eq!([uv[2 * g], uv[2 * g + 1]], [f64::from(want.x as f32), f64::from((1.0 - want.y) as f32)]);
            }
        }
    }
    // One glTF vertex per distinct (vertex, texture coordinate) corner.
    let pairs: std::collections::HashSet<(u32, u32)> = mesh
        .triangles()
        .iter()
        .zip(&corners)
        .flat_map(|(tri, corner)| tri.iter().copied().zip(corner.iter().copied()))
        .collect();
    assert_eq!(uv.len() / 2, pairs.len());
    assert!(pairs.len() > 12, "the seam adds vertices");
    let value = glb.json();
    let material = &value["materials"][0];
    assert_eq!(material["alphaMode"], "BLEND");
    assert_eq!(material["pbrMetallicRoughness"]["baseColorTexture"]["index"], 0);
    assert_eq!(material["pbrMetallicRoughness"]["baseColorFactor"][1], 0.5);
    assert_eq!(value["images"][0]["mimeType"], "image/png");
    assert_eq!(value["nodes"][0]["name"], "bend");
    let image_view = &glb.root.buffer_views[glb.root.images[0].buffer_view.unwrap().value()];
    let at = image_view.byte_offset.unwrap().0 as usize;
    assert_eq!(&glb.bin[at..at + image_view.byte_length.0 as usize], fake_png().bytes());
}

#[test]
fn repeated_frames_are_kept_when_asked_and_zero_frames_is_the_rest_mesh() {
    let mesh = grid();
    let options = GltfOptions::default().with_drop_repeated_frames(false);
    let mut writer = GltfWriter::new(&mesh, 10.0, &options).unwrap();
    for k in 0..8 {
        writer.add_frame(&frame(&mesh, k)).unwrap();
    }
    assert_eq!(writer.target_count(), 8);
    Glb::parse(&writer.finish().unwrap());

    // Noise far below f32 precision is a repeat; a real change is not.
    let mut writer = GltfWriter::new(&mesh, 10.0, &GltfOptions::default()).unwrap();
    let f = frame(&mesh, 2);
    writer.add_frame(&f).unwrap();
    writer.add_frame(&f.iter().map(|p| *p + DVec2::splat(1e-9)).collect::<Vec<_>>()).unwrap();
    assert_eq!(writer.target_count(), 1);
    writer.add_frame(&f.iter().map(|p| *p + DVec2::new(0.0, 1e-3)).collect::<Vec<_>>()).unwrap();
    assert_eq!(writer.target_count(), 2);

    let writer = GltfWriter::new(&mesh, 10.0, &GltfOptions::default()).unwrap();
    let glb = Glb::parse(&writer.finish().unwrap());
    assert!(glb.root.animations.is_empty() && glb.root.meshes[0].primitives[0].targets.is_none());
}

#[test]
fn bad_input_is_refused_with_a_typed_error() {
    let mesh = grid();
    let options = GltfOptions::default();
    for fps in [0.0, -1.0, f64::NAN, 1e4] {
        assert!(matches!(GltfWriter::new(&mesh, fps, &options), Err(GltfError::InvalidOption { option: "fps", .. })));
    }
    let bad_color = GltfOptions::default().with_base_color([2.0, 0.0, 0.0, 1.0]);
    assert!(matches!(GltfWriter::new(&mesh, 30.0, &bad_color), Err(GltfError::InvalidOption { .. })));
    let bad_limit = GltfOptions::default().with_max_bytes(1 << 40);
    assert!(matches!(GltfWriter::new(&mesh, 30.0, &bad_limit), Err(GltfError::InvalidOption { .. })));

    let mut writer = GltfWriter::new(&mesh, 30.0, &options).unwrap();
    let short = vec![DVec2::ZERO; 5];
    assert_eq!(writer.add_frame(&short), Err(GltfError::VertexCount { frame: 0, expected: 13, got: 5 }));
    let mut nan = frame(&mesh, 1);
    nan[7].y = f64::NAN;
    assert_eq!(writer.add_frame(&nan), Err(GltfError::NonFinitePosition { frame: Some(0), vertex: 7 }));
    nan[7].y = 1e60;
    assert_eq!(writer.add_frame(&nan), Err(GltfError::NonFinitePosition { frame: Some(0), vertex: 7 }));
    // The unused vertex may be anything: it is not exported.
    let mut unused = frame(&mesh, 1);
    unused[12] = DVec2::new(f64::NAN, 0.0);
    writer.add_frame(&unused).unwrap();
    assert_eq!(writer.frame_count(), 1);

    // The size limit stops the export at the frame that passes it, with a message that says so.
    let small = GltfOptions::default().with_max_bytes(6000);
    let mut writer = GltfWriter::new(&mesh, 30.0, &small).unwrap();
    let error = (0..100).find_map(|k| writer.add_frame(&frame(&mesh, k % 5 + (k / 5) % 2)).err()).unwrap();
    let GltfError::TooLarge { frame: Some(at), limit: 6000, .. } = error else { panic!("{error:?}") };
    assert_eq!(writer.frame_count(), at);
    assert!(error.to_string().contains(&format!("with frame {at}, more than the limit")), "{error}");
    Glb::parse(&writer.finish().unwrap());

    let uv = vec![DVec2::ZERO; 13];
    let textured = |uv: &[DVec2], corners: Option<&[[u32; 3]]>| {
        GltfWriter::textured(&mesh, uv, corners, fake_png(), 30.0, &options).map(|_| ()).unwrap_err()
    };
    assert!(matches!(textured(&uv[..4], None), GltfError::TexcoordCount { expected: 13, got: 4, .. }));
    assert!(matches!(textured(&uv, Some(&[[0, 1, 2]])), GltfError::TexcoordCount { expected: 12, got: 1, .. }));
    let mut corners = mesh.triangles().to_vec();
    corners[3] = [0, 1, 99];
    assert_eq!(textured(&uv, Some(&corners)), GltfError::TexcoordOutOfRange { triangle: 3, index: 99, count: 13 });
    let mut nan_uv = uv.clone();
    nan_uv[2].x = f64::INFINITY;
    assert_eq!(textured(&nan_uv, None), GltfError::NonFiniteTexcoord { index: 2 });
    assert!(matches!(GltfTexture::from_encoded(b"GIF89a".to_vec()), Err(GltfError::Texture { .. })));
    assert_eq!(GltfTexture::from_encoded(vec![0xFF, 0xD8, 0xFF, 0xE0]).unwrap().format(), ImageFormat::Jpeg);
    for e in [error, textured(&uv[..4], None)] {
        assert!(!e.to_string().contains('\n'));
    }
}
