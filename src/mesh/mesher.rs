//! The mesher's state: the partition, each tetrahedron's certified signs and verdict, the
//! shared per-node, per-edge and per-face results, and the vertices made so far.
//!
//! Every result that two tetrahedra share (a node's membership, an edge's crossings, a face's
//! trace) is computed once, by the first tetrahedron that needs it, and kept under the nodes'
//! generations: moving a node invalidates exactly the results that involve it. So both sides
//! of a face always use the same crossings and the same crease point, and the mesh closes.

use super::certify::Local;
use super::geom::{dot, norm};
use super::partition::{FxMap, Partition};
use super::surfaces::Surfaces;
use std::collections::VecDeque;
use std::rc::Rc;

/// A vertex of the mesh (or a candidate): its position and what it lies on.
#[derive(Debug, Clone)]
pub(super) struct Point {
    /// Normalized position.
    pub q: [f64; 3],
    /// The surfaces it lies on.
    pub on: Vec<u16>,
    /// The box faces it lies on (bit `2·axis + hi`).
    pub faces: u8,
}

/// One membership change along an edge.
#[derive(Debug, Clone)]
pub(super) struct Switch {
    /// Edge parameter from the lower node.
    pub t: f64,
    /// The surfaces with a root there.
    pub surfaces: Vec<u16>,
    /// The vertex.
    pub point: u32,
}

/// Where membership changes along an edge (from its lower node to its higher).
#[derive(Debug, Clone)]
pub(super) struct EdgeResult {
    /// The changes, in order.
    pub switches: Vec<Switch>,
    /// Membership just beside each end differs from the node's own (a node within rounding of
    /// a surface).
    pub end_mismatch: bool,
    /// Every root in (0, 1) of every surface that may vanish on the edge (those a tetrahedron
    /// at it left undecided; the others keep one sign on it), with the surface.
    pub roots: Vec<(f64, u16)>,
}

/// One arc of the workspace's boundary on a face: between two crossings of its edges, on one
/// surface, or on two meeting at a crease point.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Arc {
    /// The crossings at its ends.
    pub ends: [u32; 2],
    /// The crease points between them, in order from `ends[0]` (none on one surface; one
    /// where it turns from one surface to another; two where it passes a third on the way).
    pub mid: Vec<u32>,
    /// The surface of each piece: `mid.len() + 1` of them, from `ends[0]` on.
    pub labels: Vec<u16>,
}

/// The workspace's boundary on one face.
#[derive(Debug, Clone)]
pub(super) struct Trace {
    /// Its arcs (none when no edge of the face is crossed; two when a sharp edge of the
    /// workspace passes by, its two patches crossing the face apart).
    pub arcs: Vec<Arc>,
    /// Whether the cell rules placed them. Otherwise (an edge crossed more often than two arcs
    /// explain, a crease not found, arcs that cannot be paired by their surfaces) the arcs are
    /// the floor's fallback: neighbouring crossings paired around the face, a crease point where
    /// one is found, else a plain segment (or, for two crossings on one edge, a segment through
    /// a point just inside the face).
    pub resolved: bool,
    /// A crease passing within [`super::traces::CREASE_NEAR`] of one of the face's edges (its
    /// point would make needles): the node to move and the direction away from the crease.
    pub graze: Option<Graze>,
}

/// A node to move so that a feature of the surface no longer grazes the partition there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Graze {
    /// The node.
    pub node: u32,
    /// The direction to move it (unit).
    pub dir: [f64; 3],
}

/// The triangles a tetrahedron contributes: point ids and the surface each lies on.
#[derive(Debug, Clone, Default)]
pub(super) struct Cell {
    /// Triangles (outward), with their surfaces.
    pub tris: Vec<([u32; 3], u16)>,
}

/// What became of a tetrahedron.
#[derive(Debug, Clone)]
pub(super) enum State {
    /// Not yet processed.
    Pending,
    /// No boundary inside: every point inside or outside.
    Uniform {
        /// Every point inside (`true`) or every point outside.
        inside: bool,
        /// Proved by certification (every sign pattern the surfaces' Bernstein coefficients
        /// allow gives the same membership), so it holds on every part of the tetrahedron:
        /// its children by bisection inherit it without being certified again. (A verdict of
        /// the cell rules holds for the tetrahedron it was made on and is not inherited.)
        proved: bool,
    },
    /// Part of a tetrahedron proved uniform, every point inside (`true`) or outside, not
    /// certified itself: its row holds its parent's signs until a move of one of its nodes
    /// needs its own (then it is certified, as `Uniform`, before the move).
    Inherited(bool),
    /// The boundary inside it, placed by the cell rules (or, `fallback`, by the floor's
    /// fallback).
    Surface {
        /// Its triangles: their index in [`Mesher::cells`] (so that a state is 8 bytes, not
        /// 32: there is one per tetrahedron ever made, some 830 000 at 10 cables).
        cell: u32,
        /// Whether the floor's fallback made them.
        fallback: bool,
    },
}

