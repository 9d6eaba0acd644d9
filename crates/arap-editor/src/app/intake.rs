//! What reaches the app from outside a frame: the platform's messages, files
//! opened or dropped (sorted into meshes, pictures, textures and scenes and
//! handed to jobs or the picture worker), and the jobs' results, which open
//! documents.

use std::sync::Arc;

use eframe::egui::{self, TextureOptions};

use super::App;
use super::gestures::Gesture;
use super::jobs::{Job, JobOutput};
use crate::document::Document;
use crate::input::{InputFile, base_name};
use crate::mesh_prep::{Pending, Prepared};
use crate::model::Model;
use crate::opening::{Opening, Step};
use crate::picture_ui::{self, Finished, Purpose};
use crate::platform::Message;

/// Companion files (`.mtl`, textures) remembered for a later `.obj`.
const COMPANION_LIMIT: usize = 16;

impl App {
    pub(super) fn receive(&mut self, ctx: &egui::Context, message: Message) {
        match message {
            Message::Error(e) => self.error = Some(e),
            Message::Info(text) => self.info = Some((text, ctx.input(|i| i.time))),
            Message::Files(files) => self.receive_files(ctx, files),
            Message::ReadingFiles => self.files_reading += 1,
            Message::FilesRead(result) => {
                self.files_reading = self.files_reading.saturating_sub(1);
                match result {
                    Ok(files) if files.is_empty() => {}
                    Ok(files) => self.receive_files(ctx, files),
                    Err(e) => self.error = Some(e),
                }
            }
            Message::PictureProgress { id, fraction } => self.pictures.progress(id, fraction),
            Message::Picture { id, result } => match self.pictures.finish(id, result) {
                Some(Finished::Model(Purpose::Open, Ok(model))) => {
                    self.open_model(ctx, model);
                    if std::mem::take(&mut self.pin_next_picture)
                        && let Some(doc) = &mut self.doc
                    {
                        // Ready to drag, as the start-up character is.
                        for (handle, target) in crate::model::starting_pins(doc.rest()) {
                            doc.add_pin(handle, target);
                        }
                    }
                }
                Some(Finished::Model(Purpose::Remesh | Purpose::Recut, Ok(model))) => self.remeshed(ctx, model),
                Some(Finished::Model(Purpose::Remesh | Purpose::Recut, Err(e))) => {
                    if let Some(doc) = &mut self.doc {
                        doc.mask_failed();
                    }
                    self.error = Some(e);
                }
                Some(Finished::Model(Purpose::Open, Err(e))) => self.error = Some(e),
                Some(Finished::Textures(file, Ok((texture, picture_texture)))) => {
                    self.retextured(ctx, &file, texture, picture_texture);
                }
                Some(Finished::Textures(_, Err(e))) => self.error = Some(e),
                Some(Finished::Model(Purpose::Retexture, _)) | None => {}
            },
            Message::MeshProgress { id, fraction } => self.meshes.progress(id, fraction),
            Message::MeshPrepared { id, result } => match self.meshes.finish(id, result) {
                Some(Ok(Prepared { pending, snapshot, read })) => {
                    let (label, opening) = match pending {
                        Pending::Obj { file, companions } => (
                            format!("Opening {}...", base_name(&file.name)),
                            Opening::obj(file, companions, snapshot, read),
                        ),
                        Pending::Scene { name, scene } => {
                            (format!("Opening {name}..."), Opening::scene(name, scene, snapshot, read))
                        }
                    };
                    self.jobs.spawn(label.clone(), opening_job(label, opening), ctx, self.frames);
                }
                Some(Err(e)) => self.error = Some(e),
                None => {}
            },
            Message::Refactored { id, result } => match self.refactors.finish(id, result) {
                Some(Ok(snapshot)) => {
                    let label = "Applying the starch...".to_string();
                    let reading = crate::refactor::Reading::Bytes(snapshot);
                    self.jobs.spawn(label.clone(), refactor_job(label, reading), ctx, self.frames);
                }
                Some(Err(e)) => self.refactor_failed(e),
                None => {}
            },
            Message::Restore(restore) => self.restore = Some(restore),
            Message::Panic(text) => panic!("{text}"),
        }
    }

