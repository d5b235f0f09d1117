//! Below the finest tolerance: edges shorter than [`MIN_EDGE_FRACTION`] of the box diagonal are
//! collapsed.
//!
//! Where the surface grazes the partition (a crossing next to a node whose moves are used up, a
//! crease passing within a hair of an edge, the tip of a thin wedge), the cells can make
//! vertices closer than anything a tolerance or an f32 STL can tell apart. Such an edge is
//! collapsed into its end that lies on more surfaces (a corner before a crease before a patch
//! vertex, box faces first), when that keeps the mesh a manifold (the link condition: the ends'
//! common neighbours are exactly the two triangles' opposite vertices) and turns no triangle
//! over or flat. The change is at most [`MIN_EDGE_FRACTION`] of the diagonal, below the finest
//! accepted tolerance ([`super::MIN_MESH_TOLERANCE_FRACTION`]).
//!
//! **Guaranteed**: the result is manifold wherever the input was, every vertex keeps its own
//! position and surfaces, no triangle is flipped. **Not guaranteed**: that every short edge is
//! collapsed (one failing the link or flip test stays, and the check reports it).

use super::geom::{cross, dot, norm, sub, triangles_cross};
use super::partition::FxMap;
use super::{PatchLabel, Surface};

/// Edges shorter than this fraction of the box diagonal are collapsed.
pub const MIN_EDGE_FRACTION: f64 = 1e-6;

/// Rounds of collapses (each collapses every short edge whose ends and neighbours no earlier
/// collapse of the round touched).
const ROUNDS: usize = 16;

/// A triangle whose normal turns by more than this (cosine below it) is a flip.
const MIN_NORMAL_COS: f64 = 0.0;

/// What collapsing `gone` into `keep` changes, if it is allowed: the kept and removed ends, the
/// triangles at `gone`, the two that vanish, and both ends' neighbours.
#[allow(clippy::type_complexity)]
fn try_collapse(
    m: &Parts<'_>,
    around: &[Vec<u32>],
    dead: &[bool],
    grid: &Buckets,
    keep: u32,
    gone: u32,
) -> Option<(u32, u32, Vec<u32>, Vec<u32>, Vec<u32>, Vec<u32>)> {
    let tris_gone: Vec<u32> = around[gone as usize]
        .iter()
        .copied()
        .filter(|&t| !dead[t as usize])
        .collect();
    let tris_keep: Vec<u32> = around[keep as usize]
        .iter()
        .copied()
        .filter(|&t| !dead[t as usize])
        .collect();
    let shared: Vec<u32> = tris_gone
        .iter()
        .copied()
        .filter(|t| tris_keep.contains(t))
        .collect();
    if shared.len() != 2 {
        dbg_reject(0);
        return None;
    }
    // Link condition: the ends' common neighbours are the shared triangles' third
    // vertices.
    let neighbours = |tris: &[u32], v: u32| -> Vec<u32> {
        let mut n: Vec<u32> = tris
            .iter()
            .flat_map(|&t| m.triangles[t as usize])
            .filter(|&x| x != v)
            .collect();
        n.sort_unstable();
        n.dedup();
        n
    };
    let (na, nb) = (neighbours(&tris_gone, gone), neighbours(&tris_keep, keep));
    let common: Vec<u32> = na
        .iter()
        .copied()
        .filter(|x| nb.contains(x) && *x != keep && *x != gone)
        .collect();
    let thirds: Vec<u32> = shared
        .iter()
        .map(|&t| {
            m.triangles[t as usize]
                .into_iter()
                .find(|&x| x != keep && x != gone)
                .unwrap_or(u32::MAX)
        })
        .collect();
    if common.len() != 2 || !thirds.iter().all(|x| common.contains(x)) {
        dbg_reject(1);
        return None;
    }
    // No triangle turned over or flat.
    let pk = m.vertices[keep as usize];
    let ok = tris_gone.iter().filter(|t| !shared.contains(t)).all(|&t| {
        let tri = m.triangles[t as usize];
        let p = tri.map(|x| m.vertices[x as usize]);
        let q = tri.map(|x| {
            if x == gone {
                pk
            } else {
                m.vertices[x as usize]
            }
        });
        let n0 = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        let n1 = cross(sub(q[1], q[0]), sub(q[2], q[0]));
        norm(n1) > 0.0 && dot(n0, n1) > MIN_NORMAL_COS * norm(n0) * norm(n1)
    });
    if !ok {
        dbg_reject(2);
        return None;
    }
    // No crossing with the triangles near the moved ones (exact).
    let moved: Vec<[u32; 3]> = tris_gone
        .iter()
        .filter(|t| !shared.contains(t))
        .map(|&t| m.triangles[t as usize].map(|x| if x == gone { keep } else { x }))
        .collect();
    let crosses = moved.iter().any(|&a| {
        grid.near(m.vertices, a).into_iter().any(|t| {
            if dead[t as usize] || tris_gone.contains(&t) {
                return false;
            }
            triangles_cross(m.vertices, a, m.triangles[t as usize])
        })
    }) || (0..moved.len())
        .any(|i| (i + 1..moved.len()).any(|j| triangles_cross(m.vertices, moved[i], moved[j])));
    if crosses {
        dbg_reject(3);
        return None;
    }
    Some((keep, gone, tris_gone, shared, na, nb))
}

