//! Small 3-vector operations on `[f64; 3]`, shared by the mesh, its reader and its figure.

/// `a − b`.
#[inline]
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
/// `a · b`.
#[inline]
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// `a × b`.
#[inline]
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
/// `|a|`.
#[inline]
pub fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
/// `a + t (b − a)`, keeping coordinates in which `a` and `b` agree exactly as they are (points
/// on a grid plane stay on it).
#[inline]
pub fn lerp(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    [0, 1, 2].map(|k| {
        if a[k] == b[k] {
            a[k]
        } else {
            a[k] + t * (b[k] - a[k])
        }
    })
}

/// The distance from `p` to the closed triangle `t`: to its plane where the foot lies inside
/// it, else to the nearest edge (a degenerate triangle: its edges).
pub fn point_triangle_distance(p: [f64; 3], t: &[[f64; 3]; 3]) -> f64 {
    let seg = |a: [f64; 3], b: [f64; 3]| {
        let d = sub(b, a);
        let l2 = dot(d, d);
        let s = if l2 > 0.0 {
            (dot(sub(p, a), d) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = [a[0] + s * d[0], a[1] + s * d[1], a[2] + s * d[2]];
        dot(sub(p, q), sub(p, q)).sqrt()
    };
    let [a, b, c] = *t;
    let n = cross(sub(b, a), sub(c, a));
    let nn = dot(n, n);
    if nn > 0.0 {
        let h = dot(sub(p, a), n) / nn;
        let q = [p[0] - h * n[0], p[1] - h * n[1], p[2] - h * n[2]];
        // Inside the triangle: the distance to the plane.
        let inside = [(a, b), (b, c), (c, a)]
            .iter()
            .all(|&(x, y)| dot(cross(sub(y, x), sub(q, x)), n) >= 0.0);
        if inside {
            return h.abs() * nn.sqrt();
        }
    }
    seg(a, b).min(seg(b, c)).min(seg(c, a))
}
