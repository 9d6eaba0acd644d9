//! Snapshots: a deformer read back solves bit for bit as the saved one, and
//! no truncation or damage of the bytes panics.

use glam::DVec2;

use super::{HEADER_LEN, checksum};
use crate::{DeformMode, DeformOptions, Deformer, Error, Handle, Pin, PinTarget, shapes};

/// A bar with a pin of each kind (a vertex and a barycentric point among
/// them) and starch over half of it.
fn pinned_bar(options: DeformOptions) -> Deformer {
    let mesh = shapes::bar(4.0, 1.0, 12, 3).expect("a bar");
    let stiffness: Vec<f64> = mesh.positions().iter().map(|p| if p.x > 2.0 { 0.7 } else { 0.0 }).collect();
    let near = |x: f64, y: f64| mesh.nearest_vertex(DVec2::new(x, y));
    let (triangle, bary) = mesh.locate(DVec2::new(1.7, 0.6)).expect("inside");
    let pins = [
        Pin::position(Handle::Vertex(near(0.0, 0.0))),
        Pin::advanced(Handle::Point { triangle, bary }),
        Pin::bend(Handle::Vertex(near(3.0, 0.5))),
        Pin::position(Handle::Vertex(near(4.0, 1.0))),
    ];
    let mut deformer = Deformer::new(mesh, options).expect("a deformer");
    deformer.set_stiffness(&stiffness).expect("a field");
    deformer.set_pins(&pins).expect("pins");
    deformer
}

fn targets(deformer: &Deformer) -> Vec<PinTarget> {
    let mesh = deformer.mesh();
    let rest: Vec<DVec2> =
        deformer.pins().iter().map(|p| p.handle.position(mesh, mesh.positions()).expect("fits")).collect();
    vec![
        PinTarget::at(rest[0] + DVec2::new(-0.3, 0.4)),
        PinTarget::at(rest[1] + DVec2::new(0.1, 0.2)).with_rotation(0.4).with_scale(1.1),
        PinTarget::at(rest[2]).with_rotation(-0.6),
        PinTarget::at(rest[3] + DVec2::new(0.5, -0.2)),
    ]
}

fn solve(deformer: &mut Deformer) -> Vec<DVec2> {
    let mut out = Vec::new();
    let targets = targets(deformer);
    deformer.solve_pins_into(&targets, &mut out).expect("solves");
    out
}

/// Round trips in each mode, with low-rank updates and with the pin set's
/// own factorisations, give the same solve bit for bit, and the same bytes
/// when saved again.
#[test]
fn a_read_deformer_solves_bit_for_bit_as_the_saved_one() {
    for mode in [DeformMode::Normal, DeformMode::Rigid, DeformMode::Distort] {
        for max_low_rank_handles in [48, 0] {
            let options = DeformOptions::default().with_mode(mode).with_max_low_rank_handles(max_low_rank_handles);
            let mut original = pinned_bar(options.clone());
            assert_eq!(original.uses_low_rank_updates(), max_low_rank_handles > 0);
            let bytes = original.to_bytes();
            let mut read = Deformer::from_bytes(&bytes).expect("its own bytes");
            assert_eq!(read.options(), &options);
            assert_eq!(read.pins(), original.pins());
            assert_eq!(read.stiffness(), original.stiffness());
            assert_eq!(read.uses_low_rank_updates(), original.uses_low_rank_updates());
            let (a, b) = (solve(&mut original), solve(&mut read));
            // Bit for bit (== on f64 would let -0.0 equal 0.0).
            let bits = |p: &[DVec2]| p.iter().flat_map(|v| [v.x.to_bits(), v.y.to_bits()]).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b), "{mode:?}, {max_low_rank_handles}");
            assert!(a.iter().zip(original.mesh().positions()).any(|(p, r)| (*p - *r).length() > 0.1), "it moved");
            assert_eq!(read.to_bytes(), bytes, "saved again: {mode:?}");
            let size = original.snapshot_size();
            let most = bytes.len() + 256 + 40 * original.pins().len();
            assert!((bytes.len()..=most).contains(&size), "snapshot_size {size} for {}", bytes.len());
        }
    }
}

