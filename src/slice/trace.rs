//! Tracing the real zero set of one slice polynomial `F(u, v) = 0` (degree ≤ 3) inside a box, by
//! predictor–corrector continuation.
//!
//! **Seeding is complete by construction.** Every branch that meets the box either crosses its
//! boundary, where it is found as a real root of F restricted to an edge, or is a closed loop
//! inside, which has a topmost point where `F = ∂F/∂u = 0`; those points are the real roots of the
//! resultant `Res_u(F, F_u)(v)` (degree ≤ 6), found by isolating real roots between the
//! resultant's critical points. Where that resultant vanishes identically (F independent of u, or
//! a repeated factor), the roles of u and v are swapped.
//!
//! **Tracing.** From each seed not yet on a traced branch: tangent predictor, Newton corrector
//! (orthogonal projection), step from curvature so that the chord error is at most the
//! tolerance, verified after the step by the distance of the chord's midpoint to the curve. A
//! step is refused (and halved) when the corrector moves more than a fraction of the step or the
//! tangent turns by more than [`MAX_TURN_COS`]: this keeps the corrector from jumping to a
//! nearby branch. Near a singular point (a crossing), the tracer steps over it along the tangent.
//!
//! Guaranteed: every emitted vertex satisfies `|F|/|∇F| ≤` [`ON_CURVE`] (normalized units) or
//! `|F|` within the rounding of evaluating F there (see [`on_curve`]), every
//! open branch starts and ends on the box boundary or at a singular point. Not guaranteed: two
//! branches closer to each other than the tolerance may be traced as one; isolated real points
//! (zero-dimensional components) are not reported, as they bound no region.

use crate::poly::{
    critical_point, curve_distance, find_node, norm2, project, real_roots_in, seg_point_distance,
    Jet, Poly2,
};
use crate::tolerance::*;

/// Newton iterations allowed per corrector step.
const NEWTON_ITERS: usize = 12;

/// Errors raised while tracing.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// The tolerance is not a positive number.
    #[error("tolerance {0} must be a positive number")]
    Tolerance(f64),
    /// The polyline would exceed the vertex limit.
    #[error("a branch exceeds {0} vertices: choose a larger tolerance")]
    TooManyPoints(usize),
}

impl TraceError {
    /// What kind of failure this is (always bad input: a tolerance out of range).
    pub fn class(&self) -> crate::error::ErrorClass {
        crate::error::ErrorClass::BadInput
    }
}

/// Default vertex limit per branch.
pub const MAX_POINTS: usize = 2_000_000;

/// A closed box in normalized coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Lower corner.
    pub lo: [f64; 2],
    /// Upper corner.
    pub hi: [f64; 2],
}

impl Rect {
    /// Whether `p` lies in the box enlarged by `slack`.
    #[inline]
    pub fn contains(&self, p: [f64; 2], slack: f64) -> bool {
        p[0] >= self.lo[0] - slack
            && p[0] <= self.hi[0] + slack
            && p[1] >= self.lo[1] - slack
            && p[1] <= self.hi[1] + slack
    }

    /// The longer side.
    pub fn size(&self) -> f64 {
        (self.hi[0] - self.lo[0]).max(self.hi[1] - self.lo[1])
    }

    /// The perimeter.
    pub fn perimeter(&self) -> f64 {
        2.0 * ((self.hi[0] - self.lo[0]) + (self.hi[1] - self.lo[1]))
    }

    /// The four edges, counter-clockwise from the bottom: `(start, end)`.
    pub fn edges(&self) -> [([f64; 2], [f64; 2]); 4] {
        let (a, b) = (self.lo, self.hi);
        [
            ([a[0], a[1]], [b[0], a[1]]),
            ([b[0], a[1]], [b[0], b[1]]),
            ([b[0], b[1]], [a[0], b[1]]),
            ([a[0], b[1]], [a[0], a[1]]),
        ]
    }
}

/// One traced branch: a polyline whose vertices lie on the curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    /// Vertices in order; for a closed branch the last equals the first.
    pub points: Vec<[f64; 2]>,
    /// A closed loop inside the box.
    pub closed: bool,
}

/// Options for [`trace_curve`].
#[derive(Debug, Clone, Copy)]
pub struct TraceOptions {
    /// Largest distance between the polyline and the curve, normalized units.
    pub tolerance: f64,
    /// Vertex limit per branch.
    pub max_points: usize,
}

