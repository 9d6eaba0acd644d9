//! The JavaScript API of the solver: `Deformer` and friends, for any web page
//! or Node script (see `docs/formats.md` and the package README written by
//! `cargo xtask pkg`).
//!
//! Every failure is a thrown JavaScript `Error` whose message is the Rust
//! error's text; no input makes Rust panic. Positions are interleaved
//! `x0, y0, x1, y1, ...` in `Float64Array`s; triangles `a, b, c, ...` in a
//! `Uint32Array`.

use arap::io::handles::parse_handles_file;
use arap::io::obj::read_obj;
use arap::{DVec2, DeformMode, DeformOptions, Handle, Mesh, OverlapPin, Pin, PinKind, PinTarget, StarchPin};
use wasm_bindgen::prelude::*;

use crate::js::to_js;

/// Interleaved coordinates to points.
fn points(values: &[f64], what: &str) -> Result<Vec<DVec2>, JsError> {
    interleaved_points(values, what).map_err(|e| JsError::new(&e))
}

/// [`points`], its error a message.
fn interleaved_points(values: &[f64], what: &str) -> Result<Vec<DVec2>, String> {
    if !values.len().is_multiple_of(2) {
        return Err(format!("{what} must hold x, y pairs, but has odd length {}", values.len()));
    }
    Ok(values.chunks_exact(2).map(|p| DVec2::new(p[0], p[1])).collect())
}

/// A mesh from flat arrays: `positions` as x, y pairs, `triangles` as
/// index triples (what the JavaScript API and the refactor worker take).
///
/// # Errors
/// A message for odd arrays and for what [`Mesh::new`] refuses.
pub(crate) fn mesh_from_arrays(positions: &[f64], triangles: &[u32]) -> Result<Mesh, String> {
    let positions = interleaved_points(positions, "positions")?;
    if !triangles.len().is_multiple_of(3) {
        return Err(format!(
            "triangles must hold a, b, c triples, but its length {} is not a multiple of 3",
            triangles.len()
        ));
    }
    let triangles: Vec<[u32; 3]> = triangles.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
    Mesh::new(positions, triangles).map_err(|e| e.to_string())
}

fn write_points(points: &[DVec2], out: &mut [f64]) {
    for (o, p) in out.chunks_exact_mut(2).zip(points) {
        o[0] = p.x;
        o[1] = p.y;
    }
}

/// An as-rigid-as-possible deformer for one mesh.
///
/// ```js
/// const d = new Deformer(positions, triangles);   // Float64Array, Uint32Array
/// d.setHandles(new Uint32Array([0, 17]));        // pins on vertices 0 and 17
/// const out = d.solve(new Float64Array([0, 0, 3, 2])); // one x, y per handle
/// d.free();
/// ```
#[wasm_bindgen]
#[derive(Debug)]
pub struct Deformer {
    inner: arap::Deformer,
    /// The targets given by `setHandlesJson`, or the handles' rest positions.
    targets: Vec<DVec2>,
    /// The same with rotations and scales (`setHandlesJson`, `solvePinsInto`).
    pin_targets: Vec<PinTarget>,
    /// The per-vertex depth of the overlap pins (`setHandlesJson`,
    /// `setOverlap`); empty without them.
    depth: Vec<f64>,
    scratch: Vec<DVec2>,
}

#[wasm_bindgen]
impl Deformer {
    /// Builds a deformer from interleaved vertex positions and triangle
    /// indices (0-based). Precomputes everything that depends on the mesh.
    ///
    /// # Errors
    /// An `Error` for a bad mesh: odd or empty arrays, NaN or infinite
    /// coordinates, out-of-range indices, degenerate or duplicate triangles,
    /// non-manifold edges, more than the size limits.
    #[wasm_bindgen(constructor)]
    pub fn new(positions: &[f64], triangles: &[u32]) -> Result<Deformer, JsError> {
        crate::install_panic_hook();
        Self::from_mesh(mesh_from_arrays(positions, triangles).map_err(|e| JsError::new(&e))?)
    }

