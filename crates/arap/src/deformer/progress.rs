//! How far a deformer's set-up is, for a caller's progress bar (the editor
//! shows one while a big mesh is prepared in a Web Worker).
//!
//! The set-up runs in stages; each reports the fraction of the whole done
//! when it ends. The fractions are the stages' shares of `Deformer::new` on
//! a 100k-vertex disk (`cargo run --release -p arap --example
//! snapshot_timing`); the step-1 factorisation is one stage, about two
//! fifths of the time.

use crate::Error;

/// A stage of the set-up, in the order they run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Stage {
    /// Bow-ties split, topology, edge fits, anchors.
    Mesh,
    /// Both system matrices assembled.
    Matrices,
    /// The step-1 ordering (nested dissection).
    Step1Ordering,
    /// The step-1 symbolic analysis.
    Step1Analysis,
    /// The step-1 numeric factorisation.
    Step1Factor,
    /// The step-2 factorisation, ordering to values.
    Step2Factor,
    /// The anchors' base solves: the deformer is ready.
    Done,
}

impl Stage {
    /// The fraction of the set-up done when the stage ends.
    fn fraction(self) -> f32 {
        match self {
            Self::Mesh => 0.06,
            Self::Matrices => 0.15,
            Self::Step1Ordering => 0.29,
            Self::Step1Analysis => 0.38,
            Self::Step1Factor => 0.80,
            Self::Step2Factor => 0.97,
            Self::Done => 1.0,
        }
    }
}

/// The caller's progress function, if any: called with the fraction done
/// (0 to 1) at the end of each stage; returning `false` cancels.
pub(super) struct Progress<'a>(Option<&'a mut dyn FnMut(f32) -> bool>);

impl<'a> Progress<'a> {
    /// No one to tell.
    pub(super) fn none() -> Self {
        Self(None)
    }

    /// Tells `report`.
    pub(super) fn to(report: &'a mut dyn FnMut(f32) -> bool) -> Self {
        Self(Some(report))
    }

    /// `stage` is done.
    ///
    /// # Errors
    /// [`Error::Cancelled`] when the progress function says stop.
    pub(super) fn reached(&mut self, stage: Stage) -> Result<(), Error> {
        let going_on = self.0.as_mut().is_none_or(|report| report(stage.fraction()));
        if going_on { Ok(()) } else { Err(Error::Cancelled) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fractions_grow_to_one() {
        let stages = [
            Stage::Mesh,
            Stage::Matrices,
            Stage::Step1Ordering,
            Stage::Step1Analysis,
            Stage::Step1Factor,
            Stage::Step2Factor,
            Stage::Done,
        ];
        assert!(stages.windows(2).all(|w| w[0].fraction() < w[1].fraction()));
        assert_eq!(Stage::Done.fraction(), 1.0);
    }

    #[test]
    fn a_set_up_with_progress_reports_each_stage_and_can_be_cancelled() {
        use crate::{DVec2, DeformOptions, Deformer, Handle, shapes};
        let mesh = shapes::disk(1.0, 6).expect("disk");
        let mut seen = Vec::new();
        let mut record = |f: f32| {
            seen.push(f);
            true
        };
        let mut with =
            Deformer::new_with_progress(mesh.clone(), DeformOptions::default(), &mut record).expect("set-up");
        assert_eq!(seen.len(), 7, "{seen:?}");
        assert!(seen.windows(2).all(|w| w[0] < w[1]) && seen.last() == Some(&1.0), "{seen:?}");
        // The same deformer as without progress.
        let mut without = Deformer::new(mesh.clone(), DeformOptions::default()).expect("set-up");
        let handles = [Handle::Vertex(0), Handle::Vertex(mesh.nearest_vertex(DVec2::new(0.9, 0.0)))];
        with.set_handles(&handles).expect("handles");
        without.set_handles(&handles).expect("handles");
        let targets = [DVec2::ZERO, DVec2::new(1.2, 0.3)];
        assert_eq!(with.solve(&targets).expect("solve"), without.solve(&targets).expect("solve"));
        // Stopped at each stage in turn.
        for stop_at in 0..7 {
            let mut calls = 0;
            let mut stop = |_: f32| {
                calls += 1;
                calls <= stop_at
            };
            let result = Deformer::new_with_progress(mesh.clone(), DeformOptions::default(), &mut stop);
            assert!(matches!(result, Err(Error::Cancelled)), "stopped after {stop_at} stages");
        }
    }
}