/// Whether the chord `x → y` jumps between the two branches of the curve that pass a saddle
/// point of F near the chord without crossing (|F| at the saddle above rounding). Near the saddle
/// `c` the curve is the hyperbola `λ₁a² + λ₂b² = -2F(c)` in the Hessian's eigen-coordinates, and
/// its two branches lie on either side of the axis that the curve never meets.
pub fn crosses_saddle_gap(p: &Poly2, x: [f64; 2], y: [f64; 2], h: f64) -> bool {
    let m = [(x[0] + y[0]) / 2.0, (x[1] + y[1]) / 2.0];
    // For a cubic the Hessian changes little over a step: a critical point lies about |∇F|/‖H‖
    // away, so none is within reach when that is several steps.
    let j = p.jet(m[0], m[1]);
    let hn = (j.fuu * j.fuu + 2.0 * j.fuv * j.fuv + j.fvv * j.fvv).sqrt();
    if j.grad_norm() > 4.0 * h * hn {
        return false;
    }
    let Some(c) = critical_point(p, m, 2.0 * h) else {
        return false;
    };
    let eps = p.eval(c[0], c[1]);
    if eps.abs() <= NODE_VALUE {
        return false; // a true node: crossing straight is right
    }
    let j = p.jet(c[0], c[1]);
    if j.fuu * j.fvv - j.fuv * j.fuv >= 0.0 {
        return false; // an extremum, not a saddle
    }
    let th = 0.5 * (2.0 * j.fuv).atan2(j.fuu - j.fvv);
    let (sn, cs) = th.sin_cos();
    let l1 = j.fuu * cs * cs + 2.0 * j.fuv * cs * sn + j.fvv * sn * sn;
    let coord = |q: [f64; 2], e: [f64; 2]| (q[0] - c[0]) * e[0] + (q[1] - c[1]) * e[1];
    // On the curve a = 0 needs λ₂b² = -2ε; if λ₁ has the sign of -ε then λ₂ has the other one
    // and the curve never meets a = 0, so a = 0 separates the branches; otherwise b = 0 does.
    let e = if l1 * -eps > 0.0 { [cs, sn] } else { [-sn, cs] };
    coord(x, e) * coord(y, e) < 0.0
}

/// The curvature vector of the level curve through a point: `-(num/|∇F|⁴) ∇F`, pointing to the
/// centre of curvature (zero where the gradient vanishes).
fn curvature_vector(j: &Jet) -> [f64; 2] {
    let g2 = j.fu * j.fu + j.fv * j.fv;
    if !(g2 > 0.0) {
        return [0.0, 0.0];
    }
    let num = j.fvv * j.fu * j.fu - 2.0 * j.fuv * j.fu * j.fv + j.fuu * j.fv * j.fv;
    let k = -num / (g2 * g2);
    if !k.is_finite() {
        return [0.0, 0.0];
    }
    [k * j.fu, k * j.fv]
}

fn unit_tangent(p: &Poly2, x: [f64; 2]) -> Option<[f64; 2]> {
    let (_, fu, fv) = p.grad(x[0], x[1]);
    let g = norm2(fu, fv);
    (g > 0.0).then(|| [-fv / g, fu / g])
}

/// How a single continuation run ended.
enum End {
    Boundary,
    Closed,
    Stuck,
    /// The run went on longer than any branch of the curve can be (it left its branch and
    /// circles another one).
    Runaway,
}

/// A run longer than this many box perimeters has left its branch: by Crofton's formula a curve
/// of degree d has length at most d/2 perimeters of a convex box it lies in (a line meets it at
/// most d times), so a cubic's whole zero set in the box is at most 1.5 perimeters long; four
/// times that leaves room for the polyline.
const RUNAWAY_PERIMETERS: f64 = 6.0;

/// Times a curve whose run left its branch is traced again, each time with a quarter of the
/// tolerance (shorter steps keep the corrector on its branch).
const RUNAWAY_RETRIES: usize = 3;

struct Tracer<'a> {
    p: &'a Poly2,
    rect: Rect,
    tol: f64,
    h_max: f64,
    max_points: usize,
}

