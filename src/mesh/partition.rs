//! The conforming tetrahedral partition of the box: a Kuhn grid refined by Maubach bisection.
//!
//! The box is cut into a coarse grid of cubes, each split into six tetrahedra along its main
//! diagonal (the Kuhn split: one rule for every cube, so neighbours share whole faces). A
//! tetrahedron `(x0, x1, x2, x3)` with tag d is bisected at a point z of its refinement edge
//! `x0 x_d` into `(x0, …, x_{d−1}, z, x_{d+1}, …)` and `(x1, …, x_d, z, x_{d+1}, …)`, tag d − 1
//! (3 after 1): Maubach's rule, for which the Kuhn split is compatibly divisible. Bisecting one
//! tetrahedron first bisects every neighbour around its refinement edge until they all share it,
//! then splits them together, so the partition stays **conforming**: every interior face is a
//! face of exactly two tetrahedra, every box face of one, and the tetrahedra fill the box (a
//! unit test refines at random and checks all three).
//!
//! Nodes may be placed off the midpoint along the refinement edge (the children then still
//! tile their parent; the mesher places them at the midpoint) and an existing node may be
//! moved within its star (every tetrahedron around it keeps its orientation): the mesher moves
//! nodes to keep them away from the surface.
//! Nodes on a box face stay on it (bisection points of box edges are on the box by
//! construction; moves are restricted to the node's faces).

