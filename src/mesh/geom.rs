//! Small geometry the mesher shares: vectors, exact orientation, barycentric coordinates and
//! the 2×2 and 3×3 solves of Newton's method.

pub(super) use crate::poly::{cross, dot, lerp, norm, sub};

/// `det[b − a, c − a, d − a]` with its sign exact (Shewchuk's adaptive predicate, by `robust`):
/// positive when `d` lies on the side of `(b − a) × (c − a)`.
#[inline]
pub(super) fn orient(p: [[f64; 3]; 4]) -> f64 {
    let c = |q: [f64; 3]| robust::Coord3D {
        x: q[0],
        y: q[1],
        z: q[2],
    };
    // robust's orient3d is det[a − d, b − d, c − d] = −det[b − a, c − a, d − a].
    -robust::orient3d(c(p[0]), c(p[1]), c(p[2]), c(p[3]))
}

/// `det[b − a, c − a]` in the plane with its sign exact: positive when `a, b, c` turn
/// counter-clockwise.
#[inline]
pub(super) fn orient2(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let p = |q: [f64; 2]| robust::Coord { x: q[0], y: q[1] };
    robust::orient2d(p(a), p(b), p(c))
}

/// `a + b`.
#[inline]
pub(super) fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `s · a`.
#[inline]
pub(super) fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// The mean of some points.
pub(super) fn centroid(p: &[[f64; 3]]) -> [f64; 3] {
    let n = p.len().max(1) as f64;
    let mut c = [0.0; 3];
    for q in p {
        for k in 0..3 {
            c[k] += q[k];
        }
    }
    c.map(|x| x / n)
}

/// Solves `J x = r` (3×3) by Cramer's rule; `None` when singular.
pub(super) fn solve3(j: [[f64; 3]; 3], r: [f64; 3]) -> Option<[f64; 3]> {
    let det = dot(j[0], cross(j[1], j[2]));
    let scale = norm(j[0]) * norm(j[1]) * norm(j[2]);
    if !(det.abs() > 1e-14 * scale) {
        return None;
    }
    // Columns of J are the rows here: solve via the adjugate of the row matrix.
    let c0 = cross(j[1], j[2]);
    let c1 = cross(j[2], j[0]);
    let c2 = cross(j[0], j[1]);
    Some([0, 1, 2].map(|k| (c0[k] * r[0] + c1[k] * r[1] + c2[k] * r[2]) / det))
}

/// Solves `J x = r` (2×2); `None` when singular.
pub(super) fn solve2(j: [[f64; 2]; 2], r: [f64; 2]) -> Option<[f64; 2]> {
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let scale = (j[0][0].hypot(j[0][1])) * (j[1][0].hypot(j[1][1]));
    if !(det.abs() > 1e-14 * scale) {
        return None;
    }
    Some([
        (r[0] * j[1][1] - r[1] * j[0][1]) / det,
        (j[0][0] * r[1] - j[1][0] * r[0]) / det,
    ])
}

/// The barycentric coordinates of `x` in the tetrahedron `t`.
pub(super) fn barycentric(t: [[f64; 3]; 4], x: [f64; 3]) -> [f64; 4] {
    let (e1, e2, e3) = (sub(t[1], t[0]), sub(t[2], t[0]), sub(t[3], t[0]));
    let d = sub(x, t[0]);
    let vol = dot(e1, cross(e2, e3));
    if vol == 0.0 {
        return [f64::NAN; 4];
    }
    let l1 = dot(d, cross(e2, e3)) / vol;
    let l2 = dot(e1, cross(d, e3)) / vol;
    let l3 = dot(e1, cross(e2, d)) / vol;
    [1.0 - l1 - l2 - l3, l1, l2, l3]
}

/// The smallest angle of a triangle, radians (0 for a degenerate one).
pub(super) fn min_angle(p: [[f64; 3]; 3]) -> f64 {
    let mut m = std::f64::consts::PI;
    for i in 0..3 {
        let (a, b, c) = (p[i], p[(i + 1) % 3], p[(i + 2) % 3]);
        let (u, v) = (sub(b, a), sub(c, a));
        let (nu, nv) = (norm(u), norm(v));
        if !(nu > 0.0 && nv > 0.0) {
            return 0.0;
        }
        let ang = norm(cross(u, v)).atan2(dot(u, v));
        m = m.min(ang);
    }
    m
}