impl Tracer<'_> {
    fn on_boundary(&self, q: [f64; 2]) -> bool {
        let r = &self.rect;
        (q[0] - r.lo[0]).abs() <= BOUNDARY_EPS
            || (q[0] - r.hi[0]).abs() <= BOUNDARY_EPS
            || (q[1] - r.lo[1]).abs() <= BOUNDARY_EPS
            || (q[1] - r.hi[1]).abs() <= BOUNDARY_EPS
    }

    fn step_for(&self, x: [f64; 2]) -> f64 {
        self.step_for_curvature(self.p.jet(x[0], x[1]).curvature())
    }

    fn step_for_curvature(&self, k: f64) -> f64 {
        let h = if k > 0.0 {
            (8.0 * self.tol / k).sqrt()
        } else {
            self.h_max
        };
        h.clamp(MIN_STEP, self.h_max)
    }

    /// The point where the segment `x → y` (x inside, y outside) leaves the box, on the curve.
    fn exit_point(&self, x: [f64; 2], y: [f64; 2]) -> [f64; 2] {
        let r = &self.rect;
        // Every side the segment crosses, nearest first: near a corner the curve may leave
        // through the side the chord does not.
        let mut crossings: Vec<(f64, usize, f64)> = Vec::with_capacity(2);
        for (axis, bound) in [(0, r.lo[0]), (0, r.hi[0]), (1, r.lo[1]), (1, r.hi[1])] {
            let dx = y[axis] - x[axis];
            if dx == 0.0 {
                continue;
            }
            let t = (bound - x[axis]) / dx;
            // A start on this very side (an edge seed) is no exit.
            if t > EXIT_T_MIN && t <= 1.0 {
                crossings.push((t, axis, bound));
            }
        }
        crossings.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut fallback = None;
        for &(t, axis, bound) in &crossings {
            let (q, inside) = self.edge_root(x, y, t, axis, bound);
            if inside {
                return q;
            }
            fallback.get_or_insert(q);
        }
        fallback.unwrap_or(y)
    }

    /// The curve's crossing of the side `world[axis] = bound` near where the segment `x → y`
    /// meets it (at parameter `t`), and whether it lies within the side.
    fn edge_root(
        &self,
        x: [f64; 2],
        y: [f64; 2],
        t: f64,
        axis: usize,
        bound: f64,
    ) -> ([f64; 2], bool) {
        let other = 1 - axis;
        let s0 = x[other] + t * (y[other] - x[other]);
        let (lo, hi) = (self.rect.lo[other], self.rect.hi[other]);
        let mut origin = [0.0; 2];
        origin[axis] = bound;
        let mut dir = [0.0; 2];
        dir[other] = 1.0;
        let c = self.p.on_line(origin, dir);
        let seg = norm2(y[0] - x[0], y[1] - x[1]);
        let mut q = origin;
        if c.iter().all(|v| v.abs() <= EDGE_ZERO) {
            // The curve contains this side: the branch meets it at a node of F (the branch's own
            // factor crossing the side's); without one, every point of the side is on the curve.
            q[other] = s0;
            if let Some(n) = find_node(self.p, q, seg) {
                if (n[axis] - bound).abs() <= NODE_ON_SIDE {
                    q[other] = n[other];
                }
            }
            let inside = (lo..=hi).contains(&q[other]);
            q[other] = q[other].clamp(lo, hi);
            return (q, inside);
        }
        let mut s = s0;
        for _ in 0..NEWTON_ITERS {
            q[other] = s;
            let (f, fu, fv) = self.p.grad(q[0], q[1]);
            let df = if other == 0 { fu } else { fv };
            if df == 0.0 {
                break;
            }
            let ds = f / df;
            s -= ds;
            if ds.abs() <= NEWTON_STEP * (1.0 + s.abs()) {
                break;
            }
        }
        if !((s - s0).abs() <= seg) {
            // Newton left the neighbourhood: take the root of the side's polynomial nearest s0.
            s = real_roots_in(&c, s0 - seg, s0 + seg)
                .into_iter()
                .min_by(|a, b| (a - s0).abs().total_cmp(&(b - s0).abs()))
                .unwrap_or(s0);
        }
        let slack = ROOT_DUPLICATE * (hi - lo);
        let inside = s >= lo - slack && s <= hi + slack;
        q[other] = s.clamp(lo, hi);
        (q, inside)
    }

    /// Continues from `start` along `t0` until the box boundary, the start (if `closing`), or a
    /// singular end. Appends vertices after `start` to `out`.
    fn run(
        &self,
        start: [f64; 2],
        t0: [f64; 2],
        closing: bool,
        out: &mut Vec<[f64; 2]>,
    ) -> Result<End, TraceError> {
        let mut x = start;
        let mut t = t0;
        let mut h = self.step_for(x);
        let mut h_cap = f64::INFINITY;
        let mut travelled = 0.0;
        // Reference gradient (a running maximum that decays along the branch), and the step and
        // curvature at the last regular point: near a singular point the gradient collapses and
        // the level-set curvature explodes, so the tracer jumps across along the tangent with
        // the regular step and checks the landing against the regular curvature.
        let mut g_ref = 0.0f64;
        let mut h_reg = h;
        let mut kappa_reg = self.p.jet(x[0], x[1]).curvature();
        loop {
            if out.len() >= self.max_points {
                return Err(TraceError::TooManyPoints(self.max_points));
            }
            let mut accepted = None;
            let jet = self.p.jet(x[0], x[1]);
            let kappa = jet.curvature();
            let bend = curvature_vector(&jet);
            h = self.step_for_curvature(kappa).min(h_cap);
            let g_here = jet.grad_norm();
            g_ref = g_here.max(g_ref * GRAD_DECAY);
            if g_here >= NEAR_SINGULAR * g_ref {
                h_reg = h;
                kappa_reg = kappa;
            } else if let Some(node) = find_node(self.p, x, NODE_SEARCH_STEPS * h_reg) {
                // A true node ahead: cross it along the tangent with the regular step, keeping the
                // node itself as a vertex (other curves through it meet the branch there).
                for mult in NODE_CROSSING_STEPS {
                    let hh = h_reg * mult;
                    if let Some((y, ty)) =
                        self.try_step(x, t, hh, JUMP_CORRECTOR_MOVE, kappa_reg, [0.0, 0.0])
                    {
                        let (_, fu, fv) = self.p.grad(y[0], y[1]);
                        if norm2(fu, fv) >= NEAR_SINGULAR * g_ref {
                            let apart = |q: [f64; 2]| norm2(q[0] - node[0], q[1] - node[1]) > SLACK;
                            // The node must lie between x and y along the step: one already
                            // passed would make the polyline double back.
                            let along = |a: [f64; 2], b: [f64; 2]| {
                                (b[0] - a[0]) * (y[0] - x[0]) + (b[1] - a[1]) * (y[1] - x[1])
                            };
                            if self.rect.contains(node, -BOUNDARY_EPS)
                                && self.rect.contains(y, -BOUNDARY_EPS)
                                && apart(x)
                                && apart(y)
                                && along(x, node) > 0.0
                                && along(node, y) > 0.0
                                && seg_point_distance(x, y, node) <= NODE_ON_CHORD * hh
                            {
                                out.push(node);
                            }
                            accepted = Some((y, ty));
                            break;
                        }
                    }
                }
            }
            while accepted.is_none() && h >= MIN_STEP {
                if let Some(step) = self.try_step(x, t, h, CORRECTOR_MOVE, kappa, bend) {
                    accepted = Some(step);
                    break;
                }
                h *= 0.5;
            }
            if accepted.is_none() {
                // Last resort: step over a singular point along the tangent.
                let base = self.step_for(x).max(STEP_OVER_MIN * MIN_STEP);
                for mult in STEP_OVER_STEPS {
                    if let Some(step) =
                        self.try_step(x, t, base * mult, JUMP_CORRECTOR_MOVE, kappa, [0.0, 0.0])
                    {
                        accepted = Some(step);
                        break;
                    }
                }
            }
            let Some((y, ty)) = accepted else {
                return Ok(End::Stuck);
            };
            let seg = ((y[0] - x[0]).powi(2) + (y[1] - x[1]).powi(2)).sqrt();
            if !self.rect.contains(y, 0.0) {
                out.push(self.exit_point(x, y));
                return Ok(End::Boundary);
            }
            if closing
                && travelled > 2.0 * seg
                && seg_point_distance(x, y, start) <= 2.0 * self.tol + SLACK
            {
                let ahead = (start[0] - x[0]) * t[0] + (start[1] - x[1]) * t[1];
                if ahead >= 0.0 {
                    out.push(start);
                    return Ok(End::Closed);
                }
            }
            if self.on_boundary(y) {
                // A branch ends where it first touches the box boundary (a node on an edge, or a
                // curve running into an edge that it contains).
                out.push(y);
                return Ok(End::Boundary);
            }
            travelled += seg;
            if travelled > RUNAWAY_PERIMETERS * self.rect.perimeter() {
                return Ok(End::Runaway);
            }
            out.push(y);
            x = y;
            t = ty;
            h_cap = 2.0 * h.max(MIN_STEP);
        }
    }

    /// One predictor–corrector step of length about `h`; `None` if refused. The predictor is
    /// `x + h t + h²/2 · bend`, `bend` the curvature vector at `x` (zero for a first-order
    /// predictor), so the corrector starts within O(h³) of the curve. `kappa` is the curvature at
    /// `x`: the tangent may turn by about κh and the corrector move by about κh²/2 along one
    /// branch; a jump to another branch through a nearby crossing turns the tangent by the
    /// crossing angle and moves the corrector by h·sin(angle).
    fn try_step(
        &self,
        x: [f64; 2],
        t: [f64; 2],
        h: f64,
        reach: f64,
        kappa: f64,
        bend: [f64; 2],
    ) -> Option<([f64; 2], [f64; 2])> {
        let hh = 0.5 * h * h;
        let pred = [
            x[0] + h * t[0] + hh * bend[0],
            x[1] + h * t[1] + hh * bend[1],
        ];
        let y = project(self.p, pred, reach * h)?;
        let mut ty = unit_tangent(self.p, y)?;
        let dot = ty[0] * t[0] + ty[1] * t[1];
        if dot < 0.0 {
            ty = [-ty[0], -ty[1]];
        }
        if dot.abs() < MAX_TURN_COS {
            return None;
        }
        // sin(turn) = |t × ty|, compared with sin of the allowed turn (x - x³/6 ≤ sin x; the
        // allowed turn is capped below π/2 by MAX_TURN_COS anyway).
        let sin_turn = (t[0] * ty[1] - t[1] * ty[0]).abs();
        let allowed = (4.0 * kappa * h + TURN_SLACK).min(1.0);
        let moved = norm2(y[0] - pred[0], y[1] - pred[1]);
        if sin_turn > allowed - allowed * allowed * allowed / 6.0
            || moved > 2.0 * kappa * h * h + TURN_SLACK * h
        {
            return None;
        }
        let adv = (y[0] - x[0]) * t[0] + (y[1] - x[1]) * t[1];
        if adv <= 0.5 * h {
            return None;
        }
        let mid = [(x[0] + y[0]) / 2.0, (x[1] + y[1]) / 2.0];
        if curve_distance(self.p, mid) > self.tol && h > 4.0 * MIN_STEP {
            return None;
        }
        if crosses_saddle_gap(self.p, x, y, h) {
            return None;
        }
        Some((y, ty))
    }
}

