//! The second line: every mesh is checked before it is returned, by means that do not rely on
//! how it was made.
//!
//! - **Topology** by parry's half-edge structure (`TriMesh::new`, then `set_flags`, which
//!   reports what `with_flags` swallows) and our own checks: every half-edge has its twin, every
//!   vertex star is one fan, no triangle has zero area, the volume is positive.
//! - **No crossing pair**, with exact orientation predicates on the f64 vertices: two triangles
//!   sharing no vertex must not meet at all, two sharing one vertex must meet only there, two
//!   sharing an edge must not fold onto each other. Every pair whose boxes meet is tested (a
//!   bounding-volume hierarchy finds them, `boxes`).
//! - **Vertices on their surfaces**: on every minor they are labelled with (first-order distance
//!   at most [`MESH_ON_SURFACE`] of the diagonal, or the minor's value within rounding where its
//!   gradient vanishes) and exactly on their box faces.
//! - **f32**: every vertex distinct and every triangle with an area once rounded to f32 (the
//!   binary STL read back and merged by position is the same mesh), and no two vertices
//!   closer than [`MIN_SEPARATION_FRACTION`] of the box diagonal.
//! - **Cuts** (in [`run`]): the mesh cut at [`CUT_HEIGHTS`] heights and just above every
//!   effective anchor's height in the box agrees with the exact slice (see [`MeshCut`]).

use super::boxes::{triangle_box, BoxIndex};
use super::collapse::root;
use super::geom::{min_angle, triangles_cross};
use super::partition::FxMap;
use super::{
    Mesh, MeshCut, MeshError, MeshInconsistency, Surface, CUT_HEIGHTS, MESH_ON_SURFACE, THIN_SHARE,
};
use crate::kinematics::Frame;
use crate::poly::{cross, lerp, norm, sub};
use crate::robot::Robot;
use crate::slice::{compute_slice, Axis, SliceResult, SliceSpec};
use crate::tolerance::DEFAULT_TOLERANCE_FRACTION;

/// A vertex whose minor's value is below this fraction of the minor's magnitude is on it
/// whatever the gradient (at a singular point of the zero set `|Δ|/‖∇Δ‖` means nothing): about
/// a thousand roundings of the cubic's evaluation.
const ON_MINOR_VALUE: f64 = 1e-13;

/// No two vertices closer than this fraction of the box diagonal (a reader that merges
/// vertices by position, in f32 or on a grid, then keeps the mesh closed).
pub const MIN_SEPARATION_FRACTION: f64 = 1e-7;

/// The cut planes sit this fraction of the box's height above an effective anchor's height
/// (exactly at it, a horizontal face of the mesh would lie in the plane).
const ABOVE_ANCHOR: f64 = 1e-6;

/// The slices the cuts are compared with are traced to this fraction of the mesh's tolerance
/// (or finer, see [`CutSlices::new`]).
const SLICE_TOLERANCE: f64 = 0.25;

/// A surface meets a cut plane no more steeply than this sine in the allowance (a nearly
/// horizontal surface moves the cut far for a small error across it).
const MIN_STEEPNESS: f64 = 0.05;

/// The allowance for a cut's area: this many times the tolerance (over the steepness) per
/// metre of the slice's boundary.
const CUT_ALLOWANCE: f64 = 2.0;

/// Checks a mesh: closed and manifold (every directed edge once, with its reverse once),
/// no repeated vertex in a triangle, no triangle without area, no two triangles crossing, every
/// vertex on its labelled surfaces, every vertex distinct and every triangle with an area in
/// f32, and a positive volume when not empty. An error names the first violation.
pub fn check_mesh(mesh: &Mesh) -> Result<(), MeshError> {
    let bad = |e: MeshInconsistency| Err(MeshError::Inconsistent(e));
    let at = |v: u32| mesh.vertices[v as usize];
    for (i, t) in mesh.triangles.iter().enumerate() {
        let [a, b, c] = t.map(|v| mesh.vertices[v as usize]);
        if t[0] == t[1]
            || t[1] == t[2]
            || t[0] == t[2]
            || !(norm(cross(sub(b, a), sub(c, a))) > 0.0)
        {
            return bad(MeshInconsistency::DegenerateTriangle {
                index: i,
                at: at(t[0]),
                label: mesh.labels[i],
            });
        }
    }
    if mesh.triangles.is_empty() {
        return Ok(());
    }
    topology(mesh)?;
    surfaces(mesh)?;
    f32_safe(mesh)?;
    let separation = min_vertex_distance(&mesh.vertices);
    if separation < MIN_SEPARATION_FRACTION * mesh.diagonal() {
        return bad(MeshInconsistency::VerticesTooClose { separation });
    }
    if let Some((i, j)) = first_crossing(&mesh.vertices, &mesh.triangles) {
        return bad(MeshInconsistency::Crossing {
            first: i,
            first_label: mesh.labels[i],
            second: j,
            second_label: mesh.labels[j],
            near: at(mesh.triangles[i][0]),
        });
    }
    if !(mesh.volume() > 0.0) {
        return bad(MeshInconsistency::NotOutward {
            volume: mesh.volume(),
        });
    }
    Ok(())
}

