//! Local refinement of the Kuhn grid where the cell rules cannot place the surface.
//!
//! The grid's tetrahedra are bisected by Maubach's rule (a tetrahedron `(x0, x1, x2, x3)` with
//! tag d is split at the midpoint z of `x0 x_d` into `(x0, …, x_{d−1}, z, x_{d+1}, …)` and
//! `(x1, …, x_d, z, x_{d+1}, …)`, tag d − 1, or 3 after 1). The Kuhn split of a grid is the
//! partition this rule was made for: refining a tetrahedron first refines every neighbour
//! around its refinement edge until they all share it, then splits them together, so the
//! partition stays conforming (neighbours share whole faces) and every face's trace is
//! computed once for the two tetrahedra on it. Three bisections make the Kuhn split of the eight
//! half-size cubes, so refinement never degrades the tetrahedra's shapes.
//!
//! A tetrahedron is refined (up to [`MAX_REFINE_DEPTH`] bisections) when its surface was not
//! placed by the cell rules: a crease not found on one of its faces, a polygon that could not be
//! cut along its creases, a corner beyond reach or more than half a grid cell beyond it, or a
//! crease edge farther than the tolerance from its crease with no point of the crease across
//! its midpoint. Its triangles are dropped and its descendants processed afresh (with the
//! neighbours that the closure split), and so are the unprocessed neighbours across every face
//! their surface crosses. Faces crossed six times or more (next to an effective anchor) are not
//! a reason: a finer grid does not separate the patches there. What is still unresolved at the
//! greatest depth is counted in [`MeshStats`] as before.
//!
//! **Guaranteed:** the partition stays conforming (a unit test refines a grid at random and
//! checks that every inner face is shared by exactly two tetrahedra and that their volumes fill
//! the box); refinement only happens where a tetrahedron is troubled, so a design the grid
//! meshes cleanly is meshed exactly as without it. **Not guaranteed:** that refinement mends
//! what it refines; the refined mesh is checked like any other, and if it fails, the grid's own
//! mesh (kept aside) is finished and checked instead.

use super::{lerp, norm, project_onto, sub, MeshStats, Pass, Surface, KUHN};
use std::ops::Range;

/// Most bisections of a grid tetrahedron (three levels of half-size cubes): on kntu8 at
/// (10°, −5°, 20°), five patches meet within a centimetre at its tip, a third of its 2.6 cm
/// cells at the default tolerance (a seventh at 1e-3 of the diagonal); refinement to an eighth
/// places every corner there at both.
pub(super) const MAX_REFINE_DEPTH: u8 = 9;

/// Refinement stops when the troubled tetrahedra outnumber the first round's by more than this
/// (on kntu8 at (10°, −5°, 20°) their number goes 6, 7, 5, 3, 7, 3; along a plane through five
/// anchors 137, 181, 227, … and every round costs more).
const REFINE_GROWTH_SLACK: usize = 16;

/// ... or when it has made more tetrahedra than this many times the grid's processed ones.
const REFINE_BUDGET: usize = 1;

/// Guard on the recursion that makes the neighbours around a refinement edge share it (Maubach's
/// rule on the Kuhn split needs a few levels; an exhausted guard stops refining, the partition
/// staying conforming).
const MAX_CLOSURE_RECURSION: usize = 64;

/// A tetrahedron of the partition.
#[derive(Debug, Clone)]
pub(super) struct Tet {
    /// Nodes, in Maubach's order.
    pub(super) v: [u32; 4],
    /// The refinement edge is `v[0] v[tag]`.
    tag: u8,
    /// Bisections from the grid's tetrahedron.
    depth: u8,
    /// Whether it has been bisected (then it is no longer part of the partition).
    split: bool,
    /// What processing it gave, for a tetrahedron whose surface was made.
    record: Option<TetRecord>,
}

/// The result of processing one tetrahedron.
#[derive(Debug, Clone)]
struct TetRecord {
    /// Its triangles in the pass's list.
    tris: Range<usize>,
    /// Its own counts (its faces' and edges' are kept with them).
    counts: MeshStats,
    /// Whether the cell rules did not place its surface (see the module docs).
    troubled: bool,
}

/// The grid's own mesh, kept while its troubled tetrahedra are refined.
#[derive(Debug, Clone)]
pub(super) struct Unrefined {
    tris: Vec<[u32; 3]>,
    labels: Vec<super::PatchLabel>,
    /// Vertices it uses (those made later are refinement's).
    verts: usize,
    stats: MeshStats,
}

