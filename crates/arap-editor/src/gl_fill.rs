//! The mesh's fill drawn by the GPU, in an egui paint callback with its own
//! program and buffers.
//!
//! As an egui mesh, a 100k-vertex fill costs every frame: building 100k
//! vertices (a textured one 300k, one per triangle corner) and 600k
//! indices, egui copying them into its frame's mesh, and uploading it all
//! again (about 4.4 MB, 13 MB textured). Here the indices and texture
//! coordinates go to the GPU once per mesh (a [`FillLayout`]) and a frame
//! uploads only the positions, 8 bytes a vertex.
//!
//! It draws what the egui mesh drew, with egui's colour conventions
//! (colours and textures multiplied in gamma space, alpha premultiplied)
//! and its blending, which egui has set when it calls the callback; only
//! egui's dithering (under half a level of 255) is left out. The starch
//! tint is drawn the same way, by a second [`GlFill`] with a colour per
//! vertex ([`GlFill::tint`]): 4 more bytes a vertex a frame, against a
//! 100k-vertex egui mesh built and uploaded whole. Where the GL
//! context cannot run it (a shader that does not compile, no vertex array
//! objects), [`GlFill::failed`] turns true and the app draws the egui mesh
//! again.

// glow's calls are `unsafe` because GL objects are raw handles: they are
// sound while each handle is used only with the context that made it. All
// of them are made and used here (and deleted when making the others
// fails) with the context egui's painter hands the callback, the one
// current while it paints.
#![allow(unsafe_code)]

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use eframe::egui::{self, Color32, Pos2, Rect, TextureId};
use eframe::egui_glow::{self, ShaderVersion, glow, glow::HasContext as _};

/// What the GPU keeps of a mesh's fill: its triangles and texture
/// coordinates, one vertex per distinct (mesh vertex, texture point) pair so
/// that seams in the texture keep their two sides.
#[derive(Debug)]
pub(crate) struct FillLayout {
    /// Tells layouts apart (the GPU's copy is of one of them).
    id: u64,
    /// The mesh vertex each GPU vertex is at; empty: GPU vertex `i` is
    /// mesh vertex `i`.
    sources: Vec<u32>,
    /// The texture point of each GPU vertex, empty for a flat fill.
    uvs: Vec<[f32; 2]>,
    /// Three GPU vertices per triangle.
    indices: Vec<u32>,
    /// How many mesh vertices the positions must have.
    vertex_count: usize,
}

static NEXT_LAYOUT: AtomicU64 = AtomicU64::new(1);

impl FillLayout {
    /// A fill of one colour over `triangles` (indices below `vertex_count`).
    pub fn flat(triangles: &[[u32; 3]], vertex_count: usize) -> Self {
        Self {
            id: NEXT_LAYOUT.fetch_add(1, Ordering::Relaxed),
            sources: Vec::new(),
            uvs: Vec::new(),
            indices: triangles.iter().flatten().copied().collect(),
            vertex_count,
        }
    }

    /// A textured fill: `corner_uvs` holds the texture point of each corner
    /// of each triangle.
    pub fn textured(triangles: &[[u32; 3]], corner_uvs: &[[Pos2; 3]], vertex_count: usize) -> Self {
        let mut index_of: HashMap<(u32, [u32; 2]), u32> = HashMap::with_capacity(vertex_count + vertex_count / 8);
        let (mut sources, mut uvs) = (Vec::with_capacity(vertex_count), Vec::with_capacity(vertex_count));
        let mut indices = Vec::with_capacity(3 * triangles.len());
        for (tri, corners) in triangles.iter().zip(corner_uvs) {
            for (&v, uv) in tri.iter().zip(corners) {
                let key = (v, [uv.x.to_bits(), uv.y.to_bits()]);
                let index = *index_of.entry(key).or_insert_with(|| {
                    sources.push(v);
                    uvs.push([uv.x, uv.y]);
                    (sources.len() - 1) as u32
                });
                indices.push(index);
            }
        }
        Self { id: NEXT_LAYOUT.fetch_add(1, Ordering::Relaxed), sources, uvs, indices, vertex_count }
    }