/// The binary STL keeps f32: every vertex must stay distinct after rounding (so the file, read
/// back and merged by position, is the same closed, manifold, oriented mesh) and every
/// triangle keep an area.
fn f32_safe(mesh: &Mesh) -> Result<(), MeshError> {
    let key = |p: [f64; 3]| p.map(|x| (x as f32).to_bits());
    let mut seen: FxMap<[u32; 3], u32> = FxMap::default();
    for (i, &p) in mesh.vertices.iter().enumerate() {
        if let Some(&j) = seen.get(&key(p)) {
            let q = mesh.vertices[j as usize];
            return Err(MeshError::Inconsistent(MeshInconsistency::SameInF32 {
                first: p,
                second: q,
            }));
        }
        seen.insert(key(p), i as u32);
    }
    for (i, t) in mesh.triangles.iter().enumerate() {
        let [a, b, c] = t.map(|v| mesh.vertices[v as usize].map(|x| x as f32 as f64));
        if !(norm(cross(sub(b, a), sub(c, a))) > 0.0) {
            return Err(MeshError::Inconsistent(MeshInconsistency::NoAreaInF32 {
                index: i,
                label: mesh.labels[i],
            }));
        }
    }
    Ok(())
}

/// Topology by parry and our own fan test.
fn topology(mesh: &Mesh) -> Result<(), MeshError> {
    let bad = |e: MeshInconsistency| Err(MeshError::Inconsistent(e));
    let at = |v: u32| mesh.vertices[v as usize];
    let vertices = mesh
        .vertices
        .iter()
        .map(|p| parry3d_f64::math::Vector::new(p[0], p[1], p[2]))
        .collect();
    let mut trimesh = parry3d_f64::shape::TriMesh::new(vertices, mesh.triangles.clone())
        .map_err(|e| MeshError::Inconsistent(MeshInconsistency::Parry(e)))?;
    use parry3d_f64::shape::{TopologyError, TriMeshFlags};
    if let Err(e) = trimesh.set_flags(TriMeshFlags::HALF_EDGE_TOPOLOGY | TriMeshFlags::ORIENTED) {
        return bad(match e {
            TopologyError::BadAdjacentTrianglesOrientation {
                edge,
                triangle1,
                triangle2,
            } => MeshInconsistency::SameDirection {
                edge,
                at: at(edge.0),
                triangles: [triangle1, triangle2],
                labels: [
                    mesh.labels[triangle1 as usize],
                    mesh.labels[triangle2 as usize],
                ],
            },
            e => MeshInconsistency::Topology(e),
        });
    }
    let Some(topology) = trimesh.topology() else {
        return bad(MeshInconsistency::NoTopology);
    };
    let half_edges = &topology.half_edges;
    if let Some(h) = half_edges.iter().find(|h| h.twin == u32::MAX) {
        let next = half_edges[h.next as usize].vertex;
        return bad(MeshInconsistency::NoTwin {
            from: h.vertex,
            to: next,
            at: at(h.vertex),
        });
    }
    let mut degree = vec![0u32; mesh.vertices.len()];
    for h in half_edges {
        degree[h.vertex as usize] += 1;
    }
    for (v, tv) in topology.vertices.iter().enumerate() {
        if degree[v] == 0 {
            continue;
        }
        let (start, mut h, mut turns) = (tv.half_edge, tv.half_edge, 0u32);
        loop {
            h = half_edges[half_edges[h as usize].twin as usize].next;
            turns += 1;
            if h == start || turns > degree[v] {
                break;
            }
        }
        if turns != degree[v] {
            return bad(MeshInconsistency::SeparateFans {
                vertex: v,
                at: at(v as u32),
            });
        }
    }
    Ok(())
}

/// Every vertex on its labelled minors and box faces.
fn surfaces(mesh: &Mesh) -> Result<(), MeshError> {
    let limit = MESH_ON_SURFACE * mesh.diagonal();
    for (v, on) in mesh.vertices.iter().zip(&mesh.vertex_surfaces) {
        for s in on {
            match *s {
                Surface::Minor(k) => {
                    let d = mesh.minor_distance(k, *v);
                    let value = mesh.polys.polys[k].eval(mesh.polys.normalized(*v)).abs();
                    if d > limit && value > ON_MINOR_VALUE * mesh.polys.magnitude[k] {
                        return Err(MeshError::Inconsistent(MeshInconsistency::OffMinor {
                            at: *v,
                            on: on.clone(),
                            distance: d,
                            minor: k,
                        }));
                    }
                }
                Surface::Box(f) => {
                    let (axis, hi) = f.axis();
                    if v[axis] != mesh.bounds[axis][hi as usize] {
                        return Err(MeshError::Inconsistent(MeshInconsistency::OffBoxFace {
                            face: f,
                        }));
                    }
                }
            }
        }
    }
    Ok(())
}

