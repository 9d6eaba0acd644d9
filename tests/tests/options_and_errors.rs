//! The deformer's options do what they say, and bad values and bad input are
//! errors of the right kind with one readable line.
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod common;

use arap::io::obj::ObjMesh;
use arap::{DVec2, DeformOptions, Deformer, Error, FactorOrdering, Handle, shapes};
use common::*;

/// Every ordering factors the same matrices: the results agree to rounding,
/// on the low-rank path and on the direct one.
#[test]
fn every_factor_ordering_gives_the_same_deformation() {
    let mesh = shapes::figure(24).unwrap();
    let handles = spread_handles(&mesh);
    let targets: Vec<DVec2> = handle_points(&mesh, &handles)
        .iter()
        .enumerate()
        .map(|(i, p)| *p + DVec2::new(0.3 * i as f64, -0.2 + 0.1 * i as f64))
        .collect();
    for max_low_rank_handles in [48, 0] {
        let solve = |ordering: FactorOrdering| {
            let options =
                DeformOptions::default().with_ordering(ordering).with_max_low_rank_handles(max_low_rank_handles);
            let mut deformer = Deformer::new(mesh.clone(), options).unwrap();
            deformer.set_handles(&handles).unwrap();
            assert_eq!(deformer.uses_low_rank_updates(), max_low_rank_handles > 0);
            deformer.solve(&targets).unwrap()
        };
        let automatic = solve(FactorOrdering::Automatic);
        assert!(max_distance(&automatic, mesh.positions()) > 0.05 * mesh.diagonal(), "a non-trivial pose");
        for ordering in [FactorOrdering::MinimumDegree, FactorOrdering::NestedDissection, FactorOrdering::Natural] {
            let error = max_distance(&solve(ordering), &automatic);
            assert!(error < 1e-9 * mesh.diagonal(), "{ordering:?}, low rank up to {max_low_rank_handles}: {error}");
        }
    }
}

/// The handle weight is used: a handle's distance to its target shrinks
/// like `1 / w²`.
#[test]
fn a_larger_handle_weight_pins_handles_closer() {
    let mesh = shapes::bar(4.0, 1.0, 16, 4).unwrap();
    let handles = [Handle::Vertex(0), Handle::Vertex(16)];
    // Stretching the bar by half pulls the handles off their targets.
    let targets = [DVec2::ZERO, DVec2::new(6.0, 0.0)];
    let miss = |weight: f64| {
        let mut deformer = Deformer::new(mesh.clone(), DeformOptions::default().with_handle_weight(weight)).unwrap();
        deformer.set_handles(&handles).unwrap();
        let out = deformer.solve(&targets).unwrap();
        out[16].distance(targets[1])
    };
    let (loose, default, stiff) = (miss(10.0), miss(1000.0), miss(1e4));
    assert!(default < 1e-4 * mesh.diagonal(), "{default}");
    // 1 / w²: a factor 1e4 from w = 10 to 1000, 100 from 1000 to 1e4 (with room for rounding).
    assert!(loose > 3e3 * default, "{loose} vs {default}");
    assert!(default > 30.0 * stiff, "{default} vs {stiff}");
}

#[test]
fn a_bad_handle_weight_is_an_option_error_naming_it() {
    for weight in [0.0, -2.0, f64::NAN, f64::INFINITY] {
        let result = Deformer::new(shapes::disk(1.0, 3).unwrap(), DeformOptions::default().with_handle_weight(weight));
        let error = result.unwrap_err();
        assert!(matches!(error, Error::BadOption { option: "handle_weight", .. }), "{weight}: {error:?}");
        let message = error.to_string();
        assert!(message.starts_with("option handle_weight: ") && !message.contains('\n'), "{message}");
    }
}