    /// Whether the layout has texture points (else it is [`FillLayout::flat`]).
    pub fn textured_layout(&self) -> bool {
        !self.uvs.is_empty()
    }

    /// The GPU vertices' positions for the mesh vertices at `screen`;
    /// `None` (nothing to draw) when `screen` is not of this mesh.
    fn gather(&self, screen: &[Pos2]) -> Option<Vec<[f32; 2]>> {
        self.per_gpu_vertex(screen, |p| [p.x, p.y])
    }

    /// `value(per_vertex[v])` for each GPU vertex, `v` its mesh vertex;
    /// `None` when `per_vertex` is not one per mesh vertex.
    fn per_gpu_vertex<T: Copy, U>(&self, per_vertex: &[T], value: impl Fn(T) -> U) -> Option<Vec<U>> {
        if per_vertex.len() != self.vertex_count {
            return None;
        }
        Some(if self.sources.is_empty() {
            per_vertex.iter().map(|&x| value(x)).collect()
        } else {
            self.sources.iter().map(|&v| value(per_vertex[v as usize])).collect()
        })
    }
}

/// One frame's fill: a layout, its positions (screen points) and how it is
/// coloured.
struct FillFrame {
    layout: Arc<FillLayout>,
    positions: Vec<[f32; 2]>,
    /// The texture (for a textured layout), multiplied by `colour`.
    texture: Option<TextureId>,
    colour: Color32,
    /// A colour per GPU vertex (premultiplied, gamma), multiplied in too.
    vertex_colours: Option<Vec<[u8; 4]>>,
}

/// The GPU fill: its GL objects once made, shared with the paint callbacks.
#[derive(Clone, Default)]
pub(crate) struct GlFill {
    gpu: Arc<Mutex<Option<Gpu>>>,
    /// Why it could not run, once it tried and failed.
    failure: Arc<Mutex<Option<String>>>,
}

impl std::fmt::Debug for GlFill {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe())
    }
}

impl GlFill {
    /// Whether the GPU fill could not run here (the egui mesh is drawn then).
    pub fn failed(&self) -> bool {
        self.failure.lock().unwrap_or_else(PoisonError::into_inner).is_some()
    }

    /// How the fill is drawn, for the automation snapshot: `"gpu"` once the
    /// GPU has drawn it, `"egui"` before that or without a GL painter, and
    /// `"egui: <why>"` when the GPU fill failed.
    pub fn describe(&self) -> String {
        if let Some(why) = self.failure.lock().unwrap_or_else(PoisonError::into_inner).as_ref() {
            return format!("egui: {why}");
        }
        let made = self.gpu.lock().unwrap_or_else(PoisonError::into_inner).is_some();
        if made { "gpu" } else { "egui" }.to_string()
    }

    /// The paint callback that draws `layout` at the mesh positions `screen`
    /// (screen points) in `canvas`, with `texture` (unless `None`) times
    /// `colour`; `None` when `screen` is not of the layout's mesh.
    pub fn shape(
        &self,
        canvas: Rect,
        layout: &Arc<FillLayout>,
        screen: &[Pos2],
        texture: Option<TextureId>,
        colour: Color32,
    ) -> Option<egui::Shape> {
        let positions = layout.gather(screen)?;
        let texture = texture.filter(|_| layout.textured_layout());
        Some(
            self.callback(
                canvas,
                FillFrame { layout: layout.clone(), positions, texture, colour, vertex_colours: None },
            ),
        )
    }