/// The smallest distance between two vertices: every vertex's nearest other vertex in a
/// k-d tree, pruned by the smallest distance so far (a subtree farther than it cannot hold a
/// closer pair; exact: the same distances as all pairs, the pruning compares squares of
/// box gaps that are lower bounds of them).
pub(super) fn min_vertex_distance(v: &[[f64; 3]]) -> f64 {
    if v.len() < 2 {
        return f64::INFINITY;
    }
    let tree = KdTree::new(v);
    let mut best = f64::INFINITY;
    let mut stack = Vec::new();
    for (i, &p) in v.iter().enumerate() {
        stack.clear();
        stack.push(0u32);
        while let Some(n) = stack.pop() {
            let node = &tree.nodes[n as usize];
            let gap2: f64 = (0..3)
                .map(|k| {
                    let d = (node.lo[k] - p[k]).max(p[k] - node.hi[k]).max(0.0);
                    d * d
                })
                .sum();
            // The gap's square is at most the true distance's square in floating point too
            // (each term is a rounded square of a difference no larger than the coordinate
            // gap); a margin keeps rounding from pruning a pair at exactly `best`.
            if gap2 > best * best * (1.0 + 1e-9) {
                continue;
            }
            match node.children {
                Some((a, b)) => {
                    stack.push(a);
                    stack.push(b);
                }
                None => {
                    for &j in &tree.order[node.start as usize..node.end as usize] {
                        if j as usize != i {
                            best = best.min(norm(sub(p, v[j as usize])));
                        }
                    }
                }
            }
        }
    }
    best
}

/// A k-d tree of points: boxes split at the median of their widest axis down to
/// [`KD_LEAF`] points.
struct KdTree {
    order: Vec<u32>,
    nodes: Vec<KdNode>,
}

/// Points in a leaf of [`KdTree`].
const KD_LEAF: usize = 8;

struct KdNode {
    lo: [f64; 3],
    hi: [f64; 3],
    start: u32,
    end: u32,
    children: Option<(u32, u32)>,
}

impl KdTree {
    fn new(v: &[[f64; 3]]) -> KdTree {
        let mut tree = KdTree {
            order: (0..v.len() as u32).collect(),
            nodes: Vec::new(),
        };
        tree.build(v, 0, v.len());
        tree
    }

    fn build(&mut self, v: &[[f64; 3]], start: usize, end: usize) -> u32 {
        let (lo, hi) = bounding_box_of(v, &self.order[start..end]);
        let id = self.nodes.len() as u32;
        self.nodes.push(KdNode {
            lo,
            hi,
            start: start as u32,
            end: end as u32,
            children: None,
        });
        if end - start > KD_LEAF {
            let axis = (0..3)
                .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
                .unwrap_or(0);
            let mid = (start + end) / 2;
            self.order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
                v[a as usize][axis]
                    .total_cmp(&v[b as usize][axis])
                    .then(a.cmp(&b))
            });
            let a = self.build(v, start, mid);
            let b = self.build(v, mid, end);
            self.nodes[id as usize].children = Some((a, b));
        }
        id
    }
}

fn bounding_box_of(v: &[[f64; 3]], ids: &[u32]) -> ([f64; 3], [f64; 3]) {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for &i in ids {
        for k in 0..3 {
            lo[k] = lo[k].min(v[i as usize][k]);
            hi[k] = hi[k].max(v[i as usize][k]);
        }
    }
    (lo, hi)
}

/// The first pair of triangles (in index order) that cross.
pub(super) fn first_crossing(v: &[[f64; 3]], tris: &[[u32; 3]]) -> Option<(usize, usize)> {
    let pairs = crossing_pairs(v, tris, 1);
    pairs.first().copied()
}

/// The pairs of triangles that cross, up to `limit` of them, in index order.
pub(super) fn crossing_pairs(
    v: &[[f64; 3]],
    tris: &[[u32; 3]],
    limit: usize,
) -> Vec<(usize, usize)> {
    let n = tris.len();
    if n < 2 {
        return Vec::new();
    }
    let index = BoxIndex::new(
        tris.iter()
            .map(|t| triangle_box(t.map(|i| v[i as usize])))
            .collect(),
    );
    let mut near = Vec::new();
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    for i in 0..n {
        index.query(&index.bounds(i as u32), &mut near);
        pairs.extend(
            near.iter()
                .filter(|&&j| j as usize > i)
                .map(|&j| (i as u32, j)),
        );
    }
    let mut out = Vec::new();
    for (a, b) in pairs {
        if triangles_cross(v, tris[a as usize], tris[b as usize]) {
            out.push((a as usize, b as usize));
            if out.len() >= limit {
                break;
            }
        }
    }
    out
}

