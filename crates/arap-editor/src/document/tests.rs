//! The document's tests: solving, undo, kinds, turns, modes and starch.

use super::*;
use crate::model::default_model;

#[test]
fn default_model_solves() {
    let model = default_model().unwrap();
    let mut doc = Document::new(model);
    let n = doc.rest().len();
    doc.checkpoint();
    doc.add_pin(Handle::Vertex(0), doc.rest()[0] + DVec2::new(0.5, 0.0));
    doc.update().unwrap();
    assert_eq!(doc.positions.len(), n);
    // One pin: a rigid translation.
    let d = doc.positions[n - 1] - doc.rest()[n - 1];
    assert!((d - DVec2::new(0.5, 0.0)).length() < 1e-6, "{d}");
    assert!(doc.undo());
    doc.update().unwrap();
    assert!(doc.pins.is_empty());
    assert!(doc.positions[0].distance(doc.rest()[0]) < 1e-12);
    assert!(doc.redo());
    assert_eq!(doc.pins.len(), 1);
}

#[test]
fn posing_other_handles_leaves_the_pins_pose_alone() {
    let mut doc = Document::new(default_model().unwrap());
    let (a, b) = (doc.rest()[0], doc.rest()[50]);
    doc.add_pin(Handle::Vertex(0), a);
    doc.add_pin(Handle::Vertex(50), b + DVec2::new(0.4, 0.2));
    doc.update().unwrap();
    let shown = doc.positions.clone();
    // A key's pose with one handle only (as when a pin joins old keys).
    let mut pose = Vec::new();
    let one = [arap::Pin::position(Handle::Vertex(0))];
    doc.solve_pose(&one, &[PinTarget::at(a + DVec2::new(1.0, 0.0))], &mut pose).unwrap();
    assert!((pose[50] - doc.rest()[50] - DVec2::new(1.0, 0.0)).length() < 1e-6, "one handle: a translation");
    assert_eq!(doc.positions, shown, "the shown pose is untouched");
    // The shown pose stays; the next solve factorises for the pins again
    // and gives the same pose.
    assert!(doc.needs_factorisation() && !doc.needs_update());
    doc.targets_changed();
    doc.update().unwrap();
    assert!(doc.positions.iter().zip(&shown).all(|(p, q)| p.distance(*q) < 1e-12));
    // The pins' own handles: no refactorisation, the same solve as update.
    let targets: Vec<PinTarget> = doc.pins.iter().map(Pin::solver_target).collect();
    let pins: Vec<arap::Pin> = doc.pins.iter().map(Pin::solver_pin).collect();
    doc.solve_pose(&pins, &targets, &mut pose).unwrap();
    assert_eq!(pose, doc.positions);
    let far = [arap::Pin::position(Handle::Vertex(1_000_000))];
    assert!(doc.solve_pose(&far, &[PinTarget::at(a)], &mut pose).is_err());
}

/// The mean angle by which the edges at vertex `v` turned from rest.
fn turn_at(doc: &Document, v: u32) -> f64 {
    let (mut sum, mut n) = (0.0, 0);
    for &[i, j] in &doc.edges {
        if i == v || j == v {
            let rest = doc.rest()[j as usize] - doc.rest()[i as usize];
            let now = doc.positions[j as usize] - doc.positions[i as usize];
            sum += rest.angle_to(now);
            n += 1;
        }
    }
    sum / f64::from(n)
}

#[test]
fn an_advanced_pin_turns_its_region_without_refactoring() {
    let mut doc = Document::new(default_model().unwrap());
    let (a, b) = (0, doc.rest().len() as u32 - 1);
    doc.add_pin(Handle::Vertex(a), doc.rest()[a as usize]);
    doc.add_pin(Handle::Vertex(b), doc.rest()[b as usize]);
    doc.checkpoint();
    assert!(doc.set_kind(&BTreeSet::from([0]), PinKind::Advanced));
    doc.update().unwrap();
    assert!(turn_at(&doc, a).abs() < 1e-6, "no rotation yet");
    // Turn: only the right-hand side changes.
    let before = doc.pins.clone();
    doc.pins[0].rotation = 0.5;
    doc.targets_changed();
    assert!(!doc.needs_factorisation());
    doc.update().unwrap();
    doc.push_undo(before);
    let turned = turn_at(&doc, a);
    assert!((turned - 0.5).abs() < 0.1, "the edges at the pin turned by {turned}");
    assert!(doc.positions[a as usize].distance(doc.rest()[a as usize]) < 1e-6, "it stays on its target");
    // Undo takes back the turn, then the kind.
    assert!(doc.undo());
    assert_eq!((doc.pins[0].kind, doc.pins[0].rotation), (PinKind::Advanced, 0.0));
    assert!(doc.undo());
    assert_eq!(doc.pins[0].kind, PinKind::Position);
    assert!(doc.redo() && doc.redo());
    assert_eq!((doc.pins[0].kind, doc.pins[0].rotation), (PinKind::Advanced, 0.5));
}