    /// Builds a deformer from the text of an OBJ file (vertices in file order).
    ///
    /// # Errors
    /// An `Error` naming the line or the problem.
    #[wasm_bindgen(js_name = fromObj)]
    pub fn from_obj(text: &str) -> Result<Deformer, JsError> {
        crate::install_panic_hook();
        Self::from_mesh(read_obj(text.as_bytes()).map_err(to_js)?.mesh)
    }

    fn from_mesh(mesh: Mesh) -> Result<Deformer, JsError> {
        let inner = arap::Deformer::new(mesh, DeformOptions::default()).map_err(to_js)?;
        Ok(Deformer { inner, targets: Vec::new(), pin_targets: Vec::new(), depth: Vec::new(), scratch: Vec::new() })
    }

    /// Number of vertices.
    #[wasm_bindgen(getter, js_name = vertexCount)]
    pub fn vertex_count(&self) -> usize {
        self.inner.mesh().vertex_count()
    }

    /// Number of triangles.
    #[wasm_bindgen(getter, js_name = triangleCount)]
    pub fn triangle_count(&self) -> usize {
        self.inner.mesh().triangle_count()
    }

    /// Number of handles set.
    #[wasm_bindgen(getter, js_name = handleCount)]
    pub fn handle_count(&self) -> usize {
        self.inner.handles().len()
    }

    /// The rest positions, interleaved.
    #[wasm_bindgen(js_name = restPositions)]
    pub fn rest_positions(&self) -> Vec<f64> {
        self.inner.mesh().positions().iter().flat_map(|p| [p.x, p.y]).collect()
    }

    /// The triangles (counter-clockwise), flattened.
    pub fn triangles(&self) -> Vec<u32> {
        self.inner.mesh().triangles().iter().flatten().copied().collect()
    }

    /// Pins the given vertices (in this order; one target each in `solve`).
    ///
    /// # Errors
    /// An `Error` for a vertex that does not exist.
    #[wasm_bindgen(js_name = setHandles)]
    pub fn set_handles(&mut self, vertices: &[u32]) -> Result<(), JsError> {
        let handles: Vec<Handle> = vertices.iter().map(|&v| Handle::Vertex(v)).collect();
        self.set(&handles)
    }

    /// Pins points inside triangles: `triangles[i]` with weights
    /// `bary[3i..3i+3]` (non-negative, summing to 1).
    ///
    /// # Errors
    /// An `Error` for mismatched lengths, a missing triangle or bad weights.
    #[wasm_bindgen(js_name = setPointHandles)]
    pub fn set_point_handles(&mut self, triangles: &[u32], bary: &[f64]) -> Result<(), JsError> {
        if bary.len() != 3 * triangles.len() {
            return Err(JsError::new(&format!(
                "bary must hold 3 weights per triangle: {} weights for {} triangles",
                bary.len(),
                triangles.len()
            )));
        }
        let handles: Vec<Handle> = triangles
            .iter()
            .zip(bary.chunks_exact(3))
            .map(|(&triangle, b)| Handle::Point { triangle, bary: [b[0], b[1], b[2]] })
            .collect();
        self.set(&handles)
    }

