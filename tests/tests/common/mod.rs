//! Helpers shared by the integration tests.
#![allow(dead_code, clippy::unwrap_used)]

use arap::{DVec2, DeformOptions, Deformer, Handle, Mesh, shapes};

/// The sample meshes every invariant is checked on.
pub fn sample_meshes() -> Vec<(&'static str, Mesh)> {
    vec![
        ("bar", shapes::bar(4.0, 1.0, 16, 4).unwrap()),
        ("annulus", shapes::annulus(0.5, 1.0, 3, 32).unwrap()),
        ("disk", shapes::disk(1.0, 6).unwrap()),
        ("figure", shapes::figure(24).unwrap()),
    ]
}

/// The same mesh with every vertex mapped by `f`.
pub fn map_mesh(mesh: &Mesh, f: impl Fn(DVec2) -> DVec2) -> Mesh {
    Mesh::new(mesh.positions().iter().map(|&p| f(p)).collect(), mesh.triangles().to_vec()).unwrap()
}

/// Three or more vertex handles spread over the mesh (extreme vertices).
pub fn spread_handles(mesh: &Mesh) -> Vec<Handle> {
    let p = mesh.positions();
    let pick =
        |key: &dyn Fn(DVec2) -> f64| (0..p.len()).max_by(|&a, &b| key(p[a]).total_cmp(&key(p[b]))).unwrap() as u32;
    let mut handles = vec![
        Handle::Vertex(pick(&|q| -q.x)),
        Handle::Vertex(pick(&|q| q.x)),
        Handle::Vertex(pick(&|q| q.y + 0.3 * q.x)),
    ];
    handles.dedup();
    handles
}

/// Deforms `mesh` with `handles` moved to `targets` (default options).
pub fn deform(mesh: &Mesh, handles: &[Handle], targets: &[DVec2]) -> Vec<DVec2> {
    let mut deformer = Deformer::new(mesh.clone(), DeformOptions::default()).unwrap();
    deformer.set_handles(handles).unwrap();
    deformer.solve(targets).unwrap()
}

/// The largest distance between corresponding points.
pub fn max_distance(a: &[DVec2], b: &[DVec2]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(p, q)| p.distance(*q)).fold(0.0, f64::max)
}

/// Rest positions of the handles.
pub fn handle_points(mesh: &Mesh, handles: &[Handle]) -> Vec<DVec2> {
    handles.iter().map(|h| h.position(mesh, mesh.positions()).unwrap()).collect()
}

/// Two `cols` x `rows` bars of 2 x 1 meeting corner to corner at vertex 0
/// of the first (a bow-tie, which the solver splits into two copies of that
/// vertex); the second is the first turned by 180 degrees about the origin.
/// Returns the mesh and the map from the first bar's vertices to the second's.
pub fn bow_tie(cols: u32, rows: u32) -> (Mesh, impl Fn(u32) -> u32) {
    let bar = shapes::bar(2.0, 1.0, cols, rows).unwrap();
    let n = bar.vertex_count() as u32;
    let mut positions: Vec<DVec2> = bar.positions().to_vec();
    positions.extend(bar.positions().iter().skip(1).map(|p| -*p));
    let second = move |v: u32| if v == 0 { 0 } else { v + n - 1 };
    let mut triangles = bar.triangles().to_vec();
    triangles.extend(bar.triangles().iter().map(|t| t.map(second)));
    (Mesh::new(positions, triangles).unwrap(), second)
}