/// Whether the closed segment `p q` meets the closed triangle `t` (exact).
fn segment_meets_triangle(p: [f64; 3], q: [f64; 3], t: [[f64; 3]; 3]) -> bool {
    let s1 = orient([t[0], t[1], t[2], p]);
    let s2 = orient([t[0], t[1], t[2], q]);
    if (s1 > 0.0 && s2 > 0.0) || (s1 < 0.0 && s2 < 0.0) {
        return false;
    }
    if s1 == 0.0 && s2 == 0.0 {
        return coplanar_segment_meets_triangle(p, q, t);
    }
    let a = orient([p, q, t[0], t[1]]);
    let b = orient([p, q, t[1], t[2]]);
    let c = orient([p, q, t[2], t[0]]);
    (a >= 0.0 && b >= 0.0 && c >= 0.0) || (a <= 0.0 && b <= 0.0 && c <= 0.0)
}

/// The 2-D projection that keeps a triangle's plane's orientation best (drop the axis of the
/// normal's largest component).
fn drop_axis(t: [[f64; 3]; 3]) -> usize {
    let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
    let a = n.map(f64::abs);
    if a[0] >= a[1] && a[0] >= a[2] {
        0
    } else if a[1] >= a[2] {
        1
    } else {
        2
    }
}

fn project(p: [f64; 3], axis: usize) -> [f64; 2] {
    [p[(axis + 1) % 3], p[(axis + 2) % 3]]
}

fn coplanar_segment_meets_triangle(p: [f64; 3], q: [f64; 3], t: [[f64; 3]; 3]) -> bool {
    let ax = drop_axis(t);
    let (p, q) = (project(p, ax), project(q, ax));
    let t = t.map(|x| project(x, ax));
    let s = orient2(t[0], t[1], t[2]).signum();
    if s == 0.0 {
        return false;
    }
    let inside = |x: [f64; 2]| (0..3).all(|i| s * orient2(t[i], t[(i + 1) % 3], x) >= 0.0);
    if inside(p) || inside(q) {
        return true;
    }
    (0..3).any(|i| segments_meet_2d(p, q, t[i], t[(i + 1) % 3]))
}

/// Whether the closed segments `a` and `b`, lying in the plane of triangle `plane` (to
/// rounding), meet: exact orientation tests on their projection along the plane's normal.
pub(super) fn segments_meet_in_plane(
    plane: [[f64; 3]; 3],
    a: [[f64; 3]; 2],
    b: [[f64; 3]; 2],
) -> bool {
    let ax = drop_axis(plane);
    let [a0, a1] = a.map(|p| project(p, ax));
    let [b0, b1] = b.map(|p| project(p, ax));
    segments_meet_2d(a0, a1, b0, b1)
}

fn segments_meet_2d(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (o1, o2) = (orient2(a, b, c), orient2(a, b, d));
    let (o3, o4) = (orient2(c, d, a), orient2(c, d, b));
    if o1 == 0.0 && o2 == 0.0 {
        // Collinear: overlap of the projections on the line.
        let k = if (a[0] - b[0]).abs() >= (a[1] - b[1]).abs() {
            0
        } else {
            1
        };
        let (lo1, hi1) = (a[k].min(b[k]), a[k].max(b[k]));
        let (lo2, hi2) = (c[k].min(d[k]), c[k].max(d[k]));
        return lo1 <= hi2 && lo2 <= hi1;
    }
    (o1 * o2 <= 0.0) && (o3 * o4 <= 0.0)
}