/// Points where `F = 0` and `∂F/∂u = 0` inside the box (candidates, projected onto the curve);
/// `None` when the resultant vanishes identically.
fn horizontal_tangent_points(p: &Poly2, rect: &Rect) -> Option<Vec<[f64; 2]>> {
    let q = p.in_u();
    let scale = p.max_coefficient();
    let du = (0..4)
        .rev()
        .find(|&a| q[a].iter().any(|c| c.abs() > COEFF_ZERO * scale))
        .unwrap_or(0);
    if du == 0 {
        return Some(Vec::new());
    }
    let (v0, v1) = (rect.lo[1], rect.hi[1]);
    let (vm, vh) = ((v0 + v1) / 2.0, (v1 - v0) / 2.0);
    let coeffs_at = |v: f64| -> ([f64; 4], [f64; 3]) {
        let mut f = [0.0; 4];
        for a in 0..=du {
            f[a] = q[a][0] + v * (q[a][1] + v * (q[a][2] + v * q[a][3]));
        }
        let mut g = [0.0; 3];
        for a in 1..=du {
            g[a - 1] = a as f64 * f[a];
        }
        (f, g)
    };
    // Resultant by Sylvester determinant at 7 Chebyshev nodes; degree ≤ 6 in v.
    const K: usize = 7;
    let ts: Vec<f64> = (0..K)
        .map(|i| (std::f64::consts::PI * (2 * i + 1) as f64 / (2 * K) as f64).cos())
        .collect();
    let mut vals = [0.0; K];
    let mut mag = 0.0f64;
    for (i, &t) in ts.iter().enumerate() {
        let (f, g) = coeffs_at(vm + vh * t);
        let (r, b) = sylvester(&f[..=du], &g[..du]);
        vals[i] = r;
        mag = mag.max(b);
    }
    if vals.iter().all(|v| v.abs() <= RESULTANT_ZERO * mag) {
        return None;
    }
    // Monomial coefficients in t by solving the Vandermonde system.
    let vand = nalgebra::SMatrix::<f64, K, K>::from_fn(|r, k| ts[r].powi(k as i32));
    let rhs = nalgebra::SVector::<f64, K>::from_column_slice(&vals);
    let coef = vand.lu().solve(&rhs)?;
    let mut cands: Vec<f64> = real_roots_in(coef.as_slice(), -1.0, 1.0);
    // Near-double roots whose value is small but above rounding: add the critical points too.
    let dc: Vec<f64> = (1..K).map(|k| k as f64 * coef[k]).collect();
    let cmax = coef.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    for t in real_roots_in(&dc, -1.0, 1.0) {
        let val = coef.iter().rev().fold(0.0, |acc, &k| acc * t + k);
        if val.abs() <= TANGENT_CANDIDATE * cmax {
            cands.push(t);
        }
    }
    let mut out = Vec::new();
    for t in cands {
        let v = vm + vh * t;
        let (_, g) = coeffs_at(v);
        for u in real_roots_in(&g[..du], rect.lo[0], rect.hi[0]) {
            if let Some(s) = project(p, [u, v], SEED_REACH * rect.size().max(f64::MIN_POSITIVE)) {
                if rect.contains(s, 0.0) {
                    out.push(s);
                }
            }
        }
    }
    Some(out)
}