    /// A batch of files: a scene opens, else an `.obj` (with the companions
    /// seen so far), else a picture (as the mesh's texture, or meshed).
    fn receive_files(&mut self, ctx: &egui::Context, files: Vec<InputFile>) {
        let mut obj = None;
        let mut scene = None;
        let mut images = Vec::new();
        for file in files {
            match file.extension().as_str() {
                "obj" => obj = obj.or(Some(file)),
                "json" => scene = scene.or(Some(file)),
                "mtl" | "png" | "jpg" | "jpeg" | "gif" => {
                    if file.is_image() {
                        images.push(file.clone());
                    }
                    self.companions.retain(|c| c.base_name() != file.base_name());
                    self.companions.push(file);
                    if self.companions.len() > COMPANION_LIMIT {
                        self.companions.remove(0);
                    }
                }
                _ => {
                    self.error = Some(format!(
                        "{}: not a mesh (.obj), a picture (.png, .jpg, .gif) or a scene (.json)",
                        base_name(&file.name)
                    ));
                }
            }
        }
        if scene.is_some() || obj.is_some() || !images.is_empty() {
            // The latest drop wins.
            self.meshes.cancel();
        }
        if let Some(scene) = scene {
            self.pictures.cancel();
            self.open_scene_file(ctx, scene);
        } else if let Some(obj) = obj {
            self.pictures.cancel();
            let companions = self.companions.clone();
            let pending = Pending::Obj { file: obj, companions };
            let Err(Pending::Obj { file: obj, companions }) =
                self.meshes.start(&*self.platform, &self.messenger, pending)
            else {
                return;
            };
            let label = format!("Loading {}...", base_name(&obj.name));
            let job: Job =
                Box::new(move || JobOutput::Model(crate::model::load_model(&obj, &companions).map(Box::new)));
            self.jobs.spawn(label, job, ctx, self.frames);
        } else if let Some(image) = images.pop() {
            let name = base_name(&image.name).to_string();
            // A mesh with texture coordinates but no texture yet takes the
            // picture as its texture; otherwise the picture becomes the mesh.
            if self.doc.as_ref().is_some_and(Document::has_uvs) && self.texture.is_none() {
                let job: Job = Box::new(move || JobOutput::Texture(crate::model::decode_image(&image)));
                self.jobs.spawn(format!("Decoding {name}..."), job, ctx, self.frames);
            } else {
                let density = self.restore.as_ref().and_then(|r| r.density).unwrap_or(crate::picture::DEFAULT_DENSITY);
                let mask = self.restore.as_ref().and_then(|r| r.mask.clone()).unwrap_or_default();
                self.pictures.start(&*self.platform, &self.messenger, image, density, mask, Purpose::Open);
            }
        }
    }

    pub(super) fn finish_job(&mut self, ctx: &egui::Context, output: JobOutput) {
        match output {
            JobOutput::Model(Ok(model)) => self.open_model(ctx, *model),
            JobOutput::Model(Err(e)) | JobOutput::Texture(Err(e)) => self.error = Some(e),
            JobOutput::Scene(Ok(loaded)) => {
                let (model, scene) = *loaded;
                self.apply_scene(ctx, model, scene);
            }
            JobOutput::Scene(Err(e)) | JobOutput::SceneParsed(Err(e)) => self.error = Some(e),
            JobOutput::Continue(label, job) => self.jobs.spawn(label, job, ctx, self.frames),
            JobOutput::SceneParsed(Ok(parsed)) => {
                let (name, scene) = *parsed;
                let pending = Pending::Scene { name, scene: Box::new(scene) };
                if let Err(Pending::Scene { name, scene }) =
                    self.meshes.start(&*self.platform, &self.messenger, pending)
                {
                    let label = format!("Opening {name}...");
                    let job: Job = Box::new(move || {
                        JobOutput::Scene(crate::scene::finish_opening(&name, *scene, None).map(Box::new))
                    });
                    self.jobs.spawn(label, job, ctx, self.frames);
                }
            }
            JobOutput::Texture(Ok(image)) => {
                // Shared with the upload: a photo's pixels are not copied.
                let image = Arc::new(image);
                self.texture_image = Some(image.clone());
                self.scenes.texture_changed();
                self.texture = Some(ctx.load_texture("mesh-texture", image, TextureOptions::LINEAR));
                self.show_texture = true;
                self.error = None;
            }
            JobOutput::Save(name, Ok(bytes)) => self.platform.save_file(name, bytes, self.messenger.clone()),
            JobOutput::Save(_, Err(e)) => self.error = Some(e),
            JobOutput::Refactored(Ok(deformer)) => {
                // A solver for an earlier field than the one now wanted is
                // dropped: the newer field's is on its way.
                if let Some(doc) = &mut self.doc {
                    doc.adopt_refactored(*deformer);
                }
            }
            JobOutput::Refactored(Err(e)) => self.refactor_failed(e),
        }
    }