/// Adds the counts of `b` to `a` (the measures are left alone).
pub(super) fn add_counts(a: &mut MeshStats, b: &MeshStats) {
    a.surface_tetrahedra += b.surface_tetrahedra;
    a.creases += b.creases;
    a.corners += b.corners;
    a.chamfered_corners += b.chamfered_corners;
    a.distant_corners += b.distant_corners;
    a.unresolved_cells += b.unresolved_cells;
    a.off_boundary_creases += b.off_boundary_creases;
    a.ambiguous_edges += b.ambiguous_edges;
    a.crowded_faces += b.crowded_faces;
}

/// The four faces of a tetrahedron, each sorted.
fn faces_of(v: [u32; 4]) -> [[u32; 3]; 4] {
    [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]].map(|f| {
        let mut f = f.map(|i| v[i]);
        f.sort_unstable();
        f
    })
}

fn edges_of(v: [u32; 4]) -> [(u32, u32); 6] {
    [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)].map(|(i, j)| edge_key(v[i], v[j]))
}

fn edge_key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

impl<'a> Pass<'a> {
    /// The arena index of the first of cell `c`'s six tetrahedra, made on first use.
    pub(super) fn materialize_cell(&mut self, c: [usize; 3]) -> u32 {
        let id = c[0] + self.cells[0] * (c[1] + self.cells[1] * c[2]);
        if let Some(&base) = self.cell_tets.get(&id) {
            return base;
        }
        let corners: [u32; 8] = std::array::from_fn(|x| {
            self.node_id([c[0] + (x & 1), c[1] + ((x >> 1) & 1), c[2] + ((x >> 2) & 1)])
        });
        let base = self.tets.len() as u32;
        for tet in KUHN {
            self.push_tet(tet.map(|x| corners[x]), 3, 0);
        }
        self.cell_tets.insert(id, base);
        base
    }

    fn push_tet(&mut self, v: [u32; 4], tag: u8, depth: u8) -> u32 {
        let i = self.tets.len() as u32;
        // The grid's own tetrahedra are found from their cells (see `tets_with_edge`).
        if depth > 0 {
            for e in edges_of(v) {
                self.edge_tets.entry(e).or_default().push(i);
            }
        }
        self.tets.push(Tet {
            v,
            tag,
            depth,
            split: false,
            record: None,
        });
        i
    }

    /// Processes tetrahedron `i` (its faces on the box and the surface inside it), keeping its
    /// triangles and counts with it; returns the faces its surface crosses.
    pub(super) fn process_tet(&mut self, i: u32) -> Vec<[u32; 3]> {
        let start = self.tris.len();
        let v = self.tets[i as usize].v;
        let (crossed, counts) = self.counted(|this| this.tetra(v));
        let tris = start..self.tris.len();
        let troubled = self.troubled(v, &counts, tris.clone());
        self.tets[i as usize].record = Some(TetRecord {
            tris,
            counts,
            troubled,
        });
        crossed
    }

    /// The tetrahedra of the partition having edge (a, b): around an edge of the grid, the
    /// unsplit tetrahedra of the cells there (made first), and the bisections' children.
    fn tets_with_edge(&mut self, a: u32, b: u32) -> Vec<u32> {
        let mut out = Vec::new();
        if a < self.coarse_nodes && b < self.coarse_nodes {
            let (ia, ib) = (self.node_index(a), self.node_index(b));
            // Along the Kuhn path from the lower node: d has components 0 or 1.
            let (lo, hi) = if (0..3).all(|k| ib[k] >= ia[k]) {
                (ia, ib)
            } else {
                (ib, ia)
            };
            let d = [0, 1, 2].map(|k| hi[k] - lo[k]);
            for s in 0..8usize {
                let s = [s & 1, (s >> 1) & 1, (s >> 2) & 1];
                if (0..3).any(|k| s[k] == 1 && (d[k] == 1 || lo[k] == 0)) {
                    continue;
                }
                let c = [0, 1, 2].map(|k| lo[k] - s[k]);
                if (0..3).all(|k| c[k] < self.cells[k]) {
                    let base = self.materialize_cell(c);
                    for i in base..base + KUHN.len() as u32 {
                        let t = &self.tets[i as usize];
                        if !t.split && t.v.contains(&a) && t.v.contains(&b) {
                            out.push(i);
                        }
                    }
                }
            }
        }
        if let Some(list) = self.edge_tets.get(&edge_key(a, b)) {
            out.extend(list);
        }
        out
    }

