//! Timeline edits in the document's undo history, mixed with pin edits,
//! and new pins placed in hundreds of keys over several updates.

use super::*;
use crate::model::default_model;
use arap::Handle;

fn doc_with_pins() -> Document {
    let mut doc = Document::new(default_model().unwrap());
    let (a, b) = (doc.rest()[0], doc.rest()[50]);
    doc.add_pin(Handle::Vertex(0), a);
    doc.add_pin(Handle::Vertex(50), b);
    doc.update().unwrap();
    doc
}

fn solver_pins(doc: &Document) -> Vec<arap::Pin> {
    doc.pins.iter().map(Pin::solver_pin).collect()
}

fn targets(doc: &Document) -> Vec<PinTarget> {
    doc.pins.iter().map(Pin::solver_target).collect()
}

/// What the user sees of an edit: the pins and the keys.
#[derive(Debug, PartialEq)]
struct Seen {
    pins: Vec<Pin>,
    keys: Vec<arap::animation::KeyFrame>,
    key_pins: Vec<arap::Pin>,
}

fn seen(doc: &Document, timeline: &Timeline) -> Seen {
    assert_eq!(**doc.keys(), **timeline.key_state(), "the document holds the timeline's keys");
    Seen { pins: doc.pins.clone(), keys: timeline.keys().to_vec(), key_pins: timeline.pins().to_vec() }
}

/// A key of the current pins at `time`, as the Add key button does.
fn add_key(doc: &mut Document, timeline: &mut Timeline, time: f64) {
    let (pins, targets) = (solver_pins(doc), targets(doc));
    edit(doc, timeline, |t| t.add_key(time, &pins, &targets)).unwrap();
}

fn undo(doc: &mut Document, timeline: &mut Timeline) {
    assert!(doc.undo());
    restored(doc, timeline);
    sync(doc, timeline).unwrap();
}

fn redo(doc: &mut Document, timeline: &mut Timeline) {
    assert!(doc.redo());
    restored(doc, timeline);
    sync(doc, timeline).unwrap();
}

/// A pin drag as the canvas does it: one step at the release.
fn drag_pin(doc: &mut Document, timeline: &mut Timeline, pin: usize, by: DVec2) {
    let before = doc.pins.clone();
    doc.pins[pin].target += by;
    doc.targets_changed();
    doc.push_undo(before);
    sync(doc, timeline).unwrap();
}

#[test]
fn add_pin_add_key_move_key_undo_each() {
    let mut doc = doc_with_pins();
    let mut timeline = Timeline::default();
    add_key(&mut doc, &mut timeline, 0.0);
    let s0 = seen(&doc, &timeline);

    // Add a pin (a pin step; the keys follow), key it, move the key.
    doc.checkpoint();
    doc.add_pin(Handle::Vertex(20), doc.rest()[20]);
    sync(&mut doc, &mut timeline).unwrap();
    place_all(&mut doc, &mut timeline).unwrap();
    let s1 = seen(&doc, &timeline);
    assert_eq!(s1.key_pins.len(), 3);
    drag_pin(&mut doc, &mut timeline, 2, DVec2::new(0.3, 0.0));
    add_key(&mut doc, &mut timeline, 1.0);
    let s2 = seen(&doc, &timeline);
    // A marker drag of many moves: one step.
    let before = begin(&timeline);
    for t in [1.1, 1.3, 1.5, 2.0] {
        timeline.move_key(1, t);
        doc.set_keys(timeline.key_state().clone());
    }
    commit(&mut doc, &timeline, before);
    let s3 = seen(&doc, &timeline);
    assert_eq!(s3.keys[1].time, 2.0);

    undo(&mut doc, &mut timeline);
    assert_eq!(seen(&doc, &timeline), s2, "the whole marker drag is undone");
    undo(&mut doc, &mut timeline);
    assert_eq!(seen(&doc, &timeline).keys, s1.keys, "the key is gone");
    undo(&mut doc, &mut timeline);
    let after_drag_undo = seen(&doc, &timeline);
    assert_eq!(after_drag_undo.pins, s1.pins, "the pin drag is undone");
    undo(&mut doc, &mut timeline);
    assert_eq!(seen(&doc, &timeline), s0, "the pin is gone from the pins and the keys");
    // Redo walks forward to the same states.
    redo(&mut doc, &mut timeline);
    assert_eq!(seen(&doc, &timeline), s1);
    redo(&mut doc, &mut timeline);
    redo(&mut doc, &mut timeline);
    assert_eq!(seen(&doc, &timeline), s2);
    redo(&mut doc, &mut timeline);
    assert_eq!(seen(&doc, &timeline), s3);
    assert!(!doc.can_redo());
}

