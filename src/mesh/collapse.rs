//! Below the finest tolerance: slivers removed.
//!
//! Where the surface grazes the partition (a crossing next to a node whose moves are used up, a
//! crease passing within a hair of an edge, the tip of a thin wedge), the cells can make
//! vertices closer than anything a tolerance, an f32 STL or a CAD kernel's vertex grid can
//! tell apart (OpenSCAD merges vertices within two steps of 2⁻²⁰ units). An edge shorter than
//! [`MIN_EDGE_FRACTION`] of the box diagonal is collapsed into its end that lies on more
//! surfaces (box faces first, then corners, creases, patch vertices), when that keeps the mesh
//! a manifold (the link condition: the ends' common neighbours are exactly the two triangles'
//! opposite vertices), turns no triangle over or flat and makes no crossing (exact
//! predicates). A cap (a triangle lower than that length over its longest edge) has the edge
//! flipped when the triangle across lies on the same patch; where the flip's new edge is there
//! already and an end of the long edge has only three triangles (three vertices of a crease a
//! hair from one line), that end is removed instead, its three triangles replaced by one that
//! stays within half the tolerance of its patch. Rounds alternate until nothing changes. A
//! collapse or a flip moves the surface by less than that length, a removal by less than
//! [`DROP_REACH`] times it; the deviation is measured after.
//! Last, two vertices closer than [`SEPARATE_FRACTION`] that no weld could join (two sheets
//! of the workspace a hair apart: joined, they would pinch the surface at one vertex) are
//! moved apart: one slides along its own surface, away from the other, and is projected back
//! onto it.
//!
//! Every change is tested for crossings (exact predicates) both in box units, where the
//! decisions are made, and on the vertices' images in world coordinates, the coordinates the
//! mesh is written in (their rounding can make two triangles a hair apart cross).
//!
//! **Guaranteed**: the result is manifold and crossing-free, in box units and in the world
//! image, wherever the input was, every
//! vertex keeps its surfaces and stays on them (a slid vertex is projected back to rounding),
//! no triangle is turned over. **Not guaranteed**: that every sliver goes (one failing the
//! tests stays; the check measures the shortest edge), nor that every close pair parts (a
//! vertex on a crease, a corner or a box face does not slide).

use super::boxes::{triangle_box, Aabb, BoxIndex};
use super::geom::{centroid, cross, dot, norm, scale, sub, triangles_cross};
use super::partition::FxMap;
use super::{PatchLabel, Surface};
use crate::poly::point_triangle_distance;

/// Edges shorter than this fraction of the box diagonal are collapsed, and caps lower than it
/// flipped: 1e-5 keeps vertices apart by more than OpenSCAD's merge distance (about 2e-6
/// units) on boxes down to a fraction of a metre, and stays a tenth of the default tolerance.
pub const MIN_EDGE_FRACTION: f64 = 1e-5;

/// Clusters of vertices closer than this fraction of the box diagonal are welded (when the
/// weld keeps the mesh manifold and crossing-free), before and after the sliver removal: ten
/// times the separation the check requires (`MIN_SEPARATION_FRACTION`, 1e-7), and the
/// shortest edge CAD-ready meshes promise.
pub const WELD_FRACTION: f64 = 1e-6;

/// Vertices closer than this fraction of the box diagonal that no weld joined are moved
/// apart to it along their surfaces ([`separate`]): a little more than the weld radius
/// ([`WELD_FRACTION`]), so that every pair the weld left ends at least the shortest edge
/// CAD-ready meshes promise apart (twelve times the separation the check requires), each move
/// at most four times this (a two-hundredth of the default tolerance).
pub const SEPARATE_FRACTION: f64 = 1.2e-6;

/// Rounds of collapses and flips (each round changes every sliver whose neighbourhood no
/// earlier change of the round touched).
const ROUNDS: usize = 64;

/// Rounds of flips alone (no collapse) before the removal stops.
const FLIP_ONLY_ROUNDS: usize = 4;

/// A triangle whose normal turns by more than this (cosine below it) is a flip.
const MIN_NORMAL_COS: f64 = 0.0;

/// A triangle with an edge shorter than the collapse length is still flipped as a cap when its
/// height over the longest edge is below this fraction of its shortest edge (one vertex on the
/// opposite edge to within a hundredth of the triangle's size) and no collapse took it: in a
/// thin wedge the link condition refuses most collapses there, and a cap of 1e-17 m² is what
/// a CAD kernel rejects as a degenerate face.
const CAP_RATIO: f64 = 0.01;

/// How much (box units) the crossing tests' queries grow a triangle's box: far above the
/// rounding of the world image (a few 1e-16 of the box, more for a box far from the origin),
/// far below any feature.
const NEAR_PAD: f64 = 1e-12;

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
    min_len: f64,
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
        return None;
    }
    // No triangle turned over or flat. A triangle with an edge below `min_len` has no normal
    // at the scale of the move (a cluster of vertices a hair apart): only flatness is
    // refused there, and a fold it makes is caught by the exact crossing test below.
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
        let shortest = (0..3)
            .map(|i| norm(sub(p[(i + 1) % 3], p[i])))
            .fold(f64::INFINITY, f64::min);
        norm(n1) > 0.0 && (shortest < min_len || dot(n0, n1) > MIN_NORMAL_COS * norm(n0) * norm(n1))
    });
    if !ok {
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
            m.cross(a, m.triangles[t as usize])
        })
    }) || (0..moved.len())
        .any(|i| (i + 1..moved.len()).any(|j| m.cross(moved[i], moved[j])));
    if crosses {
        return None;
    }
    Some((keep, gone, tris_gone, shared, na, nb))
}

/// The world image of a position in box units on the given surfaces.
pub(super) type ToWorld<'a> = &'a dyn Fn([f64; 3], &[Surface]) -> [f64; 3];

/// A mesh being assembled: vertices in box units, their surfaces, triangles and labels, and
/// the vertices' images in world coordinates, kept in step: a change is kept only when it
/// makes no crossing in either (the image's rounding can turn a pair a hair apart in box units
/// into a crossing pair of the written mesh: the sliver removal on a random 8-cable robot did).
pub(super) struct Parts<'a> {
    pub vertices: &'a mut Vec<[f64; 3]>,
    pub surfaces: &'a mut Vec<Vec<Surface>>,
    pub triangles: &'a mut Vec<[u32; 3]>,
    pub labels: &'a mut Vec<PatchLabel>,
    /// Each vertex in world coordinates: `to_world` of its position and surfaces.
    pub world: &'a mut Vec<[f64; 3]>,
    /// The world image of a position in box units on the given surfaces (a vertex on a box
    /// face exactly on it).
    pub to_world: ToWorld<'a>,
}

