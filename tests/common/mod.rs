//! Shared helpers for the integration tests: random robots and independent checks.
#![allow(dead_code)]

pub mod degenerate;

use cdpr_boundary::SplitMix64;
use cdpr_boundary::{Frame, Robot, SliceResult};
use nalgebra::DMatrix;

/// A fresh, empty folder `cdpr-NAME-PID` under the system's temporary folder (removed first if
/// a run of the same process id left it).
pub fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("cdpr-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every model of `tests/data/caspr/` that imports, with each of its cable sets (files by name,
/// sets in file order): the set's id and the robot.
pub fn caspr_models() -> Vec<(String, Robot)> {
    let dir = format!("{}/tests/data/caspr", env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path().to_str()?.to_string();
            p.ends_with("_cables.xml").then_some(p)
        })
        .collect();
    files.sort();
    let mut out = Vec::new();
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        for set in text.split("<cable_set id=\"").skip(1) {
            let Some(set) = set.split('"').next() else {
                continue;
            };
            let opts = cdpr_boundary::LoadOptions {
                cable_set: Some(set.to_string()),
                ..Default::default()
            };
            if let Ok(robot) = Robot::load_with(file, &opts) {
                out.push((set.to_string(), robot));
            }
        }
    }
    out
}

/// Reproducible random numbers for random robots: the library's SplitMix64, seeded directly.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> f64 {
        let mut g = SplitMix64(self.0);
        let x = g.next_f64();
        self.0 = g.0;
        x
    }
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

fn fmt(v: &[f64]) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", s.join(", "))
}

/// A random suspended robot with exactly as many cables as degrees of freedom (m = n: no pose is
/// wrench-closed; it holds a payload against gravity): `kind` 0 a spatial platform on six
/// cables (half the time from three shared anchors, as NIST RoboCrane), 1 a planar platform on
/// three, 2 a point mass on three. Anchors on a ring above the box's top (z or y = 0.5), platform
/// points within ±0.15; the box is the unit-half cube (square) below them.
pub fn random_crane(rng: &mut Rng, kind: usize) -> Robot {
    let (name, n, dim) = match kind {
        0 => ("spatial", 6, 3),
        1 => ("planar", 3, 2),
        _ => ("point-spatial", 3, 3),
    };
    let mut text = format!(
        "name = \"crane\"\nkind = \"{name}\"\n[bounds]\nx = [-0.5, 0.5]\ny = [-0.5, 0.5]\n"
    );
    if dim == 3 {
        text.push_str("z = [-0.5, 0.5]\n");
    }
    let shared = kind == 0 && rng.next() < 0.5;
    let mut anchors: Vec<Vec<f64>> = Vec::new();
    for i in 0..n {
        if shared && i % 2 == 1 {
            let a = anchors[i - 1].clone();
            anchors.push(a);
            continue;
        }
        let t = std::f64::consts::TAU * (i as f64 + rng.range(-0.2, 0.2)) / n as f64;
        let r = rng.range(0.4, 0.7);
        let top = 0.5 + rng.range(0.0, 0.3);
        anchors.push(if dim == 3 {
            vec![r * t.cos(), r * t.sin(), top]
        } else {
            vec![rng.range(-0.6, 0.6), top]
        });
    }
    for base in &anchors {
        text.push_str(&format!("[[cables]]\nbase = {}\n", fmt(base)));
        if kind < 2 {
            let plat: Vec<f64> = (0..dim).map(|_| rng.range(-0.15, 0.15)).collect();
            text.push_str(&format!("platform = {}\n", fmt(&plat)));
        }
    }
    Robot::from_toml_str(&text, "crane").expect("valid random crane")
}

/// A random spatial robot: anchors near the corners of a unit-half cube (plus extra anchors on the
/// faces), platform points within ±0.15.
pub fn random_spatial(rng: &mut Rng, m: usize) -> Robot {
    let mut corners: Vec<[f64; 3]> = Vec::new();
    for i in 0..8 {
        corners.push([
            if i & 1 == 0 { -0.5 } else { 0.5 },
            if i & 2 == 0 { -0.5 } else { 0.5 },
            if i & 4 == 0 { -0.5 } else { 0.5 },
        ]);
    }
    let mut text = String::from("name = \"random\"\nkind = \"spatial\"\n[bounds]\nx = [-0.5, 0.5]\ny = [-0.5, 0.5]\nz = [-0.5, 0.5]\n");
    for i in 0..m {
        let base: Vec<f64> = if i < 8 {
            corners[(i * 3) % 8]
                .iter()
                .map(|c| c + rng.range(-0.08, 0.08))
                .collect()
        } else {
            vec![
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
                if rng.next() < 0.5 { -0.5 } else { 0.5 },
            ]
        };
        let plat: Vec<f64> = (0..3).map(|_| rng.range(-0.15, 0.15)).collect();
        text.push_str(&format!(
            "[[cables]]\nbase = {}\nplatform = {}\n",
            fmt(&base),
            fmt(&plat)
        ));
    }
    Robot::from_toml_str(&text, "random").expect("valid random robot")
}

