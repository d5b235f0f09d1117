//! One tetrahedron's piece of the surface: the polygon its face traces make on its boundary,
//! cut into patches where the traces change surface, and triangulated as a fan from one point
//! inside it.
//!
//! The traces on the four faces join at the edge crossings into one closed polygon on the
//! tetrahedron's boundary (a node pattern of one against three, or two against two, gives one
//! cycle). Each of its segments lies in one face, on one surface. With one surface all round,
//! the polygon is a triangle or a quadrilateral and is split as marching tetrahedra split it;
//! with two, the crease between them runs from one change point to the other and the polygon is
//! fanned from a point of the crease inside the tetrahedron; with three, the creases meet at a
//! corner inside it and the polygon is fanned from the corner.
//!
//! **Guaranteed** (for every accepted cell): every vertex lies in the closed tetrahedron, every
//! triangle inside it, and the triangulation is embedded: a fan from a point strictly inside a
//! convex body over a simple closed polygon on its boundary meets itself only along the fan's
//! edges (radial projection from the apex is one-to-one on the boundary). So triangles of
//! different tetrahedra meet only along the segments the two share on their common face, and
//! no two triangles cross. Every surface the tetrahedron's membership depends on has no zero
//! component hidden inside it (its derivative along one direction keeps one sign there), and its
//! Bernstein net is within the tolerance of flat; surfaces that bound nothing in the
//! tetrahedron keep one sign on every triangle. **Not guaranteed**, and refined instead: any of
//! these rules failing; at the floor the fallback triangulates what the crossings give,
//! counted in the run's statistics.

use super::bernstein::{flatness, sign_of_coefficients, TRIPLES};
use super::certify::Local;
use super::geom::{
    add, barycentric, centroid, cross, dot, lerp, norm, scale, solve3, sub, triangles_cross,
};
use super::mesher::{Cell, Mesher, Trace};
use super::traces::{GAP, NEWTON_ITERS, NEWTON_STEP};

/// A crossing closer than this fraction of its edge to a node moves the node (slivers).
pub(super) const NEAR_NODE: f64 = 0.06;

/// A node moved away from a surface is placed this far from it (fraction of the edge whose
/// crossing came too close, first order).
pub(super) const MOVE_TARGET: f64 = 0.25;

/// A node moved away from a crease that grazes its edge moves this fraction of its cell.
pub(super) const MOVE_STEP: f64 = 0.15;

/// Smallest barycentric coordinate of a corner: a corner is a point the cell does not choose,
/// so it is accepted closer to a face (its triangles there are thin, not degenerate).
pub(super) const CORNER_MARGIN: f64 = 1e-4;

/// Cells no larger than this many tolerances need no proof that a surface whose zero set meets
/// none of their edges meets nothing else of them either: such a component would lie inside the
/// cell, so below the tolerance.
pub(super) const HIDDEN_FEATURE: f64 = 1.0;

/// Smallest barycentric coordinate of a crease point used as an apex (a crease grazing
/// the tetrahedron's boundary): strictly inside it, far above
/// rounding.
pub(super) const APEX_MIN: f64 = 1e-6;

/// Where the flatness bound does not prove a cell within the tolerance, its triangles must be
/// within this fraction of it at their sample points (first-order distance): the margin covers
/// the deviation between sample points.
pub(super) const MEASURED_DEVIATION: f64 = 0.9;

/// What the flatness bound says of a surface in a cell.
enum Flat {
    /// The surface is not monotone there: refine.
    Fails,
    /// Every triangle on it is within the tolerance.
    Bounded,
    /// The bound does not decide: measure the triangles.
    Measure,
}

/// What processing a tetrahedron gave.
#[derive(Debug, Clone)]
pub(super) enum Outcome {
    /// Its triangles.
    Accept(Cell),
    /// No boundary inside after all (every feature below the tolerance): the nodes' membership.
    Empty(bool),
    /// The cell rules cannot place the surface: bisect.
    Refine,
    /// At the floor, the traces do not close into polygons, or two polygons' fans cross:
    /// refine below the floor (a few levels; beyond them the cell is left empty and the check
    /// reports what that breaks).
    Beyond,
    /// A feature of the surface grazes the partition next to node `node` (a crossing next to
    /// it, a crease next to one of its edges): move it by `step` along `dir`.
    Move {
        /// The node.
        node: u32,
        /// The direction (unit).
        dir: [f64; 3],
        /// How far.
        step: f64,
        /// Whether it is a crease grazing an edge of the node (the direction is then taken as
        /// it is), not a crossing next to it (then the position farthest from every surface
        /// near the node is sought).
        graze: bool,
    },
}

/// The faces of a tetrahedron, each ordered counter-clockwise seen from outside.
pub(super) fn outward_faces(v: [u32; 4], orient: i8) -> [[u32; 3]; 4] {
    let f = [
        [v[1], v[2], v[3]],
        [v[0], v[3], v[2]],
        [v[0], v[1], v[3]],
        [v[0], v[2], v[1]],
    ];
    if orient > 0 {
        f
    } else {
        f.map(|[a, b, c]| [a, c, b])
    }
}