impl Parts<'_> {
    /// The world images of every vertex, computed afresh.
    pub fn world_of(
        vertices: &[[f64; 3]],
        surfaces: &[Vec<Surface>],
        to_world: ToWorld<'_>,
    ) -> Vec<[f64; 3]> {
        vertices
            .iter()
            .zip(surfaces)
            .map(|(&v, on)| to_world(v, on))
            .collect()
    }

    /// Whether triangles `a` and `b` cross in box units or in the world image (exact).
    fn cross(&self, a: [u32; 3], b: [u32; 3]) -> bool {
        triangles_cross(self.vertices, a, b) || triangles_cross(self.world, a, b)
    }

    /// Puts vertex `v` at `p` (box units), its world image with it.
    fn put(&mut self, v: u32, p: [f64; 3]) {
        self.vertices[v as usize] = p;
        self.world[v as usize] = (self.to_world)(p, &self.surfaces[v as usize]);
    }
}

/// Whether a triangle (box units) is within the tolerance's share allowed to the sliver
/// removal of the patch it is labelled with: what a cap's removal must keep (see
/// [`drop_degree_three`]).
pub(super) type Fits<'a> = &'a dyn Fn(PatchLabel, [[f64; 3]; 3]) -> bool;

/// How far (in collapse lengths) a removed degree-three vertex may lie from the triangle that
/// replaces its three: the change stays local, a few times a collapse's reach.
const DROP_REACH: f64 = 4.0;

/// Removes the slivers: collapses the edges shorter than `min_len` and flips the longest edge
/// of every triangle lower than `min_len` (a cap: one vertex a hair from the opposite edge),
/// or, where the flip's edge is there already, removes a degree-three end of the cap's long
/// edge (the new triangle must satisfy `fits`), round after round until nothing changes;
/// returns how many collapses and flips (removals counted as flips).
pub(super) fn remove_slivers(m: &mut Parts<'_>, min_len: f64, fits: Fits<'_>) -> (usize, usize) {
    let (mut collapsed, mut flipped) = (0, 0);
    let mut w = Work {
        grid: Buckets::new(m.vertices, m.triangles),
        dead: vec![false; m.triangles.len()],
    };
    let mut flips_only = 0;
    for _ in 0..ROUNDS {
        let c = collapse_round(m, &mut w, min_len);
        // Flips that free no collapse stop after a few rounds (a fan of caps is flipped one
        // triangle per round).
        flips_only = if c == 0 { flips_only + 1 } else { 0 };
        let f = if flips_only > FLIP_ONLY_ROUNDS {
            0
        } else {
            flip_round(m, &mut w, min_len, fits)
        };
        collapsed += c;
        flipped += f;
        if c + f == 0 {
            break;
        }
    }
    let mut k = 0;
    m.triangles.retain(|_| {
        k += 1;
        !w.dead[k - 1]
    });
    let mut k = 0;
    m.labels.retain(|_| {
        k += 1;
        !w.dead[k - 1]
    });
    drop_unused_vertices(m);
    (collapsed, flipped)
}

/// What the rounds share: the triangles' boxes (a changed triangle's box is stored again) and
/// the triangles collapses removed.
struct Work {
    grid: Buckets,
    dead: Vec<bool>,
}

/// The height of triangle `p` over its longest edge, and that edge's index (the edge from
/// vertex k to vertex k + 1).
fn height_over_longest(p: [[f64; 3]; 3]) -> (f64, usize) {
    let len = |k: usize| norm(sub(p[(k + 1) % 3], p[k]));
    let k = (0..3)
        .max_by(|&a, &b| len(a).total_cmp(&len(b)))
        .unwrap_or(0);
    let area2 = norm(cross(sub(p[1], p[0]), sub(p[2], p[0])));
    let l = len(k);
    (if l > 0.0 { area2 / l } else { 0.0 }, k)
}

/// One round of cap flips: each triangle lower than `min_len` over its longest edge (and no
/// edge shorter than `min_len`, which the collapse takes, unless it is flat to [`CAP_RATIO`]
/// of its shortest edge: a collapse the rounds before refused) has that edge flipped when the
/// triangle across is on the same patch, the new edge is not already there, both new
/// triangles are higher than the cap, keep the orientation and cross nothing (exact).
fn flip_round(m: &mut Parts<'_>, w: &mut Work, min_len: f64, fits: Fits<'_>) -> usize {
    let mut caps: Vec<(f64, u32, usize)> = Vec::new();
    for (i, t) in m.triangles.iter().enumerate() {
        if w.dead[i] {
            continue;
        }
        let p = t.map(|v| m.vertices[v as usize]);
        let shortest = (0..3)
            .map(|k| norm(sub(p[(k + 1) % 3], p[k])))
            .fold(f64::INFINITY, f64::min);
        let (h, k) = height_over_longest(p);
        if h < min_len && (shortest >= min_len || h < CAP_RATIO * shortest) {
            caps.push((h, i as u32, k));
        }
    }
    if caps.is_empty() {
        return 0;
    }
    caps.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut edge: FxMap<(u32, u32), u32> = FxMap::default();
    for (i, t) in m.triangles.iter().enumerate() {
        if !w.dead[i] {
            for k in 0..3 {
                edge.insert((t[k], t[(k + 1) % 3]), i as u32);
            }
        }
    }
    let mut touched = vec![false; m.triangles.len()];
    let mut done = 0;
    for (h, t, k) in caps {
        if touched[t as usize] {
            continue;
        }
        let tri = m.triangles[t as usize];
        let (a, b, c) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
        let Some(&u) = edge.get(&(b, a)) else {
            continue;
        };
        if touched[u as usize] || m.labels[u as usize] != m.labels[t as usize] {
            continue;
        }
        let other = m.triangles[u as usize];
        let Some(d) = other.into_iter().find(|&x| x != a && x != b) else {
            continue;
        };
        if d == c {
            continue;
        }
        if edge.contains_key(&(c, d)) || edge.contains_key(&(d, c)) {
            // The new edge is there already: where an end of the long edge has only three
            // triangles (the third on `c` and `d`), that end goes instead.
            if let Some(changed) = drop_degree_three(
                m,
                w,
                &edge,
                &touched,
                [a, b, c, d],
                [t, u],
                h,
                min_len,
                fits,
            ) {
                for n in changed {
                    touched[n as usize] = true;
                    let tri = m.triangles[n as usize];
                    for x in w.grid.near(m.vertices, tri) {
                        touched[x as usize] = true;
                    }
                }
                done += 1;
            }
            continue;
        }
        let new = [[c, a, d], [c, d, b]];
        let pos = |t: [u32; 3]| t.map(|x| m.vertices[x as usize]);
        let n_old = {
            let p = pos(other);
            cross(sub(p[1], p[0]), sub(p[2], p[0]))
        };
        // Both new triangles higher than the lower of the two old ones (so a flip never
        // undoes another).
        let floor = h.min(height_over_longest(pos(other)).0);
        let good = new.iter().all(|&n| {
            let p = pos(n);
            let nn = cross(sub(p[1], p[0]), sub(p[2], p[0]));
            height_over_longest(p).0 > floor && dot(nn, n_old) > 0.0
        });
        if !good {
            continue;
        }
        let crosses = new.iter().any(|&n| {
            w.grid.near(m.vertices, n).into_iter().any(|x| {
                x != t && x != u && !w.dead[x as usize] && m.cross(n, m.triangles[x as usize])
            })
        }) || m.cross(new[0], new[1]);
        if crosses {
            continue;
        }
        m.triangles[t as usize] = new[0];
        m.triangles[u as usize] = new[1];
        for n in [t, u] {
            let tri = m.triangles[n as usize];
            w.grid.insert(m.vertices, n, tri);
            touched[n as usize] = true;
            for x in w.grid.near(m.vertices, tri) {
                touched[x as usize] = true;
            }
        }
        done += 1;
    }
    done
}

