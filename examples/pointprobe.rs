//! Minors near a point of a mesh: `cargo run --release --example pointprobe -- ROBOT X Y Z [R]`.
use cdpr_boundary::{builtin, compute_mesh, MeshSpec, Robot};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let robot = builtin(&args[1]).unwrap_or_else(|| Robot::load(&args[1]).unwrap());
    let p: [f64; 3] = [2, 3, 4].map(|i| args[i].parse().unwrap());
    let r: f64 = args.get(5).map(|s| s.parse().unwrap()).unwrap_or(0.01);
    let m = compute_mesh(&robot, &MeshSpec::default()).unwrap();
    for k in 0..m.minor_cables.len() {
        let d = m.minor_distance(k, p);
        if d < r {
            println!("minor {k} cables {:?}: distance {d:.3e}", m.minor_cables[k]);
        }
    }
    let mut near: Vec<(f64, usize)> = m
        .vertices
        .iter()
        .enumerate()
        .map(|(i, v)| {
            (
                ((v[0] - p[0]).powi(2) + (v[1] - p[1]).powi(2) + (v[2] - p[2]).powi(2)).sqrt(),
                i,
            )
        })
        .filter(|x| x.0 < r)
        .collect();
    near.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (d, i) in near.iter().take(40) {
        println!(
            "  vertex {i} at {d:.2e}: {:?} {:?}",
            m.vertices[*i], m.vertex_surfaces[*i]
        );
    }
}
