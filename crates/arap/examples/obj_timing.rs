//! Times `read_obj` on a generated grid OBJ (`--cols C --rows R`).
use std::time::Instant;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str, default: usize| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let (cols, rows) = (arg("--cols", 400), arg("--rows", 250));
    let mut text = String::new();
    for j in 0..rows {
        for i in 0..cols {
            text.push_str(&format!("v {} {} 0\n", i as f64 * 0.04, j as f64 * 0.04));
        }
    }
    for j in 0..rows - 1 {
        for i in 0..cols - 1 {
            let a = j * cols + i + 1;
            text.push_str(&format!("f {} {} {}\nf {} {} {}\n", a, a + 1, a + cols + 1, a, a + cols + 1, a + cols));
        }
    }
    for _ in 0..3 {
        let start = Instant::now();
        let obj = arap::io::obj::read_obj(text.as_bytes()).expect("reads");
        println!(
            "{} bytes, {} vertices: read_obj {:.1} ms",
            text.len(),
            obj.mesh.vertex_count(),
            start.elapsed().as_secs_f64() * 1e3
        );
        let start = Instant::now();
        let mesh = arap::Mesh::new(obj.mesh.positions().to_vec(), obj.mesh.triangles().to_vec()).expect("mesh");
        println!("  Mesh::new alone {:.1} ms ({})", start.elapsed().as_secs_f64() * 1e3, mesh.vertex_count());
    }
}