/// The mesh's cross-section by the plane z = h: its signed area and its loops' areas, each
/// vertex exactly above the plane or below (a vertex at h counts as above).
pub(super) fn cross_section(mesh: &Mesh, h: f64) -> (f64, Vec<f64>) {
    // Segments keyed by the mesh edges they join, directed with the region on the left.
    let above = |p: [f64; 3]| p[2] >= h;
    let mut next: FxMap<(u32, u32), (u32, u32)> = FxMap::default();
    let mut point: FxMap<(u32, u32), [f64; 2]> = FxMap::default();
    let c = mesh.bounds.map(|b| (b[0] + b[1]) / 2.0);
    let at = |a: u32, b: u32| -> [f64; 2] {
        let (p, q) = (mesh.vertices[a as usize], mesh.vertices[b as usize]);
        let t = (h - p[2]) / (q[2] - p[2]);
        let x = lerp(p, q, t);
        [x[0] - c[0], x[1] - c[1]]
    };
    for t in &mesh.triangles {
        let p = t.map(|i| mesh.vertices[i as usize]);
        let up = p.map(above);
        // The edges that cross, in the triangle's order: (i, i+1).
        let (mut crossing, mut n) = ([0usize; 3], 0);
        for i in 0..3 {
            if up[i] != up[(i + 1) % 3] {
                crossing[n] = i;
                n += 1;
            }
        }
        if n != 2 {
            continue;
        }
        let key = |i: usize| {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            (a.min(b), a.max(b))
        };
        // Walking the triangle's boundary counter-clockwise (seen from outside), the region
        // below the plane... the cut runs from the edge going up to the edge going down.
        let (e_up, e_down) = if !up[crossing[0]] {
            (crossing[0], crossing[1])
        } else {
            (crossing[1], crossing[0])
        };
        let (ka, kb) = (key(e_up), key(e_down));
        point.insert(ka, at(ka.0, ka.1));
        point.insert(kb, at(kb.0, kb.1));
        // With outward normals, the inside lies left of the direction from the downward edge
        // to the upward one, seen from above.
        next.insert(kb, ka);
    }
    let mut area = 0.0;
    let mut loops = Vec::new();
    let mut seen: FxMap<(u32, u32), bool> = FxMap::default();
    let mut keys: Vec<(u32, u32)> = next.keys().copied().collect();
    keys.sort_unstable();
    for start in keys {
        if seen.contains_key(&start) {
            continue;
        }
        let mut a = 0.0;
        let mut cur = start;
        loop {
            seen.insert(cur, true);
            let Some(&n) = next.get(&cur) else { break };
            let (p, q) = (point[&cur], point[&n]);
            a += (p[0] * q[1] - p[1] * q[0]) / 2.0;
            cur = n;
            if cur == start {
                break;
            }
        }
        area += a;
        loops.push(a);
    }
    (area, loops)
}

/// Computes the measures of `mesh` (deviation, angles, edges, separation), checks it, and
/// compares its cuts with exact slices.
pub(super) fn run(mesh: &mut Mesh, slices: &CutSlices, deviation: f64) -> Result<(), MeshError> {
    let (mut angle, mut edge) = (f64::INFINITY, f64::INFINITY);
    for (t, l) in mesh.triangles.iter().zip(&mesh.labels) {
        let p = t.map(|i| mesh.vertices[i as usize]);
        angle = angle.min(min_angle(p));
        for i in 0..3 {
            edge = edge.min(norm(sub(p[i], p[(i + 1) % 3])));
        }
        let _ = l;
    }
    let empty = mesh.triangles.is_empty();
    mesh.stats.max_deviation = if empty { 0.0 } else { deviation };
    mesh.stats.min_angle_deg = if empty { 0.0 } else { angle.to_degrees() };
    mesh.stats.min_edge = if empty { 0.0 } else { edge };
    mesh.stats.min_vertex_distance = if empty {
        0.0
    } else {
        min_vertex_distance(&mesh.vertices)
    };
    check_mesh(mesh)?;
    mesh.stats.cuts = cuts(mesh, slices)?;
    Ok(())
}

