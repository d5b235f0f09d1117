//! The arrangement of traced minor curves in a slice, and the union of the sub-robots' regions.
//!
//! Curves are intersected pairwise (segment tests on the polylines, refined by Newton's method on
//! the pair to full precision) and split at the intersections into arcs. Each arc is classified
//! **exactly from signs**: at a vertex of the arc (on its curve) every other minor's sign is its
//! value's sign, and every minor vanishing there (the arc's own and any that share the curve) has
//! the sign of its gradient along the normal on either side. The closure test on those signs says
//! whether each side lies in each sub-robot's region and in the union, with no offset point and
//! no tolerance. Arcs with the region on exactly one side are its boundary; they are oriented with
//! the region on the left and chained into loops at shared vertices, turning as sharply clockwise
//! as possible so that touching regions stay separate loops.
//!
//! Guaranteed: every intersection point lies on both curves to [`crate::trace::ON_CURVE`]; loops
//! are closed, outer loops counter-clockwise and holes clockwise. Not guaranteed: intersections
//! closer together than the tolerance (near-tangencies) may be missed or merged.

use super::trace::{Branch, Rect};
use crate::minors::MinorSet;
use crate::poly::{
    curve_distance, find_node, norm2, on_curve, project, seg_point_distance, sign_of,
    vertex_distance, Poly2,
};
use crate::tolerance::*;

/// A side of the slice box, in the slice's free axes (first axis horizontal).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BoxSide {
    /// Bottom (second axis at its minimum).
    YMin,
    /// Right (first axis at its maximum).
    XMax,
    /// Top.
    YMax,
    /// Left.
    XMin,
}

impl BoxSide {
    /// Counter-clockwise order, matching the box edges (bottom, right, top, left).
    pub const CCW: [BoxSide; 4] = [BoxSide::YMin, BoxSide::XMax, BoxSide::YMax, BoxSide::XMin];

    /// The coordinate (0 = first free axis, 1 = second) that is constant along the side.
    pub fn fixed_axis(self) -> usize {
        match self {
            BoxSide::XMin | BoxSide::XMax => 0,
            BoxSide::YMin | BoxSide::YMax => 1,
        }
    }

    /// `xmin`, `xmax`, `ymin` or `ymax`.
    pub fn as_str(self) -> &'static str {
        match self {
            BoxSide::XMin => "xmin",
            BoxSide::XMax => "xmax",
            BoxSide::YMin => "ymin",
            BoxSide::YMax => "ymax",
        }
    }
}

/// What an arc lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ArcLabel {
    /// The zero set of a minor (index into [`MinorSet::minors`]).
    Minor(usize),
    /// A side of the box.
    Box(BoxSide),
}

/// A piece of a region's boundary.
#[derive(Debug, Clone, PartialEq)]
pub struct Arc {
    /// What it lies on.
    pub label: ArcLabel,
    /// Vertices in boundary order (region on the left).
    pub points: Vec<[f64; 2]>,
}

/// A connected region: one outer loop and its holes.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// Counter-clockwise outer boundary.
    pub outer: Vec<Arc>,
    /// Clockwise holes.
    pub holes: Vec<Vec<Arc>>,
    /// Area (outer minus holes), with curved arcs integrated to fourth order.
    pub area: f64,
}

/// An intersection of two minor curves.
#[derive(Debug, Clone, PartialEq)]
pub struct Intersection {
    /// The two minors, lower index first.
    pub minors: [usize; 2],
    /// The point.
    pub point: [f64; 2],
    /// A vertex of the union's boundary.
    pub active: bool,
    /// Vertex id (shared by coincident intersections).
    pub vertex: usize,
}

/// The regions of one owner (the union or one sub-robot).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Regions {
    /// The regions.
    pub regions: Vec<Region>,
    /// Total area.
    pub area: f64,
    /// Vertices of the boundary where two different minors' arcs meet, with the two minors.
    pub corners: Vec<([f64; 2], [usize; 2])>,
}

impl Regions {
    /// Whether `p` lies inside an outer loop and in none of its holes (point in polygon).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        regions_contain(&self.regions, p)
    }

    /// Distance from `p` to the nearest boundary polyline.
    pub fn boundary_distance(&self, p: [f64; 2]) -> f64 {
        boundary_distance(&self.regions, p)
    }
}

/// What the arrangement could not do cleanly; all zero on a correct run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Anomalies {
    /// Boundary chains (of the union or of a sub-robot) longer than the tolerance that did not
    /// close into a loop.
    pub open_chains: usize,
    /// Of those, chains of the union's boundary.
    pub union_open_chains: usize,
    /// Chains shorter than the tolerance that did not close (slivers at multiple points, left
    /// out of the loops).
    pub short_open_chains: usize,
    /// Holes wider than the tolerance that lie in no outer loop of their owner.
    pub orphan_holes: usize,
    /// Holes narrower than the tolerance (2·area/perimeter) that lie in no outer loop: slivers
    /// between curves closer than the tolerance, left out.
    pub sliver_holes: usize,
    /// Branch ends that stopped off the box and away from every vertex, joined to the nearest
    /// vertex within ten tolerances.
    pub joined_ends: usize,
}

/// The arrangement's results.
#[derive(Debug, Clone)]
pub struct Arrangement {
    /// What could not be done cleanly.
    pub anomalies: Anomalies,
    /// All pairwise intersections in the box.
    pub intersections: Vec<Intersection>,
    /// The union of the sub-robots' regions.
    pub workspace: Regions,
    /// Per sub-robot, its region.
    pub sub_robots: Vec<Regions>,
    /// Faces of the arrangement (when asked for): outer loop, how many sub-robots contain the face,
    /// and the loop's area. Nested faces have smaller area, so painting in the given order
    /// (decreasing area) draws each face correctly.
    pub faces: Vec<Face>,
}

/// A face of the arrangement of the sub-robots' boundaries and the box sides: a region in which
/// every point lies in the same sub-robots' regions (minor curves on no sub-robot's boundary do
/// not divide faces, so neighbouring faces differ in their sets of sub-robots).
#[derive(Debug, Clone, PartialEq)]
pub struct Face {
    /// The face's outer loop, counter-clockwise.
    pub boundary: Vec<Arc>,
    /// How many sub-robots' regions contain the face.
    pub count: usize,
    /// The loop's area (square metres in a [`crate::SliceResult`]).
    pub area: f64,
}

/// Which traced branches stand in the arrangement, and which minors share each kept curve.
struct Kept {
    /// Per minor and branch: kept (not a duplicate of a lower minor's curve).
    keep: Vec<Vec<bool>>,
    /// Per minor k: k and the minors with a branch lying on k's curve.
    aliases: Vec<Vec<usize>>,
    /// An alias closer than this (normalized) to every sampled point of an arc of the minor it
    /// stands in for vanishes on that arc.
    alias_reach: f64,
}

#[derive(Clone)]
struct RawArc {
    label: ArcLabel,
    from: usize,
    to: usize,
    points: Vec<[f64; 2]>,
    /// For each owner kind: `Some(true)` region on the left of the stored direction, `Some(false)`
    /// on the right, `None` not a boundary. Index 0 = union, 1 + s = sub-robot s.
    sides: Vec<(usize, bool)>,
    /// Number of sub-robots containing the left and the right side of the stored direction
    /// (box arcs always; sub-robot boundary arcs with [`Counting::Absolute`]).
    counts: [usize; 2],
    /// With counting, left count minus right count on a sub-robot boundary arc.
    delta: isize,
    /// The branch `(minor, branch)` the arc was cut from, and its segments (inclusive ranges).
    branch: Option<(usize, usize)>,
    segs: Vec<(usize, usize)>,
}

struct Vertices {
    pts: Vec<[f64; 2]>,
}