// A state per tetrahedron ever made: kept to 8 bytes (the cell by index).
const _: () = assert!(std::mem::size_of::<State>() <= 8);

/// Counts of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Counters {
    /// Bisections made.
    pub bisections: usize,
    /// Node moves made.
    pub moves: usize,
    /// Tetrahedra processed (including reprocessing after a move).
    pub processed: usize,
    /// Tetrahedra at the floor that the cell rules could not mesh.
    pub fallbacks: usize,
    /// Unknown (too many undecided surfaces).
    pub unknown: usize,
}

/// Rows of signs (−1, 0 or 1) of one width, two bits a sign, each with a row of flags (one bit
/// per sub-robot: [`classify`](super::certify::classify) found it cannot close there), kept in
/// blocks of [`SignRows::BLOCK`] rows: growing never copies the rows already made, and never
/// holds more than one block beyond them. (One byte a sign in a `Vec` doubling its capacity
/// held at its peak five times what two bits and the flags do: at 10 cables, 165 MB against
/// 33 MB.)
#[derive(Debug, Clone)]
pub(super) struct SignRows {
    /// Signs per row.
    width: usize,
    /// Words per bit plane of a row.
    words: usize,
    /// Words of flags per row.
    flag_words: usize,
    /// Rows made.
    len: usize,
    /// The blocks, each `BLOCK` rows of `2 · words + flag_words` words: the plane of decided
    /// signs (bit set: the sign is ±1), the plane of negative ones, the flags.
    blocks: Vec<Box<[u64]>>,
}

impl SignRows {
    /// Rows per block.
    const BLOCK: usize = 4096;

    /// No rows, `width` signs and `flags` flags each.
    pub(super) fn new(width: usize, flags: usize) -> SignRows {
        SignRows {
            width,
            words: width.div_ceil(64),
            flag_words: flags.div_ceil(64),
            len: 0,
            blocks: Vec::new(),
        }
    }

    /// Words a row takes.
    #[inline]
    fn size(&self) -> usize {
        2 * self.words + self.flag_words
    }

    /// Row `r`'s words.
    #[inline]
    fn words_of(&self, r: u32) -> &[u64] {
        let r = r as usize;
        debug_assert!(r < self.len);
        let i = (r % Self::BLOCK) * self.size();
        &self.blocks[r / Self::BLOCK][i..i + self.size()]
    }

    /// Row `r`'s words, to update.
    #[inline]
    fn words_of_mut(&mut self, r: u32) -> &mut [u64] {
        let r = r as usize;
        debug_assert!(r < self.len);
        let size = self.size();
        let i = (r % Self::BLOCK) * size;
        &mut self.blocks[r / Self::BLOCK][i..i + size]
    }

    /// Row `r`'s two planes.
    #[inline]
    fn planes(&self, r: u32) -> (&[u64], &[u64]) {
        let w = self.words;
        let (d, rest) = self.words_of(r).split_at(w);
        (d, &rest[..w])
    }

    /// Row `r`'s two planes, to update.
    #[inline]
    fn planes_mut(&mut self, r: u32) -> (&mut [u64], &mut [u64]) {
        let w = self.words;
        let (d, rest) = self.words_of_mut(r).split_at_mut(w);
        (d, &mut rest[..w])
    }

    /// Row `r`'s flags, to read and update.
    #[inline]
    pub(super) fn flags_mut(&mut self, r: u32) -> &mut [u64] {
        let w = self.words;
        &mut self.words_of_mut(r)[2 * w..]
    }

