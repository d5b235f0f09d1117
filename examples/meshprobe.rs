//! Prints a mesh's counts and measures: `cargo run --release --example meshprobe -- ROBOT [TOL [A B G]]`
//! (`ROBOT` a built-in name or a robot file; `TOL` in metres, `-` for the default).
use cdpr_boundary::{builtin, compute_mesh, MeshSpec, Robot};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let robot = builtin(&args[1]).unwrap_or_else(|| Robot::load(&args[1]).unwrap());
    let mut spec = MeshSpec::default();
    if args.len() > 2 && args[2] != "-" {
        spec.tolerance = Some(args[2].parse().unwrap());
    }
    if args.len() > 5 {
        spec.orientation_deg = [3, 4, 5].map(|i| args[i].parse().unwrap());
    }
    let t = std::time::Instant::now();
    match compute_mesh(&robot, &spec) {
        Ok(m) => {
            let s = &m.stats;
            println!(
                "{}: volume {:.9} m^3, {} triangles, {} vertices, {:.1} ms (run {:.1} ms)",
                m.robot,
                m.volume(),
                m.triangles.len(),
                m.vertices.len(),
                s.elapsed_ms,
                t.elapsed().as_secs_f64() * 1e3
            );
            println!(
                "  surfaces {} ({} planes), tetrahedra {}, surface {}, bisections {}, moves {}, fallback {}, collapsed {}, flipped {}",
                s.surfaces, s.planes, s.tetrahedra, s.surface_tetrahedra, s.bisections, s.node_moves, s.fallback_cells, s.collapsed_edges, s.flipped_edges
            );
            println!(
                "  max_deviation {:.3e} (tol {:.3e}), min angle {:.3} deg, min edge {:.3e} ({:.2e} diag), min vertex distance {:.3e}",
                s.max_deviation,
                m.tolerance,
                s.min_angle_deg,
                s.min_edge,
                s.min_edge / m.diagonal(),
                s.min_vertex_distance
            );
            if std::env::var_os("WORST").is_some() {
                let mut dev: Vec<(f64, usize)> = Vec::new();
                for (i, (t, l)) in m.triangles.iter().zip(&m.labels).enumerate() {
                    if let cdpr_boundary::PatchLabel::Minor(k) = *l {
                        let p = t.map(|v| m.vertices[v as usize]);
                        let c = [0, 1, 2].map(|x| (p[0][x] + p[1][x] + p[2][x]) / 3.0);
                        dev.push((m.minor_distance(k, c), i));
                    }
                }
                dev.sort_by(|a, b| b.0.total_cmp(&a.0));
                for &(d, i) in dev.iter().take(5) {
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
            if std::env::var_os("SHORT").is_some() {
                // The shortest edges, with their ends' surfaces (box faces are labelled apart).
                let mut edges: Vec<(f64, u32, u32)> = Vec::new();
                for t in &m.triangles {
                    for k in 0..3 {
                        let (a, b) = (t[k], t[(k + 1) % 3]);
                        if a < b {
                            let (p, q) = (m.vertices[a as usize], m.vertices[b as usize]);
                            let d = (0..3).map(|i| (p[i] - q[i]).powi(2)).sum::<f64>().sqrt();
                            edges.push((d, a, b));
                        }
                    }
                }
                edges.sort_by(|x, y| x.0.total_cmp(&y.0));
                for &(d, a, b) in edges.iter().take(4) {
                    println!("short {d:.3e}");
                    for v in [a, b] {
                        let deg = m.triangles.iter().filter(|t| t.contains(&v)).count();
                        println!(
                            "    {:?} {:?} ({deg} triangles)",
                            m.vertices[v as usize], m.vertex_surfaces[v as usize]
                        );
                    }
                }
            }
            for c in &s.cuts {
                println!(
                    "  cut z {:.5}: mesh {:.6} slice {:.6} diff {:.2e} allow {:.2e} regions {} {}",
                    c.z,
                    c.mesh_area,
                    c.slice_area,
                    (c.mesh_area - c.slice_area).abs(),
                    c.allowance,
                    c.mesh_regions,
                    c.slice_regions
                );
            }
        }
        Err(e) => println!("error: {e}"),
    }
}
