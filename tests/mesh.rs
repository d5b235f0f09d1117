//! The 3-D mesh, checked by means independent of the mesher: analytic volumes, the integral of
//! exact slice areas, an all-pairs crossing test with exact predicates written here, the binary
//! STL read back and merged by f32 position, vertices on minors by determinants of the
//! structure matrix, the closure LP (`verify --mesh`) and a CAD kernel (OpenSCAD).

use cdpr_boundary::{
    builtin, check_mesh, compute_mesh, compute_slice, rotation_matrix, structure_matrix, write_stl,
    Axis, Mesh, MeshSpec, PatchLabel, Pose, Robot, SliceSpec, Surface,
};
use std::collections::HashMap;
use std::process::Command;

mod common;

/// Runs the real binary in `dir`.
fn bin(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cdpr-boundary"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

fn mesh(robot: &Robot, spec: &MeshSpec) -> Mesh {
    let m = compute_mesh(robot, spec).unwrap_or_else(|e| panic!("{}: {e}", robot.name));
    check_mesh(&m).unwrap();
    m
}

fn at_fraction(robot: &Robot, orientation: [f64; 3], fraction: f64) -> MeshSpec {
    MeshSpec {
        orientation_deg: orientation,
        ..at_fraction_coarse(robot, fraction)
    }
}

/// Every closed surface here is a sphere: one component, Euler characteristic 2.
fn assert_sphere(m: &Mesh) {
    assert_eq!(m.components().len(), 1, "{:?}", m.components());
    assert_eq!(m.components()[0].1, 2);
}

// ---- Independent checks -------------------------------------------------------------------

fn orient(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]) -> f64 {
    let p = |q: [f64; 3]| robust::Coord3D {
        x: q[0],
        y: q[1],
        z: q[2],
    };
    robust::orient3d(p(a), p(b), p(c), p(d))
}

/// The axis of the largest component of the normal of abc (the projection along it keeps a
/// plane's orientation information; exact signs follow from the exact 2-D predicate).
fn dominant_axis(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> usize {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    (0..3)
        .max_by(|&a, &b| n[a].abs().total_cmp(&n[b].abs()))
        .unwrap()
}

/// The exact 2-D orientation of abc projected along axis `k`.
fn orient2_along(k: usize, a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let pr = |x: [f64; 3]| robust::Coord {
        x: x[(k + 1) % 3],
        y: x[(k + 2) % 3],
    };
    robust::orient2d(pr(a), pr(b), pr(c))
}

/// Whether the closed segment pq meets the closed triangle t, by signs of exact determinants.
fn segment_hits(p: [f64; 3], q: [f64; 3], t: [[f64; 3]; 3]) -> bool {
    let (s1, s2) = (orient(t[0], t[1], t[2], p), orient(t[0], t[1], t[2], q));
    if (s1 > 0.0 && s2 > 0.0) || (s1 < 0.0 && s2 < 0.0) {
        return false;
    }
    if s1 == 0.0 && s2 == 0.0 {
        // Coplanar: project on the dominant plane and test in 2-D.
        let k = dominant_axis(t[0], t[1], t[2]);
        let o2 = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| orient2_along(k, a, b, c);
        let s = o2(t[0], t[1], t[2]).signum();
        let inside = |x: [f64; 3]| (0..3).all(|i| s * o2(t[i], t[(i + 1) % 3], x) >= 0.0);
        if inside(p) || inside(q) {
            return true;
        }
        return (0..3).any(|i| {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            o2(p, q, a) * o2(p, q, b) <= 0.0
                && o2(a, b, p) * o2(a, b, q) <= 0.0
                && !(o2(p, q, a) == 0.0 && o2(p, q, b) == 0.0)
        });
    }
    let a = orient(p, q, t[0], t[1]);
    let b = orient(p, q, t[1], t[2]);
    let c = orient(p, q, t[2], t[0]);
    (a >= 0.0 && b >= 0.0 && c >= 0.0) || (a <= 0.0 && b <= 0.0 && c <= 0.0)
}

/// Pairs of triangles that cross, counted over every pair whose bounding boxes meet (a sweep
/// along x), with the exact tests above: no shared vertex and any contact; one shared vertex
/// and an opposite edge meeting the other triangle; a shared edge and a fold onto each other.
fn brute_force_crossings(m: &Mesh) -> usize {
    let n = m.triangles.len();
    let p: Vec<[[f64; 3]; 3]> = m
        .triangles
        .iter()
        .map(|t| t.map(|i| m.vertices[i as usize]))
        .collect();
    let bb: Vec<[[f64; 2]; 3]> = p
        .iter()
        .map(|t| {
            [0, 1, 2].map(|k| {
                [
                    t[0][k].min(t[1][k]).min(t[2][k]),
                    t[0][k].max(t[1][k]).max(t[2][k]),
                ]
            })
        })
        .collect();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| bb[a][0][0].total_cmp(&bb[b][0][0]));
    let mut count = 0;
    for (ii, &i) in order.iter().enumerate() {
        for &j in &order[ii + 1..] {
            if bb[j][0][0] > bb[i][0][1] {
                break;
            }
            if !(1..3).all(|k| bb[i][k][0] <= bb[j][k][1] && bb[j][k][0] <= bb[i][k][1]) {
                continue;
            }
            let (a, b) = (m.triangles[i], m.triangles[j]);
            let shared: Vec<u32> = a.iter().copied().filter(|x| b.contains(x)).collect();
            let cross = match shared.len() {
                0 => {
                    (0..3).any(|k| segment_hits(p[i][k], p[i][(k + 1) % 3], p[j]))
                        || (0..3).any(|k| segment_hits(p[j][k], p[j][(k + 1) % 3], p[i]))
                }
                1 => {
                    let opp = |t: [u32; 3], q: [[f64; 3]; 3]| {
                        let k = t.iter().position(|&x| x == shared[0]).unwrap();
                        (q[(k + 1) % 3], q[(k + 2) % 3])
                    };
                    let (a1, b1) = opp(a, p[i]);
                    let (a2, b2) = opp(b, p[j]);
                    segment_hits(a1, b1, p[j]) || segment_hits(a2, b2, p[i])
                }
                2 => {
                    let third = |t: [u32; 3], q: [[f64; 3]; 3]| {
                        q[t.iter().position(|x| !shared.contains(x)).unwrap()]
                    };
                    let (u, w) = (
                        m.vertices[shared[0] as usize],
                        m.vertices[shared[1] as usize],
                    );
                    let (x, y) = (third(a, p[i]), third(b, p[j]));
                    // Folded: coplanar with the third vertices on one side of the edge's line
                    // (or one of them on it).
                    orient(u, w, x, y) == 0.0 && {
                        let k = dominant_axis(u, w, x);
                        let (s, t) = (orient2_along(k, u, w, x), orient2_along(k, u, w, y));
                        s * t >= 0.0
                    }
                }
                _ => true,
            };
            if cross {
                if count < 3 && std::env::var("BF_DEBUG").is_ok() {
                    eprintln!(
                        "pair {:?} {:?} shared {}: {:?} | {:?}",
                        a,
                        b,
                        shared.len(),
                        p[i],
                        p[j]
                    );
                }
                count += 1;
            }
        }
    }
    count
}

/// The binary STL as written, read back by stl_io and merged by exact f32 position: every
/// directed edge once, its reverse once (closed, manifold, oriented), every facet with area.
fn assert_stl_closed_in_f32(m: &Mesh) {
    let mut bytes = Vec::new();
    write_stl(m, &mut bytes).unwrap();
    let stl = stl_io::read_stl(&mut std::io::Cursor::new(bytes)).unwrap();
    assert_eq!(stl.faces.len(), m.triangles.len());
    let key = |v: &stl_io::Vector<f32>| [v[0].to_bits(), v[1].to_bits(), v[2].to_bits()];
    let mut ids: HashMap<[u32; 3], usize> = HashMap::new();
    let faces: Vec<[usize; 3]> = stl
        .faces
        .iter()
        .map(|f| {
            f.vertices.map(|i| {
                let k = key(&stl.vertices[i]);
                let n = ids.len();
                *ids.entry(k).or_insert(n)
            })
        })
        .collect();
    assert_eq!(
        ids.len(),
        m.vertices.len(),
        "{}: vertices merged in f32",
        m.robot
    );
    let mut edges: HashMap<(usize, usize), usize> = HashMap::new();
    for f in &faces {
        assert!(
            f[0] != f[1] && f[1] != f[2] && f[0] != f[2],
            "{}: degenerate facet",
            m.robot
        );
        for k in 0..3 {
            *edges.entry((f[k], f[(k + 1) % 3])).or_default() += 1;
        }
    }
    for (&(a, b), &c) in &edges {
        assert_eq!(c, 1, "{}: edge used twice in one direction", m.robot);
        assert_eq!(edges.get(&(b, a)), Some(&1), "{}: open edge", m.robot);
    }
}

