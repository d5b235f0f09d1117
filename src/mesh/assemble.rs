//! Assembly: the cells' triangles and the box's patches into one indexed triangle list.
//!
//! The box closes the workspace: on every face of the partition that lies on the box, the part
//! inside the workspace (bounded by the face's edges and its trace) is a planar polygon, ear-
//! clipped with exact orientation tests. Its boundary along the trace is the same segments the
//! tetrahedron's cell has there, in the opposite direction, so the mesh is closed.
//!
//! **Guaranteed**: every box triangle lies in its face of the partition (inside the box face),
//! counter-clockwise seen from outside; a patch that cannot be ear-clipped (a degenerate
//! polygon) is an error, never a hole.

use super::cells::outward_faces;
use super::geom::orient2;
use super::mesher::{Mesher, State};
use super::partition::{edge_key, face_key};
use super::MeshInconsistency;

/// What a triangle lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Label {
    /// A surface.
    Surface(u16),
    /// Box face `2·axis + hi`.
    Box(u8),
}

/// The assembled triangles, on point ids.
#[derive(Debug, Default)]
pub(super) struct Assembled {
    /// Triangles (point ids), outward.
    pub tris: Vec<[u32; 3]>,
    /// Their labels.
    pub labels: Vec<Label>,
    /// The tetrahedron each came from.
    pub source: Vec<u32>,
}

impl Mesher<'_> {
    /// Collects every live tetrahedron's triangles and its box patches. `Err` names a patch
    /// that could not be triangulated.
    pub(super) fn assemble(&mut self) -> Result<Assembled, MeshInconsistency> {
        let mut out = Assembled::default();
        for t in 0..self.p.tets.len() as u32 {
            let tet = &self.p.tets[t as usize];
            if !tet.alive {
                continue;
            }
            let (v, orient) = (tet.v, tet.orient);
            let inside_all = match &self.state[t as usize] {
                State::Uniform { inside: false, .. } | State::Inherited(false) => continue,
                State::Uniform { inside: true, .. } | State::Inherited(true) => true,
                State::Surface { cell, .. } => {
                    for &(tri, s) in &self.cells[*cell as usize].tris {
                        out.tris.push(tri);
                        out.labels.push(Label::Surface(s));
                        out.source.push(t);
                    }
                    false
                }
                State::Pending => return Err(MeshInconsistency::Unprocessed(t)),
            };
            for f in outward_faces(v, orient) {
                let on = self.p.common_faces(&f);
                if on == 0 {
                    continue;
                }
                let bit = on.trailing_zeros() as u8;
                self.box_patch(f, bit, inside_all, &mut out)?;
                while out.source.len() < out.tris.len() {
                    out.source.push(t);
                }
            }
        }
        Ok(out)
    }

    /// The part of box face triangle `f` (outward order) inside the workspace.
    fn box_patch(
        &mut self,
        f: [u32; 3],
        bit: u8,
        inside_all: bool,
        out: &mut Assembled,
    ) -> Result<(), MeshInconsistency> {
        let m: [bool; 3] = if inside_all {
            [true; 3]
        } else {
            let mut m = [false; 3];
            for (k, &n) in f.iter().enumerate() {
                m[k] = self
                    .known_member(n)
                    .ok_or(MeshInconsistency::NodeWithoutMembership(n))?;
            }
            m
        };
        let trace = if inside_all {
            None
        } else {
            Some(
                self.faces
                    .get(&face_key(f))
                    .map(|(_, t)| t.clone())
                    .ok_or(MeshInconsistency::BoxFaceWithoutTrace)?,
            )
        };
        let Some(trace) = trace.filter(|t| !t.arcs.is_empty()) else {
            if m.iter().all(|&x| x) {
                let p = f.map(|n| self.node_point(n));
                out.tris.push(p);
                out.labels.push(Label::Box(bit));
            }
            return Ok(());
        };
        // The face's boundary in walking order: nodes (inside or not) and crossings.
        let mut items: Vec<(u32, Option<bool>)> = Vec::with_capacity(7);
        let mut inside = m[0];
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            items.push((self.node_point(a), None));
            for x in self.cached_switches(a, b, m[k] != m[(k + 1) % 3])? {
                inside = !inside;
                items.push((x, Some(inside)));
            }
        }
        let node_inside = |i: usize| m[items[..=i].iter().filter(|x| x.1.is_none()).count() - 1];
        // Each exit's way back to an entry: along its arc (reversed), or, at the floor, a
        // plain segment to the previous entry.
        let back = |y: u32| -> Option<(Vec<u32>, u32)> {
            trace.arcs.iter().find_map(|a| {
                if a.ends[1] == y {
                    Some((a.mid.iter().rev().copied().collect(), a.ends[0]))
                } else if a.ends[0] == y {
                    Some((a.mid.clone(), a.ends[1]))
                } else {
                    None
                }
            })
        };
        let n = items.len();
        let mut visited = vec![false; n];
        let mut polys: Vec<Vec<u32>> = Vec::new();
        for s0 in 0..n {
            if items[s0].1 != Some(true) || visited[s0] {
                continue;
            }
            let mut poly = Vec::new();
            let mut k = s0;
            for _ in 0..2 * n {
                visited[k] = true;
                poly.push(items[k].0);
                // Along the boundary to the exit, taking the inside nodes.
                let mut j = (k + 1) % n;
                while items[j].1.is_none() {
                    if node_inside(j) {
                        poly.push(items[j].0);
                    }
                    j = (j + 1) % n;
                }
                if items[j].1 != Some(false) {
                    return Err(MeshInconsistency::BoxCrossingsDoNotAlternate);
                }
                poly.push(items[j].0);
                let (crease, x) = back(items[j].0).ok_or(MeshInconsistency::BoxExitWithoutArc)?;
                poly.extend(crease);
                k = items
                    .iter()
                    .position(|it| it.0 == x)
                    .ok_or(MeshInconsistency::BoxArcOffFace)?;
                if k == s0 {
                    break;
                }
            }
            polys.push(poly);
        }
        let axis = (bit / 2) as usize;
        let hi = bit % 2 == 1;
        let uv = |p: u32, this: &Self| {
            let q = this.points[p as usize].q;
            [q[(axis + 1) % 3], q[(axis + 2) % 3]]
        };
        let sign = if hi { 1.0 } else { -1.0 };
        for poly in polys {
            let pts: Vec<[f64; 2]> = poly.iter().map(|&p| uv(p, self)).collect();
            for tri in ear_clip(&pts, sign).ok_or_else(|| {
                MeshInconsistency::BoxPatchNotTriangulable(self.points[poly[0] as usize].q)
            })? {
                out.tris.push(tri.map(|i| poly[i]));
                out.labels.push(Label::Box(bit));
            }
        }
        Ok(())
    }

    /// The crossings of edge `(a, b)` from the cache, from `a` to `b` (at the floor, an edge
    /// with more than its nodes allow uses its middle crossing, or none, by parity).
    fn cached_switches(&self, a: u32, b: u32, differ: bool) -> Result<Vec<u32>, MeshInconsistency> {
        let key = edge_key(a, b);
        let gens = self.generations([key.0, key.1]);
        let r = match self.edges.get(&key) {
            Some((g, r)) if *g == gens => r,
            _ if !differ => return Ok(Vec::new()),
            _ => return Err(MeshInconsistency::BoxEdgeWithoutCrossing(a, b)),
        };
        let n = r.switches.len();
        let mut pts: Vec<u32> = if n <= 2 && (n % 2 == 1) == differ {
            r.switches.iter().map(|s| s.point).collect()
        } else if differ {
            vec![r.switches[n / 2].point]
        } else {
            Vec::new()
        };
        if a > b {
            pts.reverse();
        }
        Ok(pts)
    }
}