/// The heights the mesh is cut at, each with whether it is one of the [`CUT_HEIGHTS`] evenly
/// spaced ones (the others sit just above an effective anchor's height inside the box).
fn cut_heights(bounds: &[[f64; 2]; 3], frame: &Frame) -> Vec<(f64, bool)> {
    let [z0, z1] = bounds[2];
    let mut hs: Vec<(f64, bool)> = (0..CUT_HEIGHTS)
        .map(|i| (z0 + (z1 - z0) * (i as f64 + 0.5) / CUT_HEIGHTS as f64, true))
        .collect();
    for a in frame.effective_anchors() {
        let h = a[2] + ABOVE_ANCHOR * (z1 - z0);
        if h > z0 && h < z1 && !hs.iter().any(|&(x, _)| (x - h).abs() <= 1e-12 * (z1 - z0)) {
            hs.push((h, false));
        }
    }
    hs.sort_by(|a, b| a.0.total_cmp(&b.0));
    hs
}

/// The exact slices the mesh's cuts are compared with, computed before the mesh (they do not
/// depend on it): at the heights of [`cut_heights`], over the mesh's box, traced to
/// [`SLICE_TOLERANCE`] of the mesh's tolerance or a slice's default, whichever is finer.
pub(super) struct CutSlices {
    /// Height, whether it is evenly spaced, and the slice there.
    slices: Vec<(f64, bool, SliceResult)>,
}

impl CutSlices {
    /// Slices `robot` at the cut heights of the box `bounds` (whose diagonal is `diag`).
    pub(super) fn new(
        robot: &Robot,
        orientation: [f64; 3],
        frame: &Frame,
        bounds: &[[f64; 2]; 3],
        diag: f64,
        tol: f64,
    ) -> Result<CutSlices, MeshError> {
        // No coarser than a slice's default (1e-5 of the box diagonal): a slice drops regions
        // narrower than its tolerance, and the thin test must see them (four cables with two
        // anchors 1e-6 m apart: a needle of a workspace that slices at 2.6e-4 m show as empty).
        let slice_tol = (SLICE_TOLERANCE * tol).min(DEFAULT_TOLERANCE_FRACTION * diag);
        let mut slices = Vec::new();
        for (h, even) in cut_heights(bounds, frame) {
            let spec = SliceSpec {
                fixed: Some((Axis::Z, h)),
                orientation_deg: orientation,
                bounds: Some([bounds[0][0], bounds[0][1], bounds[1][0], bounds[1][1]]),
                tolerance: Some(slice_tol),
                faces: false,
                feasible: None,
            };
            let slice = compute_slice(robot, &spec).map_err(|e| MeshError::CutSlice {
                height: h,
                source: Box::new(e),
            })?;
            slices.push((h, even, slice));
        }
        Ok(CutSlices { slices })
    }

    /// Refuses a workspace the tolerance cannot mesh: when more than [`THIN_SHARE`] of the
    /// evenly spaced slices' area lies in regions narrower than the tolerance (width
    /// 2·area/perimeter), a mesh within the tolerance of such a sliver can miss most of its
    /// volume (a random 7-cable robot whose workspace is 0.1 mm wide, meshed at 1.7 mm, kept
    /// 69 % of it), so none is made. The error names the coarsest tolerance that would leave at
    /// most that share narrower than itself.
    pub(super) fn refuse_thin(&self, tol: f64, min_tol: f64) -> Result<(), MeshError> {
        let mut regions: Vec<(f64, f64)> = Vec::new();
        for (_, even, s) in &self.slices {
            if !*even {
                continue;
            }
            for r in &s.workspace.regions {
                let perimeter: f64 = r
                    .outer
                    .iter()
                    .chain(r.holes.iter().flatten())
                    .map(|a| polyline_length(&a.points))
                    .sum();
                if r.area > 0.0 && perimeter > 0.0 {
                    regions.push((2.0 * r.area / perimeter, r.area));
                }
            }
        }
        let Some(t) = Thin::of(regions, tol) else {
            return Ok(());
        };
        Err(MeshError::ThinnerThanTolerance {
            tolerance: tol,
            share: t.share,
            narrowest: t.narrowest,
            needed: t.needed,
            finest: min_tol,
        })
    }
}

/// The tolerance a thin-pieces refusal advises, as a fraction of the width that would leave at
/// most [`THIN_SHARE`] narrower than the tolerance: the widths are measured on the refused mesh,
/// which can be off by a good part of the tolerance, so advising that width itself can be
/// refused again (a sheet 1.43 mm thick, refused at 1.52 mm, was refused at the 1.4 mm advised).
const PIECE_ADVICE: f64 = 0.5;

