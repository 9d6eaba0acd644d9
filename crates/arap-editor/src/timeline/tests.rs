use super::*;

fn h(v: u32) -> Pin {
    Pin::position(Handle::Vertex(v))
}

fn at(positions: &[DVec2]) -> Vec<PinTarget> {
    positions.iter().copied().map(PinTarget::at).collect()
}

fn p(x: f64, y: f64) -> DVec2 {
    DVec2::new(x, y)
}

/// Syncs the pins and places the new ones at once, at `at(the key's old
/// targets, handle)` (the eager rule); returns whether anything changed.
fn sync_now(t: &mut Timeline, pins: &[Pin], mut at: impl FnMut(&[PinTarget], Handle) -> DVec2) -> bool {
    let mut outcome = t.sync_pins(pins, |_| DVec2::new(f64::NAN, 0.0));
    if outcome == Sync::PlaceFirst {
        place(t, &mut at);
        outcome = t.sync_pins(pins, |_| DVec2::new(f64::NAN, 0.0));
    }
    place(t, &mut at);
    outcome == Sync::Changed
}

fn place(t: &mut Timeline, at: &mut impl FnMut(&[PinTarget], Handle) -> DVec2) {
    while let Some(k) = t.pending_near(0.0) {
        let targets = t.pending_reference(k).unwrap().1.to_vec();
        t.place_pending(k, |handle| Some(at(&targets, handle)));
    }
}

fn two_keys() -> Timeline {
    let mut t = Timeline::default();
    t.add_key(0.0, &[h(1), h(2)], &at(&[p(0.0, 0.0), p(1.0, 0.0)])).unwrap();
    t.add_key(1.0, &[h(1), h(2)], &at(&[p(0.0, 1.0), p(1.0, 2.0)])).unwrap();
    t
}

#[test]
fn keys_stay_sorted_and_replace_within_half_a_frame() {
    let mut t = two_keys();
    assert_eq!(t.add_key(0.5, &[h(1), h(2)], &at(&[p(5.0, 5.0), p(6.0, 6.0)])).unwrap(), 1);
    let times: Vec<f64> = t.keys().iter().map(|k| k.time).collect();
    assert_eq!(times, [0.0, 0.5, 1.0]);
    // 0.51 s is within half a frame (1/48 s) of 0.5 s: replaced, time kept.
    assert_eq!(t.add_key(0.51, &[h(1), h(2)], &at(&[p(7.0, 7.0), p(8.0, 8.0)])).unwrap(), 1);
    assert_eq!(t.keys().len(), 3);
    assert_eq!(t.keys()[1].time, 0.5);
    assert_eq!(t.keys()[1].targets[0], p(7.0, 7.0));
    // Other pins, bad targets and times are refused.
    assert!(t.add_key(2.0, &[h(1)], &at(&[p(0.0, 0.0)])).is_err());
    assert!(t.add_key(2.0, &[h(1), h(2)], &at(&[p(f64::NAN, 0.0), p(0.0, 0.0)])).is_err());
    assert!(t.add_key(-1.0, &[h(1), h(2)], &at(&[p(0.0, 0.0), p(0.0, 0.0)])).is_err());
    assert_eq!(t.keys().len(), 3);
}

#[test]
fn moving_and_deleting_keys() {
    let mut t = two_keys();
    t.selected = Some(0);
    // Past the other key: the order follows, the selection too.
    assert_eq!(t.move_key(0, 2.0), 1);
    assert_eq!(t.selected, Some(1));
    assert_eq!(t.keys()[1].time, 2.0);
    assert_eq!(t.keys()[1].targets[0], p(0.0, 0.0));
    // Onto the other key: refused.
    assert_eq!(t.move_key(1, 1.001), 1);
    assert_eq!(t.keys()[1].time, 2.0);
    // Negative times clamp at 0.
    assert_eq!(t.move_key(1, -3.0), 0);
    assert_eq!(t.keys()[0].time, 0.0);
    t.delete_key(0);
    assert_eq!(t.keys().len(), 1);
    t.delete_key(7);
    assert_eq!(t.keys().len(), 1);
    assert_eq!(t.selected, None);
}

#[test]
fn targets_follow_the_interpolation() {
    let mut t = two_keys();
    t.add_key(2.0, &[h(1), h(2)], &at(&[p(0.0, 0.0), p(1.0, 0.0)])).unwrap();
    let mut out = Vec::new();
    t.set_time(0.5);
    t.set_interpolation(Interpolation::Linear);
    assert!(t.targets_now(&mut out));
    assert!(out[0].position.distance(p(0.0, 0.5)) < 1e-12);
    t.set_interpolation(Interpolation::CatmullRom);
    t.targets_now(&mut out);
    // Catmull-Rom overshoots the chord towards the peak at t = 1.
    assert!(out[0].position.y > 0.5, "{:?}", out[0]);
    assert!(!Timeline::default().targets_now(&mut out));
}