/// A deformer without pins or starch reads back and stays at rest; the
/// snapshot is about the size of the factors.
#[test]
fn a_fresh_deformer_reads_back() {
    let mesh = shapes::disk(1.0, 6).expect("a disk");
    let original = Deformer::new(mesh.clone(), DeformOptions::default()).expect("a deformer");
    let mut read = Deformer::from_bytes(&original.to_bytes()).expect("its bytes");
    assert_eq!(read.solve(&[]).expect("no pins"), mesh.positions());
    assert_eq!(read.mesh().triangles(), mesh.triangles());
}

/// Rewrites the header's length and checksum for a changed payload, so that
/// the reader's own checks (not only the checksum) meet it.
fn resealed(mut bytes: Vec<u8>) -> Vec<u8> {
    if bytes.len() >= HEADER_LEN {
        let payload_len = (bytes.len() - HEADER_LEN) as u64;
        let sum = checksum(&bytes[HEADER_LEN..]);
        bytes[12..20].copy_from_slice(&payload_len.to_le_bytes());
        bytes[20..28].copy_from_slice(&sum.to_le_bytes());
    }
    bytes
}

fn small() -> Deformer {
    let mesh = shapes::bar(2.0, 1.0, 3, 2).expect("a bar");
    let stiffness = vec![0.25; mesh.vertex_count()];
    let (triangle, bary) = mesh.locate(DVec2::new(1.1, 0.55)).expect("inside");
    let mut deformer = Deformer::new(mesh, DeformOptions::default()).expect("a deformer");
    deformer.set_stiffness(&stiffness).expect("a field");
    deformer
        .set_pins(&[Pin::position(Handle::Vertex(0)), Pin::advanced(Handle::Point { triangle, bary })])
        .expect("pins");
    deformer
}

/// Every truncation is an error naming a part, as is, and with its header
/// made consistent again (so that the reader runs out in every part).
#[test]
fn every_truncation_is_an_error() {
    let bytes = small().to_bytes();
    for len in 0..bytes.len() {
        let plain = Deformer::from_bytes(&bytes[..len]).expect_err("truncated");
        assert!(matches!(plain, Error::BadSnapshot { .. }), "{len}: {plain:?}");
        let sealed = resealed(bytes[..len].to_vec());
        match Deformer::from_bytes(&sealed) {
            Err(Error::BadSnapshot { part, message }) => {
                assert!(!message.contains('\n') && !part.is_empty(), "{len}: {part}: {message}")
            }
            other => panic!("{len} bytes: {other:?}"),
        }
    }
}

/// Any flipped bit fails the checksum; with the checksum made right again
/// the reader either refuses the bytes or gives a deformer that solves
/// without panicking.
#[test]
fn damaged_bytes_are_errors_never_panics() {
    let deformer = small();
    let bytes = deformer.to_bytes();
    let targets = [PinTarget::at(DVec2::new(-0.5, 0.2)), PinTarget::at(DVec2::new(1.3, 0.6)).with_rotation(0.2)];
    // A small xorshift: the same flips every run.
    let mut state = 0x2545_F491_4F6C_DD1D_u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut accepted = 0;
    for at in 0..bytes.len() {
        let mut flipped = bytes.clone();
        flipped[at] ^= 1 << (next() % 8);
        let error = Deformer::from_bytes(&flipped).expect_err("a flipped bit");
        assert!(matches!(error, Error::BadSnapshot { .. }), "{at}: {error:?}");
        // Resealed, with a random byte value as well.
        for value in [flipped[at], (next() & 0xFF) as u8] {
            flipped[at] = value;
            if let Ok(mut read) = Deformer::from_bytes(&resealed(flipped.clone())) {
                accepted += 1;
                let mut out = Vec::new();
                // Any pin count it read: solve with that many targets, if it can.
                let wanted = read.pins().len();
                let _ = read.solve_pins_into(&targets[..wanted.min(2)], &mut out);
            }
        }
    }
    // Damage to a value (a coordinate, a factor entry) still reads.
    assert!(accepted > 0);
}

