//! A mesh prepared on the web's worker, opened on the page in stages of at
//! most a few hundred milliseconds at 100k vertices, one per frame, so that
//! the page keeps drawing: read the OBJ, read the worker's snapshot (in the
//! stages of [`arap::SnapshotRead`]), build
//! the deformer from it in the stages of [`arap::DeformerBuild`], and for a
//! scene, check its pins and texture against the mesh. The app runs
//! [`Opening::step`] as a job per stage (`app/intake.rs`).

use arap::{DeformerBuild, SnapshotRead};

use crate::input::InputFile;
use crate::model::{Model, ReadObj};
use crate::scene::Scene;

/// What is opened: a dropped OBJ, or a scene file's mesh (its name, and the
/// scene, applied once the mesh is ready).
#[derive(Debug)]
pub(crate) enum Target {
    Obj,
    Scene { name: String, scene: Box<Scene> },
}

/// Where an opening stands: the next stage and what it takes.
#[derive(Debug)]
pub(crate) struct Opening {
    target: Target,
    stage: Stage,
}

#[derive(Debug)]
enum Stage {
    /// Read the OBJ (and the texture among the companions).
    ReadObj { file: InputFile, companions: Vec<InputFile>, snapshot: Vec<u8> },
    /// Decode and check the worker's snapshot, a stage of its own per call.
    ReadSnapshot { read: Box<ReadObj>, reading: Box<SnapshotRead> },
    /// Build the deformer, a stage of its own per call.
    Build { read: Box<ReadObj>, build: Box<DeformerBuild> },
    /// The snapshot did not fit (or was not this mesh's): build it here, all at once.
    Fallback { read: Box<ReadObj> },
}

impl Stage {
    /// The decoding of `snapshot` for the OBJ `read`.
    fn read_snapshot(read: Box<ReadObj>, snapshot: Vec<u8>) -> Self {
        Self::ReadSnapshot { read, reading: Box::new(SnapshotRead::new(snapshot)) }
    }
}

/// What a stage made.
#[derive(Debug)]
pub(crate) enum Step {
    /// More to do, in another frame.
    More(Opening),
    /// A dropped OBJ's model.
    Model(Box<Model>),
    /// A scene's model and the scene.
    Scene(Box<(Model, Scene)>),
}

impl Opening {
    /// Opens `file` (an OBJ) with the `snapshot` of its deformer; `read` is
    /// the OBJ already read, if it was (`mesh_prep.rs` reads it while the
    /// worker runs), else the first stage reads it.
    pub fn obj(file: InputFile, companions: Vec<InputFile>, snapshot: Vec<u8>, read: Option<Box<ReadObj>>) -> Self {
        let stage = match read {
            Some(read) => Stage::read_snapshot(read, snapshot),
            None => Stage::ReadObj { file, companions, snapshot },
        };
        Self { target: Target::Obj, stage }
    }

    /// Opens the scene `name` with the `snapshot` of its mesh's deformer
    /// (and its OBJ `read` already, as for [`Opening::obj`]).
    pub fn scene(name: String, scene: Box<Scene>, snapshot: Vec<u8>, read: Option<Box<ReadObj>>) -> Self {
        let stage = match read {
            Some(read) => Stage::read_snapshot(read, snapshot),
            None => Stage::ReadObj { file: scene.obj_file(), companions: scene.companions(), snapshot },
        };
        Self { target: Target::Scene { name, scene }, stage }
    }

    /// Runs the next stage.
    ///
    /// # Errors
    /// A message naming the file: its OBJ is not valid, its solver cannot
    /// be built, or (a scene) its pins or texture do not fit its mesh.
    pub fn step(self) -> Result<Step, String> {
        let Self { target, stage } = self;
        let fail = |e: String| match &target {
            Target::Obj => e,
            Target::Scene { name, .. } => format!("{name}: {e}"),
        };
        let next = match stage {
            Stage::ReadObj { file, companions, snapshot } => {
                let read = crate::model::read_obj_file(&file, &companions).map_err(fail)?;
                Stage::read_snapshot(Box::new(read), snapshot)
            }
            Stage::ReadSnapshot { read, mut reading } => match reading.step() {
                Ok(None) => Stage::ReadSnapshot { read, reading },
                // A snapshot of another mesh (it cannot be, unless a bug)
                // or a damaged one is not used: the deformer is built here.
                Ok(Some(decoded)) if read.same_mesh(decoded.mesh()) => {
                    Stage::Build { read, build: Box::new(decoded.into_build()) }
                }
                _ => Stage::Fallback { read },
            },
            Stage::Build { read, mut build } => match build.step() {
                Ok(None) => Stage::Build { read, build },
                Ok(Some(deformer)) => return finish(target, crate::model::finish_obj_model(*read, Some(deformer))),
                Err(_) => Stage::Fallback { read },
            },
            Stage::Fallback { read } => return finish(target, crate::model::finish_obj_model(*read, None)),
        };
        Ok(Step::More(Self { target, stage: next }))
    }
}

/// The last stage: the model, and for a scene its checks.
fn finish(target: Target, model: Result<Model, String>) -> Result<Step, String> {
    match target {
        Target::Obj => Ok(Step::Model(Box::new(model?))),
        Target::Scene { name, scene } => {
            let model = model.map_err(|e| format!("{name}: {e}"))?;
            crate::scene::finish_with_model(&name, *scene, model).map(|done| Step::Scene(Box::new(done)))
        }
    }
}