#[test]
fn handle_errors_name_the_handle_by_its_place_in_the_list_or_not_at_all() {
    let mesh = shapes::bar(4.0, 1.0, 8, 2).unwrap();
    let mut deformer = Deformer::new(mesh.clone(), DeformOptions::default()).unwrap();
    let bad = Handle::Vertex(1000);
    let error = deformer.set_handles(&[Handle::Vertex(0), Handle::Vertex(1), bad]).unwrap_err();
    assert_eq!(error, Error::HandleVertexOutOfRange { handle: Some(2), vertex: 1000, vertex_count: 27 });
    assert_eq!(error.to_string(), "handle 2 is on vertex 1000, but the mesh has only 27 vertices");
    // A handle on its own has no place in a list: no made-up index.
    let alone = bad.position(&mesh, mesh.positions()).unwrap_err();
    assert_eq!(alone, Error::HandleVertexOutOfRange { handle: None, vertex: 1000, vertex_count: 27 });
    assert_eq!(alone.to_string(), "the handle is on vertex 1000, but the mesh has only 27 vertices");
    let point = Handle::Point { triangle: 3, bary: [0.5, 0.5, 0.5] };
    assert!(matches!(point.position(&mesh, mesh.positions()), Err(Error::BadBarycentric { handle: None, .. })));
}

#[test]
fn mismatched_counts_are_count_errors_not_parse_errors() {
    let mesh = shapes::bar(1.0, 1.0, 1, 1).unwrap();
    let error = ObjMesh::from_mesh(mesh, Some(vec![DVec2::ZERO; 3])).unwrap_err();
    assert_eq!(error, Error::CountMismatch { what: "texture coordinates", got: 3, per: "vertices", expected: 4 });
    assert_eq!(error.to_string(), "3 texture coordinates for 4 vertices");
}

#[test]
fn a_bad_frame_rate_is_an_option_error() {
    let keys = vec![arap::animation::KeyFrame::new(0.0, vec![DVec2::ZERO])];
    let animation = arap::animation::Animation::new(vec![Handle::Vertex(0)], keys).unwrap();
    for fps in [0.0, -30.0, f64::NAN] {
        let error = animation.frame_times(fps).unwrap_err();
        assert!(matches!(error, Error::BadOption { option: "fps", .. }), "{fps}: {error:?}");
    }
    assert_eq!(animation.frame_times(30.0).unwrap(), vec![0.0]);
}

/// A factor larger than the memory limit is refused, before it is
/// allocated, with the size the symbolic analysis gives and one line that
/// says what to do; the size it reports is the one it checks: with the limit
/// raised to it, that factor is accepted.
#[test]
fn a_factor_over_the_memory_limit_is_refused_with_its_size() {
    let mesh = shapes::disk(1.0, 57).unwrap(); // about 10k vertices
    let n = mesh.vertex_count() as u64;
    let mut limit = 1_000_000;
    let mut refusals = Vec::new();
    let accepted = loop {
        match Deformer::new(mesh.clone(), DeformOptions::default().with_memory_limit(Some(limit))) {
            Ok(deformer) => break deformer,
            Err(Error::OutOfMemory { bytes, limit: Some(reported) }) => {
                assert_eq!(reported, limit);
                assert!(bytes > limit, "{bytes} <= {limit}");
                // At least the diagonal, at most a dense complex factor.
                assert!(bytes >= 8 * n && bytes <= 16 * n * n, "{bytes} for {n} vertices");
                let message = Error::OutOfMemory { bytes, limit: Some(reported) }.to_string();
                assert!(
                    message.contains(" MB") && message.contains("simplify") && !message.contains('\n'),
                    "{message}"
                );
                refusals.push(bytes);
                limit = bytes;
            }
            Err(other) => panic!("{other:?}"),
        }
        assert!(refusals.len() <= 2, "two factors, so at most two refusals: {refusals:?}");
    };
    assert!(!refusals.is_empty() && refusals[0] > 1_000_000);
    let big = Error::OutOfMemory { bytes: 2_600_000_000, limit: None }.to_string();
    assert!(big.contains("needs 2.6 GB of memory") && big.contains("browser tab"), "{big}");
    // Within its limit it deforms as without one.
    let mut deformer = accepted;
    let mut free = Deformer::new(mesh.clone(), DeformOptions::default()).unwrap();
    let handles = spread_handles(&mesh);
    let targets: Vec<DVec2> = handle_points(&mesh, &handles).iter().map(|p| *p * 1.1).collect();
    deformer.set_handles(&handles).unwrap();
    free.set_handles(&handles).unwrap();
    assert_eq!(deformer.solve(&targets).unwrap(), free.solve(&targets).unwrap());
}