    fn refinement_edge(&self, i: u32) -> (u32, u32) {
        let t = &self.tets[i as usize];
        edge_key(t.v[0], t.v[t.tag as usize])
    }

    /// The node at the midpoint of (a, b), made once.
    fn midpoint(&mut self, a: u32, b: u32) -> u32 {
        let key = edge_key(a, b);
        if let Some(&z) = self.midpoints.get(&key) {
            return z;
        }
        let q = lerp(self.node_pos(key.0), self.node_pos(key.1), 0.5);
        let faces = self.common_faces(&[key.0, key.1]);
        let z = self.coarse_nodes + self.extra.len() as u32;
        self.extra.push((q, faces));
        let mut signs = vec![0i8; self.polys.len()];
        let inside = self.node_inside(z, &mut signs);
        self.inside.push(inside);
        self.midpoints.insert(key, z);
        z
    }

    /// Bisects tetrahedron `i` at node `z` (the midpoint of its refinement edge); its triangles,
    /// if any, are dropped.
    fn bisect_tet(&mut self, i: u32, z: u32) {
        let (v, tag, depth) = {
            let t = &mut self.tets[i as usize];
            t.split = true;
            if let Some(r) = t.record.take() {
                self.dead.push(r.tris);
            }
            (t.v, t.tag, t.depth)
        };
        for e in edges_of(v) {
            if let Some(list) = self.edge_tets.get_mut(&e) {
                list.retain(|&x| x != i);
            }
        }
        let [x0, x1, x2, x3] = v;
        let (c1, c2, tag) = match tag {
            3 => ([x0, x1, x2, z], [x1, x2, x3, z], 2),
            2 => ([x0, x1, z, x3], [x1, x2, z, x3], 1),
            _ => ([x0, z, x2, x3], [x1, z, x2, x3], 3),
        };
        self.push_tet(c1, tag, depth + 1);
        self.push_tet(c2, tag, depth + 1);
    }

    /// Bisects tetrahedron `i` with every tetrahedron around its refinement edge, refining
    /// those first whose own refinement edge differs. `false` when the guard is exhausted.
    fn refine(&mut self, i: u32, guard: usize) -> bool {
        if guard > MAX_CLOSURE_RECURSION {
            return false;
        }
        loop {
            if self.tets[i as usize].split {
                return true;
            }
            let e = self.refinement_edge(i);
            let around = self.tets_with_edge(e.0, e.1);
            if let Some(&u) = around.iter().find(|&&u| self.refinement_edge(u) != e) {
                if !self.refine(u, guard + 1) {
                    return false;
                }
                continue;
            }
            let z = self.midpoint(e.0, e.1);
            for u in around {
                self.bisect_tet(u, z);
            }
            return true;
        }
    }

    /// Whether the tetrahedron with nodes `v`, just processed (its own counts `c`, its triangles
    /// `tris`), has its surface not placed by the cell rules (see the module docs).
    fn troubled(&self, v: [u32; 4], c: &MeshStats, tris: Range<usize>) -> bool {
        let tol = self.tol;
        if c.unresolved_cells > 0 || c.chamfered_corners > 0 || c.distant_corners > 0 {
            return true;
        }
        if faces_of(v).iter().any(|f| {
            self.face_counts
                .get(f)
                .is_some_and(|c| c.unresolved_cells > 0)
        }) {
            return true;
        }
        // A crease edge farther than the tolerance from its crease at the midpoint, where no
        // point of the crease lies across it (its ends on two branches of the crease, or a
        // crease leaving and re-entering the tetrahedron): edge bisection cannot mend it.
        self.tris[tris].iter().any(|tri| {
            [(0, 1), (1, 2), (2, 0)].iter().any(|&(x, y)| {
                let (a, b) = (tri[x] as usize, tri[y] as usize);
                let mut shared = [Surface::Minor(0); 2];
                let mut n = 0;
                for s in &self.surfaces[a] {
                    if matches!(s, Surface::Minor(_)) && self.surfaces[b].contains(s) {
                        if n == 2 {
                            return false;
                        }
                        shared[n] = *s;
                        n += 1;
                    }
                }
                if n != 2 {
                    return false;
                }
                let (pa, pb) = (self.verts[a], self.verts[b]);
                let mid = lerp(pa, pb, 0.5);
                let off = shared.iter().any(|s| {
                    let Surface::Minor(k) = *s else { return false };
                    let (f, g) = self.polys[k].grad(mid);
                    f.abs() > tol * norm(g)
                });
                let len = norm(sub(pb, pa));
                off && project_onto(self.polys, &shared, mid, sub(pb, pa), len).is_none()
            })
        })
    }

