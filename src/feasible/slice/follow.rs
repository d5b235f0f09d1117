//! Following the boundary by continuation, for a slice whose finest grid still leaves features
//! finer than its cells (pieces it could not refine, or nodes on the wrong side): horns and
//! slivers that taper below a cell, which the grid cuts into fragments.
//!
//! **Method.** From a boundary point (a vertex of the grid's loops, on its binding facet's zero
//! set to the last bits) the loop is followed with the inside on the left, on one facet at a
//! time:
//!
//! - a step of length h along the facet function's tangent (its gradient by central
//!   differences), then back onto that facet's zero set along its gradient (the first sign
//!   change of the facet function out to h, then Illinois steps to the last bits);
//! - if M ≥ 0 there the facet still binds, and the chord is kept when the facet's zero set is
//!   within the tolerance of its midpoint; h then grows or shrinks with that distance, never
//!   beyond the finest grid's cell;
//! - if M < 0 there another facet crossed between: the crease of the two is found by bisection
//!   along the facet's zero set (robust where the two meet at a small angle, as at a horn's
//!   tip), kept when no third facet is negative there, and the loop goes on along the other;
//! - where nothing works down to a floor of h ([`FOLLOW_STEP_FLOOR`]
//!   of the tolerance), the loop leaves by the point where the boundary crosses a small circle
//!   around the last point with the inside on its left (a kink of a facet function, a tip), or,
//!   where a horn is thinner than the circle's samples, crosses it along the normal to its far
//!   side within the tolerance: the rest of that tip is cut off and counted
//!   ([`FeasibleStats::unrefined`](super::FeasibleStats::unrefined));
//! - at the box the loop walks the sides counter-clockwise (the region on the left) to the
//!   next point where M turns negative, by the grid's own nodes on the sides.
//!
//! A loop closes where a chord passes within twice the tolerance of one of its earlier points,
//! running the same way (points before that are a spur and dropped). Every seed must lie on a
//! followed loop; a loop along the box alone is kept from the grid.
//!
//! **Guaranteed:** every vertex is a bracketed root of M on its facet, a crease with M ≥ 0, or a
//! box corner, so the slice's self-checks (vertices on the boundary, no crossing, the LP) apply
//! unchanged, and the certification behind the grid is run again on the followed regions.
//! **Not guaranteed:** a feature narrower than a step's probes beside the followed boundary is
//! not seen (as for the grid's pieces). Anything the follower cannot do (a ridge where the
//! margin's maximum is zero to rounding, a cable of zero length, a loop that never closes
//! within [`FOLLOW_MAX_STEPS`], a seed off every loop) makes it give
//! up, and the grid's loops stand, flagged as before.

use super::{FastMap, Field, FOLLOW_MAX_STEPS, FOLLOW_STEP_FLOOR, ROOT_WIDTH};
use crate::feasible::FacetId;
use crate::poly::seg_point_distance;
use crate::slice::arrangement::BoxSide;

/// What the segment that ends at a followed point runs along.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Along {
    /// A facet's zero set.
    Facet(FacetId),
    /// A side of the box.
    Box(BoxSide),
}

/// A followed loop: its points in order, each with what the segment ending at it runs along
/// (the first point's is that of the closing segment). The loop closes from its last point
/// back to its first.
pub(super) type Followed = Vec<([f64; 2], Along)>;

/// The box's sides as the grid's nodes on them, counter-clockwise from the lower-left corner:
/// each node, whether M ≥ 0 there, and whether it is a corner.
pub(super) struct Ring {
    /// Nodes, counter-clockwise.
    pub(super) nodes: Vec<([f64; 2], bool, bool)>,
    /// The side of the edge from node k to node k + 1 (mod the count).
    pub(super) sides: Vec<BoxSide>,
}