#[test]
fn deleting_and_retiming_keys_undo_and_a_removed_pin_comes_back_with_its_keys() {
    let mut doc = doc_with_pins();
    let mut timeline = Timeline::default();
    for (i, time) in [0.0, 1.0, 2.0].into_iter().enumerate() {
        drag_pin(&mut doc, &mut timeline, 1, DVec2::new(0.0, 0.2 * i as f64));
        add_key(&mut doc, &mut timeline, time);
    }
    let all = seen(&doc, &timeline);
    // Delete the middle key.
    edit(&mut doc, &mut timeline, |t| t.delete_key(1));
    assert_eq!(timeline.keys().len(), 2);
    // A retime that changes nothing (onto another key): no step.
    let depth = doc.undo_depth();
    edit(&mut doc, &mut timeline, |t| t.move_key(0, 2.0));
    assert_eq!(doc.undo_depth(), depth);
    undo(&mut doc, &mut timeline);
    assert_eq!(seen(&doc, &timeline), all, "the key is back, exactly");

    // Remove the second pin: its column leaves every key. Undo brings the
    // keyed targets back exactly (not re-placed from the poses).
    let keyed: Vec<DVec2> = timeline.keys().iter().map(|k| k.targets[1]).collect();
    doc.checkpoint();
    doc.remove_pins(&[1].into());
    sync(&mut doc, &mut timeline).unwrap();
    assert!(timeline.keys().iter().all(|k| k.targets.len() == 1));
    edit(&mut doc, &mut timeline, |t| t.clear());
    assert!(timeline.is_empty());
    undo(&mut doc, &mut timeline);
    undo(&mut doc, &mut timeline);
    assert_eq!(seen(&doc, &timeline), all);
    assert_eq!(timeline.keys().iter().map(|k| k.targets[1]).collect::<Vec<_>>(), keyed);
}

#[test]
fn a_take_is_one_step() {
    let mut doc = doc_with_pins();
    let mut timeline = Timeline::default();
    add_key(&mut doc, &mut timeline, 0.0);
    let before_take = seen(&doc, &timeline);
    drag_pin(&mut doc, &mut timeline, 0, DVec2::new(0.1, 0.0));
    let after_first_drag = seen(&doc, &timeline);
    // The take: drags (each pushing a pin step at its release) and samples.
    let (depth, keys_before) = (doc.undo_depth(), begin(&timeline));
    let pins = solver_pins(&doc);
    for i in 1..=5 {
        drag_pin(&mut doc, &mut timeline, 1, DVec2::new(0.05, 0.0));
        timeline.add_key(0.2 * f64::from(i), &pins, &targets(&doc)).unwrap();
        doc.set_keys(timeline.key_state().clone());
    }
    doc.set_keys(timeline.key_state().clone());
    doc.merge_steps_since(depth, keys_before);
    assert_eq!(doc.undo_depth(), depth + 1);
    let after_take = seen(&doc, &timeline);
    assert_eq!(after_take.keys.len(), 6);
    undo(&mut doc, &mut timeline);
    assert_eq!(seen(&doc, &timeline), after_first_drag, "the take's keys and drags at once");
    undo(&mut doc, &mut timeline);
    assert_eq!(seen(&doc, &timeline), before_take);
    redo(&mut doc, &mut timeline);
    redo(&mut doc, &mut timeline);
    assert_eq!(seen(&doc, &timeline), after_take);
    // An empty take adds no step.
    let depth = doc.undo_depth();
    doc.merge_steps_since(depth, begin(&timeline));
    assert_eq!(doc.undo_depth(), depth);
}