/// A cap `t = (a, b, c)` on its longest edge `a → b`, with `u = (b, a, d)` across it on the
/// same patch, whose flip would make the edge `c`–`d` that is there already: an end of the long
/// edge whose only triangles are `t`, `u` and a third on `c` and `d` (three vertices of a crease
/// a hair from one line make this: the cap lies between the crease's two short edges and its
/// chord) is removed, its three triangles replaced by the one over its link, on the patch of
/// `t` and `u` (each of its vertices is one of theirs). Only when that triangle is not there
/// already, the removed vertex lies on no more than two surfaces (no corner goes) and within
/// [`DROP_REACH`] collapse lengths of the new triangle, the new triangle `fits` its patch (it
/// stays within the tolerance's share), is higher than the cap, faces the way `u` does and
/// crosses nothing (exact, in box units and the world image). Returns the triangles changed
/// (the new one and the two removed).
#[allow(clippy::too_many_arguments)]
fn drop_degree_three(
    m: &mut Parts<'_>,
    w: &mut Work,
    edge: &FxMap<(u32, u32), u32>,
    touched: &[bool],
    [a, b, c, d]: [u32; 4],
    [t, u]: [u32; 2],
    h: f64,
    min_len: f64,
    fits: Fits<'_>,
) -> Option<[u32; 3]> {
    let third_with = |from: u32, to: u32| -> Option<u32> {
        let x = *edge.get(&(from, to))?;
        let tri = m.triangles[x as usize];
        (!touched[x as usize] && !w.dead[x as usize] && tri.contains(&a) != tri.contains(&b))
            .then_some(x)
    };
    // End a: its fan is t = (a, b, c), x = (a, c, d), u = (a, d, b); its link b → c → d.
    // End b: t = (b, c, a), u = (b, a, d), y = (b, d, c); its link c → a → d.
    let (gone, x, new) = if let Some(x) = third_with(a, c).filter(|&x| {
        let tri = m.triangles[x as usize];
        tri.contains(&d) && tri.contains(&a)
    }) {
        (a, x, [b, c, d])
    } else if let Some(y) = third_with(c, b).filter(|&y| {
        let tri = m.triangles[y as usize];
        tri.contains(&d) && tri.contains(&b)
    }) {
        (b, y, [c, a, d])
    } else {
        return None;
    };
    if m.surfaces[gone as usize].len() > 2 {
        return None;
    }
    // Not the reverse of a triangle there already (the three would close a pocket).
    let reverse = [(new[1], new[0]), (new[2], new[1]), (new[0], new[2])].map(|e| edge.get(&e));
    if reverse[0].is_some() && reverse[0] == reverse[1] && reverse[1] == reverse[2] {
        return None;
    }
    let pos = |t: [u32; 3]| t.map(|x| m.vertices[x as usize]);
    let p = pos(new);
    let nn = cross(sub(p[1], p[0]), sub(p[2], p[0]));
    let n_old = {
        let q = pos(m.triangles[u as usize]);
        cross(sub(q[1], q[0]), sub(q[2], q[0]))
    };
    if !(height_over_longest(p).0 > h) || !(dot(nn, n_old) > 0.0) {
        return None;
    }
    if !(point_triangle_distance(m.vertices[gone as usize], &p) <= DROP_REACH * min_len)
        || !fits(m.labels[t as usize], p)
    {
        return None;
    }
    let crosses = w.grid.near(m.vertices, new).into_iter().any(|y| {
        y != t && y != u && y != x && !w.dead[y as usize] && m.cross(new, m.triangles[y as usize])
    });
    if crosses {
        return None;
    }
    m.triangles[t as usize] = new;
    w.grid.insert(m.vertices, t, new);
    w.dead[u as usize] = true;
    w.dead[x as usize] = true;
    Some([t, u, x])
}

/// One round of collapses of the edges shorter than `min_len`, shortest first; returns how
/// many.
fn collapse_round(m: &mut Parts<'_>, w: &mut Work, min_len: f64) -> usize {
    let nv = m.vertices.len();
    let mut short: Vec<(f64, u32, u32)> = Vec::new();
    for (i, t) in m.triangles.iter().enumerate() {
        if w.dead[i] {
            continue;
        }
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
        return 0;
    }
    short.sort_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
    let mut around: Vec<Vec<u32>> = vec![Vec::new(); nv];
    for (i, t) in m.triangles.iter().enumerate() {
        if !w.dead[i] {
            for &v in t {
                around[v as usize].push(i as u32);
            }
        }
    }
    let mut touched = vec![false; nv];
    let mut done = 0;
    for (_, a, b) in short {
        if touched[a as usize] || touched[b as usize] {
            continue;
        }
        let rank = |v: u32| rank(m.surfaces, v);
        let first = if rank(a) >= rank(b) { (a, b) } else { (b, a) };
        let mut chosen = None;
        for (keep, gone) in [first, (first.1, first.0)] {
            if let Some(c) = try_collapse(m, &around, &w.dead, &w.grid, keep, gone, min_len) {
                chosen = Some(c);
                break;
            }
        }
        let Some((keep, gone, tris_gone, shared, na, nb)) = chosen else {
            continue;
        };
        for &t in &tris_gone {
            if shared.contains(&t) {
                w.dead[t as usize] = true;
            } else {
                for x in m.triangles[t as usize].iter_mut() {
                    if *x == gone {
                        *x = keep;
                    }
                }
                let tri = m.triangles[t as usize];
                w.grid.insert(m.vertices, t, tri);
            }
        }
        for &x in na.iter().chain(&nb) {
            touched[x as usize] = true;
        }
        touched[keep as usize] = true;
        touched[gone as usize] = true;
        done += 1;
    }
    done
}

