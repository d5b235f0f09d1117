//! Face traces: the workspace's boundary on one face of the partition, from the crossings on
//! its edges, with the crease point where it passes from one surface to another.
//!
//! A face whose nodes differ has exactly two crossings (each edge at most one, or the face is
//! unresolved). When both lie on a common surface the trace is one arc of it; otherwise it
//! turns at a crease point where the two surfaces meet on the face, found by Newton's method
//! on `{Δ_K = Δ_L = 0}` in the face's plane.
//!
//! An edge may be crossed twice when its nodes agree: the boundary then enters the face across
//! the edge and leaves it across the same edge, turning at a crease inside the face (a sharp
//! edge of the workspace passing by the edge).
//!
//! Four crossings on two surfaces, `K, L, K, L` around the face, whose curves cross inside it
//! are two sectors of the workspace touching at the crossing: a curve where the workspace
//! meets itself (for a sub-robot of `n + 1` cables, where all its minors vanish: the null vector
//! changes sign as a whole across each surface through the curve, so opposite sectors are both
//! inside). The mesh keeps the sectors apart: each sector's arc turns at a gap point on its
//! bisector, [`GAP`] of the tolerance from the crossing or less (on no surface; the cells
//! measure their triangles' deviation there), and a tetrahedron the curve crosses fans each
//! sector from the middle of its two gap points.
//!
//! **Guaranteed**: a crease point is used only when it lies strictly inside the face (every
//! barycentric coordinate at least [`CREASE_NEAR`]), on both surfaces to rounding, and when
//! the boundary really turns there from one surface to the other (on a small circle around it
//! in the face, membership changes exactly twice, once across each surface); two sectors are
//! kept apart only when membership on such a circle alternates four times, across `K` and `L`
//! in turn, and each gap point lies strictly inside the face, inside the workspace and on its
//! sector's side of both surfaces; else the face is unresolved and its tetrahedra are refined.
//! The arcs of one face never meet each other (exact tests in its plane; at the floor, crease
//! points that would make them cross are given up for plain chords). Both tetrahedra of a face
//! use the same trace. **Not guaranteed**: that the trace has only one crease (a wiggle of a
//! third surface along it is caught by the tetrahedron's rules, not here).

use super::bernstein::sign_of_coefficients;
use super::certify::Local;
use super::geom::{add, dot, lerp, norm, scale, segments_meet_in_plane, solve2, sub};
use super::mesher::{Arc, Graze, Mesher, Trace};
use super::partition::face_key;
use std::rc::Rc;

/// Smallest barycentric coordinate of an accepted crease point: closer to one of the face's
/// edges, the crease grazes that edge (triangles there would be needles, vertices on the faces
/// around the edge crowd together) and a node of the edge is moved away from it instead.
pub(super) const CREASE_NEAR: f64 = 0.01;

/// Smallest barycentric coordinate of a crease point used where the grazing edge's nodes cannot
/// move: strictly inside the face, far above rounding.
const CREASE_MIN: f64 = 1e-6;

/// How far into the face the floor's arc between two crossings on one edge bulges: this
/// fraction of the way from their midpoint to the face's third node (less where other arcs
/// pass nearer).
const BULGE: f64 = 0.1;

/// How far from the point where two sectors of the workspace touch (a curve where it meets
/// itself) each sector's arc turns, as a fraction of the tolerance: the sectors are kept apart
/// by about twice this, so the mesh stays a manifold within the tolerance. The cells keep two
/// cones that touch at one corner apart by as much.
pub(super) const GAP: f64 = 0.25;

/// Most halvings of [`GAP`] where a sector is narrow or curved (down to a 64th of the
/// tolerance, still far above the vertex separation the check requires).
const GAP_HALVINGS: u32 = 5;

/// Most halvings of [`BULGE`] to keep such an arc clear of the face's other arcs.
const BULGE_HALVINGS: usize = 40;

/// Newton iterations for crease points.
pub(super) const NEWTON_ITERS: usize = 40;

/// Newton's method has converged when a step is below this (normalized: the box spans about
/// 2) or the residuals are within the surfaces' rounding: quadratic convergence makes the next
/// step rounding.
pub(super) const NEWTON_STEP: f64 = 1e-14;

/// A point counts as on a surface when its first-order distance is below this (normalized;
/// Newton's method reaches about 1e-16).
pub(super) const ON_SURFACE: f64 = 1e-12;