    /// Sets handles from a handles file (`{"handles": [...]}`, with pin
    /// kinds, rotations, scales, `mode`, `starch` and `overlap` as
    /// `docs/formats.md` has them); its positions become the current
    /// targets (see `currentTargets` and `currentPinTargets`), its mode,
    /// starch and overlap the current ones when it has them (the overlap
    /// decides `drawOrder`).
    ///
    /// # Errors
    /// An `Error` for invalid JSON or pins, starch or overlap entries that
    /// do not fit the mesh (nothing is changed then).
    #[wasm_bindgen(js_name = setHandlesJson)]
    pub fn set_handles_json(&mut self, json: &str) -> Result<(), JsError> {
        let file = parse_handles_file(json).map_err(to_js)?;
        let field = arap::starch_field(self.inner.mesh(), &file.starch).map_err(to_js)?;
        let depth = arap::depth_field(self.inner.mesh(), &file.overlap).map_err(to_js)?;
        for (i, pin) in file.pins.iter().enumerate() {
            pin.handle.validate(i, self.inner.mesh()).map_err(to_js)?;
        }
        if !file.starch.is_empty() {
            self.inner.set_stiffness(&field).map_err(to_js)?;
        }
        self.inner.set_pins(&file.pins).map_err(to_js)?;
        if let Some(mode) = file.mode {
            self.inner.set_mode(mode);
        }
        if !file.overlap.is_empty() {
            self.depth = depth;
        }
        self.targets = file.targets.iter().map(|t| t.position).collect();
        self.pin_targets = file.targets;
        Ok(())
    }

    /// Sets the overlap pins: `vertices[i]` brought forward by `depths[i]`
    /// (negative: sent back) within `extents[i]` mesh units; empty arrays
    /// remove them. They decide `drawOrder`, not the solve.
    ///
    /// # Errors
    /// An `Error` for mismatched lengths, a missing vertex, a depth that is
    /// not finite or a negative extent (nothing is changed then).
    #[wasm_bindgen(js_name = setOverlap)]
    pub fn set_overlap(&mut self, vertices: &[u32], depths: &[f64], extents: &[f64]) -> Result<(), JsError> {
        let pins = field_pins(vertices, ("depths", depths), extents, "overlap")?
            .map(|(vertex, depth, extent)| OverlapPin { vertex, depth, extent })
            .collect::<Vec<_>>();
        let depth = arap::depth_field(self.inner.mesh(), &pins).map_err(to_js)?;
        self.depth = if pins.is_empty() { Vec::new() } else { depth };
        Ok(())
    }

    /// The order to draw the triangles in, back to front (triangle indices):
    /// by the overlap pins' depth, index order without them.
    #[wasm_bindgen(js_name = drawOrder)]
    pub fn draw_order(&self) -> Result<Vec<u32>, JsError> {
        arap::draw_order(self.inner.mesh(), &self.depth).map_err(to_js)
    }

    /// Sets pins of any kind: `vertices[i]` with `kinds[i]` one of
    /// `"position"`, `"advanced"` (a position, rotation and scale) or
    /// `"bend"` (rotation and scale; its position is free). Solve with
    /// `solvePinsInto`.
    ///
    /// # Errors
    /// An `Error` for mismatched lengths, an unknown kind or a missing vertex.
    #[wasm_bindgen(js_name = setPins)]
    pub fn set_pins(&mut self, vertices: &[u32], kinds: Vec<String>) -> Result<(), JsError> {
        if kinds.len() != vertices.len() {
            return Err(JsError::new(&format!("{} kinds for {} vertices", kinds.len(), vertices.len())));
        }
        let mut pins = Vec::with_capacity(vertices.len());
        for (i, (&v, kind)) in vertices.iter().zip(&kinds).enumerate() {
            let kind = PinKind::from_name(kind).ok_or_else(|| {
                JsError::new(&format!("pin {i}: unknown kind {kind:?} (use \"position\", \"advanced\" or \"bend\")"))
            })?;
            pins.push(Pin { handle: Handle::Vertex(v), kind });
        }
        self.inner.set_pins(&pins).map_err(to_js)?;
        let mesh = self.inner.mesh();
        self.targets = pins.iter().map(|p| p.handle.position(mesh, mesh.positions()).unwrap_or(DVec2::ZERO)).collect();
        self.pin_targets = self.targets.iter().map(|&p| PinTarget::at(p)).collect();
        Ok(())
    }

    /// The current pin targets as `x, y, rotation, scale` per pin.
    #[wasm_bindgen(js_name = currentPinTargets)]
    pub fn current_pin_targets(&self) -> Vec<f64> {
        self.pin_targets.iter().flat_map(|t| [t.position.x, t.position.y, t.rotation, t.scale]).collect()
    }

