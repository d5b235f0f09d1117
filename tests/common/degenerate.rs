//! A generator of the degenerate designs real robots have (shared frame anchors, anchors on the
//! box faces, shared platform points, mirror- and rotation-symmetric frames, repeated
//! coordinates, coplanar platform points, other units, far-off origins, huge boxes) and the
//! independent checks a slice of any of them must pass.
//!
//! Every case is written as a robot file (TOML) and a request, so that a failure can be kept
//! under `tests/data/` as it is.

use super::Rng;
use cdpr_boundary::{
    closure_margin, lp_closed, sign_test, Axis, Frame, MinorSet, Robot, RobotKind, SliceResult,
    SliceSpec,
};

/// Closure margins below this are beyond what the LP can resolve reliably (its solver tolerance
/// is about 1e-8; a hundredfold that is left to rounding).
pub const LP_RESOLUTION: f64 = 1e-6;

/// One generated case: the robot file's text and the slice request.
#[derive(Debug, Clone)]
pub struct Case {
    /// The robot file (TOML).
    pub toml: String,
    /// The request.
    pub spec: SliceSpec,
    /// What was done to the design, for the failure message.
    pub features: Vec<String>,
}

impl Case {
    /// The robot.
    pub fn robot(&self) -> Robot {
        Robot::from_toml_str(&self.toml, "degenerate case").expect("generated robots are valid")
    }

    /// The request as command-line arguments, for the failure message.
    pub fn args(&self) -> String {
        let mut s = String::new();
        if let Some((a, v)) = self.spec.fixed {
            s.push_str(&format!("--{a} {v:?} "));
        }
        let o = self.spec.orientation_deg;
        match self.robot().kind {
            RobotKind::Spatial => {
                s.push_str(&format!("--orientation {:?},{:?},{:?} ", o[0], o[1], o[2]))
            }
            RobotKind::Planar => s.push_str(&format!("--orientation {:?} ", o[2])),
            _ => {}
        }
        if let Some(t) = self.spec.tolerance {
            s.push_str(&format!("--tolerance {t:?}"));
        }
        s
    }
}

fn fmt(v: &[f64]) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", s.join(", "))
}

fn pick<T: Copy>(rng: &mut Rng, xs: &[T]) -> T {
    xs[((rng.next() * xs.len() as f64) as usize).min(xs.len() - 1)]
}

/// The units and origins every design is also tried in: `(unit, shift)`, coordinates becoming
/// `unit · (x + shift)`.
pub const VARIANTS: [(f64, f64); 4] = [(1.0, 0.0), (1e-3, 0.0), (1e4, 0.0), (1.0, 100.0)];

/// The unit and origin of `variant` ([`VARIANTS`]), noted in `features` when not the identity.
fn variant_units(variant: usize, features: &mut Vec<String>) -> (f64, f64) {
    let (unit, shift) = VARIANTS[variant % VARIANTS.len()];
    if unit != 1.0 {
        features.push(format!("scaled by {unit:e}"));
    }
    if shift != 0.0 {
        features.push(format!("shifted by {shift} m"));
    }
    (unit, shift)
}

/// Families of [`degenerate_case`]: planar, spatial, point-planar, point-spatial, and the two
/// plane families of [`plane_family_case`].
pub const FAMILIES: usize = 6;