/// Welds each cluster of vertices closer than `radius` to one another (joined by an edge or
/// not: crossings a hair apart around one node of the partition) into its vertex on most
/// surfaces, one cluster at a time: the triangles that lose their area go, coincident opposite
/// pairs cancel (a fin of no volume), and the weld is kept only when every directed edge it
/// makes is new and has its twin, the welded vertex's star is one fan and no new triangle
/// crosses another (exact). Returns how many vertices went.
pub(super) fn weld_clusters(m: &mut Parts<'_>, radius: f64) -> usize {
    let n = m.vertices.len();
    if n < 2 || !(radius > 0.0) {
        return 0;
    }
    let grid = VertexGrid::new(m.vertices, radius);
    let mut parent: Vec<u32> = (0..n as u32).collect();
    let mut any = false;
    for (i, &p) in m.vertices.iter().enumerate() {
        for j in grid.within(m.vertices, p, i as u32) {
            if (j as usize) < i {
                let (a, b) = (root(&mut parent, i as u32), root(&mut parent, j));
                if a != b {
                    parent[a.max(b) as usize] = a.min(b);
                    any = true;
                }
            }
        }
    }
    if !any {
        return 0;
    }
    let mut clusters: FxMap<u32, Vec<u32>> = FxMap::default();
    for v in 0..n as u32 {
        let r = root(&mut parent, v);
        clusters.entry(r).or_default().push(v);
    }
    let mut clusters: Vec<Vec<u32>> = clusters.into_values().filter(|c| c.len() > 1).collect();
    clusters.sort_unstable();
    let mut around: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut directed: FxMap<(u32, u32), u32> = FxMap::default();
    for (i, t) in m.triangles.iter().enumerate() {
        for k in 0..3 {
            around[t[k] as usize].push(i as u32);
            directed.insert((t[k], t[(k + 1) % 3]), i as u32);
        }
    }
    let mut dead = vec![false; m.triangles.len()];
    let mut buckets = Buckets::new(m.vertices, m.triangles);
    let mut welded = 0;
    for cluster in clusters {
        let rank = |v: u32| rank(m.surfaces, v);
        let Some(&rep) = cluster.iter().max_by_key(|&&v| rank(v)) else {
            continue;
        };
        let mut star: Vec<u32> = cluster
            .iter()
            .flat_map(|&v| around[v as usize].iter().copied())
            .filter(|&t| !dead[t as usize])
            .collect();
        star.sort_unstable();
        star.dedup();
        let map = |x: u32| if cluster.contains(&x) { rep } else { x };
        // The star remapped: degenerate triangles go, opposite coincident pairs cancel.
        let mut new: Vec<(u32, [u32; 3])> = Vec::new();
        for &t in &star {
            let tri = m.triangles[t as usize].map(map);
            if tri[0] != tri[1] && tri[1] != tri[2] && tri[2] != tri[0] {
                new.push((t, tri));
            }
        }
        let canon = |t: [u32; 3]| {
            let k = (0..3).min_by_key(|&i| t[i]).unwrap_or(0);
            [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
        };
        let mut cancel = vec![false; new.len()];
        for i in 0..new.len() {
            for j in i + 1..new.len() {
                if cancel[i] || cancel[j] {
                    continue;
                }
                let (a, b) = (canon(new[i].1), canon(new[j].1));
                if a == [b[0], b[2], b[1]] {
                    cancel[i] = true;
                    cancel[j] = true;
                }
            }
        }
        let kept: Vec<(u32, [u32; 3])> = new
            .iter()
            .zip(&cancel)
            .filter(|(_, &c)| !c)
            .map(|(x, _)| *x)
            .collect();
        // Directed edges: those of the star go, the kept ones come; each must be unique and
        // have its twin.
        let mut edges: FxMap<(u32, u32), u32> = FxMap::default();
        let mut ok = true;
        for &(t, tri) in &kept {
            for k in 0..3 {
                let e = (tri[k], tri[(k + 1) % 3]);
                let elsewhere = directed
                    .get(&e)
                    .is_some_and(|&u| !dead[u as usize] && !star.contains(&u));
                if elsewhere || edges.insert(e, t).is_some() {
                    ok = false;
                }
            }
        }
        if ok {
            for &(a, b) in edges.keys() {
                let twin_here = edges.contains_key(&(b, a));
                let twin_there = directed
                    .get(&(b, a))
                    .is_some_and(|&u| !dead[u as usize] && !star.contains(&u));
                if !(twin_here || twin_there) {
                    ok = false;
                    break;
                }
            }
        }
        // The welded vertex's star is one fan: its link edges (b → c for each (rep, b, c))
        // form one cycle.
        if ok {
            let link: FxMap<u32, u32> = kept
                .iter()
                .filter_map(|&(_, tri)| {
                    let k = tri.iter().position(|&x| x == rep)?;
                    Some((tri[(k + 1) % 3], tri[(k + 2) % 3]))
                })
                .collect();
            if let Some((&start, _)) = link.iter().next() {
                let (mut at, mut steps) = (start, 0);
                while let Some(&next) = link.get(&at) {
                    steps += 1;
                    at = next;
                    if at == start || steps > link.len() {
                        break;
                    }
                }
                ok = at == start && steps == link.len();
            }
        }
        if ok {
            // Try the weld in place (the cluster's other vertices go unused if it is kept).
            let saved: Vec<([f64; 3], [f64; 3])> = cluster
                .iter()
                .map(|&v| (m.vertices[v as usize], m.world[v as usize]))
                .collect();
            let at = (m.vertices[rep as usize], m.world[rep as usize]);
            for &v in &cluster {
                (m.vertices[v as usize], m.world[v as usize]) = at;
            }
            let mm: &Parts<'_> = m;
            let crosses = kept.iter().any(|&(t, a)| {
                buckets.near(mm.vertices, a).into_iter().any(|u| {
                    if u == t || dead[u as usize] || star.contains(&u) {
                        return false;
                    }
                    mm.cross(a, mm.triangles[u as usize])
                })
            }) || (0..kept.len())
                .any(|i| (i + 1..kept.len()).any(|j| mm.cross(kept[i].1, kept[j].1)));
            ok = !crosses;
            if !ok {
                for (&v, &p) in cluster.iter().zip(&saved) {
                    (m.vertices[v as usize], m.world[v as usize]) = p;
                }
            }
        }
        if !ok {
            continue;
        }
        for &t in &star {
            let old = m.triangles[t as usize];
            for k in 0..3 {
                if directed.get(&(old[k], old[(k + 1) % 3])) == Some(&t) {
                    directed.remove(&(old[k], old[(k + 1) % 3]));
                }
            }
            dead[t as usize] = true;
        }
        for &(t, tri) in &kept {
            dead[t as usize] = false;
            m.triangles[t as usize] = tri;
            // Its box moved with the weld (by less than `radius`).
            buckets.insert(m.vertices, t, tri);
            for k in 0..3 {
                directed.insert((tri[k], tri[(k + 1) % 3]), t);
                if !around[tri[k] as usize].contains(&t) {
                    around[tri[k] as usize].push(t);
                }
            }
        }
        welded += cluster.len() - 1;
    }
    if welded > 0 {
        let mut k = 0;
        m.labels.retain(|_| {
            k += 1;
            !dead[k - 1]
        });
        let mut k = 0;
        m.triangles.retain(|_| {
            k += 1;
            !dead[k - 1]
        });
        drop_unused_vertices(m);
    }
    welded
}

/// Where a vertex on one surface may go: its own surface's unit normal at a point, and the
/// point's projection onto that surface (`None` for a vertex that may not move: on a box face,
/// a crease or a corner, or where the surface has no normal).
pub(super) trait Slide {
    /// The unit normal of the surfaces `on` at `p`.
    fn normal(&self, on: &[Surface], p: [f64; 3]) -> Option<[f64; 3]>;
    /// `p` projected onto the surfaces `on` (to rounding).
    fn project(&self, on: &[Surface], p: [f64; 3]) -> Option<[f64; 3]>;
}

/// Pairs of vertices closer than `target` that no weld could join (two sheets of the
/// workspace a hair apart: a pinch, a neck thinner than the partition can resolve) are moved
/// apart along their own surfaces: one of the two slides away from the other by at most four
/// times `target` in its tangent plane and is projected back onto its surface, so it stays on
/// it to rounding; a vertex on no surface (a gap point, the apex of a floor cell's fan) moves
/// as far in any direction. A move is kept only when it leaves the vertex at least `target` from
/// every other, turns none of its triangles over or flat and makes no crossing (exact).
/// Returns how many vertices moved.
pub(super) fn separate(m: &mut Parts<'_>, slide: &dyn Slide, target: f64) -> usize {
    let n = m.vertices.len();
    if n < 2 || !(target > 0.0) {
        return 0;
    }
    let mut grid = VertexGrid::new(m.vertices, target);
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    for i in 0..n as u32 {
        for j in grid.within(m.vertices, m.vertices[i as usize], i) {
            if j > i {
                pairs.push((i, j));
            }
        }
    }
    if pairs.is_empty() {
        return 0;
    }
    pairs.sort_unstable();
    let around = triangles_at(n, m.triangles);
    let mut buckets = Buckets::new(m.vertices, m.triangles);
    let mut moved = 0;
    for (a, b) in pairs {
        if norm(sub(m.vertices[a as usize], m.vertices[b as usize])) >= target {
            continue;
        }
        // The freer vertex first (fewer surfaces), then the other.
        let mut order = [(a, b), (b, a)];
        if rank(m.surfaces, b) < rank(m.surfaces, a) {
            order.swap(0, 1);
        }
        for (v, w) in order {
            let p = m.vertices[v as usize];
            let on = m.surfaces[v as usize].clone();
            // A point on no surface (a gap point, a floor cell's apex) moves freely.
            let free = on.is_empty();
            let Some(nrm) = (if free {
                Some([0.0; 3])
            } else {
                slide.normal(&on, p)
            }) else {
                continue;
            };
            let tangent = |d: [f64; 3]| {
                let t = sub(d, scale(nrm, dot(d, nrm)));
                let l = norm(t);
                (l > 0.0).then(|| scale(t, 1.0 / l))
            };
            // Away from the other vertex; else towards the middle of the vertex's own star.
            let ring: Vec<[f64; 3]> = around[v as usize]
                .iter()
                .flat_map(|&t| m.triangles[t as usize])
                .filter(|&x| x != v)
                .map(|x| m.vertices[x as usize])
                .collect();
            let mid = centroid(&ring);
            let dirs: Vec<[f64; 3]> = [
                tangent(sub(p, m.vertices[w as usize])),
                tangent(sub(mid, p)),
            ]
            .into_iter()
            .flatten()
            .collect();
            let mut done = false;
            'search: for dir in dirs {
                for step in [1.0, 2.0, 4.0] {
                    let goal = [0, 1, 2].map(|k| p[k] + step * target * dir[k]);
                    let Some(q) = (if free {
                        Some(goal)
                    } else {
                        slide.project(&on, goal)
                    }) else {
                        continue;
                    };
                    if norm(sub(q, p)) > 8.0 * target || !grid.within(m.vertices, q, v).is_empty() {
                        continue;
                    }
                    if move_keeps_mesh(m, &around[v as usize], &buckets, v, q) {
                        grid.moved(v, p, q);
                        put_vertex(m, &mut buckets, &around[v as usize], v, q);
                        moved += 1;
                        done = true;
                        break 'search;
                    }
                }
            }
            if done {
                break;
            }
        }
    }
    moved
}