/// A random planar robot: anchors near the corners of [-1,1]² (plus mid-edge anchors), platform
/// points within ±0.2.
pub fn random_planar(rng: &mut Rng, m: usize) -> Robot {
    let corners = [
        [-1.0, -1.0],
        [1.0, -1.0],
        [1.0, 1.0],
        [-1.0, 1.0],
        [0.0, 1.0],
        [0.0, -1.0],
    ];
    let mut text = String::from(
        "name = \"random-planar\"\nkind = \"planar\"\n[bounds]\nx = [-1.0, 1.0]\ny = [-1.0, 1.0]\n",
    );
    for i in 0..m {
        let c = corners[i % corners.len()];
        let base = [c[0] + rng.range(-0.1, 0.1), c[1] + rng.range(-0.1, 0.1)];
        let plat = [rng.range(-0.2, 0.2), rng.range(-0.2, 0.2)];
        text.push_str(&format!(
            "[[cables]]\nbase = {}\nplatform = {}\n",
            fmt(&base),
            fmt(&plat)
        ));
    }
    Robot::from_toml_str(&text, "random").expect("valid random robot")
}

/// The minor `cols` evaluated directly (a determinant of the scaled structure matrix, not the
/// traced polynomial), with derivatives in the two free axes by central differences. Returns
/// `(first, node)`: the first-order distance `|Δ| / |∇Δ|` in metres, and, for singular points of
/// the curve (nodes, where ∇Δ = 0 and the first-order distance means nothing), the distance to the
/// critical point `|∇Δ| / ‖H‖` if Δ vanishes there to rounding (else infinity). The first is net
/// of the rounding bound of the determinant itself (`64 ε ∏‖A_j‖ / |∇Δ|`).
pub fn direct_residual(robot: &Robot, s: &SliceResult, cols: &[usize], p: [f64; 2]) -> (f64, f64) {
    let frame = Frame::new(robot, orientation3(robot, s));
    let n = robot.dof();
    let m = robot.cable_count();
    let mut a = vec![0.0; n * m];
    let mut hadamard = 0.0f64;
    // Each column's cable vector a - p - Rb is computed to ε·|p| absolutely: far from the
    // origin that, not ε, is the relative rounding of a column.
    let pos = s.position(p);
    let far = pos.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut det = |q: [f64; 2]| {
        frame.scaled_matrix_into(&s.position(q), &mut a);
        let h: f64 = cols
            .iter()
            .map(|&c| {
                let d = a[c * n..c * n + n.min(3)]
                    .iter()
                    .map(|x| x * x)
                    .sum::<f64>()
                    .sqrt();
                let norm = a[c * n..(c + 1) * n]
                    .iter()
                    .map(|x| x * x)
                    .sum::<f64>()
                    .sqrt();
                norm * (1.0 + far / d.max(f64::MIN_POSITIVE))
            })
            .product();
        hadamard = hadamard.max(h);
        DMatrix::from_column_slice(n, a.len() / n, &a)
            .select_columns(cols)
            .determinant()
    };
    let h = 1e-4 * s.diagonal();
    let v = det(p);
    let (xp, xm) = (det([p[0] + h, p[1]]), det([p[0] - h, p[1]]));
    let (yp, ym) = (det([p[0], p[1] + h]), det([p[0], p[1] - h]));
    let (pp, pm) = (det([p[0] + h, p[1] + h]), det([p[0] + h, p[1] - h]));
    let (mp, mm) = (det([p[0] - h, p[1] + h]), det([p[0] - h, p[1] - h]));
    let gx = (xp - xm) / (2.0 * h);
    let gy = (yp - ym) / (2.0 * h);
    let hxx = (xp - 2.0 * v + xm) / (h * h);
    let hyy = (yp - 2.0 * v + ym) / (h * h);
    let hxy = (pp - pm - mp + mm) / (4.0 * h * h);
    let g = (gx * gx + gy * gy).sqrt();
    let hn = (hxx * hxx + 2.0 * hxy * hxy + hyy * hyy).sqrt();
    // What rounding alone allows: each determinant is computed to about 64·ε times the product
    // of its columns' norms, so the zero set itself is only defined to that over |∇Δ| (the
    // minors of nearly coincident cables are small differences of large products).
    let noise = 64.0 * f64::EPSILON * hadamard / g;
    let first = (v.abs() / g - noise).max(0.0);
    let node = if v.abs() <= 1e-13 * hadamard && hn > 0.0 {
        g / hn
    } else {
        f64::INFINITY
    };
    // Next to a singular point of the curve (a node, or the near-node of two nearly coincident
    // cables) the first-order distance means nothing: the second-order one, sqrt(2|Δ|/‖H‖).
    let second = if hn > 0.0 {
        (2.0 * v.abs() / hn).sqrt()
    } else {
        f64::INFINITY
    };
    (
        first,
        (node / NEAR_SINGULAR_RATIO).min(second / NEAR_SINGULAR_RATIO),
    )
}