/// A mesh being assembled: world vertices, their surfaces, triangles and labels.
pub(super) struct Parts<'a> {
    pub vertices: &'a mut Vec<[f64; 3]>,
    pub surfaces: &'a mut Vec<Vec<Surface>>,
    pub triangles: &'a mut Vec<[u32; 3]>,
    pub labels: &'a mut Vec<PatchLabel>,
}

/// Collapses the edges shorter than `min_len`; returns how many.
pub(super) fn collapse_short_edges(m: Parts<'_>, min_len: f64) -> usize {
    let mut done = 0;
    for _ in 0..ROUNDS {
        let nv = m.vertices.len();
        let mut around: Vec<Vec<u32>> = vec![Vec::new(); nv];
        for (i, t) in m.triangles.iter().enumerate() {
            for &v in t {
                around[v as usize].push(i as u32);
            }
        }
        let mut short: Vec<(f64, u32, u32)> = Vec::new();
        for t in m.triangles.iter() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if a < b {
                    let l = norm(sub(m.vertices[a as usize], m.vertices[b as usize]));
                    if l < min_len {
                        short.push((l, a, b));
                    }
                }
            }
        }
        if short.is_empty() {
            break;
        }
        short.sort_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
        let grid = Buckets::new(m.vertices, m.triangles);
        let mut touched = vec![false; nv];
        let mut dead = vec![false; m.triangles.len()];
        let mut round = 0;
        for (_, a, b) in short {
            if touched[a as usize] || touched[b as usize] {
                continue;
            }
            let rank = |v: u32| {
                let s = &m.surfaces[v as usize];
                let boxes = s.iter().filter(|x| matches!(x, Surface::Box(_))).count();
                (boxes, s.len(), std::cmp::Reverse(v))
            };
            let first = if rank(a) >= rank(b) { (a, b) } else { (b, a) };
            let mut chosen = None;
            for (keep, gone) in [first, (first.1, first.0)] {
                if let Some(c) = try_collapse(&m, &around, &dead, &grid, keep, gone) {
                    chosen = Some(c);
                    break;
                }
            }
            let Some((keep, gone, tris_gone, shared, na, nb)) = chosen else {
                continue;
            };
            for &t in &tris_gone {
                if shared.contains(&t) {
                    dead[t as usize] = true;
                } else {
                    for x in m.triangles[t as usize].iter_mut() {
                        if *x == gone {
                            *x = keep;
                        }
                    }
                }
            }
            for &x in na.iter().chain(&nb) {
                touched[x as usize] = true;
            }
            touched[keep as usize] = true;
            touched[gone as usize] = true;
            round += 1;
        }
        if round == 0 {
            break;
        }
        done += round;
        let mut k = 0;
        m.triangles.retain(|_| {
            k += 1;
            !dead[k - 1]
        });
        let mut k = 0;
        m.labels.retain(|_| {
            k += 1;
            !dead[k - 1]
        });
    }
    // Drop the vertices no triangle uses, keeping the others' order.
    let mut used = vec![false; m.vertices.len()];
    for t in m.triangles.iter() {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let mut index = vec![u32::MAX; m.vertices.len()];
    let mut n = 0u32;
    for (i, &u) in used.iter().enumerate() {
        if u {
            index[i] = n;
            n += 1;
        }
    }
    let mut i = 0;
    m.vertices.retain(|_| {
        i += 1;
        used[i - 1]
    });
    let mut i = 0;
    m.surfaces.retain(|_| {
        i += 1;
        used[i - 1]
    });
    for t in m.triangles.iter_mut() {
        for v in t.iter_mut() {
            *v = index[*v as usize];
        }
    }
    done
}