/// Ear clipping of a simple polygon, counter-clockwise when `sign` is 1 (clockwise when −1):
/// the triangles as index triples, in the polygon's orientation; `None` when no ear is found.
pub(super) fn ear_clip(p: &[[f64; 2]], sign: f64) -> Option<Vec<[usize; 3]>> {
    let mut idx: Vec<usize> = (0..p.len()).collect();
    let mut out = Vec::with_capacity(p.len().saturating_sub(2));
    while idx.len() > 3 {
        let n = idx.len();
        let ear = (0..n).find(|&i| {
            let (a, b, c) = (idx[(i + n - 1) % n], idx[i], idx[(i + 1) % n]);
            if !(sign * orient2(p[a], p[b], p[c]) > 0.0) {
                return false;
            }
            // No other vertex in the closed triangle.
            idx.iter().all(|&d| {
                if d == a || d == b || d == c {
                    return true;
                }
                let s1 = sign * orient2(p[a], p[b], p[d]);
                let s2 = sign * orient2(p[b], p[c], p[d]);
                let s3 = sign * orient2(p[c], p[a], p[d]);
                !(s1 >= 0.0 && s2 >= 0.0 && s3 >= 0.0)
            })
        })?;
        let (a, b, c) = (idx[(ear + n - 1) % n], idx[ear], idx[(ear + 1) % n]);
        out.push([a, b, c]);
        idx.remove(ear);
    }
    if idx.len() == 3 {
        if !(sign * orient2(p[idx[0]], p[idx[1]], p[idx[2]]) > 0.0) {
            return None;
        }
        out.push([idx[0], idx[1], idx[2]]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ear_clipping_keeps_orientation_and_area() {
        // A non-convex pentagon, counter-clockwise.
        let p = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [1.0, 0.5], [0.0, 2.0]];
        let t = ear_clip(&p, 1.0).unwrap();
        assert_eq!(t.len(), 3);
        let area: f64 = t
            .iter()
            .map(|&[a, b, c]| orient2(p[a], p[b], p[c]) / 2.0)
            .sum();
        assert!((area - 2.5).abs() < 1e-12, "{area}");
        assert!(t.iter().all(|&[a, b, c]| orient2(p[a], p[b], p[c]) > 0.0));
        let rev: Vec<[f64; 2]> = p.iter().rev().copied().collect();
        assert_eq!(ear_clip(&rev, -1.0).unwrap().len(), 3);
        assert!(ear_clip(&rev, 1.0).is_none());
    }
}
