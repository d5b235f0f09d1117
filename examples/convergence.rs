//! The mesh volume's convergence against the integral of exact slice areas:
//! `cargo run --release --example convergence -- ROBOT A B G INTERVALS FRACTION...`
//! (orientation in degrees, Simpson's rule on INTERVALS (even) slices over the box's z, then one
//! mesh per tolerance FRACTION of the box diagonal).
use cdpr_boundary::{builtin, compute_mesh, compute_slice, MeshSpec, Robot, SliceSpec};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 7 {
        eprintln!("usage: convergence ROBOT A B G INTERVALS FRACTION...");
        std::process::exit(2);
    }
    let robot = builtin(&args[1]).unwrap_or_else(|| Robot::load(&args[1]).unwrap());
    let o = [2, 3, 4].map(|i| args[i].parse::<f64>().unwrap());
    let intervals: usize = args[5].parse().unwrap();
    let spec = MeshSpec {
        orientation_deg: o,
        ..MeshSpec::default()
    };
    let first = compute_mesh(&robot, &spec).unwrap();
    let [z0, z1] = first.bounds[2];
    let h = (z1 - z0) / intervals as f64;
    let mut simpson = 0.0;
    for i in 0..=intervals {
        let mut s = SliceSpec::z(z0 + i as f64 * h);
        s.orientation_deg = o;
        let area = compute_slice(&robot, &s).unwrap().workspace.area;
        let w = match i {
            _ if i == 0 || i == intervals => 1.0,
            _ if i % 2 == 1 => 4.0,
            _ => 2.0,
        };
        simpson += w * area;
    }
    let reference = simpson * h / 3.0;
    println!("slice integral ({intervals} intervals): {reference:.9} m^3");
    for f in &args[6..] {
        let fraction: f64 = f.parse().unwrap();
        let m = compute_mesh(
            &robot,
            &MeshSpec {
                tolerance: Some(fraction * first.diagonal()),
                ..spec.clone()
            },
        )
        .unwrap();
        let s = &m.stats;
        println!(
            "{fraction:e}: volume {:.9} error {:.2e} triangles {} tetrahedra {} fallback cells {} collapsed {} max_deviation {:.3e} m (tolerance {:.3e})",
            m.volume(),
            (m.volume() - reference).abs(),
            m.triangles.len(),
            s.tetrahedra,
            s.fallback_cells,
            s.collapsed_edges,
            s.max_deviation,
            m.tolerance
        );
    }
}