    /// A refactorisation elsewhere failed: the document keeps the starch its
    /// solver has.
    fn refactor_failed(&mut self, e: String) {
        if let Some(doc) = &mut self.doc {
            doc.refactor_failed();
        }
        self.error = Some(e);
    }

    /// Makes `model` the document (its animation starts empty, and an
    /// export under way stops).
    pub(super) fn open_model(&mut self, ctx: &egui::Context, mut model: Model) {
        self.anim.mesh_opened();
        self.exporter.export = None;
        self.exporter.queued = None;
        self.track_drag = None;
        self.set_textures(ctx, model.texture.take(), model.picture_texture.take());
        if let Some(note) = model.texture_note.take() {
            self.info = Some((note, ctx.input(|i| i.time)));
        }
        let mut doc = Document::new(model);
        self.refactors.cancel();
        let big = doc.mesh().vertex_count() >= crate::refactor::ELSEWHERE_MIN_VERTICES;
        doc.set_refactor_elsewhere(big && self.platform.refactors());
        if self.tool == super::Tool::Mask {
            self.tool = super::Tool::Pins;
            self.needs_fit = true;
        }
        self.show_wireframe = doc.wireframe_by_default(self.texture.is_some());
        self.doc = Some(doc);
        if let (Some(restore), Some(doc)) = (self.restore.take(), self.doc.as_mut()) {
            crate::restore::apply(doc, &restore);
        }
        self.loads += 1;
        self.needs_fit = true;
        self.gesture = Gesture::Idle;
        self.error = None;
        if self.loads > 1 {
            self.welcome = false;
        }
    }

    /// Textures the open picture document with the textures of `file`
    /// (asked for when it was opened from a scene), if it still is that
    /// picture's.
    fn retextured(
        &mut self,
        ctx: &egui::Context,
        file: &InputFile,
        texture: egui::ColorImage,
        picture_texture: Option<egui::ColorImage>,
    ) {
        let same = |doc: &Document| doc.picture.as_ref().is_some_and(|p| Arc::ptr_eq(&p.file.bytes, &file.bytes));
        if !self.doc.as_ref().is_some_and(same) {
            return;
        }
        self.set_textures(ctx, Some(texture), picture_texture);
    }

    /// Draws the open document with `texture` (uploaded now) and, in the
    /// Mask tool, with `picture` (the picture as it is, uploaded when that
    /// tool first draws).
    fn set_textures(
        &mut self,
        ctx: &egui::Context,
        texture: Option<egui::ColorImage>,
        picture: Option<egui::ColorImage>,
    ) {
        // Shared with the upload: a photo's pixels are not copied.
        self.texture_image = texture.map(Arc::new);
        self.texture =
            self.texture_image.clone().map(|image| ctx.load_texture("mesh-texture", image, TextureOptions::LINEAR));
        self.scenes.texture_changed();
        (self.picture_image, self.picture_texture) = (picture.map(Arc::new), None);
    }

