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
        /// Its triangles.
        cell: Cell,
        /// Whether the floor's fallback made them.
        fallback: bool,
    },
}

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
    pub signs: Vec<i8>,
    /// Per tetrahedron, its row in `signs`.
    pub row: Vec<u32>,
    /// Surfaces per tetrahedron in `signs`.
    pub ns: usize,
    /// Per tetrahedron, its verdict.
    pub state: Vec<State>,
    /// Per node: its generation and membership, once computed.
    pub node_in: Vec<Option<(u32, bool)>>,
    /// Per edge: its nodes' generations and result.
    pub edges: FxMap<(u32, u32), ([u32; 2], Rc<EdgeResult>)>,
    /// Per face: its nodes' generations and trace.
    pub faces: FxMap<[u32; 3], ([u32; 3], Rc<Trace>)>,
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
        let mut signs = vec![0i8; nt * ns];
        for t in 0..nt {
            signs[t * ns..(t + 1) * ns].copy_from_slice(&s.fixed);
        }
        Mesher {
            s,
            node_in: vec![None; p.nodes.len()],
            state: vec![State::Pending; nt],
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
            points: Vec::new(),
            node_points: FxMap::default(),
            counters: Counters::default(),
        }
    }

    /// The certified signs of tetrahedron `t`.
    pub(super) fn signs_of(&self, t: u32) -> &[i8] {
        &self.signs[self.rows(t)]
    }

    /// Where tetrahedron `t`'s signs are in `signs`.
    #[inline]
    pub(super) fn rows(&self, t: u32) -> std::ops::Range<usize> {
        let i = self.row[t as usize] as usize * self.ns;
        i..i + self.ns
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
