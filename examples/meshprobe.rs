//! Prints a mesh's counts, extent and largest patches: `cargo run --release --example meshprobe -- ROBOT [TOL [A B G]]`.
use cdpr_boundary::{builtin, compute_mesh, MeshSpec, Robot};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let robot = builtin(&args[1]).unwrap_or_else(|| Robot::load(&args[1]).unwrap());
    let mut spec = MeshSpec::default();
    if args.len() > 2 {
        spec.tolerance = Some(args[2].parse().unwrap());
    }
    if args.len() > 5 {
        spec.orientation_deg = [3, 4, 5].map(|i| args[i].parse().unwrap());
    }
    match compute_mesh(&robot, &spec) {
        Ok(m) => {
            let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
            for v in &m.vertices {
                for k in 0..3 {
                    lo[k] = lo[k].min(v[k]);
                    hi[k] = hi[k].max(v[k]);
                }
            }
            println!("extent {lo:?} {hi:?} bounds {:?}", m.bounds);
            if let Ok(z) = std::env::var("ZABOVE") {
                let z: f64 = z.parse().unwrap();
                for (v, s) in m
                    .vertices
                    .iter()
                    .zip(&m.vertex_surfaces)
                    .filter(|(v, _)| v[2] > z)
                    .take(10)
                {
                    println!("  high vertex {v:?} on {s:?}");
                }
            }
            if let Ok(p) = std::env::var("NEAR") {
                let p: Vec<f64> = p.split(',').map(|x| x.parse().unwrap()).collect();
                for (i, (v, s)) in m.vertices.iter().zip(&m.vertex_surfaces).enumerate() {
                    let d = ((v[0] - p[0]).powi(2) + (v[1] - p[1]).powi(2) + (v[2] - p[2]).powi(2))
                        .sqrt();
                    if d < 1e-3 {
                        println!("  near vertex {i} {v:?} on {s:?} ({d:e} away)");
                    }
                }
            }
            if std::env::var("WORST").is_ok() {
                let mut dev: Vec<(f64, usize)> = Vec::new();
                for (i, (t, l)) in m.triangles.iter().zip(&m.labels).enumerate() {
                    if let cdpr_boundary::PatchLabel::Minor(k) = *l {
                        let p = t.map(|v| m.vertices[v as usize]);
                        let c = [0, 1, 2].map(|x| (p[0][x] + p[1][x] + p[2][x]) / 3.0);
                        dev.push((m.minor_distance(k, c), i));
                    }
                }
                dev.sort_by(|a, b| b.0.total_cmp(&a.0));
                for &(d, i) in dev.iter().take(12) {
                    let t = m.triangles[i];
                    println!("dev {d:.3e} tri {i} on {:?}", m.labels[i]);
                    for v in t {
                        println!(
                            "    {:?} {:?}",
                            m.vertices[v as usize], m.vertex_surfaces[v as usize]
                        );
                    }
                }
            }
            let mut pa = m.patch_areas();
            pa.sort_by(|a, b| b.1.total_cmp(&a.1));
            println!("patches {:?}", &pa[..pa.len().min(12)]);
            println!(
                "{}: V={} T={} vol={:.12} area={:.6} stats={:?} comps={:?}",
                m.robot,
                m.vertices.len(),
                m.triangles.len(),
                m.volume(),
                m.area(),
                m.stats,
                m.components()
            )
        }
        Err(e) => println!("error: {e}"),
    }
}