#[test]
fn a_new_pin_joins_every_key_at_its_point_in_that_pose() {
    let mut t = two_keys();
    let before = t.keys().to_vec();
    // The "pose" of a key: here, where handle 9 lies is the first target + (0, 10).
    let changed = sync_now(&mut t, &[h(1), h(2), h(9)], |targets, handle| {
        assert_eq!(handle, h(9).handle);
        targets[0].position + p(0.0, 10.0)
    });
    assert!(changed);
    assert_eq!(t.pins(), [h(1), h(2), h(9)]);
    for (key, old) in t.keys().iter().zip(&before) {
        assert_eq!(key.targets[..2], old.targets[..]);
        assert_eq!(key.targets[2], old.targets[0] + p(0.0, 10.0));
    }
    // Interpolation still works with three pins.
    let mut out = Vec::new();
    t.set_time(0.5);
    t.targets_now(&mut out);
    assert_eq!(out.len(), 3);
}

#[test]
fn a_removed_pin_leaves_every_key_and_order_changes_follow() {
    let mut t = two_keys();
    sync_now(&mut t, &[h(1), h(2), h(3)], |_, _| p(9.0, 9.0));
    // Remove the middle pin (as Delete does), no new positions asked.
    assert!(sync_now(&mut t, &[h(1), h(3)], |_, _| panic!("no new pin")));
    assert_eq!(t.keys()[1].targets, [p(0.0, 1.0), p(9.0, 9.0)]);
    // Undo brings it back in the middle: a new pin for the timeline.
    sync_now(&mut t, &[h(1), h(2), h(3)], |targets, _| targets[0].position);
    assert_eq!(t.keys()[1].targets, [p(0.0, 1.0), p(0.0, 1.0), p(9.0, 9.0)]);
    // Same handles: nothing to do.
    assert!(!sync_now(&mut t, &[h(1), h(2), h(3)], |_, _| panic!("unchanged")));
    // Every pin removed: keys keep their times with no targets.
    sync_now(&mut t, &[], |_, _| panic!("none new"));
    assert_eq!(t.keys().len(), 2);
    assert!(t.keys().iter().all(|k| k.targets.is_empty()));
}

#[test]
fn duplicate_handles_pair_up_one_to_one() {
    let mut t = Timeline::default();
    t.add_key(0.0, &[h(4), h(4)], &at(&[p(1.0, 0.0), p(2.0, 0.0)])).unwrap();
    sync_now(&mut t, &[h(4)], |_, _| panic!("kept"));
    assert_eq!(t.keys()[0].targets, [p(1.0, 0.0)]);
    sync_now(&mut t, &[h(4), h(4)], |_, _| p(3.0, 0.0));
    assert_eq!(t.keys()[0].targets, [p(1.0, 0.0), p(3.0, 0.0)]);
}

#[test]
fn playback_loops_or_stops() {
    let mut t = two_keys();
    t.toggle_play();
    assert!(t.playing);
    t.advance(0.25);
    assert!((t.time() - 0.25).abs() < 1e-12);
    t.advance(1.0);
    assert!((t.time() - 0.25).abs() < 1e-12, "looped: {}", t.time());
    t.set_looping(false);
    t.advance(5.0);
    assert_eq!(t.time(), 1.0);
    assert!(!t.playing);
    // Play at the end starts over.
    t.toggle_play();
    assert_eq!(t.time(), 0.0);
    let mut empty = Timeline::default();
    empty.toggle_play();
    assert!(!empty.playing);
}

#[test]
fn recording_over_keys_clears_between() {
    let mut t = two_keys();
    t.add_key(0.5, &[h(1), h(2)], &at(&[p(0.0, 0.0), p(0.0, 0.0)])).unwrap();
    t.clear_between(0.0, 1.0);
    assert_eq!(t.keys().iter().map(|k| k.time).collect::<Vec<_>>(), [0.0, 1.0]);
}

#[test]
fn bad_keys_are_refused_when_building() {
    let key = |time: f64, n: usize| KeyFrame::new(time, vec![DVec2::ZERO; n]);
    assert!(Timeline::with_keys(vec![h(0)], vec![key(1.0, 1), key(0.0, 1)]).is_ok());
    assert!(Timeline::with_keys(vec![h(0)], vec![key(1.0, 2)]).is_err());
    assert!(Timeline::with_keys(vec![h(0)], vec![key(1.0, 1), key(1.0, 1)]).is_err());
    assert!(Timeline::with_keys(vec![h(0)], vec![key(-1.0, 1)]).is_err());
    assert!(Timeline::with_keys(vec![h(0)], vec![key(f64::NAN, 1)]).is_err());
}

#[test]
fn fps_is_clamped() {
    let mut t = Timeline::default();
    t.set_fps(1000.0);
    assert_eq!(t.fps(), FPS_RANGE.1);
    t.set_fps(f64::NAN);
    assert_eq!(t.fps(), FPS_RANGE.1);
    t.set_fps(0.0);
    assert_eq!(t.fps(), FPS_RANGE.0);
}