    /// `false` when the troubled tetrahedra grew in number or in work beyond
    /// [`REFINE_GROWTH_SLACK`] and [`REFINE_BUDGET`] (refinement does not mend them: many minors
    /// vanish together there), and it was stopped.
    pub(super) fn refine_troubled(&mut self) -> bool {
        let processed = self.tets.iter().filter(|t| t.record.is_some()).count();
        let mut first = None;
        let mut mended = true;
        for round in 0..MAX_REFINE_DEPTH {
            let bad: Vec<u32> = (0..self.tets.len() as u32)
                .filter(|&i| {
                    let t = &self.tets[i as usize];
                    !t.split
                        && t.depth < MAX_REFINE_DEPTH
                        && t.record.as_ref().is_some_and(|r| r.troubled)
                })
                .collect();
            if bad.is_empty() {
                break;
            }
            let initial = *first.get_or_insert(bad.len());
            let made = self.tets.len() - processed;
            if bad.len() > initial + REFINE_GROWTH_SLACK || made > REFINE_BUDGET * processed {
                mended = false;
                break;
            }
            if round == 0 {
                // The grid's own mesh, in case the refined one fails its check.
                self.unrefined = Some(Unrefined {
                    tris: self.tris.clone(),
                    labels: self.labels.clone(),
                    verts: self.verts.len(),
                    stats: self.totals(),
                });
            }
            let mark = self.tets.len() as u32;
            let mut stopped = false;
            for i in bad {
                if !self.refine(i, 0) {
                    stopped = true;
                    break;
                }
            }
            let mut queue: std::collections::VecDeque<u32> = (mark..self.tets.len() as u32)
                .filter(|&i| !self.tets[i as usize].split)
                .collect();
            while let Some(i) = queue.pop_front() {
                let t = &self.tets[i as usize];
                if t.split || t.record.is_some() {
                    continue;
                }
                for f in self.process_tet(i) {
                    let mut f = f;
                    f.sort_unstable();
                    for u in self.tets_with_edge(f[0], f[1]) {
                        let t = &self.tets[u as usize];
                        if u != i && t.v.contains(&f[2]) && !t.split && t.record.is_none() {
                            queue.push_back(u);
                        }
                    }
                }
            }
            if stopped {
                break;
            }
        }
        // Drop the triangles of split tetrahedra.
        if !self.dead.is_empty() {
            let mut keep = vec![true; self.tris.len()];
            for r in &self.dead {
                for k in r.clone() {
                    keep[k] = false;
                }
            }
            let tris = std::mem::take(&mut self.tris);
            let labels = std::mem::take(&mut self.labels);
            (self.tris, self.labels) = tris
                .into_iter()
                .zip(labels)
                .zip(keep)
                .filter_map(|(t, k)| k.then_some(t))
                .unzip();
            // (The records' triangle ranges refer to the list before this; nothing reads them
            // after refinement.)
            self.dead.clear();
        }
        self.stats = self.totals();
        self.stats.refined_tetrahedra = self.tets.iter().filter(|t| t.split).count();
        mended
    }

    /// The counts of the partition's processed tetrahedra, their faces and their edges.
    pub(super) fn totals(&self) -> MeshStats {
        // A face or edge is gone once one of its edges is split (every tetrahedron around that
        // edge is bisected at once); the others are all in the partition.
        let split = |a: u32, b: u32| self.midpoints.contains_key(&edge_key(a, b));
        let mut total = MeshStats::default();
        for t in &self.tets {
            if let (Some(r), false) = (&t.record, t.split) {
                add_counts(&mut total, &r.counts);
            }
        }
        for (f, c) in &self.face_counts {
            if !(split(f[0], f[1]) || split(f[1], f[2]) || split(f[0], f[2])) {
                add_counts(&mut total, c);
            }
        }
        for (e, c) in &self.edge_counts {
            if !split(e.0, e.1) {
                add_counts(&mut total, c);
            }
        }
        total
    }