/// Sylvester resultant of polynomials f (degree df) and g (degree df - 1) given low-to-high, and a
/// magnitude for it (product of the coefficient vectors' norms to the right powers).
fn sylvester(f: &[f64], g: &[f64]) -> (f64, f64) {
    let df = f.len() - 1;
    let dg = g.len() - 1;
    let n = df + dg;
    if n == 0 {
        return (1.0, 1.0);
    }
    let mut m = nalgebra::DMatrix::<f64>::zeros(n, n);
    for r in 0..dg {
        for k in 0..=df {
            m[(r, r + k)] = f[df - k];
        }
    }
    for r in 0..df {
        for k in 0..=dg {
            m[(dg + r, r + k)] = g[dg - k];
        }
    }
    let nf = f.iter().map(|x| x * x).sum::<f64>().sqrt();
    let ng = g.iter().map(|x| x * x).sum::<f64>().sqrt();
    (m.determinant(), nf.powi(dg as i32) * ng.powi(df as i32))
}

fn swap(p: &Poly2) -> Poly2 {
    // Monomial order: 1, u, v, u², uv, v², u³, u²v, uv², v³.
    let c = p.c;
    Poly2 {
        c: [c[0], c[2], c[1], c[5], c[4], c[3], c[9], c[8], c[7], c[6]],
    }
}

