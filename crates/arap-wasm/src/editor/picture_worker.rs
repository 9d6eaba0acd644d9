//! Picture meshing in a Web Worker, so that a big picture does not freeze the
//! page (the web has no threads).
//!
//! The page's worker (`web/picture-worker.js`, a module worker) loads this
//! same bundle and calls [`mesh_picture_job`]; the editor's side
//! ([`start`]) posts it the file, forwards its progress messages to the app
//! and rebuilds the [`MeshedPicture`] from the arrays it sends back.
//! Cancelling terminates the worker.
//!
//! Messages, page to worker: `{id, name, density, mask, texture, bytes}`
//! (`mask`: the silhouette settings as JSON text, see
//! `arap_editor::mask::MaskSettings`; `texture`: whether to send it back).
//! Worker to page: `{type: "progress", id, fraction}`, then
//! `{type: "done", id, positions, triangles, texcoords, width, height,
//! texture, textureWidth, textureHeight, pictureTexture, pictureTextureWidth,
//! pictureTextureHeight, maskCells, source, threshold, automaticThreshold,
//! canRemove, parts, insideCells}` (`texture` absent when not asked for;
//! `pictureTexture`, the picture as it is for the mask tool, only when
//! `texture` is cut out of its paper)
//! or `{type: "error", id, message}`. The worker keeps
//! the last picture decoded and analysed, so a correction of its
//! silhouette costs only the meshing.

use arap::picture::{Mask, SilhouetteSource};
use arap::{DVec2, Mesh};
use arap_editor::eframe::egui::{Color32, ColorImage};
use arap_editor::mask::{MaskSettings, SilhouetteInfo};
use arap_editor::{Cancel, MeshedPicture, Message, Messenger, PictureRequest};
use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;

use super::job_worker::{JobWorker, field};
use crate::js::describe;

/// The worker script, relative to the page.
const WORKER_URL: &str = "./picture-worker.js";

thread_local! {
    /// The worker, kept between jobs (it loads the wasm once).
    static WORKER: JobWorker = JobWorker::new(WORKER_URL);
}

/// Runs in the worker: decodes and meshes a picture file as the editor does
/// ([`arap_editor::mesh_picture_file`]), calling `progress(fraction)` now
/// and then, and returns the mesh and texture as typed arrays.
///
/// # Errors
/// An `Error` with the message naming the file.
#[wasm_bindgen(js_name = meshPictureJob)]
pub fn mesh_picture_job(
    bytes: &[u8],
    name: String,
    density: u32,
    mask: &str,
    texture: bool,
    progress: &js_sys::Function,
) -> Result<js_sys::Object, JsError> {
    crate::install_panic_hook();
    let file = arap_editor::InputFile::new(name, bytes.to_vec());
    let mask = MaskSettings::from_json(mask).map_err(|e| JsError::new(&format!("bad mask settings: {e}")))?;
    let mut last = -1.0f32;
    let meshed = arap_editor::mesh_picture_file(&file, density, &mask, texture, &mut |fraction| {
        if fraction - last >= 0.01 || fraction >= 1.0 {
            last = fraction;
            let _ = progress.call1(&JsValue::NULL, &JsValue::from_f64(f64::from(fraction)));
        }
        true
    })
    .map_err(|e| JsError::new(&e))?;
    let picture = &meshed.picture;
    let positions: Vec<f64> = picture.mesh.positions().iter().flat_map(|p| [p.x, p.y]).collect();
    let triangles: Vec<u32> = picture.mesh.triangles().iter().flatten().copied().collect();
    let texcoords: Vec<f64> = picture.texcoords.iter().flat_map(|p| [p.x, p.y]).collect();
    let out = js_sys::Object::new();
    let set = |key: &str, value: &JsValue| js_sys::Reflect::set(&out, &JsValue::from_str(key), value);
    let fail = |_| JsError::new("cannot build the worker's answer");
    set("positions", &js_sys::Float64Array::from(positions.as_slice()).into()).map_err(fail)?;
    set("triangles", &js_sys::Uint32Array::from(triangles.as_slice()).into()).map_err(fail)?;
    set("texcoords", &js_sys::Float64Array::from(texcoords.as_slice()).into()).map_err(fail)?;
    set("width", &picture.width.into()).map_err(fail)?;
    set("height", &picture.height.into()).map_err(fail)?;
    if let Some(texture) = &meshed.texture {
        let bytes: &[u8] = bytemuck::cast_slice(&texture.pixels);
        set("texture", &js_sys::Uint8Array::from(bytes).into()).map_err(fail)?;
        set("textureWidth", &JsValue::from(texture.size[0] as u32)).map_err(fail)?;
        set("textureHeight", &JsValue::from(texture.size[1] as u32)).map_err(fail)?;
    }
    if let Some(picture_texture) = &meshed.picture_texture {
        let bytes: &[u8] = bytemuck::cast_slice(&picture_texture.pixels);
        set("pictureTexture", &js_sys::Uint8Array::from(bytes).into()).map_err(fail)?;
        set("pictureTextureWidth", &JsValue::from(picture_texture.size[0] as u32)).map_err(fail)?;
        set("pictureTextureHeight", &JsValue::from(picture_texture.size[1] as u32)).map_err(fail)?;
    }
    let s = &meshed.silhouette;
    set("maskCells", &js_sys::Uint8Array::from(s.mask.cells()).into()).map_err(fail)?;
    let source = match s.source {
        SilhouetteSource::Alpha => 0,
        SilhouetteSource::RemovedBackground => 1,
        _ => 2,
    };
    set("source", &JsValue::from(source)).map_err(fail)?;
    let optional = |t: Option<f32>| t.map_or(JsValue::NULL, |t| JsValue::from_f64(f64::from(t)));
    set("threshold", &optional(s.threshold)).map_err(fail)?;
    set("automaticThreshold", &optional(s.automatic_threshold)).map_err(fail)?;
    set("canRemove", &JsValue::from_bool(s.can_remove_background)).map_err(fail)?;
    set("parts", &JsValue::from(s.parts as u32)).map_err(fail)?;
    set("insideCells", &JsValue::from(s.inside_cells as u32)).map_err(fail)?;
    Ok(out)
}