    /// The meshes to finish: this pass's, and the grid's own if refinement changed it, the one
    /// with fewer unresolved cells and chamfered or distant corners first (refinement can leave
    /// more of them where many minors vanish together).
    pub(super) fn candidates(&mut self) -> Vec<Pass<'a>> {
        let troubles = |s: &MeshStats| s.unresolved_cells + s.chamfered_corners + s.distant_corners;
        let unrefined = self.unrefined.take();
        // The grid's own mesh uses the vertices made before refinement.
        let grid = unrefined.map(|u| {
            let n = u.verts;
            let parts = (
                self.verts[..n].to_vec(),
                self.surfaces[..n].to_vec(),
                self.out_dir[..n].to_vec(),
                u.tris,
                u.labels,
            );
            self.finishing(parts, u.stats)
        });
        let parts = (
            std::mem::take(&mut self.verts),
            std::mem::take(&mut self.surfaces),
            std::mem::take(&mut self.out_dir),
            std::mem::take(&mut self.tris),
            std::mem::take(&mut self.labels),
        );
        let this = self.finishing(parts, self.stats.clone());
        match grid {
            None => vec![this],
            Some(grid) if troubles(&this.stats) <= troubles(&grid.stats) => vec![this, grid],
            Some(grid) => vec![grid, this],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    /// The faces of a partition's tetrahedra: each inner face shared by exactly two.
    fn face_uses(pass: &Pass) -> HashMap<[u32; 3], usize> {
        let mut uses: HashMap<[u32; 3], usize> = HashMap::new();
        for t in pass.tets.iter().filter(|t| !t.split) {
            for f in faces_of(t.v) {
                *uses.entry(f).or_default() += 1;
            }
        }
        uses
    }

    #[test]
    fn maubach_refinement_of_the_kuhn_grid_stays_conforming() {
        let robot = crate::robot::builtin("point-cube").unwrap();
        let frame = crate::kinematics::Frame::new(&robot, [0.0; 3]);
        let set = crate::minors::MinorSet::new(robot.cable_count(), robot.dof()).unwrap();
        let bp = crate::minors::BoxPolys::new(&frame, &set, [0.5; 3], 0.5);
        let zero = vec![false; bp.polys.len()];
        let axis = vec![-1.0, -0.3, 0.4, 1.0];
        let mut pass = super::super::new_pass(&bp, &zero, &set, [0; 3].map(|_| axis.clone()), true);
        for c in 0..27 {
            pass.materialize_cell([c % 3, (c / 3) % 3, c / 9]);
        }
        // Refine a few tetrahedra, and their children, repeatedly (a pseudo-random choice).
        let mut pick = 7u32;
        let mut volume0 = 0.0;
        for round in 0..40 {
            let live: Vec<u32> = (0..pass.tets.len() as u32)
                .filter(|&i| !pass.tets[i as usize].split)
                .collect();
            if round == 0 {
                volume0 = live.len() as f64;
            }
            pick = pick.wrapping_mul(1_103_515_245).wrapping_add(12_345) % 65_536;
            let i = live[pick as usize % live.len()];
            assert!(pass.refine(i, 0), "the closure's guard ran out");
        }
        assert_eq!(volume0, 162.0);
        let uses = face_uses(&pass);
        for (f, n) in &uses {
            let on_box = pass
                .node_faces(f[0])
                .iter()
                .any(|b| pass.node_faces(f[1]).contains(b) && pass.node_faces(f[2]).contains(b));
            assert_eq!(*n, if on_box { 1 } else { 2 }, "face {f:?}");
        }
        // The live tetrahedra fill the box: their volumes sum to its volume.
        let vol: f64 = pass
            .tets
            .iter()
            .filter(|t| !t.split)
            .map(|t| {
                let p = t.v.map(|n| pass.node_pos(n));
                let d = |k: usize| super::super::sub(p[k], p[0]);
                super::super::dot(d(1), super::super::cross(d(2), d(3))).abs() / 6.0
            })
            .sum();
        let [lo, hi] = [pass.node_pos(0), pass.node_pos(pass.coarse_nodes - 1)];
        let box_vol: f64 = (0..3).map(|k| hi[k] - lo[k]).product();
        assert!((vol - box_vol).abs() < 1e-12 * box_vol, "{vol} {box_vol}");
    }
}