    /// The paint callback that draws `layout` at the mesh positions `screen`
    /// in `canvas` in a colour per mesh vertex, `colour(values[v])` (as
    /// egui's vertices take colours), computed once per GPU vertex; `None`
    /// when `screen` or `values` is not of the layout's mesh.
    pub fn tint<T: Copy>(
        &self,
        canvas: Rect,
        layout: &Arc<FillLayout>,
        screen: &[Pos2],
        values: &[T],
        colour: impl Fn(T) -> Color32,
    ) -> Option<egui::Shape> {
        let positions = layout.gather(screen)?;
        let vertex_colours = Some(layout.per_gpu_vertex(values, |v| colour(v).to_array())?);
        let frame =
            FillFrame { layout: layout.clone(), positions, texture: None, colour: Color32::WHITE, vertex_colours };
        Some(self.callback(canvas, frame))
    }

    fn callback(&self, canvas: Rect, frame: FillFrame) -> egui::Shape {
        let (gpu, failure) = (self.gpu.clone(), self.failure.clone());
        let callback = egui_glow::CallbackFn::new(move |info, painter| {
            let mut gpu = gpu.lock().unwrap_or_else(PoisonError::into_inner);
            if gpu.is_none() {
                let mut failure = failure.lock().unwrap_or_else(PoisonError::into_inner);
                if failure.is_some() {
                    return;
                }
                match Gpu::new(painter.gl()) {
                    Ok(made) => *gpu = Some(made),
                    Err(e) => {
                        *failure = Some(e);
                        return;
                    }
                }
            }
            if let Some(gpu) = gpu.as_mut() {
                gpu.paint(painter, &info, &frame);
            }
        });
        egui::Shape::Callback(egui::PaintCallback { rect: canvas, callback: Arc::new(callback) })
    }
}

/// The program, its uniforms and the buffers.
struct Gpu {
    program: glow::Program,
    vao: glow::VertexArray,
    positions: glow::Buffer,
    uvs: glow::Buffer,
    colours: glow::Buffer,
    indices: glow::Buffer,
    u_origin: glow::UniformLocation,
    u_size: glow::UniformLocation,
    u_colour: glow::UniformLocation,
    u_textured: glow::UniformLocation,
    u_sampler: glow::UniformLocation,
    a_pos: u32,
    a_tc: u32,
    a_colour: u32,
    /// The layout whose indices and texture points are in the buffers.
    uploaded: Option<(u64, i32)>,
}

const VERTEX_SHADER: &str = r"
uniform vec2 u_origin;
uniform vec2 u_size;
I vec2 a_pos;
I vec2 a_tc;
I vec4 a_colour;
O vec2 v_tc;
O vec4 v_colour;
void main() {
    vec2 p = (a_pos - u_origin) / u_size;
    gl_Position = vec4(2.0 * p.x - 1.0, 1.0 - 2.0 * p.y, 0.0, 1.0);
    v_tc = a_tc;
    v_colour = a_colour;
}
";

// As egui_glow's: the colours (premultiplied, gamma) times the texture
// (premultiplied, gamma), no conversion. Without per-vertex colours
// `a_colour` is held at white.
const FRAGMENT_SHADER: &str = r"
uniform sampler2D u_sampler;
uniform vec4 u_colour;
uniform float u_textured;
I vec2 v_tc;
I vec4 v_colour;
void main() {
    vec4 texel = u_textured > 0.5 ? TEXTURE(u_sampler, v_tc) : vec4(1.0);
    FRAG_COLOUR = u_colour * v_colour * texel;
}
";

/// The declarations that make the shaders above GLSL of `version`.
fn shader_prelude(version: ShaderVersion, vertex: bool) -> String {
    let mut s = String::from(version.version_declaration());
    s.push('\n');
    s.push_str("#ifdef GL_ES\nprecision highp float;\n#endif\n");
    if version.is_new_shader_interface() {
        s.push_str(if vertex { "#define I in\n#define O out\n" } else { "#define I in\nout vec4 f_colour;\n" });
        s.push_str("#define TEXTURE texture\n#define FRAG_COLOUR f_colour\n");
    } else {
        s.push_str(if vertex { "#define I attribute\n#define O varying\n" } else { "#define I varying\n" });
        s.push_str("#define TEXTURE texture2D\n#define FRAG_COLOUR gl_FragColor\n");
    }
    s
}