fn dbg_reject(why: usize) {
    if std::env::var_os("CDPR_MESH_DEBUG12").is_some() {
        eprintln!("collapse rejected: {why}");
    }
}

/// Triangles bucketed by the cells of a uniform grid their boxes meet.
struct Buckets {
    h: f64,
    map: FxMap<[i64; 3], Vec<u32>>,
}

impl Buckets {
    /// A grid with about four buckets per triangle over the mesh's box.
    fn new(v: &[[f64; 3]], tris: &[[u32; 3]]) -> Buckets {
        let mut map: FxMap<[i64; 3], Vec<u32>> = FxMap::default();
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in v {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let side = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        let per_axis = ((4.0 * tris.len() as f64).cbrt().ceil()).max(1.0);
        let h = side / per_axis;
        if !(h > 0.0) {
            return Buckets { h: 1.0, map };
        }
        for (i, t) in tris.iter().enumerate() {
            let (lo, hi) = Self::range(v, *t, h);
            for x in lo[0]..=hi[0] {
                for y in lo[1]..=hi[1] {
                    for z in lo[2]..=hi[2] {
                        map.entry([x, y, z]).or_default().push(i as u32);
                    }
                }
            }
        }
        Buckets { h, map }
    }

    fn range(v: &[[f64; 3]], t: [u32; 3], h: f64) -> ([i64; 3], [i64; 3]) {
        let p = t.map(|i| v[i as usize]);
        let lo = [0, 1, 2].map(|k| (p[0][k].min(p[1][k]).min(p[2][k]) / h).floor() as i64);
        let hi = [0, 1, 2].map(|k| (p[0][k].max(p[1][k]).max(p[2][k]) / h).floor() as i64);
        (lo, hi)
    }

    /// The triangles whose buckets meet triangle `t`'s box.
    fn near(&self, v: &[[f64; 3]], t: [u32; 3]) -> Vec<u32> {
        let (lo, hi) = Self::range(v, t, self.h);
        let mut out: Vec<u32> = Vec::new();
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    if let Some(l) = self.map.get(&[x, y, z]) {
                        out.extend_from_slice(l);
                    }
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An octahedron with one vertex split into two a hair apart (an extra vertex on an edge
    /// fan): collapsing gives the octahedron back.
    #[test]
    fn a_hair_edge_collapses_to_a_closed_octahedron() {
        let mut v = vec![
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
            [1e-9, 0.0, 1.0],
        ];
        // Faces of the octahedron, the top vertex 4 split into 4 and 6 along the fan.
        let mut t: Vec<[u32; 3]> = vec![
            [0, 2, 6],
            [6, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 6],
            [3, 6, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        let mut s = vec![Vec::new(); v.len()];
        let mut l = vec![PatchLabel::Minor(0); t.len()];
        let n = collapse_short_edges(
            Parts {
                vertices: &mut v,
                surfaces: &mut s,
                triangles: &mut t,
                labels: &mut l,
            },
            1e-6,
        );
        assert_eq!(n, 1);
        assert_eq!((v.len(), t.len(), l.len()), (6, 8, 8));
        // Closed: every directed edge's reverse is there.
        for a in &t {
            for k in 0..3 {
                let (x, y) = (a[k], a[(k + 1) % 3]);
                assert!(t
                    .iter()
                    .any(|b| (0..3).any(|j| b[j] == y && b[(j + 1) % 3] == x)));
            }
        }
    }
}