#[test]
fn other_bytes_name_what_is_wrong() {
    let bytes = small().to_bytes();
    let message = |bytes: &[u8]| Deformer::from_bytes(bytes).expect_err("bad").to_string();
    assert!(message(b"GIF89a").contains("fewer than a header"), "{}", message(b"GIF89a"));
    assert!(message(&[b'x'; 64]).contains("not a deformer snapshot"));
    let mut newer = bytes.clone();
    newer[8] = 2;
    assert!(message(&newer).contains("version 2, this build reads version 1"), "{}", message(&newer));
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(message(&longer).contains("truncated?"), "{}", message(&longer));
    assert!(message(&resealed(longer)).contains("1 bytes after the last part"));
    let mut damaged = bytes;
    let last = damaged.len() - 1;
    damaged[last] ^= 0x10;
    assert!(message(&damaged).contains("checksum"), "{}", message(&damaged));
}

/// The staged build runs its stages in order, one per step, and gives the
/// deformer the saved one is, bit for bit; there is nothing to step after.
#[test]
fn a_staged_build_is_the_whole_build_in_steps() {
    use crate::BuildStage;
    let mut original = pinned_bar(DeformOptions::default());
    let bytes = original.to_bytes();
    let mut build = super::DeformerSnapshot::read(&bytes).expect("its bytes").into_build();
    let mut stages = Vec::new();
    let mut read = loop {
        let stage = build.next_stage().expect("a stage left");
        stages.push(stage);
        if let Some(deformer) = build.step().expect("a stage") {
            break deformer;
        }
    };
    use BuildStage::{Finish, Mesh, Step1Factor, Step1Matrix, Step2Factor};
    assert_eq!(stages, [Mesh, Step1Matrix, Step1Factor, Step2Factor, Finish]);
    let fractions: Vec<f32> = stages.iter().map(|s| s.fraction()).collect();
    assert!(fractions.windows(2).all(|w| w[0] < w[1]) && fractions[0] == 0.0 && fractions[4] < 1.0);
    assert_eq!(build.next_stage(), None);
    assert!(matches!(build.step(), Err(Error::BadSnapshot { part: "build", .. })));
    assert_eq!(read.pins(), original.pins());
    assert_eq!(read.stiffness(), original.stiffness());
    let bits = |p: &[DVec2]| p.iter().flat_map(|v| [v.x.to_bits(), v.y.to_bits()]).collect::<Vec<_>>();
    assert_eq!(bits(&solve(&mut read)), bits(&solve(&mut original)));
    assert_eq!(read.to_bytes(), bytes);
}

/// Reads `bytes` with [`super::SnapshotRead`], counting its steps.
fn read_in_stages(bytes: &[u8]) -> (Result<super::DeformerSnapshot, Error>, usize) {
    let mut reading = super::SnapshotRead::new(bytes.to_vec());
    for steps in 1..=10 {
        match reading.step() {
            Ok(Some(snapshot)) => return (Ok(snapshot), steps),
            Ok(None) => {}
            Err(e) => return (Err(e), steps),
        }
    }
    panic!("more than 10 stages");
}

/// The staged read takes three steps and gives the deformer the whole read
/// gives, bit for bit; every truncation (resealed, so that each stage runs
/// out) fails as the whole read does; a step after the end is an error.
#[test]
fn a_staged_read_is_the_whole_read_in_three_steps() {
    let mut original = pinned_bar(DeformOptions::default());
    let bytes = original.to_bytes();
    let (snapshot, steps) = read_in_stages(&bytes);
    assert_eq!(steps, 3);
    let mut read = snapshot.expect("its bytes").into_deformer().expect("a deformer");
    assert_eq!(solve(&mut read), solve(&mut original));
    assert_eq!(read.to_bytes(), bytes);

    let small = small().to_bytes();
    let mut failed_in = [0usize; 4];
    for len in 0..small.len() {
        let sealed = resealed(small[..len].to_vec());
        let whole = Deformer::from_bytes(&sealed).expect_err("truncated").to_string();
        let (staged, steps) = read_in_stages(&sealed);
        assert_eq!(staged.expect_err("truncated").to_string(), whole, "{len} bytes");
        failed_in[steps] += 1;
    }
    // The truncations run out in each of the three stages.
    assert!(failed_in[1..].iter().all(|&n| n > 0), "{failed_in:?}");

    let mut reading = super::SnapshotRead::new(small);
    while reading.step().expect("its bytes").is_none() {}
    assert!(matches!(reading.step(), Err(Error::BadSnapshot { .. })));
}