    /// Row `r` into `out` (cleared first).
    pub(super) fn read(&self, r: u32, out: &mut Vec<i8>) {
        let (decided, negative) = self.planes(r);
        out.clear();
        for (w, (&d, &n)) in decided.iter().zip(negative).enumerate() {
            let bits = (self.width - 64 * w).min(64);
            // 1 where decided, times 1 − 2·negative.
            out.extend((0..bits).map(|b| ((d >> b) & 1) as i8 * (1 - 2 * ((n >> b) & 1) as i8)));
        }
    }

    /// Sets row `r` to `signs` (of the width).
    pub(super) fn write(&mut self, r: u32, signs: &[i8]) {
        debug_assert_eq!(signs.len(), self.width);
        let (decided, negative) = self.planes_mut(r);
        for (w, chunk) in signs.chunks(64).enumerate() {
            let (mut d, mut n) = (0u64, 0u64);
            for (b, &sg) in chunk.iter().enumerate() {
                d |= u64::from(sg != 0) << b;
                n |= u64::from(sg < 0) << b;
            }
            decided[w] = d;
            negative[w] = n;
        }
    }

    /// Sets sign `i` of row `r` to `sg`.
    pub(super) fn set(&mut self, r: u32, i: usize, sg: i8) {
        let (decided, negative) = self.planes_mut(r);
        let bit = 1u64 << (i % 64);
        decided[i / 64] &= !bit;
        negative[i / 64] &= !bit;
        if sg != 0 {
            decided[i / 64] |= bit;
        }
        if sg < 0 {
            negative[i / 64] |= bit;
        }
    }

    /// The signs of row `r` that are 0, in increasing order.
    pub(super) fn undecided(&self, r: u32) -> impl Iterator<Item = usize> + '_ {
        let (decided, _) = self.planes(r);
        let width = self.width;
        decided.iter().enumerate().flat_map(move |(w, &d)| {
            let mut open = !d;
            std::iter::from_fn(move || {
                if open == 0 {
                    return None;
                }
                let b = open.trailing_zeros() as usize;
                open &= open - 1;
                Some(64 * w + b)
            })
            .take_while(move |&i| i < width)
        })
    }

    /// Appends a row of zeros and returns its index.
    fn grow(&mut self) -> u32 {
        if self.len % Self::BLOCK == 0 {
            self.blocks
                .push(vec![0u64; Self::BLOCK * self.size()].into_boxed_slice());
        }
        self.len += 1;
        (self.len - 1) as u32
    }

    /// Appends `row` (of the width, no flag set) and returns its index.
    pub(super) fn push(&mut self, row: &[i8]) -> u32 {
        let r = self.grow();
        self.write(r, row);
        r
    }

    /// Appends a copy of row `r` (its flags too) and returns its index.
    pub(super) fn push_copy(&mut self, r: u32) -> u32 {
        let n = self.grow();
        let size = self.size();
        let (b, i) = (r as usize / Self::BLOCK, (r as usize % Self::BLOCK) * size);
        let (nb, ni) = (n as usize / Self::BLOCK, (n as usize % Self::BLOCK) * size);
        if b == nb {
            self.blocks[b].copy_within(i..i + size, ni);
        } else {
            let (lo, hi) = self.blocks.split_at_mut(nb);
            hi[0][ni..ni + size].copy_from_slice(&lo[b][i..i + size]);
        }
        n
    }
}

/// The mesher.
pub(super) struct Mesher<'a> {
    /// The surfaces.
    pub s: &'a Surfaces,
    /// The partition.
    pub p: Partition,
    /// The tolerance, normalized.
    pub tol: f64,
    /// Tetrahedra whose longest edge is at most this are not bisected.
    pub floor: f64,
    /// The box's diagonal, normalized.
    pub diag: f64,
    /// Rows of `ns` certified signs (0: undecided), one per live tetrahedron: a bisected
    /// tetrahedron's row passes to its first child (a dead tetrahedron's signs are never read:
    /// it leaves every node's star), its second child gets a copy.
    pub signs: SignRows,
    /// Per tetrahedron, its row in `signs`.
    pub row: Vec<u32>,
    /// Surfaces per tetrahedron in `signs`.
    pub ns: usize,
    /// Per tetrahedron, its verdict.
    pub state: Vec<State>,
    /// The triangles of the tetrahedra in [`State::Surface`] (a cell whose tetrahedron is
    /// processed again is emptied, its slot left).
    pub cells: Vec<Cell>,
    /// Per node: its generation and membership, once computed.
    pub node_in: Vec<Option<(u32, bool)>>,
    /// Per edge: its nodes' generations and result.
    pub edges: FxMap<(u32, u32), ([u32; 2], Rc<EdgeResult>)>,
    /// Per face: its nodes' generations and trace.
    pub faces: FxMap<[u32; 3], ([u32; 3], Rc<Trace>)>,
    /// The result of every edge without a root (shared).
    pub empty_edge: Rc<EdgeResult>,
    /// The trace of every face crossed by nothing (shared).
    pub empty_trace: Rc<Trace>,
    /// Every vertex made.
    pub points: Vec<Point>,
    /// Per node, its vertex (for box patches), with the generation it was made at.
    pub node_points: FxMap<u32, (u32, u32)>,
    /// Tetrahedra to process.
    pub queue: VecDeque<u32>,
    /// Counts.
    pub counters: Counters,
}