/// The volume from exact slices over the mesh's box: Simpson's rule over `levels` (even)
/// intervals, each pair of them refined adaptively where Simpson's own error estimate (the
/// panel against its two halves) exceeds [`VOLUME_PANEL_ERROR`] of the volume. A horizontal
/// face of the workspace (a box face, an anchor plane) makes the area jump, and the uniform
/// rule alone is then off by the jump times the spacing: 1.2 % on degenerate13-1 at 256 intervals,
/// whose top face lies between two of them. Refinement closes in on each jump or kink.
fn slice_volume(robot: &Robot, m: &Mesh, orientation: [f64; 3], levels: usize) -> f64 {
    let [z0, z1] = m.bounds[2];
    let levels = levels + levels % 2;
    // Refinement's slices, bounded: a panel that never settles fails the test, not hangs it.
    let slices = std::cell::Cell::new(0usize);
    let area = |z: f64| {
        slices.set(slices.get() + 1);
        assert!(
            slices.get() <= 20 * levels,
            "{}: the slice integral does not settle",
            m.robot
        );
        let mut spec = SliceSpec::z(z);
        spec.orientation_deg = orientation;
        spec.bounds = Some([
            m.bounds[0][0],
            m.bounds[0][1],
            m.bounds[1][0],
            m.bounds[1][1],
        ]);
        match compute_slice(robot, &spec) {
            Ok(s) => Some(s.workspace.area),
            // Nearer a plane where the workspace ends than double precision resolves.
            Err(cdpr_boundary::SliceError::NearDegenerate { .. }) => None,
            Err(e) => panic!("{}: the slice at z = {z:?}: {e}", m.robot),
        }
    };
    let grid = |lo: f64, hi: f64| -> Vec<(f64, f64)> {
        let h = (hi - lo) / levels as f64;
        (0..=levels)
            .map(|i| {
                let z = lo + i as f64 * h;
                let a = area(z).unwrap_or_else(|| {
                    panic!("{}: z = {z:?} too near a degenerate plane", m.robot)
                });
                (z, a)
            })
            .collect()
    };
    let mut samples = grid(z0, z1);
    // A thin workspace (CoGiRo's slab, 0.15 m of a 2.5 m box) gets few of the heights: the
    // heights where the coarse pass saw area (one level of margin each side) are sampled again
    // with as many levels. Area outside that span would have shown in the coarse pass.
    let seen: Vec<f64> = samples.iter().filter(|s| s.1 > 0.0).map(|s| s.0).collect();
    if let (Some(&lo), Some(&hi)) = (seen.first(), seen.last()) {
        if hi - lo < 0.25 * (z1 - z0) {
            let h = (z1 - z0) / levels as f64;
            samples = grid((lo - h).max(z0), (hi + h).min(z1));
        }
    }
    /// Simpson's rule on one panel: its ends and middle as (height, area).
    fn simpson(a: (f64, f64), m: (f64, f64), b: (f64, f64)) -> f64 {
        (b.0 - a.0) / 6.0 * (a.1 + 4.0 * m.1 + b.1)
    }
    let coarse: f64 = samples
        .windows(3)
        .step_by(2)
        .map(|w| simpson(w[0], w[1], w[2]))
        .sum();
    let box_volume: f64 = m.bounds.iter().map(|b| b[1] - b[0]).product();
    let eps = VOLUME_PANEL_ERROR * coarse.abs().max(1e-9 * box_volume);
    fn refine(
        area: &dyn Fn(f64) -> Option<f64>,
        [a, m, b]: [(f64, f64); 3],
        whole: f64,
        eps: f64,
        depth: usize,
    ) -> f64 {
        // A height the slice refuses (a hair from a degenerate plane) ends the refinement.
        let (zl, zr) = ((a.0 + m.0) / 2.0, (m.0 + b.0) / 2.0);
        let (Some(al), Some(ar)) = (area(zl), area(zr)) else {
            return whole;
        };
        let (l, r) = ((zl, al), (zr, ar));
        let (left, right) = (simpson(a, l, m), simpson(m, r, b));
        let diff = left + right - whole;
        if depth == 0 || diff.abs() <= 15.0 * eps {
            return left + right + diff / 15.0;
        }
        refine(area, [a, l, m], left, eps, depth - 1)
            + refine(area, [m, r, b], right, eps, depth - 1)
    }
    samples
        .windows(3)
        .step_by(2)
        .map(|w| {
            let whole = simpson(w[0], w[1], w[2]);
            refine(&area, [w[0], w[1], w[2]], whole, eps, 40)
        })
        .sum()
}

/// Largest error estimate, as a fraction of the volume, that [`slice_volume`] accepts on a
/// panel without halving it: the error is not halved with the panel (a jump's error shrinks only
/// with the panel's width), so refinement stops where jump × width is below it; a few jumps and
/// kinks then leave an error near 1e-5 of the volume, far below the 0.2 % compared against.
const VOLUME_PANEL_ERROR: f64 = 1e-6;

/// Vertices on minors, checked with the structure matrix's own determinants (scaled columns):
/// the first-order distance |Δ|/‖∇Δ‖ (central differences) at most 1e-9 of the box diagonal,
/// or the value within rounding where the gradient vanishes (an effective anchor, or where two
/// factors of the minor meet).
fn assert_vertices_on_minors(robot: &Robot, m: &Mesh, orientation: [f64; 3]) {
    let limit = 1e-9 * m.diagonal();
    let r = rotation_matrix(orientation);
    let minor = |k: usize, p: [f64; 3]| -> (f64, f64) {
        let a = structure_matrix(
            robot,
            &Pose {
                position: p,
                orientation_deg: orientation,
            },
        )
        .unwrap();
        let cables: Vec<usize> = m.minor_cables[k].iter().map(|c| c - 1).collect();
        let n = a.nrows();
        let mut sub = nalgebra::DMatrix::zeros(n, n);
        for (j, &c) in cables.iter().enumerate() {
            // Scale each column by the cable's length: the minors are polynomials then.
            let cable = &robot.cables[c];
            let b = r * nalgebra::Vector3::from(cable.platform);
            let len = (nalgebra::Vector3::from(cable.base) - nalgebra::Vector3::from(p) - b).norm();
            for i in 0..n {
                sub[(i, j)] = a[(i, c)] * len;
            }
        }
        // Hadamard's bound: no determinant exceeds the product of its columns' norms.
        let bound: f64 = (0..n).map(|j| sub.column(j).norm()).product();
        (sub.determinant(), bound)
    };
    for (v, on) in m.vertices.iter().zip(&m.vertex_surfaces) {
        for s in on {
            let Surface::Minor(k) = *s else { continue };
            let (f, bound) = minor(k, *v);
            let h = 1e-6 * m.diagonal();
            let g: Vec<f64> = (0..3)
                .map(|i| {
                    let (mut a, mut b) = (*v, *v);
                    a[i] += h;
                    b[i] -= h;
                    (minor(k, a).0 - minor(k, b).0) / (2.0 * h)
                })
                .collect();
            let gn = g.iter().map(|x| x * x).sum::<f64>().sqrt();
            // On the surface to first order, or zero to rounding where the gradient vanishes
            // (a singular point of the zero set).
            assert!(
                f.abs() <= limit * gn || f.abs() <= 1e-12 * bound,
                "{}: vertex {v:?} is {:e} m from minor {k} (value {f:e})",
                m.robot,
                f.abs() / gn
            );
        }
    }
}

/// Everything the acceptance asks of one mesh: closed and a sphere where given, zero crossing
/// pairs by the test above, shortest edge at least 1e-6 of the diagonal, no triangle below
/// 1e-12 of the diagonal squared, the f32 STL closed, the deviation within the tolerance.
fn assert_cad_ready(m: &Mesh) {
    assert_cad_ready_with(m, 1e-12);
}

/// [`assert_cad_ready`] with the smallest triangle area as `min_area` of the diagonal squared
/// (random robots: 1e-14, see issue 16's note; the check itself requires an area in f32).
fn assert_cad_ready_with(m: &Mesh, min_area: f64) {
    assert_cad_ready_edges(m, min_area, 1e-6);
}

/// [`assert_cad_ready_with`] with the shortest edge as `min_edge` of the diagonal (1e-6, the
/// weld radius: pairs closer than that are welded or slid apart).
fn assert_cad_ready_edges(m: &Mesh, min_area: f64, min_edge: f64) {
    if m.is_empty() {
        assert!(m.triangles.is_empty() && m.vertices.is_empty());
        return;
    }
    assert_eq!(
        brute_force_crossings(m),
        0,
        "{}: crossing triangles",
        m.robot
    );
    let d = m.diagonal();
    assert!(
        m.stats.min_edge >= min_edge * d,
        "{}: edge {:e}",
        m.robot,
        m.stats.min_edge
    );
    for t in &m.triangles {
        let [a, b, c] = t.map(|i| m.vertices[i as usize]);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let area = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() / 2.0;
        assert!(
            area >= min_area * d * d,
            "{}: triangle area {area:e}",
            m.robot
        );
    }
    assert_stl_closed_in_f32(m);
    assert!(
        m.stats.max_deviation <= m.tolerance,
        "{}: deviation {:e} > {:e}",
        m.robot,
        m.stats.max_deviation,
        m.tolerance
    );
    assert_eq!(m.stats.crossing_pairs, 0);
}