/// Seeds inside the box that lie on every closed loop.
fn interior_seeds(p: &Poly2, rect: &Rect) -> Vec<[f64; 2]> {
    if let Some(s) = horizontal_tangent_points(p, rect) {
        return s;
    }
    let sp = swap(p);
    let sr = Rect {
        lo: [rect.lo[1], rect.lo[0]],
        hi: [rect.hi[1], rect.hi[0]],
    };
    if let Some(s) = horizontal_tangent_points(&sp, &sr) {
        return s.into_iter().map(|q| [q[1], q[0]]).collect();
    }
    // Repeated factor in both directions: such a curve does not change sign and bounds nothing.
    Vec::new()
}

/// Seeds on the box boundary: `(point, inward unit tangent)`.
fn edge_seeds(p: &Poly2, rect: &Rect) -> Vec<([f64; 2], [f64; 2])> {
    let mut out: Vec<([f64; 2], [f64; 2])> = Vec::new();
    let inward = [[0.0, 1.0], [-1.0, 0.0], [0.0, -1.0], [1.0, 0.0]];
    for (e, (a, b)) in rect.edges().iter().enumerate() {
        let d = [b[0] - a[0], b[1] - a[1]];
        let c = p.on_line(*a, d);
        if c.iter().all(|x| x.abs() <= EDGE_ZERO) {
            continue; // the curve contains this edge: the box edge itself stands for it
        }
        for s in real_roots_in(&c, 0.0, 1.0) {
            let mut q = [a[0] + s * d[0], a[1] + s * d[1]];
            // Snap the fixed coordinate exactly onto the edge.
            if e % 2 == 0 {
                q[1] = a[1];
            } else {
                q[0] = a[0];
            }
            if out
                .iter()
                .any(|(o, _)| (o[0] - q[0]).abs() + (o[1] - q[1]).abs() <= ROOT_DUPLICATE)
            {
                continue;
            }
            let (_, fu, fv) = p.grad(q[0], q[1]);
            if norm2(fu, fv) < SINGULAR_GRAD {
                continue;
            }
            let Some(t) = unit_tangent(p, q) else {
                continue;
            };
            let n = inward[e];
            let dot = t[0] * n[0] + t[1] * n[1];
            if dot.abs() < TANGENT_ALONG_EDGE {
                continue;
            }
            let t = if dot > 0.0 { t } else { [-t[0], -t[1]] };
            out.push((q, t));
        }
    }
    out
}