/// A generic direction for breaking ties of points within rounding of a surface (a simulation
/// of simplicity): the same point always takes the same side.
const TIE_DIRECTION: [f64; 3] = [
    0.612_372_435_695_794_6,
    0.707_106_781_186_547_5,
    0.353_553_390_593_273_8,
];

impl<'a> Mesher<'a> {
    /// A mesher over partition `p`.
    pub(super) fn new(
        s: &'a Surfaces,
        p: Partition,
        tol: f64,
        floor: f64,
        diag: f64,
    ) -> Mesher<'a> {
        let ns = s.len();
        let nt = p.tets.len();
        let mut signs = SignRows::new(ns, s.subs.len());
        for _ in 0..nt {
            signs.push(&s.fixed);
        }
        Mesher {
            s,
            node_in: vec![None; p.nodes.len()],
            state: vec![State::Pending; nt],
            cells: Vec::new(),
            queue: (0..nt as u32).collect(),
            p,
            tol,
            floor,
            diag,
            signs,
            row: (0..nt as u32).collect(),
            ns,
            edges: FxMap::default(),
            faces: FxMap::default(),
            empty_edge: Rc::new(EdgeResult {
                switches: Vec::new(),
                end_mismatch: false,
                roots: Vec::new(),
            }),
            empty_trace: Rc::new(Trace {
                arcs: Vec::new(),
                resolved: true,
                graze: None,
            }),
            points: Vec::new(),
            node_points: FxMap::default(),
            counters: Counters::default(),
        }
    }

    /// The surfaces tetrahedron `t`'s certified signs leave undecided, in increasing order.
    pub(super) fn undecided_in(&self, t: u32) -> impl Iterator<Item = usize> + '_ {
        self.signs.undecided(self.row[t as usize])
    }

    /// Tetrahedron `t` holds the boundary: `cell` (made by the floor's fallback when
    /// `fallback`).
    pub(super) fn settle_surface(&mut self, t: u32, cell: Cell, fallback: bool) {
        self.cells.push(cell);
        self.state[t as usize] = State::Surface {
            cell: (self.cells.len() - 1) as u32,
            fallback,
        };
    }

    /// Tetrahedron `t` is to be processed again (or is bisected): its state is pending, and
    /// the triangles it held, if any, are dropped.
    pub(super) fn reopen(&mut self, t: u32) {
        if let State::Surface { cell, .. } = self.state[t as usize] {
            self.cells[cell as usize] = Cell::default();
        }
        self.state[t as usize] = State::Pending;
    }

    /// Adds a vertex.
    pub(super) fn point(&mut self, q: [f64; 3], on: Vec<u16>, faces: u8) -> u32 {
        self.points.push(Point { q, on, faces });
        (self.points.len() - 1) as u32
    }

    /// The vertex at node `n` (made once per generation).
    pub(super) fn node_point(&mut self, n: u32) -> u32 {
        let g = self.p.nodes[n as usize].generation;
        if let Some(&(gen, id)) = self.node_points.get(&n) {
            if gen == g {
                return id;
            }
        }
        let node = &self.p.nodes[n as usize];
        let (q, f) = (node.q, node.faces);
        let id = self.point(q, Vec::new(), f);
        self.node_points.insert(n, (g, id));
        id
    }

    /// The sign of surface `s` at `q`: of its value, or where that is within rounding, of its
    /// derivative along a fixed generic direction pointing into the box at `faces` (so that
    /// the same point always falls on the same side).
    pub(super) fn sign_at(&self, s: u16, q: [f64; 3], faces: u8) -> i8 {
        let p = &self.s.polys[s as usize];
        let err = self.s.tensors[s as usize].error();
        let v = p.eval(q);
        if v > err {
            return 1;
        }
        if v < -err {
            return -1;
        }
        let (_, g) = p.grad(q);
        let mut d = TIE_DIRECTION;
        for (axis, dk) in d.iter_mut().enumerate() {
            if faces & (1 << (2 * axis)) != 0 {
                *dk = dk.abs();
            }
            if faces & (1 << (2 * axis + 1)) != 0 {
                *dk = -dk.abs();
            }
        }
        let dd = dot(g, d);
        if dd.abs() > err * norm(d) {
            if dd > 0.0 {
                1
            } else {
                -1
            }
        } else if v >= 0.0 {
            1
        } else {
            -1
        }
    }

    /// Membership at `q` (on box faces `faces`) by the local table of a tetrahedron holding it.
    pub(super) fn member_at(&self, local: &Local, q: [f64; 3], faces: u8) -> bool {
        local.member(self.s, |i| self.sign_at(local.z[i], q, faces))
    }

    /// Membership of node `n`, computed once per generation with the local table of a
    /// tetrahedron at it.
    pub(super) fn node_member(&mut self, n: u32, local: &Local) -> bool {
        let g = self.p.nodes[n as usize].generation;
        if let Some((gen, m)) = self.node_in[n as usize] {
            if gen == g {
                return m;
            }
        }
        let node = &self.p.nodes[n as usize];
        let m = self.member_at(local, node.q, node.faces);
        if self.node_in.len() <= n as usize {
            self.node_in.resize(n as usize + 1, None);
        }
        self.node_in[n as usize] = Some((g, m));
        m
    }

    /// The membership of node `n` if already known (at its current generation).
    pub(super) fn known_member(&self, n: u32) -> Option<bool> {
        let g = self.p.nodes[n as usize].generation;
        self.node_in
            .get(n as usize)
            .copied()
            .flatten()
            .filter(|&(gen, _)| gen == g)
            .map(|(_, m)| m)
    }

    /// The generations of some nodes.
    pub(super) fn generations<const N: usize>(&self, nodes: [u32; N]) -> [u32; N] {
        nodes.map(|n| self.p.nodes[n as usize].generation)
    }
}