/// Where `handle` lies in the pose of `targets` for `pins`, solved alone.
fn point_in_pose(doc: &mut Document, pins: &[arap::Pin], targets: &[PinTarget], handle: Handle) -> DVec2 {
    let mut pose = Vec::new();
    doc.solve_pose(pins, targets, &mut pose).unwrap();
    handle.position(doc.mesh(), &pose).unwrap()
}

#[test]
fn a_pin_added_to_300_keys_is_placed_a_budget_at_a_time() {
    let mut doc = doc_with_pins();
    let mut timeline = Timeline::default();
    let pins = solver_pins(&doc);
    let (a, b) = (doc.pins[0].target, doc.pins[1].target);
    for k in 0..300 {
        let phase = f64::from(k) * 0.05;
        let wave = DVec2::new(phase.cos(), phase.sin()) * 0.3;
        timeline.add_key(f64::from(k) / 24.0, &pins, &[PinTarget::at(a), PinTarget::at(b + wave)]).unwrap();
    }
    doc.set_keys(timeline.key_state().clone());
    let old_keys = timeline.keys().to_vec();

    doc.checkpoint();
    doc.add_pin(Handle::Vertex(20), doc.rest()[20]);
    sync(&mut doc, &mut timeline).unwrap();
    assert_eq!(timeline.pending_count(), 300, "the sync itself places (solves) nothing");
    timeline.set_time(150.0 / 24.0);
    // One key per update at the least, the one nearest the cursor first.
    assert_eq!(place_pending(&mut doc, &mut timeline, 150.0 / 24.0, Budget::Millis(0.0)).unwrap(), 1);
    assert!(!timeline.is_pending(150) && timeline.pending_count() == 299);
    // An update does at most its budget's work; the keys converge.
    let mut updates = 1;
    while timeline.has_pending() {
        let pending = timeline.pending_count();
        let placed = place_pending(&mut doc, &mut timeline, 150.0 / 24.0, Budget::Keys(7)).unwrap();
        assert_eq!(placed, pending.min(7));
        assert_eq!(timeline.pending_count(), pending - placed);
        updates += 1;
    }
    assert_eq!(updates, 1 + 299_usize.div_ceil(7));
    // The same positions as placing each key at once (the eager rule).
    let new_pin = Handle::Vertex(20);
    for (key, old) in timeline.keys().iter().zip(&old_keys).step_by(37) {
        let targets: Vec<PinTarget> = (0..2).map(|j| crate::timeline::target_in(old, j)).collect();
        let expected = point_in_pose(&mut doc, &pins, &targets, new_pin);
        assert!(key.targets[2].distance(expected) < 1e-9, "{} vs {expected}", key.targets[2]);
        assert_eq!(key.targets[..2], old.targets[..]);
    }
    // The placements belong to the pin edit: one undo takes the pin and them back.
    assert_eq!(**doc.keys(), **timeline.key_state());
    undo(&mut doc, &mut timeline);
    assert_eq!(timeline.keys(), old_keys.as_slice());
}

#[test]
fn the_keys_around_the_cursor_are_placed_for_posing() {
    let mut doc = doc_with_pins();
    let mut timeline = Timeline::default();
    for k in 0..10 {
        drag_pin(&mut doc, &mut timeline, 1, DVec2::new(0.02, 0.0));
        add_key(&mut doc, &mut timeline, f64::from(k));
    }
    doc.checkpoint();
    doc.add_pin(Handle::Vertex(20), doc.rest()[20]);
    sync(&mut doc, &mut timeline).unwrap();
    place_around(&mut doc, &mut timeline, 4.5).unwrap();
    let pending: Vec<usize> = (0..10).filter(|&k| timeline.is_pending(k)).collect();
    assert_eq!(pending, [0, 1, 2, 7, 8, 9], "keys 3 to 6 shape the pose at 4.5 s");
    // A pin removed while keys wait: they are placed first, then it leaves.
    doc.checkpoint();
    doc.remove_pins(&[0].into());
    sync(&mut doc, &mut timeline).unwrap();
    assert!(!timeline.has_pending());
    assert_eq!(timeline.pins().len(), 2);
}