impl Gpu {
    fn new(gl: &glow::Context) -> Result<Self, String> {
        let version = ShaderVersion::get(gl);
        // SAFETY: see the module's note; every object made here is deleted
        // again when a later step fails.
        unsafe {
            let program = gl.create_program()?;
            let mut shaders = Vec::new();
            for (kind, source, vertex) in
                [(glow::VERTEX_SHADER, VERTEX_SHADER, true), (glow::FRAGMENT_SHADER, FRAGMENT_SHADER, false)]
            {
                let shader = gl.create_shader(kind)?;
                gl.shader_source(shader, &format!("{}{source}", shader_prelude(version, vertex)));
                gl.compile_shader(shader);
                if !gl.get_shader_compile_status(shader) {
                    let log = gl.get_shader_info_log(shader);
                    gl.delete_shader(shader);
                    gl.delete_program(program);
                    return Err(format!("shader: {log}"));
                }
                gl.attach_shader(program, shader);
                shaders.push(shader);
            }
            gl.link_program(program);
            for shader in shaders {
                gl.detach_shader(program, shader);
                gl.delete_shader(shader);
            }
            if !gl.get_program_link_status(program) {
                let log = gl.get_program_info_log(program);
                gl.delete_program(program);
                return Err(format!("link: {log}"));
            }
            let ([u_origin, u_size, u_colour, u_textured, u_sampler], [a_pos, a_tc, a_colour]) =
                match locations(gl, program) {
                    Ok(found) => found,
                    Err(e) => {
                        gl.delete_program(program);
                        return Err(e);
                    }
                };
            let vao = match gl.create_vertex_array() {
                Ok(vao) => vao,
                Err(e) => {
                    gl.delete_program(program);
                    return Err(format!("no vertex array objects: {e}"));
                }
            };
            let buffers = [gl.create_buffer(), gl.create_buffer(), gl.create_buffer(), gl.create_buffer()];
            let [Ok(positions), Ok(uvs), Ok(colours), Ok(indices)] = buffers else {
                for buffer in buffers.into_iter().flatten() {
                    gl.delete_buffer(buffer);
                }
                gl.delete_vertex_array(vao);
                gl.delete_program(program);
                return Err("cannot make buffers".into());
            };
            Ok(Self {
                program,
                vao,
                positions,
                uvs,
                colours,
                indices,
                u_origin,
                u_size,
                u_colour,
                u_textured,
                u_sampler,
                a_pos,
                a_tc,
                a_colour,
                uploaded: None,
            })
        }
    }