use super::geom::{orient, sub};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A small, fast hasher for integer keys (the partition's edge maps are hot).
#[derive(Default, Clone, Copy)]
pub(super) struct FxHasher(u64);

impl Hasher for FxHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    #[inline]
    fn write_u32(&mut self, n: u32) {
        self.write_u64(n as u64);
    }
    #[inline]
    fn write_u64(&mut self, n: u64) {
        self.0 = (self.0.rotate_left(5) ^ n).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    #[inline]
    fn write_usize(&mut self, n: usize) {
        self.write_u64(n as u64);
    }
    #[inline]
    fn finish(&self) -> u64 {
        self.0
    }
}

/// A hash map with [`FxHasher`].
pub(super) type FxMap<K, V> = HashMap<K, V, BuildHasherDefault<FxHasher>>;

/// The six Kuhn tetrahedra of a cube, as corner indices (bit 0: x, bit 1: y, bit 2: z): each a
/// monotone path from corner 0 to corner 7.
pub(super) const KUHN: [[usize; 4]; 6] = [
    [0, 1, 3, 7],
    [0, 1, 5, 7],
    [0, 2, 3, 7],
    [0, 2, 6, 7],
    [0, 4, 5, 7],
    [0, 4, 6, 7],
];

/// Interior grid planes are shifted by these fractions of a cell (different per axis), so that
/// a robot's symmetry planes hold no grid face.
const GRID_SHIFT: [f64; 3] = [0.0907, 0.1307, 0.0539];

/// Most recursion levels of the closure that makes the tetrahedra around an edge share it as
/// their refinement edge (Maubach's rule on the Kuhn split needs a few).
const MAX_CLOSURE_RECURSION: usize = 64;

/// Most moves of one node (each at most half the one before, see [`Partition::may_move`]).
pub(super) const MAX_MOVES: u8 = 12;

/// A moved node's tetrahedra must keep at least this fraction of their shape quality
/// (volume over the cube of the longest edge)...
const MOVE_QUALITY_KEPT: f64 = 0.6;

/// ... and at least this quality (a Kuhn tetrahedron has 1/(6·3√3) ≈ 0.032, Maubach's
/// bisection keeps its children's within a small factor): moves never make slivers.
const MIN_QUALITY: f64 = 0.008;

/// A node of the partition.
#[derive(Debug, Clone)]
pub(super) struct Node {
    /// Position, normalized coordinates.
    pub q: [f64; 3],
    /// The box faces it lies on: bit `2·axis + hi`.
    pub faces: u8,
    /// Bumped whenever the node moves (caches keyed by nodes check it).
    pub generation: u32,
    /// How many times it has moved.
    pub moves: u8,
    /// How far it last moved (a new move must be at most half of it, so moves shrink
    /// geometrically with the cells that ask for them); 0 once a move was impossible.
    pub last_step: f64,
}

/// A tetrahedron of the partition.
#[derive(Debug, Clone)]
pub(super) struct Tet {
    /// Nodes, in Maubach's order.
    pub v: [u32; 4],
    /// The refinement edge is `v[0] v[tag]`.
    pub tag: u8,
    /// Bisections from the grid's tetrahedron.
    pub depth: u8,
    /// Whether it is still part of the partition (not bisected).
    pub alive: bool,
    /// The sign of its volume `det[v1 − v0, v2 − v0, v3 − v0]`.
    pub orient: i8,
}

/// The partition.
#[derive(Debug, Clone, Default)]
pub(super) struct Partition {
    /// Nodes.
    pub nodes: Vec<Node>,
    /// Every tetrahedron ever made (bisected ones are not alive).
    pub tets: Vec<Tet>,
    /// The live tetrahedra at each node, in the order they were made (those around an edge
    /// are those at one end that have the other: no table of edges is kept, which at 10
    /// cables took 55 MB and a tenth of the refinement's time).
    node_tets: Vec<Vec<u32>>,
    /// The box (normalized).
    pub bounds: [[f64; 2]; 3],
}

/// An edge's key: its nodes, lower first.
#[inline]
pub(super) fn edge_key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

/// A face's key: its nodes, sorted.
#[inline]
pub(super) fn face_key(mut f: [u32; 3]) -> [u32; 3] {
    f.sort_unstable();
    f
}

impl Partition {
    /// The Kuhn split of a grid of `cells` over the box `bounds` (normalized).
    pub(super) fn grid(bounds: [[f64; 2]; 3], cells: [usize; 3]) -> Partition {
        let axes: [Vec<f64>; 3] = [0, 1, 2].map(|k| {
            let (lo, hi) = (bounds[k][0], bounds[k][1]);
            let n = cells[k];
            (0..=n)
                .map(|i| match i {
                    0 => lo,
                    _ if i == n => hi,
                    _ => lo + (hi - lo) * (i as f64 + GRID_SHIFT[k]) / n as f64,
                })
                .collect()
        });
        let mut p = Partition {
            bounds,
            ..Default::default()
        };
        let n = cells.map(|c| c + 1);
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let idx = [i, j, k];
                    let mut faces = 0u8;
                    for a in 0..3 {
                        if idx[a] == 0 {
                            faces |= 1 << (2 * a);
                        }
                        if idx[a] == cells[a] {
                            faces |= 1 << (2 * a + 1);
                        }
                    }
                    p.push_node([axes[0][i], axes[1][j], axes[2][k]], faces);
                }
            }
        }
        let id = |i: usize, j: usize, k: usize| (i + n[0] * (j + n[1] * k)) as u32;
        for k in 0..cells[2] {
            for j in 0..cells[1] {
                for i in 0..cells[0] {
                    let corners: [u32; 8] = std::array::from_fn(|c| {
                        id(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1))
                    });
                    for t in KUHN {
                        p.push_tet(t.map(|x| corners[x]), 3, 0);
                    }
                }
            }
        }
        p
    }

    fn push_node(&mut self, q: [f64; 3], faces: u8) -> u32 {
        self.nodes.push(Node {
            q,
            faces,
            generation: 0,
            moves: 0,
            last_step: f64::INFINITY,
        });
        self.node_tets.push(Vec::new());
        (self.nodes.len() - 1) as u32
    }

    fn push_tet(&mut self, v: [u32; 4], tag: u8, depth: u8) -> u32 {
        let i = self.tets.len() as u32;
        let o = orient(self.pos(v));
        for &n in &v {
            self.node_tets[n as usize].push(i);
        }
        self.tets.push(Tet {
            v,
            tag,
            depth,
            alive: true,
            orient: if o > 0.0 { 1 } else { -1 },
        });
        i
    }

    /// The positions of four nodes.
    #[inline]
    pub(super) fn pos(&self, v: [u32; 4]) -> [[f64; 3]; 4] {
        v.map(|n| self.nodes[n as usize].q)
    }

    /// The position of node `n`.
    #[inline]
    pub(super) fn q(&self, n: u32) -> [f64; 3] {
        self.nodes[n as usize].q
    }

    /// The live tetrahedra having edge `(a, b)`, in the order they were made.
    pub(super) fn tets_with_edge(&self, a: u32, b: u32) -> Vec<u32> {
        let (a, b) = if self.node_tets[a as usize].len() <= self.node_tets[b as usize].len() {
            (a, b)
        } else {
            (b, a)
        };
        self.node_tets[a as usize]
            .iter()
            .copied()
            .filter(|&t| self.tets[t as usize].v.contains(&b))
            .collect()
    }

    /// The live tetrahedra at node `n`.
    pub(super) fn tets_at(&self, n: u32) -> &[u32] {
        &self.node_tets[n as usize]
    }

    /// The refinement edge of tetrahedron `t`.
    #[inline]
    pub(super) fn refinement_edge(&self, t: u32) -> (u32, u32) {
        let t = &self.tets[t as usize];
        edge_key(t.v[0], t.v[t.tag as usize])
    }

    /// The longest edge of tetrahedron `t`.
    pub(super) fn longest_edge(&self, t: u32) -> f64 {
        let p = self.pos(self.tets[t as usize].v);
        let mut m = 0.0f64;
        for i in 0..4 {
            for j in i + 1..4 {
                m = m.max(super::geom::norm(sub(p[i], p[j])));
            }
        }
        m
    }

    /// The box faces common to the given nodes (bit `2·axis + hi`).
    pub(super) fn common_faces(&self, nodes: &[u32]) -> u8 {
        nodes
            .iter()
            .fold(0x3f, |m, &n| m & self.nodes[n as usize].faces)
    }

    /// Bisects tetrahedron `t`, with the tetrahedra around its refinement edge (those first
    /// refined whose own refinement edge differs). `place` is the edge parameter of the new
    /// node on each edge split (0.5: the midpoint). Every tetrahedron bisected is appended to `dead` and every
    /// new one to `born`. `false` when the closure's guard is exhausted (the partition is then
    /// still conforming, `t` not bisected).
    pub(super) fn bisect(
        &mut self,
        t: u32,
        place: f64,
        dead: &mut Vec<u32>,
        born: &mut Vec<u32>,
    ) -> bool {
        self.refine(t, 0, place, dead, born)
    }

    fn refine(
        &mut self,
        t: u32,
        guard: usize,
        place: f64,
        dead: &mut Vec<u32>,
        born: &mut Vec<u32>,
    ) -> bool {
        if guard > MAX_CLOSURE_RECURSION {
            return false;
        }
        loop {
            if !self.tets[t as usize].alive {
                return true;
            }
            let e = self.refinement_edge(t);
            let around = self.tets_with_edge(e.0, e.1);
            if let Some(&u) = around.iter().find(|&&u| self.refinement_edge(u) != e) {
                if !self.refine(u, guard + 1, place, dead, born) {
                    return false;
                }
                continue;
            }
            let s = place.clamp(0.0, 1.0);
            let (qa, qb) = (self.q(e.0), self.q(e.1));
            let z = self.push_node(super::geom::lerp(qa, qb, s), self.common_faces(&[e.0, e.1]));
            for u in around {
                self.split(u, z, dead, born);
            }
            return true;
        }
    }

    /// Splits tetrahedron `i` at node `z` on its refinement edge.
    fn split(&mut self, i: u32, z: u32, dead: &mut Vec<u32>, born: &mut Vec<u32>) {
        let (v, tag, depth) = {
            let t = &mut self.tets[i as usize];
            t.alive = false;
            (t.v, t.tag, t.depth)
        };
        for &n in &v {
            self.node_tets[n as usize].retain(|&x| x != i);
        }
        dead.push(i);
        let [x0, x1, x2, x3] = v;
        let (c1, c2, tag) = match tag {
            3 => ([x0, x1, x2, z], [x1, x2, x3, z], 2),
            2 => ([x0, x1, z, x3], [x1, x2, z, x3], 1),
            _ => ([x0, z, x2, x3], [x1, z, x2, x3], 3),
        };
        born.push(self.push_tet(c1, tag, depth.saturating_add(1)));
        born.push(self.push_tet(c2, tag, depth.saturating_add(1)));
    }

    /// Moves node `n` to `q` if every live tetrahedron at it keeps its orientation and at least
    /// [`MOVE_VOLUME_KEPT`] of its volume, and `q` stays on the node's box faces. Returns whether
    /// it moved.
    pub(super) fn try_move(&mut self, n: u32, q: [f64; 3]) -> bool {
        if !self.can_move(n, q) {
            return false;
        }
        let node = &mut self.nodes[n as usize];
        node.last_step = super::geom::norm(sub(q, node.q));
        node.q = q;
        node.generation += 1;
        node.moves = node.moves.saturating_add(1);
        true
    }

    /// Whether node `n` may still move by `step`: fewer than [`MAX_MOVES`] moves so far, each at
    /// most half the one before.
    pub(super) fn may_move(&self, n: u32, step: f64) -> bool {
        let node = &self.nodes[n as usize];
        node.moves < MAX_MOVES && step <= 0.5 * node.last_step
    }

    /// Whether node `n` may move to `q` (see [`Partition::try_move`]).
    pub(super) fn can_move(&self, n: u32, q: [f64; 3]) -> bool {
        let faces = self.nodes[n as usize].faces;
        let old = self.q(n);
        for axis in 0..3 {
            for hi in 0..2 {
                if faces & (1 << (2 * axis + hi)) != 0 && q[axis] != old[axis] {
                    return false;
                }
            }
            if !(q[axis] >= self.bounds[axis][0] && q[axis] <= self.bounds[axis][1]) {
                return false;
            }
        }
        for &t in &self.node_tets[n as usize] {
            let tet = &self.tets[t as usize];
            let old = self.pos(tet.v);
            let moved = tet.v.map(|m| if m == n { q } else { self.q(m) });
            let (before, after) = (quality(old, tet.orient), quality(moved, tet.orient));
            if !(after > 0.0 && after >= MOVE_QUALITY_KEPT * before && after >= MIN_QUALITY) {
                return false;
            }
        }
        true
    }
}