#[test]
fn a_bend_pin_goes_where_the_solve_puts_it() {
    let mut doc = Document::new(default_model().unwrap());
    let n = doc.rest().len() as u32;
    let (a, b, c) = (0, n / 2, n - 1);
    for v in [a, b, c] {
        doc.add_pin(Handle::Vertex(v), doc.rest()[v as usize]);
    }
    doc.set_kind(&BTreeSet::from([1]), PinKind::Bend);
    doc.pins[2].target += DVec2::new(0.5, 0.3);
    doc.pins[1].rotation = 0.3;
    doc.update().unwrap();
    let at = doc.positions[b as usize];
    assert!(at.distance(doc.rest()[b as usize]) > 1e-3, "the bend pin moved with the mesh");
    assert!(doc.pins[1].target.distance(at) < 1e-12 && doc.pin_point(1) == Some(at));
    assert!((turn_at(&doc, b) - 0.3).abs() < 0.25, "and turned its region");
}

#[test]
fn modes_and_starch_change_the_pose_and_starch_undoes() {
    let mut doc = Document::new(default_model().unwrap());
    let n = doc.rest().len();
    doc.add_pin(Handle::Vertex(0), doc.rest()[0]);
    doc.add_pin(Handle::Vertex(n as u32 - 1), doc.rest()[n - 1] + DVec2::new(1.5, 1.0));
    doc.update().unwrap();
    let normal = doc.positions.clone();
    doc.set_mode(DeformMode::Distort);
    assert!(doc.needs_update() && !doc.needs_factorisation());
    doc.update().unwrap();
    assert_eq!(doc.mode(), DeformMode::Distort);
    assert!(doc.positions.iter().zip(&normal).any(|(p, q)| p.distance(*q) > 1e-3));
    doc.set_mode(DeformMode::Normal);
    doc.update().unwrap();
    assert!(doc.positions.iter().zip(&normal).all(|(p, q)| p.distance(*q) < 1e-9));

    let stiff: Vec<f64> = doc.rest().iter().map(|p| if p.y > 0.5 { 1.0 } else { 0.0 }).collect();
    doc.set_stiffness(stiff.clone()).unwrap();
    doc.update().unwrap();
    assert!(doc.positions.iter().zip(&normal).any(|(p, q)| p.distance(*q) > 1e-3), "starch changes the pose");
    assert!(doc.set_stiffness(vec![2.0; n]).is_err() && doc.stiffness() == stiff.as_slice());
    assert!(doc.undo());
    assert!(doc.stiffness().iter().all(|&s| s == 0.0));
    doc.update().unwrap();
    assert!(doc.positions.iter().zip(&normal).all(|(p, q)| p.distance(*q) < 1e-9), "undo takes it back");
    assert!(doc.redo());
    assert_eq!(doc.stiffness(), stiff.as_slice());
}

#[test]
fn a_picture_is_named_by_its_picture_and_shown_without_wireframe() {
    let picture = Document::new(crate::model::default_character().unwrap());
    assert_eq!(picture.display_name(), "character.png");
    assert!(!picture.wireframe_by_default(true));
    let figure = Document::new(default_model().unwrap());
    assert_eq!(figure.display_name(), "figure.obj");
    assert!(figure.wireframe_by_default(false), "an untextured mesh shows its edges");
}