    /// Replaces a picture document by its mesh at another density, moving
    /// the pins onto it (same image points, same targets), and those of the
    /// undo history too (the remesh itself is not an undo step).
    fn remeshed(&mut self, ctx: &egui::Context, model: Model) {
        let same_picture = |doc: &Document| {
            doc.picture
                .as_ref()
                .zip(model.picture.as_ref())
                .is_some_and(|(a, b)| Arc::ptr_eq(&a.file.bytes, &b.file.bytes))
        };
        let Some(old) = self.doc.take_if(|doc| same_picture(doc)) else { return };
        let (view, show_texture, show_wireframe) = (self.view, self.show_texture, self.show_wireframe);
        let density = model.picture.as_ref().map_or(0, |p| p.density);
        // A remesh at another density comes without a texture: the
        // picture's stays (one after a correction brings its new cut-out).
        let kept_texture = model.texture.is_none().then(|| {
            (self.texture.clone(), self.texture_image.clone(), self.picture_image.clone(), self.picture_texture.clone())
        });
        let (tool, mask_ui) = (self.tool, std::mem::take(&mut self.mask_ui));
        self.open_model(ctx, model);
        if let Some((texture, image, picture_image, picture_texture)) = kept_texture {
            (self.texture, self.texture_image) = (texture, image);
            (self.picture_image, self.picture_texture) = (picture_image, picture_texture);
        }
        (self.tool, self.mask_ui) = (tool, mask_ui);
        self.view = view;
        self.needs_fit = false;
        self.show_texture = show_texture;
        self.show_wireframe = show_wireframe;
        if let Some(doc) = &mut self.doc {
            doc.adopt_pins(&old);
            let parts = doc.picture.as_ref().and_then(|p| p.silhouette.as_ref()).map_or(1, |s| s.parts);
            let parts = if parts == 1 { String::new() } else { format!(", {parts} parts") };
            let note = format!("density {density}: {} vertices{parts}", doc.mesh().vertex_count());
            self.info = Some((note, ctx.input(|i| i.time)));
        }
    }

    /// A remesh or PNG export asked for by the picture controls or keys.
    pub(super) fn picture_action(&mut self, ctx: &egui::Context, action: picture_ui::Action) {
        let Some(doc) = &self.doc else { return };
        let Some(source) = doc.picture.clone() else { return };
        match action {
            picture_ui::Action::Remesh(density) => {
                let mask = doc.mask().clone();
                self.pictures.start(&*self.platform, &self.messenger, source.file, density, mask, Purpose::Remesh);
            }
            picture_ui::Action::ExportPng => {
                let (mesh, obj, positions) = (doc.mesh().clone(), doc.obj.clone(), doc.positions.clone());
                let name = crate::picture::export_png_name(&source);
                let job: Job = Box::new(move || {
                    let png = crate::picture::export_png(
                        &source,
                        &mesh,
                        &obj.texcoords,
                        obj.texcoord_triangles.as_deref(),
                        &positions,
                    );
                    JobOutput::Save(name, png)
                });
                self.jobs.spawn("Rendering the PNG...".into(), job, ctx, self.frames);
            }
        }
    }

    /// Meshes the picture again when its wanted silhouette settings changed
    /// (a correction, or its undo or redo), at the density shown, keeping
    /// the pins (as the density slider does).
    pub(super) fn remesh_for_mask(&mut self) {
        let Some(doc) = &mut self.doc else { return };
        if !doc.take_mask_change() {
            return;
        }
        let Some(source) = doc.picture.clone() else { return };
        let density = self.pictures.shown_density(doc).unwrap_or(source.density);
        let mask = doc.mask().clone();
        self.pictures.start(&*self.platform, &self.messenger, source.file, density, mask, Purpose::Recut);
    }

    pub(super) fn open_dialog(&self) {
        self.platform.open_files(self.messenger.clone());
    }
}

/// A job that reads back a refactored solver's next stage (each a frame of
/// its own on the web, as an opening's).
fn refactor_job(label: String, reading: crate::refactor::Reading) -> Job {
    Box::new(move || match reading.step() {
        Ok(crate::refactor::Read::More(next)) => JobOutput::Continue(label.clone(), refactor_job(label, next)),
        Ok(crate::refactor::Read::Done(deformer)) => JobOutput::Refactored(Ok(deformer)),
        Err(e) => JobOutput::Refactored(Err(e)),
    })
}

/// A job that runs `opening`'s next stage: on the web each stage is a frame
/// of its own (a few hundred milliseconds at most at 100k vertices, see
/// `opening.rs`).
fn opening_job(label: String, opening: Opening) -> Job {
    Box::new(move || match opening.step() {
        Ok(Step::More(next)) => JobOutput::Continue(label.clone(), opening_job(label, next)),
        Ok(Step::Model(model)) => JobOutput::Model(Ok(model)),
        Ok(Step::Scene(loaded)) => JobOutput::Scene(Ok(loaded)),
        Err(e) => JobOutput::Model(Err(e)),
    })
}
