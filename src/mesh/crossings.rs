//! Edge crossings: where membership changes along an edge, found exactly.
//!
//! Restricted to an edge, each undecided surface is a univariate cubic; its Bernstein
//! coefficients on the edge rule most out at once, and the real roots of the others split the
//! edge into intervals of constant signs. Membership on each interval (the tetrahedron's table
//! at the interval's middle) shows where it switches and on which surface.
//!
//! **Guaranteed**: every switch of membership along the edge is found (the roots are every sign
//! change of every surface membership depends on), at its exact root (Brent's method to two
//! ulps of the parameter), and the result is shared by all tetrahedra at the edge. Roots of
//! several surfaces within [`BREAK_MERGE`] are one breakpoint (a crease or corner on the edge)
//! and the crossing lies on all of them.

use super::bernstein::sign_of_coefficients;
use super::certify::Local;
use super::geom::{lerp, norm, sub};
use super::mesher::{EdgeResult, Mesher, Switch};
use super::partition::edge_key;
use crate::poly::real_roots_in;
use std::rc::Rc;

/// Roots on one edge closer than this (edge parameter) are one breakpoint: simple roots are
/// accurate to about 1e-16, so only surfaces meeting on the edge come this close.
pub(super) const BREAK_MERGE: f64 = 1e-12;

/// Two crossings of different surfaces on an edge no longer than the floor are dropped when
/// they are closer than this fraction of the box diagonal: twice the sliver removal's weld
/// radius, so the two vertices they would make (on two sheets, which no weld may join) are
/// never left closer than an STL reader's merge distance. A piece of the workspace that thin
/// is far within the tolerance; thicker ones keep their crossings.
pub(super) const THIN_PAIR: f64 = 2e-6;

impl Mesher<'_> {
    /// The membership changes along edge `(a, b)`, computed once (with `local`, the table of a
    /// tetrahedron at the edge), from the lower node to the higher.
    pub(super) fn edge(&mut self, a: u32, b: u32, local: &Local) -> Rc<EdgeResult> {
        let key = edge_key(a, b);
        let gens = self.generations([key.0, key.1]);
        if let Some((g, r)) = self.edges.get(&key) {
            if *g == gens {
                return r.clone();
            }
        }
        let r = self.compute_edge(key.0, key.1, local);
        // Most edges have no root at all: they share one empty result.
        let r = if r.switches.is_empty() && r.roots.is_empty() && !r.end_mismatch {
            self.empty_edge.clone()
        } else {
            Rc::new(r)
        };
        self.edges.insert(key, (gens, r.clone()));
        r
    }

    fn compute_edge(&mut self, a: u32, b: u32, local: &Local) -> EdgeResult {
        let (qa, qb) = (self.p.q(a), self.p.q(b));
        let faces = self.p.common_faces(&[a, b]);
        let (ma, mb) = (self.node_member(a, local), self.node_member(b, local));
        let mut roots: Vec<(f64, u16)> = Vec::new();
        for &s in &local.undecided {
            let t = &self.s.tensors[s as usize];
            if sign_of_coefficients(&t.cubic_edge(qa, qb), t.error()) != 0 {
                continue;
            }
            let c = self.s.polys[s as usize].on_segment(qa, qb);
            for r in real_roots_in(&c, 0.0, 1.0) {
                if r > 0.0 && r < 1.0 {
                    roots.push((r, s));
                }
            }
        }
        roots.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        // Breakpoints (of the surfaces membership depends on): roots within BREAK_MERGE of
        // each other are one.
        let mut breaks: Vec<(f64, Vec<u16>)> = Vec::new();
        for &(t, s) in roots.iter().filter(|r| local.z.contains(&r.1)) {
            match breaks.last_mut() {
                Some((t0, ss)) if t - *t0 <= BREAK_MERGE => {
                    if !ss.contains(&s) {
                        ss.push(s);
                    }
                }
                _ => breaks.push((t, vec![s])),
            }
        }
        let mut member = Vec::with_capacity(breaks.len() + 1);
        for w in 0..=breaks.len() {
            let t0 = if w == 0 { 0.0 } else { breaks[w - 1].0 };
            let t1 = if w < breaks.len() { breaks[w].0 } else { 1.0 };
            member.push(self.member_at(local, lerp(qa, qb, (t0 + t1) / 2.0), faces));
        }
        let end_mismatch = member[0] != ma || member[breaks.len()] != mb;
        let mut switches = Vec::new();
        for (w, (t, ss)) in breaks.into_iter().enumerate() {
            if member[w] != member[w + 1] {
                let q = lerp(qa, qb, t);
                let point = self.point(q, ss.clone(), faces);
                switches.push(Switch {
                    t,
                    surfaces: ss,
                    point,
                });
            }
        }
        // A surface leaving and re-entering across an edge below the floor bulges over it by
        // less than the tolerance: the edge keeps neither crossing (the same for every cell at
        // the edge, so the faces stay consistent). Two different surfaces (a thin piece of the
        // workspace crossing the edge) keep theirs down to the last levels below the floor,
        // unless they are closer than THIN_PAIR of the diagonal (two vertices that close
        // could be neither welded nor kept): the longer edges of the same faces keep the
        // piece's crossings, and a face that saw them on one edge only could not be resolved
        // by any refinement.
        let len = norm(sub(qa, qb));
        let (same, thin) = match &switches[..] {
            [s1, s2] => (
                s1.surfaces.iter().any(|s| s2.surfaces.contains(s)),
                (s2.t - s1.t) * len < THIN_PAIR * self.diag,
            ),
            _ => (false, false),
        };
        if !end_mismatch
            && switches.len() == 2
            && (len <= super::driver::BELOW_FLOOR * self.floor
                || ((same || thin) && len <= self.floor))
        {
            switches.clear();
        }
        EdgeResult {
            switches,
            end_mismatch,
            roots,
        }
    }
}