/// A directed piece of the polygon on one face: vertices from the entry crossing to the exit
/// crossing, and the surface of each segment.
#[derive(Debug, Clone)]
struct Chain {
    points: Vec<u32>,
    labels: Vec<u16>,
}

impl Mesher<'_> {
    /// Builds tetrahedron `t`'s cell. With `strict` false (at the floor) nothing is refined:
    /// the crossings' parity and plain segments stand in where the rules fail (nodes are still
    /// moved away from crossings next to them).
    pub(super) fn build(&mut self, t: u32, local: &Local, strict: bool) -> Outcome {
        let tet = self.p.tets[t as usize].clone();
        let v = tet.v;
        let pos = self.p.pos(v);
        let m = v.map(|n| self.node_member(n, local));
        // Edges: at most two switches each (two only when the nodes agree: a sharp edge of the
        // workspace passing by), agreeing with the nodes.
        let mut any_switch = false;
        for i in 0..4 {
            for j in i + 1..4 {
                let (a, b) = (v[i].min(v[j]), v[i].max(v[j]));
                let e = self.edge(a, b, local);
                let (ma, mb) = (
                    m[if v[i] == a { i } else { j }],
                    m[if v[i] == a { j } else { i }],
                );
                any_switch |= !e.switches.is_empty();
                if e.end_mismatch {
                    if let Some(mv) = self.mismatch_move(a, b, ma, local) {
                        return mv;
                    }
                    if strict {
                        return Outcome::Refine;
                    }
                }
                let consistent = e.switches.len() <= 2 && (e.switches.len() % 2 == 1) == (ma != mb);
                if !consistent {
                    if strict {
                        return Outcome::Refine;
                    }
                    continue;
                }
                let len = norm(sub(self.p.q(b), self.p.q(a)));
                for sw in &e.switches {
                    let near = if sw.t < NEAR_NODE {
                        Some(a)
                    } else if sw.t > 1.0 - NEAR_NODE {
                        Some(b)
                    } else {
                        None
                    };
                    if let Some(n) = near {
                        if let Some(mv) = self.surface_move(n, sw.surfaces[0], len) {
                            return mv;
                        }
                    }
                }
                if let [s1, s2] = &e.switches[..] {
                    if s2.t - s1.t < NEAR_NODE {
                        // A sharp edge of the workspace grazing this edge: move the nearer end
                        // away from it.
                        let mid = (s1.t + s2.t) / 2.0;
                        let n = if mid < 0.5 { a } else { b };
                        let x = lerp(self.p.q(a), self.p.q(b), mid);
                        let (k, l) = (s1.surfaces[0], s2.surfaces[0]);
                        let g = if k != l {
                            self.away_from_crease(n, x, k, l)
                        } else {
                            None
                        };
                        match g {
                            Some(g) if self.p.may_move(g.node, MOVE_STEP * len) => {
                                return Outcome::Move {
                                    node: g.node,
                                    dir: g.dir,
                                    step: MOVE_STEP * len,
                                    graze: true,
                                }
                            }
                            _ => {
                                if let Some(mv) = self.surface_move(n, k, len) {
                                    return mv;
                                }
                            }
                        }
                    }
                }
            }
        }
        let faces = outward_faces(v, tet.orient);
        let mut traces = Vec::with_capacity(4);
        for f in faces {
            let tr = self.trace(f, local);
            if strict && !tr.resolved {
                if let Some(g) = tr.graze {
                    let len = size(&pos);
                    if self.p.may_move(g.node, MOVE_STEP * len) {
                        return Outcome::Move {
                            node: g.node,
                            dir: g.dir,
                            step: MOVE_STEP * len,
                            graze: true,
                        };
                    }
                }
                return Outcome::Refine;
            }
            traces.push(tr);
        }
        let Some(active) = (if strict {
            let edges = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
                .map(|(i, j)| self.edge(v[i].min(v[j]), v[i].max(v[j]), local));
            self.active_surfaces(&pos, &v, &edges, local)
        } else {
            Some(Vec::new())
        }) else {
            return Outcome::Refine;
        };
        if !any_switch {
            if strict && !active.is_empty() {
                return Outcome::Refine;
            }
            return Outcome::Empty(m[0]);
        }
        let mut measure: Vec<u16> = Vec::new();
        let Some(cycles) = self.polygons(&faces, &traces, local) else {
            if strict {
                return Outcome::Refine;
            }
            return Outcome::Beyond;
        };
        if strict {
            // Every surface active here must bound a polygon; every surface they lie on must
            // be monotone and flat to the tolerance in the cell.
            let mut on: Vec<u16> = cycles.iter().flat_map(|c| c.1.iter().copied()).collect();
            on.sort_unstable();
            on.dedup();
            if active.iter().any(|s| !on.contains(s)) {
                return Outcome::Refine;
            }
            // Gap points (sectors kept apart) lie on no surface: the bound does not cover the
            // triangles at them, so those are measured.
            let gap = cycles
                .iter()
                .any(|c| c.0.iter().any(|&p| self.points[p as usize].on.is_empty()));
            for &s in &on {
                match self.monotone_and_flat(&pos, s, local) {
                    Flat::Bounded if gap => measure.push(s),
                    Flat::Bounded => {}
                    Flat::Measure => measure.push(s),
                    Flat::Fails => {
                        return Outcome::Refine;
                    }
                }
            }
        }
        let mut cell = Cell::default();
        let mut corners = Vec::new();
        for (pts, labels) in &cycles {
            match self.triangulate(&pos, pts, labels, local, strict, &mut corners) {
                Some(c) => cell.tris.extend(c.tris),
                None if strict => {
                    return Outcome::Refine;
                }
                None => cell.tris.extend(self.free_fan(&pos, pts, labels).tris),
            }
        }
        if corners.iter().any(|c: &([f64; 3], bool)| c.1) {
            // A corner kept apart from another polygon's lies on no surface: measured.
            measure = cycles.iter().flat_map(|c| c.1.iter().copied()).collect();
            measure.sort_unstable();
            measure.dedup();
        }
        if strict && !measure.is_empty() && !self.close_enough(&cell, &measure) {
            return Outcome::Refine;
        }
        // Pieces of different polygons can cross; at the floor one polygon's fan can fold too
        // (it is not proved embedded there).
        if (cycles.len() > 1 || !strict) && self.pieces_cross(&cell) {
            return if strict {
                Outcome::Refine
            } else {
                Outcome::Beyond
            };
        }
        Outcome::Accept(cell)
    }

    /// Whether two triangles of a cell cross (exact; with the rules, only pieces of different
    /// polygons can; at the floor also one polygon's fan).
    fn pieces_cross(&self, cell: &Cell) -> bool {
        let mut ids: Vec<u32> = cell.tris.iter().flat_map(|t| t.0).collect();
        ids.sort_unstable();
        ids.dedup();
        let v: Vec<[f64; 3]> = ids.iter().map(|&i| self.points[i as usize].q).collect();
        let local = |p: u32| ids.binary_search(&p).unwrap_or(0) as u32;
        let tris: Vec<[u32; 3]> = cell.tris.iter().map(|t| t.0.map(local)).collect();
        for i in 0..tris.len() {
            for j in i + 1..tris.len() {
                if triangles_cross(&v, tris[i], tris[j]) {
                    return true;
                }
            }
        }
        false
    }

    /// A node within rounding of a surface (its membership and the edge's beside it differ):
    /// the move that takes it away, if it may still move.
    fn mismatch_move(&self, a: u32, b: u32, ma: bool, local: &Local) -> Option<Outcome> {
        let (qa, qb) = (self.p.q(a), self.p.q(b));
        let len = norm(sub(qb, qa));
        let near_a = self.member_at(local, lerp(qa, qb, 1e-9), self.p.common_faces(&[a, b])) != ma;
        let n = if near_a { a } else { b };
        let q = self.p.q(n);
        let surface = local.z.iter().copied().min_by(|&x, &y| {
            let d = |s: u16| {
                let (f, g) = self.s.polys[s as usize].grad(q);
                f.abs() / norm(g).max(f64::MIN_POSITIVE)
            };
            d(x).total_cmp(&d(y))
        })?;
        self.surface_move(n, surface, len)
    }

    /// The move of node `n` away from surface `s` to [`MOVE_TARGET`] of `len` (first order),
    /// if it may still move.
    fn surface_move(&self, n: u32, s: u16, len: f64) -> Option<Outcome> {
        let node = &self.p.nodes[n as usize];
        let (f, g) = self.s.polys[s as usize].grad(node.q);
        let gn = norm(g);
        if !(gn > 0.0) {
            return None;
        }
        let side = if f != 0.0 {
            f.signum()
        } else {
            self.sign_at(s, node.q, node.faces) as f64
        };
        let now = f.abs() / gn;
        let step = (MOVE_TARGET * len - now).max(0.05 * len);
        if !self.p.may_move(n, step) {
            return None;
        }
        Some(Outcome::Move {
            node: n,
            dir: scale(g, side / gn),
            step,
            graze: false,
        })
    }

    /// The surfaces that bound the workspace somewhere in the tetrahedron, as far as can be
    /// told: of the surfaces membership depends on, those whose sign flips membership at one
    /// of their roots on the tetrahedron's edges (with the other surfaces' signs there). A
    /// relevant surface with no root on any edge must be proved absent (one sign on every face
    /// and no zero component inside: a direction along which it is monotone); one with a root
    /// on a face's edges is accepted there, one without must keep one sign on that face (no
    /// loop hidden inside the face). `None` when a proof fails.
    fn active_surfaces(
        &self,
        pos: &[[f64; 3]; 4],
        v: &[u32; 4],
        edges: &[std::rc::Rc<super::mesher::EdgeResult>],
        local: &Local,
    ) -> Option<Vec<u16>> {
        let mut active = Vec::new();
        // The other surfaces' signs at an edge root (one buffer for every root).
        let mut signs: Vec<i8> = Vec::with_capacity(local.z.len());
        for &s in &local.relevant {
            let i = local.index(s)?;
            let b = &local.bernstein[i];
            let tensor = &self.s.tensors[s as usize];
            // Roots on the edges (the edges' own, computed once), and whether flipping s there
            // flips membership.
            let mut edge_roots = [false; 6];
            let mut is_active = false;
            for (n, (x, y)) in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
                .into_iter()
                .enumerate()
            {
                let (a, b) = (v[x].min(v[y]), v[x].max(v[y]));
                let (qa, qb) = (self.p.q(a), self.p.q(b));
                let faces = self.p.common_faces(&[a, b]);
                for &(r, _) in edges[n].roots.iter().filter(|r| r.1 == s) {
                    edge_roots[n] = true;
                    if !is_active {
                        let q = lerp(qa, qb, r);
                        // The other surfaces' signs there, once for both patterns.
                        signs.clear();
                        signs.extend(local.z.iter().enumerate().map(|(j, &f)| {
                            if f == s || !local.reads(j) {
                                0
                            } else {
                                self.sign_at(f, q, faces)
                            }
                        }));
                        let flip = |sg: i8| {
                            local.member(self.s, |j| if local.z[j] == s { sg } else { signs[j] })
                        };
                        is_active = flip(1) != flip(-1);
                    }
                }
            }
            if is_active {
                active.push(s);
            }
            // Faces: one sign, or a root on one of the face's edges.
            // A component hidden from the edges is within the cell; in a cell no larger than
            // [`HIDDEN_FEATURE`] tolerances it is below the tolerance itself.
            if size(pos) <= HIDDEN_FEATURE * self.tol {
                continue;
            }
            let face_edges = [[3, 4, 5], [1, 2, 5], [0, 2, 4], [0, 1, 3]];
            for (opp, fe) in face_edges.iter().enumerate() {
                if fe.iter().any(|&n| edge_roots[n]) {
                    continue;
                }
                // The face's ten coefficients (those without the opposite vertex).
                let mut fb = [0.0f64; 20];
                let mut k = 0;
                for (tr, &x) in TRIPLES.iter().zip(b) {
                    if !tr.contains(&opp) {
                        fb[k] = x;
                        k += 1;
                    }
                }
                if sign_of_coefficients(&fb[..k], tensor.error()) == 0 {
                    return None;
                }
            }
            if !edge_roots.iter().any(|&r| r) && !self.monotone(pos, s) {
                return None;
            }
        }
        Some(active)
    }

    /// Whether surface `s` is strictly monotone in the tetrahedron along its gradient at the
    /// centroid (its derivative's Bernstein coefficients all positive): then no component of
    /// its zero set is closed inside it. Returns the derivative's least coefficient too.
    fn monotone_bound(&self, pos: &[[f64; 3]; 4], s: u16) -> Option<f64> {
        let c = centroid(pos);
        let (_, g0) = self.s.polys[s as usize].grad(c);
        let gn = norm(g0);
        if !(gn > 0.0) {
            return None;
        }
        let (d, err) = self.s.tensors[s as usize].derivative(pos, scale(g0, 1.0 / gn));
        let gmin = d.iter().fold(f64::INFINITY, |m, &x| m.min(x));
        (gmin > 2.0 * err).then_some(gmin)
    }

    fn monotone(&self, pos: &[[f64; 3]; 4], s: u16) -> bool {
        self.monotone_bound(pos, s).is_some()
    }

    /// Whether surface `s` is monotone in the tetrahedron (else the cell fails) and whether its
    /// Bernstein net is within the tolerance of flat: every triangle with its vertices on `s`
    /// is then within the tolerance of it (first order: the cubic is within `flatness` of the
    /// linear interpolant of its vertex values, which is within `flatness` of zero on such a
    /// triangle, and the gradient is at least the monotonicity bound). Where the bound does not
    /// prove it, the triangles are measured instead.
    fn monotone_and_flat(&self, pos: &[[f64; 3]; 4], s: u16, local: &Local) -> Flat {
        let Some(gmin) = self.monotone_bound(pos, s) else {
            return Flat::Fails;
        };
        let b = match local.index(s) {
            Some(i) => local.bernstein[i],
            None => self.s.tensors[s as usize].cubic(pos),
        };
        if 2.0 * flatness(&b) <= self.tol * gmin {
            Flat::Bounded
        } else {
            Flat::Measure
        }
    }

    /// Whether every triangle of `cell` on one of the surfaces `on` is within
    /// [`MEASURED_DEVIATION`] of the tolerance from it at seven points (centroid, edge
    /// midpoints, and the points halfway from the centroid to each vertex).
    fn close_enough(&self, cell: &Cell, on: &[u16]) -> bool {
        let limit = MEASURED_DEVIATION * self.tol;
        const W: [[f64; 3]; 7] = [
            [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0],
            [0.5, 0.5, 0.0],
            [0.0, 0.5, 0.5],
            [0.5, 0.0, 0.5],
            [2.0 / 3.0, 1.0 / 6.0, 1.0 / 6.0],
            [1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0],
            [1.0 / 6.0, 1.0 / 6.0, 2.0 / 3.0],
        ];
        cell.tris
            .iter()
            .filter(|(_, s)| on.contains(s))
            .all(|(t, s)| {
                let p = t.map(|i| self.points[i as usize].q);
                W.iter().all(|w| {
                    let x = [0, 1, 2].map(|k| w[0] * p[0][k] + w[1] * p[1][k] + w[2] * p[2][k]);
                    self.deviation(*s, x) <= limit
                })
            })
    }

    /// The polygons of the face traces on the tetrahedron's boundary (usually one; two when
    /// the patches of a sharp edge passing by cross the tetrahedron apart): each its vertices
    /// in order (seen from outside the workspace, counter-clockwise) and the surface of each
    /// segment from a vertex to the next.
    fn polygons(
        &mut self,
        faces: &[[u32; 3]; 4],
        traces: &[std::rc::Rc<Trace>],
        local: &Local,
    ) -> Option<Vec<(Vec<u32>, Vec<u16>)>> {
        let mut chains: Vec<Chain> = Vec::new();
        for (fi, f) in faces.iter().enumerate() {
            let walk = self.walk(f, local)?;
            if walk.is_empty() {
                continue;
            }
            let entry = |p: u32| walk.iter().find(|w| w.0 == p).map(|w| w.1);
            for arc in &traces[fi].arcs {
                let first_is_entry = entry(arc.ends[0])?;
                if entry(arc.ends[1])? == first_is_entry {
                    return None;
                }
                let mut points = vec![arc.ends[0]];
                points.extend_from_slice(&arc.mid);
                points.push(arc.ends[1]);
                let mut labels = arc.labels.clone();
                if !first_is_entry {
                    points.reverse();
                    labels.reverse();
                }
                chains.push(Chain { points, labels });
            }
        }
        if chains.is_empty() {
            return None;
        }
        let mut used = vec![false; chains.len()];
        let mut cycles = Vec::new();
        while let Some(first) = used.iter().position(|&u| !u) {
            let (mut pts, mut labels) = (Vec::new(), Vec::new());
            let start = chains[first].points[0];
            let mut cur = first;
            loop {
                if used[cur] {
                    return None;
                }
                used[cur] = true;
                let c = &chains[cur];
                pts.extend_from_slice(&c.points[..c.points.len() - 1]);
                labels.extend_from_slice(&c.labels);
                let end = *c.points.last()?;
                if end == start {
                    break;
                }
                cur = chains.iter().position(|d| d.points[0] == end)?;
            }
            if pts.len() < 3 {
                return None;
            }
            cycles.push((pts, labels));
        }
        Some(cycles)
    }

    /// The crossings on outward face `f` in order walking its edges (counter-clockwise seen
    /// from outside), each with whether membership turns on there (an entry). At the floor an
    /// edge with more switches than its nodes allow uses its middle one (or none, by parity).
    pub(super) fn walk(&mut self, f: &[u32; 3], local: &Local) -> Option<Vec<(u32, bool)>> {
        let mut inside = self.known_member(f[0])?;
        let mut out = Vec::new();
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            let e = self.edge(a.min(b), a.max(b), local);
            let (ma, mb) = (self.known_member(a)?, self.known_member(b)?);
            let n = e.switches.len();
            let mut sw: Vec<u32> = if n <= 2 && (n % 2 == 1) == (ma != mb) {
                e.switches.iter().map(|s| s.point).collect()
            } else if ma != mb {
                vec![e.switches.get(n / 2)?.point]
            } else {
                Vec::new()
            };
            if a > b {
                sw.reverse();
            }
            for p in sw {
                inside = !inside;
                out.push((p, inside));
            }
        }
        Some(out)
    }

    /// The fan of the polygon: marching tetrahedra's split for one surface, from a crease point
    /// for two, from the corner for three or more (each once), two crease points for K, L, M, L.
    ///
    /// `corners` are the corners the cell's other polygons were fanned from (and whether each
    /// was kept apart): where two polygons meet at one corner (two cones of the workspace
    /// touching at their common apex, as where four cables' columns have rank three), the
    /// later one is fanned from a point [`GAP`] of the tolerance inside its own cone instead,
    /// on no surface, so that the mesh stays a manifold.
    fn triangulate(
        &mut self,
        pos: &[[f64; 3]; 4],
        pts: &[u32],
        labels: &[u16],
        local: &Local,
        strict: bool,
        corners: &mut Vec<([f64; 3], bool)>,
    ) -> Option<Cell> {
        let n = pts.len();
        let changes: Vec<usize> = (0..n)
            .filter(|&i| labels[(i + n - 1) % n] != labels[i])
            .collect();
        let q = |i: usize, this: &Self| this.points[pts[i % n] as usize].q;
        match changes.len() {
            0 if n == 3 => Some(Cell {
                tris: vec![([pts[0], pts[1], pts[2]], labels[0])],
            }),
            0 if n == 4 => {
                let s = labels[0];
                let dev = |a: usize, b: usize, this: &Self| {
                    this.deviation(s, lerp(q(a, this), q(b, this), 0.5))
                };
                let tris = if dev(0, 2, self) <= dev(1, 3, self) {
                    vec![([pts[0], pts[1], pts[2]], s), ([pts[0], pts[2], pts[3]], s)]
                } else {
                    vec![([pts[1], pts[2], pts[3]], s), ([pts[1], pts[3], pts[0]], s)]
                };
                Some(Cell { tris })
            }
            2 => {
                let (i1, i2) = (changes[0], changes[1]);
                let (k, l) = (labels[i1], labels[i2]);
                let (x1, x2) = (q(i1, self), q(i2, self));
                let gap = |i: usize, this: &Self| this.points[pts[i % n] as usize].on.is_empty();
                if gap(i1, self) && gap(i2, self) {
                    // A sector kept apart from another one it touches (the faces' gap
                    // points): fanned from the middle of its two gap points.
                    let apex = lerp(x1, x2, 0.5);
                    let depth = barycentric(*pos, apex)
                        .iter()
                        .fold(f64::INFINITY, |m, &b| m.min(b));
                    if !(depth >= APEX_MIN) {
                        return None;
                    }
                    let a = self.point(apex, Vec::new(), 0);
                    return Some(fan(a, pts, labels));
                }
                // Points of each patch: the vertices of its run.
                let run = |a: usize, b: usize, this: &Self| {
                    let mut pts = Vec::new();
                    let mut i = a;
                    loop {
                        pts.push(q(i, this));
                        if i % n == b % n {
                            break;
                        }
                        i += 1;
                    }
                    centroid(&pts)
                };
                let hints = [
                    run(i1, i2 + n * (i2 < i1) as usize, self),
                    run(i2, i1 + n * (i1 < i2) as usize, self),
                ];
                let apex = self.crease_apex(pos, k, l, x1, x2, hints, local)?;
                if strict && !self.crease_edges_close(apex, &[x1, x2], &[[k, l], [k, l]]) {
                    return None;
                }
                let a = self.point(apex, vec![k, l], 0);
                Some(fan(a, pts, labels))
            }
            c if c >= 3 && all_different(changes.iter().map(|&i| labels[i])) => {
                // A corner of three patches, or of more where as many surfaces meet in one
                // point (four cables' columns of rank three make six minors vanish there, an
                // isolated point of any 8-cable robot).
                let on: Vec<u16> = changes.iter().map(|&i| labels[i]).collect();
                let xs: Vec<[f64; 3]> = changes.iter().map(|&i| q(i, self)).collect();
                let corner = self.corner(pos, &on, centroid(&xs), local)?;
                if strict {
                    let pairs: Vec<[u16; 2]> = changes
                        .iter()
                        .map(|&i| [labels[(i + n - 1) % n], labels[i]])
                        .collect();
                    if !self.crease_edges_close(corner, &xs, &pairs) {
                        return None;
                    }
                }
                let shared = corners
                    .iter()
                    .any(|c| norm(sub(c.0, corner)) <= GAP * self.tol);
                if shared {
                    // Into this polygon's own cone, towards the middle of its vertices.
                    let all: Vec<[f64; 3]> = (0..n).map(|i| q(i, self)).collect();
                    let d = sub(centroid(&all), corner);
                    let dn = norm(d);
                    if !(dn > 0.0) {
                        return None;
                    }
                    let x = add(corner, scale(d, (GAP * self.tol).min(0.5 * dn) / dn));
                    let depth = barycentric(*pos, x)
                        .iter()
                        .fold(f64::INFINITY, |m, &b| m.min(b));
                    if !(depth >= APEX_MIN) {
                        return None;
                    }
                    corners.push((x, true));
                    let a = self.point(x, Vec::new(), 0);
                    return Some(fan(a, pts, labels));
                }
                corners.push((corner, false));
                let a = self.point(corner, on, 0);
                Some(fan(a, pts, labels))
            }
            4 => self.two_creases(pos, pts, labels, &changes, local, strict),
            _ => None,
        }
    }

    /// Four patches in a row K, L, M, L (K ≠ M): two creases cross the tetrahedron, K∩L from
    /// the first change to the second and L∩M from the third to the fourth, with the L patch a
    /// band between them. K is fanned from a point A of its crease, M from a point B of its
    /// own; the band from A over its first run and from B over its second, joined by the two
    /// triangles on A B. The cell is then tested for crossings exactly (a band is not a fan).
    fn two_creases(
        &mut self,
        pos: &[[f64; 3]; 4],
        pts: &[u32],
        labels: &[u16],
        changes: &[usize],
        local: &Local,
        strict: bool,
    ) -> Option<Cell> {
        let n = pts.len();
        // Rotate so that the run starting at changes[0] is K and the twice-seen label is L.
        let run = |j: usize| labels[changes[j]];
        let start =
            (0..4).find(|&j| run((j + 1) % 4) == run((j + 3) % 4) && run(j) != run((j + 2) % 4))?;
        let c: Vec<usize> = (0..4).map(|j| changes[(start + j) % 4]).collect();
        let (k, l, m) = (labels[c[0]], labels[c[1]], labels[c[2]]);
        let q = |i: usize, this: &Self| this.points[pts[i % n] as usize].q;
        // The vertices of the run from change c[a] to change c[b] (inclusive).
        let run_points = |a: usize, b: usize, this: &Self| -> Vec<[f64; 3]> {
            let mut out = Vec::new();
            let mut i = c[a];
            loop {
                out.push(q(i, this));
                if i % n == c[b] % n {
                    break;
                }
                i += 1;
            }
            out
        };
        let (x0, x1, x2, x3) = (q(c[0], self), q(c[1], self), q(c[2], self), q(c[3], self));
        let hk = centroid(&run_points(0, 1, self));
        let hl = centroid(&run_points(1, 2, self));
        let hm = centroid(&run_points(2, 3, self));
        let a = self.crease_apex(pos, k, l, x0, x1, [hk, hl], local)?;
        let b = self.crease_apex(pos, l, m, x2, x3, [hl, hm], local)?;
        if strict
            && !(self.crease_edges_close(a, &[x0, x1], &[[k, l], [k, l]])
                && self.crease_edges_close(b, &[x2, x3], &[[l, m], [l, m]]))
        {
            return None;
        }
        let (pa, pb) = (self.point(a, vec![k, l], 0), self.point(b, vec![l, m], 0));
        let mut tris = Vec::with_capacity(n + 2);
        // Segment i runs from pts[i] to pts[i + 1] with labels[i].
        let mut i = c[0];
        while i % n != c[2] % n {
            // K run (c0 → c1) and first L run (c1 → c2): from A.
            tris.push(([pa, pts[i % n], pts[(i + 1) % n]], labels[i % n]));
            i += 1;
        }
        tris.push(([pa, pts[c[2] % n], pb], l));
        while i % n != c[0] % n {
            // M run (c2 → c3) and second L run (c3 → c0): from B.
            tris.push(([pb, pts[i % n], pts[(i + 1) % n]], labels[i % n]));
            i += 1;
        }
        tris.push(([pb, pts[c[0] % n], pa], l));
        let cell = Cell { tris };
        if self.pieces_cross(&cell) {
            return None;
        }
        Some(cell)
    }

    /// A point of the crease of `k` and `l` strictly inside the tetrahedron, where the boundary
    /// turns: Newton's method on the two surfaces and a plane across the chord `x1 x2`.
    /// `hints` are points of the two patches (the centroids of their runs).
    #[allow(clippy::too_many_arguments)]
    fn crease_apex(
        &self,
        pos: &[[f64; 3]; 4],
        k: u16,
        l: u16,
        x1: [f64; 3],
        x2: [f64; 3],
        hints: [[f64; 3]; 2],
        local: &Local,
    ) -> Option<[f64; 3]> {
        let d = sub(x2, x1);
        let dn = norm(d);
        if !(dn > 0.0) {
            return None;
        }
        let n = scale(d, 1.0 / dn);
        // Of the crease's points across the chord, the one deepest inside the tetrahedron.
        let mut best: Option<([f64; 3], f64)> = None;
        for s in [0.5, 0.35, 0.65, 0.2, 0.8] {
            let o = lerp(x1, x2, s);
            let plane = |x: [f64; 3]| (dot(n, sub(x, o)), n);
            if let Some(x) = self.newton3(&[k, l], Some(&plane), o) {
                let depth = barycentric(*pos, x)
                    .iter()
                    .fold(f64::INFINITY, |m, &b| m.min(b));
                if !(depth >= APEX_MIN) || best.is_some_and(|b| b.1 >= depth) {
                    continue;
                }
                let (_, gk) = self.s.polys[k as usize].grad(x);
                let (_, gl) = self.s.polys[l as usize].grad(x);
                let along = cross(gk, gl);
                if self.crease_turns(x, k, l, along, hints, size(pos), local, 0) {
                    best = Some((x, depth));
                }
            }
        }
        // Deep enough if possible; a crease grazing the tetrahedron's boundary still gives a
        // point strictly inside it (its triangles are thin, not degenerate).
        best.map(|b| b.0)
    }

    /// The corner of the surfaces `on` (three or more) strictly inside the tetrahedron, where
    /// the boundary turns: Newton's method on three of them (each three in turn, for more),
    /// the others vanishing there to rounding.
    fn corner(
        &self,
        pos: &[[f64; 3]; 4],
        on: &[u16],
        start: [f64; 3],
        local: &Local,
    ) -> Option<[f64; 3]> {
        let mut triples = Vec::new();
        for i in 0..on.len() {
            for j in i + 1..on.len() {
                for k in j + 1..on.len() {
                    triples.push([on[i], on[j], on[k]]);
                }
            }
        }
        for s in [start, centroid(pos)] {
            for triple in &triples {
                let Some(x) = self.newton3(triple, None, s) else {
                    continue;
                };
                if on.len() > 3 && !self.on_surfaces(x, on) {
                    continue;
                }
                let depth = barycentric(*pos, x)
                    .iter()
                    .fold(f64::INFINITY, |m, &b| m.min(b));
                if depth >= CORNER_MARGIN && self.corner_turns(x, on, size(pos), local) {
                    return Some(x);
                }
            }
        }
        None
    }

    /// Newton's method on surfaces `on` (three, or two and `plane`) from `x`.
    #[allow(clippy::type_complexity)]
    fn newton3(
        &self,
        on: &[u16],
        plane: Option<&dyn Fn([f64; 3]) -> (f64, [f64; 3])>,
        mut x: [f64; 3],
    ) -> Option<[f64; 3]> {
        for _ in 0..NEWTON_ITERS {
            let mut j = [[0.0; 3]; 3];
            let mut r = [0.0; 3];
            for (row, &s) in on.iter().enumerate().take(3) {
                let (f, g) = self.s.polys[s as usize].grad(x);
                j[row] = g;
                r[row] = -f;
            }
            if on.len() == 2 {
                let (f, g) = plane?(x);
                j[2] = g;
                r[2] = -f;
            }
            let at_rounding = on
                .iter()
                .zip(&r)
                .all(|(&s, &v)| v.abs() <= self.s.tensors[s as usize].error())
                && (on.len() == 3 || r[2].abs() <= 1e-15);
            let step = solve3(j, r)?;
            x = [0, 1, 2].map(|k| x[k] + step[k]);
            if !(x.iter().all(|c| c.abs() < 4.0)) {
                return None;
            }
            if norm(step) <= NEWTON_STEP || at_rounding {
                return self.on_surfaces(x, on).then_some(x);
            }
        }
        None
    }

    /// Whether each crease edge from `apex` to `ends[i]` stays within the tolerance of the
    /// crease of `pairs[i]` at its midpoint (a Gauss-Newton step onto the two surfaces).
    fn crease_edges_close(&self, apex: [f64; 3], ends: &[[f64; 3]], pairs: &[[u16; 2]]) -> bool {
        ends.iter().zip(pairs).all(|(&e, &[k, l])| {
            let mid = lerp(apex, e, 0.5);
            let (fk, gk) = self.s.polys[k as usize].grad(mid);
            let (fl, gl) = self.s.polys[l as usize].grad(mid);
            // Minimum-norm δ with J δ = −r, J = [gk; gl]: δ = Jᵀ (J Jᵀ)⁻¹ (−r).
            let (a, b, c) = (dot(gk, gk), dot(gk, gl), dot(gl, gl));
            let det = a * c - b * b;
            if !(det > 1e-24 * a * c) {
                return false;
            }
            let y = [(-fk * c + fl * b) / det, (fk * b - fl * a) / det];
            let delta = [0, 1, 2].map(|i| gk[i] * y[0] + gl[i] * y[1]);
            norm(delta) <= self.tol
        })
    }

    /// The first-order distance from `x` to surface `s` (normalized).
    pub(super) fn deviation(&self, s: u16, x: [f64; 3]) -> f64 {
        self.s.deviation(s, x)
    }

    /// At the floor: the polygon fanned from a point just inside it (on no surface), when the
    /// cell rules could not place an apex.
    fn free_fan(&mut self, pos: &[[f64; 3]; 4], pts: &[u32], labels: &[u16]) -> Cell {
        let q: Vec<[f64; 3]> = pts.iter().map(|&p| self.points[p as usize].q).collect();
        let c = centroid(&q);
        let tc = centroid(pos);
        let x = [0, 1, 2].map(|k| 0.9 * c[k] + 0.1 * tc[k]);
        let a = self.point(x, Vec::new(), 0);
        self.counters.fallbacks += 1;
        fan(a, pts, labels)
    }
}

/// The longest edge of a tetrahedron.
fn size(pos: &[[f64; 3]; 4]) -> f64 {
    let mut m = 0.0f64;
    for i in 0..4 {
        for j in i + 1..4 {
            m = m.max(norm(sub(pos[i], pos[j])));
        }
    }
    m
}

/// Whether no two of the labels are equal.
fn all_different(labels: impl Iterator<Item = u16>) -> bool {
    let v: Vec<u16> = labels.collect();
    (0..v.len()).all(|i| !v[i + 1..].contains(&v[i]))
}

/// The fan from `apex` over the polygon `pts`.
fn fan(apex: u32, pts: &[u32], labels: &[u16]) -> Cell {
    let n = pts.len();
    Cell {
        tris: (0..n)
            .map(|i| ([apex, pts[i], pts[(i + 1) % n]], labels[i]))
            .collect(),
    }
}