impl Ring {
    /// The ring of an `nc`-cell grid: `node(i, j)` a node's position, `inside(i, j)` its sign.
    pub(super) fn new(
        nc: [usize; 2],
        node: impl Fn(usize, usize) -> [f64; 2],
        inside: impl Fn(usize, usize) -> bool,
    ) -> Ring {
        let mut ij: Vec<(usize, usize, BoxSide)> = Vec::new();
        ij.extend((0..nc[0]).map(|i| (i, 0, BoxSide::YMin)));
        ij.extend((0..nc[1]).map(|j| (nc[0], j, BoxSide::XMax)));
        ij.extend((1..=nc[0]).rev().map(|i| (i, nc[1], BoxSide::YMax)));
        ij.extend((1..=nc[1]).rev().map(|j| (0, j, BoxSide::XMin)));
        let corner = |i: usize, j: usize| (i == 0 || i == nc[0]) && (j == 0 || j == nc[1]);
        Ring {
            nodes: ij
                .iter()
                .map(|&(i, j, _)| (node(i, j), inside(i, j), corner(i, j)))
                .collect(),
            sides: ij.iter().map(|&(_, _, s)| s).collect(),
        }
    }

    /// The edge (index of its first node) holding `p`, a point on the box's sides.
    fn edge_of(&self, p: [f64; 2]) -> Option<usize> {
        let n = self.nodes.len();
        (0..n).find(|&k| {
            let (a, b) = (self.nodes[k].0, self.nodes[(k + 1) % n].0);
            let k_axis = match self.sides[k] {
                BoxSide::YMin | BoxSide::YMax => 0,
                BoxSide::XMin | BoxSide::XMax => 1,
            };
            let fixed = 1 - k_axis;
            p[fixed] == a[fixed]
                && p[k_axis] >= a[k_axis].min(b[k_axis])
                && p[k_axis] <= a[k_axis].max(b[k_axis])
        })
    }
}

/// The box side a point is on, with its counter-clockwise direction and the index of the
/// coordinate it fixes.
fn side_frame(side: BoxSide) -> ([f64; 2], usize) {
    match side {
        BoxSide::YMin => ([1.0, 0.0], 1),
        BoxSide::XMax => ([0.0, 1.0], 0),
        BoxSide::YMax => ([-1.0, 0.0], 1),
        BoxSide::XMin => ([0.0, -1.0], 0),
    }
}

/// Follows every loop of the boundary through `seeds` (points of the grid's loops on facet
/// arcs), with the number of horn tips cut off thinner than the tolerance; `None` when one of
/// them cannot be followed. `cap` bounds a step, `tol` the chords'
/// distance from the boundary.
pub(super) fn follow_all(
    field: &mut Field,
    ring: &Ring,
    seeds: &[[f64; 2]],
    tol: f64,
    cap: f64,
) -> Option<(Vec<Followed>, usize)> {
    let bx = field.bbox;
    let near_box = |p: [f64; 2]| {
        (0..2).any(|k| (p[k] - bx[0][k]).abs() <= tol || (bx[1][k] - p[k]).abs() <= tol)
    };
    let mut loops: Vec<Followed> = Vec::new();
    let mut budget = FOLLOW_MAX_STEPS;
    let mut cut = 0;
    for &s in seeds {
        if near_box(s) || loops.iter().any(|l| near_loop(l, s, 2.0 * tol)) {
            continue;
        }
        let l = follow_loop(field, ring, s, tol, cap, &mut budget, &mut cut)?;
        loops.push(l);
    }
    // Every seed on a followed loop (a seed by the box, skipped above, too).
    seeds
        .iter()
        .all(|&s| loops.iter().any(|l| near_loop(l, s, 2.0 * tol)))
        .then_some((loops, cut))
}

/// Whether `p` lies within `d` of the closed polyline `l`.
fn near_loop(l: &Followed, p: [f64; 2], d: f64) -> bool {
    let n = l.len();
    (0..n).any(|k| seg_point_distance(l[k].0, l[(k + 1) % n].0, p) <= d)
}

/// The unit tangent of facet `f`'s zero set at `x` with the inside (f > 0) on the left, and
/// the unit inward normal; `None` where the function is undefined or flat.
fn frame_at(field: &mut Field, f: FacetId, x: [f64; 2], h: f64) -> Option<([f64; 2], [f64; 2])> {
    let gx = field.facet(f, [x[0] + h, x[1]])? - field.facet(f, [x[0] - h, x[1]])?;
    let gy = field.facet(f, [x[0], x[1] + h])? - field.facet(f, [x[0], x[1] - h])?;
    let n = gx.hypot(gy);
    if !(n > 0.0 && n.is_finite()) {
        return None;
    }
    let g = [gx / n, gy / n];
    Some(([g[1], -g[0]], g))
}

