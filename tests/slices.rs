//! Exact slices: analytic point-mass cases, LP agreement on the built-ins, vertex residuals
//! against direct determinants, and a small closed loop strictly inside the box.

mod common;

use cdpr_boundary::{builtin, compute_slice, verify, ArcLabel, Robot, SliceSpec};
use common::assert_residuals;

fn slice(name: &str, spec: SliceSpec) -> (Robot, cdpr_boundary::SliceResult) {
    let r = builtin(name).unwrap();
    let s = compute_slice(&r, &spec).unwrap();
    (r, s)
}

fn planar() -> SliceSpec {
    SliceSpec::planar()
}

#[test]
fn point_triangle_is_the_triangle() {
    let (r, s) = slice("point-triangle", planar());
    assert_eq!(s.workspace.regions.len(), 1);
    assert!(
        (s.workspace.area - 0.5).abs() < 1e-12,
        "{}",
        s.workspace.area
    );
    let outer = &s.workspace.regions[0].outer;
    assert_eq!(outer.len(), 3);
    assert!(s.workspace.regions[0].holes.is_empty());
    // The three corners are the anchors, and they are the active intersections.
    let active: Vec<_> = s.intersections.iter().filter(|i| i.active).collect();
    assert_eq!(active.len(), 3);
    for a in &outer[..] {
        let p = a.points[0];
        let near = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
            .iter()
            .any(|q| (p[0] - q[0]).abs() < 1e-14 && (p[1] - q[1]).abs() < 1e-14);
        assert!(near, "corner {p:?}");
    }
    assert_residuals(&r, &s);
}

#[test]
fn point_square_has_no_diagonal_in_its_boundary() {
    let (r, s) = slice("point-square", planar());
    assert_eq!(s.workspace.regions.len(), 1);
    assert!(
        (s.workspace.area - 4.0).abs() < 1e-12,
        "{}",
        s.workspace.area
    );
    // Minors are pairs of cables; the diagonals are cables {1,3} and {2,4}.
    for a in &s.workspace.regions[0].outer {
        let ArcLabel::Minor(k) = a.label else {
            panic!("box edge in the boundary")
        };
        let c = &s.minors[k].cables;
        assert!(
            c != &vec![1, 3] && c != &vec![2, 4],
            "diagonal {c:?} in the boundary"
        );
    }
    assert_eq!(s.workspace.regions[0].outer.len(), 4);
    assert_residuals(&r, &s);
}

#[test]
fn point_tetra_slices_have_area_one_minus_z_squared_over_two() {
    for z in [0.25, -0.1, 0.0, 0.5, 0.9] {
        let (r, s) = slice("point-tetra", SliceSpec::z(z));
        // The open tetrahedron: no points at z <= 0 (the face z = 0 itself is not closed).
        let want = if z <= 0.0 {
            0.0
        } else {
            (1.0 - z) * (1.0 - z) / 2.0
        };
        assert!(
            (s.workspace.area - want).abs() < 1e-12,
            "z = {z}: {} vs {want}",
            s.workspace.area
        );
        assert_residuals(&r, &s);
    }
    let (_, s) = slice("point-tetra", SliceSpec::z(0.25));
    assert!((s.workspace.area - 0.28125).abs() < 1e-12);
}

#[test]
fn point_cube_is_the_square_despite_coincident_minors() {
    for (axis, v) in [(2usize, 0.0), (2, 0.3), (0, -0.2), (1, 0.45)] {
        let mut spec = SliceSpec::z(v);
        spec.fixed = Some((cdpr_boundary::Axis::ALL[axis], v));
        let (r, s) = slice("point-cube", spec);
        assert_eq!(s.workspace.regions.len(), 1);
        assert!(
            (s.workspace.area - 1.0).abs() < 1e-12,
            "{}",
            s.workspace.area
        );
        assert_eq!(s.workspace.regions[0].outer.len(), 4);
        assert_residuals(&r, &s);
    }
    let mut spec = SliceSpec::z(0.6);
    spec.fixed = Some((cdpr_boundary::Axis::Z, 0.6));
    let (_, s) = slice("point-cube", spec);
    assert!(s.workspace.area.abs() < 1e-12);
}

fn lp_agreement(name: &str, spec: SliceSpec, samples: usize) {
    let (r, s) = slice(name, spec.clone());
    let rep = verify(&r, &s, samples, 42).unwrap();
    assert!(
        rep.passed(),
        "{name}: {} disagreements, farthest {:e} m from the boundary (limit {:e})",
        rep.disagreements.len(),
        rep.disagreements
            .iter()
            .map(|d| d.distance)
            .fold(0.0, f64::max),
        rep.accept_distance
    );
    // The Monte Carlo area agrees within 5 standard errors.
    assert!(
        (rep.estimate - rep.traced).abs() <= 5.0 * rep.std_error + 1e-9,
        "{name}: area {} vs LP estimate {} ± {}",
        rep.traced,
        rep.estimate,
        rep.std_error
    );
    assert_residuals(&r, &s);
}