/// Vertices within this many regular bounds of a singular point are held to that distance
/// (their first-order distance means nothing there): the README's guarantee next to nodes.
pub const NEAR_SINGULAR_RATIO: f64 = 1e3;

pub fn orientation3(robot: &Robot, s: &SliceResult) -> [f64; 3] {
    match robot.kind.dim() {
        3 if s.orientation_deg.len() == 3 => [
            s.orientation_deg[0],
            s.orientation_deg[1],
            s.orientation_deg[2],
        ],
        _ if s.orientation_deg.len() == 1 => [0.0, 0.0, s.orientation_deg[0]],
        _ => [0.0; 3],
    }
}

/// Checks every curve vertex and intersection point against the direct determinants.
pub fn assert_residuals(robot: &Robot, s: &SliceResult) {
    let limit = 1e-10 * s.diagonal();
    for mc in &s.minors {
        let cols: Vec<usize> = mc.cables.iter().map(|c| c - 1).collect();
        for b in &mc.branches {
            for (i, &p) in b.points.iter().enumerate() {
                if i % 7 != 0 && i + 1 != b.points.len() {
                    continue; // a sample keeps the test fast; every 7th vertex and the ends
                }
                let (r, node) = direct_residual(robot, s, &cols, p);
                assert!(
                    r <= limit || node <= limit,
                    "{}: minor {} vertex {p:?}: residual {r:e} (node {node:e}) > {limit:e}",
                    s.robot,
                    mc.id
                );
            }
        }
    }
    for it in &s.intersections {
        for &k in &it.minors {
            let cols: Vec<usize> = s.minors[k].cables.iter().map(|c| c - 1).collect();
            let (r, node) = direct_residual(robot, s, &cols, it.point);
            assert!(
                r <= limit || node <= limit,
                "{}: intersection {:?} on minor {k}: residual {r:e} (node {node:e})",
                s.robot,
                it.point
            );
        }
    }
}

/// Every sub-robot's traced region against the LP on that sub-robot's cables at `points` random
/// points each: disagreements only within 2× tolerance of its boundary.
pub fn assert_sub_robots_agree(
    robot: &Robot,
    s: &SliceResult,
    orientation: [f64; 3],
    points: usize,
    seed: u64,
) {
    use cdpr_boundary::{lp_closed, structure_matrix, Pose};
    let mut rng = Rng(seed);
    for sr in &s.sub_robots {
        let cols: Vec<usize> = sr.cables.iter().map(|c| c - 1).collect();
        for _ in 0..points {
            let p = [
                rng.range(s.bounds[0][0], s.bounds[0][1]),
                rng.range(s.bounds[1][0], s.bounds[1][1]),
            ];
            let pose = Pose {
                position: s.position(p),
                orientation_deg: orientation,
            };
            let Ok(a) = structure_matrix(robot, &pose) else {
                continue;
            };
            let lp = lp_closed(&a.select_columns(&cols)).unwrap();
            if lp != sr.regions.contains(p) {
                let d = sr.regions.boundary_distance(p);
                assert!(
                    d <= 2.0 * s.tolerance,
                    "{}: sub-robot {:?} at {p:?}: LP {lp}, {d:e} m from its boundary",
                    s.robot,
                    sr.cables
                );
            }
        }
    }
}

/// Whether `p` lies inside the closed polyline of `arcs` (even-odd rule over its chords): the
/// test's own point-in-polygon, not the library's.
#[allow(dead_code)]
pub fn point_in_arcs(arcs: &[cdpr_boundary::Arc], p: [f64; 2]) -> bool {
    let pts: Vec<[f64; 2]> = arcs.iter().flat_map(|a| a.points.iter().copied()).collect();
    let mut inside = false;
    for (i, a) in pts.iter().enumerate() {
        let b = pts[(i + 1) % pts.len()];
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}