    fn paint(&mut self, painter: &egui_glow::Painter, info: &egui::PaintCallbackInfo, frame: &FillFrame) {
        let gl = painter.gl();
        let texture = frame.texture.map(|id| painter.texture(id));
        if texture == Some(None) {
            // Not uploaded (as egui's painter, draw nothing then).
            return;
        }
        let texture = texture.flatten();
        let layout = &frame.layout;
        // egui has set the viewport to the callback's rectangle, the scissor
        // to its clip rectangle and its blending (premultiplied alpha).
        // SAFETY: see the module's note.
        unsafe {
            gl.use_program(Some(self.program));
            gl.bind_vertex_array(Some(self.vao));
            if self.uploaded.is_none_or(|(id, _)| id != layout.id) {
                gl.bind_buffer(glow::ELEMENT_ARRAY_BUFFER, Some(self.indices));
                gl.buffer_data_u8_slice(glow::ELEMENT_ARRAY_BUFFER, as_bytes_u32(&layout.indices), glow::STATIC_DRAW);
                gl.bind_buffer(glow::ARRAY_BUFFER, Some(self.uvs));
                gl.buffer_data_u8_slice(glow::ARRAY_BUFFER, as_bytes_f32(&layout.uvs), glow::STATIC_DRAW);
                let count = i32::try_from(layout.indices.len()).unwrap_or(i32::MAX);
                self.uploaded = Some((layout.id, count));
            }
            gl.bind_buffer(glow::ELEMENT_ARRAY_BUFFER, Some(self.indices));
            gl.bind_buffer(glow::ARRAY_BUFFER, Some(self.positions));
            gl.buffer_data_u8_slice(glow::ARRAY_BUFFER, as_bytes_f32(&frame.positions), glow::STREAM_DRAW);
            gl.enable_vertex_attrib_array(self.a_pos);
            gl.vertex_attrib_pointer_f32(self.a_pos, 2, glow::FLOAT, false, 8, 0);
            // `texture` is only given for a textured layout (`GlFill::shape`).
            let textured = texture.is_some();
            if textured {
                gl.bind_buffer(glow::ARRAY_BUFFER, Some(self.uvs));
                gl.enable_vertex_attrib_array(self.a_tc);
                gl.vertex_attrib_pointer_f32(self.a_tc, 2, glow::FLOAT, false, 8, 0);
                gl.active_texture(glow::TEXTURE0);
                gl.bind_texture(glow::TEXTURE_2D, texture);
            } else {
                gl.disable_vertex_attrib_array(self.a_tc);
                gl.vertex_attrib_2_f32(self.a_tc, 0.0, 0.0);
            }
            match &frame.vertex_colours {
                Some(colours) => {
                    gl.bind_buffer(glow::ARRAY_BUFFER, Some(self.colours));
                    gl.buffer_data_u8_slice(glow::ARRAY_BUFFER, bytemuck::cast_slice(colours), glow::STREAM_DRAW);
                    gl.enable_vertex_attrib_array(self.a_colour);
                    gl.vertex_attrib_pointer_f32(self.a_colour, 4, glow::UNSIGNED_BYTE, true, 4, 0);
                }
                None => {
                    gl.disable_vertex_attrib_array(self.a_colour);
                    gl.vertex_attrib_4_f32(self.a_colour, 1.0, 1.0, 1.0, 1.0);
                }
            }
            let rect = info.viewport;
            gl.uniform_2_f32(Some(&self.u_origin), rect.min.x, rect.min.y);
            gl.uniform_2_f32(Some(&self.u_size), rect.width().max(1.0), rect.height().max(1.0));
            let c = frame.colour.to_array().map(|v| f32::from(v) / 255.0);
            gl.uniform_4_f32(Some(&self.u_colour), c[0], c[1], c[2], c[3]);
            gl.uniform_1_f32(Some(&self.u_textured), if textured { 1.0 } else { 0.0 });
            gl.uniform_1_i32(Some(&self.u_sampler), 0);
            let count = self.uploaded.map_or(0, |(_, count)| count);
            gl.draw_elements(glow::TRIANGLES, count, glow::UNSIGNED_INT, 0);
            gl.bind_vertex_array(None);
        }
    }
}

/// The program's uniforms (`u_origin`, `u_size`, `u_colour`, `u_textured`,
/// `u_sampler`) and attributes (`a_pos`, `a_tc`, `a_colour`).
fn locations(gl: &glow::Context, program: glow::Program) -> Result<([glow::UniformLocation; 5], [u32; 3]), String> {
    // SAFETY: see the module's note.
    unsafe {
        let uniform = |name: &str| gl.get_uniform_location(program, name).ok_or(format!("no uniform {name}"));
        let attribute = |name: &str| gl.get_attrib_location(program, name).ok_or(format!("no attribute {name}"));
        Ok((
            [
                uniform("u_origin")?,
                uniform("u_size")?,
                uniform("u_colour")?,
                uniform("u_textured")?,
                uniform("u_sampler")?,
            ],
            [attribute("a_pos")?, attribute("a_tc")?, attribute("a_colour")?],
        ))
    }
}