/// A random degenerate design and slice. `kind` chooses planar (0), spatial (1), point-planar
/// (2), point-spatial (3), or a plane family of [`plane_family_case`] (4, 5); `variant` picks the
/// unit and origin from [`VARIANTS`].
pub fn degenerate_case(seed: u64, kind: usize, variant: usize) -> Case {
    if kind >= 4 {
        return plane_family_case(seed, kind - 4, variant);
    }
    let mut rng = Rng(seed);
    let (kind, dim, n) = match kind {
        0 => (RobotKind::Planar, 2, 3),
        1 => (RobotKind::Spatial, 3, 6),
        2 => (RobotKind::PointPlanar, 2, 2),
        _ => (RobotKind::PointSpatial, 3, 3),
    };
    let rigid = kind.rigid();
    let m = n + 1 + (rng.next() * if n == 6 { 3.0 } else { 2.0 }) as usize;
    let mut features = Vec::new();
    // Frame anchors: a box frame, a symmetric frame or a random one.
    let frame_style = pick(&mut rng, &[0, 1, 2, 3]);
    let mut anchors: Vec<Vec<f64>> = Vec::new();
    for i in 0..m {
        let a: Vec<f64> = match frame_style {
            0 => {
                // Corners of the unit-half box, jittered or not.
                let jitter = if rng.next() < 0.5 { 0.0 } else { 0.05 };
                (0..dim)
                    .map(|k| {
                        let c = if (i * 3 + i / 4 + k * (i + 1)) % 2 == 0 {
                            -0.5
                        } else {
                            0.5
                        };
                        c + rng.range(-jitter, jitter)
                    })
                    .collect()
            }
            1 => {
                // Rotation-symmetric: anchors on a circle (cylinder for spatial).
                let t = std::f64::consts::TAU * i as f64 / m as f64;
                let mut a = vec![0.5 * t.cos(), 0.5 * t.sin()];
                if dim == 3 {
                    a.push(if i % 2 == 0 { 0.5 } else { -0.5 });
                }
                a
            }
            _ => (0..dim).map(|_| rng.range(-0.5, 0.5)).collect(),
        };
        anchors.push(a);
    }
    features.push(
        [
            "box frame",
            "rotation-symmetric frame",
            "random frame",
            "random frame",
        ][frame_style]
            .into(),
    );
    if frame_style >= 2 && rng.next() < 0.5 {
        // Mirror-symmetric in x: the second half mirrors the first.
        let half = m.div_ceil(2);
        for i in half..m {
            let mut a = anchors[i - half].clone();
            a[0] = -a[0];
            anchors[i] = a;
        }
        features.push("mirror-symmetric frame".into());
    }
    if rng.next() < 0.3 {
        // Repeated coordinates: snap to a coarse grid.
        for a in anchors.iter_mut() {
            for x in a.iter_mut() {
                *x = (*x * 4.0).round() / 4.0;
            }
        }
        features.push("anchors on a 0.25 grid".into());
    }
    // Platform points.
    let mut platforms: Vec<Vec<f64>> = (0..m)
        .map(|_| (0..dim).map(|_| rng.range(-0.15, 0.15)).collect())
        .collect();
    if rigid && dim == 3 && rng.next() < 0.4 {
        for p in platforms.iter_mut() {
            p[2] = 0.0;
        }
        features.push("coplanar platform points".into());
    }
    // Shared frame anchors (exactly or nearly) and shared platform points.
    let pairs = (rng.next() * 3.0) as usize;
    for _ in 0..pairs {
        let i = (rng.next() * m as f64) as usize % m;
        let j = (i + 1 + (rng.next() * (m - 1) as f64) as usize) % m;
        if i == j {
            continue;
        }
        let gap = pick(&mut rng, &[0.0, 0.0, 1e-9, 1e-8, 1e-7, 1e-6, 1e-3]);
        let mut a = anchors[i].clone();
        a[0] += gap;
        anchors[j] = a;
        features.push(format!(
            "cables {} and {} share an anchor (gap {gap:e})",
            i + 1,
            j + 1
        ));
    }
    if rigid && rng.next() < 0.3 {
        let i = (rng.next() * m as f64) as usize % m;
        let j = (i + 1) % m;
        platforms[j] = platforms[i].clone();
        features.push(format!(
            "cables {} and {} share a platform point",
            i + 1,
            j + 1
        ));
    }
    // Identical cables are refused: move a platform point of any duplicate.
    for j in 0..m {
        for i in 0..j {
            if anchors[i] == anchors[j] && (!rigid || platforms[i] == platforms[j]) {
                if rigid {
                    platforms[j][0] += 0.05;
                } else {
                    anchors[j][0] += 0.05;
                }
            }
        }
    }
    // The box: the anchors' bounding box (anchors on its faces), or larger (anchors inside).
    let mut lo = vec![f64::INFINITY; dim];
    let mut hi = vec![f64::NEG_INFINITY; dim];
    for a in &anchors {
        for k in 0..dim {
            lo[k] = lo[k].min(a[k]);
            hi[k] = hi[k].max(a[k]);
        }
    }
    let box_style = pick(&mut rng, &[0, 0, 1, 2]);
    let grow = match box_style {
        0 => 0.0,
        1 => 0.2,
        _ => 50.0,
    };
    features.push(
        [
            "anchors on the box",
            "anchors inside the box",
            "box 100x the robot",
        ][box_style]
            .into(),
    );
    for k in 0..dim {
        let w = (hi[k] - lo[k]).max(0.1);
        lo[k] -= grow * w;
        hi[k] += grow * w;
        if hi[k] - lo[k] < 1e-3 {
            hi[k] = lo[k] + 1.0;
        }
    }
    // Units and origin.
    let (unit, shift) = variant_units(variant, &mut features);
    let place = |x: f64| x * unit + shift * unit;
    let kind_name = match kind {
        RobotKind::Planar => "planar",
        RobotKind::Spatial => "spatial",
        RobotKind::PointPlanar => "point-planar",
        RobotKind::PointSpatial => "point-spatial",
    };
    let mut toml = format!("name = \"degenerate\"\nkind = \"{kind_name}\"\n[bounds]\n");
    for k in 0..dim {
        toml.push_str(&format!(
            "{} = {}\n",
            ["x", "y", "z"][k],
            fmt(&[place(lo[k]), place(hi[k])])
        ));
    }
    for i in 0..m {
        let a: Vec<f64> = anchors[i].iter().map(|&x| place(x)).collect();
        toml.push_str(&format!("[[cables]]\nbase = {}\n", fmt(&a)));
        if rigid {
            let p: Vec<f64> = platforms[i].iter().map(|&x| x * unit).collect();
            toml.push_str(&format!("platform = {}\n", fmt(&p)));
        }
    }
    // The slice.
    let mut spec = if dim == 3 {
        let axis = pick(&mut rng, &[0, 1, 2]);
        // Often exactly at an anchor's coordinate (a face of the box through anchors).
        let v = if rng.next() < 0.3 {
            anchors[(rng.next() * m as f64) as usize % m][axis]
        } else {
            let w = (hi[axis] - lo[axis]) / (1.0 + 2.0 * grow);
            let mid = (lo[axis] + hi[axis]) / 2.0;
            mid + rng.range(-0.45, 0.45) * w
        };
        SliceSpec {
            fixed: Some((Axis::ALL[axis], place(v))),
            ..SliceSpec::z(0.0)
        }
    } else {
        SliceSpec::planar()
    };
    spec.orientation_deg = match kind {
        RobotKind::Spatial => [
            rng.range(-30.0, 30.0) * (rng.next() < 0.7) as u8 as f64,
            rng.range(-30.0, 30.0) * (rng.next() < 0.7) as u8 as f64,
            rng.range(-30.0, 30.0) * (rng.next() < 0.7) as u8 as f64,
        ],
        RobotKind::Planar => [
            0.0,
            0.0,
            rng.range(-30.0, 30.0) * (rng.next() < 0.7) as u8 as f64,
        ],
        _ => [0.0; 3],
    };
    if rng.next() < 0.3 {
        // A coarse or fine tolerance, as a fraction of the box diagonal.
        let diag: f64 = (0..dim)
            .filter(|&k| spec.fixed.is_none_or(|(a, _)| a.index() != k))
            .map(|k| ((hi[k] - lo[k]) * unit).powi(2))
            .sum::<f64>()
            .sqrt();
        let frac = pick(&mut rng, &[1e-7, 1e-6, 1e-4, 1e-3, 5e-3]);
        spec.tolerance = Some(frac * diag);
        features.push(format!("tolerance {frac:e} of the diagonal"));
    }
    Case {
        toml,
        spec,
        features,
    }
}