    /// Deformed positions into `out` (length `2 * vertexCount`) for
    /// `x, y, rotation, scale` per pin (rotation in radians,
    /// counter-clockwise; a bend pin's x, y are not used).
    ///
    /// # Errors
    /// An `Error` for wrong lengths, non-finite values or a scale that is
    /// not above 0.
    #[wasm_bindgen(js_name = solvePinsInto)]
    pub fn solve_pins_into(&mut self, targets: &[f64], out: &mut [f64]) -> Result<(), JsError> {
        self.read_pin_targets(targets, out)?;
        self.inner.solve_pins_into(&self.pin_targets, &mut self.scratch).map_err(to_js)?;
        write_points(&self.scratch, out);
        Ok(())
    }

    /// Like `solvePinsInto`, but in rigid mode with at most
    /// `maxRigidIterations` of the iterations (a drag frame that must stay
    /// fast on a big mesh); `refineInto` does the others. Returns true when
    /// the result is already the whole solve's (always outside rigid mode).
    ///
    /// # Errors
    /// As `solvePinsInto`.
    #[wasm_bindgen(js_name = solvePinsPartlyInto)]
    pub fn solve_pins_partly_into(
        &mut self,
        targets: &[f64],
        max_rigid_iterations: u32,
        out: &mut [f64],
    ) -> Result<bool, JsError> {
        self.read_pin_targets(targets, out)?;
        let progress = self
            .inner
            .solve_pins_partly_into(&self.pin_targets, max_rigid_iterations as usize, &mut self.scratch)
            .map_err(to_js)?;
        write_points(&self.scratch, out);
        Ok(progress.complete)
    }

    /// Continues the last solve's rigid iterations (at most `maxIterations`
    /// more) and writes the result into `out`; returns true once it is the
    /// whole solve's, exactly. With nothing to continue it returns true and
    /// leaves `out` alone.
    ///
    /// # Errors
    /// An `Error` when `out` does not have length `2 * vertexCount`.
    #[wasm_bindgen(js_name = refineInto)]
    pub fn refine_into(&mut self, max_iterations: u32, out: &mut [f64]) -> Result<bool, JsError> {
        check_out_length(out, self.vertex_count())?;
        if self.inner.rigid_progress().complete {
            return Ok(true);
        }
        let progress = self.inner.refine_into(max_iterations as usize, &mut self.scratch).map_err(to_js)?;
        write_points(&self.scratch, out);
        Ok(progress.complete)
    }

    /// Reads `targets` (x, y, rotation, scale per pin) into `pin_targets`
    /// after checking both lengths.
    fn read_pin_targets(&mut self, targets: &[f64], out: &[f64]) -> Result<(), JsError> {
        check_out_length(out, self.vertex_count())?;
        if !targets.len().is_multiple_of(4) {
            return Err(JsError::new(&format!(
                "targets must hold x, y, rotation, scale per pin, but has length {}",
                targets.len()
            )));
        }
        self.pin_targets.clear();
        self.pin_targets.extend(
            targets.chunks_exact(4).map(|t| PinTarget::at(DVec2::new(t[0], t[1])).with_rotation(t[2]).with_scale(t[3])),
        );
        Ok(())
    }

    /// What a solve computes: `"distort"`, `"normal"` (the default) or `"rigid"`.
    #[wasm_bindgen(getter)]
    pub fn mode(&self) -> String {
        self.inner.mode().name().to_owned()
    }

    /// Sets the mode (nothing is factored).
    ///
    /// # Errors
    /// An `Error` for an unknown name.
    #[wasm_bindgen(js_name = setMode)]
    pub fn set_mode(&mut self, name: &str) -> Result<(), JsError> {
        let mode = DeformMode::from_name(name).ok_or_else(|| {
            JsError::new(&format!("unknown mode {name:?} (use \"distort\", \"normal\" or \"rigid\")"))
        })?;
        self.inner.set_mode(mode);
        Ok(())
    }