/// In rigid mode a frame whose iterations do not fit the budget shows the
/// iterations that fit, and the next updates finish them: the settled pose
/// is the one-call solve's, and a new drag starts a new frame.
#[test]
fn rigid_frames_over_budget_are_finished_on_the_next_updates() {
    let mut doc = Document::new(default_model().unwrap());
    doc.set_mode(DeformMode::Rigid);
    let (a, b) = (doc.rest()[0], doc.rest()[50]);
    doc.add_pin(Handle::Vertex(0), a);
    doc.add_pin(Handle::Vertex(50), b + DVec2::new(0.6, 0.9));
    // No iteration timed yet: the first frame does them all.
    doc.update().unwrap();
    assert!(!doc.refining() && doc.rigid_iteration_ms.is_some());
    let mut reference =
        Deformer::new(doc.mesh().clone(), arap::DeformOptions::default().with_mode(DeformMode::Rigid)).unwrap();
    reference.set_pins(&[arap::Pin::position(Handle::Vertex(0)), arap::Pin::position(Handle::Vertex(50))]).unwrap();
    let settled = |doc: &Document, reference: &mut Deformer| {
        let targets: Vec<PinTarget> = doc.pins.iter().map(|p| PinTarget::at(p.target)).collect();
        let mut out = Vec::new();
        reference.solve_pins_into(&targets, &mut out).unwrap();
        out
    };
    assert_eq!(doc.positions, settled(&doc, &mut reference));

    // Iterations as slow as a second: one per frame.
    doc.rigid_iteration_ms = Some(1000.0);
    doc.pins[1].target += DVec2::new(-0.3, 0.2);
    doc.targets_changed();
    doc.update().unwrap();
    assert!(doc.refining() && doc.needs_update() && !doc.needs_factorisation());
    let first = doc.positions.clone();
    assert_ne!(first, settled(&doc, &mut reference), "one iteration is not the settled pose");
    let mut frames = 1;
    while doc.refining() {
        doc.rigid_iteration_ms = Some(1000.0);
        doc.update().unwrap();
        frames += 1;
        assert!(frames < 100, "the refinement never ends");
    }
    assert!(frames > 2, "{frames} frames");
    assert_eq!(doc.positions, settled(&doc, &mut reference));
    assert!(!doc.needs_update());

    // A key's pose solved in the middle of a refinement (the timeline does
    // it) does not leave the shown pose half done.
    doc.pins[1].target += DVec2::new(0.2, -0.1);
    doc.targets_changed();
    doc.rigid_iteration_ms = Some(1000.0);
    doc.update().unwrap();
    assert!(doc.refining());
    let pins: Vec<arap::Pin> = doc.pins.iter().map(Pin::solver_pin).collect();
    let targets: Vec<PinTarget> = doc.pins.iter().map(Pin::solver_target).collect();
    doc.solve_pose(&pins, &targets, &mut Vec::new()).unwrap();
    while doc.needs_update() {
        doc.rigid_iteration_ms = Some(1000.0);
        doc.update().unwrap();
    }
    assert_eq!(doc.positions, settled(&doc, &mut reference));
}

/// The status bar's "ms a frame" is a drag frame's: not the solve that
/// follows a new pin set.
#[test]
fn the_drag_time_counts_only_solves_after_a_pin_moved() {
    let mut doc = Document::new(default_model().unwrap());
    doc.add_pin(Handle::Vertex(0), doc.rest()[0]);
    doc.add_pin(Handle::Vertex(50), doc.rest()[50]);
    doc.update().unwrap();
    assert!(doc.solve_ms.is_some() && doc.drag_ms.is_none());
    doc.pins[1].target += DVec2::new(0.2, 0.1);
    doc.targets_changed();
    doc.update().unwrap();
    assert!(doc.drag_ms.is_some());
}