/// Refuses a mesh whose pieces (connected components, before the specks are dropped) hold more
/// than [`THIN_SHARE`] of its volume in pieces narrower than the tolerance (2·volume/area): the
/// second line behind [`CutSlices::refuse_thin`], for a workspace that lies between the cut
/// heights (a random 8-cable robot's, 0.4 mm wide at a 1.9 mm tolerance, in pieces all below
/// the cut heights but one: meshed at 56 % of its volume, exit 0). `pieces` are (width,
/// volume) in metres; pieces of negative volume (the walls of cavities) are left out.
pub(super) fn refuse_thin_pieces(
    pieces: &[(f64, f64)],
    tol: f64,
    min_tol: f64,
) -> Result<(), MeshError> {
    let solid: Vec<(f64, f64)> = pieces.iter().copied().filter(|p| p.1 > 0.0).collect();
    let Some(t) = Thin::of(solid, tol) else {
        return Ok(());
    };
    Err(MeshError::ThinPieces {
        tolerance: tol,
        share: t.share,
        narrowest: t.narrowest,
        needed: PIECE_ADVICE * t.needed,
        finest: min_tol,
    })
}

/// The verdict of a thin test over (width, weight) items: more than [`THIN_SHARE`] of the
/// weight narrower than the tolerance.
struct Thin {
    /// The share of the weight narrower than the tolerance.
    share: f64,
    /// The narrowest item's width.
    narrowest: f64,
    /// The coarsest tolerance that leaves at most [`THIN_SHARE`] of the weight narrower than
    /// itself: the narrowest width above which that share begins.
    needed: f64,
}

impl Thin {
    /// `None` when at most [`THIN_SHARE`] of the weight is narrower than `tol` (or there is no
    /// weight).
    fn of(mut items: Vec<(f64, f64)>, tol: f64) -> Option<Thin> {
        let total: f64 = items.iter().map(|r| r.1).sum();
        let share = narrow_share(&items, tol, total)?;
        if share <= THIN_SHARE {
            return None;
        }
        items.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut below = 0.0;
        let mut needed = items[0].0;
        for &(w, a) in &items {
            needed = w;
            if below + a > THIN_SHARE * total {
                break;
            }
            below += a;
        }
        Some(Thin {
            share,
            narrowest: items[0].0,
            needed,
        })
    }
}

/// The share of `total` in regions (width, area) narrower than `tol`; `None` without area.
fn narrow_share(regions: &[(f64, f64)], tol: f64, total: f64) -> Option<f64> {
    (total > 0.0).then(|| {
        regions
            .iter()
            .filter(|r| r.0 < tol)
            .map(|r| r.1)
            .sum::<f64>()
            / total
    })
}

/// How many groups `regions` make when those whose boundaries come within `reach` of each
/// other are joined.
fn touching_groups(regions: &[&crate::slice::arrangement::Region], reach: f64) -> usize {
    let segments: Vec<Vec<[[f64; 2]; 2]>> = regions
        .iter()
        .map(|r| {
            r.outer
                .iter()
                .chain(r.holes.iter().flatten())
                .flat_map(|a| a.points.windows(2).map(|w| [w[0], w[1]]))
                .collect()
        })
        .collect();
    let bbox = |s: &[[[f64; 2]; 2]]| {
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for p in s.iter().flatten() {
            b = [
                b[0].min(p[0]),
                b[1].min(p[1]),
                b[2].max(p[0]),
                b[3].max(p[1]),
            ];
        }
        b
    };
    let boxes: Vec<[f64; 4]> = segments.iter().map(|s| bbox(s)).collect();
    let mut parent: Vec<u32> = (0..regions.len() as u32).collect();
    for i in 0..regions.len() {
        for j in i + 1..regions.len() {
            let (a, b) = (boxes[i], boxes[j]);
            if a[0] - reach > b[2]
                || b[0] - reach > a[2]
                || a[1] - reach > b[3]
                || b[1] - reach > a[3]
            {
                continue;
            }
            let near = segments[i]
                .iter()
                .any(|s| segments[j].iter().any(|t| segment_distance(s, t) <= reach));
            if near {
                let (ri, rj) = (root(&mut parent, i as u32), root(&mut parent, j as u32));
                parent[ri.max(rj) as usize] = ri.min(rj);
            }
        }
    }
    (0..regions.len() as u32)
        .filter(|&i| root(&mut parent, i) == i)
        .count()
}

/// The distance between two segments that do not cross (region boundaries): the least from an
/// end of one to the other.
fn segment_distance(s: &[[f64; 2]; 2], t: &[[f64; 2]; 2]) -> f64 {
    let d = crate::poly::seg_point_distance;
    d(t[0], t[1], s[0])
        .min(d(t[0], t[1], s[1]))
        .min(d(s[0], s[1], t[0]))
        .min(d(s[0], s[1], t[1]))
}