/// The point nearest `y` on facet `f`'s zero set along the line `y + s·n` (the first sign
/// change of f out to `reach` either way, then Illinois steps on f): the end of the bracket
/// where f ≥ 0.
fn facet_root(
    field: &mut Field,
    f: FacetId,
    y: [f64; 2],
    n: [f64; 2],
    reach: f64,
    width: f64,
) -> Option<[f64; 2]> {
    let fy = field.facet(f, y)?;
    if fy == 0.0 {
        return Some(y);
    }
    // f grows along n: f > 0 at y means its zero lies against n.
    let dir = if fy > 0.0 { -1.0 } else { 1.0 };
    let mut prev = (y, fy);
    let mut s = reach / 64.0;
    while s <= reach * (1.0 + 1e-12) {
        let q = [y[0] + dir * s * n[0], y[1] + dir * s * n[1]];
        let fq = field.facet(f, q)?;
        if (fq >= 0.0) != (fy >= 0.0) {
            let (a, b, fa, fb) = if fy >= 0.0 {
                (prev.0, q, prev.1, fq)
            } else {
                (q, prev.0, fq, prev.1)
            };
            return Some(field.illinois(Some(f), a, b, fa, fb, width)?.0);
        }
        prev = (q, fq);
        s *= 2.0;
    }
    None
}

/// The distance from the chord `x`–`z` (both on facet `f`'s zero set) to that zero set at the
/// chord's midpoint, along its normal (infinite when none is found within the chord's length).
fn chord_deviation(field: &mut Field, f: FacetId, x: [f64; 2], z: [f64; 2], width: f64) -> f64 {
    let d = [z[0] - x[0], z[1] - x[1]];
    let len = d[0].hypot(d[1]);
    if !(len > 0.0) {
        return 0.0;
    }
    let mid = [(x[0] + z[0]) / 2.0, (x[1] + z[1]) / 2.0];
    let nrm = [-d[1] / len, d[0] / len];
    match facet_root(field, f, mid, nrm, len, width) {
        Some(w) => (w[0] - mid[0]).hypot(w[1] - mid[1]),
        None => f64::INFINITY,
    }
}

/// The crease of facets `a` and `b` on `a`'s zero set between `x` (where `b` ≥ 0) and `z`
/// (where `b` < 0), both on `a`'s zero set: bisection on the chord, each point taken back onto
/// `a`'s zero set along the chord's normal, to `width`. Robust where the two zero sets meet at
/// a small angle, where Newton's method on the pair is ill-conditioned.
fn crease_along(
    field: &mut Field,
    (a, b): (FacetId, FacetId),
    x: [f64; 2],
    z: [f64; 2],
    width: f64,
) -> Option<[f64; 2]> {
    let d = [z[0] - x[0], z[1] - x[1]];
    let len = d[0].hypot(d[1]);
    if !(len > 0.0) {
        return None;
    }
    let nrm = [-d[1] / len, d[0] / len];
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let mut best = None;
    for _ in 0..64 {
        if (hi - lo) * len <= width {
            break;
        }
        let tau = 0.5 * (lo + hi);
        let y = [x[0] + tau * d[0], x[1] + tau * d[1]];
        let w = facet_root(field, a, y, nrm, len, width)?;
        if field.facet(b, w)? >= 0.0 {
            lo = tau;
            best = Some(w);
        } else {
            hi = tau;
        }
    }
    // b < 0 all the way down to x: the crease is x itself, to `width`.
    match best {
        Some(w) => Some(w),
        None => (field.facet(b, x)? >= 0.0).then_some(x),
    }
}