impl Mesher<'_> {
    /// The trace on face `f` (any order), computed once with `local` (the table of a
    /// tetrahedron at the face).
    pub(super) fn trace(&mut self, f: [u32; 3], local: &Local) -> Rc<Trace> {
        let key = face_key(f);
        let gens = self.generations(key);
        if let Some((g, t)) = self.faces.get(&key) {
            if *g == gens {
                return t.clone();
            }
        }
        let t = self.compute_trace(key, local);
        // Most faces are crossed by nothing: they share one empty trace.
        let t = if t.arcs.is_empty() && t.resolved && t.graze.is_none() {
            self.empty_trace.clone()
        } else {
            Rc::new(t)
        };
        self.faces.insert(key, (gens, t.clone()));
        t
    }

    fn compute_trace(&mut self, f: [u32; 3], local: &Local) -> Trace {
        let [a, b, c] = f;
        // The crossings in order around the face (a → b → c → a): point, surfaces, edge. An
        // edge crossed more often than its nodes allow keeps its middle crossing, or none, by
        // parity (as every user of the edge does).
        let mut ends: Vec<(u32, Vec<u16>, usize)> = Vec::with_capacity(4);
        let mut consistent = true;
        for (i, (x, y)) in [(a, b), (b, c), (c, a)].into_iter().enumerate() {
            let e = self.edge(x.min(y), x.max(y), local);
            let (mx, my) = (self.node_member(x, local), self.node_member(y, local));
            let n = e.switches.len();
            let ok = !e.end_mismatch && n <= 2 && (n % 2 == 1) == (mx != my);
            consistent &= ok;
            let mut sw: Vec<_> = if n <= 2 && (n % 2 == 1) == (mx != my) {
                e.switches.iter().collect()
            } else if mx != my {
                e.switches.get(n / 2).into_iter().collect()
            } else {
                Vec::new()
            };
            if x > y {
                sw.reverse();
            }
            for s in sw {
                ends.push((s.point, s.surfaces.clone(), i));
            }
        }
        let mut graze = None;
        let resolved = if !consistent {
            None
        } else {
            match ends.len() {
                0 => Some(Vec::new()),
                2 => match self.arc(f, &ends[0], &ends[1], local) {
                    Ok(a) => Some(vec![a]),
                    Err(g) => {
                        graze = g;
                        None
                    }
                },
                4 => {
                    // Two arcs, each on one surface: the pairing of neighbours around the face
                    // whose pairs share a surface (the other pairing would cross).
                    let pair = |i: usize, j: usize| -> Option<Arc> {
                        let (p, q) = (&ends[i], &ends[j]);
                        let label = *p.1.iter().filter(|s| q.1.contains(s)).min()?;
                        (p.2 != q.2).then(|| Arc {
                            ends: [p.0, q.0],
                            mid: Vec::new(),
                            labels: vec![label],
                        })
                    };
                    match (pair(0, 1).zip(pair(2, 3)), pair(3, 0).zip(pair(1, 2))) {
                        (Some((x, y)), None) | (None, Some((x, y))) => Some(vec![x, y]),
                        (Some(_), Some(_)) => None,
                        (None, None) => {
                            // A pair turning at a crease: the pairing whose two arcs are found.
                            let mut found = None;
                            for (a, b, c, d) in [(0, 1, 2, 3), (3, 0, 1, 2)] {
                                let first = self.arc(f, &ends[a], &ends[b], local);
                                let second = self.arc(f, &ends[c], &ends[d], local);
                                if let (Ok(x), Ok(y)) = (first, second) {
                                    let arcs = vec![x, y];
                                    if !self.arcs_meet(f, &arcs) {
                                        found = Some(arcs);
                                        break;
                                    }
                                }
                            }
                            found.or_else(|| self.bowtie(f, &ends, local))
                        }
                    }
                }
                _ => None,
            }
        };
        match resolved {
            Some(arcs) => Trace {
                arcs,
                resolved: true,
                graze: None,
            },
            None => Trace {
                arcs: self.fallback_arcs(f, &ends, local),
                resolved: false,
                graze,
            },
        }
    }

    /// Two sectors of the workspace touching at one point of face `f` (four crossings, on
    /// surfaces `K, L, K, L` around the face, and `K` and `L` crossing at `X` inside it): a
    /// curve where the workspace meets itself, as where every minor of a sub-robot of `n + 1`
    /// cables vanishes (the columns' rank drops by two) and its null vector changes sign as a
    /// whole across each of the surfaces through it. The two sectors are kept apart: each
    /// arc turns at a gap point [`GAP`] of the tolerance from `X` along its sector's bisector
    /// (on no surface), so the mesh stays a manifold; the turn at `X` is verified as
    /// [`crease_turns`](Self::crease_turns) verifies one (probes around `X` alternate
    /// inside, outside across `K` and `L` in turn). `None` when any of this fails.
    fn bowtie(
        &mut self,
        f: [u32; 3],
        ends: &[(u32, Vec<u16>, usize)],
        local: &Local,
    ) -> Option<Vec<Arc>> {
        // Membership just after each crossing, walking the face: the inside sectors follow
        // crossings j0 and j0 + 2.
        let start_in = self.node_member(f[0], local);
        let j0 = if start_in { 1 } else { 0 };
        let e = |j: usize| &ends[j % 4];
        let (k, l) = e(j0).1.iter().find_map(|&k| {
            e(j0 + 1)
                .1
                .iter()
                .find(|&&l| l != k && e(j0 + 2).1.contains(&k) && e(j0 + 3).1.contains(&l))
                .map(|&l| (k, l))
        })?;
        let v = f.map(|n| self.p.q(n));
        let (e1, e2) = (sub(v[1], v[0]), sub(v[2], v[0]));
        let at = |uv: [f64; 2]| add(v[0], add(scale(e1, uv[0]), scale(e2, uv[1])));
        let newton = |start: [f64; 2]| self.newton_on_face(k, l, &v, start);
        let uv = [
            [1.0 / 3.0, 1.0 / 3.0],
            [0.25, 0.25],
            [0.5, 0.25],
            [0.25, 0.5],
        ]
        .into_iter()
        .filter_map(newton)
        .find(|uv| {
            let bary = [1.0 - uv[0] - uv[1], uv[0], uv[1]];
            bary.iter().all(|&b| b >= CREASE_NEAR) && self.on_surfaces(at(*uv), &[k, l])
        })?;
        let x = at(uv);
        let n = super::geom::cross(e1, e2);
        let nn = norm(n);
        if !(nn > 0.0) {
            return None;
        }
        let n = scale(n, 1.0 / nn);
        // The surface of crossing j (K after an entry into an inside sector, L after it).
        let surface = |j: usize| if j % 2 == j0 % 2 { k } else { l };
        // The four rays from X, each along its crossing's surface towards the crossing.
        let rays: Vec<[f64; 3]> = (0..4)
            .map(|j| {
                let (_, g) = self.s.polys[surface(j) as usize].grad(x);
                let t = super::geom::cross(n, g);
                let tn = norm(t);
                let t = scale(t, 1.0 / tn);
                let to = sub(self.points[ends[j].0 as usize].q, x);
                if dot(t, to) >= 0.0 {
                    t
                } else {
                    scale(t, -1.0)
                }
            })
            .collect();
        if rays.iter().flatten().any(|c| !c.is_finite()) {
            return None;
        }
        // Opposite rays on one line, and the four in the crossings' order around the face
        // (counter-clockwise about the face's normal, as the crossings are).
        let angle = |a: [f64; 3], b: [f64; 3]| dot(super::geom::cross(a, b), n).atan2(dot(a, b));
        let turns: Vec<f64> = (0..4).map(|j| angle(rays[j], rays[(j + 1) % 4])).collect();
        if turns.iter().any(|&t| !(t > MIN_CREASE_ANGLE)) {
            return None;
        }
        let size = norm(e1).max(norm(e2));
        let r = PROBE * size;
        let faces = self.p.common_faces(&f);
        let bisector = |j: usize| {
            let b = add(rays[j], rays[(j + 1) % 4]);
            scale(b, 1.0 / norm(b))
        };
        let probe = |j: usize, d: f64| add(x, scale(bisector(j), d));
        for j in 0..4 {
            let inside = (j + 4 - j0) % 2 == 0;
            if self.member_at(local, probe(j, r), faces) != inside {
                return None;
            }
            // Across ray j + 1 only its own surface changes sign.
            let (own, other) = (surface(j + 1), surface(j));
            let (p, q) = (probe(j, r), probe((j + 1) % 4, r));
            if self.sign_at(own, p, faces) == self.sign_at(own, q, faces)
                || self.sign_at(other, p, faces) != self.sign_at(other, q, faces)
            {
                return None;
            }
        }
        // The gap points, inside their sectors and strictly inside the face: GAP of the
        // tolerance from X, or less where the sector is narrow or curved.
        let mut arcs = Vec::with_capacity(2);
        for j in [j0, j0 + 2] {
            let fits = |g: [f64; 3]| {
                let b = to_uv(&v, g);
                let bary = [1.0 - b[0] - b[1], b[0], b[1]];
                bary.iter().all(|&c| c >= CREASE_MIN)
                    && self.member_at(local, g, faces)
                    && self.sign_at(k, g, faces) == self.sign_at(k, probe(j, r), faces)
                    && self.sign_at(l, g, faces) == self.sign_at(l, probe(j, r), faces)
            };
            let g = (0..GAP_HALVINGS)
                .map(|h| probe(j, GAP * self.tol / f64::from(1u32 << h)))
                .find(|&g| fits(g))?;
            let gp = self.point(g, Vec::new(), faces);
            let (a, b) = (e(j), e(j + 1));
            arcs.push(Arc {
                ends: [a.0, b.0],
                mid: vec![gp],
                labels: vec![surface(j), surface(j + 1)],
            });
        }
        (!self.arcs_meet(f, &arcs)).then_some(arcs)
    }

    /// The floor's arcs for a face the rules cannot resolve: neighbouring crossings paired
    /// around the face (the first with the second, the third with the fourth, …), each pair
    /// joined at a crease point where one is found, else by a plain segment, or, when both lie
    /// on one edge, through a point just inside the face (on no surface).
    ///
    /// **Guaranteed**: the arcs do not meet each other (exact orientation tests in the face's
    /// plane). Where crease points make two arcs cross, every arc is a plain segment instead
    /// (neighbouring pairs on the face's boundary give chords that cannot cross), and a pair on
    /// one edge bulges into the face by less than the other arcs' distance from that edge. Both
    /// tetrahedra at the face use these arcs, so a crossing here would make triangles of
    /// different cells cross.
    fn fallback_arcs(
        &mut self,
        f: [u32; 3],
        ends: &[(u32, Vec<u16>, usize)],
        local: &Local,
    ) -> Vec<Arc> {
        let mut arcs = Vec::with_capacity(ends.len() / 2);
        for pair in ends.chunks(2) {
            let [p, q] = pair else { break };
            if p.2 == q.2 {
                arcs.push(self.bulge_arc(f, p, q, &[]));
                continue;
            }
            let arc = self.arc(f, p, q, local).ok().unwrap_or_else(|| chord(p, q));

            arcs.push(arc);
        }
        if !self.arcs_meet(f, &arcs) {
            return arcs;
        }
        // Plain chords, and bulges kept clear of them.
        let chords: Vec<[[f64; 3]; 2]> = ends
            .chunks(2)
            .filter(|pair| pair.len() == 2 && pair[0].2 != pair[1].2)
            .map(|pair| [pair[0].0, pair[1].0].map(|e| self.points[e as usize].q))
            .collect();
        let mut plain = Vec::with_capacity(arcs.len());
        for pair in ends.chunks(2) {
            let [p, q] = pair else { break };
            plain.push(if p.2 == q.2 {
                self.bulge_arc(f, p, q, &chords)
            } else {
                chord(p, q)
            });
        }
        plain
    }

    /// The floor's arc between crossings `p` and `q` on one edge of face `f`, through a point
    /// on no surface: from their midpoint, [`BULGE`] of the way to the face's third node,
    /// halved until the two segments through it meet none of `avoid` (at most
    /// [`BULGE_HALVINGS`] times).
    fn bulge_arc(
        &mut self,
        f: [u32; 3],
        p: &(u32, Vec<u16>, usize),
        q: &(u32, Vec<u16>, usize),
        avoid: &[[[f64; 3]; 2]],
    ) -> Arc {
        let opposite = self.p.q(f[(p.2 + 2) % 3]);
        let (qp, qq) = (self.points[p.0 as usize].q, self.points[q.0 as usize].q);
        let mid = lerp(qp, qq, 0.5);
        let plane = f.map(|n| self.p.q(n));
        let mut u = BULGE;
        let mut x = lerp(mid, opposite, u);
        for _ in 0..BULGE_HALVINGS {
            let clear = avoid.iter().all(|s| {
                !segments_meet_in_plane(plane, [qp, x], *s)
                    && !segments_meet_in_plane(plane, [x, qq], *s)
            });
            if clear {
                break;
            }
            u /= 2.0;
            x = lerp(mid, opposite, u);
        }
        let crease = self.point(x, Vec::new(), self.p.common_faces(&f));
        Arc {
            ends: [p.0, q.0],
            mid: vec![crease],
            labels: vec![p.1[0], q.1[0]],
        }
    }

    /// Whether two of the arcs on face `f` meet (exact, in the face's plane).
    fn arcs_meet(&self, f: [u32; 3], arcs: &[Arc]) -> bool {
        let plane = f.map(|n| self.p.q(n));
        let segments = |a: &Arc| -> Vec<[[f64; 3]; 2]> {
            let mut pts = vec![a.ends[0]];
            pts.extend(&a.mid);
            pts.push(a.ends[1]);
            pts.windows(2)
                .map(|w| [w[0], w[1]].map(|i| self.points[i as usize].q))
                .collect()
        };
        let all: Vec<Vec<[[f64; 3]; 2]>> = arcs.iter().map(segments).collect();
        (0..all.len()).any(|i| {
            (i + 1..all.len()).any(|j| {
                all[i]
                    .iter()
                    .any(|a| all[j].iter().any(|b| segments_meet_in_plane(plane, *a, *b)))
            })
        })
    }

    /// The arc between two crossings of face `f`: one surface they share, or a crease; else
    /// the node to move if the crease grazes one of the face's edges.
    fn arc(
        &mut self,
        f: [u32; 3],
        p: &(u32, Vec<u16>, usize),
        q: &(u32, Vec<u16>, usize),
        local: &Local,
    ) -> Result<Arc, Option<Graze>> {
        let (p1, l1, e1) = p;
        let (p2, l2, e2) = q;
        if let Some(&label) = l1.iter().filter(|s| l2.contains(s)).min() {
            // One surface leaving and re-entering the same edge: its arc bulges into the face
            // from a chord along the edge; a finer face is needed.
            if e1 == e2 {
                return Err(None);
            }
            return Ok(Arc {
                ends: [*p1, *p2],
                mid: Vec::new(),
                labels: vec![label],
            });
        }
        let mut graze = None;
        let (q1, q2) = (self.points[*p1 as usize].q, self.points[*p2 as usize].q);
        let faces = self.p.common_faces(&f);
        for &k in l1 {
            for &l in l2 {
                match self.crease_on_face(f, k, l, [q1, q2], [q1, q2], local, true) {
                    Ok(x) => {
                        let crease = self.point(x, vec![k, l], faces);
                        return Ok(Arc {
                            ends: [*p1, *p2],
                            mid: vec![crease],
                            labels: vec![k, l],
                        });
                    }
                    Err(g) => graze = graze.or(g),
                }
            }
        }
        // Passing a third surface on the way: two creases, K|M then M|L, in order along the
        // trace (the first nearer the first crossing).
        for &k in l1 {
            for &l in l2 {
                for &m in &local.relevant {
                    if m == k || m == l {
                        continue;
                    }
                    // Only a surface that vanishes on the face can be passed on it.
                    let tm = &self.s.tensors[m as usize];
                    let tri = f.map(|n| self.p.q(n));
                    if sign_of_coefficients(&tm.cubic_tri(&tri), tm.error()) != 0 {
                        continue;
                    }
                    let Ok(x1) = self.crease_on_face(f, k, m, [q1, q2], [q1, q2], local, false)
                    else {
                        continue;
                    };
                    let Ok(x2) = self.crease_on_face(f, m, l, [x1, q2], [x1, q2], local, false)
                    else {
                        continue;
                    };
                    // Re-check the first with the M ray pointing at the second crease.
                    if self
                        .crease_on_face(f, k, m, [x1, x1], [q1, x2], local, false)
                        .is_err()
                        || norm(sub(x1, q1)) >= norm(sub(x2, q1))
                    {
                        continue;
                    }
                    let c1 = self.point(x1, vec![k, m], faces);
                    let c2 = self.point(x2, vec![m, l], faces);
                    return Ok(Arc {
                        ends: [*p1, *p2],
                        mid: vec![c1, c2],
                        labels: vec![k, m, l],
                    });
                }
            }
        }

        Err(graze)
    }

    /// The point of face `f` where surfaces `k` and `l` meet and the boundary turns from one to
    /// the other, sought from between the crossings `p1` and `p2`.
    /// `between` are two points the crease is sought between (Newton's starts), `hints` a
    /// point of each surface's arc (which way its ray points).
    #[allow(clippy::too_many_arguments)]
    fn crease_on_face(
        &self,
        f: [u32; 3],
        k: u16,
        l: u16,
        between: [[f64; 3]; 2],
        hints: [[f64; 3]; 2],
        local: &Local,
        march: bool,
    ) -> Result<[f64; 3], Option<Graze>> {
        let mut graze = None;
        let v = f.map(|n| self.p.q(n));
        let (e1, e2) = (sub(v[1], v[0]), sub(v[2], v[0]));
        let at = |uv: [f64; 2]| add(v[0], add(scale(e1, uv[0]), scale(e2, uv[1])));
        let (u1, u2) = (to_uv(&v, between[0]), to_uv(&v, between[1]));
        let starts = [
            [(u1[0] + u2[0]) / 2.0, (u1[1] + u2[1]) / 2.0],
            [1.0 / 3.0, 1.0 / 3.0],
            [(2.0 * u1[0] + u2[0]) / 3.0, (2.0 * u1[1] + u2[1]) / 3.0],
            [(u1[0] + 2.0 * u2[0]) / 3.0, (u1[1] + 2.0 * u2[1]) / 3.0],
        ];
        let newton = |start: [f64; 2]| self.newton_on_face(k, l, &v, start);
        // Newton's method from points between the crossings; then, for surfaces meeting at a
        // shallow angle (Newton's first step overshoots), a march along each surface's curve
        // from its crossing to where the other changes sign, polished by Newton's method.
        let mut candidates: Vec<[f64; 2]> = starts.iter().filter_map(|&s| newton(s)).collect();
        if candidates.is_empty() && march {
            for (g, h, from) in [(k, l, u1), (l, k, u2)] {
                if let Some(uv) = self.march_to_crease(g, h, from, &at, e1, e2) {
                    candidates.push(newton(uv).unwrap_or(uv));
                }
            }
        }
        for uv in candidates {
            let bary = [1.0 - uv[0] - uv[1], uv[0], uv[1]];
            let x = at(uv);
            if !self.on_surfaces(x, &[k, l]) {
                continue;
            }
            let least = bary.iter().fold(f64::INFINITY, |m, &b| m.min(b));
            if least < -CREASE_NEAR {
                continue;
            }
            let n = super::geom::cross(e1, e2);
            let size = norm(e1).max(norm(e2));
            if !self.crease_turns(x, k, l, n, hints, size, local, self.p.common_faces(&f)) {
                continue;
            }
            if least >= CREASE_NEAR {
                return Ok(x);
            }
            // Grazing the edge opposite the vertex of the least coordinate: move its nearer
            // end away from the crease line; where it cannot move, the point is used as it is
            // (strictly inside the face).
            let i = (0..3)
                .min_by(|&a, &b| bary[a].total_cmp(&bary[b]))
                .unwrap_or(0);
            let (a, b) = (f[(i + 1) % 3], f[(i + 2) % 3]);
            let near = if norm(sub(self.p.q(a), x)) <= norm(sub(self.p.q(b), x)) {
                a
            } else {
                b
            };
            match self.away_from_crease(near, x, k, l) {
                Some(g) if self.p.may_move(g.node, super::cells::MOVE_STEP * size) => {
                    graze = graze.or(Some(g));
                }
                _ if least >= CREASE_MIN => return Ok(x),
                _ => {}
            }
        }
        Err(graze)
    }

    /// Newton's method on surfaces `k` and `l` in the plane of the face with corners `v`, from
    /// face coordinates `start` (see [`face_newton`]).
    fn newton_on_face(
        &self,
        k: u16,
        l: u16,
        v: &[[f64; 3]; 3],
        start: [f64; 2],
    ) -> Option<[f64; 2]> {
        let (e1, e2) = (sub(v[1], v[0]), sub(v[2], v[0]));
        let at = |uv: [f64; 2]| add(v[0], add(scale(e1, uv[0]), scale(e2, uv[1])));
        face_newton(
            &self.s.polys[k as usize],
            &self.s.polys[l as usize],
            self.s.tensors[k as usize].error(),
            self.s.tensors[l as usize].error(),
            &at,
            e1,
            e2,
            start,
        )
    }

    /// Along surface `g`'s curve in the face (`at` maps the face's coordinates to points) from
    /// `from` into the face, the point where surface `h` changes sign: steps of a 48th of the
    /// face, each corrected onto `g`, then bisection.
    #[allow(clippy::too_many_arguments)]
    fn march_to_crease(
        &self,
        g: u16,
        h: u16,
        from: [f64; 2],
        at: &dyn Fn([f64; 2]) -> [f64; 3],
        e1: [f64; 3],
        e2: [f64; 3],
    ) -> Option<[f64; 2]> {
        let pg = &self.s.polys[g as usize];
        let ph = &self.s.polys[h as usize];
        let inside =
            |uv: [f64; 2]| uv[0] >= -1e-12 && uv[1] >= -1e-12 && uv[0] + uv[1] <= 1.0 + 1e-12;
        let onto = |mut uv: [f64; 2]| -> [f64; 2] {
            for _ in 0..4 {
                let (f, gr) = pg.grad(at(uv));
                let d = [dot(gr, e1), dot(gr, e2)];
                let dd = d[0] * d[0] + d[1] * d[1];
                if !(dd > 0.0) {
                    break;
                }
                uv = [uv[0] - f * d[0] / dd, uv[1] - f * d[1] / dd];
            }
            uv
        };
        let tangent = |uv: [f64; 2]| -> Option<[f64; 2]> {
            let (_, gr) = pg.grad(at(uv));
            let t = [-dot(gr, e2), dot(gr, e1)];
            let n = t[0].hypot(t[1]);
            (n > 0.0).then(|| [t[0] / n, t[1] / n])
        };
        let step = 1.0 / 48.0;
        let mut t = tangent(from)?;
        let probe = [from[0] + 1e-3 * t[0], from[1] + 1e-3 * t[1]];
        if !inside(probe) {
            t = [-t[0], -t[1]];
        }
        let sign0 = ph.eval(at(from)).signum();
        let mut prev = from;
        for _ in 0..96 {
            let next = onto([prev[0] + step * t[0], prev[1] + step * t[1]]);
            if !inside(next) {
                return None;
            }
            if ph.eval(at(next)).signum() != sign0 {
                // Bisect between prev and next along the curve.
                let (mut a, mut b) = (prev, next);
                for _ in 0..60 {
                    let m = onto([(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]);
                    if ph.eval(at(m)).signum() == sign0 {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                return Some(onto([(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]));
            }
            // Keep heading the same way along the curve.
            let nt = tangent(next)?;
            t = if nt[0] * t[0] + nt[1] * t[1] >= 0.0 {
                nt
            } else {
                [-nt[0], -nt[1]]
            };
            prev = next;
        }
        None
    }

    /// The move of node `n` away from the crease of `k` and `l` through `x` (perpendicular to
    /// the crease), if the node may still move.
    pub(super) fn away_from_crease(&self, n: u32, x: [f64; 3], k: u16, l: u16) -> Option<Graze> {
        if self.p.nodes[n as usize].last_step == 0.0 {
            return None;
        }
        let (_, gk) = self.s.polys[k as usize].grad(x);
        let (_, gl) = self.s.polys[l as usize].grad(x);
        let c = super::geom::cross(gk, gl);
        let cn = norm(c);
        if !(cn > 0.0) {
            return None;
        }
        let c = scale(c, 1.0 / cn);
        let d = sub(self.p.q(n), x);
        let perp = sub(d, scale(c, dot(d, c)));
        let pn = norm(perp);
        (pn > 0.0).then(|| Graze {
            node: n,
            dir: scale(perp, 1.0 / pn),
        })
    }

    /// Whether `x` lies on every surface of `on` (first-order distance below [`ON_SURFACE`]).
    pub(super) fn on_surfaces(&self, x: [f64; 3], on: &[u16]) -> bool {
        on.iter().all(|&s| {
            let (f, g) = self.s.polys[s as usize].grad(x);
            let gn = norm(g);
            gn > 0.0 && f.abs() <= ON_SURFACE * gn
        })
    }

    /// Whether the boundary turns at `x` from surface `k` to surface `l` in the plane through
    /// `x` with normal `n`: near `x` each surface's trace in the plane is a ray (the one
    /// pointing towards `hint_k`, `hint_l`), and probes at a small distance ([`PROBE`] of
    /// `size`, more where the rays meet at a small angle) show membership constant in each of
    /// the two sectors the rays bound, different between them, and `k` (`l`) changing sign
    /// across its own ray only.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn crease_turns(
        &self,
        x: [f64; 3],
        k: u16,
        l: u16,
        n: [f64; 3],
        hints: [[f64; 3]; 2],
        size: f64,
        local: &Local,
        faces: u8,
    ) -> bool {
        let nn = norm(n);
        if !(nn > 0.0) {
            return false;
        }
        let n = scale(n, 1.0 / nn);
        let (gk, gl) = (
            self.s.polys[k as usize].grad(x).1,
            self.s.polys[l as usize].grad(x).1,
        );
        let ray = |g: [f64; 3], hint: [f64; 3]| -> Option<[f64; 3]> {
            let t = super::geom::cross(n, g);
            let tn = norm(t);
            if !(tn > 0.0) {
                return None;
            }
            let t = scale(t, 1.0 / tn);
            Some(if dot(t, sub(hint, x)) >= 0.0 {
                t
            } else {
                scale(t, -1.0)
            })
        };
        let (Some(tk), Some(tl)) = (ray(gk, hints[0]), ray(gl, hints[1])) else {
            return false;
        };
        let e2 = super::geom::cross(n, tk);
        let phi = dot(tl, e2).atan2(dot(tl, tk));
        // The two lines make four rays; probes beside a ray stay clear of the other line's.
        let gap = phi.abs().min(std::f64::consts::PI - phi.abs());
        if !(gap > MIN_CREASE_ANGLE) {
            return false;
        }
        let d = gap / 4.0;
        let sg = phi.signum();
        // The probes beside a ray sit r·sin(d) from the lines: far enough that both surfaces'
        // values there are PROBE_ROUNDING times their rounding (else a tie is broken by a fixed
        // direction, and the test fails by rounding: in small cells and between nearly tangent
        // surfaces every face along such a crease was left unresolved and its cells bisected
        // to the floor), up to PROBE_MAX of the size.
        let off = [(k, gk), (l, gl)]
            .iter()
            .map(|&(s, g)| PROBE_ROUNDING * self.s.tensors[s as usize].error() / norm(g))
            .fold(0.0, f64::max);
        let r = (PROBE * size).max(off / d.sin()).min(PROBE_MAX * size);
        let at = |a: f64| add(x, add(scale(tk, r * a.cos()), scale(e2, r * a.sin())));
        let member = |a: f64| self.member_at(local, at(a), faces);
        let sign = |s: u16, a: f64| self.sign_at(s, at(a), faces);
        let (in_a, in_b) = (phi / 2.0, phi / 2.0 + std::f64::consts::PI);
        let (ma, mb) = (member(in_a), member(in_b));
        if ma == mb {
            return false;
        }
        let (ka, kb, la, lb) = (sg * d, -sg * d, phi - sg * d, phi + sg * d);
        member(ka) == ma
            && member(kb) == mb
            && member(la) == ma
            && member(lb) == mb
            && sign(k, ka) != sign(k, kb)
            && sign(l, ka) == sign(l, kb)
            && sign(l, la) != sign(l, lb)
            && sign(k, la) == sign(k, lb)
    }

    /// Whether three or more patches meet at `x` (surfaces `on`): on a small sphere around it
    /// (radius [`PROBE`] of `size`) membership is mixed, and each surface changes sign between
    /// two neighbouring probes where membership changes.
    pub(super) fn corner_turns(&self, x: [f64; 3], on: &[u16], size: f64, local: &Local) -> bool {
        let r = PROBE * size;
        let dirs = sphere_directions();
        let probes: Vec<[f64; 3]> = dirs.iter().map(|&d| add(x, scale(d, r))).collect();
        let member: Vec<bool> = probes
            .iter()
            .map(|&p| self.member_at(local, p, 0))
            .collect();
        if member.iter().all(|&m| m == member[0]) {
            return false;
        }
        on.iter().all(|&s| {
            let sg: Vec<i8> = probes.iter().map(|&p| self.sign_at(s, p, 0)).collect();
            (0..dirs.len()).any(|i| {
                (i + 1..dirs.len()).any(|j| {
                    dot(dirs[i], dirs[j]) > NEIGHBOUR_COS
                        && member[i] != member[j]
                        && sg[i] != sg[j]
                })
            })
        })
    }
}

/// Probes around a crease or corner point sit this fraction of the cell's size away: far above
/// rounding (the surfaces' values there are about 1e-6 of the cell's scale), far below any
/// other feature the cell rules accept.
pub(super) const PROBE: f64 = 1e-6;

/// The probes beside a crease's rays keep the surfaces' values this many times their rounding
/// bound (a first-order distance from the rays' lines), moving out from [`PROBE`] of the
/// cell's size as far as [`PROBE_MAX`] of it.
const PROBE_ROUNDING: f64 = 100.0;

/// The farthest a crease's probes move out (fraction of the cell's size): a surface that bends
/// away from its tangent ray there by more than the probes' distance from it fails the test
/// (and the face is refined), never passes it wrongly.
const PROBE_MAX: f64 = 1e-2;

/// Two surfaces meeting at a smaller angle (radians) in a plane give no crease point there:
/// the probes could not tell the sectors apart.
const MIN_CREASE_ANGLE: f64 = 1e-4;

/// Probes on a sphere around a corner.
const SPHERE_PROBES: usize = 96;

/// Two sphere probes are neighbours when their directions are this close (cosine).
const NEIGHBOUR_COS: f64 = 0.85;

/// The plain segment between crossings `p` and `q`, on `p`'s first surface.
fn chord(p: &(u32, Vec<u16>, usize), q: &(u32, Vec<u16>, usize)) -> Arc {
    Arc {
        ends: [p.0, q.0],
        mid: Vec::new(),
        labels: vec![p.1[0]],
    }
}

/// The face coordinates of `x` (least squares in the plane of `v`).
fn to_uv(v: &[[f64; 3]; 3], x: [f64; 3]) -> [f64; 2] {
    let (e1, e2) = (sub(v[1], v[0]), sub(v[2], v[0]));
    let d = sub(x, v[0]);
    let (a11, a12, a22) = (dot(e1, e1), dot(e1, e2), dot(e2, e2));
    let (b1, b2) = (dot(d, e1), dot(d, e2));
    let det = a11 * a22 - a12 * a12;
    [(b1 * a22 - b2 * a12) / det, (a11 * b2 - a12 * b1) / det]
}

/// Newton's method on two surfaces in a face's plane (`at` maps the face's coordinates to
/// points, `e1`, `e2` its edge vectors), from `start`; converged when a step (in the box's units)
/// or the residuals (against the surfaces' rounding `ek`, `el`) are rounding.
#[allow(clippy::too_many_arguments)]
fn face_newton(
    pk: &crate::poly::Poly3,
    pl: &crate::poly::Poly3,
    ek: f64,
    el: f64,
    at: &dyn Fn([f64; 2]) -> [f64; 3],
    e1: [f64; 3],
    e2: [f64; 3],
    start: [f64; 2],
) -> Option<[f64; 2]> {
    let mut uv = start;
    for _ in 0..NEWTON_ITERS {
        let x = at(uv);
        let (fk, gk) = pk.grad(x);
        let (fl, gl) = pl.grad(x);
        if fk.abs() <= ek && fl.abs() <= el {
            return Some(uv);
        }
        let j = [[dot(gk, e1), dot(gk, e2)], [dot(gl, e1), dot(gl, e2)]];
        let step = solve2(j, [-fk, -fl])?;
        uv = [uv[0] + step[0], uv[1] + step[1]];
        if !(uv[0].abs() < 4.0 && uv[1].abs() < 4.0) {
            return None;
        }
        if norm(add(scale(e1, step[0]), scale(e2, step[1]))) <= NEWTON_STEP {
            return Some(uv);
        }
    }
    None
}

/// Directions spread evenly on the unit sphere (a Fibonacci lattice).
fn sphere_directions() -> Vec<[f64; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..SPHERE_PROBES)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / SPHERE_PROBES as f64;
            let r = (1.0 - z * z).sqrt();
            let a = golden * i as f64;
            [r * a.cos(), r * a.sin(), z]
        })
        .collect()
}
