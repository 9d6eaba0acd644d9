//! The orderings of `arap-sparse` on the matrices the deformer really
//! factors (its own tests use matrices of the same stencils with random
//! values).

use arap::sparse::{Ordering, SymbolicCholesky, nested_dissection, real_pattern};
use arap::{DeformOptions, Deformer, shapes};

#[test]
fn nested_dissection_beats_amd_on_the_deformer_matrices_of_a_10k_disk() {
    let mesh = shapes::disk(1.0, 57).expect("disk");
    let coords: Vec<[f64; 2]> = mesh.positions().iter().map(|p| [p.x, p.y]).collect();
    let deformer = Deformer::new(mesh, DeformOptions::default()).expect("deformer");
    let (_, step2) = deformer.debug_matrices();
    let step1 = real_pattern(&deformer.debug_similarity_complex()).expect("pattern");
    for (name, a) in [("step 2", &step2), ("step 1", &step1)] {
        let perm = nested_dissection(a, &coords, 1);
        let nd = SymbolicCholesky::with_permutation(a, &perm).expect("valid").nnz_l();
        let amd = SymbolicCholesky::new(a, Ordering::Amd).expect("square").nnz_l();
        eprintln!("10k disk, {name}: nnz(L) ND {nd}, AMD {amd}");
        assert!(nd < amd, "{name}: ND {nd} vs AMD {amd}");
    }
}