#[test]
fn kntu_planar_agrees_with_the_lp() {
    lp_agreement("kntu-planar", planar(), 10_000);
    let mut spec = planar();
    spec.orientation_deg = [0.0, 0.0, 20.0];
    lp_agreement("kntu-planar", spec, 2_000);
}

#[test]
fn kntu8_agrees_with_the_lp() {
    lp_agreement("kntu8", SliceSpec::z(-0.05), 10_000);
}

#[test]
fn kntu8_rotated_agrees_with_the_lp() {
    let mut spec = SliceSpec::z(0.1);
    spec.orientation_deg = [10.0, -5.0, 20.0];
    lp_agreement("kntu8", spec, 2_000);
}

#[test]
fn ipanema1_agrees_with_the_lp() {
    lp_agreement("ipanema1", SliceSpec::z(1.0), 10_000);
}

#[test]
fn ipanema1_vertical_slice_agrees_with_the_lp() {
    let mut spec = SliceSpec::z(0.0);
    spec.fixed = Some((cdpr_boundary::Axis::Y, 0.3));
    lp_agreement("ipanema1", spec, 2_000);
}

/// A 7-cable robot (found by a random search, kept as a file) whose minors 2 and 4 have closed
/// ovals of about 0.1 m inside the box near z = -0.736.
fn oval_robot() -> Robot {
    Robot::from_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/oval7.toml"
    )))
    .unwrap()
}

#[test]
fn closed_loops_strictly_inside_the_box_are_found() {
    let r = oval_robot();
    // The default box (2 m) and a 20 m box, where the oval is 0.5 % of the box.
    for half in [1.0, 10.0] {
        let mut spec = SliceSpec::z(-0.736);
        spec.bounds = Some([-half, half, -half, half]);
        let s = compute_slice(&r, &spec).unwrap();
        let mut ovals = Vec::new();
        for m in &s.minors {
            for b in &m.branches {
                if b.closed {
                    assert_eq!(b.points.first(), b.points.last());
                    let inside = b
                        .points
                        .iter()
                        .all(|p| p[0].abs() < half && p[1].abs() < half);
                    assert!(inside);
                    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
                    for p in &b.points {
                        for k in 0..2 {
                            lo[k] = lo[k].min(p[k]);
                            hi[k] = hi[k].max(p[k]);
                        }
                    }
                    ovals.push((m.id, (hi[0] - lo[0]).max(hi[1] - lo[1])));
                }
            }
        }
        let small: Vec<_> = ovals.iter().filter(|o| o.1 < 0.15).map(|o| o.0).collect();
        assert!(
            small.contains(&2) && small.contains(&4),
            "box ±{half}: closed branches {ovals:?}"
        );
        assert_residuals(&r, &s);
    }
    let s = compute_slice(&r, &SliceSpec::z(-0.736)).unwrap();
    let rep = verify(&r, &s, 3000, 5).unwrap();
    assert!(rep.passed());
}

/// Every sub-robot's region (panel (a), `sub_robots` in the JSON) against the LP on that
/// sub-robot's own cables, at random points.
#[test]
fn sub_robot_regions_agree_with_their_lp() {
    use cdpr_boundary::{lp_closed, structure_matrix, Pose};
    for (name, spec) in [
        ("kntu8", SliceSpec::z(-0.05)),
        ("ipanema1", SliceSpec::z(1.0)),
        ("kntu-planar", planar()),
    ] {
        let (r, s) = slice(name, spec.clone());
        let mut rng = common::Rng(17);
        for sr in &s.sub_robots {
            let cols: Vec<usize> = sr.cables.iter().map(|c| c - 1).collect();
            for _ in 0..400 {
                let p = [
                    rng.range(s.bounds[0][0], s.bounds[0][1]),
                    rng.range(s.bounds[1][0], s.bounds[1][1]),
                ];
                let pose = Pose {
                    position: s.position(p),
                    orientation_deg: spec.orientation_deg,
                };
                let Ok(a) = structure_matrix(&r, &pose) else {
                    continue;
                };
                let a_s = a.select_columns(&cols);
                let lp = lp_closed(&a_s).unwrap();
                let traced = sr.regions.contains(p);
                if lp != traced {
                    let d = sr.regions.boundary_distance(p);
                    assert!(d <= 2.0 * s.tolerance, "{name} sub-robot {:?} at {p:?}: LP {lp}, traced {traced}, {d:e} m from its boundary", sr.cables);
                }
            }
        }
    }
}