/// Vertices bucketed in cubes of side `2 · radius`, for the ones within `radius` of a point (the
/// weld's clusters and the pairs [`separate`] parts): at most two cubes an axis, eight in all,
/// hold them. (The callers' results do not depend on the order the vertices are found in.)
struct VertexGrid {
    radius: f64,
    cells: FxMap<[i64; 3], Vec<u32>>,
}

impl VertexGrid {
    fn new(v: &[[f64; 3]], radius: f64) -> VertexGrid {
        let mut g = VertexGrid {
            radius,
            cells: FxMap::default(),
        };
        for (i, &p) in v.iter().enumerate() {
            g.cells.entry(g.cell(p)).or_default().push(i as u32);
        }
        g
    }

    /// The cube of a coordinate.
    #[inline]
    fn index(&self, x: f64) -> i64 {
        (x / (2.0 * self.radius)).floor() as i64
    }

    fn cell(&self, p: [f64; 3]) -> [i64; 3] {
        p.map(|x| self.index(x))
    }

    /// The vertices closer than `radius` to `p`, other than `skip`, cube by cube.
    fn within(&self, v: &[[f64; 3]], p: [f64; 3], skip: u32) -> Vec<u32> {
        // The cubes the box p ± radius (a hair wider, for rounding) meets.
        let reach = self.radius * (1.0 + 1e-9);
        let lo = p.map(|x| self.index(x - reach));
        let hi = p.map(|x| self.index(x + reach));
        let mut out = Vec::new();
        for i in lo[0]..=hi[0] {
            for j in lo[1]..=hi[1] {
                for k in lo[2]..=hi[2] {
                    for &n in self.cells.get(&[i, j, k]).map(|x| &x[..]).unwrap_or(&[]) {
                        if n != skip && norm(sub(p, v[n as usize])) < self.radius {
                            out.push(n);
                        }
                    }
                }
            }
        }
        out
    }

    /// Vertex `i` moved from `from` to `to`.
    fn moved(&mut self, i: u32, from: [f64; 3], to: [f64; 3]) {
        if let Some(list) = self.cells.get_mut(&self.cell(from)) {
            list.retain(|&x| x != i);
        }
        self.cells.entry(self.cell(to)).or_default().push(i);
    }
}