/// Traces every branch of `F = 0` in `rect` (normalized coordinates), and counts the
/// continuation runs that stopped before reaching the box boundary, a singular point or their
/// start (zero on a clean run); a branch whose run stopped short with |∇F| below
/// [`MULTIPLE_GRAD`] at every vertex lies on a repeated factor split by rounding and is dropped
/// instead (it bounds no sign change wider than the rounding). A run longer than any branch can
/// be (it left its own for another, at a coarse tolerance) has the curve traced again at a
/// quarter of the tolerance, up to [`RUNAWAY_RETRIES`] times.
pub fn trace_curve(
    p: &Poly2,
    rect: &Rect,
    opts: &TraceOptions,
) -> Result<(Vec<Branch>, usize), TraceError> {
    let mut o = *opts;
    for _ in 0..RUNAWAY_RETRIES {
        match trace_once(p, rect, &o)? {
            Some(done) => return Ok(done),
            None => o.tolerance /= 4.0,
        }
    }
    trace_once(p, rect, &o)?.ok_or(TraceError::TooManyPoints(o.max_points))
}

/// [`trace_curve`] with the tolerance as given; `None` when a run left its branch.
fn trace_once(
    p: &Poly2,
    rect: &Rect,
    opts: &TraceOptions,
) -> Result<Option<(Vec<Branch>, usize)>, TraceError> {
    let mut stuck = 0usize;
    if !(opts.tolerance > 0.0) || !opts.tolerance.is_finite() {
        return Err(TraceError::Tolerance(opts.tolerance));
    }
    let scale = p.max_coefficient();
    if scale == 0.0 {
        return Ok(Some((Vec::new(), 0)));
    }
    let mut pn = *p;
    for c in pn.c.iter_mut() {
        *c /= scale;
    }
    let tr = Tracer {
        p: &pn,
        rect: *rect,
        tol: opts.tolerance,
        h_max: rect.size() * MAX_STEP_FRACTION,
        max_points: opts.max_points,
    };
    let near = |branches: &[Branch], q: [f64; 2]| {
        branches.iter().any(|b| {
            b.points
                .windows(2)
                .any(|w| seg_point_distance(w[0], w[1], q) <= 1.5 * opts.tolerance + SLACK)
        })
    };
    // A branch that stopped short with this flat a gradient lies on a repeated factor split by
    // rounding (see [`MULTIPLE_GRAD`]): dropped, not counted as stuck.
    let flat = |pts: &[[f64; 2]]| {
        pts.iter().all(|q| {
            let (_, fu, fv) = pn.grad(q[0], q[1]);
            norm2(fu, fv) <= MULTIPLE_GRAD
        })
    };
    let mut branches: Vec<Branch> = Vec::new();
    for (q, t) in edge_seeds(&pn, rect) {
        if near(&branches, q) {
            continue;
        }
        let mut pts = vec![q];
        match tr.run(q, t, false, &mut pts)? {
            End::Stuck if flat(&pts) => continue,
            End::Stuck => stuck += 1,
            End::Runaway => return Ok(None),
            _ => {}
        }
        if pts.len() >= 2 {
            branches.push(Branch {
                points: pts,
                closed: false,
            });
        }
    }
    for q in interior_seeds(&pn, rect) {
        if near(&branches, q) {
            continue;
        }
        let Some(t) = unit_tangent(&pn, q) else {
            continue;
        };
        let (_, fu, fv) = pn.grad(q[0], q[1]);
        if norm2(fu, fv) < SINGULAR_GRAD || !rect.contains(q, -BOUNDARY_EPS) {
            continue; // singular point: traced from a regular seed, or isolated
        }
        let mut fwd = vec![q];
        match tr.run(q, t, true, &mut fwd)? {
            End::Closed => branches.push(Branch {
                points: fwd,
                closed: true,
            }),
            End::Runaway => return Ok(None),
            ended => {
                let mut back = vec![q];
                let back_end = tr.run(q, [-t[0], -t[1]], false, &mut back)?;
                if let End::Runaway = back_end {
                    return Ok(None);
                }
                let stopped = [ended, back_end]
                    .iter()
                    .filter(|e| matches!(e, End::Stuck))
                    .count();
                if stopped > 0 && flat(&fwd) && flat(&back) {
                    continue;
                }
                stuck += stopped;
                back.reverse();
                back.pop();
                back.extend(fwd);
                if back.len() >= 2 {
                    branches.push(Branch {
                        points: back,
                        closed: false,
                    });
                }
            }
        }
    }
    // A curve that contains a box edge is represented by the edge: drop pieces traced along it.
    let on_edge = |q: [f64; 2]| {
        (q[0] - rect.lo[0]).abs() <= ON_BOX
            || (q[0] - rect.hi[0]).abs() <= ON_BOX
            || (q[1] - rect.lo[1]).abs() <= ON_BOX
            || (q[1] - rect.hi[1]).abs() <= ON_BOX
    };
    branches.retain(|b| {
        let mid = |w: &[[f64; 2]]| [(w[0][0] + w[1][0]) / 2.0, (w[0][1] + w[1][1]) / 2.0];
        !b.points
            .windows(2)
            .all(|w| on_edge(w[0]) && on_edge(mid(w)))
    });
    Ok(Some((branches, stuck)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_rect() -> Rect {
        Rect {
            lo: [-1.0, -1.0],
            hi: [1.0, 1.0],
        }
    }

    fn opts() -> TraceOptions {
        TraceOptions {
            tolerance: 1e-5,
            max_points: MAX_POINTS,
        }
    }

    #[test]
    fn roots_in_interval() {
        // (x - 0.5)(x + 0.25)(x - 2) = x^3 - 2.25x^2 + 0.375x + 0.25
        let r = real_roots_in(&[0.25, 0.375, -2.25, 1.0], -1.0, 1.0);
        assert_eq!(r.len(), 2);
        assert!((r[0] + 0.25).abs() < 1e-15 && (r[1] - 0.5).abs() < 1e-15);
        // double root
        let r = real_roots_in(&[0.09, -0.6, 1.0], -1.0, 1.0);
        assert_eq!(r.len(), 1);
        assert!((r[0] - 0.3).abs() < 1e-8);
    }

    /// Regression: a line through two box corners whose edge roots fell outside the edges by
    /// rounding was lost (the workspace of a point mass with anchors on box corners came out
    /// empty; `tests/data/corner-diagonal.toml`).
    #[test]
    fn regression_line_through_two_corners_by_rounding() {
        // The restriction to the bottom edge has its root at 1 + 2e-16.
        assert_eq!(
            real_roots_in(&[-1.3333333333333335, 1.3333333333333333], 0.0, 1.0),
            vec![1.0]
        );
        let p = Poly2 {
            c: [0.0, 2.0 / 3.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        };
        let rect = Rect {
            lo: [-1.0, -2.0 / 3.0],
            hi: [1.0, 2.0 / 3.0],
        };
        let br = trace_curve(&p, &rect, &opts()).unwrap().0;
        assert_eq!(br.len(), 1);
    }

    #[test]
    fn small_circle_inside_is_found() {
        // (u - 0.3)^2 + (v + 0.2)^2 - 0.01^2
        let (a, b, r) = (0.3, -0.2, 0.01);
        let p = Poly2 {
            c: [
                a * a + b * b - r * r,
                -2.0 * a,
                -2.0 * b,
                1.0,
                0.0,
                1.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ],
        };
        let br = trace_curve(&p, &unit_rect(), &opts()).unwrap().0;
        assert_eq!(br.len(), 1);
        assert!(br[0].closed);
        let len: f64 = br[0]
            .points
            .windows(2)
            .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
            .sum();
        assert!((len - 2.0 * std::f64::consts::PI * r).abs() < 1e-4, "{len}");
        for q in &br[0].points {
            assert!(curve_distance(&p, *q) < 1e-14);
        }
    }

    #[test]
    fn node_of_a_cubic_is_passed_straight() {
        // Nodal cubic v^2 = u^2 (u + 0.5): a loop through the node at the origin plus two arms.
        let p = Poly2 {
            c: [0.0, 0.0, 0.0, 0.5, 0.0, -1.0, 1.0, 0.0, 0.0, 0.0],
        };
        let br = trace_curve(&p, &unit_rect(), &opts()).unwrap().0;
        // One branch from the edge, through the node, around the loop, through the node, out.
        let pts: usize = br.iter().map(|b| b.points.len()).sum();
        assert!(!br.is_empty() && pts > 50);
        // Every point of the loop (u in (-0.5, 0)) is covered: check the leftmost point.
        let min_u = br
            .iter()
            .flat_map(|b| b.points.iter())
            .map(|q| q[0])
            .fold(1.0, f64::min);
        assert!((min_u + 0.5).abs() < 1e-3, "{min_u}");
        for b in &br {
            for q in &b.points {
                assert!(curve_distance(&p, *q) < 1e-12);
            }
        }
    }

    #[test]
    fn chord_error_within_tolerance() {
        let p = Poly2 {
            c: [-0.5, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        };
        let br = trace_curve(&p, &unit_rect(), &opts()).unwrap().0;
        assert_eq!(br.len(), 1);
        let r = 0.5f64.sqrt();
        for w in br[0].points.windows(2) {
            let m = [(w[0][0] + w[1][0]) / 2.0, (w[0][1] + w[1][1]) / 2.0];
            let d = r - norm2(m[0], m[1]);
            assert!(d <= 1.01e-5, "{d}");
        }
    }
}