impl Vertices {
    fn add(&mut self, p: [f64; 2]) -> usize {
        self.pts.push(p);
        self.pts.len() - 1
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    norm2(a[0] - b[0], a[1] - b[1])
}

/// Length of a polyline.
fn polyline_length(points: &[[f64; 2]]) -> f64 {
    points.windows(2).map(|w| dist(w[0], w[1])).sum()
}

/// Newton's method on the pair `F = G = 0` from `x`.
fn refine_pair(f: &Poly2, g: &Poly2, x: [f64; 2], reach: f64) -> Option<[f64; 2]> {
    let mut y = x;
    for _ in 0..30 {
        let (a, au, av) = f.grad(y[0], y[1]);
        let (b, bu, bv) = g.grad(y[0], y[1]);
        let det = au * bv - av * bu;
        let na = norm2(au, av);
        let nb = norm2(bu, bv);
        if !(det.abs() > PAIR_JACOBIAN * na * nb) {
            return None;
        }
        let du = (a * bv - b * av) / det;
        let dv = (au * b - bu * a) / det;
        y = [y[0] - du, y[1] - dv];
        if !(y[0].is_finite() && y[1].is_finite()) || dist(y, x) > reach {
            return None;
        }
        if du.abs().max(dv.abs()) <= NEWTON_STEP * (1.0 + y[0].abs().max(y[1].abs())) {
            break;
        }
    }
    // Gradients (nearly) parallel at the solution: a tangency, or a point of a shared factor
    // (every point of which "solves" the pair); the caller then looks for a node instead.
    let (_, au, av) = f.grad(y[0], y[1]);
    let (_, bu, bv) = g.grad(y[0], y[1]);
    let transversal = (au * bv - av * bu).abs() > TRANSVERSAL * norm2(au, av) * norm2(bu, bv);
    (transversal && on_curve(f, y) && on_curve(g, y)).then_some(y)
}

fn seg_intersect(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> Option<[f64; 2]> {
    let r = [b[0] - a[0], b[1] - a[1]];
    let s = [d[0] - c[0], d[1] - c[1]];
    let den = r[0] * s[1] - r[1] * s[0];
    if den == 0.0 {
        return None;
    }
    let q = [c[0] - a[0], c[1] - a[1]];
    let t = (q[0] * s[1] - q[1] * s[0]) / den;
    let u = (q[0] * r[1] - q[1] * r[0]) / den;
    let e = SEGMENT_PARAM_SLACK;
    ((-e..=1.0 + e).contains(&t) && (-e..=1.0 + e).contains(&u))
        .then(|| [a[0] + t * r[0], a[1] + t * r[1]])
}

fn seg_seg_distance(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> f64 {
    let psd = seg_point_distance;
    psd(c, d, a)
        .min(psd(c, d, b))
        .min(psd(a, b, c))
        .min(psd(a, b, d))
}

struct Seg {
    minor: usize,
    branch: usize,
    seg: usize,
    nseg: usize,
    closed: bool,
    lo: [f64; 2],
    hi: [f64; 2],
}

/// A uniform grid over the box for hashing segments.
struct Grid {
    lo: [f64; 2],
    inv: f64,
    n: usize,
}

impl Grid {
    /// About two segments per cell, between 4 and 256 cells a side.
    fn new(rect: &Rect, nseg: usize) -> Grid {
        let n = ((nseg as f64 / 2.0).sqrt().ceil() as usize).clamp(4, 256);
        Grid {
            lo: rect.lo,
            inv: n as f64 / rect.size().max(f64::MIN_POSITIVE),
            n,
        }
    }

    fn index(&self, x: f64, axis: usize) -> usize {
        // Truncation is floor for the non-negative values kept (and NaN maps to cell 0).
        let c = (x - self.lo[axis]) * self.inv;
        if c > 0.0 {
            (c as usize).min(self.n - 1)
        } else {
            0
        }
    }

    fn cell_of(&self, p: [f64; 2]) -> usize {
        self.index(p[1], 1) * self.n + self.index(p[0], 0)
    }

    /// Cell membership in compressed form: the members of cell c are
    /// `members[start[c]..start[c + 1]]`.
    fn bucket(&self, segs: &[Seg]) -> (Vec<usize>, Vec<usize>) {
        let ncell = self.n * self.n;
        let span = |s: &Seg| {
            (
                self.index(s.lo[0], 0)..=self.index(s.hi[0], 0),
                self.index(s.lo[1], 1)..=self.index(s.hi[1], 1),
            )
        };
        let mut start = vec![0usize; ncell + 1];
        for s in segs {
            let (xs, ys) = span(s);
            for cy in ys {
                for cx in xs.clone() {
                    start[cy * self.n + cx + 1] += 1;
                }
            }
        }
        for c in 0..ncell {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut members = vec![0usize; start[ncell]];
        for (i, s) in segs.iter().enumerate() {
            let (xs, ys) = span(s);
            for cy in ys {
                for cx in xs.clone() {
                    let c = cy * self.n + cx;
                    members[fill[c]] = i;
                    fill[c] += 1;
                }
            }
        }
        (start, members)
    }
}

/// Position of a split along a branch: segment index and parameter.
#[derive(Clone, Copy)]
struct Split {
    seg: usize,
    t: f64,
    vertex: usize,
    /// An end of an open branch (not an intersection).
    end: bool,
}

/// Five points of a branch away from its ends, on the curve.
fn interior_samples(points: &[[f64; 2]], p: &Poly2, tol: f64) -> Vec<[f64; 2]> {
    let n = points.len();
    if n >= 7 {
        return (1..=5).map(|i| points[i * (n - 1) / 6]).collect();
    }
    points
        .windows(2)
        .map(|w| {
            let m = [(w[0][0] + w[1][0]) / 2.0, (w[0][1] + w[1][1]) / 2.0];
            project(p, m, 2.0 * tol + SLACK).unwrap_or(m)
        })
        .collect()
}

/// Whether `x` lies within `limit` of the polyline `points`: of its segments around `seg` first,
/// then of any ([`locate_in`]).
fn near_branch(points: &[[f64; 2]], seg: usize, x: [f64; 2], limit: f64) -> bool {
    let nseg = points.len().saturating_sub(1);
    let lo = seg.saturating_sub(2);
    locate_in(points, lo..(seg + 3).min(nseg), x).0 <= limit
        || locate_in(points, 0..nseg, x).0 <= limit
}

/// The crossing of `F = 0` with `G = 0` along the chord `a0 → a1` of F's polyline, where G
/// changes sign between its ends: bisection on the chord's points projected onto F (within two
/// tolerances, where the tracer keeps the curve), then Newton's method on the pair within the
/// tolerance. `None` where G does not change sign or a projection fails.
fn crossing_on_segment(
    f: &Poly2,
    g: &Poly2,
    a0: [f64; 2],
    a1: [f64; 2],
    tol: f64,
) -> Option<[f64; 2]> {
    let at = |t: f64| {
        let m = [a0[0] + t * (a1[0] - a0[0]), a0[1] + t * (a1[1] - a0[1])];
        project(f, m, 2.0 * tol + SLACK)
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    let (p0, p1) = (at(lo)?, at(hi)?);
    let (g0, g1) = (g.eval(p0[0], p0[1]), g.eval(p1[0], p1[1]));
    if g0 == 0.0 {
        return Some(p0);
    }
    if g1 == 0.0 {
        return Some(p1);
    }
    if (g0 > 0.0) == (g1 > 0.0) {
        return None;
    }
    let mut best = p0;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        let p = at(mid)?;
        best = p;
        let gm = g.eval(p[0], p[1]);
        if gm == 0.0 {
            break;
        }
        if (gm > 0.0) == (g0 > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(refine_pair(f, g, best, tol).unwrap_or(best))
}

/// Where on a branch's polyline the refined intersection `p` (found by the segment pair at
/// `seg`) lies: the segment and the parameter on it.
fn locate(points: &[[f64; 2]], closed: bool, seg: usize, p: [f64; 2], tol: f64) -> (usize, f64) {
    // The refined point may have moved a few segments from the pair that found it: search a
    // window around it (round the seam of a closed branch), and the whole branch if the point is
    // not on the window's polyline or its nearest point is the window's end (the point may lie
    // beyond it: a closed branch's last segment when the pair was its first).
    let nseg = points.len().saturating_sub(1);
    if nseg == 0 {
        return (0, 0.0);
    }
    let window = 2 * LOCATE_WINDOW + 1;
    if window < nseg {
        let (lo, len) = if closed {
            ((seg + nseg - LOCATE_WINDOW) % nseg, window)
        } else {
            let lo = seg.saturating_sub(LOCATE_WINDOW);
            (lo, (seg + LOCATE_WINDOW + 1).min(nseg) - lo)
        };
        let near = locate_in(points, (0..len).map(|i| (lo + i) % nseg), p);
        let at_end = (near.1 == lo && near.2 == 0.0 && (closed || lo > 0))
            || (near.1 == (lo + len - 1) % nseg && near.2 == 1.0 && (closed || lo + len < nseg));
        if near.0 <= 2.0 * tol + SLACK && !at_end {
            return (near.1, near.2);
        }
    }
    let all = locate_in(points, 0..nseg, p);
    (all.1, all.2)
}

/// Segments searched on either side of the one whose pair found an intersection.
const LOCATE_WINDOW: usize = 16;

fn locate_in(
    points: &[[f64; 2]],
    segs: impl Iterator<Item = usize>,
    p: [f64; 2],
) -> (f64, usize, f64) {
    let mut best = (f64::INFINITY, 0, 0.0);
    for k in segs {
        let (a, b) = (points[k], points[k + 1]);
        let v = [b[0] - a[0], b[1] - a[1]];
        let l2 = v[0] * v[0] + v[1] * v[1];
        let t = if l2 > 0.0 {
            (((p[0] - a[0]) * v[0] + (p[1] - a[1]) * v[1]) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let d = dist(p, [a[0] + t * v[0], a[1] + t * v[1]]);
        if d < best.0 {
            best = (d, k, t);
        }
    }
    best
}

/// Per `(minor, branch)`, inclusive ranges of segment indices.
type SegmentRanges = std::collections::HashMap<(usize, usize), Vec<(usize, usize)>>;

/// The kept branches' segments, padded by twice the tolerance; with `only`, just the segments
/// listed there (per minor and branch, inclusive segment ranges).
fn segments(
    branches: &[Vec<Branch>],
    keep: &[Vec<bool>],
    only: Option<&SegmentRanges>,
    tol: f64,
) -> Vec<Seg> {
    let pad = 2.0 * tol;
    let mut segs: Vec<Seg> = Vec::new();
    for (k, bs) in branches.iter().enumerate() {
        for (bi, b) in bs.iter().enumerate() {
            if !keep[k][bi] {
                continue;
            }
            let ranges = only.map(|o| o.get(&(k, bi)));
            if ranges == Some(None) {
                continue;
            }
            for (si, w) in b.points.windows(2).enumerate() {
                if let Some(Some(rs)) = ranges {
                    if !rs.iter().any(|&(lo, hi)| (lo..=hi).contains(&si)) {
                        continue;
                    }
                }
                segs.push(Seg {
                    minor: k,
                    branch: bi,
                    seg: si,
                    nseg: b.points.len() - 1,
                    closed: b.closed,
                    lo: [w[0][0].min(w[1][0]) - pad, w[0][1].min(w[1][1]) - pad],
                    hi: [w[0][0].max(w[1][0]) + pad, w[0][1].max(w[1][1]) + pad],
                });
            }
        }
    }
    segs
}

/// An intersection found: (minor a, minor b, point, (branch a, seg a), (branch b, seg b)).
type Hit = (usize, usize, [f64; 2], (usize, usize), (usize, usize));

/// Two branches, `(minor, branch, minor, branch)`.
type BranchPair = (usize, usize, usize, usize);

/// Grid cells of the intersection search per block of work (a thread takes one block at a
/// time): some hundreds of pairs each on average, so that a thread's share is balanced.
const CELL_BLOCK: usize = 64;

/// Which minors' segments a minor's segments are tested against: one row of bits per minor
/// (bit `b` of row `a`: the pair `(a, b)` is intersected). Symmetric.
struct Partners {
    /// Words per row.
    words: usize,
    bits: Vec<u64>,
}

impl Partners {
    /// The pairs `accept` takes, over `nm` minors.
    fn new(nm: usize, accept: impl Fn(usize, usize) -> bool) -> Partners {
        let words = nm.div_ceil(64);
        let mut bits = vec![0u64; nm * words];
        for a in 0..nm {
            for b in 0..nm {
                if accept(a, b) {
                    bits[a * words + b / 64] |= 1 << (b % 64);
                }
            }
        }
        Partners { words, bits }
    }

    fn row(&self, a: usize) -> &[u64] {
        &self.bits[a * self.words..(a + 1) * self.words]
    }
}

/// Whether two boxes `[x0, y0, x1, y1]` overlap (touching counts).
fn boxes_overlap(a: &[f64; 4], b: &[f64; 4]) -> bool {
    !(a[0] > b[2] || b[0] > a[2] || a[1] > b[3] || b[1] > a[3])
}

/// The pair search of one grid cell, with its scratch kept from cell to cell: the minors present
/// (bits, and the nonzero words), and each one's group of the cell's segments.
struct CellPairs {
    present: Vec<u64>,
    /// The nonzero words of `present`, in increasing order (groups come in minor order).
    present_words: Vec<usize>,
    group_of: Vec<usize>,
    /// `(minor, first, end)`: the cell's segments `first..end` lie on the minor.
    groups: Vec<(usize, usize, usize)>,
}

impl CellPairs {
    fn new(nm: usize) -> CellPairs {
        CellPairs {
            present: vec![0; nm.div_ceil(64)],
            present_words: Vec::new(),
            group_of: vec![0; nm],
            groups: Vec::new(),
        }
    }

    /// Into `out`, the pairs of a cell's segments `local` (box, minor, index; in segment order,
    /// so grouped by minor) whose boxes overlap, on partner minors (every pair when `partners`
    /// is `None`), as positions `x << 32 | y` with `x < y`, in increasing order: the order of
    /// the loop over all pairs. With partners, the groups are paired by one AND of bit rows per
    /// group.
    fn pairs(
        &mut self,
        local: &[([f64; 4], usize, usize)],
        partners: Option<&Partners>,
        out: &mut Vec<u64>,
    ) {
        out.clear();
        let Some(p) = partners else {
            for (x, (bi, _, _)) in local.iter().enumerate() {
                for (y, (bj, _, _)) in local.iter().enumerate().skip(x + 1) {
                    if boxes_overlap(bi, bj) {
                        out.push(((x as u64) << 32) | y as u64);
                    }
                }
            }
            return;
        };
        self.groups.clear();
        for (x, &(_, m, _)) in local.iter().enumerate() {
            match self.groups.last_mut() {
                Some(g) if g.0 == m => g.2 = x + 1,
                _ => {
                    self.group_of[m] = self.groups.len();
                    self.groups.push((m, x, x + 1));
                    if self.present[m / 64] == 0 {
                        self.present_words.push(m / 64);
                    }
                    self.present[m / 64] |= 1 << (m % 64);
                }
            }
        }
        for &(ma, sa, ea) in &self.groups {
            let row = p.row(ma);
            for &w in self.present_words.iter().filter(|&&w| w >= ma / 64) {
                let mut bits = row[w] & self.present[w];
                if w == ma / 64 {
                    bits &= !0u64 << (ma % 64);
                }
                while bits != 0 {
                    let mb = w * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    let (_, sb, eb) = self.groups[self.group_of[mb]];
                    for x in sa..ea {
                        for y in sb.max(x + 1)..eb {
                            if boxes_overlap(&local[x].0, &local[y].0) {
                                out.push(((x as u64) << 32) | y as u64);
                            }
                        }
                    }
                }
            }
        }
        for w in self.present_words.drain(..) {
            self.present[w] = 0;
        }
        out.sort_unstable();
    }
}

/// Intersections of the segments' curves, for the pairs of minors `partners` accepts (every pair
/// when `None`): segments are hashed into a uniform grid; each pair whose padded boxes overlap is
/// tested once, in the cell holding the lower-left corner of the boxes' overlap, and refined by
/// Newton's method (the pairs of a cell from [`CellPairs::pairs`], in the order of the loop over
/// all pairs). Blocks of cells run on up to `jobs` threads; a crossing of two branches found
/// again from a neighbouring pair of segments is then kept once, in cell order, so the result is
/// the same for any `jobs`.
fn find_hits(
    segs: &[Seg],
    branches: &[Vec<Branch>],
    polys: &[Poly2],
    rect: &Rect,
    tol: f64,
    partners: Option<&Partners>,
    jobs: usize,
) -> Vec<Hit> {
    let pad = 2.0 * tol;
    let grid = Grid::new(rect, segs.len());
    let (start, flat) = grid.bucket(segs);
    let ncell = start.len() - 1;
    // The refined crossings of each block of cells (in parallel with `jobs`), in the order of
    // one loop over the cells; then kept unless a crossing of the same two branches is already
    // there (below).
    let blocks = crate::parallel::map_indexed(ncell.div_ceil(CELL_BLOCK), jobs, 1, |blk| {
        let mut out: Vec<(BranchPair, [f64; 2], Hit)> = Vec::new();
        // A cell's members' boxes and minors side by side: the pair loop reads them in order, not
        // the segments scattered over memory (at 12 cables 168 000 segments, 8 million pairs).
        let mut local: Vec<([f64; 4], usize, usize)> = Vec::new();
        let mut search = CellPairs::new(polys.len());
        let mut pairs: Vec<u64> = Vec::new();
        for cell in blk * CELL_BLOCK..((blk + 1) * CELL_BLOCK).min(ncell) {
            local.clear();
            local.extend(flat[start[cell]..start[cell + 1]].iter().map(|&i| {
                let s = &segs[i];
                ([s.lo[0], s.lo[1], s.hi[0], s.hi[1]], s.minor, i)
            }));
            search.pairs(&local, partners, &mut pairs);
            for &xy in &pairs {
                let (i, j) = (
                    local[(xy >> 32) as usize].2,
                    local[(xy & 0xffff_ffff) as usize].2,
                );
                let (si, sj) = (&segs[i], &segs[j]);
                let adjacent = si.minor == sj.minor
                    && si.branch == sj.branch
                    && (si.seg.abs_diff(sj.seg) <= 1
                        || (si.closed && si.seg.abs_diff(sj.seg) + 1 == si.nseg));
                if adjacent {
                    continue;
                }
                let corner = [si.lo[0].max(sj.lo[0]), si.lo[1].max(sj.lo[1])];
                if grid.cell_of(corner) != cell {
                    continue;
                }
                let (sa, sb) = if (si.minor, si.branch, si.seg) < (sj.minor, sj.branch, sj.seg) {
                    (si, sj)
                } else {
                    (sj, si)
                };
                let pa = &branches[sa.minor][sa.branch].points;
                let pb = &branches[sb.minor][sb.branch].points;
                let (a0, a1, b0, b1) = (pa[sa.seg], pa[sa.seg + 1], pb[sb.seg], pb[sb.seg + 1]);
                let crossing = seg_intersect(a0, a1, b0, b1);
                let reach = 4.0 * (dist(a0, a1) + dist(b0, b1)) + pad;
                let guess = match crossing {
                    Some(x) => x,
                    None => {
                        if seg_seg_distance(a0, a1, b0, b1) > pad {
                            continue;
                        }
                        [
                            (a0[0] + a1[0] + b0[0] + b1[0]) / 4.0,
                            (a0[1] + a1[1] + b0[1] + b1[1]) / 4.0,
                        ]
                    }
                };
                let refined = if sa.minor == sb.minor {
                    find_node(&polys[sa.minor], guess, reach)
                } else {
                    let (fa, fb) = (&polys[sa.minor], &polys[sb.minor]);
                    refine_pair(fa, fb, guess, reach).or_else(|| {
                        // At a singular point of one curve the pair's Jacobian is singular:
                        // find the node and check that the other curve passes through it. When
                        // the two minors share a factor, each may have a node on it: take the
                        // one nearest the segments that found the pair.
                        [(fa, fb), (fb, fa)]
                            .into_iter()
                            .filter_map(|(f, g)| {
                                find_node(f, guess, reach).filter(|&x| {
                                    g.eval(x[0], x[1]).abs() <= NODE_VALUE || on_curve(g, x)
                                })
                            })
                            .min_by(|x, y| dist(*x, guess).total_cmp(&dist(*y, guess)))
                    })
                };
                // Newton's method can leap from a near-tangency to a crossing of the same curves
                // on another branch of one of them (a degenerate robot: 250 tolerances away, where
                // 40 minors meet), which would split a branch the point is not on. Such a point
                // (off one of the pair's branches, on another branch of that minor) belongs to
                // that other branch's pairs; the crossing of these two branches is sought along
                // the pair's own chords instead. (A point off both branches and on no other is a
                // crossing the branches stop short of, at a singular point: kept.)
                let limit = HIT_ON_BRANCH * tol + SLACK;
                let elsewhere = |x: [f64; 2]| {
                    [(sa, pa), (sb, pb)].into_iter().any(|(s, pts)| {
                        !near_branch(pts, s.seg, x, limit)
                            && branches[s.minor].iter().enumerate().any(|(bi, b)| {
                                bi != s.branch && near_branch(&b.points, 0, x, limit)
                            })
                    })
                };
                let refined = match refined {
                    Some(x) if elsewhere(x) && sa.minor != sb.minor => {
                        let (fa, fb) = (&polys[sa.minor], &polys[sb.minor]);
                        crossing_on_segment(fa, fb, a0, a1, tol)
                            .or_else(|| crossing_on_segment(fb, fa, b0, b1, tol))
                            .filter(|&x| !elsewhere(x))
                    }
                    r => r,
                };
                let Some(x) = refined else {
                    continue;
                };
                // Two curves that both contain a box edge "meet" all along it; their true
                // crossings there are nodes of one of them (where branches end).
                let x = match shared_edge_node(rect, &polys[sa.minor], &polys[sb.minor], x) {
                    Some(Some(n)) => n,
                    Some(None) => continue,
                    None => x,
                };
                if !rect.contains(x, ON_BOX) {
                    continue;
                }
                out.push((
                    (sa.minor, sa.branch, sb.minor, sb.branch),
                    x,
                    (
                        sa.minor,
                        sb.minor,
                        x,
                        (sa.branch, sa.seg),
                        (sb.branch, sb.seg),
                    ),
                ));
            }
        }
        out
    });
    // Per pair of branches: two branches of one minor may cross another curve at the same point
    // (a node), and each needs its split; a crossing found again (from a neighbouring cell's
    // pair of segments) is kept once.
    let mut hits: Vec<Hit> = Vec::new();
    let mut found: std::collections::HashMap<BranchPair, Vec<[f64; 2]>> = Default::default();
    for (key, x, hit) in blocks.into_iter().flatten() {
        let known = found.entry(key).or_default();
        if known.iter().any(|&p| dist(p, x) <= MERGE_EPS) {
            continue;
        }
        known.push(x);
        hits.push(hit);
    }
    // Deterministic order, independent of hashing: by minors, then position.
    hits.sort_by(|a, b| {
        (a.0, a.1, a.2[0], a.2[1])
            .partial_cmp(&(b.0, b.1, b.2[0], b.2[1]))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    hits
}

/// Arcs classified from signs, with the vertices and reported intersections they came from.
struct Assembled {
    arcs: Vec<RawArc>,
    /// Coincident arcs of two minors kept once: `(kept minor, dropped minor)`.
    shared: Vec<(usize, usize)>,
    intersections: Vec<Intersection>,
    joined_ends: usize,
}

/// The inputs every phase of the assembly shares: the minors, their normalized polynomials and
/// traced branches, which branches stand, the box and the tolerance (normalized units).
struct Curves<'a> {
    set: &'a MinorSet,
    polys: &'a [Poly2],
    branches: &'a [Vec<Branch>],
    kept: &'a Kept,
    rect: &'a Rect,
    tol: f64,
    /// Some minor vanishes on the whole slice: the union is then decided by
    /// [`MinorSet::closed_by_facets`], not as the union of the sub-robots.
    facets: bool,
    /// Threads for the phases that run in parallel (the same result for any number).
    jobs: usize,
}

/// Whose regions an assembly classifies arcs for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Owners {
    /// The sub-robots only: the first pass, which finds the arcs on their boundaries.
    SubRobots,
    /// The sub-robots and the union, and what to count for the faces.
    All {
        /// What to count on the sub-robots' boundary arcs.
        counts: Counting,
    },
}

/// What [`classify`] counts for the faces of the count map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Counting {
    /// Nothing.
    No,
    /// On each sub-robot boundary arc, how many more sub-robots hold its left side than its
    /// right (`delta`): only the sub-robots through the arc's minor, so cheap.
    Differences,
    /// Also the absolute number of sub-robots on each side (`counts`): every sub-robot.
    Absolute,
}

/// The vertices of the arrangement before merging, and where they cut each branch.
struct Placed {
    verts: Vertices,
    /// Per minor and branch, its cut points.
    splits: Vec<Vec<Vec<Split>>>,
    intersections: Vec<Intersection>,
    /// The box corners' vertices, counter-clockwise from the lower left.
    corners: [usize; 4],
}

/// Splits the kept branches at `hits`, adds the box arcs and classifies every arc for `owners`.
fn assemble(c: &Curves, hits: &[Hit], owners: Owners) -> Assembled {
    let Placed {
        mut verts,
        splits,
        mut intersections,
        corners,
    } = place_vertices(c, hits);
    let mut rep = merge_vertices(&verts.pts, c.rect, c.tol);
    recentre(
        &mut rep,
        &mut verts.pts,
        c.rect,
        &splits,
        c.polys,
        merge_distance(c.tol),
    );
    let joined_ends = join_lone_ends(&verts.pts, &splits, c.rect, c.tol, &mut rep);
    for it in intersections.iter_mut() {
        it.vertex = rep[it.vertex];
    }
    let mut arcs = cut_arcs(c, &splits, &verts.pts, &rep);
    // Curves that coincide but for rounding cross each other at random along their common
    // piece: each arc is cut at the crossings of the others that run along it, so that the
    // overlapping pieces join the same vertices. Then two traced branches of one minor may
    // overlap between two vertices (the tracer can leave a node along the other branch): keep
    // one arc of each such pair.
    let reach = ON_EPS.max(COINCIDE_FRACTION * c.tol);
    split_at_coincident_vertices(&mut arcs, &verts.pts, c.polys, reach, c.tol);
    let shared = dedupe_arcs(&mut arcs, c.tol, c.polys, ON_EPS);
    arcs.extend(box_arcs(c.rect, &verts.pts, &rep, corners));
    classify(c, &mut arcs, owners, &shared);
    Assembled {
        arcs,
        shared,
        intersections,
        joined_ends,
    }
}

/// Phase 1: a vertex for every intersection, every open branch's two ends, one point of every
/// closed branch without intersections, and the box corners; each branch's cut points.
fn place_vertices(c: &Curves, hits: &[Hit]) -> Placed {
    let (branches, keep) = (c.branches, &c.kept.keep);
    let mut verts = Vertices { pts: Vec::new() };
    let mut splits: Vec<Vec<Vec<Split>>> =
        branches.iter().map(|b| vec![Vec::new(); b.len()]).collect();
    let mut intersections: Vec<Intersection> = Vec::with_capacity(hits.len());
    let mut reported: std::collections::HashMap<(usize, usize), Vec<usize>> = Default::default();
    for h in hits {
        let v = verts.add(h.2);
        // One reported intersection per pair of minors and point.
        let same_pair = reported.entry((h.0, h.1)).or_default();
        if !same_pair
            .iter()
            .any(|&i: &usize| dist(intersections[i].point, h.2) <= MERGE_EPS)
        {
            same_pair.push(intersections.len());
            intersections.push(Intersection {
                minors: [h.0, h.1],
                point: h.2,
                active: false,
                vertex: v,
            });
        }
        for (k, (bi, seg)) in [(h.0, h.3), (h.1, h.4)] {
            let b = &branches[k][bi];
            let (s, t) = locate(&b.points, b.closed, seg, h.2, c.tol);
            splits[k][bi].push(Split {
                seg: s,
                t,
                vertex: v,
                end: false,
            });
        }
    }
    for (k, bs) in branches.iter().enumerate() {
        for (bi, b) in bs.iter().enumerate() {
            if !keep[k][bi] {
                continue;
            }
            let n = b.points.len();
            if !b.closed {
                let v0 = verts.add(b.points[0]);
                let v1 = verts.add(b.points[n - 1]);
                splits[k][bi].push(Split {
                    seg: 0,
                    t: 0.0,
                    vertex: v0,
                    end: true,
                });
                splits[k][bi].push(Split {
                    seg: n - 2,
                    t: 1.0,
                    vertex: v1,
                    end: true,
                });
            } else if splits[k][bi].is_empty() {
                let v0 = verts.add(b.points[0]);
                splits[k][bi].push(Split {
                    seg: 0,
                    t: 0.0,
                    vertex: v0,
                    end: false,
                });
            }
        }
    }
    let edges = c.rect.edges();
    let corners = [0, 1, 2, 3].map(|e| verts.add(edges[e].0));
    Placed {
        verts,
        splits,
        intersections,
        corners,
    }
}

/// The box sides a point lies on to [`ON_BOX`], as a bit mask in [`BoxSide::CCW`] order.
fn side_mask(rect: &Rect, p: [f64; 2]) -> u8 {
    let near = |a: f64, b: f64| (a - b).abs() <= ON_BOX;
    (near(p[1], rect.lo[1]) as u8)
        | (near(p[0], rect.hi[0]) as u8) << 1
        | (near(p[1], rect.hi[1]) as u8) << 2
        | (near(p[0], rect.lo[0]) as u8) << 3
}

/// Vertices closer than this (normalized) are one vertex: [`MERGE_FRACTION`] of the tracing
/// tolerance `tol`, at least [`MERGE_EPS`].
fn merge_distance(tol: f64) -> f64 {
    MERGE_EPS.max(MERGE_FRACTION * tol)
}

/// Phase 2: merges vertices closer than the merge radius (`max(MERGE_EPS, MERGE_FRACTION·tol)`)
/// when they lie on the same box sides, and to rounding ([`BOUNDARY_EPS`]) otherwise. Returns
/// each vertex's representative, the lowest index of its group.
fn merge_vertices(pts: &[[f64; 2]], rect: &Rect, tol: f64) -> Vec<usize> {
    let np = pts.len();
    let mut parent: Vec<usize> = (0..np).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let mut order: Vec<usize> = (0..np).collect();
    order.sort_by(|&a, &b| pts[a][0].total_cmp(&pts[b][0]));
    // Pairwise crossings at a multiple point of curves meeting at small angles scatter along
    // the common tangent by rounding over the sine of the angle: a twentieth of the tolerance
    // merges them, far below anything the tolerance can show.
    let merge = merge_distance(tol);
    for (oi, &i) in order.iter().enumerate() {
        for &j in &order[oi + 1..] {
            if pts[j][0] - pts[i][0] > merge {
                break;
            }
            // Vertices on different sets of box sides (a corner and a curve's end beside it, a
            // curve's end on a side and a crossing just inside) stay apart unless they coincide
            // to rounding: merging them would drag a box vertex off its side and collapse the
            // sliver between a curve and the side.
            let reach = if side_mask(rect, pts[i]) == side_mask(rect, pts[j]) {
                merge
            } else {
                BOUNDARY_EPS
            };
            if dist(pts[i], pts[j]) <= reach {
                let (ri, rj) = (find(&mut parent, i), find(&mut parent, j));
                if ri != rj {
                    parent[ri.max(rj)] = ri.min(rj);
                }
            }
        }
    }
    (0..np).map(|i| find(&mut parent, i)).collect()
}

/// Phase 2b: a cluster of merged vertices stands for a point on every curve through any of its
/// members. Where its vertex (the lowest member) is farther from one of those curves than the
/// slice's self-check allows an arc's end ([`CHECK_ON_CURVE`] + `merge`, first-order distance as
/// the check measures it; a chain of merges can be wider than `merge`), the member nearest to its
/// own farthest curve becomes the vertex; where that one is still too far (many curves nearly
/// concurrent, their crossings spread wider than `merge`), the point nearest to all of them in
/// the least-squares sense (averaged projections onto each curve's tangent line, from that
/// member, [`CENTRE_ITERATIONS`] times) becomes the vertex, a new one, when it is nearer to its
/// farthest curve and no member lies on the box. Every other cluster keeps its vertex.
fn recentre(
    rep: &mut Vec<usize>,
    pts: &mut Vec<[f64; 2]>,
    rect: &Rect,
    splits: &[Vec<Vec<Split>>],
    polys: &[Poly2],
    merge: f64,
) {
    let mut members: Vec<(usize, usize)> = (0..rep.len())
        .filter(|&i| rep[i] != i)
        .map(|i| (rep[i], i))
        .collect();
    if members.is_empty() {
        return;
    }
    members.sort_unstable();
    // (cluster, minor) for every curve through a member.
    let mut on: Vec<(usize, usize)> = Vec::new();
    for (k, bs) in splits.iter().enumerate() {
        for b in bs {
            for sp in b {
                on.push((rep[sp.vertex], k));
            }
        }
    }
    on.sort_unstable();
    on.dedup();
    for group in members.chunk_by(|a, b| a.0 == b.0) {
        let root = group[0].0;
        let lo = on.partition_point(|x| x.0 < root);
        let hi = on.partition_point(|x| x.0 <= root);
        let curves = &on[lo..hi];
        let worst = |x: [f64; 2]| {
            curves
                .iter()
                .map(|&(_, k)| vertex_distance(&polys[k], x))
                .fold(0.0, f64::max)
        };
        let mut best = (worst(pts[root]), root);
        if !(best.0 > CHECK_ON_CURVE + merge) {
            continue;
        }
        for &(_, v) in group {
            let w = worst(pts[v]);
            if w < best.0 {
                best = (w, v);
            }
        }
        let mut vertex = best.1;
        // Not on the box: a vertex there stays on its side.
        let on_box = || {
            side_mask(rect, pts[root]) != 0
                || group.iter().any(|&(_, v)| side_mask(rect, pts[v]) != 0)
        };
        if best.0 > CHECK_ON_CURVE + merge && !on_box() {
            let mut x = pts[best.1];
            for _ in 0..CENTRE_ITERATIONS {
                let (mut sum, mut n) = ([0.0, 0.0], 0.0);
                for &(_, k) in curves {
                    let (f, fu, fv) = polys[k].grad(x[0], x[1]);
                    let g2 = fu * fu + fv * fv;
                    if g2 > 0.0 {
                        sum[0] += x[0] - f * fu / g2;
                        sum[1] += x[1] - f * fv / g2;
                        n += 1.0;
                    }
                }
                if n == 0.0 {
                    break;
                }
                x = [sum[0] / n, sum[1] / n];
            }
            if x.iter().all(|c| c.is_finite()) && worst(x) < best.0 {
                pts.push(x);
                rep.push(pts.len() - 1);
                vertex = pts.len() - 1;
            }
        }
        if vertex != root {
            rep[root] = vertex;
            for &(_, v) in group {
                rep[v] = vertex;
            }
        }
    }
}

/// Averaged projections that place the vertex of a cluster of nearly concurrent curves
/// ([`recentre`]): each halves the distance to the least-squares point or better where the
/// curves cross at angles well away from zero; a few dozen reach rounding.
const CENTRE_ITERATIONS: usize = 32;

/// Phase 3: a branch end that stopped at a singular point (not on the box) and merged with no
/// other vertex joins the nearest representative within [`JOIN_REACH`] tolerances. Returns how
/// many ends were joined (counted in the stats: zero on a clean run).
fn join_lone_ends(
    pts: &[[f64; 2]],
    splits: &[Vec<Vec<Split>>],
    rect: &Rect,
    tol: f64,
    rep: &mut [usize],
) -> usize {
    let mut joined_ends = 0;
    for s in splits.iter().flatten().flatten() {
        let p = pts[s.vertex];
        if !s.end || side_mask(rect, p) != 0 || rep[s.vertex] != s.vertex {
            continue;
        }
        let mut best = (JOIN_REACH * tol, None);
        for (j, &r) in rep.iter().enumerate() {
            if r == j && j != s.vertex {
                let d = dist(p, pts[j]);
                if d < best.0 {
                    best = (d, Some(j));
                }
            }
        }
        if let Some(j) = best.1 {
            rep[s.vertex] = j;
            joined_ends += 1;
        }
    }
    joined_ends
}

/// Phase 4: cuts every kept branch at its (merged) vertices into arcs, dropping pieces shorter
/// than [`ARC_MIN_LENGTH`] and consecutive points closer than [`POINT_DUPLICATE`].
fn cut_arcs(
    c: &Curves,
    splits: &[Vec<Vec<Split>>],
    pts_of: &[[f64; 2]],
    rep: &[usize],
) -> Vec<RawArc> {
    let vpos = |v: usize| pts_of[rep[v]];
    let mut arcs: Vec<RawArc> = Vec::new();
    for (k, bs) in c.branches.iter().enumerate() {
        for (bi, b) in bs.iter().enumerate() {
            if !c.kept.keep[k][bi] {
                continue;
            }
            let mut ss = splits[k][bi].clone();
            ss.sort_by(|a, b| {
                (a.seg, a.t)
                    .partial_cmp(&(b.seg, b.t))
                    .unwrap_or(std::cmp::Ordering::Equal)
            });
            let pts = &b.points;
            let piece = |s0: &Split, s1: &Split, wrap: bool| -> Vec<[f64; 2]> {
                let mut out = vec![vpos(s0.vertex)];
                let push = |q: [f64; 2], out: &mut Vec<[f64; 2]>| {
                    if out
                        .last()
                        .is_none_or(|l: &[f64; 2]| dist(*l, q) > POINT_DUPLICATE)
                    {
                        out.push(q);
                    }
                };
                if !wrap {
                    for q in &pts[s0.seg + 1..=s1.seg] {
                        push(*q, &mut out);
                    }
                } else {
                    let n = pts.len();
                    for q in &pts[s0.seg + 1..n - 1] {
                        push(*q, &mut out);
                    }
                    for q in &pts[0..=s1.seg] {
                        push(*q, &mut out);
                    }
                }
                let end = vpos(s1.vertex);
                if out.len() > 1 && dist(*out.last().unwrap_or(&end), end) <= POINT_DUPLICATE {
                    out.pop();
                }
                out.push(end);
                out
            };
            let add = |s0: &Split, s1: &Split, wrap: bool, arcs: &mut Vec<RawArc>| {
                let p = piece(s0, s1, wrap);
                let len = polyline_length(&p);
                if len > ARC_MIN_LENGTH {
                    let nseg = pts.len() - 1;
                    let segs = if wrap {
                        vec![(s0.seg, nseg - 1), (0, s1.seg)]
                    } else {
                        vec![(s0.seg, s1.seg)]
                    };
                    arcs.push(RawArc {
                        label: ArcLabel::Minor(k),
                        from: rep[s0.vertex],
                        to: rep[s1.vertex],
                        points: p,
                        sides: Vec::new(),
                        counts: [0, 0],
                        delta: 0,
                        branch: Some((k, bi)),
                        segs,
                    });
                }
            };
            if b.closed {
                let n = ss.len();
                for i in 0..n {
                    let (s0, s1) = (&ss[i], &ss[(i + 1) % n]);
                    let wrap = i + 1 == n;
                    add(s0, s1, wrap, &mut arcs);
                }
            } else {
                for w in ss.windows(2) {
                    add(&w[0], &w[1], false, &mut arcs);
                }
            }
        }
    }
    arcs
}

/// Cuts every minor arc at the crossings of curves that run along it: a vertex within `reach`
/// of the arc's curve and within `tol` of its polyline, farther than `tol` from both its ends
/// and not already a vertex of its minor, where the curves cross at small angles (the sine below
/// [`BUNDLE_ANGLE`]) and one of them leaves the vertex along the arc's curve (an arc at least
/// `tol` long within `reach` of that curve).
///
/// Curves that coincide but for rounding (minors sharing a factor: anchors 1e-9 apart, three
/// cables through one anchor) cross each other at random points along their common piece, so
/// their arcs overlap without sharing ends, and the union's boundary, which may follow any of
/// them, does not close. Cut at each other's crossings they join the same vertices, and the
/// loops through them close. A third curve that crosses the common piece meets each of them
/// within the merge distance (one vertex on all of them) or at vertices of its own, which are
/// not cut at. A cut moves no arc farther than `reach` off its curve.
fn split_at_coincident_vertices(
    arcs: &mut Vec<RawArc>,
    pts: &[[f64; 2]],
    polys: &[Poly2],
    reach: f64,
    tol: f64,
) {
    // The vertices that end minor arcs, with the minors through them.
    let mut ends: Vec<(usize, usize)> = Vec::new();
    for a in arcs.iter() {
        if let ArcLabel::Minor(k) = a.label {
            ends.push((a.from, k));
            ends.push((a.to, k));
        }
    }
    ends.sort_unstable();
    ends.dedup();
    if ends.is_empty() {
        return;
    }
    // Only a vertex whose curves run along one curve can be cut at: they cross there at angles
    // below about 2 `reach`/`tol` (each stays within `reach` of that curve for `tol`), so a
    // vertex whose curves cross at larger angles (sine above `BUNDLE_ANGLE`), or where one is
    // singular, is none.
    let mut verts: Vec<usize> = Vec::new();
    let mut dirs: Vec<[f64; 2]> = Vec::new();
    for group in ends.chunk_by(|a, b| a.0 == b.0) {
        // A crossing: a branch's lone end (on the box) is merged with the others there.
        if group.len() < 2 {
            continue;
        }
        let v = group[0].0;
        let q = pts[v];
        dirs.clear();
        let mut parallel = true;
        for &(_, m) in group {
            let (_, fu, fv) = polys[m].grad(q[0], q[1]);
            let g = norm2(fu, fv);
            let d = [fu / g, fv / g];
            if !(g > 0.0)
                || dirs
                    .iter()
                    .any(|e| (e[0] * d[1] - e[1] * d[0]).abs() > BUNDLE_ANGLE)
            {
                parallel = false;
                break;
            }
            dirs.push(d);
        }
        if parallel {
            verts.push(v);
        }
    }
    if verts.is_empty() {
        return;
    }
    let on_minor = |v: usize, k: usize| ends.binary_search(&(v, k)).is_ok();
    // The minor arcs at each vertex.
    let mut incident: Vec<(usize, usize)> = Vec::new();
    for (i, a) in arcs.iter().enumerate() {
        if matches!(a.label, ArcLabel::Minor(_)) {
            incident.push((a.from, i));
            incident.push((a.to, i));
        }
    }
    incident.sort_unstable();
    // Does an arc of minor `m` leave `v` along curve `k` (at least `tol` long, its interior, or
    // for a lone chord its midpoint on its curve, within `reach` of it)?
    let along = |v: usize, m: usize, k: usize, arcs: &[RawArc]| -> bool {
        let lo = incident.partition_point(|x| x.0 < v);
        incident[lo..]
            .iter()
            .take_while(|x| x.0 == v)
            .any(|&(_, i)| {
                let b = &arcs[i];
                if b.label != ArcLabel::Minor(m) {
                    return false;
                }
                // A short arc lies near every curve it crosses: only one that runs along the
                // curve for a tolerance or more is the same curve.
                let length = polyline_length(&b.points);
                if length < tol {
                    return false;
                }
                let n = b.points.len();
                if n > 2 {
                    b.points[1..n - 1]
                        .iter()
                        .all(|&q| curve_distance(&polys[k], q) <= reach)
                } else {
                    let (p, q) = (b.points[0], b.points[n - 1]);
                    project(
                        &polys[m],
                        [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0],
                        dist(p, q),
                    )
                    .is_some_and(|x| curve_distance(&polys[k], x) <= reach)
                }
            })
    };
    // Does a curve through `v` run along curve `k` from it?
    let partner = |v: usize, k: usize, arcs: &[RawArc]| -> bool {
        let lo = ends.partition_point(|e| e.0 < v);
        ends[lo..]
            .iter()
            .take_while(|e| e.0 == v)
            .any(|&(_, m)| along(v, m, k, arcs))
    };
    // Each candidate against every curve through it (few candidates; a minor's value is a few
    // nanoseconds), then against that curve's arcs.
    let mut by_minor: Vec<Vec<usize>> = vec![Vec::new(); polys.len()];
    for (i, a) in arcs.iter().enumerate() {
        if let ArcLabel::Minor(k) = a.label {
            by_minor[k].push(i);
        }
    }
    // (arc, chord, parameter along it, vertex) for every cut.
    let mut cuts: Vec<(usize, usize, f64, usize)> = Vec::new();
    for &v in &verts {
        let q = pts[v];
        for (k, arcs_k) in by_minor.iter().enumerate() {
            if arcs_k.is_empty()
                || on_minor(v, k)
                || curve_distance(&polys[k], q) > reach
                || !partner(v, k, arcs)
            {
                continue;
            }
            for &ai in arcs_k {
                let a = &arcs[ai];
                if dist(q, pts[a.from]) <= tol || dist(q, pts[a.to]) <= tol {
                    continue;
                }
                // The nearest chord, within the tolerance.
                let (d, j, t) = locate_in(&a.points, 0..a.points.len().saturating_sub(1), q);
                if d > tol {
                    continue;
                }
                cuts.push((ai, j, t, v));
            }
        }
    }
    if cuts.is_empty() {
        return;
    }
    cuts.sort_by(|x, y| x.partial_cmp(y).unwrap_or(std::cmp::Ordering::Equal));
    let old = std::mem::take(arcs);
    let mut next_cut = 0;
    for (ai, a) in old.into_iter().enumerate() {
        let lo_c = next_cut;
        while next_cut < cuts.len() && cuts[next_cut].0 == ai {
            next_cut += 1;
        }
        if lo_c == next_cut {
            arcs.push(a);
            continue;
        }
        // The pieces between consecutive cuts, each vertex once (a vertex near two chords is
        // cut at its first); a piece too short to be an arc leaves its cut out.
        let mut seen: Vec<usize> = Vec::new();
        let mut piece = vec![a.points[0]];
        let mut from = a.from;
        let mut next = 1;
        for &(_, j, _, v) in &cuts[lo_c..next_cut] {
            if seen.contains(&v) {
                continue;
            }
            seen.push(v);
            while next <= j {
                piece.push(a.points[next]);
                next += 1;
            }
            let q = pts[v];
            let mut candidate = piece.clone();
            if candidate.len() > 1 && dist(candidate[candidate.len() - 1], q) <= POINT_DUPLICATE {
                candidate.pop();
            }
            candidate.push(q);
            let len = polyline_length(&candidate);
            if len <= ARC_MIN_LENGTH {
                continue;
            }
            arcs.push(RawArc {
                from,
                to: v,
                points: candidate,
                sides: Vec::new(),
                segs: a.segs.clone(),
                ..a
            });
            piece = vec![q];
            from = v;
        }
        for (i, &p) in a.points.iter().enumerate().skip(next) {
            if i + 1 == a.points.len() || dist(piece[piece.len() - 1], p) > POINT_DUPLICATE {
                piece.push(p);
            }
        }
        arcs.push(RawArc {
            from,
            points: piece,
            ..a
        });
    }
}

/// The sine of the largest angle at which the curves through a vertex may cross for
/// [`split_at_coincident_vertices`] to cut at it: curves that each stay within
/// `COINCIDE_FRACTION` (1/100) of the tolerance of one curve for a tolerance cross at below
/// about 0.02 (each leaves it at below 1/100); a bound with room to spare, which only spares the
/// search at ordinary crossings.
const BUNDLE_ANGLE: f64 = 0.05;

/// Phase 5: the box sides, counter-clockwise, cut at the representative vertices on them.
fn box_arcs(rect: &Rect, pts: &[[f64; 2]], rep: &[usize], corners: [usize; 4]) -> Vec<RawArc> {
    let mut arcs = Vec::new();
    for (e, (a, b)) in rect.edges().iter().enumerate() {
        let side = BoxSide::CCW[e];
        let axis = side.fixed_axis();
        let bound = a[axis];
        let along = 1 - axis;
        let sign = b[along] - a[along];
        let mut on: Vec<usize> = (0..pts.len())
            .filter(|&i| rep[i] == i && (pts[i][axis] - bound).abs() <= ON_BOX)
            .collect();
        on.push(rep[corners[e]]);
        on.push(rep[corners[(e + 1) % 4]]);
        on.sort_by(|&i, &j| (sign * pts[i][along]).total_cmp(&(sign * pts[j][along])));
        on.dedup();
        for w in on.windows(2) {
            let (p0, p1) = (pts[w[0]], pts[w[1]]);
            if dist(p0, p1) > POINT_DUPLICATE {
                arcs.push(RawArc {
                    label: ArcLabel::Box(side),
                    from: w[0],
                    to: w[1],
                    points: vec![p0, p1],
                    sides: Vec::new(),
                    counts: [0, 0],
                    delta: 0,
                    branch: None,
                    segs: Vec::new(),
                });
            }
        }
    }
    arcs
}

/// Phase 6: classifies every arc exactly from minor signs: which owners (the union, index 0, and
/// sub-robot s, index 1 + s) have it on their boundary and on which side, and with
/// `Owners::All { counts }` the faces' counts (see [`Counting`]).
fn classify(c: &Curves, arcs: &mut [RawArc], owners: Owners, shared: &[(usize, usize)]) {
    // Each arc's classification is its own (the scratch below only remembers signs already read
    // at the same probe, and the last box arc's answer): blocks of arcs in parallel.
    crate::parallel::for_each_chunk(arcs, c.jobs, ARC_BLOCK, |chunk| {
        classify_arcs(c, chunk, owners, shared)
    });
}

/// Arcs per block of [`classify`]'s parallel work.
const ARC_BLOCK: usize = 256;

/// [`classify`] on one block of arcs.
fn classify_arcs(c: &Curves, arcs: &mut [RawArc], owners: Owners, shared: &[(usize, usize)]) {
    let (set, polys, kept) = (c.set, c.polys, c.kept);
    let nm = polys.len();
    let union = matches!(owners, Owners::All { .. });
    let counting = match owners {
        Owners::All { counts } => counts,
        Owners::SubRobots => Counting::No,
    };
    let nsub = set.sub_robots.len();
    let mut signs_p = vec![0i8; nm];
    let mut signs_m = vec![0i8; nm];
    // Signs are read lazily: minor j's signs are those of this arc when `known[j] == stamp`.
    // Only the sub-robots through the arc's own minor can change across it, so most arcs need
    // the signs of a few dozen minors, not of all of them.
    let mut known = vec![0usize; nm];
    let mut on_list: Vec<usize> = Vec::new();
    let mut candidates: Vec<usize> = Vec::new();
    let mut samples: Vec<[f64; 2]> = Vec::new();
    let mut mark = vec![0usize; nsub];
    let mut stamp = 0usize;
    // The last box arc's signs and which sub-robots were closed there (empty before the first).
    let mut box_signs = vec![0i8; nm];
    let mut box_closed: Vec<bool> = Vec::new();
    for arc in arcs.iter_mut() {
        let n = arc.points.len();
        let mut inward = [0.0, 0.0];
        let (probe, normal, left) = match arc.label {
            ArcLabel::Minor(k) => {
                let q = if n >= 3 {
                    arc.points[n / 2]
                } else {
                    let m = [
                        (arc.points[0][0] + arc.points[1][0]) / 2.0,
                        (arc.points[0][1] + arc.points[1][1]) / 2.0,
                    ];
                    project(&polys[k], m, 1.0).unwrap_or(m)
                };
                let (_, fu, fv) = polys[k].grad(q[0], q[1]);
                let g = norm2(fu, fv).max(f64::MIN_POSITIVE);
                let i = if n >= 3 { n / 2 } else { 1 };
                let t = [
                    arc.points[i][0] - arc.points[i - 1][0],
                    arc.points[i][1] - arc.points[i - 1][1],
                ];
                // + side is along ∇F; is it the left of the stored direction?
                let left_dot = -t[1] * fu + t[0] * fv;
                (q, Some([fu / g, fv / g]), left_dot > 0.0)
            }
            ArcLabel::Box(side) => {
                let m = [
                    (arc.points[0][0] + arc.points[1][0]) / 2.0,
                    (arc.points[0][1] + arc.points[1][1]) / 2.0,
                ];
                inward = side_inward(side);
                (m, None, true)
            }
        };
        on_list.clear();
        // Where an alias (a minor with a branch on this arc's curve) is tested: the probe and
        // up to five interior vertices, so that a curve which only comes close near one end
        // of the arc is not taken for the arc's own.
        samples.clear();
        samples.push(probe);
        if n > 2 {
            let step = ((n - 2) / 5).max(1);
            samples.extend(arc.points[1..n - 1].iter().step_by(step).copied());
        }
        stamp += 1;
        // Every minor's sign at once where the test reads them all (box arcs, and planes where
        // the hyperplane test decides); else only the arc's own minor and those that may share
        // its curve, the rest on demand.
        let eager = c.facets || matches!(arc.label, ArcLabel::Box(_));
        candidates.clear();
        if eager {
            candidates.extend(0..nm);
        } else if let ArcLabel::Minor(k) = arc.label {
            candidates.extend(kept.aliases[k].iter().copied());
            candidates.extend(shared.iter().filter(|s| s.0 == k).map(|s| s.1));
            candidates.sort_unstable();
            candidates.dedup();
        }
        for &j in &candidates {
            known[j] = stamp;
            let f = polys[j].eval(probe[0], probe[1]);
            // |∇F| ≤ 30 for a cubic normalized to unit coefficients on the unit box, so a value
            // above this is never within ON_EPS of its curve.
            // The arc's own minor is on it by construction, even where the probe had to be taken
            // off the polyline (a two-point arc whose midpoint did not project).
            let own = arc.label == ArcLabel::Minor(j);
            let alias = match arc.label {
                ArcLabel::Minor(k) => {
                    k != j && (kept.aliases[k].contains(&j) || shared.contains(&(k, j)))
                }
                ArcLabel::Box(_) => false,
            };
            if !own && !alias && f.abs() > 30.0 * ON_EPS {
                signs_p[j] = sign_of(f);
                signs_m[j] = signs_p[j];
                continue;
            }
            let (f, fu, fv) = polys[j].grad(probe[0], probe[1]);
            // Another minor counts as vanishing on a curve arc only where it shares the curve
            // (one of its branches was found to lie on this minor's curve); a distinct curve
            // that merely passes close (a tangency, a tiny lens) keeps the sign of its value.
            // On a box side (whose lines were divided out of the minors), only a minor whose
            // value is rounding there is taken to vanish on it.
            let on = own
                || match arc.label {
                    ArcLabel::Minor(_) => {
                        alias
                            && samples
                                .iter()
                                .all(|&q| curve_distance(&polys[j], q) <= kept.alias_reach)
                    }
                    ArcLabel::Box(_) => f.abs() <= BOX_ROUNDING,
                };
            if on {
                // On the arc (its own minor, or one sharing the curve or the box edge): the sign
                // on either side is that of the gradient along the normal (box: inward).
                let nrm = normal.unwrap_or(inward);
                let s = sign_of(fu * nrm[0] + fv * nrm[1]);
                signs_p[j] = s;
                signs_m[j] = -s;
                on_list.push(j);
            } else {
                signs_p[j] = sign_of(f);
                signs_m[j] = signs_p[j];
            }
        }
        let mut sides = Vec::new();
        // Off the arc the signs on both sides are the value's: read on demand.
        let mut fill = |sr: usize, signs_p: &mut [i8], signs_m: &mut [i8]| {
            for &(j, _) in &set.sub_robots[sr].terms {
                if known[j] != stamp {
                    known[j] = stamp;
                    let s = sign_of(polys[j].eval(probe[0], probe[1]));
                    signs_p[j] = s;
                    signs_m[j] = s;
                }
            }
        };
        let closed = |s: usize, signs: &[i8]| set.sub_robots[s].closed_by_signs(|k| signs[k]);
        match normal {
            Some(_) => {
                // Only sub-robots using a minor that vanishes on the arc can differ across it.
                let (mut any_p, mut any_m) = (false, false);
                let (mut n_p, mut n_m) = (0isize, 0isize);
                for &j in &on_list {
                    for &sr in &set.minor_sub_robots[j] {
                        if mark[sr] == stamp {
                            continue;
                        }
                        mark[sr] = stamp;
                        fill(sr, &mut signs_p, &mut signs_m);
                        let (cp, cm) = (closed(sr, &signs_p), closed(sr, &signs_m));
                        any_p |= cp;
                        any_m |= cm;
                        n_p += isize::from(cp);
                        n_m += isize::from(cm);
                        if cp != cm {
                            sides.push((1 + sr, if cp { left } else { !left }));
                        }
                    }
                }
                // The sub-robots not through the arc's vanishing minors are the same on both
                // sides: is the arc's probe inside one of them? (Asked only where it matters,
                // and stopping at the first.)
                let mut common = || {
                    (0..nsub).any(|sr| {
                        mark[sr] != stamp && {
                            fill(sr, &mut signs_p, &mut signs_m);
                            closed(sr, &signs_p)
                        }
                    })
                };
                if union && c.facets {
                    // A plane inside some minor's zero set: the union of sub-robots can miss
                    // closed poses whose closing sets need more than n + 1 cables. A closed
                    // sub-robot closes the robot, so the union stays a superset of every
                    // sub-robot's region even where a minor's sign 0 is rounding.
                    let common = common();
                    let w_p = any_p || common || set.closed_by_facets(|k| signs_p[k]);
                    let w_m = any_m || common || set.closed_by_facets(|k| signs_m[k]);
                    if w_p != w_m {
                        sides.push((0, if w_p { left } else { !left }));
                    }
                } else if union && any_p != any_m && !common() {
                    // The union: the other sub-robots are the same on both sides, so it changes
                    // across the arc only where one side is in a sub-robot through the arc's
                    // minor, the other in none, and no other sub-robot holds the probe.
                    sides.push((0, if any_p { left } else { !left }));
                }
                // The faces' counts change only across sub-robot boundaries: counted there, by
                // the sub-robots through the arc (the others are the same on both sides).
                if counting != Counting::No && !sides.is_empty() {
                    arc.delta = if left { n_p - n_m } else { n_m - n_p };
                }
                if counting == Counting::Absolute && !sides.is_empty() {
                    let (mut cp, mut cm) = (0, 0);
                    for sr in 0..nsub {
                        fill(sr, &mut signs_p, &mut signs_m);
                        cp += usize::from(closed(sr, &signs_p));
                        cm += usize::from(closed(sr, &signs_m));
                    }
                    arc.counts = if left { [cp, cm] } else { [cm, cp] };
                }
            }
            None => {
                // A box arc reads every minor's sign at its probe; the sub-robots holding it are
                // those of the last box arc, tested again only where one of their minors changed
                // sign between the two probes (the same answer as testing every sub-robot, at a
                // fraction of the cost with thousands of sub-robots and box arcs).
                if box_closed.is_empty() {
                    box_closed = (0..nsub).map(|sr| closed(sr, &signs_p)).collect();
                } else {
                    for (j, (was, now)) in box_signs.iter().zip(&signs_p).enumerate() {
                        if was != now {
                            for &sr in &set.minor_sub_robots[j] {
                                box_closed[sr] = closed(sr, &signs_p);
                            }
                        }
                    }
                }
                box_signs.copy_from_slice(&signs_p);
                let inside: Vec<usize> = (0..nsub).filter(|&sr| box_closed[sr]).collect();
                let closed =
                    !inside.is_empty() || (c.facets && set.closed_by_facets(|k| signs_p[k]));
                if union && closed {
                    sides.push((0, true));
                }
                sides.extend(inside.iter().map(|&sr| (1 + sr, true)));
                arc.counts = [inside.len(), 0];
            }
        }
        sides.sort_unstable();
        arc.sides = sides;
    }
}

/// Builds the arrangement and the regions.
///
/// `polys[k]` is minor k on the slice (any positive scaling), `branches[k]` its traced branches
/// (empty for minors identically zero on the slice), all in normalized coordinates.
pub fn build(
    set: &MinorSet,
    polys: &[Poly2],
    branches: &[Vec<Branch>],
    rect: &Rect,
    tol: f64,
    want_faces: bool,
    jobs: usize,
) -> Arrangement {
    let nm = polys.len();
    // Normalize for thresholds that compare values.
    let polys: Vec<Poly2> = polys
        .iter()
        .map(|p| {
            let s = p.max_coefficient();
            let mut q = *p;
            if s > 0.0 {
                q.c.iter_mut().for_each(|c| *c /= s);
            }
            q
        })
        .collect();

    // 1. Branches that coincide with a lower minor's curve are dropped: within COINCIDE_FRACTION
    // of the tolerance at five interior samples, then at every interior vertex.
    let coincide = ON_EPS.max(COINCIDE_FRACTION * tol);
    let mut keep: Vec<Vec<bool>> = branches.iter().map(|b| vec![true; b.len()]).collect();
    let mut coincident = Vec::new();
    for l in 0..nm {
        for (bi, b) in branches[l].iter().enumerate() {
            // Interior samples: the ends may sit on singular points (box corners, nodes).
            let samples = interior_samples(&b.points, &polys[l], tol);
            for k in 0..l {
                if polys[k].max_coefficient() == 0.0 {
                    continue;
                }
                if samples
                    .iter()
                    .all(|&q| curve_distance(&polys[k], q) <= coincide)
                    && branches[k].iter().any(|bk| !bk.points.is_empty())
                    && b.points[1..b.points.len().saturating_sub(1)]
                        .iter()
                        .all(|&q| curve_distance(&polys[k], q) <= coincide)
                {
                    keep[l][bi] = false;
                    coincident.push((l, bi, k));
                    break;
                }
            }
        }
    }

    // 2. Intersections. Sub-robot regions need only crossings of minors that share a
    // sub-robot (their cable sets differ in one cable); the union's boundary lies on the
    // sub-robots' boundaries, so other pairs are intersected only along those arcs. So are the
    // faces' boundaries: a face's count changes only across a sub-robot's boundary.
    let direct = |a: usize, b: usize| {
        let (ka, kb) = (&set.minors[a], &set.minors[b]);
        a == b || ka.iter().filter(|c| kb.contains(c)).count() + 1 == ka.len()
    };
    // A kept branch also stands for the minors whose coincident branches were dropped.
    let mut aliases: Vec<Vec<usize>> = (0..nm).map(|k| vec![k]).collect();
    for &(l, _, k) in &coincident {
        if !aliases[k].contains(&l) {
            aliases[k].push(l);
        }
    }
    let mut table = vec![false; nm * nm];
    for a in 0..nm {
        for b in a..nm {
            let v = aliases[a]
                .iter()
                .any(|&x| aliases[b].iter().any(|&y| direct(x, y)));
            table[a * nm + b] = v;
            table[b * nm + a] = v;
        }
    }
    let neighbour = |a: usize, b: usize| table[a * nm + b];
    // When most pairs are neighbours anyway (few cables beyond n + 1), one pass over all pairs
    // costs less than two.
    let pairs = nm * nm.saturating_sub(1) / 2;
    let neighbours = (0..nm)
        .flat_map(|a| (a + 1..nm).map(move |b| (a, b)))
        .filter(|&(a, b)| neighbour(a, b))
        .count();
    // On a plane where some minor vanishes identically the union's boundary need not lie on any
    // sub-robot's: every pair is intersected.
    let facets = polys.iter().any(|p| p.max_coefficient() == 0.0);
    let full = facets || 3 * neighbours >= pairs;
    let kept = Kept {
        keep,
        aliases,
        alias_reach: ON_EPS.max(ALIAS_FRACTION * tol),
    };
    let curves = Curves {
        set,
        polys: &polys,
        branches,
        kept: &kept,
        rect,
        tol,
        facets,
        jobs,
    };
    let all = segments(branches, &kept.keep, None, tol);
    let partners = (!full).then(|| Partners::new(nm, neighbour));
    let mut hits = find_hits(&all, branches, &polys, rect, tol, partners.as_ref(), jobs);
    if !full {
        let first = assemble(&curves, &hits, Owners::SubRobots);
        let mut ranges: std::collections::HashMap<(usize, usize), Vec<(usize, usize)>> =
            Default::default();
        for a in first.arcs.iter().filter(|a| !a.sides.is_empty()) {
            if let Some((k, bi)) = a.branch {
                ranges
                    .entry((k, bi))
                    .or_default()
                    .extend(a.segs.iter().copied());
            }
        }
        let on_boundaries = segments(branches, &kept.keep, Some(&ranges), tol);
        let others = Partners::new(nm, |a, b| !neighbour(a, b));
        hits.extend(find_hits(
            &on_boundaries,
            branches,
            &polys,
            rect,
            tol,
            Some(&others),
            jobs,
        ));
    }
    let Assembled {
        mut arcs,
        mut intersections,
        joined_ends,
        shared,
    } = assemble(
        &curves,
        &hits,
        Owners::All {
            counts: if want_faces {
                Counting::Differences
            } else {
                Counting::No
            },
        },
    );
    let nsub = set.sub_robots.len();
    untangle(&mut arcs, &polys);

    // 6. Loops per owner.
    let mut owners: Vec<Vec<(usize, bool)>> = vec![Vec::new(); 1 + nsub];
    for (ai, a) in arcs.iter().enumerate() {
        for &(o, fwd) in &a.sides {
            owners[o].push((ai, fwd));
        }
    }
    let mut anomalies = Anomalies {
        joined_ends,
        ..Anomalies::default()
    };
    let mut results: Vec<Regions> = Vec::with_capacity(owners.len());
    for (o, dirs) in owners.iter().enumerate() {
        let before = anomalies.open_chains;
        results.push(chain(&arcs, dirs, &polys, tol, &mut anomalies));
        if o == 0 {
            anomalies.union_open_chains = anomalies.open_chains - before;
        }
    }
    let workspace = results.remove(0);
    let mut faces = Vec::new();
    if want_faces {
        // The faces of the sub-robots' boundaries and the box: every crossing of two such arcs
        // is a vertex (intersected above), so they form a plane graph, and each of its faces
        // has one count. Arcs on no sub-robot's boundary would only split faces of one count
        // (and may cross without a vertex where their pair was not intersected).
        let mut dirs = Vec::new();
        for (ai, a) in arcs.iter().enumerate() {
            match a.label {
                ArcLabel::Box(_) => dirs.push((ai, true)),
                ArcLabel::Minor(_) if a.sides.iter().any(|s| s.0 > 0) => {
                    dirs.push((ai, true));
                    dirs.push((ai, false));
                }
                ArcLabel::Minor(_) => {}
            }
        }
        let loops = loops_of(&arcs, &dirs, &polys);
        let counts = face_counts(&curves, &arcs, &loops, &shared);
        for ((lp, area), count) in loops.into_iter().zip(counts) {
            if area > 0.0 {
                let pts: Vec<Arc> = lp
                    .iter()
                    .map(|&(ai, fwd)| Arc {
                        label: arcs[ai].label,
                        points: if fwd {
                            arcs[ai].points.clone()
                        } else {
                            arcs[ai].points.iter().rev().copied().collect()
                        },
                    })
                    .collect();
                faces.push(Face {
                    boundary: pts,
                    count,
                    area,
                });
            }
        }
        faces.sort_by(|a, b| b.area.total_cmp(&a.area));
    }
    // Active intersections: corners of the union's boundary.
    for it in intersections.iter_mut() {
        let p = it.point;
        it.active = workspace
            .corners
            .iter()
            .any(|&(c, pair)| pair == it.minors && dist(c, p) <= MERGE_EPS);
    }
    Arrangement {
        intersections,
        workspace,
        sub_robots: results,
        faces,
        anomalies,
    }
}

/// The number of sub-robots holding each loop's face: from the box arcs' absolute counts (and
/// one absolute count per component that does not touch the box), carried across the
/// sub-robot boundary arcs by their differences.
fn face_counts(
    c: &Curves,
    arcs: &[RawArc],
    loops: &[(Vec<(usize, bool)>, f64)],
    shared: &[(usize, usize)],
) -> Vec<usize> {
    let mut on: std::collections::HashMap<(usize, bool), usize> = Default::default();
    for (li, (lp, _)) in loops.iter().enumerate() {
        for &d in lp {
            on.insert(d, li);
        }
    }
    let mut count: Vec<Option<isize>> = vec![None; loops.len()];
    let mut queue = std::collections::VecDeque::new();
    for (li, (lp, _)) in loops.iter().enumerate() {
        if let Some(&(ai, _)) = lp
            .iter()
            .find(|d| matches!(arcs[d.0].label, ArcLabel::Box(_)))
        {
            count[li] = Some(arcs[ai].counts[0] as isize);
            queue.push_back(li);
        }
    }
    let mut next_seed = 0;
    loop {
        while let Some(li) = queue.pop_front() {
            let Some(here) = count[li] else { continue };
            for &(ai, fwd) in &loops[li].0 {
                if !matches!(arcs[ai].label, ArcLabel::Minor(_)) {
                    continue;
                }
                let Some(&other) = on.get(&(ai, !fwd)) else {
                    continue;
                };
                if count[other].is_none() {
                    let delta = arcs[ai].delta;
                    count[other] = Some(if fwd { here - delta } else { here + delta });
                    queue.push_back(other);
                }
            }
        }
        // A component that does not touch the box: one absolute count, at its first arc.
        while next_seed < loops.len() && count[next_seed].is_some() {
            next_seed += 1;
        }
        let Some((lp, _)) = loops.get(next_seed) else {
            break;
        };
        let (ai, fwd) = lp[0];
        let mut one = [arcs[ai].clone()];
        classify(
            c,
            &mut one,
            Owners::All {
                counts: Counting::Absolute,
            },
            shared,
        );
        count[next_seed] = Some(one[0].counts[if fwd { 0 } else { 1 }] as isize);
        queue.push_back(next_seed);
    }
    count
        .into_iter()
        .map(|n| n.unwrap_or(0).max(0) as usize)
        .collect()
}

/// Drops an arc that joins the same two vertices as an earlier arc of the same label and runs
/// along it (its middle vertex within the tolerance of the earlier arc's polyline).
///
/// An arc of another minor joining the same two vertices is dropped too when its interior
/// vertices all lie within `reach` of the earlier arc's curve (minors sharing a factor whose
/// branches were traced through a node onto their other factors, so that the branch-level test
/// missed them): the pairs `(kept minor, dropped minor)` are returned, for the classification to
/// read the dropped minor as vanishing on the kept arc.
fn dedupe_arcs(
    arcs: &mut Vec<RawArc>,
    tol: f64,
    polys: &[Poly2],
    reach: f64,
) -> Vec<(usize, usize)> {
    let mut shared = Vec::new();
    let mut keep = vec![true; arcs.len()];
    let mut by_ends: std::collections::HashMap<(usize, usize), Vec<usize>> = Default::default();
    for (i, a) in arcs.iter().enumerate() {
        let key = (a.from.min(a.to), a.from.max(a.to));
        let probe = a.points[a.points.len() / 2];
        let dup = by_ends.get(&key).is_some_and(|others| {
            others.iter().any(|&j| {
                arcs[j].label == a.label
                    && arcs[j]
                        .points
                        .windows(2)
                        .any(|w| seg_seg_distance(w[0], w[1], probe, probe) <= 2.0 * tol + SLACK)
            })
        });
        let other = match a.label {
            ArcLabel::Minor(l) if !dup && a.points.len() > 2 => by_ends.get(&key).and_then(|o| {
                o.iter().find_map(|&j| match arcs[j].label {
                    ArcLabel::Minor(k)
                        if k != l
                            && a.points[1..a.points.len() - 1]
                                .iter()
                                .all(|&q| curve_distance(&polys[k], q) <= reach) =>
                    {
                        Some((k, l))
                    }
                    _ => None,
                })
            }),
            _ => None,
        };
        if let Some(pair) = other {
            shared.push(pair);
        }
        if dup || other.is_some() {
            keep[i] = false;
        } else {
            by_ends.entry(key).or_default().push(i);
        }
    }
    let mut i = 0;
    arcs.retain(|_| {
        i += 1;
        keep[i - 1]
    });
    shared
}

/// For a point near a box edge contained in both curves: `Some(Some(node))` if a node of either
/// curve lies there (snapped onto the edge), `Some(None)` if none does (a spurious solution along
/// the shared edge); `None` if the point is not in that situation.
fn shared_edge_node(rect: &Rect, f: &Poly2, g: &Poly2, x: [f64; 2]) -> Option<Option<[f64; 2]>> {
    const NEAR: f64 = 1e-6;
    for (e, (a, b)) in rect.edges().iter().enumerate() {
        let axis = if e % 2 == 0 { 1 } else { 0 };
        if (x[axis] - a[axis]).abs() > NEAR {
            continue;
        }
        let d = [b[0] - a[0], b[1] - a[1]];
        let contains = |p: &Poly2| p.on_line(*a, d).iter().all(|c| c.abs() <= EDGE_ZERO);
        if !(contains(f) && contains(g)) {
            continue;
        }
        let node = [f, g].into_iter().find_map(|p| {
            find_node(p, x, 1e3 * NEAR).filter(|n| (n[axis] - a[axis]).abs() <= NODE_ON_SIDE)
        });
        return Some(node.map(|mut n| {
            n[axis] = a[axis];
            n
        }));
    }
    None
}

/// The unit normal into the box at a side.
fn side_inward(side: BoxSide) -> [f64; 2] {
    match side {
        BoxSide::YMin => [0.0, 1.0],
        BoxSide::XMax => [-1.0, 0.0],
        BoxSide::YMax => [0.0, -1.0],
        BoxSide::XMin => [1.0, 0.0],
    }
}

fn angle(d: [f64; 2]) -> f64 {
    d[1].atan2(d[0])
}

/// Follows directed arcs into closed loops (indices into `dirs`), turning as sharply clockwise as
/// possible at each vertex, so that the region on the left of each arc is one face.
fn trace_loops(
    arcs: &[RawArc],
    dirs: &[(usize, bool)],
    tol: f64,
    open: &mut (usize, usize),
) -> Vec<Vec<usize>> {
    use std::collections::HashMap;
    let tau = std::f64::consts::TAU;
    // The direction in which a directed arc leaves its start and arrives at its end, without
    // copying its points.
    let departure = |d: &(usize, bool)| -> [f64; 2] {
        let p = &arcs[d.0].points;
        let n = p.len();
        if d.1 {
            [p[1][0] - p[0][0], p[1][1] - p[0][1]]
        } else {
            [p[n - 2][0] - p[n - 1][0], p[n - 2][1] - p[n - 1][1]]
        }
    };
    let arrival = |d: &(usize, bool)| -> [f64; 2] {
        let p = &arcs[d.0].points;
        let n = p.len();
        if d.1 {
            [p[n - 1][0] - p[n - 2][0], p[n - 1][1] - p[n - 2][1]]
        } else {
            [p[0][0] - p[1][0], p[0][1] - p[1][1]]
        }
    };
    let ends = |d: &(usize, bool)| -> (usize, usize) {
        let a = &arcs[d.0];
        if d.1 {
            (a.from, a.to)
        } else {
            (a.to, a.from)
        }
    };
    let mut out_of: HashMap<usize, Vec<usize>> = HashMap::new();
    for (i, d) in dirs.iter().enumerate() {
        out_of.entry(ends(d).0).or_default().push(i);
    }
    let mut used = vec![false; dirs.len()];
    let mut loops: Vec<Vec<usize>> = Vec::new();
    for start in 0..dirs.len() {
        if used[start] {
            continue;
        }
        let mut lp = vec![start];
        used[start] = true;
        let mut cur = start;
        let mut ok = false;
        for _ in 0..=dirs.len() {
            let arrive = arrival(&dirs[cur]);
            let r = angle([-arrive[0], -arrive[1]]);
            let v = ends(&dirs[cur]).1;
            let mut best: Option<(f64, usize)> = None;
            for &o in out_of.get(&v).map(|x| x.as_slice()).unwrap_or(&[]) {
                if used[o] && o != start {
                    continue;
                }
                let dep = departure(&dirs[o]);
                let mut cw = (r - angle(dep)).rem_euclid(tau);
                if cw <= ANGLE_ZERO {
                    cw += tau;
                }
                if best.is_none_or(|b| cw < b.0) {
                    best = Some((cw, o));
                }
            }
            let Some((_, nxt)) = best else { break };
            if nxt == start {
                ok = true;
                break;
            }
            used[nxt] = true;
            lp.push(nxt);
            cur = nxt;
        }
        if ok {
            loops.push(lp);
        } else {
            // A chain that did not close: harmless when it is shorter than the tolerance (a
            // sub-tolerance sliver at a multiple point, which the loops simply omit).
            let len: f64 = lp
                .iter()
                .map(|&d| {
                    arcs[dirs[d].0]
                        .points
                        .windows(2)
                        .map(|w| dist(w[0], w[1]))
                        .sum::<f64>()
                })
                .sum();
            if len > tol {
                open.0 += 1;
            } else {
                open.1 += 1;
            }
        }
    }
    loops
}

fn directed_points(arcs: &[RawArc], d: (usize, bool)) -> Vec<[f64; 2]> {
    let a = &arcs[d.0];
    if d.1 {
        a.points.clone()
    } else {
        a.points.iter().rev().copied().collect()
    }
}

/// Every loop of the directed arcs with its signed area.
fn loops_of(
    arcs: &[RawArc],
    dirs: &[(usize, bool)],
    polys: &[Poly2],
) -> Vec<(Vec<(usize, bool)>, f64)> {
    trace_loops(arcs, dirs, 0.0, &mut (0, 0))
        .into_iter()
        .map(|lp| {
            let la: Vec<Arc> = lp
                .iter()
                .map(|&d| Arc {
                    label: arcs[dirs[d].0].label,
                    points: directed_points(arcs, dirs[d]),
                })
                .collect();
            (lp.iter().map(|&d| dirs[d]).collect(), loop_area(&la, polys))
        })
        .collect()
}

/// Rounds of [`untangle`]: each quarters the chords' sagitta where they cross, so 24 rounds
/// take a crossing from the tracing tolerance down past double precision.
const UNTANGLE_ROUNDS: usize = 24;

/// [`untangle`] stops when a round finds more than this many times the crossing chords of its
/// first: crossings that bisection resolves never multiply so.
const UNTANGLE_GROWTH: usize = 4;

/// Where two chords of the union's boundary cross although the arcs they stand for do not (two
/// curves closer than the tracing tolerance, beside an acute crossing or a near-tangency: the
/// chords' sagitta is larger than the gap), both chords get their midpoints projected onto
/// their own curves, round after round until no chord crosses another (exact orientation
/// predicates) or [`UNTANGLE_ROUNDS`] are done. Every inserted point lies on its curve like
/// every traced point; the arcs' ends and labels do not change. A crossing that stays (a pair of
/// curves that truly cross between the arrangement's vertices) is left for the slice's
/// self-check, which then refuses the slice.
fn untangle(arcs: &mut [RawArc], polys: &[Poly2]) {
    let on: Vec<usize> = (0..arcs.len())
        .filter(|&i| {
            matches!(arcs[i].label, ArcLabel::Minor(_)) && arcs[i].sides.iter().any(|s| s.0 == 0)
        })
        .collect();
    let mut first = None;
    for _ in 0..UNTANGLE_ROUNDS {
        let marked = crossing_chords(arcs, &on);
        let count: usize = marked.iter().map(|m| m.1.len()).sum();
        // Crossings between curves converge (a lens needs at most twice the chords of its
        // first round); chords that keep multiplying lie along each other (curves that
        // coincide to rounding), which no bisection separates: left to the self-check.
        let first = *first.get_or_insert(count);
        if marked.is_empty() || count > UNTANGLE_GROWTH * first {
            return;
        }
        let mut inserted = 0;
        for (i, chords) in marked {
            let ArcLabel::Minor(k) = arcs[i].label else {
                continue;
            };
            let old = std::mem::take(&mut arcs[i].points);
            let mut pts = Vec::with_capacity(old.len() + chords.len());
            for (j, w) in old.windows(2).enumerate() {
                pts.push(w[0]);
                if chords.binary_search(&j).is_ok() {
                    let mid = [(w[0][0] + w[1][0]) / 2.0, (w[0][1] + w[1][1]) / 2.0];
                    if let Some(q) = project(&polys[k], mid, dist(w[0], w[1])) {
                        if q != w[0] && q != w[1] {
                            pts.push(q);
                            inserted += 1;
                        }
                    }
                }
            }
            pts.extend(old.last().copied());
            arcs[i].points = pts;
        }
        if inserted == 0 {
            return;
        }
    }
}

/// The chords of arcs `on` that cross another chord of them properly (each strictly on both
/// sides of the other, by exact orientation), as (arc, sorted chord indices).
fn crossing_chords(arcs: &[RawArc], on: &[usize]) -> Vec<(usize, Vec<usize>)> {
    // (arc, chord, x range, y range)
    let mut segs: Vec<(usize, usize, [f64; 4])> = Vec::new();
    for &i in on {
        for (j, w) in arcs[i].points.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            segs.push((
                i,
                j,
                [
                    a[0].min(b[0]),
                    a[0].max(b[0]),
                    a[1].min(b[1]),
                    a[1].max(b[1]),
                ],
            ));
        }
    }
    segs.sort_unstable_by(|p, q| p.2[0].total_cmp(&q.2[0]).then((p.0, p.1).cmp(&(q.0, q.1))));
    let chord = |i: usize, j: usize| (arcs[i].points[j], arcs[i].points[j + 1]);
    let orient = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        let p = |x: [f64; 2]| robust::Coord { x: x[0], y: x[1] };
        robust::orient2d(p(a), p(b), p(c))
    };
    let opposite = |x: f64, y: f64| (x > 0.0 && y < 0.0) || (x < 0.0 && y > 0.0);
    let mut hit: Vec<(usize, usize)> = Vec::new();
    for (n, &(i, j, bx)) in segs.iter().enumerate() {
        let (a, b) = chord(i, j);
        for &(k, l, cx) in &segs[n + 1..] {
            if cx[0] > bx[1] {
                break;
            }
            if cx[3] < bx[2] || cx[2] > bx[3] {
                continue;
            }
            let (c, d) = chord(k, l);
            if opposite(orient(a, b, c), orient(a, b, d))
                && opposite(orient(c, d, a), orient(c, d, b))
            {
                hit.push((i, j));
                hit.push((k, l));
            }
        }
    }
    hit.sort_unstable();
    hit.dedup();
    let mut out: Vec<(usize, Vec<usize>)> = Vec::new();
    for (i, j) in hit {
        match out.last_mut() {
            Some((a, v)) if *a == i => v.push(j),
            _ => out.push((i, vec![j])),
        }
    }
    out
}

/// Chains directed boundary arcs into loops and loops into regions; counts the chains that did
/// not close and the holes that lie in no outer loop into `anomalies`.
fn chain(
    arcs: &[RawArc],
    dirs: &[(usize, bool)],
    polys: &[Poly2],
    tol: f64,
    anomalies: &mut Anomalies,
) -> Regions {
    let mut open = (0, 0);
    let loops = trace_loops(arcs, dirs, tol, &mut open);
    anomalies.open_chains += open.0;
    anomalies.short_open_chains += open.1;
    let dpts = |d: &(usize, bool)| directed_points(arcs, *d);
    // Loops to arcs with merged labels, areas.
    struct Loop {
        arcs: Vec<Arc>,
        area: f64,
        corners: Vec<([f64; 2], [usize; 2])>,
    }
    // Where two arcs of one curve join into one, their shared vertex (a merged crossing with
    // curves that do not bound this region, within the merge distance of this one) becomes an
    // interior vertex: it is projected onto the curve, as every other interior vertex is on it.
    let onto = |label: ArcLabel, x: &mut [f64; 2]| {
        if let ArcLabel::Minor(k) = label {
            if !on_curve(&polys[k], *x) {
                if let Some(q) = project(&polys[k], *x, tol) {
                    *x = q;
                }
            }
        }
    };
    let mut built: Vec<Loop> = Vec::new();
    for lp in loops {
        let mut la: Vec<Arc> = Vec::new();
        for d in &lp {
            let pts = dpts(&dirs[*d]);
            let label = arcs[dirs[*d].0].label;
            match la.last_mut() {
                Some(last) if last.label == label => {
                    if let Some(joint) = last.points.last_mut() {
                        onto(label, joint);
                    }
                    last.points.extend_from_slice(&pts[1..]);
                }
                _ => la.push(Arc { label, points: pts }),
            }
        }
        if la.len() > 1 && la[0].label == la[la.len() - 1].label {
            if let Some(last) = la.pop() {
                let mut pts = last.points;
                if let Some(joint) = pts.last_mut() {
                    onto(last.label, joint);
                }
                pts.extend_from_slice(&la[0].points[1..]);
                la[0].points = pts;
            }
        }
        let mut corners = Vec::new();
        for i in 0..la.len() {
            let j = (i + 1) % la.len();
            if la.len() > 1 {
                if let (ArcLabel::Minor(a), ArcLabel::Minor(b)) = (la[i].label, la[j].label) {
                    if a != b {
                        corners.push((la[j].points[0], [a.min(b), a.max(b)]));
                    }
                }
            }
        }
        let area = loop_area(&la, polys);
        if area.abs() > LOOP_AREA_ZERO {
            built.push(Loop {
                arcs: la,
                area,
                corners,
            });
        }
    }
    let mut outers: Vec<Loop> = Vec::new();
    let mut holes: Vec<Loop> = Vec::new();
    for l in built {
        if l.area > 0.0 {
            outers.push(l);
        } else {
            holes.push(l);
        }
    }
    let mut regions: Vec<Region> = outers
        .iter()
        .map(|o| Region {
            outer: o.arcs.clone(),
            holes: Vec::new(),
            area: o.area,
        })
        .collect();
    let mut corners: Vec<([f64; 2], [usize; 2])> =
        outers.iter().flat_map(|o| o.corners.clone()).collect();
    for h in holes {
        let probe = h.arcs[0].points[h.arcs[0].points.len() / 2];
        let mut best: Option<(f64, usize)> = None;
        for (i, o) in outers.iter().enumerate() {
            if o.area > -h.area
                && point_in_loop(&o.arcs, probe)
                && best.is_none_or(|b| o.area < b.0)
            {
                best = Some((o.area, i));
            }
        }
        if let Some((_, i)) = best {
            corners.extend(h.corners.iter().copied());
            regions[i].area += h.area;
            regions[i].holes.push(h.arcs);
        } else if 2.0 * -h.area < tol * loop_length(&h.arcs) {
            // Narrower than the tolerance (width 2·area/perimeter): a sliver between curves
            // closer than the tolerance, whose polylines cross where the curves need not (the
            // signs are read on the curves, the crossings found on the chords). The slice does
            // not resolve it, and a hole in no region bounds no area: left out.
            anomalies.sliver_holes += 1;
        } else {
            corners.extend(h.corners.iter().copied());
            anomalies.orphan_holes += 1;
        }
    }
    // Deterministic order: by leftmost-lowest vertex of the outer loop.
    regions.sort_by(|a, b| {
        let k = |r: &Region| {
            r.outer
                .iter()
                .flat_map(|a| a.points.iter())
                .fold([f64::INFINITY; 2], |m, p| {
                    if (p[0], p[1]) < (m[0], m[1]) {
                        *p
                    } else {
                        m
                    }
                })
        };
        let (ka, kb) = (k(a), k(b));
        (ka[0], ka[1])
            .partial_cmp(&(kb[0], kb[1]))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    // `+ 0.0`: a float sum of nothing is -0.0, and an empty slice's area is 0.
    let area = regions.iter().map(|r| r.area).sum::<f64>() + 0.0;
    Regions {
        regions,
        area,
        corners,
    }
}

/// Signed area of a loop: the polygon's area plus, for curved arcs, the area between each chord
/// and the curve (Simpson: 2/3 · chord · sagitta), so the error is O(h^5) per segment.
fn loop_area(arcs: &[Arc], polys: &[Poly2]) -> f64 {
    let mut a = 0.0;
    for arc in arcs {
        for w in arc.points.windows(2) {
            a += w[0][0] * w[1][1] - w[1][0] * w[0][1];
        }
    }
    a *= 0.5;
    for arc in arcs {
        if let ArcLabel::Minor(k) = arc.label {
            for w in arc.points.windows(2) {
                let d = [w[1][0] - w[0][0], w[1][1] - w[0][1]];
                let c = norm2(d[0], d[1]);
                if c == 0.0 {
                    continue;
                }
                let m = [(w[0][0] + w[1][0]) / 2.0, (w[0][1] + w[1][1]) / 2.0];
                if let Some(q) = project(&polys[k], m, c) {
                    // Right normal of the travel direction: the region is on the left.
                    let nr = [d[1] / c, -d[0] / c];
                    let s = (q[0] - m[0]) * nr[0] + (q[1] - m[1]) * nr[1];
                    a += 2.0 / 3.0 * c * s;
                }
            }
        }
    }
    a
}

/// The lengths of a loop's chords, in order.
pub(crate) fn chord_lengths(arcs: &[Arc]) -> impl Iterator<Item = f64> + '_ {
    arcs.iter()
        .flat_map(|a| a.points.windows(2))
        .map(|w| dist(w[0], w[1]))
}

/// Length of a loop's polylines.
fn loop_length(arcs: &[Arc]) -> f64 {
    chord_lengths(arcs).sum()
}

/// Even-odd point-in-polygon for a loop of arcs.
pub fn point_in_loop(arcs: &[Arc], p: [f64; 2]) -> bool {
    let mut inside = false;
    for arc in arcs {
        for w in arc.points.windows(2) {
            let (a, b) = (w[0], w[1]);
            if (a[1] > p[1]) != (b[1] > p[1]) {
                let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                if x > p[0] {
                    inside = !inside;
                }
            }
        }
    }
    inside
}

/// Whether `p` lies in one of the regions (outer minus holes), by the polygons.
pub fn regions_contain(regions: &[Region], p: [f64; 2]) -> bool {
    regions
        .iter()
        .any(|r| point_in_loop(&r.outer, p) && !r.holes.iter().any(|h| point_in_loop(h, p)))
}

/// Distance from `p` to the nearest boundary polyline of the regions.
pub fn boundary_distance(regions: &[Region], p: [f64; 2]) -> f64 {
    let mut best = f64::INFINITY;
    for r in regions {
        for lp in std::iter::once(&r.outer).chain(r.holes.iter()) {
            for arc in lp {
                for w in arc.points.windows(2) {
                    best = best.min(seg_seg_distance(w[0], w[1], p, p));
                }
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slice::trace::{trace_curve, TraceOptions, MAX_POINTS};

    fn unit_rect() -> Rect {
        Rect {
            lo: [-1.0, -1.0],
            hi: [1.0, 1.0],
        }
    }

    /// Minor `{i, j}` of a point mass with anchors `a` in the plane: `det[a_i - p, a_j - p]`,
    /// linear in p = (u, v); it vanishes on the line through the two anchors.
    fn point_minor(ai: [f64; 2], aj: [f64; 2]) -> Poly2 {
        let mut c = [0.0; 10];
        c[0] = ai[0] * aj[1] - ai[1] * aj[0];
        c[1] = ai[1] - aj[1];
        c[2] = aj[0] - ai[0];
        Poly2 { c }
    }

    /// A planar point mass with anchors `a` in the unit box: its minors, their polynomials and
    /// their branches traced at 1e-6.
    fn point_mass_curves(a: &[[f64; 2]]) -> (MinorSet, Vec<Poly2>, Vec<Vec<Branch>>) {
        let set = MinorSet::new(a.len(), 2).unwrap();
        let polys: Vec<Poly2> = set
            .minors
            .iter()
            .map(|k| point_minor(a[k[0]], a[k[1]]))
            .collect();
        let opts = TraceOptions {
            tolerance: 1e-6,
            max_points: MAX_POINTS,
        };
        let branches = polys
            .iter()
            .map(|p| trace_curve(p, &unit_rect(), &opts).unwrap().0)
            .collect();
        (set, polys, branches)
    }

    /// A point mass with three anchors, the triangle (-0.5, -0.5), (0.5, -0.5), (-0.5, 0.5)
    /// inside the unit box: minors, polynomials and traced branches.
    fn triangle() -> (MinorSet, Vec<Poly2>, Vec<Vec<Branch>>) {
        point_mass_curves(&[[-0.5, -0.5], [0.5, -0.5], [-0.5, 0.5]])
    }

    /// The triangle's curves with every branch kept, in the unit box.
    struct Triangle {
        set: MinorSet,
        polys: Vec<Poly2>,
        branches: Vec<Vec<Branch>>,
        kept: Kept,
        rect: Rect,
    }

    impl Triangle {
        fn new() -> Triangle {
            let (set, polys, branches) = triangle();
            let kept = kept_all(&branches);
            Triangle {
                set,
                polys,
                branches,
                kept,
                rect: unit_rect(),
            }
        }

        fn curves(&self) -> Curves<'_> {
            Curves {
                set: &self.set,
                polys: &self.polys,
                branches: &self.branches,
                kept: &self.kept,
                rect: &self.rect,
                tol: 1e-6,
                facets: false,
                jobs: 1,
            }
        }
    }

    fn kept_all(branches: &[Vec<Branch>]) -> Kept {
        Kept {
            keep: branches.iter().map(|b| vec![true; b.len()]).collect(),
            aliases: (0..branches.len()).map(|k| vec![k]).collect(),
            alias_reach: ON_EPS,
        }
    }

    /// The pair loop over partner groups finds exactly the intersections of the loop over all
    /// pairs for the partner pairs, in the same order: for six point-mass anchors (15 lines
    /// crossing in the box), with the partners of the slice's first pass (cable sets differing
    /// in one cable) and their complement, which together give every intersection.
    #[test]
    fn partner_groups_find_the_all_pairs_intersections_of_their_pairs() {
        let a = [
            [-0.9, -0.7],
            [0.8, -0.85],
            [0.95, 0.6],
            [-0.2, 0.9],
            [-0.8, 0.3],
            [0.1, -0.2],
        ];
        let (set, polys, branches) = point_mass_curves(&a);
        let rect = unit_rect();
        let kept = kept_all(&branches);
        let segs = segments(&branches, &kept.keep, None, 1e-6);
        let all = find_hits(&segs, &branches, &polys, &rect, 1e-6, None, 1);
        assert!(all.len() > 20, "{} intersections", all.len());
        let shares = |x: usize, y: usize| {
            let (kx, ky) = (&set.minors[x], &set.minors[y]);
            x == y || kx.iter().filter(|c| ky.contains(c)).count() + 1 == kx.len()
        };
        let nm = polys.len();
        let near = Partners::new(nm, shares);
        let far = Partners::new(nm, |x, y| !shares(x, y));
        let with = find_hits(&segs, &branches, &polys, &rect, 1e-6, Some(&near), 2);
        let without = find_hits(&segs, &branches, &polys, &rect, 1e-6, Some(&far), 3);
        let pick = |keep: bool| -> Vec<Hit> {
            all.iter()
                .filter(|h| shares(h.0, h.1) == keep)
                .cloned()
                .collect()
        };
        assert!(!with.is_empty() && !without.is_empty());
        assert_eq!(with, pick(true));
        assert_eq!(without, pick(false));
    }

    #[test]
    fn merge_joins_near_vertices_but_keeps_box_vertices_on_their_side() {
        let rect = unit_rect();
        let tol = 1e-4;
        let r = MERGE_FRACTION * tol;
        let pts = [
            [0.2, 0.3],
            [0.2 + 0.5 * r, 0.3],  // merges with 0
            [0.2 + 3.0 * r, 0.3],  // too far
            [0.4, -1.0],           // on the bottom side
            [0.4, -1.0 + 0.5 * r], // just inside: stays apart from the side vertex
            [0.4 + 0.5 * r, -1.0], // on the same side: merges with 3
        ];
        let rep = merge_vertices(&pts, &rect, tol);
        assert_eq!(rep, vec![0, 0, 2, 3, 4, 3]);
    }

    #[test]
    fn lone_ends_join_the_nearest_vertex_and_are_counted() {
        let rect = unit_rect();
        let tol = 1e-4;
        let pts = [[0.0, 0.0], [0.0, 5.0 * tol], [0.3, 0.3], [0.5, -1.0]];
        let split = |vertex, end| Split {
            seg: 0,
            t: 0.0,
            vertex,
            end,
        };
        // Vertex 1 is a branch end off the box (joins 0); 3 is an end on the box (stays);
        // 2 is an intersection, not an end.
        let splits = vec![vec![vec![split(1, true), split(3, true), split(2, false)]]];
        let mut rep = vec![0, 1, 2, 3];
        let joined = join_lone_ends(&pts, &splits, &rect, tol, &mut rep);
        assert_eq!(joined, 1);
        assert_eq!(rep, vec![0, 0, 2, 3]);
        // Beyond JOIN_REACH tolerances nothing is joined.
        let far = [
            [0.0, 0.0],
            [0.0, 2.0 * JOIN_REACH * tol],
            [0.3, 0.3],
            [0.5, -1.0],
        ];
        let mut rep = vec![0, 1, 2, 3];
        assert_eq!(join_lone_ends(&far, &splits, &rect, tol, &mut rep), 0);
    }

    #[test]
    fn box_arcs_run_counter_clockwise_through_side_vertices() {
        let rect = unit_rect();
        let edges = rect.edges();
        let mut pts: Vec<[f64; 2]> = edges.iter().map(|e| e.0).collect();
        pts.push([0.25, -1.0]); // on the bottom
        pts.push([1.0, 0.5]); // on the right
        pts.push([0.0, 0.0]); // inside: not on any side
        let rep: Vec<usize> = (0..pts.len()).collect();
        let arcs = box_arcs(&rect, &pts, &rep, [0, 1, 2, 3]);
        assert_eq!(arcs.len(), 6);
        for w in arcs.windows(2) {
            assert_eq!(w[0].to, w[1].from, "box arcs chain");
        }
        assert_eq!(arcs[5].to, arcs[0].from, "and close");
        let labels: Vec<ArcLabel> = arcs.iter().map(|a| a.label).collect();
        use BoxSide::*;
        assert_eq!(
            labels,
            [YMin, YMin, XMax, XMax, YMax, XMin]
                .map(ArcLabel::Box)
                .to_vec()
        );
        for a in &arcs {
            let ArcLabel::Box(side) = a.label else {
                unreachable!()
            };
            let k = side.fixed_axis();
            assert_eq!(a.points[0][k], a.points[1][k]);
        }
    }

    #[test]
    fn branches_are_cut_at_their_vertices() {
        let t = Triangle::new();
        let curves = t.curves();
        let polys = &t.polys;
        let hits = Vec::new();
        let placed = place_vertices(&curves, &hits);
        // Three lines across the box: two ends each, plus four corners.
        assert_eq!(placed.verts.pts.len(), 3 * 2 + 4);
        let rep: Vec<usize> = (0..placed.verts.pts.len()).collect();
        let arcs = cut_arcs(&curves, &placed.splits, &placed.verts.pts, &rep);
        assert_eq!(arcs.len(), 3, "one arc per uncut line");
        for a in &arcs {
            let ArcLabel::Minor(k) = a.label else {
                unreachable!()
            };
            for q in &a.points {
                assert!(on_curve(&polys[k], *q));
            }
            assert_eq!(placed.verts.pts[a.from], a.points[0]);
            assert_eq!(placed.verts.pts[a.to], *a.points.last().unwrap());
        }
    }

    #[test]
    fn classification_puts_the_triangle_on_the_inner_side_of_each_edge() {
        let (set, polys, branches) = triangle();
        let arr = build(&set, &polys, &branches, &unit_rect(), 1e-6, false, 1);
        assert_eq!(arr.anomalies, Anomalies::default());
        assert_eq!(arr.workspace.regions.len(), 1);
        assert!(
            (arr.workspace.area - 0.5).abs() < 1e-12,
            "{}",
            arr.workspace.area
        );
        assert_eq!(arr.workspace.corners.len(), 3);
        assert!(arr.workspace.contains([-0.25, -0.25]));
        assert!(!arr.workspace.contains([0.25, 0.25]));
        // One sub-robot (the robot itself): its region is the union's.
        assert_eq!(arr.sub_robots.len(), 1);
        assert_eq!(arr.sub_robots[0].area, arr.workspace.area);
        // Every boundary arc lies on a minor and has the triangle on its left.
        for a in &arr.workspace.regions[0].outer {
            let ArcLabel::Minor(_) = a.label else {
                panic!("the triangle touches no box side")
            };
            let (p, q) = (a.points[0], a.points[1]);
            let m = [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0];
            let left = [m[0] - (q[1] - p[1]) * 1e-3, m[1] + (q[0] - p[0]) * 1e-3];
            assert!(arr.workspace.contains(left));
        }
    }

    #[test]
    fn first_pass_classifies_sub_robots_only() {
        let t = Triangle::new();
        let curves = t.curves();
        let sub = assemble(&curves, &[], Owners::SubRobots);
        assert!(sub.arcs.iter().all(|a| a.sides.iter().all(|s| s.0 != 0)));
        assert!(sub.arcs.iter().any(|a| !a.sides.is_empty()));
        let all = assemble(
            &curves,
            &[],
            Owners::All {
                counts: Counting::Absolute,
            },
        );
        assert!(all.arcs.iter().any(|a| a.sides.iter().any(|s| s.0 == 0)));
        // With counts, a curve arc has the sub-robot count of each side.
        assert!(all
            .arcs
            .iter()
            .filter(|a| matches!(a.label, ArcLabel::Minor(_)))
            .all(|a| a.counts[0] + a.counts[1] <= 1));
    }

    /// The unit circle u² + v² − 1 and the line u − 0.5.
    fn circle_and_line() -> (Poly2, Poly2) {
        let mut c = [0.0; 10];
        (c[0], c[3], c[5]) = (-1.0, 1.0, 1.0);
        let mut l = [0.0; 10];
        (l[0], l[1]) = (-0.5, 1.0);
        (Poly2 { c }, Poly2 { c: l })
    }

    #[test]
    fn a_crossing_is_found_along_a_chord_by_bisection() {
        let (f, g) = circle_and_line();
        let (a0, a1) = ([0.3, 0.91_f64.sqrt()], [0.7, 0.51_f64.sqrt()]);
        let x = crossing_on_segment(&f, &g, a0, a1, 0.05).unwrap();
        assert!(
            (x[0] - 0.5).abs() < 1e-14 && (x[1] - 0.75_f64.sqrt()).abs() < 1e-14,
            "{x:?}"
        );
        // No sign change of G along the chord: none.
        assert_eq!(crossing_on_segment(&f, &g, a1, [0.8, 0.6], 0.05), None);
    }

    #[test]
    fn near_branch_searches_round_the_segment_then_the_whole_polyline() {
        let pts: Vec<[f64; 2]> = (0..40).map(|i| [i as f64 * 0.1, 0.0]).collect();
        assert!(near_branch(&pts, 3, [0.35, 1e-3], 2e-3));
        // Far along the branch from the segment that found it.
        assert!(near_branch(&pts, 3, [3.55, -1e-3], 2e-3));
        assert!(!near_branch(&pts, 3, [0.35, 3e-3], 2e-3));
        assert!(!near_branch(&pts[..1], 0, [0.0, 0.0], 1.0));
    }

    fn minor_arc(k: usize, from: usize, to: usize, points: Vec<[f64; 2]>) -> RawArc {
        RawArc {
            label: ArcLabel::Minor(k),
            from,
            to,
            points,
            sides: Vec::new(),
            counts: [0, 0],
            delta: 0,
            branch: Some((k, 0)),
            segs: vec![(0, 0)],
        }
    }

    #[test]
    fn arcs_are_cut_where_a_nearly_coincident_curve_runs_along_them() {
        // Minor 0: v = 0. Minor 1: v = 1e-12 (u² − 1/4), the same line to 1e-12 between its
        // crossings (−1/2, 0) and (1/2, 0) with minors 3 and 4, lines of slope −1e-12 through
        // them. Minors 2 (u = 0) and 5 (u = v) cross at the origin, at a right angle.
        let line = |c0: f64, cu: f64, cv: f64| {
            let mut c = [0.0; 10];
            (c[0], c[1], c[2]) = (c0, cu, cv);
            Poly2 { c }
        };
        let mut p1 = line(0.25e-12, 0.0, 1.0);
        p1.c[3] = -1e-12;
        let polys = [
            line(0.0, 0.0, 1.0),
            p1,
            line(0.0, 1.0, 0.0),
            line(0.5e-12, 1e-12, 1.0),
            line(-0.5e-12, 1e-12, 1.0),
            line(0.0, 1.0, -1.0),
        ];
        let pts = vec![
            [-1.0, 0.0],
            [1.0, 0.0],
            [-0.5, 0.0],
            [0.5, 0.0],
            [0.0, 0.0],
            [0.0, 0.5],
            [-0.9, 0.4e-12],
            [0.9, -0.4e-12],
            [0.5, 0.5],
        ];
        let mut arcs = vec![
            // Minor 0 from u = −1 to 1, in three chords.
            minor_arc(0, 0, 1, vec![pts[0], [-0.2, 0.0], [0.3, 0.0], pts[1]]),
            // Minor 1 along it from u = −1/2 to 1/2: its ends cut minor 0.
            minor_arc(1, 2, 3, vec![pts[2], pts[3]]),
            minor_arc(3, 2, 6, vec![pts[2], pts[6]]),
            minor_arc(4, 3, 7, vec![pts[3], pts[7]]),
            // Crossing at the origin, on minors 0 and 1 but along neither: no cut there.
            minor_arc(2, 4, 5, vec![pts[4], pts[5]]),
            minor_arc(5, 4, 8, vec![pts[4], pts[8]]),
        ];
        split_at_coincident_vertices(&mut arcs, &pts, &polys, 1e-5, 1e-3);
        let ends: Vec<(usize, usize, usize)> = arcs
            .iter()
            .map(|a| match a.label {
                ArcLabel::Minor(k) => (k, a.from, a.to),
                ArcLabel::Box(_) => unreachable!(),
            })
            .collect();
        assert_eq!(
            ends,
            vec![
                (0, 0, 2),
                (0, 2, 3),
                (0, 3, 1),
                (1, 2, 3),
                (3, 2, 6),
                (4, 3, 7),
                (2, 4, 5),
                (5, 4, 8)
            ]
        );
        // The pieces keep minor 0's points in order, through the cut vertices.
        assert_eq!(arcs[0].points, vec![pts[0], pts[2]]);
        assert_eq!(
            arcs[1].points,
            vec![pts[2], [-0.2, 0.0], [0.3, 0.0], pts[3]]
        );
        assert_eq!(arcs[2].points, vec![pts[3], pts[1]]);
    }
}