/// Where the boundary leaves the circle of radius `r` around `x` (a boundary point): on the
/// circle, counter-clockwise, M turns from negative to ≥ 0 where a branch leaves with the
/// inside on its left; of those, the one nearest the direction `t`. The point (bracketed on the
/// circle to `width`) and the facet negative just outside it.
fn circle_exit(
    field: &mut Field,
    x: [f64; 2],
    t: [f64; 2],
    r: f64,
    width: f64,
) -> Option<([f64; 2], FacetId)> {
    const SAMPLES: usize = 96;
    let at = |angle: f64| [x[0] + r * angle.cos(), x[1] + r * angle.sin()];
    let base = t[1].atan2(t[0]);
    let step = std::f64::consts::TAU / SAMPLES as f64;
    // Of the exits, the one whose angle is nearest t's.
    let mut best: Option<(f64, f64, f64)> = None;
    let m: Vec<f64> = (0..=SAMPLES)
        .map(|k| field.m(at(base - std::f64::consts::PI + k as f64 * step)))
        .collect();
    if m.iter().any(|v| !v.is_finite()) {
        return None;
    }
    for k in 0..SAMPLES {
        if m[k] < 0.0 && m[k + 1] >= 0.0 {
            let a0 = base - std::f64::consts::PI + k as f64 * step;
            let off = (a0 + 0.5 * step - base).abs();
            if best.is_none_or(|(o, _, _)| off < o) {
                best = Some((off, a0, a0 + step));
            }
        }
    }
    let (_, mut out_a, mut in_a) = best?;
    for _ in 0..64 {
        if (in_a - out_a).abs() * r <= width {
            break;
        }
        let mid = 0.5 * (out_a + in_a);
        if field.m(at(mid)) >= 0.0 {
            in_a = mid;
        } else {
            out_a = mid;
        }
    }
    let facet = field.binding(at(out_a))?;
    Some((at(in_a), facet))
}

/// The far side of a sliver thinner than `tol` at the boundary point `x`: along the inward
/// normal `n`, the boundary point where M turns negative again (M < 0 at `tol`, then halving
/// until M ≥ 0 brackets it). The point and the facet negative beyond it.
fn across(
    field: &mut Field,
    x: [f64; 2],
    n: [f64; 2],
    tol: f64,
    width: f64,
) -> Option<([f64; 2], FacetId)> {
    let at = |s: f64| [x[0] + s * n[0], x[1] + s * n[1]];
    let mut s = tol;
    let mut ms = field.m(at(s));
    if !(ms < 0.0) {
        return None;
    }
    for _ in 0..64 {
        let half = s / 2.0;
        let mh = field.m(at(half));
        if !mh.is_finite() {
            return None;
        }
        if mh >= 0.0 {
            let (a, b, _, _, hint) = field.bracket(at(half), at(s), mh, ms, width, None);
            let facet = hint.or_else(|| field.binding(b))?;
            return (a != x).then_some((a, facet));
        }
        (s, ms) = (half, mh);
    }
    None
}

/// A loop being followed: its points, and their indices by square cells of the largest step
/// (to find where the loop comes back onto itself).
struct Path {
    out: Followed,
    cells: FastMap<(i64, i64), Vec<usize>>,
    size: f64,
}

impl Path {
    fn key(&self, p: [f64; 2]) -> (i64, i64) {
        (
            (p[0] / self.size).floor() as i64,
            (p[1] / self.size).floor() as i64,
        )
    }

    fn push(&mut self, p: [f64; 2], along: Along) {
        let k = self.key(p);
        self.cells.entry(k).or_default().push(self.out.len());
        self.out.push((p, along));
    }

    /// The earliest point (not among the last few) that the chord `x`–`z` passes within `d`
    /// of, between its ends, where the loop ran the same way: the loop has come round to it.
    fn comes_back(&self, x: [f64; 2], z: [f64; 2], d: f64) -> Option<usize> {
        let dir = [z[0] - x[0], z[1] - x[1]];
        let l2 = dir[0] * dir[0] + dir[1] * dir[1];
        if !(l2 > 0.0) {
            return None;
        }
        let recent = self.out.len().saturating_sub(4);
        let (kx, kz) = (self.key(x), self.key(z));
        let mut best: Option<usize> = None;
        for i in kx.0.min(kz.0) - 1..=kx.0.max(kz.0) + 1 {
            for j in kx.1.min(kz.1) - 1..=kx.1.max(kz.1) + 1 {
                for &k in self.cells.get(&(i, j)).into_iter().flatten() {
                    if k >= recent || best.is_some_and(|b| b <= k) {
                        continue;
                    }
                    let p = self.out[k].0;
                    let along = ((p[0] - x[0]) * dir[0] + (p[1] - x[1]) * dir[1]) / l2;
                    if !(0.0..=1.0).contains(&along) || seg_point_distance(x, z, p) > d {
                        continue;
                    }
                    // The way the loop ran at p: towards its next point.
                    let q = self.out[k + 1].0;
                    if (q[0] - p[0]) * dir[0] + (q[1] - p[1]) * dir[1] > 0.0 {
                        best = Some(k);
                    }
                }
            }
        }
        best
    }