/// The longest frame of the keys following a new pin, before (every key
/// solved in the frame of the pin add) and after (the budget), on a 10k
/// mesh with 300 keys. A measurement, not a check: run it with
/// `cargo test -p arap-editor --lib -- --ignored --nocapture placement_frames` (the test profile is optimised).
#[test]
#[ignore = "a measurement for docs/performance.md"]
fn placement_frames_on_a_10k_mesh() {
    let (cols, rows) = (126, 81);
    let mut obj = String::new();
    for r in 0..rows {
        for c in 0..cols {
            obj += &format!(
                "v {} {} 0\n",
                f64::from(c) * 12.5 / f64::from(cols - 1),
                f64::from(r) * 8.0 / f64::from(rows - 1)
            );
        }
    }
    for r in 0..rows - 1 {
        for c in 0..cols - 1 {
            let v = |r: u32, c: u32| r * cols + c + 1;
            obj += &format!(
                "f {} {} {}\nf {} {} {}\n",
                v(r, c),
                v(r, c + 1),
                v(r + 1, c + 1),
                v(r, c),
                v(r + 1, c + 1),
                v(r + 1, c)
            );
        }
    }
    let model = crate::model::load_model(&crate::input::InputFile::new("grid.obj", obj.into_bytes()), &[]).unwrap();
    let mut doc = Document::new(model);
    let n = doc.rest().len();
    let (a, b) = (0, n as u32 - 1);
    doc.add_pin(Handle::Vertex(a), doc.rest()[a as usize]);
    doc.add_pin(Handle::Vertex(b), doc.rest()[b as usize]);
    doc.update().unwrap();
    let pins = solver_pins(&doc);
    let mut timeline = Timeline::default();
    let (pa, pb) = (doc.pins[0].target, doc.pins[1].target);
    for k in 0..300 {
        let phase = f64::from(k) * 0.05;
        let wave = DVec2::new(phase.cos(), phase.sin()) * 2.0;
        timeline.add_key(f64::from(k) / 24.0, &pins, &[PinTarget::at(pa), PinTarget::at(pb + wave)]).unwrap();
    }
    doc.set_keys(timeline.key_state().clone());
    let middle = Handle::Vertex(n as u32 / 2);

    // Before: the frame of the pin add solved every key's pose.
    let mut eager = timeline.clone();
    let start = Instant::now();
    let mut pose = Vec::new();
    let mut placed = 0;
    doc.checkpoint();
    doc.add_pin(middle, doc.rest()[n / 2]);
    sync(&mut doc, &mut eager).unwrap();
    while let Some(k) = eager.pending_near(0.0) {
        place_key(&mut doc, &mut eager, k, &mut pose).unwrap();
        placed += 1;
    }
    let before_ms = start.elapsed().as_secs_f64() * 1e3;

    // After: the pin add's frame syncs, each later frame spends the budget.
    assert!(doc.undo());
    restored(&doc, &mut timeline);
    doc.checkpoint();
    doc.add_pin(middle, doc.rest()[n / 2]);
    let start = Instant::now();
    sync(&mut doc, &mut timeline).unwrap();
    let mut longest = start.elapsed().as_secs_f64() * 1e3;
    let mut frames = 1;
    while timeline.has_pending() {
        let start = Instant::now();
        place_pending(&mut doc, &mut timeline, 0.0, PLACEMENT_BUDGET).unwrap();
        longest = longest.max(start.elapsed().as_secs_f64() * 1e3);
        frames += 1;
    }
    println!(
        "{n} vertices, 300 keys, a pin added: before {before_ms:.0} ms in one frame ({placed} key solves); \
         after: longest frame {longest:.1} ms over {frames} frames"
    );
}