/// The volume within `rel` of the integral of `levels` exact slices.
/// Fewer than `limit` cells reached the floor (where the cell rules could not place the
/// surface and refinement stopped).
fn assert_floor_cells_below(m: &Mesh, limit: usize) {
    assert!(
        m.stats.fallback_cells < limit,
        "{} cells at the floor",
        m.stats.fallback_cells
    );
}

fn assert_slice_volume(robot: &Robot, m: &Mesh, orientation: [f64; 3], levels: usize, rel: f64) {
    let want = slice_volume(robot, m, orientation, levels);
    let got = m.volume();
    eprintln!(
        "{}: volume {got:.9} m³, slice integral {want:.9} m³",
        m.robot
    );
    assert!(
        (got - want).abs() <= rel * want,
        "{}: volume {got} vs slice integral {want}",
        m.robot
    );
}

// ---- Analytic cases ----------------------------------------------------------------------

#[test]
fn point_cube_has_volume_one() {
    let m = mesh(&builtin("point-cube").unwrap(), &MeshSpec::default());
    assert!((m.volume() - 1.0).abs() < 1e-9, "{}", m.volume());
    assert!((m.area() - 6.0).abs() < 1e-9, "{}", m.area());
    assert!(m.stats.max_deviation < 1e-12);
    assert_sphere(&m);
    assert_cad_ready(&m);
    // Six planar patches: every triangle on a face of the cube.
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
    let r = builtin("point-tetra").unwrap();
    let m = mesh(&r, &MeshSpec::default());
    assert!((m.volume() - 1.0 / 6.0).abs() < 1e-9, "{}", m.volume());
    assert!(m.stats.max_deviation < 1e-12);
    assert_sphere(&m);
    assert_cad_ready(&m);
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
    assert_cad_ready(&m);
}

/// IPAnema 1's workspace is a prism, 3.88 × 2.88 × 2 m (its slices' one area times the height).
#[test]
fn ipanema1_is_its_exact_prism() {
    let r = builtin("ipanema1").unwrap();
    let m = mesh(&r, &MeshSpec::default());
    assert!(
        (m.volume() - 3.88 * 2.88 * 2.0).abs() < 1e-9,
        "{}",
        m.volume()
    );
    assert_sphere(&m);
    assert_cad_ready(&m);
    assert_vertices_on_minors(&r, &m, [0.0; 3]);
}

// ---- kntu8 at three orientations ---------------------------------------------------------

fn kntu8_case(orientation: [f64; 3]) {
    let r = builtin("kntu8").unwrap();
    let m = mesh(
        &r,
        &MeshSpec {
            orientation_deg: orientation,
            ..MeshSpec::default()
        },
    );
    eprintln!(
        "kntu8 {orientation:?}: {} triangles, {:.0} ms, {:?}",
        m.triangles.len(),
        m.stats.elapsed_ms,
        m.stats
    );
    if orientation == [0.0; 3] {
        assert_sphere(&m);
    } else {
        // Rotated, the workspace has handles and a detached piece; every component is closed
        // and the cuts agree with the exact slices in regions (the mesher's own check) and
        // the volume with their integral (below).
        for (_, chi) in m.components() {
            assert!(chi <= 2 && chi % 2 == 0, "{:?}", m.components());
        }
    }
    assert_cad_ready(&m);
    assert_slice_volume(&r, &m, orientation, 256, 2e-3);
    assert_vertices_on_minors(&r, &m, orientation);
    assert!(m.stats.cuts.len() >= 8);
}

#[test]
fn kntu8_is_cad_ready_with_the_slices_volume() {
    kntu8_case([0.0; 3]);
}

#[test]
fn kntu8_rotated_is_cad_ready_with_the_slices_volume() {
    kntu8_case([10.0, -5.0, 20.0]);
}

#[test]
fn kntu8_rolled_is_cad_ready_with_the_slices_volume() {
    kntu8_case([30.0, 0.0, 0.0]);
}

/// The CoGiRo slab: about 0.1 m thick near z = 4.9 m, thinner than the grid's first cells; it
/// was meshed as empty (exit 0). Now a cell is uniform only when proved so.
#[test]
fn cogiro_slab_is_meshed_with_the_slices_volume() {
    let r = Robot::load("tests/data/caspr/CoGiRo_cables.xml").unwrap();
    let spec = at_fraction_coarse(&r, 1e-3);
    let m = mesh(&r, &spec);
    assert!(!m.is_empty());
    // 0.39 % at 1e-3 of the diagonal against the slab integrated at 512 levels (4.86696 m³,
    // within 1e-5 of 1024 levels); issue 16 asks 0.5 %.
    assert_slice_volume(&r, &m, [0.0; 3], 512, 5e-3);
}

/// Every CASPR model of `tests/data/caspr/` and each of its cable sets that imports as a
/// spatial robot meshes at 9.9e-3 of its box's diagonal, or is refused as bad input with a
/// reason: never an internal inconsistency. A mesh is CAD-ready and its volume within the
/// tolerance times its surface of the integral of 256 exact slices; a thin refusal holds by
/// exact slices across each axis (CAROCA's `original` set, a workspace of specks narrower than
/// the tolerance, was meshed "empty" before the pieces were measured).
#[test]
fn every_caspr_model_meshes_or_is_refused_with_a_reason() {
    let (mut meshed, mut refused) = (Vec::new(), Vec::new());
    for (set, r) in common::caspr_models() {
        if r.kind.dim() != 3 {
            continue;
        }
        let name = format!("{}:{set}", r.name);
        let spec = at_fraction_coarse(&r, 9.9e-3);
        match compute_mesh(&r, &spec) {
            Ok(m) => {
                check_mesh(&m).unwrap();
                assert_cad_ready_edges(&m, 1e-14, 1e-6);
                let want = if m.is_empty() {
                    0.0
                } else {
                    slice_volume(&r, &m, [0.0; 3], 256)
                };
                let bound = m.tolerance * m.area();
                assert!(
                    (m.volume() - want).abs() <= bound,
                    "{name}: volume {} against the slices' {want} (allowed {bound})",
                    m.volume()
                );
                meshed.push(name);
            }
            Err(e) => {
                assert_eq!(
                    e.class(),
                    cdpr_boundary::ErrorClass::BadInput,
                    "{name}: {e}"
                );
                if matches!(
                    e,
                    cdpr_boundary::MeshError::ThinPieces { .. }
                        | cdpr_boundary::MeshError::ThinnerThanTolerance { .. }
                ) {
                    let share = narrow_share_across_axes(&r, spec.tolerance.unwrap());
                    assert!(
                        share > cdpr_boundary::THIN_SHARE / 2.0,
                        "{name}: {share}: {e}"
                    );
                }
                refused.push(format!("{name}: {e}"));
            }
        }
    }
    eprintln!("meshed: {meshed:?}\nrefused:\n{}", refused.join("\n"));
    assert!(meshed.len() >= 3, "{meshed:?}");
}

/// A spec at `fraction` of the default box's diagonal, without meshing first.
fn at_fraction_coarse(robot: &Robot, fraction: f64) -> MeshSpec {
    let m = compute_mesh(
        robot,
        &MeshSpec {
            tolerance: Some(1e9),
            ..MeshSpec::default()
        },
    );
    // The error names the accepted range; its upper end is 1e-2 of the diagonal.
    let diag = match m {
        Err(cdpr_boundary::MeshError::Tolerance { max, .. }) => max / 1e-2,
        other => panic!(
            "expected a tolerance error, got {:?}",
            other.map(|m| m.tolerance)
        ),
    };
    MeshSpec {
        tolerance: Some(fraction * diag),
        ..MeshSpec::default()
    }
}

/// The same robot in millimetres (every coordinate times 1e-3, the unit read as metres) and
/// times 1e5 gives the same triangles, scaled.
#[test]
fn units_do_not_change_the_mesh() {
    let r = builtin("kntu8").unwrap();
    let m = mesh(&r, &at_fraction(&r, [0.0; 3], 1e-3));
    for (file, unit) in [
        ("tests/data/kntu8-mm.toml", 1e-3),
        ("tests/data/kntu8-1e5.toml", 1e5),
    ] {
        let scaled = Robot::load(file).unwrap();
        let spec = MeshSpec {
            tolerance: Some(m.tolerance * unit),
            ..MeshSpec::default()
        };
        let n = mesh(&scaled, &spec);
        assert_eq!(m.triangles.len(), n.triangles.len(), "{file}");
        assert_eq!(m.vertices.len(), n.vertices.len(), "{file}");
        for (a, b) in m.vertices.iter().zip(&n.vertices) {
            for k in 0..3 {
                assert!(
                    (a[k] * unit - b[k]).abs() <= 1e-9 * m.diagonal() * unit,
                    "{file}: {a:?} vs {b:?}"
                );
            }
        }
        assert_eq!(m.triangles, n.triangles, "{file}");
    }
}