fn polyline_length(p: &[[f64; 2]]) -> f64 {
    p.windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

/// Compares the mesh's cross-sections with exact slices: the areas must agree within the
/// allowance (twice the tolerance over the steepness per metre of slice boundary, plus the
/// slice's own tolerance) and the regions larger than their own allowance must be as many, but
/// that regions of the slice within twice the tolerance of each other may be one in the mesh.
fn cuts(mesh: &Mesh, slices: &CutSlices) -> Result<Vec<MeshCut>, MeshError> {
    let tol = mesh.tolerance;
    let mut out = Vec::new();
    for (h, _, slice) in &slices.slices {
        let h = *h;
        let (area, loops) = cross_section(mesh, h);
        // The allowance along each arc of the slice: the tolerance over the steepness with
        // which its surface crosses the plane.
        let steep = |k: usize, p: [f64; 2]| {
            let q = mesh.polys.normalized([p[0], p[1], h]);
            let (_, g) = mesh.polys.polys[k].grad(q);
            let gn = norm(g);
            if gn > 0.0 {
                (g[0].hypot(g[1]) / gn).max(MIN_STEEPNESS)
            } else {
                MIN_STEEPNESS
            }
        };
        let mut allowance = 0.0;
        for r in &slice.workspace.regions {
            let mut own = 0.0;
            for arc in r.outer.iter().chain(r.holes.iter().flatten()) {
                for w in arc.points.windows(2) {
                    let len = polyline_length(w);
                    let s = match arc.label {
                        crate::slice::arrangement::ArcLabel::Minor(k) => {
                            steep(k, [(w[0][0] + w[1][0]) / 2.0, (w[0][1] + w[1][1]) / 2.0])
                        }
                        _ => 1.0,
                    };
                    own += len * (CUT_ALLOWANCE * tol / s + slice.tolerance);
                }
            }
            allowance += own;
        }
        // A cross-section's loop counts as a region when larger than the allowance of a loop
        // its size (a circle of that area).
        let region = |a: f64| {
            let perimeter = 2.0 * (std::f64::consts::PI * a.abs()).sqrt();
            a > perimeter * CUT_ALLOWANCE * tol / MIN_STEEPNESS
        };
        let mesh_regions = loops.iter().filter(|&&a| region(a)).count();
        // A loop too small to count as a region (a wedge thinner than the tolerance, cut just
        // above an anchor plane) is within the tolerance of nothing: its area is allowed too.
        allowance += loops
            .iter()
            .filter(|&&a| !region(a))
            .map(|a| a.abs())
            .sum::<f64>();
        let counted: Vec<&crate::slice::arrangement::Region> = slice
            .workspace
            .regions
            .iter()
            .filter(|r| {
                let perimeter = 2.0 * (std::f64::consts::PI * r.area.abs()).sqrt();
                r.area > perimeter * CUT_ALLOWANCE * tol / MIN_STEEPNESS
            })
            .collect();
        let slice_regions_loose = counted.len();
        let cut = MeshCut {
            z: h,
            mesh_area: area,
            slice_area: slice.workspace.area,
            allowance,
            mesh_regions,
            slice_regions: slice_regions_loose,
        };
        if (area - slice.workspace.area).abs() > allowance + 1e-12 * mesh.diagonal().powi(2) {
            return Err(MeshError::Inconsistent(MeshInconsistency::CutArea {
                z: h,
                mesh_area: area,
                slice_area: slice.workspace.area,
                allowed: allowance,
            }));
        }
        // Regions closer than twice the tolerance (two sectors of the workspace touching at a
        // point, where the curves of a sub-robot's minors all meet) may be one in the mesh.
        if mesh_regions != slice_regions_loose
            && !(touching_groups(&counted, 2.0 * tol)..slice_regions_loose).contains(&mesh_regions)
        {
            return Err(MeshError::Inconsistent(MeshInconsistency::CutRegions {
                z: h,
                mesh_regions,
                slice_regions: slice_regions_loose,
            }));
        }
        out.push(cut);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::poly::dot;

    /// Regions touching at a point, or closer than the reach, are one group; farther, apart
    /// (random57 of the mesh long run at the default tolerance: two sectors of its slice at
    /// z = 0.0625 touch at one vertex, and the mesh's cut joined them, exit 3).
    #[test]
    fn regions_within_the_reach_are_one_group() {
        use crate::slice::arrangement::{Arc, ArcLabel, Region};
        let square = |x: f64, y: f64| Region {
            outer: vec![Arc {
                label: ArcLabel::Minor(0),
                points: vec![
                    [x, y],
                    [x + 1.0, y],
                    [x + 1.0, y + 1.0],
                    [x, y + 1.0],
                    [x, y],
                ],
            }],
            holes: Vec::new(),
            area: 1.0,
        };
        let (a, corner, near, far) = (
            square(0.0, 0.0),
            square(1.0, 1.0),
            square(0.0, 1.0 + 1e-4),
            square(3.0, 0.0),
        );
        assert_eq!(touching_groups(&[&a, &corner], 1e-6), 1);
        assert_eq!(touching_groups(&[&a, &near], 2e-4), 1);
        assert_eq!(touching_groups(&[&a, &near], 5e-5), 2);
        assert_eq!(touching_groups(&[&a, &far, &corner], 1e-6), 2);
        assert_eq!(touching_groups(&[], 1.0), 0);
    }

    /// A thin piece with more than THIN_SHARE of the volume refuses the mesh, naming its width;
    /// below that share, or as the wall of a cavity (negative volume), it does not.
    #[test]
    fn thin_pieces_refuse_a_mesh_above_their_share() {
        let (thick, thin) = ((0.1, 1.0), (1e-4, 0.05));
        match refuse_thin_pieces(&[thick, thin], 1e-3, 1e-6) {
            Err(MeshError::ThinPieces {
                share,
                narrowest,
                needed,
                ..
            }) => {
                assert!((share - 0.05 / 1.05).abs() < 1e-12, "{share}");
                assert_eq!((narrowest, needed), (1e-4, 0.5e-4));
            }
            other => panic!("{other:?}"),
        }
        assert!(refuse_thin_pieces(&[thick, (1e-4, 0.01)], 1e-3, 1e-6).is_ok());
        assert!(refuse_thin_pieces(&[thick, (-1e-4, -0.5)], 1e-3, 1e-6).is_ok());
        assert!(refuse_thin_pieces(&[thick, thin], 1e-5, 1e-6).is_ok());
        assert!(refuse_thin_pieces(&[], 1e-3, 1e-6).is_ok());
    }

    fn v() -> Vec<[f64; 3]> {
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.2, 0.2, -0.5],
            [0.2, 0.2, 0.5],
            [0.3, 0.3, 0.0],
            [1.0, 1.0, 0.0],
            [0.5, -0.5, 0.0],
            [0.3, 0.6, 0.4],
        ]
    }

    #[test]
    fn a_piercing_edge_crosses() {
        let v = v();
        assert!(triangles_cross(&v, [0, 1, 2], [3, 4, 6]));
        // Sharing a vertex, the other triangle above the plane: no crossing.
        assert!(!triangles_cross(&v, [0, 1, 2], [0, 4, 8]));
        // Its edge from the shared vertex running through the other's inside: crossing.
        assert!(triangles_cross(&v, [0, 1, 2], [0, 4, 6]));
        // Sharing a vertex and piercing elsewhere.
        assert!(triangles_cross(&v, [0, 1, 2], [1, 3, 4]));
    }

    #[test]
    fn folded_and_flat_neighbours() {
        let v = v();
        // Across the edge (1, 2): vertex 6 on the other side (flat, fine), 5 on the same (fold).
        assert!(!triangles_cross(&v, [0, 1, 2], [2, 1, 6]));
        assert!(triangles_cross(&v, [0, 1, 2], [2, 1, 5]));
        // Not coplanar: fine.
        assert!(!triangles_cross(&v, [0, 1, 2], [2, 1, 4]));
    }

    #[test]
    fn coplanar_overlap_with_a_shared_vertex_crosses() {
        let v = v();
        assert!(triangles_cross(&v, [0, 1, 2], [0, 5, 7]));
        // Coplanar, sharing vertex 0, on the other side of edge (0, 1): no overlap.
        assert!(!triangles_cross(&v, [0, 1, 2], [0, 7, 1]));
    }

    #[test]
    fn vertex_distance_by_the_tree_matches_brute_force() {
        let mut pts = Vec::new();
        let mut s = 7u64;
        for _ in 0..500 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let a = (s >> 11) as f64 / (1u64 << 53) as f64;
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let b = (s >> 11) as f64 / (1u64 << 53) as f64;
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let c = (s >> 11) as f64 / (1u64 << 53) as f64;
            pts.push([a, b, c]);
        }
        let mut brute = f64::INFINITY;
        for i in 0..pts.len() {
            for j in i + 1..pts.len() {
                brute = brute.min(norm(sub(pts[i], pts[j])));
            }
        }
        assert_eq!(min_vertex_distance(&pts), brute);
        // Crowded the way a graded mesh is: clusters a million times smaller than the spread,
        // points on one plane (a box face), and a repeated point last.
        let n = pts.len();
        for i in 0..n {
            let p = pts[i];
            pts.push([p[0] * 1e-6, p[1] * 1e-6 + 0.5, p[2] * 1e-9]);
            pts.push([p[0], p[1], 0.0]);
        }
        for round in 0..2 {
            let mut brute = f64::INFINITY;
            for i in 0..pts.len() {
                for j in i + 1..pts.len() {
                    brute = brute.min(norm(sub(pts[i], pts[j])));
                }
            }
            assert_eq!(min_vertex_distance(&pts), brute, "round {round}");
            pts.push(pts[700]);
        }
        let _ = dot([0.0; 3], [0.0; 3]);
    }
}
