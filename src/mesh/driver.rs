//! The refinement loop: every tetrahedron is certified uniform, meshed by the cell rules, or
//! bisected (its neighbours with it) until one of the two holds or it reaches the floor; a node
//! a crossing comes too close to is moved away and its star processed afresh.
//!
//! The closure bisects neighbours already settled; the children of one proved uniform by
//! certification (every sign pattern its Bernstein bounds allow gives one membership) lie
//! inside it, so they are uniform without being certified again; their rows of signs are
//! certified only when a move of one of their nodes reads them (so every decision is what it
//! would have been). A verdict of the cell rules (no crossing, no active surface) holds for
//! the tetrahedron it was made on only, and its children are processed afresh.

use super::cells::Outcome;
use super::certify::{certified_sign, classify, Class, Local, Scratch};
use super::geom::{norm, scale};
use super::mesher::{Mesher, State};
use super::partition::face_key;
use super::MeshProgress;

/// Most bisections of a grid tetrahedron (a guard; the floor stops refinement well before).
const MAX_DEPTH: u8 = 90;

/// Where on its edge a new node goes: the midpoint (a node a crossing comes too close to is
/// moved away afterwards, by `move_node`; choosing among other placements by the
/// surfaces' clearance cost a gradient of every undecided surface per new node and was never
/// used).
const MIDPOINT: f64 = 0.5;

/// Where the floor's fallback cannot make an embedded cell, refinement goes on to this fraction
/// of the floor (two more halvings).
pub(super) const BELOW_FLOOR: f64 = 0.25;

/// The most tetrahedra a partition may make (live and bisected; some 0.35 kB each with the
/// rest of the mesher's state, so about 3 GB): beyond it the mesh is refused rather than the
/// machine run out of memory. A generic 7-cable robot at 1e-3 of its diagonal makes about 4.2
/// million (2 GB, a minute); CAROCA's `original` cable set at that tolerance, a workspace of
/// specks thinner than it, had taken 9 GB in five minutes when it was stopped, and is now
/// refused after 86 s and 2.7 GB.
pub const MAX_TETRAHEDRA: usize = 8_000_000;

/// Tetrahedra between two progress reports.
const PROGRESS_EVERY: usize = 4096;

/// Buffers reused from one tetrahedron to the next.
#[derive(Debug, Default)]
struct Buffers {
    /// The surfaces left undecided.
    undecided: Vec<u16>,
    /// A row of signs, unpacked.
    signs: Vec<i8>,
    /// Certification's.
    classify: Scratch,
}

