//! The glTF JSON document (with `gltf-json`) and the GLB container around it.

use std::collections::BTreeMap;

use gltf_json as json;
use json::validation::Checked::Valid;
use json::validation::USize64;
use serde_json::value::RawValue;

use super::{GltfError, GltfWriter};

/// GLB header and chunk types (glTF 2.0, section "Binary glTF Layout").
const GLB_MAGIC: &[u8; 4] = b"glTF";
const GLB_VERSION: u32 = 2;
const CHUNK_JSON: &[u8; 4] = b"JSON";
const CHUNK_BIN: &[u8; 4] = b"BIN\0";

/// The binary chunk as it is filled: every view starts 4-byte aligned.
struct Binary {
    bytes: Vec<u8>,
    views: Vec<json::buffer::View>,
}

impl Binary {
    /// Appends `data` as a new buffer view.
    fn view(&mut self, data: &[u8], target: Option<json::buffer::Target>) -> json::Index<json::buffer::View> {
        self.view_with(target, |bytes| bytes.extend_from_slice(data))
    }

    /// Appends what `fill` writes as a new buffer view.
    fn view_with(
        &mut self,
        target: Option<json::buffer::Target>,
        fill: impl FnOnce(&mut Vec<u8>),
    ) -> json::Index<json::buffer::View> {
        let offset = self.bytes.len();
        fill(&mut self.bytes);
        let length = self.bytes.len() - offset;
        self.bytes.resize(self.bytes.len().next_multiple_of(4), 0);
        json::Index::push(
            &mut self.views,
            json::buffer::View {
                buffer: json::Index::new(0),
                byte_length: USize64::from(length),
                byte_offset: Some(USize64::from(offset)),
                byte_stride: None,
                name: None,
                target: target.map(Valid),
                extensions: None,
                extras: Default::default(),
            },
        )
    }
}

fn f32_bytes<const N: usize>(values: &[[f32; N]]) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(4 * N * values.len());
    extend_f32(&mut bytes, values.iter().flatten().copied());
    bytes
}

fn extend_f32(bytes: &mut Vec<u8>, values: impl Iterator<Item = f32>) {
    for x in values {
        bytes.extend_from_slice(&x.to_le_bytes());
    }
}

/// Component-wise minimum and maximum, as the JSON arrays accessors carry.
fn bounds<const N: usize>(values: &[[f32; N]]) -> (serde_json::Value, serde_json::Value) {
    let mut min = [f32::INFINITY; N];
    let mut max = [f32::NEG_INFINITY; N];
    for v in values {
        for k in 0..N {
            min[k] = min[k].min(v[k]);
            max[k] = max[k].max(v[k]);
        }
    }
    if values.is_empty() {
        (min, max) = ([0.0; N], [0.0; N]);
    }
    (serde_json::json!(min.to_vec()), serde_json::json!(max.to_vec()))
}

/// A float accessor of `count` elements of `kind` over a view.
fn accessor(
    view: json::Index<json::buffer::View>,
    byte_offset: usize,
    count: usize,
    kind: json::accessor::Type,
    bounds: Option<(serde_json::Value, serde_json::Value)>,
) -> json::Accessor {
    let (min, max) = bounds.unzip();
    json::Accessor {
        buffer_view: Some(view),
        byte_offset: (byte_offset > 0).then(|| USize64::from(byte_offset)),
        count: USize64::from(count),
        component_type: Valid(json::accessor::GenericComponentType(json::accessor::ComponentType::F32)),
        extensions: None,
        extras: Default::default(),
        type_: Valid(kind),
        min,
        max,
        name: None,
        normalized: false,
        sparse: None,
    }
}