/// Whether two triangles of the mesh cross (exact): sharing no vertex they must not meet,
/// sharing one they must meet only there, sharing an edge they must not fold onto each other.
pub(super) fn triangles_cross(v: &[[f64; 3]], a: [u32; 3], b: [u32; 3]) -> bool {
    let pa = a.map(|i| v[i as usize]);
    let pb = b.map(|i| v[i as usize]);
    // Closed boxes apart: no contact (exact: comparisons of the coordinates themselves).
    for k in 0..3 {
        let (lo_a, hi_a) = (
            pa[0][k].min(pa[1][k]).min(pa[2][k]),
            pa[0][k].max(pa[1][k]).max(pa[2][k]),
        );
        let (lo_b, hi_b) = (
            pb[0][k].min(pb[1][k]).min(pb[2][k]),
            pb[0][k].max(pb[1][k]).max(pb[2][k]),
        );
        if hi_a < lo_b || hi_b < lo_a {
            return false;
        }
    }
    // The shared vertices, without a heap vector (this runs for every pair whose boxes meet).
    let mut shared = [0u32; 3];
    let mut ns = 0;
    for &x in &a {
        if b.contains(&x) {
            shared[ns] = x;
            ns += 1;
        }
    }
    let shared = &shared[..ns];
    match shared.len() {
        0 => {
            (0..3).any(|i| segment_meets_triangle(pa[i], pa[(i + 1) % 3], pb))
                || (0..3).any(|i| segment_meets_triangle(pb[i], pb[(i + 1) % 3], pa))
        }
        1 => {
            // The edges opposite the shared vertex.
            let opp = |t: [u32; 3], p: [[f64; 3]; 3]| {
                let k = t.iter().position(|&x| x == shared[0]).unwrap_or(0);
                (p[(k + 1) % 3], p[(k + 2) % 3])
            };
            let (a1, b1) = opp(a, pa);
            let (a2, b2) = opp(b, pb);
            segment_meets_triangle(a1, b1, pb) || segment_meets_triangle(a2, b2, pa)
        }
        2 => {
            let third = |t: [u32; 3], p: [[f64; 3]; 3]| {
                let k = t.iter().position(|x| !shared.contains(x)).unwrap_or(0);
                p[k]
            };
            let (u, w) = (v[shared[0] as usize], v[shared[1] as usize]);
            let (x, y) = (third(a, pa), third(b, pb));
            if orient([u, w, x, y]) != 0.0 {
                return false;
            }
            // Coplanar: folded when the third vertices lie on the same side of the edge.
            let ax = drop_axis([u, w, x]);
            let (u2, w2, x2, y2) = (
                project(u, ax),
                project(w, ax),
                project(x, ax),
                project(y, ax),
            );
            let (sx, sy) = (orient2(u2, w2, x2), orient2(u2, w2, y2));
            sx * sy > 0.0
        }
        _ => true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_sign_convention() {
        let t = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(orient(t) > 0.0);
        assert!(orient([t[0], t[2], t[1], t[3]]) < 0.0);
        assert_eq!(orient([t[0], t[1], t[2], [0.5, 0.5, 0.0]]), 0.0);
        assert!(orient2([0.0, 0.0], [1.0, 0.0], [0.0, 1.0]) > 0.0);
    }

    #[test]
    fn segments_meet_in_a_tilted_plane() {
        // The plane z = x + y; segments given by their points in it.
        let lift = |x: f64, y: f64| [x, y, x + y];
        let plane = [lift(0.0, 0.0), lift(1.0, 0.0), lift(0.0, 1.0)];
        let a = [lift(0.0, 0.0), lift(1.0, 1.0)];
        assert!(segments_meet_in_plane(
            plane,
            a,
            [lift(1.0, 0.0), lift(0.0, 1.0)]
        ));
        assert!(!segments_meet_in_plane(
            plane,
            a,
            [lift(1.0, 0.0), lift(0.6, 0.3)]
        ));
        // Touching at an end counts (closed segments).
        assert!(segments_meet_in_plane(
            plane,
            a,
            [lift(0.5, 0.5), lift(1.0, 0.0)]
        ));
    }

    #[test]
    fn barycentric_round_trips() {
        let t = [
            [0.1, 0.0, 0.0],
            [1.0, 0.2, 0.0],
            [0.0, 1.0, 0.3],
            [0.2, 0.1, 1.0],
        ];
        let l = [0.1, 0.2, 0.3, 0.4];
        let x = [0, 1, 2].map(|k| (0..4).map(|i| l[i] * t[i][k]).sum());
        let b = barycentric(t, x);
        for i in 0..4 {
            assert!((b[i] - l[i]).abs() < 1e-14);
        }
    }

    #[test]
    fn solves() {
        let j = [[2.0, 1.0, 0.0], [0.0, 1.0, 3.0], [1.0, 0.0, 1.0]];
        let x = solve3(j, [3.0, 4.0, 2.0]).unwrap();
        for r in 0..3 {
            let v: f64 = (0..3).map(|k| j[r][k] * x[k]).sum();
            assert!((v - [3.0, 4.0, 2.0][r]).abs() < 1e-14);
        }
        let y = solve2([[1.0, 2.0], [3.0, -1.0]], [5.0, 1.0]).unwrap();
        assert!((y[0] + 2.0 * y[1] - 5.0).abs() < 1e-14 && (3.0 * y[0] - y[1] - 1.0).abs() < 1e-14);
    }
}
