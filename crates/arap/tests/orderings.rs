//! The orderings of `arap-sparse` on the matrices the deformer really
//! factors (its own tests use matrices of the same stencils with random
//! values).

use arap::{DeformOptions, Deformer, shapes};
use arap_sparse::{Ordering, SymbolicCholesky, nested_dissection};

#[test]
fn nested_dissection_beats_amd_on_the_deformer_matrices_of_a_10k_disk() {
    let mesh = shapes::disk(1.0, 57).expect("disk");
    let coords: Vec<[f64; 2]> = mesh.positions().iter().map(|p| [p.x, p.y]).collect();
    let deformer = Deformer::new(mesh, DeformOptions::default()).expect("deformer");
    let (_, step2) = deformer.debug_matrices();
    let step1 = deformer.debug_similarity_complex();
    let nnz = |name: &str, nd: Result<SymbolicCholesky, _>, amd: Result<SymbolicCholesky, _>| {
        let (nd, amd) = (nd.expect("valid").nnz_l(), amd.expect("square").nnz_l());
        eprintln!("10k disk, {name}: nnz(L) ND {nd}, AMD {amd}");
        assert!(nd < amd, "{name}: ND {nd} vs AMD {amd}");
    };
    let perm = nested_dissection(&step2, &coords, 1);
    nnz("step 2", SymbolicCholesky::with_permutation(&step2, &perm), SymbolicCholesky::new(&step2, Ordering::Amd));
    let perm = nested_dissection(&step1, &coords, 1);
    nnz("step 1", SymbolicCholesky::with_permutation(&step1, &perm), SymbolicCholesky::new(&step1, Ordering::Amd));
}