/// The whole `.glb` of a writer (see the module docs of `io::gltf` for the layout).
pub(super) fn write_glb(mut writer: GltfWriter) -> Result<Vec<u8>, GltfError> {
    use json::accessor::Type;
    use json::buffer::Target;

    let json_error = |e: serde_json::Error| GltfError::Json { message: e.to_string() };
    let name = Some(writer.options.name.clone());
    let mut root = json::Root {
        asset: json::Asset { generator: Some(format!("arap {}", env!("CARGO_PKG_VERSION"))), ..Default::default() },
        ..Default::default()
    };
    let mut binary = Binary { bytes: Vec::with_capacity(writer.estimated_bytes() as usize), views: Vec::new() };

    // Indices.
    let index_bytes: Vec<u8> = writer.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
    let view = binary.view(&index_bytes, Some(Target::ElementArrayBuffer));
    let mut indices = accessor(view, 0, writer.indices.len(), Type::Scalar, None);
    indices.component_type = Valid(json::accessor::GenericComponentType(json::accessor::ComponentType::U32));
    let indices = root.push(indices);

    // Rest positions and texture coordinates.
    let mut attributes = BTreeMap::new();
    let view = binary.view(&f32_bytes(&writer.rest), Some(Target::ArrayBuffer));
    let positions = root.push(accessor(view, 0, writer.rest.len(), Type::Vec3, Some(bounds(&writer.rest))));
    attributes.insert(Valid(json::mesh::Semantic::Positions), positions);
    if let Some((uv, _)) = &writer.texturing {
        let view = binary.view(&f32_bytes(uv), Some(Target::ArrayBuffer));
        let texcoords = root.push(accessor(view, 0, uv.len(), Type::Vec2, None));
        attributes.insert(Valid(json::mesh::Semantic::TexCoords(0)), texcoords);
    }

    // Morph targets, back to back in one view (each freed once copied).
    let targets = writer.targets.len();
    let target_names: Vec<String> = writer.targets.iter().map(|(_, frame)| format!("frame_{frame:04}")).collect();
    let mut morph_targets = Vec::with_capacity(targets);
    if targets > 0 {
        let stride = 12 * writer.rest.len();
        let mut target_bounds = Vec::with_capacity(targets);
        let view = binary.view_with(Some(Target::ArrayBuffer), |bytes| {
            for (displacement, _) in writer.targets.drain(..) {
                target_bounds.push(bounds(&displacement));
                extend_f32(bytes, displacement.iter().flatten().copied());
            }
        });
        // Several accessors share this view, so glTF asks for its stride
        // (tightly packed VEC3 of f32).
        binary.views[view.value()].byte_stride = Some(json::buffer::Stride(12));
        for (t, b) in target_bounds.into_iter().enumerate() {
            let a = root.push(accessor(view, t * stride, writer.rest.len(), Type::Vec3, Some(b)));
            morph_targets.push(json::mesh::MorphTarget { positions: Some(a), normals: None, tangents: None });
        }
    }

    // Material, with the texture when there is one.
    let mut material = json::Material {
        alpha_mode: Valid(json::material::AlphaMode::Opaque),
        double_sided: true,
        name: name.clone(),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(writer.options.base_color),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(1.0),
            ..Default::default()
        },
        // The other fields of this extension struct exist only under other
        // `gltf-json` features, which a dependent crate may turn on.
        #[allow(clippy::needless_update)]
        extensions: Some(json::extensions::material::Material {
            unlit: Some(json::extensions::material::Unlit {}),
            ..Default::default()
        }),
        ..Default::default()
    };
    if writer.options.base_color[3] < 1.0 {
        material.alpha_mode = Valid(json::material::AlphaMode::Blend);
    }
    if let Some((_, texture)) = &writer.texturing {
        let view = binary.view(texture.bytes(), None);
        let image = root.push(json::Image {
            buffer_view: Some(view),
            mime_type: Some(json::image::MimeType(texture.format().mime_type().into())),
            name: name.clone(),
            uri: None,
            extensions: None,
            extras: Default::default(),
        });
        let sampler = root.push(json::texture::Sampler {
            mag_filter: Some(Valid(json::texture::MagFilter::Linear)),
            min_filter: Some(Valid(json::texture::MinFilter::LinearMipmapLinear)),
            wrap_s: Valid(json::texture::WrappingMode::ClampToEdge),
            wrap_t: Valid(json::texture::WrappingMode::ClampToEdge),
            ..Default::default()
        });
        let texture = root.push(json::Texture {
            name: name.clone(),
            sampler: Some(sampler),
            source: image,
            extensions: None,
            extras: Default::default(),
        });
        material.pbr_metallic_roughness.base_color_texture =
            Some(json::texture::Info { index: texture, tex_coord: 0, extensions: None, extras: Default::default() });
        material.alpha_mode = Valid(json::material::AlphaMode::Blend);
    }
    let material = root.push(material);
    root.extensions_used.push("KHR_materials_unlit".into());

    // Frame 0's weights as the mesh's own, for viewers that do not play the animation.
    let one_hot = |target: u32| {
        let mut w = vec![0.0_f32; targets];
        w[target as usize] = 1.0;
        w
    };
    let extras = if targets > 0 {
        Some(
            RawValue::from_string(serde_json::json!({ "targetNames": target_names }).to_string())
                .map_err(json_error)?,
        )
    } else {
        None
    };
    let mesh = root.push(json::Mesh {
        extensions: None,
        extras,
        name: name.clone(),
        primitives: vec![json::mesh::Primitive {
            attributes,
            extensions: None,
            extras: Default::default(),
            indices: Some(indices),
            material: Some(material),
            mode: Valid(json::mesh::Mode::Triangles),
            targets: (targets > 0).then_some(morph_targets),
        }],
        weights: writer.frame_target.first().map(|&t| one_hot(t)),
    });
    let node = root.push(json::Node { mesh: Some(mesh), name: name.clone(), ..Default::default() });
    let scene =
        root.push(json::Scene { extensions: None, extras: Default::default(), name: name.clone(), nodes: vec![node] });
    root.scene = Some(scene);

    // The animation: a STEP key per frame with one-hot weights.
    let frames = writer.frame_target.len();
    if frames > 0 {
        let times: Vec<[f32; 1]> = (0..frames).map(|k| [(k as f64 / writer.fps) as f32]).collect();
        let view = binary.view(&f32_bytes(&times), None);
        let input = root.push(accessor(view, 0, frames, Type::Scalar, Some(bounds(&times))));
        let view = binary.view_with(None, |bytes| {
            for &t in &writer.frame_target {
                extend_f32(bytes, (0..targets).map(|k| if k == t as usize { 1.0 } else { 0.0 }));
            }
        });
        let output = root.push(accessor(view, 0, frames * targets, Type::Scalar, None));
        let mut animation = json::Animation {
            extensions: None,
            extras: Default::default(),
            channels: Vec::new(),
            name: name.clone(),
            samplers: Vec::new(),
        };
        let sampler = json::Index::push(
            &mut animation.samplers,
            json::animation::Sampler {
                extensions: None,
                extras: Default::default(),
                input,
                interpolation: Valid(json::animation::Interpolation::Step),
                output,
            },
        );
        animation.channels.push(json::animation::Channel {
            sampler,
            target: json::animation::Target {
                extensions: None,
                extras: Default::default(),
                node,
                path: Valid(json::animation::Property::MorphTargetWeights),
            },
            extensions: None,
            extras: Default::default(),
        });
        root.push(animation);
    }

    root.buffer_views = binary.views;
    root.push(json::Buffer {
        byte_length: USize64::from(binary.bytes.len()),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    let mut json_chunk = root.to_vec().map_err(json_error)?;
    json_chunk.resize(json_chunk.len().next_multiple_of(4), b' ');
    Ok(glb(&json_chunk, binary.bytes))
}

/// The GLB container: 12-byte header, then the JSON and BIN chunks (each
/// with its length and type), both already padded to 4 bytes.
fn glb(json_chunk: &[u8], bin_chunk: Vec<u8>) -> Vec<u8> {
    let total = 12 + 8 + json_chunk.len() + 8 + bin_chunk.len();
    let mut out = Vec::with_capacity(total);
    let u32_le = |n: usize| (n as u32).to_le_bytes();
    out.extend_from_slice(GLB_MAGIC);
    out.extend_from_slice(&GLB_VERSION.to_le_bytes());
    out.extend_from_slice(&u32_le(total));
    out.extend_from_slice(&u32_le(json_chunk.len()));
    out.extend_from_slice(CHUNK_JSON);
    out.extend_from_slice(json_chunk);
    out.extend_from_slice(&u32_le(bin_chunk.len()));
    out.extend_from_slice(CHUNK_BIN);
    out.extend_from_slice(&bin_chunk);
    out
}