/// The spatial designs whose slices lie in planes inside minors' zero sets, sliced there and
/// just off them:
/// - family 0, "every anchor in the slice plane": frame anchors shared in pairs, all at one
///   height (a CAROCA-style or suspended frame), the platform's points in pairs `b, −b` or
///   random, the platform rotated (yaw mostly), sliced at the anchors' height or a hair off;
/// - family 1, "SEGESTA-like": anchors at the corners of a box (jittered or not), platform points
///   shared in pairs, sliced at an anchor's coordinate (often a box face's) or a hair off.
pub fn plane_family_case(seed: u64, family: usize, variant: usize) -> Case {
    let mut rng = Rng(seed);
    let m = 8;
    let mut features = Vec::new();
    let mut anchors: Vec<[f64; 3]> = Vec::new();
    let mut platforms: Vec<[f64; 3]> = Vec::new();
    let height = if family == 0 {
        let h = pick(&mut rng, &[0.0, 0.5, 0.37]);
        let square = rng.next() < 0.5;
        for i in 0..m / 2 {
            let a = if square {
                let c = [[-0.5, -0.3], [0.5, -0.3], [-0.5, 0.3], [0.5, 0.3]][i];
                [c[0], c[1], h]
            } else {
                [rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), h]
            };
            anchors.push(a);
            anchors.push(a);
        }
        let mirrored = rng.next() < 0.6;
        for _ in 0..m / 2 {
            let b = [
                rng.range(-0.12, 0.12),
                rng.range(-0.12, 0.12),
                rng.range(-0.08, 0.08),
            ];
            platforms.push(b);
            platforms.push(if mirrored {
                [-b[0], -b[1], -b[2]]
            } else {
                [
                    rng.range(-0.12, 0.12),
                    rng.range(-0.12, 0.12),
                    rng.range(-0.08, 0.08),
                ]
            });
        }
        features.push(format!(
            "every anchor at z = {h}, shared in pairs ({} frame), platform points {}",
            if square { "rectangle" } else { "random" },
            if mirrored { "in pairs b, -b" } else { "random" }
        ));
        Some(h)
    } else {
        let jitter = if rng.next() < 0.5 { 0.0 } else { 0.03 };
        for i in 0..m {
            anchors.push([
                if i & 1 == 0 { -0.5 } else { 0.5 } + rng.range(-jitter, jitter),
                if i & 2 == 0 { -0.5 } else { 0.5 } + rng.range(-jitter, jitter),
                if i & 4 == 0 { -0.5 } else { 0.5 } + rng.range(-jitter, jitter),
            ]);
        }
        for _ in 0..m / 2 {
            let b = [
                rng.range(-0.12, 0.12),
                rng.range(-0.12, 0.12),
                rng.range(-0.12, 0.12),
            ];
            platforms.push(b);
        }
        // Pairs of cables from different corners share a platform point.
        let order = pick(
            &mut rng,
            &[[0, 7, 1, 6, 2, 5, 3, 4], [0, 3, 1, 2, 4, 7, 5, 6]],
        );
        let shared: Vec<[f64; 3]> = (0..m)
            .map(|i| platforms[order.iter().position(|&c| c == i).unwrap_or(0) / 2])
            .collect();
        platforms = shared;
        features.push(format!(
            "anchors at the box corners (jitter {jitter}), platform points shared in pairs"
        ));
        None
    };
    let (axis, base) = match height {
        Some(h) => (2, h),
        None => {
            let axis = pick(&mut rng, &[2, 2, 0, 1]);
            let a = anchors[(rng.next() * m as f64) as usize % m][axis];
            (axis, a)
        }
    };
    let off = pick(
        &mut rng,
        &[0.0, 0.0, 0.0, 1e-9, 1e-6, 1e-3, -1e-3, 0.02, -0.02],
    );
    features.push(format!(
        "slice {} = anchor plane {off:+e}",
        ["x", "y", "z"][axis]
    ));
    let (unit, shift) = variant_units(variant, &mut features);
    let place = |x: f64| x * unit + shift * unit;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for a in &anchors {
        for k in 0..3 {
            lo[k] = lo[k].min(a[k] - 0.2);
            hi[k] = hi[k].max(a[k] + 0.2);
        }
    }
    let mut toml = "name = \"degenerate\"\nkind = \"spatial\"\n[bounds]\n".to_string();
    for k in 0..3 {
        toml.push_str(&format!(
            "{} = {}\n",
            ["x", "y", "z"][k],
            fmt(&[place(lo[k]), place(hi[k])])
        ));
    }
    for i in 0..m {
        let a: Vec<f64> = anchors[i].iter().map(|&x| place(x)).collect();
        let p: Vec<f64> = platforms[i].iter().map(|&x| x * unit).collect();
        toml.push_str(&format!(
            "[[cables]]\nbase = {}\nplatform = {}\n",
            fmt(&a),
            fmt(&p)
        ));
    }
    let mut spec = SliceSpec {
        fixed: Some((Axis::ALL[axis], place(base + off))),
        ..SliceSpec::z(0.0)
    };
    spec.orientation_deg = [
        rng.range(-10.0, 10.0) * (rng.next() < 0.4) as u8 as f64,
        rng.range(-10.0, 10.0) * (rng.next() < 0.4) as u8 as f64,
        rng.range(-45.0, 45.0) * (rng.next() < 0.8) as u8 as f64,
    ];
    Case {
        toml,
        spec,
        features,
    }
}