/// A starch field refactored elsewhere: the document shows the field at
/// once and solves with the previous one until it adopts the refactored
/// solver, which then gives the pose an in-place refactorisation gives, bit
/// for bit; a solver for an outdated field is refused, undo asks again, a
/// failure puts the solver's field back, and the solver's own field needs
/// no refactorisation.
#[test]
fn a_starch_field_refactored_elsewhere_is_adopted_when_still_wanted() {
    let stiff_where = |doc: &Document, above: f64| -> Vec<f64> {
        doc.rest().iter().map(|p| if p.y > above { 1.0 } else { 0.0 }).collect()
    };
    let posed = |elsewhere: bool| {
        let mut doc = Document::new(default_model().unwrap());
        doc.set_refactor_elsewhere(elsewhere);
        let n = doc.rest().len();
        doc.add_pin(Handle::Vertex(0), doc.rest()[0]);
        doc.add_pin(Handle::Vertex(n as u32 - 1), doc.rest()[n - 1] + DVec2::new(1.5, 1.0));
        doc.update().unwrap();
        doc
    };
    let mut here = posed(false);
    let mut doc = posed(true);
    let before = doc.positions.clone();
    assert_eq!(before, here.positions);
    let field = stiff_where(&doc, 0.5);
    here.set_stiffness(field.clone()).unwrap();
    here.update().unwrap();

    // A bad field is refused at once, as in place.
    assert!(doc.set_stiffness(vec![2.0; field.len()]).is_err());
    assert!(!doc.starch_pending() && doc.take_refactor_request().is_none());

    doc.set_stiffness(field.clone()).unwrap();
    assert_eq!(doc.stiffness(), field.as_slice(), "the field is shown at once");
    assert!(doc.starch_pending());
    let request = doc.take_refactor_request().expect("a request for the new field");
    assert!(doc.take_refactor_request().is_none(), "one request per field");
    doc.update().unwrap();
    assert_eq!(doc.positions, before, "the pose keeps the previous starch meanwhile");

    let refactored = crate::refactor::refactor_mesh(doc.mesh().clone(), &request).unwrap();
    let read = |bytes: &[u8]| {
        let mut reading = crate::refactor::Reading::Bytes(bytes.to_vec());
        loop {
            match reading.step().unwrap() {
                crate::refactor::Read::More(next) => reading = next,
                crate::refactor::Read::Done(deformer) => return *deformer,
            }
        }
    };
    // Another field comes first: the solver for this one is out of date.
    doc.set_stiffness(stiff_where(&doc, 0.8)).unwrap();
    assert!(!doc.adopt_refactored(read(&refactored)) && doc.starch_pending());
    // Undo goes back to the field refactored, and asks for it again.
    assert!(doc.undo());
    assert_eq!(doc.stiffness(), field.as_slice());
    assert!(doc.take_refactor_request().is_some_and(|f| *f == *field));
    assert!(doc.adopt_refactored(read(&refactored)));
    assert!(!doc.starch_pending());
    doc.update().unwrap();
    assert_eq!(doc.positions, here.positions, "the pose of a refactorisation in place, bit for bit");
    assert!(doc.positions.iter().zip(&before).any(|(p, q)| p.distance(*q) > 1e-3), "starch changes the pose");

    // Undo to no starch, which the refactored solver does not have; a failed
    // refactorisation puts the solver's field back.
    assert!(doc.undo());
    assert!(doc.starch_pending() && doc.stiffness().iter().all(|&s| s == 0.0));
    doc.refactor_failed();
    assert!(!doc.starch_pending() && doc.stiffness() == field.as_slice());
    // Back to the solver's own field: nothing to refactor.
    doc.set_stiffness(vec![0.0; field.len()]).unwrap();
    assert!(doc.starch_pending());
    doc.set_stiffness(field.clone()).unwrap();
    assert!(!doc.starch_pending() && doc.take_refactor_request().is_none());
    doc.update().unwrap();
    assert_eq!(doc.positions, here.positions);
}

/// The undo history is cut by its step count and by the bytes of the starch
/// fields its steps keep, oldest first, the newest step kept whatever it holds.
#[test]
fn the_undo_history_keeps_its_starch_fields_within_a_budget() {
    let step = |field: &Arc<[f64]>| Step {
        pins: Vec::new(),
        stiffness: field.clone(),
        mask: Arc::default(),
        keys: Arc::default(),
    };
    let fields: Vec<Arc<[f64]>> = (0..4).map(|k| vec![k as f64; 1000].into()).collect();
    // Oldest to newest: fields 0, 0, 1, 2, 2, 3 (8000 bytes each).
    let steps: Vec<Step> = [0, 0, 1, 2, 2, 3].iter().map(|&k| step(&fields[k])).collect();
    assert_eq!(excess_steps(&steps, 500, 32_000), 0, "all four fields fit");
    assert_eq!(excess_steps(&steps, 500, 24_000), 2, "fields 1, 2, 3 fit: both steps of field 0 go");
    assert_eq!(excess_steps(&steps, 500, 16_000), 3, "fields 2 and 3");
    assert_eq!(excess_steps(&steps, 500, 100), 5, "the newest step stays");
    assert_eq!(excess_steps(&steps, 4, 1 << 30), 2, "the step limit");
    assert_eq!(excess_steps(&[], 500, 0), 0);

    // Through the document: painted strokes past the limit drop the oldest.
    let mut doc = Document::new(default_model().unwrap());
    let n = doc.mesh().vertex_count();
    for k in 0..510 {
        doc.set_stiffness(vec![f64::from(k % 10) / 10.0; n]).unwrap();
    }
    assert_eq!(doc.undo_depth(), UNDO_LIMIT);
    let kept: usize = doc.undo.iter().map(|s| size_of_val(&*s.stiffness)).sum();
    assert!(kept <= UNDO_STARCH_BYTES, "{kept} bytes");
    assert!(doc.undo());
    assert_eq!(doc.stiffness()[0], 0.8, "the stroke before the last");
}