#[cfg(test)]
mod tests {
    use super::SignRows;

    /// A row of `width` signs from a seed, every value −1, 0 and 1 occurring.
    fn row(width: usize, seed: usize) -> Vec<i8> {
        (0..width)
            .map(|i| ((i * 7 + seed * 3) % 3) as i8 - 1)
            .collect()
    }

    /// Rows read back as written, across a block's end and across words (widths 1, 64, 65,
    /// 210), and a copy is the row it copies, independent of it afterwards.
    #[test]
    fn sign_rows_read_back_what_was_written() {
        for width in [1, 63, 64, 65, 210] {
            let mut rows = SignRows::new(width, 70);
            let n = SignRows::BLOCK + 3;
            for k in 0..n {
                assert_eq!(rows.push(&row(width, k)), k as u32);
            }
            let mut out = Vec::new();
            for k in [0, 1, SignRows::BLOCK - 1, SignRows::BLOCK, n - 1] {
                rows.read(k as u32, &mut out);
                assert_eq!(out, row(width, k), "width {width}, row {k}");
                let open: Vec<usize> = rows.undecided(k as u32).collect();
                let zeros: Vec<usize> = (0..width).filter(|&i| out[i] == 0).collect();
                assert_eq!(open, zeros);
            }
            // A copy from the first block into the second, flags too, then changed alone.
            rows.flags_mut(2)[1] = 1 << 5;
            let c = rows.push_copy(2);
            assert_eq!(rows.flags_mut(c), &[0, 1 << 5]);
            rows.flags_mut(c)[0] = 3;
            rows.read(c, &mut out);
            assert_eq!(out, row(width, 2));
            rows.set(c, width - 1, -1);
            rows.set(c, 0, 0);
            rows.read(c, &mut out);
            let mut want = row(width, 2);
            want[width - 1] = -1;
            want[0] = 0;
            assert_eq!(out, want);
            rows.read(2, &mut out);
            assert_eq!(out, row(width, 2));
            assert_eq!(rows.flags_mut(2), &[0, 1 << 5]);
            rows.write(2, &want);
            rows.read(2, &mut out);
            assert_eq!(out, want);
        }
    }
}