    /// Sets the stiffness ("starch") of every vertex, a value in [0, 1]
    /// each (a refactorisation; dragging afterwards costs what it did).
    ///
    /// # Errors
    /// An `Error` for the wrong length or a value that is NaN or outside [0, 1].
    #[wasm_bindgen(js_name = setStiffness)]
    pub fn set_stiffness(&mut self, stiffness: &[f64]) -> Result<(), JsError> {
        self.inner.set_stiffness(stiffness).map_err(to_js)
    }

    /// The stiffness of every vertex.
    pub fn stiffness(&self) -> Vec<f64> {
        self.inner.stiffness().to_vec()
    }

    /// Paints the stiffness from starch pins: `vertices[i]` with
    /// `amounts[i]` in [0, 1] and `extents[i]` (mesh units, smooth falloff),
    /// and sets it (see `setStiffness`).
    ///
    /// # Errors
    /// An `Error` for mismatched lengths or a bad entry, naming it.
    #[wasm_bindgen(js_name = setStarch)]
    pub fn set_starch(&mut self, vertices: &[u32], amounts: &[f64], extents: &[f64]) -> Result<(), JsError> {
        let pins = field_pins(vertices, ("amounts", amounts), extents, "starch")?
            .map(|(vertex, amount, extent)| StarchPin { vertex, amount, extent })
            .collect::<Vec<_>>();
        let field = arap::starch_field(self.inner.mesh(), &pins).map_err(to_js)?;
        self.inner.set_stiffness(&field).map_err(to_js)
    }

    fn set(&mut self, handles: &[Handle]) -> Result<(), JsError> {
        self.inner.set_handles(handles).map_err(to_js)?;
        let mesh = self.inner.mesh();
        self.targets = handles.iter().map(|h| h.position(mesh, mesh.positions()).unwrap_or(DVec2::ZERO)).collect();
        self.pin_targets = self.targets.iter().map(|&p| PinTarget::at(p)).collect();
        Ok(())
    }

    /// The current targets, interleaved: the last `setHandlesJson` positions,
    /// or the handles' rest positions after `setHandles`.
    #[wasm_bindgen(js_name = currentTargets)]
    pub fn current_targets(&self) -> Vec<f64> {
        self.targets.iter().flat_map(|p| [p.x, p.y]).collect()
    }

    /// Deformed positions (interleaved, one x, y per vertex) for one target
    /// x, y per handle, in handle order.
    ///
    /// # Errors
    /// An `Error` for the wrong number of targets or non-finite ones.
    pub fn solve(&mut self, targets: &[f64]) -> Result<Vec<f64>, JsError> {
        let mut out = vec![0.0; 2 * self.vertex_count()];
        self.solve_into(targets, &mut out)?;
        Ok(out)
    }

    /// Like `solve`, into `out` (length `2 * vertexCount`), reusing the
    /// solver's buffers so that a frame allocates nothing.
    ///
    /// # Errors
    /// An `Error` for a wrong `out` length, or as `solve`.
    #[wasm_bindgen(js_name = solveInto)]
    pub fn solve_into(&mut self, targets: &[f64], out: &mut [f64]) -> Result<(), JsError> {
        check_out_length(out, self.vertex_count())?;
        let targets = points(targets, "targets")?;
        self.inner.solve_into(&targets, &mut self.scratch).map_err(to_js)?;
        write_points(&self.scratch, out);
        Ok(())
    }

    /// The triangle containing the rest-mesh point (x, y) and its barycentric
    /// weights, as `[triangle, b0, b1, b2]`, or `undefined` outside the mesh.
    pub fn locate(&self, x: f64, y: f64) -> Option<Vec<f64>> {
        let (t, b) = self.inner.mesh().locate(DVec2::new(x, y))?;
        Some(vec![f64::from(t), b[0], b[1], b[2]])
    }
}

