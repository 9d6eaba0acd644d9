//! Bends a bar: pin its left end, lift its right end, print the result.
//!
//! `cargo run -p arap --example bend_bar`

use arap::{DVec2, DeformOptions, Deformer, Handle, shapes};

fn main() -> Result<(), arap::Error> {
    // A 4 x 1 bar, 16 x 4 squares; vertex r * 17 + c is column c of row r.
    let mesh = shapes::bar(4.0, 1.0, 16, 4)?;
    let columns = 17;
    // Pin both corners of the left end; drag both corners of the right end.
    let handles =
        [Handle::Vertex(0), Handle::Vertex(4 * columns), Handle::Vertex(16), Handle::Vertex(4 * columns + 16)];
    let mut deformer = Deformer::new(mesh, DeformOptions::default())?;
    deformer.set_handles(&handles)?;

    // Each "frame" lifts the right end further; only substitutions run here.
    let mut out = Vec::new();
    for frame in 0..=4 {
        let lift = 0.5 * f64::from(frame);
        // The right end rises and turns, staying one unit tall.
        let bottom = DVec2::new(4.0 - 0.3 * lift, lift);
        let top = bottom + DVec2::new(-0.2 * lift, 1.0).normalize();
        let targets = [DVec2::new(0.0, 0.0), DVec2::new(0.0, 1.0), bottom, top];
        deformer.solve_into(&targets, &mut out)?;
        let middle = out[2 * columns as usize + 8];
        println!("frame {frame}: right end lifted {lift:.1}, middle of the bar at ({:.3}, {:.3})", middle.x, middle.y);
    }
    Ok(())
}