/// A tetrahedron's shape quality: its signed volume (positive for the orientation `sign`) over
/// the cube of its longest edge.
fn quality(p: [[f64; 3]; 4], sign: i8) -> f64 {
    let mut l = 0.0f64;
    for i in 0..4 {
        for j in i + 1..4 {
            l = l.max(super::geom::norm(sub(p[i], p[j])));
        }
    }
    orient(p) * sign as f64 / 6.0 / (l * l * l)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn volume(p: &Partition, t: u32) -> f64 {
        (orient(p.pos(p.tets[t as usize].v)) / 6.0).abs()
    }

    #[test]
    fn random_bisection_stays_conforming_and_fills_the_box() {
        let b = [[-1.0, 1.0], [-0.5, 0.7], [-1.0, 0.2]];
        let mut p = Partition::grid(b, [3, 2, 2]);
        let mut seed = 12345u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for _ in 0..60 {
            let live: Vec<u32> = (0..p.tets.len() as u32)
                .filter(|&t| p.tets[t as usize].alive)
                .collect();
            let t = live[(next() % live.len() as u64) as usize];
            let s = 0.35 + 0.3 * (next() % 1000) as f64 / 1000.0;
            let (mut dead, mut born) = (Vec::new(), Vec::new());
            assert!(p.bisect(t, s, &mut dead, &mut born));
            assert!(!born.is_empty());
        }
        let live: Vec<u32> = (0..p.tets.len() as u32)
            .filter(|&t| p.tets[t as usize].alive)
            .collect();
        let total: f64 = live.iter().map(|&t| volume(&p, t)).sum();
        let want = (b[0][1] - b[0][0]) * (b[1][1] - b[1][0]) * (b[2][1] - b[2][0]);
        assert!((total - want).abs() < 1e-12 * want, "{total} {want}");
        let mut faces: FxMap<[u32; 3], usize> = FxMap::default();
        for &t in &live {
            let v = p.tets[t as usize].v;
            for f in [
                [v[1], v[2], v[3]],
                [v[0], v[2], v[3]],
                [v[0], v[1], v[3]],
                [v[0], v[1], v[2]],
            ] {
                *faces.entry(face_key(f)).or_default() += 1;
            }
        }
        for (f, n) in faces {
            let on_box = p.common_faces(&f) != 0;
            assert_eq!(n, if on_box { 1 } else { 2 }, "face {f:?}");
        }
    }

    #[test]
    fn a_node_moves_only_within_its_star_and_its_faces() {
        let mut p = Partition::grid([[0.0, 1.0]; 3], [2, 2, 2]);
        // The centre node (1, 1, 1) is node 13.
        let c = 13;
        assert_eq!(p.q(c), p.nodes[c as usize].q);
        assert!(p.try_move(c, [0.55, 0.45, 0.5 + 0.05]));
        assert!(!p.try_move(c, [2.0, 0.5, 0.5]));
        // A node on the face x = 0 cannot leave it.
        let f = 12; // (0, 1, 1)
        assert_eq!(p.nodes[f as usize].faces, 1);
        let q = p.q(f);
        assert!(!p.try_move(f, [0.01, q[1], q[2]]));
        assert!(p.try_move(f, [0.0, q[1] + 0.02, q[2]]));
    }
}