/// How far a cap's apex is lifted, in turn (times the target height): the target first, then
/// less (a small triangle of its star would turn over), then more.
const LIFT_STEPS: [f64; 6] = [1.0, 0.5, 0.25, 0.125, 2.0, 4.0];

/// Caps left by the rounds (a triangle lower than `target` over its longest edge, which no flip
/// or removal could take: the edge a crease, the apex a patch vertex whose collapse the link
/// condition refuses) have their apex lifted off the edge: slid on its own surface, at right
/// angles to the edge, `target` away from it (then less, then more: [`LIFT_STEPS`]), when the
/// move turns none of its triangles over, makes none of its edges shorter than `target` (or
/// than it was) and makes no crossing (exact, box units and world image).
/// Only an apex on one surface moves (`slide`); returns how many moved.
pub(super) fn lift_caps(m: &mut Parts<'_>, slide: &dyn Slide, target: f64) -> usize {
    if !(target > 0.0) {
        return 0;
    }
    let mut caps: Vec<(f64, u32, usize)> = Vec::new();
    for (i, t) in m.triangles.iter().enumerate() {
        let (h, k) = height_over_longest(t.map(|v| m.vertices[v as usize]));
        if h < target {
            caps.push((h, i as u32, k));
        }
    }
    if caps.is_empty() {
        return 0;
    }
    caps.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let around = triangles_at(m.vertices.len(), m.triangles);
    let mut buckets = Buckets::new(m.vertices, m.triangles);
    let mut lifted = 0;
    for (_, t, k) in caps {
        let tri = m.triangles[t as usize];
        let (a, b, c) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
        let p = m.vertices[c as usize];
        if height_over_longest(tri.map(|v| m.vertices[v as usize])).0 >= target {
            continue;
        }
        let on = m.surfaces[c as usize].clone();
        let Some(nrm) = slide.normal(&on, p) else {
            continue;
        };
        // At right angles to the edge in the tangent plane, on the apex's side of it.
        let (pa, pb) = (m.vertices[a as usize], m.vertices[b as usize]);
        let e = cross(nrm, sub(pb, pa));
        let l = norm(e);
        if !(l > 0.0) {
            continue;
        }
        let e = scale(e, 1.0 / l);
        let side = if dot(e, sub(p, pa)) >= 0.0 { 1.0 } else { -1.0 };
        for step in LIFT_STEPS {
            let goal = [0, 1, 2].map(|i| p[i] + side * step * target * e[i]);
            let Some(q) = slide.project(&on, goal) else {
                continue;
            };
            if norm(sub(q, p)) > 8.0 * target {
                continue;
            }
            // No edge at the apex made shorter than `target` (or than it was).
            let shortens = around[c as usize]
                .iter()
                .flat_map(|&u| m.triangles[u as usize])
                .filter(|&x| x != c)
                .any(|x| {
                    let w = m.vertices[x as usize];
                    norm(sub(q, w)) < target.min(norm(sub(p, w)))
                });
            if shortens {
                continue;
            }
            if move_keeps_mesh(m, &around[c as usize], &buckets, c, q) {
                put_vertex(m, &mut buckets, &around[c as usize], c, q);
                lifted += 1;
                break;
            }
        }
    }
    lifted
}

/// Moves vertex `v` (whose triangles are `star`) to `q`, and its triangles' boxes with it.
fn put_vertex(m: &mut Parts<'_>, buckets: &mut Buckets, star: &[u32], v: u32, q: [f64; 3]) {
    m.put(v, q);
    for &t in star {
        buckets.insert(m.vertices, t, m.triangles[t as usize]);
    }
}

/// Per vertex (of `nv`), the triangles at it.
fn triangles_at(nv: usize, triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut around: Vec<Vec<u32>> = vec![Vec::new(); nv];
    for (i, t) in triangles.iter().enumerate() {
        for &v in t {
            around[v as usize].push(i as u32);
        }
    }
    around
}

/// Whether moving vertex `v` (whose triangles are `star`) to `q` turns none of its triangles
/// over or flat and makes none of them cross another triangle (exact predicates).
fn move_keeps_mesh(
    m: &mut Parts<'_>,
    star: &[u32],
    buckets: &Buckets,
    v: u32,
    q: [f64; 3],
) -> bool {
    let p = m.vertices[v as usize];
    for &t in star {
        let tri = m.triangles[t as usize];
        let a = tri.map(|x| m.vertices[x as usize]);
        let b = tri.map(|x| if x == v { q } else { m.vertices[x as usize] });
        let n0 = cross(sub(a[1], a[0]), sub(a[2], a[0]));
        let n1 = cross(sub(b[1], b[0]), sub(b[2], b[0]));
        if !(norm(n1) > 0.0) || !(dot(n0, n1) > MIN_NORMAL_COS * norm(n0) * norm(n1)) {
            return false;
        }
    }
    let saved = m.world[v as usize];
    m.put(v, q);
    let mm: &Parts<'_> = m;
    let crosses = star.iter().enumerate().any(|(i, &t)| {
        let a = mm.triangles[t as usize];
        buckets
            .near(mm.vertices, a)
            .into_iter()
            .any(|u| !star.contains(&u) && mm.cross(a, mm.triangles[u as usize]))
            || star[i + 1..]
                .iter()
                .any(|&u| mm.cross(a, mm.triangles[u as usize]))
    });
    m.vertices[v as usize] = p;
    m.world[v as usize] = saved;
    !crosses
}

/// A connected component of a closed mesh (by shared vertices).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Piece {
    /// Its enclosed volume (signed: positive when its triangles face outward).
    pub volume: f64,
    /// Its surface area.
    pub area: f64,
    /// Its bounding box, lowest and highest corner.
    pub lo: [f64; 3],
    /// See `lo`.
    pub hi: [f64; 3],
}

impl Piece {
    /// Its width, 2·volume/area: a slab's thickness, a cylinder's radius, two thirds of a
    /// ball's radius (the 3-D counterpart of a slice region's 2·area/perimeter).
    pub fn width(&self) -> f64 {
        if self.area > 0.0 {
            2.0 * self.volume / self.area
        } else {
            0.0
        }
    }
}