    /// The loop closed at point `k`: the points before it (a spur the loop does not come back
    /// to) dropped; the closing segment runs along `along`.
    fn closed(mut self, k: usize, along: Along) -> Followed {
        let mut l = self.out.split_off(k);
        l[0].1 = along;
        l
    }
}

/// Follows one loop from the boundary point `seed` (see the module docs).
fn follow_loop(
    field: &mut Field,
    ring: &Ring,
    seed: [f64; 2],
    tol: f64,
    cap: f64,
    budget: &mut usize,
    cut: &mut usize,
) -> Option<Followed> {
    let bx = field.bbox;
    let diag = (bx[1][0] - bx[0][0]).hypot(bx[1][1] - bx[0][1]);
    let width = ROOT_WIDTH * diag;
    let fd = 1e-7 * cap;
    let floor = FOLLOW_STEP_FLOOR * tol;
    let mut facet = field.binding(seed)?;
    let mut path = Path {
        out: Vec::new(),
        cells: FastMap::default(),
        size: cap,
    };
    path.push(seed, Along::Facet(facet));
    let mut x = seed;
    let mut h = cap / 4.0;
    // Where the loop last turned without a step of its own (a circle's exit, a tip cut off):
    // a second turn there would go round and round.
    let mut turned_at: Option<[f64; 2]> = None;
    loop {
        *budget = budget.checked_sub(1)?;
        let (t, n) = frame_at(field, facet, x, fd)?;
        let y = [x[0] + h * t[0], x[1] + h * t[1]];
        if (0..2).any(|k| y[k] < bx[0][k] || y[k] > bx[1][k]) {
            if let Some((c, walk, entry, next)) =
                exit_and_walk(field, ring, facet, x, y, tol, width)
            {
                path.push(c, Along::Facet(facet));
                for (p, along) in walk {
                    path.push(p, along);
                }
                // The seed is not by the box, so the walk never passes it.
                x = entry;
                facet = next;
                h = cap / 4.0;
                continue;
            }
            if h > floor {
                h /= 2.0;
                continue;
            }
            return None;
        }
        // Back onto the facet's zero set along its normal; then M there: ≥ 0, the facet still
        // binds; < 0, another facet has crossed it between x and there.
        let z = facet_root(field, facet, y, n, h, width);
        let (mz, beyond) = match z {
            Some(z) => field.binding_value(z),
            None => (f64::NEG_INFINITY, None),
        };
        let (w, f) = if let Some(z) = z.filter(|_| mz.is_finite()) {
            if mz >= 0.0 {
                let dev = chord_deviation(field, facet, x, z, width);
                if dev > tol && h > floor {
                    h /= 2.0;
                    continue;
                }
                if let Some(k) = path.comes_back(x, z, 2.0 * tol) {
                    return Some(path.closed(k, Along::Facet(facet)));
                }
                path.push(z, Along::Facet(facet));
                x = z;
                turned_at = None;
                let grow = (0.9 * (tol / dev.max(tol / 64.0)).sqrt()).clamp(0.5, 2.0);
                h = (h * grow).min(cap);
                continue;
            }
            // Another facet binds at z: the crease of the two lies between x and z, a
            // boundary point only if no third facet is negative there.
            let next = beyond.filter(|&b| b != facet)?;
            if let Some(c) = crease_along(field, (facet, next), x, z, width) {
                if c != x && field.m(c) >= 0.0 {
                    if let Some(k) = path.comes_back(x, c, 2.0 * tol) {
                        return Some(path.closed(k, Along::Facet(facet)));
                    }
                    path.push(c, Along::Facet(facet));
                    x = c;
                    facet = next;
                    turned_at = None;
                    h = (h / 2.0).max(floor);
                    continue;
                }
            }
            if h > floor {
                h /= 2.0;
                continue;
            }
            // Within the floor: where the boundary leaves a small circle around x; for a
            // horn thinner than the circle's samples, across to its far side within the
            // tolerance, the rest of the horn cut off (and counted).
            match circle_exit(field, x, t, 4.0 * floor, width) {
                Some(e) => e,
                None => {
                    let e = across(field, x, n, tol, width)?;
                    *cut += 1;
                    e
                }
            }
        } else {
            if h > floor {
                h /= 2.0;
                continue;
            }
            // The facet's zero set turns within the floor (a kink of its function): where the
            // boundary leaves a small circle around x.
            circle_exit(field, x, t, 4.0 * floor, width)?
        };
        if turned_at == Some(x) {
            return None;
        }
        turned_at = Some(x);
        if let Some(k) = path.comes_back(x, w, 2.0 * tol) {
            return Some(path.closed(k, Along::Facet(f)));
        }
        // A point reached again exactly (the same state from then on): closed there.
        if let Some(k) = path.out.iter().position(|(p, _)| *p == w) {
            return Some(path.closed(k, Along::Facet(f)));
        }
        path.push(w, Along::Facet(f));
        x = w;
        facet = f;
        h = floor * 4.0;
    }
}