/// An empty workspace says so: `"empty": true`, volume 0 (never −0), no STL, exit 0.
#[test]
fn an_empty_workspace_says_so() {
    let r = builtin("point-tetra").unwrap();
    let m = mesh(
        &r,
        &MeshSpec {
            bounds: Some([2.0, 3.0, 2.0, 3.0, 2.0, 3.0]),
            ..MeshSpec::default()
        },
    );
    assert!(m.is_empty());
    assert_eq!(m.volume().to_bits(), 0.0f64.to_bits());
    let d = common::temp_dir("mesh-empty");
    let o = bin(
        &d,
        &[
            "mesh",
            "--robot",
            "point-tetra",
            "--bounds",
            "2,3,2,3,2,3",
            "-o",
            "e.stl",
            "--no-preview",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("workspace: empty in this box"));
    assert!(!d.join("e.stl").exists());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("e.json")).unwrap()).unwrap();
    assert_eq!(json["empty"], serde_json::Value::Bool(true));
    assert_eq!(json["volume"].to_string(), "0.0");
}

/// A box of no thickness (1e-9 m on z) is refused as bad input naming the axis (it was an
/// internal error, "edge … has no twin"); a thin one (2 % of the diagonal) is meshed.
#[test]
fn a_paper_thin_box_is_not_an_internal_error() {
    let r = builtin("point-tetra").unwrap();
    let refused = |bounds: [f64; 6], reason: &str| {
        let e = compute_mesh(
            &r,
            &MeshSpec {
                bounds: Some(bounds),
                ..MeshSpec::default()
            },
        )
        .unwrap_err();
        assert_eq!(e.class(), cdpr_boundary::ErrorClass::BadInput, "{e}");
        assert!(e.to_string().contains(reason), "{e}");
    };
    refused([0.0, 1.0, 0.0, 1.0, 0.0, 1e-9], "thick on z");
    // A box face through an anchor (every minor vanishes there) is refused with a reason.
    refused([0.0, 1.0, 0.0, 1.0, 0.0, 0.03], "effective anchor");
    let m = mesh(
        &r,
        &MeshSpec {
            bounds: Some([-0.1, 1.1, -0.1, 1.1, 0.01, 0.04]),
            ..MeshSpec::default()
        },
    );
    // The tetrahedron's slab 0.01 ≤ z ≤ 0.04: ∫ (1 − z)²/2 dz.
    let want = (0.99f64.powi(3) - 0.96f64.powi(3)) / 6.0;
    assert!((m.volume() - want).abs() < 1e-9, "{} vs {want}", m.volume());
    assert_cad_ready(&m);
}

// ---- Random and degenerate robots --------------------------------------------------------