/// The count map's faces (`--count`, and panel (a) past 12 sub-robots): at random points away
/// from the faces' edges, the smallest face holding the point (the one drawn on top) carries the
/// number of sub-robots the direct sign test (minors of the structure matrix at that point, no
/// arrangement) finds closed there. The faces are built from the sub-robots' boundaries only.
#[test]
fn count_map_faces_hold_the_number_of_closed_sub_robots() {
    let random10 =
        Robot::from_toml_str(include_str!("../benches/data/random10.toml"), "random10").unwrap();
    let cases = [
        (builtin("kntu8").unwrap(), -0.05),
        (builtin("ipanema1").unwrap(), 1.0),
        (random10, 0.0),
    ];
    for (robot, z) in cases {
        let s = compute_slice(&robot, &SliceSpec::z(z).with_faces()).unwrap();
        assert!(!s.faces.is_empty(), "{}", robot.name);
        let set = cdpr_boundary::MinorSet::new(robot.cable_count(), robot.dof()).unwrap();
        let loops: Vec<(Vec<[f64; 2]>, usize, f64)> = s
            .faces
            .iter()
            .map(|f| {
                let pts: Vec<[f64; 2]> = f.boundary.iter().flat_map(|a| a.points.clone()).collect();
                (pts, f.count, f.area)
            })
            .collect();
        let inside = |pts: &[[f64; 2]], p: [f64; 2]| {
            let mut c = false;
            for i in 0..pts.len() {
                let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                if (a[1] > p[1]) != (b[1] > p[1])
                    && p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
                {
                    c = !c;
                }
            }
            c
        };
        let near_edge = |p: [f64; 2]| {
            loops.iter().any(|(pts, _, _)| {
                (0..pts.len()).any(|i| {
                    let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                    let d = [b[0] - a[0], b[1] - a[1]];
                    let l2 = d[0] * d[0] + d[1] * d[1];
                    let t = if l2 > 0.0 {
                        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let q = [a[0] + t * d[0] - p[0], a[1] + t * d[1] - p[1]];
                    (q[0] * q[0] + q[1] * q[1]).sqrt() <= 1e-3 * s.diagonal()
                })
            })
        };
        let mut checked = 0;
        let mut seed = 12345u64;
        let mut uniform = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..300 {
            let p = [
                s.bounds[0][0] + (s.bounds[0][1] - s.bounds[0][0]) * uniform(),
                s.bounds[1][0] + (s.bounds[1][1] - s.bounds[1][0]) * uniform(),
            ];
            if near_edge(p) {
                continue;
            }
            let Some((_, count, _)) = loops
                .iter()
                .filter(|(pts, _, _)| inside(pts, p))
                .min_by(|a, b| a.2.total_cmp(&b.2))
            else {
                panic!("{}: no face holds {p:?}", robot.name);
            };
            let pose = cdpr_boundary::Pose {
                position: s.position(p),
                orientation_deg: [0.0; 3],
            };
            let a = cdpr_boundary::structure_matrix(&robot, &pose).unwrap();
            let mut values = Vec::new();
            set.evaluate(a.as_slice(), &mut values);
            let direct = set
                .sub_robots
                .iter()
                .filter(|sr| {
                    sr.closed_by_signs(|k| (values[k] > 0.0) as i8 - (values[k] < 0.0) as i8)
                })
                .count();
            assert_eq!(*count, direct, "{} at {p:?}", robot.name);
            checked += 1;
        }
        assert!(
            checked > 150,
            "{}: only {checked} points checked",
            robot.name
        );
    }
}

/// The orientation is given once: a context's slices take its orientation when the spec leaves
/// it at zero, equal to slicing directly with it; another nonzero orientation is refused.
#[test]
fn a_context_gives_its_orientation_to_its_slices() {
    let robot = builtin("kntu8").unwrap();
    let tilt = [5.0, -3.0, 10.0];
    let ctx = cdpr_boundary::SliceContext::new(&robot, tilt).unwrap();
    let from_ctx = ctx.slice(&SliceSpec::z(-0.05)).unwrap();
    let direct = compute_slice(&robot, &SliceSpec::z(-0.05).orientation(tilt)).unwrap();
    assert_eq!(from_ctx.workspace.area, direct.workspace.area);
    assert_eq!(from_ctx.orientation_deg, direct.orientation_deg);
    assert!(ctx.slice(&SliceSpec::z(-0.05).orientation(tilt)).is_ok());
    let other = ctx.slice(&SliceSpec::z(-0.05).orientation([0.0, 0.0, 20.0]));
    assert!(matches!(
        other,
        Err(cdpr_boundary::SliceError::OrientationMismatch { .. })
    ));
    // Labels name their cables.
    let label = &from_ctx.workspace.regions[0].outer[0].label;
    let text = from_ctx.label_cables(label);
    assert!(text.starts_with(&label.to_string()), "{text}");
    if let cdpr_boundary::ArcLabel::Minor(k) = label {
        let cables: Vec<String> = from_ctx.minors[*k]
            .cables
            .iter()
            .map(|c| c.to_string())
            .collect();
        assert!(
            text.ends_with(&format!("(cables {})", cables.join(", "))),
            "{text}"
        );
    }
}

/// Regression: an empty slice (ipanema1 at z = 2, above its workspace) had area -0.0 (a float
/// sum of no regions), written as `"area":-0.0` in its JSON.
#[test]
fn regression_an_empty_slice_has_area_plus_zero() {
    let (_, s) = slice("ipanema1", SliceSpec::z(2.0));
    assert!(s.workspace.regions.is_empty());
    assert!(s.workspace.area == 0.0 && s.workspace.area.is_sign_positive());
    let mut b = Vec::new();
    cdpr_boundary::write_slice_json(&s, &mut b, cdpr_boundary::JsonOptions::default()).unwrap();
    let text = String::from_utf8(b).unwrap();
    assert!(!text.contains("-0.0"), "{text}");
}