/// Where the step from `x` towards `y` (outside the box) meets the box: the boundary's point
/// on that side (within the tolerance of the chord from `x`), then the walk along the sides,
/// counter-clockwise, to where M turns negative: the walk's corners and that entry point, and
/// the facet binding beyond it.
#[allow(clippy::type_complexity)]
fn exit_and_walk(
    field: &mut Field,
    ring: &Ring,
    facet: FacetId,
    x: [f64; 2],
    y: [f64; 2],
    tol: f64,
    width: f64,
) -> Option<([f64; 2], Vec<([f64; 2], Along)>, [f64; 2], FacetId)> {
    let bx = field.bbox;
    // The first side the segment crosses.
    let mut best: Option<(f64, BoxSide)> = None;
    for (k, lo_hi) in [(0usize, 0usize), (0, 1), (1, 0), (1, 1)] {
        let edge = bx[lo_hi][k];
        let d = y[k] - x[k];
        if d == 0.0 {
            continue;
        }
        let s = (edge - x[k]) / d;
        if (0.0..=1.0).contains(&s) && best.is_none_or(|(b, _)| s < b) {
            let side = match (k, lo_hi) {
                (0, 0) => BoxSide::XMin,
                (0, _) => BoxSide::XMax,
                (_, 0) => BoxSide::YMin,
                _ => BoxSide::YMax,
            };
            best = Some((s, side));
        }
    }
    let (s, side) = best?;
    let (u, fixed) = side_frame(side);
    let free = 1 - fixed;
    let mut e = [x[0] + s * (y[0] - x[0]), x[1] + s * (y[1] - x[1])];
    e[fixed] = if matches!(side, BoxSide::XMin | BoxSide::YMin) {
        bx[0][fixed]
    } else {
        bx[1][fixed]
    };
    let clamp = |p: [f64; 2]| {
        let mut p = p;
        p[free] = p[free].clamp(bx[0][free], bx[1][free]);
        p
    };
    // Along the side (counter-clockwise u) M < 0 before the exit point and ≥ 0 after it.
    let reach = (y[0] - x[0]).hypot(y[1] - x[1]);
    let me = field.m(e);
    let dir = if me >= 0.0 { -1.0 } else { 1.0 };
    let mut prev = (e, me);
    let mut r = reach / 64.0;
    let mut c = None;
    while r <= 2.0 * reach {
        let q = clamp([e[0] + dir * r * u[0], e[1] + dir * r * u[1]]);
        let mq = field.m(q);
        if (mq >= 0.0) != (me >= 0.0) {
            let (a, b, fa, fb) = if mq >= 0.0 {
                (q, prev.0, mq, prev.1)
            } else {
                (prev.0, q, prev.1, mq)
            };
            c = Some(field.bracket(a, b, fa, fb, width, None).0);
            break;
        }
        if q == prev.0 {
            break;
        }
        prev = (q, mq);
        r *= 2.0;
    }
    let c = c?;
    if chord_deviation(field, facet, x, c, width) > tol {
        return None;
    }
    // The walk: from c along the ring to the first node outside, corners kept.
    let k0 = ring.edge_of(c)?;
    let n = ring.nodes.len();
    let mut walk = Vec::new();
    let (mut from, mut mfrom) = (c, field.m(c));
    for step in 0..=n {
        let k = (k0 + step) % n;
        let (to, inside, corner) = ring.nodes[(k + 1) % n];
        let along = Along::Box(ring.sides[k]);
        if inside {
            if corner {
                walk.push((to, along));
            }
            from = to;
            mfrom = f64::INFINITY;
            continue;
        }
        let mto = field.m(to);
        if !(mto < 0.0) {
            return None;
        }
        let mf = if mfrom.is_finite() {
            mfrom
        } else {
            field.m(from)
        };
        if !(mf >= 0.0) {
            return None;
        }
        let (a, b2, _, _, hint) = field.bracket(from, to, mf, mto, width, None);
        let next = hint.or_else(|| field.binding(b2))?;
        walk.push((a, along));
        return Some((c, walk, a, next));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn facet() -> FacetId {
        FacetId { subset: 0, sign: 1 }
    }

    /// A square loop followed counter-clockwise comes back onto its first point in the same
    /// direction, not onto the points it has just left, and not onto points passed the other
    /// way; closing at a later point drops the spur before it.
    #[test]
    fn a_path_comes_back_only_onto_earlier_points_run_the_same_way() {
        let mut p = Path {
            out: Vec::new(),
            cells: FastMap::default(),
            size: 0.25,
        };
        let pts = [
            [0.5, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.0, 0.5],
            [0.0, 0.0],
        ];
        for q in pts {
            p.push(q, Along::Facet(facet()));
        }
        // From (0, 0) along the bottom past (0.5, 0): back onto the start, which ran towards +x.
        assert_eq!(p.comes_back([0.0, 0.0], [0.7, 0.0], 1e-9), Some(0));
        assert_eq!(p.comes_back([0.0, 0.0], [0.3, 0.0], 1e-9), None);
        // A chord running against the first edge: not a closure.
        assert_eq!(p.comes_back([0.8, 0.0], [0.2, 0.0], 1e-9), None);
        // The last few points are not closures either.
        assert_eq!(p.comes_back([0.0, 0.9], [0.0, 0.4], 1e-9), None);
        let l = p.closed(1, Along::Facet(facet()));
        assert_eq!(l.len(), 5);
        assert_eq!(l[0].0, [1.0, 0.0]);
    }

    /// The ring of a 2 × 3 grid: its nodes counter-clockwise from the lower-left corner, the
    /// corners marked, each side's edges labelled, and points on the sides found on their edges.
    #[test]
    fn the_ring_runs_counter_clockwise_with_its_corners() {
        let node = |i: usize, j: usize| [i as f64, j as f64];
        let r = Ring::new([2, 3], node, |i, _| i == 0);
        assert_eq!(r.nodes.len(), 10);
        let corners: Vec<[f64; 2]> = r.nodes.iter().filter(|n| n.2).map(|n| n.0).collect();
        assert_eq!(
            corners,
            vec![[0.0, 0.0], [2.0, 0.0], [2.0, 3.0], [0.0, 3.0]]
        );
        assert_eq!(r.sides[0], BoxSide::YMin);
        assert_eq!(r.sides[2], BoxSide::XMax);
        assert_eq!(r.sides[5], BoxSide::YMax);
        assert_eq!(r.sides[9], BoxSide::XMin);
        assert_eq!(r.edge_of([1.5, 0.0]), Some(1));
        assert_eq!(r.edge_of([2.0, 2.5]), Some(4));
        assert_eq!(r.edge_of([0.0, 0.5]), Some(9));
        assert_eq!(r.edge_of([1.0, 1.0]), None);
        assert!(r.nodes[0].1 && !r.nodes[1].1);
    }
}