#[test]
fn keys_carry_rotations_and_scales_and_kinds_follow_the_pins() {
    let pins = [Pin::advanced(Handle::Vertex(1)), h(2)];
    let mut t = Timeline::default();
    let turned =
        |r: f64, s: f64| vec![PinTarget::at(p(0.0, 0.0)).with_rotation(r).with_scale(s), PinTarget::at(p(1.0, 0.0))];
    t.add_key(0.0, &pins, &turned(0.0, 1.0)).unwrap();
    t.add_key(1.0, &pins, &turned(2.0, 4.0)).unwrap();
    t.set_interpolation(Interpolation::Linear);
    t.set_time(0.5);
    let mut out = Vec::new();
    assert!(t.targets_now(&mut out));
    assert!((out[0].rotation - 1.0).abs() < 1e-12 && (out[0].scale - 2.0).abs() < 1e-12, "{:?}", out[0]);
    assert!(t.add_key(2.0, &pins, &turned(f64::NAN, 1.0)).is_err());
    assert!(t.add_key(2.0, &pins, &turned(0.0, 0.0)).is_err());
    // The second pin becomes a bend pin: the same keys, the kind follows.
    let bent = [pins[0], Pin::bend(Handle::Vertex(2))];
    assert!(sync_now(&mut t, &bent, |_, _| panic!("no new pin")));
    assert_eq!(t.pins(), bent);
    assert_eq!(t.animation().unwrap().pins(), bent);
    assert_eq!(t.keys()[1].rotation(0), 2.0);
    // A new pin joins unturned; the turned pin keeps its turns.
    sync_now(&mut t, &[bent[0], bent[1], h(3)], |_, _| p(5.0, 5.0));
    let key = &t.keys()[1];
    assert_eq!((key.rotation(0), key.scale(0), key.rotation(2), key.scale(2)), (2.0, 4.0, 0.0, 1.0));
    assert_eq!(key.targets[2], p(5.0, 5.0));
}

#[test]
fn new_pins_wait_in_every_key_until_placed() {
    let mut t = two_keys();
    t.add_key(2.0, &[h(1), h(2)], &at(&[p(5.0, 0.0), p(6.0, 0.0)])).unwrap();
    // A new pin: provisional in every key, the reference is the old pins.
    assert_eq!(t.sync_pins(&[h(1), h(2), h(9)], |_| p(-1.0, -1.0)), Sync::Changed);
    assert_eq!(t.pending_count(), 3);
    assert!(t.keys().iter().all(|k| k.targets[2] == p(-1.0, -1.0)));
    let (pins, targets) = t.pending_reference(1).unwrap();
    assert_eq!(pins, [h(1), h(2)]);
    assert_eq!(targets, at(&[p(0.0, 1.0), p(1.0, 2.0)]).as_slice());
    // Nearest the cursor first.
    assert_eq!(t.pending_near(1.9), Some(2));
    // Another pin added meanwhile joins the same reference.
    assert_eq!(t.sync_pins(&[h(1), h(2), h(9), h(7)], |_| p(-2.0, -2.0)), Sync::Changed);
    assert_eq!(t.pending_reference(1).unwrap().0, [h(1), h(2)]);
    // Removing a pin while placements wait: place them first.
    assert_eq!(t.sync_pins(&[h(1), h(9), h(7)], |_| p(0.0, 0.0)), Sync::PlaceFirst);
    assert_eq!(t.pins().len(), 4, "nothing changed");
    // Placing a key: both new columns from the reference pose.
    t.place_pending(1, |handle| Some(if handle == h(9).handle { p(9.0, 9.0) } else { p(7.0, 7.0) }));
    assert_eq!(t.keys()[1].targets, [p(0.0, 1.0), p(1.0, 2.0), p(9.0, 9.0), p(7.0, 7.0)]);
    assert!(!t.is_pending(1) && t.pending_count() == 2);
    // Moving a pending key keeps its placements with it; replacing it drops them.
    assert_eq!(t.move_key(2, 3.0), 2);
    assert!(t.is_pending(2));
    assert_eq!(t.move_key(0, 4.0), 2);
    assert!(t.is_pending(1) && t.is_pending(2) && !t.is_pending(0));
    let four = [h(1), h(2), h(9), h(7)];
    t.add_key(3.0, &four, &at(&[p(0.0, 0.0); 4])).unwrap();
    assert!(!t.is_pending(1) && t.pending_count() == 1);
    t.delete_key(2);
    assert!(!t.has_pending());
}

#[test]
fn key_states_are_shared_until_edited() {
    let mut t = two_keys();
    let before = t.key_state().clone();
    t.set_time(0.3);
    t.set_fps(12.0);
    assert!(Arc::ptr_eq(&before, t.key_state()), "the cursor and settings are not key edits");
    t.move_key(1, 1.5);
    assert!(!Arc::ptr_eq(&before, t.key_state()));
    assert_eq!(before.keys[1].time, 1.0, "the undo copy is untouched");
    let revision = t.revision();
    t.restore_keys(before.clone());
    assert_eq!(t.keys()[1].time, 1.0);
    assert!(t.revision() > revision);
    assert!(t.animation().is_some_and(|a| a.keys()[1].time == 1.0), "the animation follows");
}