fn as_bytes_f32(values: &[[f32; 2]]) -> &[u8] {
    bytemuck::cast_slice(values)
}

fn as_bytes_u32(values: &[u32]) -> &[u8] {
    bytemuck::cast_slice(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each triangle corner of `layout` is the mesh vertex and texture
    /// point it was made from.
    fn check_corners(layout: &FillLayout, triangles: &[[u32; 3]], corner_uvs: &[[Pos2; 3]]) {
        assert_eq!(layout.indices.len(), 3 * triangles.len());
        for (t, (tri, uvs)) in triangles.iter().zip(corner_uvs).enumerate() {
            for k in 0..3 {
                let gpu = layout.indices[3 * t + k] as usize;
                assert_eq!(layout.sources[gpu], tri[k]);
                assert_eq!(layout.uvs[gpu], [uvs[k].x, uvs[k].y]);
            }
        }
    }

    #[test]
    fn a_textured_layout_keeps_one_vertex_per_texture_point_of_a_vertex() {
        // Two triangles on the edge 1-2; vertex 2's texture point differs
        // between them (a seam), vertex 1's does not.
        let triangles = [[0, 1, 2], [2, 1, 3]];
        let p = |x, y| Pos2::new(x, y);
        let corner_uvs = [[p(0.0, 0.0), p(1.0, 0.0), p(0.0, 1.0)], [p(0.5, 0.5), p(1.0, 0.0), p(1.0, 1.0)]];
        let layout = FillLayout::textured(&triangles, &corner_uvs, 4);
        assert_eq!(layout.sources.len(), 5, "vertex 2 twice, the others once");
        check_corners(&layout, &triangles, &corner_uvs);
        let screen = [p(10.0, 20.0), p(30.0, 20.0), p(10.0, 40.0), p(30.0, 40.0)];
        let positions = layout.gather(&screen).unwrap();
        for (gpu, &v) in layout.sources.iter().enumerate() {
            assert_eq!(positions[gpu], [screen[v as usize].x, screen[v as usize].y]);
        }
        assert!(layout.gather(&screen[..3]).is_none(), "positions of another mesh");
        let colours = [Color32::RED, Color32::GREEN, Color32::BLUE, Color32::WHITE];
        let per_gpu = layout.per_gpu_vertex(&colours, |c| c.to_array()).unwrap();
        for (gpu, &v) in layout.sources.iter().enumerate() {
            assert_eq!(per_gpu[gpu], colours[v as usize].to_array());
        }
        assert!(layout.per_gpu_vertex(&colours[..2], |c| c).is_none(), "colours of another mesh");
    }

    #[test]
    fn the_characters_layout_draws_each_corner_as_the_egui_mesh_does() {
        let model = crate::model::default_character().unwrap();
        let (triangles, uvs) = (model.deformer.mesh().triangles(), model.corner_uvs.as_ref().unwrap());
        let vertices = model.deformer.mesh().vertex_count();
        let layout = FillLayout::textured(triangles, uvs, vertices);
        check_corners(&layout, triangles, uvs);
        // Far fewer GPU vertices than the egui mesh's three per triangle.
        assert!(layout.sources.len() < vertices + vertices / 4, "{} for {vertices}", layout.sources.len());

        let flat = FillLayout::flat(triangles, vertices);
        assert_eq!(flat.indices, triangles.iter().flatten().copied().collect::<Vec<_>>());
        let screen: Vec<Pos2> =
            model.deformer.mesh().positions().iter().map(|p| Pos2::new(p.x as f32, p.y as f32)).collect();
        let positions = flat.gather(&screen).unwrap();
        assert_eq!(positions.len(), vertices);
        assert_ne!(flat.id, layout.id);
    }
}