/// The connected components of a closed mesh, and the component of each triangle. The volume
/// is a component's sum of `p0·(p1×p2)/6` over its triangles, taken about its own box's centre
/// (so that a speck far from the origin keeps its digits).
pub(super) fn pieces(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> (Vec<Piece>, Vec<u32>) {
    let n = vertices.len();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    for t in triangles {
        let a = root(&mut parent, t[0]);
        for &v in &t[1..] {
            let b = root(&mut parent, v);
            if a != b {
                parent[b.max(a) as usize] = a.min(b);
            }
        }
    }
    // Components numbered in order of their first triangle (deterministic).
    let mut id: FxMap<u32, u32> = FxMap::default();
    let mut of = Vec::with_capacity(triangles.len());
    let mut out: Vec<Piece> = Vec::new();
    for t in triangles {
        let r = root(&mut parent, t[0]);
        let next = id.len() as u32;
        let c = *id.entry(r).or_insert(next);
        if c as usize == out.len() {
            out.push(Piece {
                volume: 0.0,
                area: 0.0,
                lo: [f64::INFINITY; 3],
                hi: [f64::NEG_INFINITY; 3],
            });
        }
        let b = &mut out[c as usize];
        for &v in t {
            for (k, &x) in vertices[v as usize].iter().enumerate() {
                b.lo[k] = b.lo[k].min(x);
                b.hi[k] = b.hi[k].max(x);
            }
        }
        of.push(c);
    }
    for (t, &c) in triangles.iter().zip(&of) {
        let b = &mut out[c as usize];
        let o = [0, 1, 2].map(|k| (b.lo[k] + b.hi[k]) / 2.0);
        let [p0, p1, p2] = t.map(|v| sub(vertices[v as usize], o));
        let n = cross(sub(p1, p0), sub(p2, p0));
        b.area += norm(n) / 2.0;
        b.volume += dot(p0, cross(p1, p2)) / 6.0;
    }
    (out, of)
}

/// Drops every connected component whose box's diagonal is below `size` (a speck of
/// workspace, or the detached tip of a wedge thinner than the tolerance: the mesh stays within
/// `size` of the workspace without it); returns how many. `pieces` and `of` are [`pieces`] of
/// `m` as it is.
pub(super) fn drop_specks(m: &mut Parts<'_>, size: f64, pieces: &[Piece], of: &[u32]) -> usize {
    let speck: Vec<bool> = pieces
        .iter()
        .map(|p| norm(sub(p.hi, p.lo)) < size)
        .collect();
    let dropped = speck.iter().filter(|&&s| s).count();
    if dropped == 0 {
        return 0;
    }
    let keep: Vec<bool> = of.iter().map(|&c| !speck[c as usize]).collect();
    let mut k = 0;
    m.triangles.retain(|_| {
        k += 1;
        keep[k - 1]
    });
    let mut k = 0;
    m.labels.retain(|_| {
        k += 1;
        keep[k - 1]
    });
    drop_unused_vertices(m);
    dropped
}

/// The root of `i` in the union-find forest `p` (halving the path on the way).
pub(super) fn root(p: &mut [u32], mut i: u32) -> u32 {
    while p[i as usize] != i {
        p[i as usize] = p[p[i as usize] as usize];
        i = p[i as usize];
    }
    i
}

/// Which end of a short edge, or which vertex of a cluster, is kept: the one on most box faces,
/// then on most surfaces, then the lowest index (deterministic).
fn rank(surfaces: &[Vec<Surface>], v: u32) -> (usize, usize, std::cmp::Reverse<u32>) {
    let s = &surfaces[v as usize];
    let boxes = s.iter().filter(|x| matches!(x, Surface::Box(_))).count();
    (boxes, s.len(), std::cmp::Reverse(v))
}

/// Drops the vertices no triangle uses, keeping the others' order.
fn drop_unused_vertices(m: &mut Parts<'_>) {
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
    let mut i = 0;
    m.world.retain(|_| {
        i += 1;
        used[i - 1]
    });
    for t in m.triangles.iter_mut() {
        for v in t.iter_mut() {
            *v = index[*v as usize];
        }
    }
}

/// Triangles by their boxes (stale entries of changed triangles are dropped by the box test).
struct Buckets {
    index: BoxIndex,
}

impl Buckets {
    fn new(v: &[[f64; 3]], tris: &[[u32; 3]]) -> Buckets {
        let boxes = tris.iter().map(|t| Self::bbox(v, *t)).collect();
        Buckets {
            index: BoxIndex::new(boxes),
        }
    }

    fn bbox(v: &[[f64; 3]], t: [u32; 3]) -> Aabb {
        triangle_box(t.map(|i| v[i as usize]))
    }

    /// A triangle's box grown by [`NEAR_PAD`] (box units), for queries: a pair a hair apart
    /// here can meet in the world image.
    fn padded(v: &[[f64; 3]], t: [u32; 3]) -> Aabb {
        Self::bbox(v, t).map(|[lo, hi]| [lo - NEAR_PAD, hi + NEAR_PAD])
    }

    /// Triangle `i` is now `t`.
    fn insert(&mut self, v: &[[f64; 3]], i: u32, t: [u32; 3]) {
        self.index.insert(i, Self::bbox(v, t));
    }

    /// The triangles whose boxes meet triangle `t`'s box, in index order.
    fn near(&self, v: &[[f64; 3]], t: [u32; 3]) -> Vec<u32> {
        let mut out = Vec::new();
        self.index.query(&Self::padded(v, t), &mut out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Box units as world coordinates.
    fn identity(v: [f64; 3], _: &[Surface]) -> [f64; 3] {
        v
    }

    /// Two pieces, a unit cube far from the origin and a tetrahedron, each with its volume,
    /// area, box and width (2·volume/area); the cube inside out has negative volume.
    #[test]
    fn pieces_measure_each_component() {
        let o = 1e6;
        let mut v: Vec<[f64; 3]> = (0..8)
            .map(|i| [(i & 1) as f64 + o, ((i >> 1) & 1) as f64, (i >> 2) as f64])
            .collect();
        // The cube's faces, outward (counter-clockwise seen from outside).
        let mut t: Vec<[u32; 3]> = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        v.extend([
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ]);
        t.extend([[8, 10, 9], [8, 9, 11], [8, 11, 10], [9, 10, 11]]);
        let (p, of) = pieces(&v, &t);
        assert_eq!(p.len(), 2);
        assert_eq!(of, [vec![0; 12], vec![1; 4]].concat());
        assert!((p[0].volume - 1.0).abs() < 1e-9 && (p[0].area - 6.0).abs() < 1e-9);
        assert!((p[0].width() - 1.0 / 3.0).abs() < 1e-9);
        assert_eq!((p[0].lo, p[0].hi), ([o, 0.0, 0.0], [o + 1.0, 1.0, 1.0]));
        let area = 1.5 + 3f64.sqrt() / 2.0;
        assert!((p[1].volume - 1.0 / 6.0).abs() < 1e-15 && (p[1].area - area).abs() < 1e-15);
        let inside_out: Vec<[u32; 3]> = t[..12].iter().map(|&[a, b, c]| [a, c, b]).collect();
        assert!((pieces(&v, &inside_out).0[0].volume + 1.0).abs() < 1e-9);
    }

    /// Closed: every directed edge's reverse is there.
    fn assert_closed(t: &[[u32; 3]]) {
        for a in t {
            for k in 0..3 {
                let (x, y) = (a[k], a[(k + 1) % 3]);
                assert!(t
                    .iter()
                    .any(|b| (0..3).any(|j| b[j] == y && b[(j + 1) % 3] == x)));
            }
        }
    }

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
        let (n, _) = remove_slivers(
            &mut Parts {
                // The image first: it copies the vertices before they are borrowed.
                world: &mut v.clone(),
                vertices: &mut v,
                surfaces: &mut s,
                triangles: &mut t,
                labels: &mut l,
                to_world: &identity,
            },
            1e-6,
            &|_, _| true,
        );
        assert_eq!(n, 1);
        assert_eq!((v.len(), t.len(), l.len()), (6, 8, 8));
        assert_closed(&t);
    }

    /// A cap in the plane z = 0, its apex 1e-12 from its long edge: the apex is lifted at right
    /// angles to the edge, on its plane, to the target height, and no triangle turns over.
    #[test]
    fn a_caps_apex_is_lifted_off_its_edge_on_its_surface() {
        struct Floor;
        impl Slide for Floor {
            fn normal(&self, _: &[Surface], _: [f64; 3]) -> Option<[f64; 3]> {
                Some([0.0, 0.0, 1.0])
            }
            fn project(&self, _: &[Surface], p: [f64; 3]) -> Option<[f64; 3]> {
                Some([p[0], p[1], 0.0])
            }
        }
        // A cap (0, 1, 2) in the plane z = 0: its apex 1e-12 from the edge (0, 1), with a
        // triangle on each side.
        let mut v = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, 1e-12, 0.0],
            [0.5, 1.0, 0.0],
            [0.5, -1.0, 0.0],
        ];
        let mut t: Vec<[u32; 3]> = vec![[0, 1, 2], [0, 2, 3], [2, 1, 3], [1, 0, 4]];
        let mut s = vec![vec![Surface::Minor(0)]; v.len()];
        let mut l = vec![PatchLabel::Minor(0); t.len()];
        let target = 1e-6;
        let n = lift_caps(
            &mut Parts {
                world: &mut v.clone(),
                vertices: &mut v,
                surfaces: &mut s,
                triangles: &mut t,
                labels: &mut l,
                to_world: &identity,
            },
            &Floor,
            target,
        );
        assert_eq!(n, 1);
        // Lifted on its side of the edge, at right angles to it, and kept on its plane.
        assert_eq!(v[2][0], 0.5);
        assert_eq!(v[2][2], 0.0);
        assert!((v[2][1] - 1e-12 - target).abs() < 1e-15, "{:?}", v[2]);
        for (k, tri) in t.iter().enumerate() {
            let p = tri.map(|x| v[x as usize]);
            assert!(
                cross(sub(p[1], p[0]), sub(p[2], p[0]))[2] > 0.0,
                "triangle {k} turned"
            );
        }
    }

    #[test]
    fn distance_to_a_triangle_is_to_its_plane_inside_and_to_an_edge_outside() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert_eq!(point_triangle_distance([0.25, 0.25, 0.5], &p), 0.5);
        assert_eq!(point_triangle_distance([0.5, -2.0, 0.0], &p), 2.0);
        assert_eq!(point_triangle_distance([2.0, 0.0, 0.0], &p), 1.0);
        // A degenerate triangle: the distance to its edges.
        let flat = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        assert_eq!(point_triangle_distance([1.0, 3.0, 0.0], &flat), 3.0);
    }

    /// Two octahedra touching tip to tip, a hair apart (a pinch no weld may join: the welded
    /// vertex would have two fans), on surfaces that are the planes x = const: one tip slides
    /// up its own plane, away from the other, to the separation asked; the mesh stays closed
    /// and crossing-free, every vertex on its plane.
    #[test]
    fn tips_a_hair_apart_are_slid_apart_on_their_surfaces() {
        struct Planes;
        impl Slide for Planes {
            fn normal(&self, _: &[Surface], _: [f64; 3]) -> Option<[f64; 3]> {
                Some([1.0, 0.0, 0.0])
            }
            fn project(&self, _: &[Surface], p: [f64; 3]) -> Option<[f64; 3]> {
                Some(p)
            }
        }
        let e = 1e-9;
        let octa = |c: f64| {
            vec![
                [1.0, 0.0, c],
                [-1.0, 0.0, c],
                [0.0, 1.0, c],
                [0.0, -1.0, c],
                [0.0, 0.0, c + 1.0],
                [0.0, 0.0, c - 1.0],
            ]
        };
        let mut v = octa(1.0 + e);
        v.extend(octa(-1.0 - e));
        let faces = [
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        let mut t: Vec<[u32; 3]> = faces.to_vec();
        t.extend(faces.iter().map(|f| f.map(|x| x + 6)));
        let mut s = vec![vec![Surface::Minor(0)]; v.len()];
        let mut l = vec![PatchLabel::Minor(0); t.len()];
        let before = v.clone();
        let target = 1e-6;
        let n = separate(
            &mut Parts {
                // The image first: it copies the vertices before they are borrowed.
                world: &mut v.clone(),
                vertices: &mut v,
                surfaces: &mut s,
                triangles: &mut t,
                labels: &mut l,
                to_world: &identity,
            },
            &Planes,
            target,
        );
        assert_eq!(n, 1);
        assert!(norm(sub(v[5], v[10])) >= target, "{:?} {:?}", v[5], v[10]);
        let moved: Vec<usize> = (0..v.len()).filter(|&i| v[i] != before[i]).collect();
        assert_eq!(moved.len(), 1);
        let k = moved[0];
        assert!(k == 5 || k == 10);
        assert_eq!(v[k][0], before[k][0], "stayed on its plane");
        assert_closed(&t);
        for a in 0..t.len() {
            for b in a + 1..t.len() {
                assert!(!triangles_cross(&v, t[a], t[b]), "{a} and {b} cross");
            }
        }
    }

    #[test]
    fn a_vertex_a_hair_from_another_is_welded() {
        // A tetrahedron with edge 0-1 split by vertex 4, a hair from vertex 0.
        let mut v = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1e-9, 0.0, 0.0],
        ];
        // Outward faces (0,2,1), (0,1,3), (0,3,2), (1,2,3), with 0-1 split at 4.
        let mut t: Vec<[u32; 3]> = vec![
            [0, 2, 4],
            [4, 2, 1],
            [0, 4, 3],
            [4, 1, 3],
            [0, 3, 2],
            [1, 2, 3],
        ];
        let mut s = vec![Vec::new(); v.len()];
        let mut l = vec![PatchLabel::Minor(0); t.len()];
        let n = weld_clusters(
            &mut Parts {
                // The image first: it copies the vertices before they are borrowed.
                world: &mut v.clone(),
                vertices: &mut v,
                surfaces: &mut s,
                triangles: &mut t,
                labels: &mut l,
                to_world: &identity,
            },
            1e-6,
        );
        assert_eq!(n, 1);
        assert_eq!((v.len(), t.len(), l.len()), (4, 4, 4));
        assert_closed(&t);
    }
}