/// A triangle mesh of a picture's opaque region: what `meshPicture` returns.
#[wasm_bindgen]
#[derive(Debug)]
pub struct PictureMesh {
    positions: Vec<f64>,
    triangles: Vec<u32>,
    texcoords: Vec<f64>,
    width: u32,
    height: u32,
}

#[wasm_bindgen]
impl PictureMesh {
    /// Vertex positions, interleaved, in pixel units with y up from the
    /// picture's bottom-left corner.
    #[wasm_bindgen(getter)]
    pub fn positions(&self) -> Vec<f64> {
        self.positions.clone()
    }
    /// Triangles, flattened.
    #[wasm_bindgen(getter)]
    pub fn triangles(&self) -> Vec<u32> {
        self.triangles.clone()
    }
    /// Texture coordinates per vertex, interleaved (u right, v up, in [0, 1]).
    #[wasm_bindgen(getter)]
    pub fn texcoords(&self) -> Vec<f64> {
        self.texcoords.clone()
    }
    /// The picture's width in pixels.
    #[wasm_bindgen(getter)]
    pub fn width(&self) -> u32 {
        self.width
    }
    /// The picture's height in pixels.
    #[wasm_bindgen(getter)]
    pub fn height(&self) -> u32 {
        self.height
    }
}

/// Meshes the opaque region (alpha > 0.5) of a picture file's bytes (PNG),
/// with about `density` triangle edges across its longer side.
///
/// # Errors
/// An `Error` for a file that is not a readable picture, a fully transparent
/// picture, or one above the size limit.
#[wasm_bindgen(js_name = meshPicture)]
pub fn mesh_picture(bytes: &[u8], density: Option<u32>) -> Result<PictureMesh, JsError> {
    crate::install_panic_hook();
    let mut options = arap::picture::PictureMeshOptions::default();
    if let Some(density) = density {
        options.density = density;
    }
    let meshed = arap::picture::mesh_from_png_bytes(bytes, &options).map_err(to_js)?;
    Ok(PictureMesh {
        positions: meshed.mesh.positions().iter().flat_map(|p| [p.x, p.y]).collect(),
        triangles: meshed.mesh.triangles().iter().flatten().copied().collect(),
        texcoords: meshed.texcoords.iter().flat_map(|p| [p.x, p.y]).collect(),
        width: meshed.width,
        height: meshed.height,
    })
}

/// Size of the module's linear memory in bytes (it only ever grows): lets a
/// page or a test check that a solve loop allocates nothing.
#[wasm_bindgen(js_name = memoryBytes)]
pub fn memory_bytes() -> usize {
    core::arch::wasm32::memory_size(0) * 65536
}

/// An `Error` unless `out` has room for `vertex_count` points (x, y each).
fn check_out_length(out: &[f64], vertex_count: usize) -> Result<(), JsError> {
    if out.len() == 2 * vertex_count {
        Ok(())
    } else {
        Err(JsError::new(&format!("out must have length 2 * vertexCount = {}, not {}", 2 * vertex_count, out.len())))
    }
}

/// The `(vertex, value, extent)` of each pin of a field (starch, overlap)
/// given as three arrays, or an `Error` naming the lengths when they differ.
fn field_pins<'a>(
    vertices: &'a [u32],
    (name, values): (&str, &'a [f64]),
    extents: &'a [f64],
    kind: &str,
) -> Result<impl Iterator<Item = (u32, f64, f64)> + 'a, JsError> {
    if values.len() != vertices.len() || extents.len() != vertices.len() {
        return Err(JsError::new(&format!(
            "{} vertices, {} {name} and {} extents: one of each per {kind} pin",
            vertices.len(),
            values.len(),
            extents.len()
        )));
    }
    Ok(vertices.iter().zip(values.iter().zip(extents)).map(|(&v, (&value, &extent))| (v, value, extent)))
}
