//! Whether any two triangles of a mesh cross (self-intersection).
//!
//! Two triangles that are not coplanar meet in a segment whose ends lie on edges of one or the
//! other, so they cross exactly when an edge of one passes through the other. A crossing is
//! reported when an edge's ends lie strictly on opposite sides of the other triangle's plane and
//! the point where it passes lies strictly inside that triangle, each by more than
//! [`CROSSING_MARGIN`] of the mesh's size: touching within rounding (at a shared vertex, or
//! along a shared edge) is not a crossing. Pairs are found with a uniform grid of buckets over
//! the triangles' bounding boxes.
//!
//! **Not detected:** coplanar overlaps (a triangle folded flat onto its neighbour) and contacts
//! within the margin.

use super::{cross, dot, norm, sub};

/// A crossing must clear this fraction of the box diagonal (ends off the plane, point inside
/// the triangle): vertices lie on their surfaces to 1e-10 of it, so a thousand times that is
/// far above what rounding and projection leave, and far below a cell.
pub(super) const CROSSING_MARGIN: f64 = 1e-7;

/// Buckets per triangle, about: the grid has this many times the triangles' number of cells.
const BUCKETS_PER_TRIANGLE: f64 = 8.0;

/// The pairs of triangles that cross (in index order), each with a point where they do.
pub(super) fn crossings(
    vertices: &[[f64; 3]],
    triangles: &[[u32; 3]],
    diagonal: f64,
) -> Vec<(usize, usize, [f64; 3])> {
    let n = triangles.len();
    if n < 2 {
        return Vec::new();
    }
    let eps = CROSSING_MARGIN * diagonal;
    let pts = |t: &[u32; 3]| t.map(|v| vertices[v as usize]);
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for v in vertices {
        for k in 0..3 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    let side = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    if !(side > 0.0) {
        return Vec::new();
    }
    let per_axis = ((n as f64 * BUCKETS_PER_TRIANGLE).cbrt().ceil() as usize).max(1);
    let h = side / per_axis as f64;
    let cell = |x: f64, k: usize| (((x - lo[k]) / h).floor().max(0.0) as usize).min(per_axis - 1);
    let id = |c: [usize; 3]| c[0] + per_axis * (c[1] + per_axis * c[2]);
    // (bucket, triangle) for every bucket a triangle's box meets, sorted by bucket.
    let mut entries: Vec<(usize, u32)> = Vec::with_capacity(2 * n);
    let mut boxes = Vec::with_capacity(n);
    for (i, t) in triangles.iter().enumerate() {
        let p = pts(t);
        let b = [0, 1, 2].map(|k| {
            let (a, z) = (
                p[0][k].min(p[1][k]).min(p[2][k]),
                p[0][k].max(p[1][k]).max(p[2][k]),
            );
            [a - eps, z + eps]
        });
        boxes.push(b);
        let (c0, c1) = (
            [0, 1, 2].map(|k| cell(b[k][0], k)),
            [0, 1, 2].map(|k| cell(b[k][1], k)),
        );
        for x in c0[0]..=c1[0] {
            for y in c0[1]..=c1[1] {
                for z in c0[2]..=c1[2] {
                    entries.push((id([x, y, z]), i as u32));
                }
            }
        }
    }
    entries.sort_unstable();
    // Unit normals and offsets of the triangles' planes (a zero normal for no area).
    let planes: Vec<([f64; 3], f64)> = triangles
        .iter()
        .map(|t| {
            let p = pts(t);
            let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
            let nn = norm(n);
            let n = if nn > 0.0 {
                n.map(|x| x / nn)
            } else {
                [0.0; 3]
            };
            (n, dot(n, p[0]))
        })
        .collect();
    // Whether some edge of triangle `a` has its ends strictly on both sides of `b`'s plane.
    let straddles = |a: usize, b: usize| {
        let (n, c) = planes[b];
        let (mut above, mut below) = (false, false);
        for &v in &triangles[a] {
            let d = dot(n, vertices[v as usize]) - c;
            above |= d > eps;
            below |= d < -eps;
        }
        above && below
    };
    let mut found: Vec<(usize, usize, [f64; 3])> = Vec::new();
    let mut start = 0;
    while start < entries.len() {
        let key = entries[start].0;
        let mut end = start;
        while end < entries.len() && entries[end].0 == key {
            end += 1;
        }
        let list = &entries[start..end];
        for (x, &(_, i)) in list.iter().enumerate() {
            for &(_, j) in &list[x + 1..] {
                let (i, j) = (i.min(j) as usize, i.max(j) as usize);
                let (bi, bj) = (&boxes[i], &boxes[j]);
                if (0..3).any(|k| bi[k][1] < bj[k][0] || bj[k][1] < bi[k][0]) {
                    continue;
                }
                // Each pair once: in the bucket holding the low corner of the boxes' overlap.
                if id([0, 1, 2].map(|k| cell(bi[k][0].max(bj[k][0]), k))) != key {
                    continue;
                }
                // Triangles sharing an edge meet only along it unless coplanar.
                let shared = triangles[i]
                    .iter()
                    .filter(|v| triangles[j].contains(v))
                    .count();
                if shared >= 2 || !straddles(i, j) || !straddles(j, i) {
                    continue;
                }
                let (ti, tj) = (pts(&triangles[i]), pts(&triangles[j]));
                let (ni, nj) = (planes[i].0, planes[j].0);
                if let Some(q) =
                    edge_through(ti, tj, nj, eps).or_else(|| edge_through(tj, ti, ni, eps))
                {
                    found.push((i, j, q));
                }
            }
        }
        start = end;
    }
    found.sort_by_key(|f| (f.0, f.1));
    found
}

/// A point where an edge of `a` passes strictly through triangle `b` (unit normal `n`, by more
/// than `eps`).
fn edge_through(a: [[f64; 3]; 3], b: [[f64; 3]; 3], n: [f64; 3], eps: f64) -> Option<[f64; 3]> {
    let d = a.map(|p| dot(n, sub(p, b[0])));
    for (s, e) in [(0, 1), (1, 2), (2, 0)] {
        if !((d[s] > eps && d[e] < -eps) || (d[s] < -eps && d[e] > eps)) {
            continue;
        }
        let t = d[s] / (d[s] - d[e]);
        let q = [0, 1, 2].map(|k| a[s][k] + t * (a[e][k] - a[s][k]));
        // Strictly inside b: beyond eps from each of its edges' lines, inward.
        let inside = (0..3).all(|k| {
            let (u, v) = (b[k], b[(k + 1) % 3]);
            let edge = sub(v, u);
            let len = norm(edge);
            len > 0.0 && dot(cross(edge, sub(q, u)), n) / len > eps
        });
        if inside {
            return Some(q);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pierced_triangle_is_found_and_neighbours_are_not() {
        // Two triangles sharing an edge, and a third piercing the first.
        let v = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.5],
            [0.2, 0.2, -0.5],
            [0.3, 0.2, 0.5],
            [0.2, 0.3, 0.5],
            [0.2, 0.2, 0.5],
            [0.3, 0.1, 0.5],
        ];
        let adjacent = vec![[0, 1, 2], [1, 3, 2]];
        assert!(crossings(&v, &adjacent, 1.0).is_empty());
        let pierced = vec![[0, 1, 2], [1, 3, 2], [4, 5, 6]];
        let c = crossings(&v, &pierced, 1.0);
        assert_eq!(c.len(), 1, "{c:?}");
        let (i, j, q) = c[0];
        assert_eq!((i, j), (0, 2));
        assert!(q[2].abs() < 1e-12, "{q:?}");
        // Sharing a vertex is no crossing.
        let touching = vec![[0, 1, 2], [0, 7, 8]];
        assert!(crossings(&v, &touching, 1.0).is_empty());
    }
}