/// [`arap_editor::Platform::mesh_picture`] on the web: posts the job to the
/// worker. Failures to start the worker arrive as the job's error.
pub(super) fn start(request: PictureRequest, messenger: Messenger) -> Cancel {
    let id = request.id;
    if let Err(e) = post(request, messenger.clone()) {
        terminate();
        messenger
            .send(Message::Picture { id, result: Err(format!("cannot start the picture worker: {}", describe(&e))) });
    }
    Cancel::new(terminate)
}

/// Stops the worker (and so its job); the next job starts a new one.
fn terminate() {
    WORKER.with(JobWorker::terminate);
}

fn post(request: PictureRequest, messenger: Messenger) -> Result<(), JsValue> {
    let progress = messenger.clone();
    let on_progress = move |id, fraction| progress.send(Message::PictureProgress { id, fraction });
    let on_end = move |id, result: Result<JsValue, String>| {
        let result = result.and_then(|done| meshed_from_js(&done)).map(Box::new);
        messenger.send(Message::Picture { id, result });
    };
    let message = js_sys::Object::new();
    let bytes = js_sys::Uint8Array::from(&request.file.bytes[..]);
    js_sys::Reflect::set(&message, &"id".into(), &JsValue::from_f64(request.id as f64))?;
    js_sys::Reflect::set(&message, &"name".into(), &request.file.name.clone().into())?;
    js_sys::Reflect::set(&message, &"density".into(), &request.density.into())?;
    js_sys::Reflect::set(&message, &"mask".into(), &request.mask.to_json().into())?;
    js_sys::Reflect::set(&message, &"texture".into(), &JsValue::from_bool(request.texture))?;
    js_sys::Reflect::set(&message, &"bytes".into(), &bytes)?;
    let transfer = js_sys::Array::of1(&bytes.buffer());
    WORKER.with(|worker| worker.post_job(request.id, &message, &transfer, "the picture worker", on_progress, on_end))
}

/// The worker's `done` message as a [`MeshedPicture`] (validated again: it
/// crossed a boundary).
fn meshed_from_js(data: &JsValue) -> Result<MeshedPicture, String> {
    let get = |key: &str| field(data, key);
    let number = |key: &str| get(key).as_f64().map(|v| v as u32).ok_or_else(|| format!("worker answer lacks {key}"));
    let f64s = |key: &str| get(key).dyn_into::<js_sys::Float64Array>().map(|a| a.to_vec());
    let positions = f64s("positions").map_err(|_| "worker answer lacks positions")?;
    let texcoords = f64s("texcoords").map_err(|_| "worker answer lacks texcoords")?;
    let triangles =
        get("triangles").dyn_into::<js_sys::Uint32Array>().map_err(|_| "worker answer lacks triangles")?.to_vec();
    let points = |v: &[f64]| v.chunks_exact(2).map(|p| DVec2::new(p[0], p[1])).collect::<Vec<_>>();
    let mesh = Mesh::new(points(&positions), triangles.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect())
        .map_err(|e| e.to_string())?;
    // Copied straight into egui's pixels (premultiplied by the worker):
    // a 12 MP photo's texture costs the page one copy, no pass.
    let texture_of = |key: &str| -> Result<Option<ColorImage>, String> {
        let Ok(bytes) = get(key).dyn_into::<js_sys::Uint8Array>() else { return Ok(None) };
        let size = [number(&format!("{key}Width"))? as usize, number(&format!("{key}Height"))? as usize];
        let texels = size[0].checked_mul(size[1]).filter(|&n| n.checked_mul(4) == Some(bytes.length() as usize));
        let texels = texels.ok_or("the worker's texture has the wrong size")?;
        let mut pixels = vec![Color32::TRANSPARENT; texels];
        bytes.copy_to(bytemuck::cast_slice_mut(&mut pixels));
        Ok(Some(ColorImage::new(size, pixels)))
    };
    let texture = texture_of("texture")?;
    let picture_texture = texture_of("pictureTexture")?;
    let picture = arap::picture::PictureMesh {
        mesh,
        texcoords: points(&texcoords),
        width: number("width")?,
        height: number("height")?,
    };
    let cells = get("maskCells").dyn_into::<js_sys::Uint8Array>().map_err(|_| "worker answer lacks the mask")?;
    let mask = Mask::from_cells(picture.width, picture.height, cells.to_vec()).map_err(|e| e.to_string())?;
    let source = match number("source")? {
        0 => SilhouetteSource::Alpha,
        1 => SilhouetteSource::RemovedBackground,
        _ => SilhouetteSource::WholePicture,
    };
    let optional = |key: &str| get(key).as_f64().map(|t| t as f32);
    let silhouette = SilhouetteInfo {
        source,
        threshold: optional("threshold"),
        automatic_threshold: optional("automaticThreshold"),
        can_remove_background: get("canRemove").as_bool().unwrap_or(false),
        parts: number("parts")? as usize,
        inside_cells: number("insideCells")? as usize,
        mask,
    };
    Ok(MeshedPicture { picture, texture, picture_texture, silhouette })
}
