//! The 3-D mesh: analytic volumes, watertightness and orientation, vertices on their surfaces
//! against determinants of the structure matrix computed directly, and the volume against the
//! integral of exact slice areas.

use cdpr_boundary::{
    builtin, check_mesh, compute_mesh, compute_slice, rotation_matrix, structure_matrix, Mesh,
    MeshSpec, PatchLabel, Pose, Robot, SliceSpec, Surface,
};
use std::process::Command;

/// Runs the real binary in `dir`.
fn bin(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cdpr-boundary"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

fn mesh(robot: &Robot, spec: &MeshSpec) -> Mesh {
    let m = compute_mesh(robot, spec).unwrap();
    check_mesh(&m).unwrap();
    m
}

/// Every closed surface here is a sphere: one component, Euler characteristic 2.
fn assert_sphere(m: &Mesh) {
    assert_eq!(m.components().len(), 1, "{:?}", m.components());
    assert_eq!(m.components()[0].1, 2);
}

#[test]
fn point_cube_has_volume_one() {
    let m = mesh(&builtin("point-cube").unwrap(), &MeshSpec::default());
    assert!((m.volume() - 1.0).abs() < 1e-9, "{}", m.volume());
    assert!((m.area() - 6.0).abs() < 1e-9, "{}", m.area());
    assert!(m.stats.max_deviation < 1e-12);
    assert_eq!(m.stats.corners, 8);
    assert_sphere(&m);
    // Six planar patches: the vertices of each label lie on one plane x, y or z = ±0.5.
    let mut planes = std::collections::BTreeSet::new();
    for (t, l) in m.triangles.iter().zip(&m.labels) {
        let PatchLabel::Minor(_) = l else {
            panic!("the cube is inside the box")
        };
        let v = t.map(|i| m.vertices[i as usize]);
        let axis = (0..3)
            .find(|&k| {
                v.iter()
                    .all(|p| (p[k].abs() - 0.5).abs() < 1e-12 && p[k] * v[0][k] > 0.0)
            })
            .expect("every triangle on a face of the cube");
        planes.insert((axis, v[0][axis] > 0.0));
    }
    assert_eq!(planes.len(), 6);
}

#[test]
fn point_tetra_has_volume_one_sixth() {
    let m = mesh(&builtin("point-tetra").unwrap(), &MeshSpec::default());
    assert!((m.volume() - 1.0 / 6.0).abs() < 1e-9, "{}", m.volume());
    assert_eq!(m.stats.corners, 4);
    assert_sphere(&m);
}

#[test]
fn seven_anchors_give_their_convex_hull() {
    // The unit cube without its corner (1, 1, 1): the hull is the cube less a corner
    // tetrahedron, volume 1 − 1/6.
    let mut toml = String::from("name = \"seven\"\nkind = \"point-spatial\"\n");
    for c in 0..7 {
        let p = [c & 1, (c >> 1) & 1, (c >> 2) & 1].map(|b| b as f64);
        toml.push_str(&format!(
            "[[cables]]\nbase = [{}, {}, {}]\n",
            p[0], p[1], p[2]
        ));
    }
    let r = Robot::from_toml_str(&toml, "seven").unwrap();
    let m = mesh(&r, &MeshSpec::default());
    assert!((m.volume() - 5.0 / 6.0).abs() < 1e-9, "{}", m.volume());
    assert_sphere(&m);
}

/// The volume by Simpson's rule over `levels` (even) exact slices between z0 and z1.
fn slice_volume(robot: &Robot, orientation: [f64; 3], z0: f64, z1: f64, levels: usize) -> f64 {
    let h = (z1 - z0) / levels as f64;
    let mut s = 0.0;
    for i in 0..=levels {
        let mut spec = SliceSpec::z(z0 + i as f64 * h);
        spec.orientation_deg = orientation;
        let a = compute_slice(robot, &spec).unwrap().workspace.area;
        let w = if i == 0 || i == levels {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        s += w * a;
    }
    s * h / 3.0
}

/// Vertices on minors, checked with the structure matrix's own determinants: the
/// first-order distance |Δ|/‖∇Δ‖ (central differences) at most 1e-10 of the box diagonal. At an
/// effective anchor a_i − R b_i of one of the minor's cables the cable's column (scaled by its
/// length) vanishes, so every such minor does: there the gradient vanishes too and the estimate
/// means nothing, and the vertex counts as on the minor when it is within the limit of it.
fn assert_vertices_on_minors(robot: &Robot, m: &Mesh, orientation: [f64; 3]) {
    let limit = 1e-10 * m.diagonal();
    let rot = rotation_matrix(orientation);
    let anchors: Vec<[f64; 3]> = robot
        .cables
        .iter()
        .map(|c| {
            let b = rot * nalgebra::Vector3::from(c.platform);
            [0, 1, 2].map(|x| c.base[x] - b[x])
        })
        .collect();
    let at_anchor = |v: [f64; 3], k: usize| {
        m.minor_cables[k].iter().any(|&c| {
            let a = anchors[c - 1];
            (0..3).map(|x| (v[x] - a[x]).powi(2)).sum::<f64>().sqrt() <= limit
        })
    };
    let det = |p: [f64; 3], k: usize| {
        let a = structure_matrix(
            robot,
            &Pose {
                position: p,
                orientation_deg: orientation,
            },
        )
        .unwrap();
        let cols: Vec<usize> = m.minor_cables[k].iter().map(|c| c - 1).collect();
        a.select_columns(&cols).determinant()
    };
    let mut checked = 0;
    for (i, (v, on)) in m.vertices.iter().zip(&m.vertex_surfaces).enumerate() {
        if i % 7 != 0 {
            continue;
        }
        for s in on {
            let Surface::Minor(k) = *s else { continue };
            if at_anchor(*v, k) {
                checked += 1;
                continue;
            }
            let h = 1e-5 * m.diagonal();
            let g: Vec<f64> = (0..3)
                .map(|x| {
                    let (mut a, mut b) = (*v, *v);
                    a[x] += h;
                    b[x] -= h;
                    (det(a, k) - det(b, k)) / (2.0 * h)
                })
                .collect();
            let gn = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            let d = det(*v, k).abs() / gn;
            assert!(
                d <= limit,
                "vertex {v:?} is {d:e} m from minor {k} (limit {limit:e})"
            );
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked}");
}

/// A sphere (closed, one component, χ = 2), every vertex on its minors by determinants computed
/// directly, and the volume within 0.5 % of the integral of exact slice areas over `z`
/// (Simpson, 65 levels).
fn assert_closed_exact_with_the_slices_volume(
    r: &Robot,
    m: &Mesh,
    orientation: [f64; 3],
    z: [f64; 2],
) {
    assert_sphere(m);
    assert_vertices_on_minors(r, m, orientation);
    let reference = slice_volume(r, orientation, z[0], z[1], 64);
    let err = (m.volume() - reference).abs() / reference;
    assert!(
        err < 5e-3,
        "mesh {} slices {reference}: {err:e}",
        m.volume()
    );
}

#[test]
fn kntu8_is_closed_exact_and_has_the_slices_volume() {
    let r = builtin("kntu8").unwrap();
    let m = mesh(&r, &MeshSpec::default());
    let z = m.bounds[2];
    assert_closed_exact_with_the_slices_volume(&r, &m, [0.0; 3], z);
}

/// Regression: on kntu8 a crease point's Newton iteration was drawn to an effective anchor lying
/// in a diagonal face's plane (3 cells fanned), corners on the anchors' plane z = −0.45, where
/// most minors vanish, had a singular Jacobian, and tongues and four-patch corners were
/// chamfered (9): the mesh was 4.7 mm off its surfaces at a 0.17 mm tolerance. Now every cell
/// is resolved, every corner sharp, and every triangle within the tolerance.
#[test]
fn kntu8_mesh_is_within_its_tolerance_everywhere() {
    let m = mesh(&builtin("kntu8").unwrap(), &MeshSpec::default());
    let s = &m.stats;
    assert_eq!((s.unresolved_cells, s.chamfered_corners), (0, 0), "{s:?}");
    assert!(s.corners >= 12, "{s:?}");
    assert!(
        s.max_deviation <= m.tolerance * (1.0 + 1e-9),
        "{} > {}",
        s.max_deviation,
        m.tolerance
    );
}

#[test]
fn kntu8_rotated_is_closed_and_has_the_slices_volume() {
    let r = builtin("kntu8").unwrap();
    let o = [10.0, -5.0, 20.0];
    let m = mesh(
        &r,
        &MeshSpec {
            orientation_deg: o,
            ..MeshSpec::default()
        },
    );
    let z = m.bounds[2];
    assert_closed_exact_with_the_slices_volume(&r, &m, o, z);
}

/// Regression: halving the tolerance made the volume error of kntu8 at (10°, −5°, 20°) grow
/// (1.3e-6 → 3.6e-5 m³ against a 65-level slice integral), for two reasons: that integral was
/// itself 5e-5 m³ off (the slice area has kinks in z, where Simpson's rule converges slowly; 1024
/// intervals agree with 2048 to 3e-8 m³), and the mesh took a corner of its tip from seven cells
/// away (2.2 mm off at the default tolerance). Now each halving of the tolerance, from 1e-3 of the
/// box diagonal to 6.25e-5, shrinks the error against an accurate reference: the integral over
/// 1024 slice intervals for kntu8 and rotated kntu8, and for ipanema1, whose slices between its
/// floor and ceiling anchors (z = 0 and 2 m) all have one area, that area times 2 m.
#[test]
fn halving_the_tolerance_shrinks_the_volume_error() {
    let ipanema1 = builtin("ipanema1").unwrap();
    let area = |z: f64| {
        compute_slice(&ipanema1, &SliceSpec::z(z))
            .unwrap()
            .workspace
            .area
    };
    let a = area(1.0);
    for z in [1e-3, 0.37, 1.61, 2.0 - 1e-3] {
        assert!((area(z) - a).abs() <= 1e-12 * a, "ipanema1 at z = {z}");
    }
    let cases = [
        ("kntu8", [0.0; 3], None),
        ("kntu8", [10.0, -5.0, 20.0], None),
        ("ipanema1", [0.0; 3], Some(2.0 * a)),
    ];
    for (name, o, exact) in cases {
        let r = builtin(name).unwrap();
        let run = |fraction: Option<f64>| {
            let spec = MeshSpec {
                orientation_deg: o,
                ..MeshSpec::default()
            };
            let diagonal = mesh(&r, &spec).diagonal();
            mesh(
                &r,
                &MeshSpec {
                    tolerance: fraction.map(|f| f * diagonal),
                    ..spec
                },
            )
        };
        let reference = exact.unwrap_or_else(|| {
            let z = run(None).bounds[2];
            slice_volume(&r, o, z[0], z[1], 1024)
        });
        let errors: Vec<f64> = [1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5]
            .iter()
            .map(|&f| (run(Some(f)).volume() - reference).abs())
            .collect();
        eprintln!("{name} {o:?}: errors {errors:?} m^3 at 1e-3 .. 6.25e-5 of the diagonal");
        for w in errors.windows(2) {
            assert!(w[1] < w[0], "{name} {o:?}: errors {errors:?}");
        }
    }
}

/// Regression: on kntu8 at (10°, −5°, 20°) five patches meet within a centimetre at the tip of
/// the workspace near (−0.48, −0.47, −0.46), a third of a cell: 2 corners were chamfered, 3 cells
/// unresolved, and a corner taken from seven cells away (2.2 mm off at a 0.17 mm tolerance).
/// The tetrahedra there are refined now, and every triangle is within the tolerance.
#[test]
fn rotated_kntu8_mesh_is_within_its_tolerance_everywhere() {
    let spec = MeshSpec {
        orientation_deg: [10.0, -5.0, 20.0],
        ..MeshSpec::default()
    };
    let m = mesh(&builtin("kntu8").unwrap(), &spec);
    let s = &m.stats;
    assert_eq!(
        (s.unresolved_cells, s.chamfered_corners, s.distant_corners),
        (0, 0, 0),
        "{s:?}"
    );
    assert!(s.refined_tetrahedra > 0, "{s:?}");
    // Cuts through the tip (0.24, 0.21 and 0.26 mm from the slices).
    let r = builtin("kntu8").unwrap();
    assert_cuts_match(&r, spec.orientation_deg, &[-0.47, -0.46, -0.455]);
    assert!(
        s.max_deviation <= m.tolerance * (1.0 + 1e-9),
        "{} > {}",
        s.max_deviation,
        m.tolerance
    );
}

#[test]
fn planar_robots_are_refused() {
    let e = compute_mesh(&builtin("kntu-planar").unwrap(), &MeshSpec::default()).unwrap_err();
    assert!(e.to_string().contains("planar"), "{e}");
    assert_eq!(e.class(), cdpr_boundary::ErrorClass::BadInput);
}

#[test]
fn mesh_command_writes_stl_and_json() {
    let d = std::env::temp_dir().join(format!("cdpr-mesh-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let o = bin(&d, &["mesh", "--robot", "point-tetra", "--no-timing"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stl = std::fs::read(d.join("out/point-tetra.stl")).unwrap();
    let n = u32::from_le_bytes([stl[80], stl[81], stl[82], stl[83]]) as usize;
    assert_eq!(stl.len(), 84 + 50 * n, "binary STL layout");
    let read = stl_io::read_stl(&mut std::io::Cursor::new(&stl)).unwrap();
    assert_eq!(read.faces.len(), n, "stl_io reads every triangle back");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/point-tetra.json")).unwrap())
            .unwrap();
    assert_eq!(json["schema"], "cdpr-boundary/mesh/1");
    assert_eq!(json["triangles"].as_u64().unwrap() as usize, n);
    assert!((json["volume"].as_f64().unwrap() - 1.0 / 6.0).abs() < 1e-9);
    assert_eq!(json["components"][0]["euler_characteristic"], 2);
    // Deterministic: the same request gives the same bytes.
    let o = bin(
        &d,
        &[
            "mesh",
            "--robot",
            "point-tetra",
            "--no-timing",
            "-o",
            "again.stl",
        ],
    );
    assert!(o.status.success());
    assert_eq!(std::fs::read(d.join("again.stl")).unwrap(), stl);
    // PLY: f64 vertices and a label per face.
    let o = bin(
        &d,
        &[
            "mesh",
            "--robot",
            "point-tetra",
            "-o",
            "t.ply",
            "-q",
            "--no-preview",
        ],
    );
    assert!(o.status.success());
    let ply = std::fs::read(d.join("t.ply")).unwrap();
    let end = ply.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    let header = String::from_utf8_lossy(&ply[..end]).to_string();
    let count = |what: &str| -> usize {
        header
            .lines()
            .find_map(|l| l.strip_prefix(&format!("element {what} ")))
            .unwrap()
            .parse()
            .unwrap()
    };
    let (nv, nf) = (count("vertex"), count("face"));
    assert_eq!(nf, n);
    assert_eq!(ply.len(), end + 24 * nv + 17 * nf, "{header}");
    // A planar robot is bad input, and nothing is written.
    let o = bin(&d, &["mesh", "--robot", "kntu-planar", "-o", "planar.stl"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!d.join("planar.stl").exists());
}

#[test]
fn ipanema1_is_closed_and_has_the_slices_volume() {
    // Anchors on the floor and the ceiling (z = 0, 2): the workspace spans the open interval,
    // and each slice inside it has the same area.
    let r = builtin("ipanema1").unwrap();
    let m = mesh(&r, &MeshSpec::default());
    // Regression: a corner found exactly at a crease point left an edge of zero length (two
    // triangles without area) and cost a retry; it is collapsed now.
    assert_eq!(m.stats.retries, 0, "{:?}", m.stats);
    // Regression: along the top edges one minor's zero set has two sheets (the planes x = 1.94
    // and z = 2 meet), which is no crease; 12 rounds of bisection left a 2.6 mm chamfer there
    // (tolerance 0.58 mm).
    assert!(
        m.stats.max_deviation <= m.tolerance,
        "{} > {}",
        m.stats.max_deviation,
        m.tolerance
    );
    assert_closed_exact_with_the_slices_volume(&r, &m, [0.0; 3], [1e-6, 2.0 - 1e-6]);
}

mod common;

/// Random spatial robots with 7 to 9 cables, and degenerate designs (shared anchors, anchors on
/// the box, symmetric frames) of the spatial kinds. Every mesh returned is closed, oriented and
/// has its vertices on their surfaces (checked here again); where the cell rules cannot place a
/// sharp feature consistently the library refuses with an internal-inconsistency error (exit 3)
/// instead of returning a mesh with holes. The share refused is bounded, and reported.
#[test]
fn random_and_degenerate_robots_give_closed_meshes_or_refuse() {
    let mut rng = common::Rng(20261213);
    let (mut meshed, mut refused, mut total) = (0, Vec::new(), 0);
    let mut run = |r: &Robot, name: String| {
        total += 1;
        let t0 = std::time::Instant::now();
        let result = compute_mesh(r, &MeshSpec::default());
        if t0.elapsed().as_secs_f64() > 1.0 {
            eprintln!("slow: {name} {:.1} s", t0.elapsed().as_secs_f64());
            if let Ok(dir) = std::env::var("SLOW_DUMP") {
                std::fs::write(format!("{dir}/{name}.toml"), r.to_toml()).unwrap();
            }
        }
        match result {
            Ok(m) => {
                check_mesh(&m).unwrap();
                assert!(m.volume() > 0.0 || m.triangles.is_empty(), "{name}");
                // Regression: a grid tried without refinement (after refinement had been seen not
                // to mend the design) reported no counts at all (degenerate seed 46 of the long
                // run: 313 898 triangles from "0 surface tetrahedra").
                assert!(
                    m.triangles.is_empty() || m.stats.surface_tetrahedra > 0,
                    "{name}: {:?}",
                    m.stats
                );
                meshed += 1;
            }
            Err(cdpr_boundary::MeshError::Inconsistent(e)) => {
                if let Ok(dir) = std::env::var("MESH_DUMP") {
                    std::fs::write(format!("{dir}/{name}.toml"), r.to_toml()).unwrap();
                }
                refused.push(format!("{name}: {e}"));
            }
            Err(e) => assert!(
                e.class() == cdpr_boundary::ErrorClass::BadInput,
                "{name}: {e}"
            ),
        }
    };
    // MESH_CASES scales the run for a long hunt (default 20 random robots, 24 degenerate seeds
    // of each spatial kind).
    let random: usize = std::env::var("MESH_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20);
    for i in 0..random {
        let r = common::random_spatial(&mut rng, 7 + i % 3);
        run(&r, format!("random{i}"));
    }
    for seed in 0..(random as u64 * 6 / 5) {
        for kind in [1, 3] {
            let case = common::degenerate::degenerate_case(seed, kind, 0);
            run(&case.robot(), format!("degenerate{seed}-{kind}"));
        }
    }
    eprintln!("{meshed} of {total} meshed, {} refused", refused.len());
    // The default set is meshed in full; a long hunt (MESH_CASES) may find refusals (exit 3,
    // never a mesh with holes), at most 5 % (3 of 340 at MESH_CASES=100).
    let allowed = if std::env::var("MESH_CASES").is_ok() {
        total / 20
    } else {
        0
    };
    assert!(
        refused.len() <= allowed,
        "{} of {total} refused:\n{}",
        refused.len(),
        refused.join("\n")
    );
}

/// `verify --mesh`: the closure LP at 20 000 random points of the box against point-in-mesh;
/// every disagreement within 2× the tolerance of the surface, and the volume within 4 standard
/// errors of the LP's Monte Carlo estimate (fixed seed).
#[test]
fn verify_mesh_against_the_lp() {
    let d = std::env::temp_dir().join(format!("cdpr-mesh-verify-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let run = |args: &[&str]| bin(&d, args);
    // `mesh` with no argument: the STL, its JSON and the preview, the STL read back by stl_io.
    let o = run(&["mesh"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/kntu8.json")).unwrap()).unwrap();
    let stl = stl_io::read_stl(&mut std::fs::File::open(d.join("out/kntu8.stl")).unwrap()).unwrap();
    assert_eq!(stl.faces.len() as u64, json["triangles"].as_u64().unwrap());
    let svg = std::fs::read_to_string(d.join("out/kntu8-mesh.svg")).unwrap();
    assert!(svg.contains("kntu8"), "preview names the robot");
    let verify = |stl: &str, extra: &[&str]| {
        let mut args = vec![
            "verify",
            "--mesh",
            stl,
            "--samples",
            "20000",
            "--seed",
            "11",
        ];
        args.extend(extra);
        let o = run(&args);
        let out = String::from_utf8_lossy(&o.stdout).to_string();
        assert_eq!(
            o.status.code(),
            Some(0),
            "{stl}: {out}{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(out.contains("PASS"), "{out}");
        let line = out.lines().find(|l| l.starts_with("volume:")).unwrap();
        let se: f64 = line
            .split("difference ")
            .nth(1)
            .and_then(|s| s.split(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap();
        eprintln!("{stl}: {line}");
        assert!(se < 4.0, "{stl}: {line}");
    };
    verify("out/kntu8.stl", &[]);
    // ipanema1, and kntu8 at (10°, −5°, 20°).
    let o = run(&["mesh", "--robot", "ipanema1", "-q", "--no-preview"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    verify("out/ipanema1.stl", &[]);
    let o = run(&[
        "mesh",
        "--orientation",
        "10,-5,20",
        "-o",
        "out/kntu8-rotated.stl",
        "-q",
        "--no-preview",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    verify("out/kntu8-rotated.stl", &[]);
}

/// `--sub-robots`: one closed mesh per nonempty sub-robot, none larger than the union.
#[test]
fn sub_robot_meshes_are_inside_the_union() {
    let d = std::env::temp_dir().join(format!("cdpr-mesh-subs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let o = bin(
        &d,
        &[
            "mesh",
            "--sub-robots",
            "--no-preview",
            "-q",
            "--tolerance",
            "1e-3",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let volume = |name: &str| -> f64 {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("out").join(name)).unwrap())
                .unwrap();
        v["volume"].as_f64().unwrap()
    };
    let union = volume("kntu8-tol1e-3.json");
    let subs: Vec<String> = std::fs::read_dir(d.join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.contains("-sub-") && n.ends_with(".json"))
        .collect();
    assert_eq!(subs.len(), 8, "{subs:?}");
    for s in subs {
        let v = volume(&s);
        assert!(v > 0.0 && v <= union * (1.0 + 1e-3), "{s}: {v} vs {union}");
    }
}

/// The Hausdorff distance between the mesh cut by the plane z and the exact slice there (each
/// side's points to the other's polylines), with the point where it is attained.
fn cut_hausdorff(
    r: &Robot,
    m: &Mesh,
    orientation: [f64; 3],
    z: f64,
) -> (f64, [f64; 2], &'static str) {
    let seg_dist = |p: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        let d = [b[0] - a[0], b[1] - a[1]];
        let l2 = d[0] * d[0] + d[1] * d[1];
        let t = if l2 > 0.0 {
            (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        ((a[0] + t * d[0] - p[0]).powi(2) + (a[1] + t * d[1] - p[1]).powi(2)).sqrt()
    };
    // The cut: one segment per triangle crossing the plane.
    let mut cut: Vec<([f64; 2], [f64; 2])> = Vec::new();
    for t in &m.triangles {
        let v = t.map(|i| m.vertices[i as usize]);
        let mut pts = Vec::new();
        for (a, b) in [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])] {
            if (a[2] - z) * (b[2] - z) < 0.0 {
                let s = (z - a[2]) / (b[2] - a[2]);
                pts.push([a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]);
            }
        }
        if pts.len() == 2 {
            cut.push((pts[0], pts[1]));
        }
    }
    assert!(!cut.is_empty(), "z = {z}");
    let b = m.bounds;
    let spec = SliceSpec {
        orientation_deg: orientation,
        bounds: Some([b[0][0], b[0][1], b[1][0], b[1][1]]),
        ..SliceSpec::z(z)
    };
    let s = compute_slice(r, &spec).unwrap();
    let (mut worst, mut at) = (0.0f64, ([0.0; 2], "mesh cut"));
    for (a, b) in &cut {
        for p in [*a, *b] {
            let d = s.boundary_distance(p);
            if d > worst {
                (worst, at) = (d, (p, "mesh cut"));
            }
        }
    }
    for reg in &s.workspace.regions {
        for lp in std::iter::once(&reg.outer).chain(&reg.holes) {
            for arc in lp {
                for p in &arc.points {
                    let d = cut
                        .iter()
                        .map(|(a, b)| seg_dist(*p, *a, *b))
                        .fold(f64::INFINITY, f64::min);
                    if d > worst {
                        (worst, at) = (d, (*p, "slice"));
                    }
                }
            }
        }
    }
    (worst, at.0, at.1)
}

/// The mesh cut by horizontal planes against the exact slices there, within 2× the tolerance
/// (the mesh's and the slice's chords). Regression: rotated kntu8 was 7.5 and 8.5 mm off at
/// z = −0.27 and 0.07, where a common zero of two minors off the boundary was used before a
/// third minor's path.
/// Regression: long thin triangles had centroids within the tolerance and edges 0.41 mm off
/// (kntu8, z = −0.17); edges are now refined at their midpoints too.
fn assert_cuts_match(r: &Robot, orientation: [f64; 3], heights: &[f64]) {
    let spec = MeshSpec {
        orientation_deg: orientation,
        ..MeshSpec::default()
    };
    let m = mesh(r, &spec);
    let limit = 2.0 * m.tolerance;
    for &z in heights {
        let (worst, at, side) = cut_hausdorff(r, &m, orientation, z);
        eprintln!(
            "{} {orientation:?} z = {z}: Hausdorff {worst:e} m (limit {limit:e} m), at {at:?} of the {side}",
            r.name
        );
        assert!(
            worst <= limit,
            "{} z = {z}: Hausdorff {worst:e} m > {limit:e} m at {at:?} of the {side}",
            r.name
        );
    }
}

#[test]
fn kntu8_mesh_cuts_match_the_slices() {
    let r = builtin("kntu8").unwrap();
    assert_cuts_match(&r, [0.0; 3], &[-0.31, -0.17, 0.02, 0.23, 0.38]);
    let m = mesh(&r, &MeshSpec::default());
    assert_eq!(m.stats.chamfered_corners + m.stats.unresolved_cells, 0);
}

#[test]
fn rotated_kntu8_and_ipanema1_mesh_cuts_match_the_slices() {
    let r = builtin("kntu8").unwrap();
    assert_cuts_match(&r, [10.0, -5.0, 20.0], &[-0.27, -0.08, 0.07, 0.19, 0.33]);
    let r = builtin("ipanema1").unwrap();
    assert_cuts_match(&r, [0.0; 3], &[0.23, 0.61, 1.07, 1.52, 1.88]);
}

/// The mesh of a robot file under `tests/data/`, checked.
fn data_mesh(name: &str) -> Mesh {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/").to_string() + name;
    let m = compute_mesh(&Robot::load(&path).unwrap(), &MeshSpec::default()).unwrap();
    check_mesh(&m).unwrap();
    m
}

/// Regression: anchors 1e-10 m apart in a 100 m box (degenerate seed 19): every grid one cell
/// finer failed the check; a retry that also moves the grid's planes meshes it.
#[test]
fn nearly_shared_anchors_mesh_on_a_shifted_grid() {
    let m = data_mesh("mesh-nearly-shared-anchors.toml");
    assert!(m.volume() > 0.0);
}

/// Regression: five anchors on one plane of the hull (degenerate seed 71) failed on every grid
/// one cell finer; a shifted grid meshes it.
#[test]
fn anchor_plane_design_meshes_on_a_shifted_grid() {
    let m = data_mesh("mesh-anchor-plane-retry.toml");
    assert!(m.volume() > 0.0);
}

/// Regression: triangles fanned across features they could not place (vertices off their minor)
/// were bisected in every round without coming closer: 2.8 million triangles and 17 s (degenerate
/// seed 23). Only triangles on their minor are refined now: about 8 000.
#[test]
fn bisection_does_not_run_away() {
    let m = data_mesh("mesh-bisection-runaway.toml");
    assert!(
        m.triangles.len() < 50_000,
        "{} triangles",
        m.triangles.len()
    );
}

/// Whether segment (p, q) passes through triangle `t` away from its boundary, by the signs of
/// tetrahedra volumes (independent of the library's plane-distance test): p and q farther than
/// `h` from the triangle's plane on either side, and the segment's line on the inner side of
/// each edge by more than `h` (volumes divided by the lengths that make them distances).
fn segment_pierces(p: [f64; 3], q: [f64; 3], t: [[f64; 3]; 3], h: f64) -> bool {
    let d = |a: [f64; 3], b: [f64; 3]| [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let crs = |u: [f64; 3], v: [f64; 3]| {
        [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ]
    };
    let dt = |u: [f64; 3], v: [f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let len = |u: [f64; 3]| dt(u, u).sqrt();
    let vol =
        |a: [f64; 3], b: [f64; 3], c: [f64; 3], e: [f64; 3]| dt(d(a, b), crs(d(a, c), d(a, e)));
    let twice_area = len(crs(d(t[0], t[1]), d(t[0], t[2])));
    let (s1, s2) = (
        vol(t[0], t[1], t[2], p) / twice_area,
        vol(t[0], t[1], t[2], q) / twice_area,
    );
    if !((s1 > h && s2 < -h) || (s1 < -h && s2 > h)) {
        return false;
    }
    let pq = len(d(p, q));
    let e = [0, 1, 2].map(|k| {
        let (a, b) = (t[k], t[(k + 1) % 3]);
        vol(p, q, a, b) / (pq * len(d(a, b)))
    });
    e.iter().all(|&x| x > h) || e.iter().all(|&x| x < -h)
}

/// The pairs of triangles of `m` that cross by brute force: bounding boxes, then an edge of one
/// through the other (margin `h`), pairs sharing an edge left out.
fn brute_force_crossings(m: &Mesh, h: f64) -> usize {
    let tri = |i: usize| m.triangles[i].map(|v| m.vertices[v as usize]);
    let bbox = |t: [[f64; 3]; 3]| {
        [0, 1, 2].map(|k| {
            [
                t[0][k].min(t[1][k]).min(t[2][k]),
                t[0][k].max(t[1][k]).max(t[2][k]),
            ]
        })
    };
    let boxes: Vec<[[f64; 2]; 3]> = (0..m.triangles.len()).map(|i| bbox(tri(i))).collect();
    let mut count = 0;
    for i in 0..m.triangles.len() {
        for j in i + 1..m.triangles.len() {
            let (a, b) = (boxes[i], boxes[j]);
            if (0..3).any(|k| a[k][1] < b[k][0] || b[k][1] < a[k][0]) {
                continue;
            }
            let shared = m.triangles[i]
                .iter()
                .filter(|v| m.triangles[j].contains(v))
                .count();
            if shared >= 2 {
                continue;
            }
            let (ti, tj) = (tri(i), tri(j));
            if (0..3).any(|e| segment_pierces(ti[e], ti[(e + 1) % 3], tj, h))
                || (0..3).any(|e| segment_pierces(tj[e], tj[(e + 1) % 3], ti, h))
            {
                count += 1;
            }
        }
    }
    count
}

/// The mesh's count of crossing triangle pairs lies between what brute force finds with margins
/// of 1e-12 (rounding) and 1e-5 of the diagonal (the library's is 1e-7), on rotated kntu8 at a
/// coarse tolerance; and none cross on the point-mass cube.
#[test]
fn crossing_pairs_are_counted() {
    let cube = mesh(&builtin("point-cube").unwrap(), &MeshSpec::default());
    assert_eq!(cube.stats.crossing_pairs, 0);
    assert_eq!(brute_force_crossings(&cube, 1e-12 * cube.diagonal()), 0);
    let r = builtin("kntu8").unwrap();
    let diagonal = mesh(&r, &MeshSpec::default()).diagonal();
    let m = mesh(
        &r,
        &MeshSpec {
            tolerance: Some(1e-3 * diagonal),
            orientation_deg: [10.0, -5.0, 20.0],
            ..MeshSpec::default()
        },
    );
    let (strict, loose) = (
        brute_force_crossings(&m, 1e-12 * diagonal),
        brute_force_crossings(&m, 1e-5 * diagonal),
    );
    eprintln!(
        "rotated kntu8 at 1e-3 of the diagonal: {loose} to {strict} crossing pairs by brute force, {} reported",
        m.stats.crossing_pairs
    );
    assert!(loose <= m.stats.crossing_pairs && m.stats.crossing_pairs <= strict);
}
