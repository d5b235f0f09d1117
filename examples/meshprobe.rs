use cdpr_boundary::{builtin, compute_mesh, MeshSpec, Robot};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let robot = builtin(&args[1]).unwrap_or_else(|| Robot::load(&args[1]).unwrap());
    let mut spec = MeshSpec::default();
    if args.len() > 2 {
        spec.tolerance = Some(args[2].parse().unwrap());
    }
    if args.len() > 5 {
        spec.orientation_deg = [
            args[3].parse().unwrap(),
            args[4].parse().unwrap(),
            args[5].parse().unwrap(),
        ];
    }
    match compute_mesh(&robot, &spec) {
        Ok(m) => println!(
            "{}: V={} T={} vol={:.12} area={:.6} stats={:?} comps={:?}",
            m.robot,
            m.vertices.len(),
            m.triangles.len(),
            m.volume(),
            m.area(),
            m.stats,
            m.components()
        ),
        Err(e) => println!("error: {e}"),
    }
}
