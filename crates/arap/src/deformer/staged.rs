//! A deformer built from a snapshot one stage at a time, so that a caller
//! with a single thread (the web page, which must draw a frame every few
//! tens of milliseconds) can run one stage per frame: at 100k vertices the
//! whole build is about 0.6 s in wasm, and no stage is more than about a
//! third of it (`docs/performance.md`).
//!
//! The stages are the parts of `Deformer::build` (in `mod.rs`), run by the
//! same code in the same order, so the deformer built in stages is the one
//! [`DeformerSnapshot::into_deformer`] gives, bit for bit.

use nalgebra::Complex;
use nalgebra_sparse::CscMatrix;

use super::factor::{SavedFactor, Step1Factor, Step2Factor};
use super::snapshot::{self, SavedBases};
use super::{DeformOptions, Deformer, DeformerSnapshot, MeshSetup};
use crate::{Error, Pin};

/// What [`DeformerBuild::step`] does next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum BuildStage {
    /// Bow-ties split, topology, edge fits, anchors.
    Mesh,
    /// The step-1 matrix assembled (its pattern is what the analysis needs).
    Step1Matrix,
    /// The step-1 symbolic analysis, from the saved ordering; the saved
    /// values become the factor.
    Step1Factor,
    /// The step-2 matrix and its analysis; the saved values become the
    /// factor.
    Step2Factor,
    /// The anchors' base solves, the stiffness and the pins: then the
    /// deformer is ready.
    Finish,
}

impl BuildStage {
    /// The fraction of the build done when this stage starts (its shares
    /// measured at 100k vertices in wasm, `docs/performance.md`).
    #[must_use]
    pub fn fraction(self) -> f32 {
        match self {
            Self::Mesh => 0.0,
            Self::Step1Matrix => 0.15,
            Self::Step1Factor => 0.35,
            Self::Step2Factor => 0.7,
            Self::Finish => 0.95,
        }
    }
}

/// A deformer being built from a [`DeformerSnapshot`], a stage per
/// [`DeformerBuild::step`] call (see [`DeformerSnapshot::into_build`]).
#[derive(Debug)]
pub struct DeformerBuild {
    state: State,
    stiffness: Vec<f64>,
    pins: Vec<Pin>,
}

/// Where the build stands: what the next stage takes.
#[derive(Debug)]
enum State {
    Mesh {
        mesh: crate::Mesh,
        options: DeformOptions,
        bases: SavedBases,
    },
    Step1Matrix {
        setup: Box<MeshSetup>,
        bases: SavedBases,
    },
    Step1Factor {
        setup: Box<MeshSetup>,
        bases: SavedBases,
        matrix: CscMatrix<Complex<f64>>,
    },
    Step2Factor {
        setup: Box<MeshSetup>,
        step2: SavedFactor<f64>,
        base1: Step1Factor,
    },
    Finish {
        setup: Box<MeshSetup>,
        base1: Step1Factor,
        // Boxed: two factors' workspaces side by side would make every
        // state as large (clippy's large_enum_variant).
        base2: Box<Step2Factor>,
    },
    /// Done, or failed: nothing more to do.
    Over,
}

impl DeformerBuild {
    pub(super) fn new(snapshot: DeformerSnapshot) -> Self {
        let (mesh, options, stiffness, pins, bases) = snapshot.into_parts();
        Self { state: State::Mesh { mesh, options, bases }, stiffness, pins }
    }

    /// The stage the next [`DeformerBuild::step`] runs (`None` once the
    /// deformer was returned or a stage failed).
    #[must_use]
    pub fn next_stage(&self) -> Option<BuildStage> {
        match self.state {
            State::Mesh { .. } => Some(BuildStage::Mesh),
            State::Step1Matrix { .. } => Some(BuildStage::Step1Matrix),
            State::Step1Factor { .. } => Some(BuildStage::Step1Factor),
            State::Step2Factor { .. } => Some(BuildStage::Step2Factor),
            State::Finish { .. } => Some(BuildStage::Finish),
            State::Over => None,
        }
    }

    /// Runs the next stage; the deformer once the last one ran (a later
    /// call is an [`Error::BadSnapshot`]: there is nothing left to build).
    ///
    /// # Errors
    /// As [`DeformerSnapshot::into_deformer`], from the stage that finds it
    /// (the build is then over).
    pub fn step(&mut self) -> Result<Option<Deformer>, Error> {
        let state = std::mem::replace(&mut self.state, State::Over);
        self.state = match state {
            State::Mesh { mesh, options, bases } => {
                State::Step1Matrix { setup: Box::new(MeshSetup::new(mesh, options)?), bases }
            }
            State::Step1Matrix { setup, bases } => {
                let matrix = setup.step1_matrix();
                State::Step1Factor { setup, bases, matrix }
            }
            State::Step1Factor { setup, bases: SavedBases { step1, step2 }, matrix } => {
                let base1 = Step1Factor::restore(&matrix, step1, &setup.options, setup.threads)?;
                State::Step2Factor { setup, step2, base1 }
            }
            State::Step2Factor { setup, step2, base1 } => {
                let base2 = Step2Factor::restore(&setup.step2_matrix(), step2, &setup.options, setup.threads)?;
                State::Finish { setup, base1, base2: Box::new(base2) }
            }
            State::Finish { setup, base1, base2 } => {
                let mut deformer = setup.finish(base1, *base2);
                snapshot::adopt_state(&mut deformer, &self.stiffness, &self.pins)?;
                return Ok(Some(deformer));
            }
            State::Over => {
                let message = "the deformer was built already, or a stage failed".to_owned();
                return Err(Error::BadSnapshot { part: "build", message });
            }
        };
        Ok(None)
    }

    /// Runs the stages left and returns the deformer.
    ///
    /// # Errors
    /// As [`DeformerBuild::step`].
    pub fn finish(mut self) -> Result<Deformer, Error> {
        loop {
            if let Some(deformer) = self.step()? {
                return Ok(deformer);
            }
        }
    }
}