impl Mesher<'_> {
    /// Processes the queue to the end; `Err(count)` when the partition has grown past `max`
    /// tetrahedra (made: live or bisected).
    pub(super) fn run(
        &mut self,
        progress: &mut dyn FnMut(MeshProgress),
        max: usize,
    ) -> Result<(), usize> {
        let mut buffers = Buffers::default();
        let mut done = 0usize;
        while let Some(t) = self.queue.pop_front() {
            if done % PROGRESS_EVERY == 0 {
                progress(MeshProgress {
                    stage: "cells",
                    done,
                    total: done + self.queue.len() + 1,
                    retry: 0,
                });
            }
            done += 1;
            self.process(t, &mut buffers);
            if self.p.tets.len() > max {
                return Err(self.p.tets.len());
            }
        }
        Ok(())
    }

    /// Processes tetrahedron `t`.
    fn process(&mut self, t: u32, buffers: &mut Buffers) {
        let Buffers {
            undecided,
            signs,
            classify: scratch,
        } = buffers;
        let ti = t as usize;
        if !self.p.tets[ti].alive || !matches!(self.state[ti], State::Pending) {
            return;
        }
        self.counters.processed += 1;
        let pos = self.p.pos(self.p.tets[ti].v);
        self.signs.read(self.row[ti], signs);
        let class = classify(
            self.s,
            &pos,
            signs,
            undecided,
            scratch,
            self.signs.flags_mut(self.row[ti]),
        );
        self.signs.write(self.row[ti], signs);
        let can_refine = self.p.tets[ti].depth < MAX_DEPTH && self.p.longest_edge(t) > self.floor;
        let local = match class {
            Class::Uniform(inside) => {
                self.state[ti] = State::Uniform {
                    inside,
                    proved: true,
                };
                return;
            }
            Class::Unknown(local) => {
                self.counters.unknown += 1;
                if can_refine {
                    self.refine(t);
                    return;
                }
                local
            }
            Class::Surface(local) => local,
        };
        let strict = can_refine;
        match self.build(t, &local, strict) {
            Outcome::Accept(cell) => self.settle_surface(t, cell, !strict),
            Outcome::Empty(inside) => {
                self.state[ti] = State::Uniform {
                    inside,
                    proved: false,
                }
            }
            Outcome::Beyond => {
                if self.p.tets[ti].depth < MAX_DEPTH
                    && self.p.longest_edge(t) > BELOW_FLOOR * self.floor
                {
                    self.refine(t);
                } else {
                    self.counters.fallbacks += 1;
                    self.settle_surface(t, Default::default(), true);
                }
            }
            Outcome::Refine => self.refine(t),
            Outcome::Move {
                node,
                dir,
                step,
                graze,
            } => {
                if !self.move_node(node, dir, step, graze) {
                    // It cannot move: never ask again; this tetrahedron is processed anew.
                    self.p.nodes[node as usize].last_step = 0.0;
                    self.queue.push_front(t);
                }
            }
        }
    }

    /// Bisects `t` (and whatever the closure needs), new nodes at their edges' midpoints.
    fn refine(&mut self, t: u32) {
        let (mut dead, mut born) = (Vec::new(), Vec::new());
        let ok = self.p.bisect(t, MIDPOINT, &mut dead, &mut born);
        if !ok {
            // The closure's guard: leave the tetrahedron to the floor's fallback.
            self.p.tets[t as usize].depth = MAX_DEPTH;
            self.queue.push_front(t);
            return;
        }
        self.counters.bisections += dead.len();
        for &d in &dead {
            // The edge it was split on, and its two faces at that edge, are gone from the
            // partition for good: their crossings and traces are never asked for again.
            let (a, b) = self.p.refinement_edge(d);
            self.edges.remove(&(a, b));
            for c in self.p.tets[d as usize].v {
                if c != a && c != b {
                    self.faces.remove(&face_key([a, b, c]));
                }
            }
        }
        for (i, &d) in dead.iter().enumerate() {
            // The parts of a tetrahedron proved uniform are uniform: not certified again.
            let proved = match self.state[d as usize] {
                State::Uniform {
                    inside,
                    proved: true,
                }
                | State::Inherited(inside) => Some(inside),
                _ => None,
            };
            self.reopen(d);
            // The first child takes the parent's row, the second a copy of it.
            debug_assert_eq!(born[2 * i] as usize, self.row.len());
            let r = self.row[d as usize];
            self.row.push(r);
            let copy = self.signs.push_copy(r);
            self.row.push(copy);
            for &c in &born[2 * i..2 * i + 2] {
                match proved {
                    Some(inside) => self.state.push(State::Inherited(inside)),
                    None => {
                        self.state.push(State::Pending);
                        self.queue.push_back(c);
                    }
                }
            }
        }
        if self.node_in.len() < self.p.nodes.len() {
            self.node_in.resize(self.p.nodes.len(), None);
        }
    }

    /// Moves node `n` about `step` away from the surfaces near it: among the suggested
    /// direction `dir` and the directions away from each surface undecided in its star, at
    /// full, half and quarter step, the position farthest (first order) from
    /// all those surfaces that keeps every tetrahedron at the node valid and on its box faces.
    /// Its star's tetrahedra are then certified and processed afresh. `false` when no
    /// candidate improves on where the node is. A `graze` move goes along `dir` as it is (full,
    /// half or quarter step).
    fn move_node(&mut self, n: u32, dir: [f64; 3], step: f64, graze: bool) -> bool {
        let node = self.p.nodes[n as usize].clone();
        let star: Vec<u32> = self.p.tets_at(n).to_vec();
        // Which surfaces are near is read from the star's own signs: certify those it inherited.
        for &t in &star {
            if let State::Inherited(inside) = self.state[t as usize] {
                self.certify_row(t);
                self.state[t as usize] = State::Uniform {
                    inside,
                    proved: true,
                };
            }
        }
        let mut near: Vec<u16> = Vec::new();
        for &t in &star {
            for i in self.undecided_in(t) {
                if !near.contains(&(i as u16)) {
                    near.push(i as u16);
                }
            }
        }
        // The first-order distance from q to the nearest of those surfaces, when it exceeds
        // `above` (else `None`, as soon as one surface is that near: the candidate loses).
        let clear = |q: [f64; 3], above: f64| -> Option<f64> {
            let mut least = f64::INFINITY;
            for &s in &near {
                let (f, g) = self.s.polys[s as usize].grad(q);
                least = least.min(f.abs() / norm(g).max(f64::MIN_POSITIVE));
                if least <= above {
                    return None;
                }
            }
            (least > above).then_some(least)
        };
        let project = |d: [f64; 3]| -> Option<[f64; 3]> {
            let mut d = d;
            for (axis, dk) in d.iter_mut().enumerate() {
                if node.faces & (0b11 << (2 * axis)) != 0 {
                    *dk = 0.0;
                }
            }
            let dn = norm(d);
            (dn > 1e-6).then(|| scale(d, 1.0 / dn))
        };
        if graze {
            let Some(d) = project(dir) else {
                return false;
            };
            for f in [1.0, 0.5, 0.25] {
                let q = [0, 1, 2].map(|k| node.q[k] + f * step * d[k]);
                if self.p.try_move(n, q) {
                    self.counters.moves += 1;
                    self.invalidate(&star);
                    return true;
                }
            }
            return false;
        }
        let mut dirs: Vec<[f64; 3]> = project(dir).into_iter().collect();
        let away: Vec<[f64; 3]> = near
            .iter()
            .filter_map(|&s| {
                let (f, g) = self.s.polys[s as usize].grad(node.q);
                let side = if f >= 0.0 { 1.0 } else { -1.0 };
                project(scale(g, side))
            })
            .collect();
        // Away from one surface at a time: away from two at once would seek their bisector,
        // where edges through the node cross their crease.
        dirs.extend(away.iter().copied());
        let now = clear(node.q, f64::NEG_INFINITY).unwrap_or(f64::INFINITY);
        let mut best: Option<([f64; 3], f64)> = None;
        for &d in &dirs {
            for f in [1.0, 0.5, 0.25] {
                let q = [0, 1, 2].map(|k| node.q[k] + f * step * d[k]);
                // Farther than where the node is and than the best candidate so far.
                let Some(c) = clear(q, best.map_or(now, |b| b.1)) else {
                    continue;
                };
                if self.p.can_move(n, q) {
                    best = Some((q, c));
                }
            }
        }
        let Some((q, _)) = best else {
            return false;
        };
        if !self.p.try_move(n, q) {
            return false;
        }
        self.counters.moves += 1;
        self.invalidate(&star);
        true
    }

    /// Certifies on tetrahedron `t` the surfaces its row leaves undecided (as [`classify`] does
    /// first).
    fn certify_row(&mut self, t: u32) {
        let pos = self.p.pos(self.p.tets[t as usize].v);
        let r = self.row[t as usize];
        let open: Vec<usize> = self.signs.undecided(r).collect();
        for i in open {
            if self.s.fixed[i] == 0 {
                self.signs.set(r, i, certified_sign(self.s, i, &pos).0);
            }
        }
    }

    /// Resets the tetrahedra of a moved node's star: every surface undecided in any of them is
    /// certified afresh in all (the star as a whole is unchanged, so the others keep their
    /// signs), and they are processed again.
    fn invalidate(&mut self, star: &[u32]) {
        let ns = self.ns;
        let mut reset = vec![false; ns];
        for &t in star {
            for i in self.undecided_in(t) {
                reset[i] = true;
            }
        }
        let reset: Vec<usize> = (0..ns)
            .filter(|&i| reset[i] && self.s.fixed[i] == 0)
            .collect();
        for &t in star {
            let r = self.row[t as usize];
            for &i in &reset {
                self.signs.set(r, i, 0);
            }
            // Sub-robots found unable to close may close with fewer signs known.
            self.signs.flags_mut(r).fill(0);
            self.reopen(t);
            self.queue.push_back(t);
        }
    }
}

/// The local table of a tetrahedron (for code that has only its index): recomputed.
#[allow(dead_code)]
pub(super) fn local_of(m: &Mesher<'_>, t: u32) -> Option<Local> {
    let pos = m.p.pos(m.p.tets[t as usize].v);
    let mut signs = Vec::new();
    m.signs.read(m.row[t as usize], &mut signs);
    let mut und = Vec::new();
    let mut none = vec![0u64; m.s.subs.len().div_ceil(64)];
    match classify(
        m.s,
        &pos,
        &mut signs,
        &mut und,
        &mut Scratch::default(),
        &mut none,
    ) {
        Class::Surface(l) | Class::Unknown(l) => Some(l),
        Class::Uniform(_) => None,
    }
}