/// The closure LP at `points` random points of the analysed part of the slice: every
/// disagreement with the traced regions lies within 2× tolerance of the traced boundary.
/// Returns the first bad point, if any, with its distance.
pub fn lp_disagreement(
    robot: &Robot,
    s: &SliceResult,
    points: usize,
    seed: u64,
) -> Option<([f64; 2], bool, f64)> {
    let orientation = super::orientation3(robot, s);
    let frame = Frame::new(robot, orientation);
    let b = s.analysis_bounds.unwrap_or(s.bounds);
    let mut rng = Rng(seed);
    let mut probes: Vec<[f64; 2]> = (0..points)
        .map(|_| [rng.range(b[0][0], b[0][1]), rng.range(b[1][0], b[1][1])])
        .collect();
    // Uniform points can miss a small region or hole altogether (a phantom region of 2.2e-4 m²
    // shipped past 200 of them): each loop also gets a few points inside it, farther than twice
    // the tolerance from the boundary, when its bounding box holds any.
    let loops = s
        .workspace
        .regions
        .iter()
        .flat_map(|r| std::iter::once(&r.outer).chain(r.holes.iter()));
    for lp in loops {
        let pts = lp.iter().flat_map(|a| a.points.iter());
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for q in pts {
            for k in 0..2 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        let mut found = 0;
        for _ in 0..400 {
            let p = [rng.range(lo[0], hi[0]), rng.range(lo[1], hi[1])];
            if super::point_in_arcs(lp, p) && s.boundary_distance(p) > 2.0 * s.tolerance {
                probes.push(p);
                found += 1;
                if found == 3 {
                    break;
                }
            }
        }
    }
    for p in probes {
        let Ok(a) = frame.structure_matrix(&s.position(p)) else {
            continue;
        };
        let lp = lp_closed(&a).expect("the LP solves");
        let traced = s.workspace.contains(p);
        if lp != traced {
            let d = s.boundary_distance(p);
            // Nearly shared anchors make regions whose closure needs tension ratios of 1e-9:
            // there the LP's margin is below its resolution and its verdict is rounding. The
            // direct sign test (exact minors of the structure matrix) then decides.
            let margin = closure_margin(&a)
                .expect("the LP solves")
                .map_or(0.0, |m| m.0);
            let set = MinorSet::new(robot.cable_count(), robot.dof()).expect("minors");
            let st = sign_test(&a, &set);
            // Likewise where A is nearly rank-deficient (all cables' lines nearly through one
            // point): any f then has |A f| within the LP's feasibility tolerance.
            let sv = a.clone().singular_values();
            let cond = sv.min() / sv.max();
            let lp_blind =
                (margin <= LP_RESOLUTION || cond <= LP_RESOLUTION) && st.closed == traced;
            // Where A is that close to rank-deficient and some minor is within 1e-9 of rounding,
            // neither independent method decides in double precision: the point is skipped.
            let undecidable = cond <= LP_RESOLUTION && st.min_relative_minor < 1e-9;
            if undecidable {
                continue;
            }
            if d > 2.0 * s.tolerance && !lp_blind {
                return Some((p, lp, d));
            }
        }
    }
    None
}

/// For point masses: the exact area of the open convex hull's section by the slice (the
/// workspace of a point mass), when the box holds the whole hull.
pub fn point_mass_area(robot: &Robot, s: &SliceResult) -> Option<f64> {
    let pts: Vec<[f64; 3]> = robot.cables.iter().map(|c| c.base).collect();
    let section: Vec<[f64; 2]> = match (robot.kind, s.fixed) {
        (RobotKind::PointPlanar, _) => pts.iter().map(|p| [p[0], p[1]]).collect(),
        (RobotKind::PointSpatial, Some((axis, v))) => {
            let axis = axis.index();
            // A supporting plane meets only the closed hull's boundary: the open hull is empty.
            let below = pts.iter().any(|p| p[axis] < v);
            let above = pts.iter().any(|p| p[axis] > v);
            if !(below && above) {
                return Some(0.0);
            }
            let free = s.axes.map(|a| a.index());
            let mut out = Vec::new();
            for i in 0..pts.len() {
                for j in i..pts.len() {
                    let (a, b) = (pts[i], pts[j]);
                    let (da, db) = (a[axis] - v, b[axis] - v);
                    if i == j {
                        if da == 0.0 {
                            out.push([a[free[0]], a[free[1]]]);
                        }
                    } else if da * db < 0.0 {
                        let t = da / (da - db);
                        out.push([
                            a[free[0]] + t * (b[free[0]] - a[free[0]]),
                            a[free[1]] + t * (b[free[1]] - a[free[1]]),
                        ]);
                    }
                }
            }
            out
        }
        _ => return None,
    };
    for q in &section {
        for (x, b) in q.iter().zip(&s.bounds) {
            if *x < b[0] || *x > b[1] {
                return None;
            }
        }
    }
    Some(hull_area(section))
}

/// Area of the convex hull of plane points (monotone chain).
fn hull_area(mut p: Vec<[f64; 2]>) -> f64 {
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return 0.0;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let half = |pts: &mut dyn Iterator<Item = [f64; 2]>| {
        let mut h: Vec<[f64; 2]> = Vec::new();
        for q in pts {
            while h.len() >= 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
        h
    };
    let mut hull = half(&mut p.iter().copied());
    hull.extend(half(&mut p.iter().rev().copied()));
    let mut a = 0.0;
    for i in 0..hull.len() {
        let (u, v) = (hull[i], hull[(i + 1) % hull.len()]);
        a += u[0] * v[1] - v[0] * u[1];
    }
    a.abs() / 2.0
}