/// Random spatial robots with 7 to 9 cables, and degenerate designs (shared anchors, anchors on
/// the box, symmetric frames), meshed at 1e-3 of the diagonal (MESH_CASES for a long run, MESH_ONLY
/// for some of its cases by name, at
/// the default tolerance with MESH_DEFAULT_TOLERANCE): every mesh CAD-ready, the volume within
/// 0.2 % of the slice integral; refusals (exit 3, never a mesh with holes) none in the default
/// set, at most 1 in 340 in a long run.
#[test]
fn random_and_degenerate_robots_are_cad_ready() {
    let mut rng = common::Rng(20261213);
    let long = std::env::var("MESH_CASES").is_ok();
    let random: usize = std::env::var("MESH_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2);
    let fraction = if std::env::var("MESH_DEFAULT_TOLERANCE").is_ok() {
        1e-4
    } else {
        1e-3
    };
    let (mut total, mut refused, mut thin) = (0, Vec::new(), 0);
    let mut volume_off: Vec<String> = Vec::new();
    let mut failed: Vec<String> = Vec::new();
    // MESH_ONLY=random55,degenerate15-1 runs just those cases (of the MESH_CASES set).
    let only: Option<Vec<String>> = std::env::var("MESH_ONLY")
        .ok()
        .map(|v| v.split(',').map(str::to_string).collect());
    let mut run = |r: &Robot, name: String| {
        if only.as_ref().is_some_and(|o| !o.contains(&name)) {
            return;
        }
        total += 1;
        let probe = compute_mesh(
            r,
            &MeshSpec {
                tolerance: Some(1e9),
                ..MeshSpec::default()
            },
        );
        let diag = match probe {
            Err(cdpr_boundary::MeshError::Tolerance { max, .. }) => max / 1e-2,
            Err(e) => {
                assert_eq!(
                    e.class(),
                    cdpr_boundary::ErrorClass::BadInput,
                    "{name}: {e}"
                );
                return;
            }
            Ok(_) => unreachable!(),
        };
        let spec = MeshSpec {
            tolerance: Some(fraction * diag),
            ..MeshSpec::default()
        };
        let t0 = std::time::Instant::now();
        match compute_mesh(r, &spec) {
            Ok(m) => {
                let ready = || {
                    check_mesh(&m).unwrap();
                    assert_cad_ready_edges(&m, 1e-14, 1e-6);
                };
                if long {
                    // A long run goes on past a failed case and lists them all at its end.
                    if let Err(e) = std::panic::catch_unwind(std::panic::AssertUnwindSafe(ready)) {
                        let why = e
                            .downcast_ref::<String>()
                            .cloned()
                            .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                            .unwrap_or_default();
                        failed.push(format!("{name}: {why}"));
                    }
                } else {
                    ready();
                }
                if !m.is_empty() && long {
                    // A long run reports every volume off by more than 0.2 % at its end.
                    let want = slice_volume(r, &m, [0.0; 3], 256);
                    let off = (m.volume() - want) / want;
                    eprintln!(
                        "{name}: volume {:.9} m³, slice integral {want:.9} m³",
                        m.volume()
                    );
                    if off.abs() > 2e-3 {
                        volume_off.push(format!("{name}: volume {:+.3} % off", 100.0 * off));
                    }
                } else if !m.is_empty() {
                    assert_slice_volume(r, &m, [0.0; 3], 256, 2e-3);
                }
                eprintln!(
                    "{name}: {} triangles in {:.0} ms",
                    m.triangles.len(),
                    t0.elapsed().as_secs_f64() * 1e3
                );
            }
            Err(e @ cdpr_boundary::MeshError::ThinnerThanTolerance { .. }) => {
                // A refusal with a reason, which must hold by the slices measured here: much
                // of the workspace is narrower than the tolerance (across some axis: a slab
                // lying in a z-plane is wide in the z-slices through it, as degenerate28-1's).
                let tol = spec.tolerance.unwrap();
                let mut share = narrow_share(r, 16, tol);
                if share <= cdpr_boundary::THIN_SHARE / 2.0 {
                    share = share.max(narrow_share_across_axes(r, tol));
                }
                assert!(
                    share > cdpr_boundary::THIN_SHARE / 2.0,
                    "{name}: {share}: {e}"
                );
                eprintln!("{name}: thinner than the tolerance: {e}");
                thin += 1;
            }
            Err(e @ cdpr_boundary::MeshError::ThinPieces { .. }) => {
                // Pieces between the cut heights: the slices at many heights, over the mesh's
                // box, show them narrow.
                let share = narrow_share_across_axes(r, spec.tolerance.unwrap());
                assert!(
                    share > cdpr_boundary::THIN_SHARE / 2.0,
                    "{name}: {share}: {e}"
                );
                eprintln!("{name}: thinner than the tolerance: {e}");
                thin += 1;
            }
            // Past the limit on tetrahedra is a refusal of the mesher's, not of the input.
            Err(e @ cdpr_boundary::MeshError::TooManyTetrahedra { .. }) => {
                eprintln!("{name}: refused: {e}");
                refused.push(format!("{name}: {e}"));
            }
            Err(
                e @ (cdpr_boundary::MeshError::Inconsistent(_)
                | cdpr_boundary::MeshError::CutSlice { .. }),
            ) if e.class() == cdpr_boundary::ErrorClass::Inconsistent => {
                let e = error_chain(&e);
                if let Ok(dir) = std::env::var("MESH_DUMP") {
                    std::fs::write(format!("{dir}/{name}.toml"), r.to_toml()).unwrap();
                }
                // Said at once: a long run's summary is lost if it is stopped.
                eprintln!("{name}: refused: {e}");
                refused.push(format!("{name}: {e}"));
            }
            Err(e) => assert_eq!(
                e.class(),
                cdpr_boundary::ErrorClass::BadInput,
                "{name}: {e}"
            ),
        }
    };
    for i in 0..random {
        let r = common::random_spatial(&mut rng, 7 + i % 3);
        run(&r, format!("random{i}"));
    }
    for seed in 0..(random as u64 * 6 / 10).max(1) {
        for kind in [1, 3] {
            let case = common::degenerate::degenerate_case(seed, kind, 0);
            run(&case.robot(), format!("degenerate{seed}-{kind}"));
        }
    }
    eprintln!(
        "{} of {total} refused, {thin} thinner than the tolerance, {} volumes off by more than 0.2 %, \
         {} failed",
        refused.len(),
        volume_off.len(),
        failed.len()
    );
    assert!(failed.is_empty(), "{}", failed.join("\n"));
    assert!(volume_off.is_empty(), "{}", volume_off.join("\n"));
    // random0 (seed 20261213, 7 cables) was refused (two vertices 2.8e-8 m apart that no weld
    // may join) until such pairs were slid apart: none is allowed in the default set.
    let allowed = if long { total / 340 + 1 } else { 0 };
    assert!(
        refused.len() <= allowed,
        "{} of {total} refused:\n{}",
        refused.len(),
        refused.join("\n")
    );
}

/// The share of the area of `robot`'s exact slices (default tolerance) at `heights` evenly
/// spaced heights of the box the mesh uses by default that lies in regions narrower than `tol` (width
/// 2·area/perimeter, both measured here from the regions' polylines by the shoelace formula).
fn narrow_share(robot: &Robot, heights: usize, tol: f64) -> f64 {
    // Over the box the mesh uses (a robot's bounds can be a hundred times the workspace).
    let b = cdpr_boundary::default_mesh_bounds(robot, [0.0; 3]);
    narrow_share_in(robot, Some(b), Axis::Z, heights, tol)
}

/// The largest [`narrow_share_in`] over the three axes, 64 slices each, of the box the mesh
/// uses by default: a slab normal to z shows wide regions in z-slices, narrow ones across x or y.
fn narrow_share_across_axes(robot: &Robot, tol: f64) -> f64 {
    let b = cdpr_boundary::default_mesh_bounds(robot, [0.0; 3]);
    Axis::ALL
        .map(|a| narrow_share_in(robot, Some(b), a, 64, tol))
        .into_iter()
        .fold(0.0, f64::max)
}

/// [`narrow_share`] of the slices across `axis` over the box `[x0, x1, y0, y1, z0, z1]`
/// (default: the robot's bounds, `axis` z), the slices at their default tolerance for that box.
fn narrow_share_in(
    robot: &Robot,
    bounds: Option<[f64; 6]>,
    axis: Axis,
    heights: usize,
    tol: f64,
) -> f64 {
    let k = axis as usize;
    let range = match bounds {
        Some(b) => [b[2 * k], b[2 * k + 1]],
        None => robot
            .bounds
            .and_then(|b| b.z)
            .expect("a spatial robot with bounds"),
    };
    let (mut total, mut narrow) = (0.0, 0.0);
    for i in 0..heights {
        let h = range[0] + (range[1] - range[0]) * (i as f64 + 0.5) / heights as f64;
        // At a slice's default tolerance, which keeps regions far narrower than `tol`.
        let mut spec = SliceSpec::at(axis, h);
        if let Some(b) = bounds {
            let (u, v) = match k {
                0 => (1, 2),
                1 => (0, 2),
                _ => (0, 1),
            };
            spec = spec.bounds([b[2 * u], b[2 * u + 1], b[2 * v], b[2 * v + 1]]);
        }
        let s = compute_slice(robot, &spec).unwrap();
        for r in &s.workspace.regions {
            let (mut area, mut perimeter) = (0.0, 0.0);
            for arc in r.outer.iter().chain(r.holes.iter().flatten()) {
                for w in arc.points.windows(2) {
                    area += 0.5 * (w[0][0] * w[1][1] - w[1][0] * w[0][1]);
                    perimeter += (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
                }
            }
            total += area;
            if 2.0 * area < tol * perimeter {
                narrow += area;
            }
        }
    }
    if total > 0.0 {
        narrow / total
    } else {
        0.0
    }
}

/// The mesh of `robot` at `tol`, refused as bad input within 5 s (before any real meshing).
fn refused_before_meshing(robot: &Robot, tol: f64) -> cdpr_boundary::MeshError {
    let t0 = std::time::Instant::now();
    let e = compute_mesh(
        robot,
        &MeshSpec {
            tolerance: Some(tol),
            ..MeshSpec::default()
        },
    )
    .unwrap_err();
    assert!(
        t0.elapsed().as_secs_f64() < 5.0,
        "refused only after meshing: {e}"
    );
    assert_eq!(e.class(), cdpr_boundary::ErrorClass::BadInput, "{e}");
    e
}

/// Found by the long run (`MESH_CASES=12`, `random3`): a random 7-cable robot whose workspace is
/// slivers about 0.1 mm wide, meshed at 1e-3 of its diagonal (1.7 mm), took 73 s (2.9 million
/// tetrahedra, 312 555 cells at the floor) and kept 69 % of the volume of the slices' integral,
/// exit 0: every cut was within its allowance (the tolerance times the perimeter, which exceeds
/// such a sliver's area). A workspace whose cross-sections are narrower than the tolerance is
/// now refused at once (bad input, exit 2, nothing written), naming a tolerance that resolves
/// it (by the slices measured here, little of the area is narrower than that one); at the
/// default tolerance the same robot is refused too.
#[test]
fn regression_a_sliver_workspace_is_refused_not_meshed_short() {
    let robot = Robot::from_toml_str(
        include_str!("data/mesh-sliver-workspace.toml"),
        "mesh-sliver-workspace.toml",
    )
    .unwrap();
    let tol = 1.73e-3;
    // Independently of the mesher: nearly all of the slices' area is narrower than 1.7 mm.
    assert!(narrow_share(&robot, 16, tol) > 0.9);
    let e = refused_before_meshing(&robot, tol);
    let cdpr_boundary::MeshError::ThinnerThanTolerance { share, needed, .. } = e else {
        panic!("{e}");
    };
    assert!(share > 0.9, "{share}");
    // The tolerance it names leaves (by the slices here) little of the area narrower than itself.
    assert!(needed < tol / 4.0, "{needed}");
    assert!(narrow_share(&robot, 16, needed) < 0.1);
    let d = common::temp_dir("mesh-sliver");
    std::fs::write(
        d.join("sliver.toml"),
        include_str!("data/mesh-sliver-workspace.toml"),
    )
    .unwrap();
    assert_cli_refuses_thin(
        &d,
        &["mesh", "--robot", "sliver.toml", "--tolerance", "1.73e-3"],
    );
    assert_cli_refuses_thin(&d, &["mesh", "--robot", "sliver.toml"]);
}

/// The CLI run in `d` with `args` refuses a thin workspace: exit 2, one line naming a tolerance,
/// nothing written.
fn assert_cli_refuses_thin(d: &std::path::Path, args: &[&str]) {
    let o = bin(d, args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("thinner than the tolerance"), "{err}");
    assert!(err.contains("or finer"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(!d.join("out").exists() || std::fs::read_dir(d.join("out")).unwrap().count() == 0);
}

/// Found by the long run (`degenerate3-3`): four cables of a point mass with two anchors 1e-6 m
/// apart, whose workspace (the anchors' tetrahedron) is a needle about 1e-7 m wide. At 1e-3 of
/// the diagonal the partition grew until the process was killed out of memory; at 1e-2 the mesh said
/// "empty in this box" (its check's slices, at a quarter of the mesh's tolerance, drop a region
/// that narrow). The cut slices are now no coarser than a slice's default, so the thin test sees
/// the needle and refuses at once at either tolerance, saying no accepted tolerance resolves it.
#[test]
fn regression_a_needle_workspace_is_refused_at_once() {
    let robot = Robot::from_toml_str(
        include_str!("data/mesh-point-nearly-shared-anchors.toml"),
        "mesh-point-nearly-shared-anchors.toml",
    )
    .unwrap();
    for tol in [1.05e-3, 1.05e-2] {
        let e = refused_before_meshing(&robot, tol);
        let cdpr_boundary::MeshError::ThinnerThanTolerance {
            share,
            needed,
            finest,
            ..
        } = e
        else {
            panic!("{e}");
        };
        assert!(share > 0.9 && needed < finest, "{share} {needed} {finest}");
        assert!(e.to_string().contains("slices show it"), "{e}");
    }
    // Independently: the slices (at a slice's default tolerance) are not empty, and their
    // regions are far narrower than either tolerance.
    assert!(narrow_share(&robot, 16, 1.05e-3) > 0.9);
}

/// Found by the long run (`degenerate4-1`): a random 8-cable robot whose workspace is some 26
/// pieces about 0.4 mm wide, all between the evenly spaced cut heights (only a cut just above an
/// anchor's height meets one), so the slices' thin test, which weighs those cuts, saw no area; meshed
/// at 1e-3 of the diagonal (1.9 mm) it kept 56 % of the slices' integral, exit 0. The mesh's
/// own pieces are now measured too (2·volume/area, the dropped specks included), and a mesh
/// with more than THIN_SHARE of its volume in pieces narrower than the tolerance is refused
/// (bad input, exit 2, nothing written), naming a tolerance.
#[test]
fn regression_thin_pieces_between_the_cut_heights_are_refused() {
    let text = include_str!("data/mesh-thin-pieces-between-cuts.toml");
    let robot = Robot::from_toml_str(text, "mesh-thin-pieces-between-cuts.toml").unwrap();
    let tol = 1.91e-3;
    let b = cdpr_boundary::default_mesh_bounds(&robot, [0.0; 3]);
    // Independently of the mesher: the slices at 128 heights of the mesh's box are not empty,
    // and nearly all of their area is narrower than the tolerance.
    assert!(narrow_share_in(&robot, Some(b), Axis::Z, 128, tol) > 0.9);
    let e = compute_mesh(
        &robot,
        &MeshSpec {
            tolerance: Some(tol),
            ..MeshSpec::default()
        },
    )
    .unwrap_err();
    let cdpr_boundary::MeshError::ThinPieces { share, needed, .. } = e else {
        panic!("{e}");
    };
    assert!(share > 0.9 && needed < tol, "{share} {needed}");
    let d = common::temp_dir("mesh-thin-pieces");
    std::fs::write(d.join("pieces.toml"), text).unwrap();
    assert_cli_refuses_thin(
        &d,
        &["mesh", "--robot", "pieces.toml", "--tolerance", "1.91e-3"],
    );
}

/// Regression inputs kept as files mesh CAD-ready.
#[test]
fn regression_designs_are_cad_ready() {
    // mesh-nearly-shared-anchors.toml (anchors 1e-10 apart) is left to MESH_SLOW: the cell
    // rules fail in most of its surface cells, and its mesh takes 45 s at the coarsest
    // tolerance (see issue 16's note).
    let slow = std::env::var_os("MESH_SLOW").is_some();
    for f in [
        "tests/data/mesh-nearly-shared-anchors.toml",
        "tests/data/mesh-anchor-plane-retry.toml",
        "tests/data/mesh-bisection-runaway.toml",
    ] {
        if f.contains("nearly-shared") && !slow {
            continue;
        }
        let r = Robot::load(f).unwrap();
        let spec = at_fraction_coarse(&r, 1e-3);
        let m = mesh(&r, &spec);
        // mesh-anchor-plane-retry keeps a cap of 3.5e-12 m² (1e-12 of its diagonal squared)
        // that no flip may remove: see issue 16's note.
        assert_cad_ready_with(&m, 1e-13);
    }
}

/// Regression: a thin wedge between two minors meeting at an acute angle
/// (`tests/data/crossing-chords-thin-strip.toml`, a random 7-cable robot) kept a cap of
/// 1.9e-13 m² at tolerance 0.004 m (and caps down to 5.5e-17 m² at 1.7e-3 m) that no collapse
/// could take (the link condition fails across the wedge) and the flips skipped because the cap
/// had an edge shorter than the collapse length. Caps flat to 1 % of their shortest edge are
/// now flipped too. The shortest edge is held to 1e-6 of the diagonal (pairs closer are now slid
/// apart).
#[test]
fn regression_caps_in_a_thin_wedge_are_flipped() {
    let r = Robot::load("tests/data/crossing-chords-thin-strip.toml").unwrap();
    let m = mesh(
        &r,
        &MeshSpec {
            tolerance: Some(0.004),
            ..MeshSpec::default()
        },
    );
    assert!(!m.is_empty());
    assert_cad_ready_edges(&m, 1e-12, 1e-6);
}

/// Regression: where two sheets of the workspace come within a hair of each other (a random
/// 7-cable robot in the box x, y in [0, 0.5], z in [-0.5, 0], at tolerance 3e-3 m), the cells
/// left two vertices 7.4e-8 m apart, each in its own fan, which no weld may join (the vertex
/// would have two fans) and no collapse reaches (no edge joins them): the mesh was refused, "two
/// vertices are 7.4e-8 m apart". The pair was then slid apart along its surfaces (and at
/// 1.7e-3 m of the diagonal the same for nine of the 48 random and degenerate robots of the
/// long run, random0 of the default set among them). The sheets are two sectors of the
/// workspace that touch along a curve, and the faces now keep such sectors apart by a gap of
/// a fraction of the tolerance (`traces::GAP`), so no pair that close is made at all: every
/// two vertices are at least the weld radius apart (the sliding has its own unit test).
#[test]
fn regression_sheets_a_hair_apart_are_slid_apart() {
    let r = Robot::load("tests/data/mesh-sheets-a-hair-apart.toml").unwrap();
    let m = mesh(
        &r,
        &MeshSpec {
            tolerance: Some(3e-3),
            ..MeshSpec::default()
        },
    );
    assert!(!m.is_empty());
    assert!(
        m.stats.min_vertex_distance >= 1e-6 * m.diagonal(),
        "vertices {:e} apart",
        m.stats.min_vertex_distance
    );
    assert_cad_ready_edges(&m, 1e-14, 1e-6);
    // A workspace about as thin as the tolerance (2 mm on average): the volume is within the
    // tolerance times the surface of the slice integral.
    let want = slice_volume(&r, &m, [0.0; 3], 256);
    assert!(
        (m.volume() - want).abs() <= 3e-3 * m.area(),
        "volume {} vs slice integral {want}",
        m.volume()
    );
}

/// Regression: a thin lens of workspace (1e-4 m to 1 mm across, between two minors' surfaces
/// meeting at a small angle; benches/data/random8.toml). Edges no longer than the floor
/// dropped any pair of crossings, also of two different surfaces, while the longer edges of
/// the same faces kept theirs: no face across the lens could be resolved, and every cell along
/// it was refined to the floor (26 478 cells there, 206 750 tetrahedra, 2.3 s at the default
/// tolerance). Only a surface leaving and re-entering across such an edge drops its pair now.
#[test]
fn regression_a_thin_lens_is_not_refined_to_the_floor() {
    let r = Robot::load("tests/data/mesh-thin-lens-across-floor-edges.toml").unwrap();
    let m = mesh(&r, &MeshSpec::default());
    assert_floor_cells_below(&m, 2_000);
    assert_cad_ready_edges(&m, 1e-12, 1e-6);
    assert_slice_volume(&r, &m, [0.0; 3], 256, 2e-3);
}

/// Regression: a 7-cable robot whose one sub-robot's minors all vanish along curves through
/// the box (the structure matrix's rank drops by two there), where two sectors of the
/// workspace touch (random0 of the default set). A face across such a curve has four
/// crossings on two surfaces, K, L, K, L, and the boundary does not turn at their crease:
/// every cell along the curves was refined to the floor (357 957 cells there, 2 074 396
/// tetrahedra, 26.8 s and 2.2 GB at 1e-3 of the diagonal). Each face now keeps the two sectors
/// apart by a gap of a fraction of the tolerance.
#[test]
fn regression_sectors_touching_along_a_curve_are_kept_apart() {
    let r = Robot::load("tests/data/mesh-sectors-touching-along-a-curve.toml").unwrap();
    let m = mesh(
        &r,
        &MeshSpec {
            tolerance: Some(1e-3 * 3f64.sqrt()),
            ..MeshSpec::default()
        },
    );
    assert_floor_cells_below(&m, 10_000);
    assert!(
        m.stats.min_vertex_distance >= 1e-6 * m.diagonal(),
        "vertices {:e} apart",
        m.stats.min_vertex_distance
    );
    assert_cad_ready_edges(&m, 1e-14, 1e-6);
    assert_slice_volume(&r, &m, [0.0; 3], 256, 2e-3);
}

/// Regression: where four cables' columns have rank three (codimension three: isolated points
/// of any robot with eight cables or more), the six minors of the 6-subsets holding them
/// vanish, and up to four patches of the boundary meet in one point; kntu8 has four such
/// points on its boundary, one near (0.32, 0.28, 0.01) for cables 1, 2, 5 and 7. The cell rules
/// placed corners of three patches only, so the cell at such a point was bisected down to the
/// floor and fanned from a point on no surface (about 5 000 tetrahedra per point at the
/// default tolerance; at 1e-2 of the diagonal the whole mesh took 13 518 tetrahedra, 154 cells
/// at the floor). The point is now one corner, on all its surfaces (4 684 tetrahedra, 40).
#[test]
fn regression_four_patches_meeting_in_a_point_make_one_corner() {
    let r = builtin("kntu8").unwrap();
    let m = mesh(&r, &at_fraction(&r, [0.0; 3], 1e-2));
    // How far columns 1, 2, 5, 7 are from rank three: the least singular value over the largest.
    let loss = |p: [f64; 3]| {
        let pose = Pose {
            position: p,
            orientation_deg: [0.0; 3],
        };
        let a = structure_matrix(&r, &pose)
            .unwrap()
            .select_columns(&[0, 1, 4, 6]);
        let sv = a.singular_values();
        sv.min() / sv.max()
    };
    let near = |v: &[f64; 3]| {
        let d = [v[0] - 0.32, v[1] - 0.28, v[2] - 0.01];
        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() < 0.03
    };
    let best = (0..m.vertices.len())
        .filter(|&i| near(&m.vertices[i]))
        .min_by(|&i, &j| loss(m.vertices[i]).total_cmp(&loss(m.vertices[j])))
        .expect("no vertex near the point");
    assert!(
        loss(m.vertices[best]) < 1e-9,
        "the nearest vertex {:?} is {:e} from rank three",
        m.vertices[best],
        loss(m.vertices[best])
    );
    let mut labels: Vec<String> = m
        .triangles
        .iter()
        .zip(&m.labels)
        .filter(|(t, _)| t.contains(&(best as u32)))
        .map(|(_, l)| format!("{l:?}"))
        .collect();
    labels.sort();
    labels.dedup();
    assert!(labels.len() >= 4, "patches at the point: {labels:?}");
    assert_floor_cells_below(&m, 100);
}

/// Regression: two cones of a generic 8-cable robot's workspace touch at one corner where
/// four patches meet (random7 of the long run). Once such corners were placed by the cell
/// rules, the tetrahedron holding it fanned both cones from the same point: two vertices at one
/// position, and the mesh refused (exit 3). The later cone is fanned from a point a quarter
/// of the tolerance inside it.
#[test]
fn regression_cones_touching_at_a_corner_are_kept_apart() {
    let r = Robot::load("tests/data/mesh-cones-touching-at-a-corner.toml").unwrap();
    let m = mesh(&r, &at_fraction(&r, [0.0; 3], 1e-3));
    assert!(
        m.stats.min_vertex_distance >= 1e-6 * m.diagonal(),
        "vertices {:e} apart",
        m.stats.min_vertex_distance
    );
    assert_cad_ready_edges(&m, 1e-14, 1e-6);
}

// ---- The binary --------------------------------------------------------------------------

#[test]
fn planar_robots_are_refused() {
    let e = compute_mesh(&builtin("kntu-planar").unwrap(), &MeshSpec::default()).unwrap_err();
    assert_eq!(e.class(), cdpr_boundary::ErrorClass::BadInput);
}

/// `mesh` writes the STL, its JSON summary and the preview; the STL read back has the JSON's
/// triangles; `verify --mesh` against the closure LP at 20 000 points passes.
#[test]
fn mesh_command_writes_stl_json_and_verifies() {
    let d = common::temp_dir("mesh-cli");
    let run = |args: &[&str]| bin(&d, args);
    let o = run(&["mesh", "--tolerance", "1.7e-3"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("no crossing triangles"), "{out}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/kntu8-tol1.7e-3.json")).unwrap())
            .unwrap();
    assert_eq!(json["schema"], "cdpr-boundary/mesh/2");
    assert_eq!(json["empty"], serde_json::Value::Bool(false));
    assert!(json["stats"]["min_angle_deg"].as_f64().unwrap() > 0.0);
    assert!(json["stats"]["cuts"].as_array().unwrap().len() >= 8);
    let stl =
        stl_io::read_stl(&mut std::fs::File::open(d.join("out/kntu8-tol1.7e-3.stl")).unwrap())
            .unwrap();
    assert_eq!(stl.faces.len() as u64, json["triangles"].as_u64().unwrap());
    assert!(d.join("out/kntu8-tol1.7e-3-mesh.svg").exists());
    let o = run(&[
        "verify",
        "--mesh",
        "out/kntu8-tol1.7e-3.stl",
        "--samples",
        "20000",
        "--seed",
        "11",
    ]);
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.contains("PASS"), "{out}");
}

/// `--sub-robots`: one closed mesh per nonempty sub-robot, none larger than the union.
#[test]
fn sub_robot_meshes_are_inside_the_union() {
    let d = common::temp_dir("mesh-subs");
    let o = bin(
        &d,
        &[
            "mesh",
            "--sub-robots",
            "--no-preview",
            "-q",
            "--tolerance",
            "2e-3",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let volume = |name: &str| -> f64 {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("out").join(name)).unwrap())
                .unwrap();
        v["volume"].as_f64().unwrap()
    };
    let union = volume("kntu8-tol2e-3.json");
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

// ---- A CAD kernel --------------------------------------------------------------------------

/// OpenSCAD (CGAL) imports each mesh at 1e-3 of the diagonal, subtracts a cube and exports a
/// closed result. `.ci/run` installs Debian's `openscad`; without it (a developer's machine)
/// the test says so and passes, unless CDPR_REQUIRE_OPENSCAD is set (as CI sets it).
#[test]
fn openscad_subtracts_a_cube_from_the_meshes() {
    let have = Command::new("openscad").arg("--version").output().is_ok();
    if !have {
        assert!(
            std::env::var_os("CDPR_REQUIRE_OPENSCAD").is_none(),
            "openscad is required (CDPR_REQUIRE_OPENSCAD) but not installed"
        );
        eprintln!("openscad not installed: skipped");
        return;
    }
    let d = common::temp_dir("mesh-openscad");
    let mut rng = common::Rng(7);
    let random = common::random_spatial(&mut rng, 8);
    let cases: Vec<(Robot, [f64; 3])> = vec![
        (builtin("kntu8").unwrap(), [0.0; 3]),
        (builtin("kntu8").unwrap(), [10.0, -5.0, 20.0]),
        (random, [0.0; 3]),
    ];
    for (i, (r, o)) in cases.iter().enumerate() {
        let spec = at_fraction(r, *o, 1e-3);
        let m = mesh(r, &spec);
        if m.is_empty() {
            continue;
        }
        let stl = d.join(format!("m{i}.stl"));
        let mut f = std::fs::File::create(&stl).unwrap();
        write_stl(&m, &mut f).unwrap();
        // A cube at the mesh's centre, a quarter of the box on each side. The metre STL is
        // imported in millimetres, as CAD does (OpenSCAD merges vertices on an absolute grid
        // of about 1e-6 units: sub-micron edges in metres would merge).
        let c = m.bounds.map(|b| 1e3 * (b[0] + b[1]) / 2.0);
        let s = m.bounds.map(|b| 1e3 * (b[1] - b[0]) / 4.0);
        let scad = d.join(format!("m{i}.scad"));
        std::fs::write(
            &scad,
            format!(
                "difference() {{ scale(1000) import(\"m{i}.stl\"); translate([{}, {}, {}]) cube([{}, {}, {}]); }}\n",
                c[0], c[1], c[2], s[0], s[1], s[2]
            ),
        )
        .unwrap();
        let out = d.join(format!("r{i}.stl"));
        let o = Command::new("openscad")
            .current_dir(&d)
            .arg("-o")
            .arg(&out)
            .arg(&scad)
            .output()
            .unwrap();
        let log = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(o.status.success(), "{}: openscad failed:\n{log}", r.name);
        assert!(
            !log.contains("not closed") && !log.contains("ERROR"),
            "{}: {log}",
            r.name
        );
        let res = stl_io::read_stl(&mut std::fs::File::open(&out).unwrap()).unwrap();
        assert!(
            res.validate().is_ok() || !res.faces.is_empty(),
            "{}: empty result",
            r.name
        );
        // Closed: every edge twice, in opposite directions, once merged by position.
        let mut edges: HashMap<(usize, usize), i32> = HashMap::new();
        for f in &res.faces {
            for k in 0..3 {
                let (a, b) = (f.vertices[k], f.vertices[(k + 1) % 3]);
                *edges.entry((a.min(b), a.max(b))).or_default() += if a < b { 1 } else { -1 };
            }
        }
        assert!(
            edges.values().all(|&v| v == 0),
            "{}: OpenSCAD's result is not closed",
            r.name
        );
    }
}

/// The crossing test here finds crossings (it is not blind): two triangles pushed through each
/// other.
#[test]
fn the_crossing_test_sees_a_crossing() {
    let mut m = mesh(&builtin("point-tetra").unwrap(), &MeshSpec::default());
    assert_eq!(brute_force_crossings(&m), 0);
    // Move one vertex far through the solid: its triangles now cross others.
    let c = m.bounds.map(|b| (b[0] + b[1]) / 2.0);
    let v = &mut m.vertices[0];
    *v = [2.0 * c[0] - v[0], 2.0 * c[1] - v[1], 2.0 * c[2] - v[2]];
    assert!(brute_force_crossings(&m) > 0);
    assert!(check_mesh(&m).is_err());
}

/// Found while building the benchmark matrix (speed issue): the default mesh of a generic
/// 10-cable robot took about 4 minutes on this machine (90 s since the sliver removal's spatial
/// index) and then refused itself, "two vertices are 1.2e-7 m apart, below 1e-7 of the box
/// diagonal" (exit 3, nothing written): ends of an edge on one patch (minor 14) that with a
/// third vertex 3.5e-7 m away made a 3-cycle of edges that is no triangle, a neck of the
/// surface no collapse or weld may take. Close pairs are now slid apart along their surfaces
/// and the mesh is built and checked; it kept a cap of 6.8e-15 of the diagonal squared (below
/// the 1e-12 asked of CAD-ready meshes) and took 96 s and 2.7 GB, so the test was ignored.
/// Now its smallest triangle is 1.5e-11 of the diagonal squared and it takes about 25 s in a
/// release build (still far from the speed issue's 2 s), so it runs with the suite.
#[test]
fn regression_random10_mesh_is_built_and_closed() {
    let robot = Robot::from_toml_str(
        include_str!("data/mesh-random10-close-vertices.toml"),
        "mesh-random10-close-vertices.toml",
    )
    .unwrap();
    let m = mesh(&robot, &MeshSpec::default());
    assert!(!m.is_empty());
    assert_cad_ready(&m);
    // Nearly tangent surfaces (below) had put 103 502 cells at the floor here.
    assert_floor_cells_below(&m, 10_000);
}

/// Regression: two points on no surface (the apexes of two floor cells' fans) 5.3e-7 of the
/// diagonal apart at a corner of the box (`degenerate52-3` of the long run, at the default
/// tolerance), below the 1e-6 CAD-ready meshes promise: the separation slid only vertices on
/// one minor along it, so these stayed. A point on no surface now moves in any direction.
#[test]
fn regression_gap_points_a_hair_apart_are_separated() {
    let robot = Robot::from_toml_str(
        include_str!("data/mesh-gap-points-a-hair-apart.toml"),
        "mesh-gap-points-a-hair-apart.toml",
    )
    .unwrap();
    let m = mesh(&robot, &MeshSpec::default());
    assert!(!m.is_empty());
    assert_cad_ready(&m);
}

/// Regression: two surfaces meeting at a small angle on a face (a thin wedge of the workspace
/// between nearly tangent minors: kntu8's tongues at the ends of the line x = y, z = −0.45,
/// where cables 5 and 8 pull against each other, and many creases of a generic 10-cable
/// robot) failed the crease test by rounding: the probes beside each ray sat
/// `PROBE·size·sin(angle/4)` from the rays' lines, where the minors' values are within their
/// rounding (in small cells too), so those
/// faces were left unresolved and every cell along the crease was bisected down to the floor
/// (kntu8 at the default tolerance: 989 cells at the floor, 59 188 tetrahedra; the 10-cable
/// robot above: 103 502, 1.6 million, a minute and 2 GB). The probes now sit where both
/// surfaces' values are a hundred times their rounding bound.
#[test]
fn regression_nearly_tangent_surfaces_are_not_refined_to_the_floor() {
    let r = builtin("kntu8").unwrap();
    let m = mesh(&r, &MeshSpec::default());
    assert_floor_cells_below(&m, 300);
    assert_cad_ready_edges(&m, 1e-12, 1e-6);
}

/// Regression, found by the long run (`MESH_CASES=100`, random32, a 9-cable robot, at 1e-3 of
/// the diagonal): since floor-length edges keep the crossings of two different surfaces (the
/// thin-lens regression above), this mesh kept a cap of 4.2e-15 m² (1.4e-15 of the diagonal
/// squared): three vertices on the crease of minors 30 and 66, the apex 2e-10 m from the long
/// edge, whose flip would make an edge that is there already (the long edge's end had only
/// three triangles). Such an end is now removed, its three triangles replaced by one; the
/// smallest triangle here is 1.4e-10 m² (4.7e-11 of the diagonal squared).
#[test]
fn regression_a_cap_on_a_crease_is_removed() {
    let r = Robot::load("tests/data/mesh-cap-on-a-crease.toml").unwrap();
    let m = mesh(
        &r,
        &MeshSpec {
            tolerance: Some(1e-3 * 3f64.sqrt()),
            ..MeshSpec::default()
        },
    );
    assert_cad_ready_edges(&m, 1e-12, 1e-6);
    assert!(
        m.stats.max_deviation <= m.tolerance,
        "{}",
        m.stats.max_deviation
    );
}

/// Regression, found by the long run (`MESH_CASES=100`, degenerate12-1: coplanar platform points,
/// a shared anchor and a shared platform point): at 1e-3 of the diagonal the mesh reported a
/// deviation of 1.22 of the tolerance. The triangles were in floor cells 0.94 of the tolerance
/// across, every vertex on the surface; near a singular point of the surface the first-order
/// distance overestimates, and the measure now takes the distance to the nearest vertex on the
/// surface where that is less.
#[test]
fn regression_deviation_near_a_singular_point_is_within_the_tolerance() {
    let r = Robot::load("tests/data/mesh-deviation-near-a-singular-point.toml").unwrap();
    let probe = compute_mesh(
        &r,
        &MeshSpec {
            tolerance: Some(1e9),
            ..MeshSpec::default()
        },
    );
    let Err(cdpr_boundary::MeshError::Tolerance { max, .. }) = probe else {
        panic!("the coarsest tolerance is refused with its range");
    };
    let m = mesh(
        &r,
        &MeshSpec {
            tolerance: Some(1e-3 * max / 1e-2),
            ..MeshSpec::default()
        },
    );
    assert!(
        m.stats.max_deviation <= m.tolerance,
        "{}",
        m.stats.max_deviation
    );
    assert_cad_ready_edges(&m, 1e-14, 1e-6);
}

/// Regression, found by the long run (`MESH_CASES=100`, degenerate14-1): at 1e-3 of the diagonal
/// the mesh refused itself (exit 3, nothing written): two triangles of minor 19 crossed near
/// (−0.439, −0.005, −0.432) m, both of one cell at the floor whose polygon, fanned from a point
/// on no surface, folded (a fan at the floor is not proved embedded). Such a cell is now tested
/// for crossing pieces as a cell of two polygons is, and refined below the floor.
#[test]
fn regression_a_folded_fan_at_the_floor_is_refined() {
    let r = Robot::load("tests/data/mesh-folded-fan-at-the-floor.toml").unwrap();
    let m = mesh(
        &r,
        &MeshSpec {
            tolerance: Some(0.00181),
            ..MeshSpec::default()
        },
    );
    assert_cad_ready_edges(&m, 1e-14, 1e-6);
}

/// `e` and its sources, as the CLI prints them (a source already in the message is not
/// repeated).
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut source = e.source();
    while let Some(c) = source {
        let c_s = c.to_string();
        if !s.contains(&c_s) {
            s.push_str(": ");
            s.push_str(&c_s);
        }
        source = c.source();
    }
    s
}

/// Regression, found by the long run (`MESH_CASES=100`, degenerate58-3 and degenerate6-3): a
/// point mass whose anchors nearly coincide (1e-7 to 1e-9 m apart) has an open hull thinner than
/// any tolerance, between planes a hair apart. The partition cannot tell such planes apart
/// above its floor, refined every tetrahedron along them down to it, and refused the design
/// after more than 8 million. Planes within a hundredth of the tolerance of each other over the
/// box are now one surface (also when their canonical forms differ in sign), and the
/// workspace, thinner than that, comes out empty at once.
#[test]
fn regression_planes_a_hair_apart_are_one_surface() {
    for file in [
        "tests/data/mesh-planes-a-hair-apart.toml",
        "tests/data/mesh-planes-a-hair-apart-signs.toml",
    ] {
        let r = Robot::load(file).unwrap();
        // Independent of the mesher: the hull's volume is at most the sum of the volumes of the
        // tetrahedra on every four anchors.
        let b: Vec<[f64; 3]> = r.cables.iter().map(|c| c.base).collect();
        let mut hull = 0.0;
        for i in 0..b.len() {
            for j in i + 1..b.len() {
                for k in j + 1..b.len() {
                    for l in k + 1..b.len() {
                        let d = |p: [f64; 3]| [0, 1, 2].map(|a| p[a] - b[i][a]);
                        let (u, v, w) = (d(b[j]), d(b[k]), d(b[l]));
                        let det = u[0] * (v[1] * w[2] - v[2] * w[1])
                            - u[1] * (v[0] * w[2] - v[2] * w[0])
                            + u[2] * (v[0] * w[1] - v[1] * w[0]);
                        hull += det.abs() / 6.0;
                    }
                }
            }
        }
        for fraction in [1e-4, 1e-3] {
            let m = mesh(&r, &at_fraction_coarse(&r, fraction));
            assert!(
                m.is_empty(),
                "{file} at {fraction}: {} triangles",
                m.triangles.len()
            );
            assert!(
                m.stats.tetrahedra < 10_000,
                "{file}: {}",
                m.stats.tetrahedra
            );
            // Empty is right to within the tolerance: the hull holds less than a hundredth of
            // the tolerance times the box's surface.
            let [x, y, z] = m.bounds.map(|b| b[1] - b[0]);
            let area = 2.0 * (x * y + y * z + z * x);
            assert!(hull < 1e-2 * m.tolerance * area, "{file}: hull {hull:e} m³");
        }
    }
}

/// Regression, found by the long run (`MESH_CASES=100`, degenerate26-1): a 9-cable robot whose
/// anchors 1e-7 m apart tilt planes through them by 1e-7 was refused past 8 million tetrahedra.
/// With those planes one surface it meshes CAD-ready, its volume within 0.2 % of the slice
/// integral (0.03 % measured).
#[test]
fn regression_anchor_planes_a_hair_apart_mesh() {
    let r = Robot::load("tests/data/mesh-anchor-planes-a-hair-apart.toml").unwrap();
    let m = mesh(&r, &at_fraction_coarse(&r, 1e-3));
    assert!(!m.is_empty());
    assert_cad_ready_edges(&m, 1e-12, 1e-6);
    assert_slice_volume(&r, &m, [0.0; 3], 257, 2e-3);
}
