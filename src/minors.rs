//! The n×n minors Δ_K of the structure matrix, the (n+1)-cable sub-robots, and each minor as an
//! exact polynomial on a planar slice.
//!
//! With columns scaled by cable length, the position-dependent part of every column is
//! `[-p; -a_i × p]` (moments about the world origin, a row operation away from moments about the
//! platform), and any four such vectors are linearly dependent; so every minor is a polynomial in
//! the position of degree ≤ 3 (spatial), ≤ 2 (planar), ≤ 1 (point masses). On a slice it is a
//! bivariate polynomial of that degree, recovered here *exactly up to rounding* by interpolation
//! at a unisolvent set of nodes in normalized coordinates.
//!
//! Guaranteed: minors are numbered in lexicographic order of their (sorted, 0-based) cable sets;
//! sub-robot `S = {c_0 < … < c_n}` has Cramer null vector `f_j = (-1)^j Δ_{S∖c_j}`.

use crate::error::ErrorClass;
use crate::kinematics::{Frame, MomentPoint};
use crate::poly::{
    chebyshev_nodes, coefficient_count, det_columns, det_in_place, sign_of, Poly2, Poly3, MONOMIALS,
};
use crate::tolerance::NEARLY_SHARED;
use nalgebra::DMatrix;
use std::collections::HashMap;

/// Errors raised while building minors.
#[derive(Debug, thiserror::Error)]
pub enum MinorsError {
    /// Too many minors or sub-robots to enumerate.
    #[error("{m} cables and {n} DOF give {minors} minors and {sub_robots} sub-robots, above the limits of {MAX_MINORS} minors and {MAX_SUB_ROBOTS} sub-robots")]
    TooMany {
        /// Cables.
        m: usize,
        /// DOF.
        n: usize,
        /// C(m, n).
        minors: u128,
        /// C(m, n + 1).
        sub_robots: u128,
    },
}

impl MinorsError {
    /// What kind of failure this is (always bad input).
    pub fn class(&self) -> ErrorClass {
        ErrorClass::BadInput
    }
}

/// The most minors a robot may have (C(m, n)); beyond it the arrangement would not be useful.
pub const MAX_MINORS: usize = 20_000;

/// The most sub-robots a robot may have (C(m, n + 1)).
pub const MAX_SUB_ROBOTS: usize = 4 * MAX_MINORS;

/// All k-subsets of 0..m in lexicographic order.
pub fn combinations(m: usize, k: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    if k > m {
        return out;
    }
    let mut c: Vec<usize> = (0..k).collect();
    loop {
        out.push(c.clone());
        // The rightmost position that can still grow.
        let mut i = k;
        while i > 0 && c[i - 1] == m - k + i - 1 {
            i -= 1;
        }
        if i == 0 {
            return out;
        }
        c[i - 1] += 1;
        for j in i..k {
            c[j] = c[j - 1] + 1;
        }
    }
}

fn binomial(m: usize, k: usize) -> u128 {
    let mut r: u128 = 1;
    for i in 0..k.min(m) {
        r = r * (m - i) as u128 / (i + 1) as u128;
    }
    r
}

/// An (n+1)-cable sub-robot and its Cramer null vector in terms of minors.
#[derive(Debug, Clone, PartialEq)]
pub struct SubRobot {
    /// Its cables, sorted, 0-based.
    pub cables: Vec<usize>,
    /// `(minor index, sign)`: `f_j = sign · Δ_minor` for j = 0..=n.
    pub terms: Vec<(usize, f64)>,
}

/// Whether every sign (−1, 0 or 1) is the same strict sign: a Cramer null vector is then of one
/// strict sign. True for none.
#[inline]
pub fn one_strict_sign(signs: impl IntoIterator<Item = i8>) -> bool {
    let mut first = 0i8;
    for v in signs {
        if v == 0 || (first != 0 && v != first) {
            return false;
        }
        first = v;
    }
    true
}

impl SubRobot {
    /// Whether the null vector has one strict sign, given each minor's sign (-1, 0 or 1).
    #[inline]
    pub fn closed_by_signs(&self, sign: impl Fn(usize) -> i8) -> bool {
        one_strict_sign(
            self.terms
                .iter()
                .map(|&(k, s)| sign(k) * if s > 0.0 { 1 } else { -1 }),
        )
    }

    /// The cables removed from the full robot to get this sub-robot (0-based).
    pub fn removed(&self, m: usize) -> Vec<usize> {
        (0..m).filter(|c| !self.cables.contains(c)).collect()
    }
}

/// The minors and sub-robots of an m-cable, n-DOF robot.
#[derive(Debug, Clone)]
pub struct MinorSet {
    /// DOF.
    pub n: usize,
    /// Cables.
    pub m: usize,
    /// Each minor's cables (sorted, 0-based).
    pub minors: Vec<Vec<usize>>,
    /// The C(m, n+1) sub-robots.
    pub sub_robots: Vec<SubRobot>,
    /// For each minor, the sub-robots whose null vector uses it.
    pub minor_sub_robots: Vec<Vec<usize>>,
    /// The hyperplane table of [`MinorSet::closed_by_facets`], built on first use.
    facets: std::sync::OnceLock<Vec<(u32, i8)>>,
}

impl MinorSet {
    /// Enumerates minors and sub-robots.
    pub fn new(m: usize, n: usize) -> Result<MinorSet, MinorsError> {
        let (minors, sub_robots) = (binomial(m, n), binomial(m, n + 1));
        if minors > MAX_MINORS as u128 || sub_robots > MAX_SUB_ROBOTS as u128 {
            return Err(MinorsError::TooMany {
                m,
                n,
                minors,
                sub_robots,
            });
        }
        let minors = combinations(m, n);
        let index: HashMap<Vec<usize>, usize> = minors
            .iter()
            .enumerate()
            .map(|(i, k)| (k.clone(), i))
            .collect();
        let mut minor_sub_robots = vec![Vec::new(); minors.len()];
        let sub_robots: Vec<SubRobot> = combinations(m, n + 1)
            .into_iter()
            .enumerate()
            .map(|(si, s)| {
                let terms = (0..=n)
                    .map(|j| {
                        let k: Vec<usize> = s
                            .iter()
                            .enumerate()
                            .filter(|&(i, _)| i != j)
                            .map(|(_, &c)| c)
                            .collect();
                        let id = index[&k];
                        minor_sub_robots[id].push(si);
                        (id, if j % 2 == 0 { 1.0 } else { -1.0 })
                    })
                    .collect();
                SubRobot { cables: s, terms }
            })
            .collect();
        Ok(MinorSet {
            n,
            m,
            minors,
            sub_robots,
            minor_sub_robots,
            facets: std::sync::OnceLock::new(),
        })
    }

    /// For every (n−1)-subset S of the cables (lexicographic), the m−n+1 pairs
    /// `(minor of S ∪ {j}, sign)` for j ∉ S with `det[A_S | a_j] = sign · Δ_{S∪{j}}`: moving column
    /// j from the end to its sorted place passes every element of S above it.
    fn facet_table(&self) -> &[(u32, i8)] {
        self.facets.get_or_init(|| {
            let index: HashMap<&[usize], usize> = self
                .minors
                .iter()
                .enumerate()
                .map(|(i, k)| (k.as_slice(), i))
                .collect();
            let mut table = Vec::with_capacity(self.minors.len() * self.n);
            let mut k = Vec::with_capacity(self.n);
            for s in combinations(self.m, self.n.saturating_sub(1)) {
                for j in (0..self.m).filter(|j| !s.contains(j)) {
                    k.clear();
                    k.extend(s.iter().copied().chain(std::iter::once(j)));
                    k.sort_unstable();
                    let above = s.iter().filter(|&&c| c > j).count();
                    let sign = if above % 2 == 0 { 1 } else { -1 };
                    table.push((index[k.as_slice()] as u32, sign));
                }
            }
            table
        })
    }

    /// Wrench closure decided from the signs of **all** minors (−1, 0 or 1), valid where the
    /// sub-robot union is not: on planes where some minor vanishes identically.
    ///
    /// The columns positively span R^n iff they span it (some minor is nonzero) and no hyperplane
    /// through the origin spanned by n−1 of them has every other column on one closed side (the
    /// cone they generate is then a proper full-dimensional cone, and a facet of it is such a
    /// hyperplane; conversely such a hyperplane separates). The hyperplane of an (n−1)-subset S has
    /// normal c_S with `c_S · a_j = det[A_S | a_j]`; so the test asks, for every S whose values
    /// `det[A_S | a_j]` (j ∉ S) are not all zero (S independent), for one strictly positive and one
    /// strictly negative among them. Unlike the sub-robot union (Carathéodory with every n columns
    /// independent), this needs no general position: a closing set of up to 2n cables is found.
    pub fn closed_by_facets(&self, sign: impl Fn(usize) -> i8) -> bool {
        if !(0..self.minors.len()).any(|k| sign(k) != 0) {
            return false;
        }
        let stride = self.m + 1 - self.n;
        self.facet_table().chunks_exact(stride).all(|hyperplane| {
            let (mut pos, mut neg) = (false, false);
            for &(k, s) in hyperplane {
                match sign(k as usize) * s {
                    1 => pos = true,
                    -1 => neg = true,
                    _ => {}
                }
            }
            pos == neg
        })
    }

    /// All minors of a column-major n×m matrix `a` (length n·m).
    pub fn evaluate(&self, a: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.extend(self.minors.iter().map(|k| det_columns(a, self.n, k)));
    }

    /// Index of the first sub-robot whose null vector has one strict sign, given minor values.
    pub fn closing_sub_robot(&self, minor_values: &[f64]) -> Option<usize> {
        self.sub_robots
            .iter()
            .position(|s| s.closed_by_signs(|k| sign_of(minor_values[k])))
    }
}

/// The slice plane: world coordinates of normalized (u, v).
///
/// `world[free[0]] = center[0] + scale·u`, `world[free[1]] = center[1] + scale·v`,
/// `world[fixed] = fixed_value`. One scale for both axes keeps distances isotropic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneMap {
    /// The two free axes (0 = x, 1 = y, 2 = z), in drawing order.
    pub free: [usize; 2],
    /// The fixed axis.
    pub fixed: usize,
    /// Its value, metres.
    pub fixed_value: f64,
    /// World coordinates of (u, v) = (0, 0).
    pub center: [f64; 2],
    /// Metres per normalized unit.
    pub scale: f64,
}

impl PlaneMap {
    /// The 3-D point of normalized (u, v).
    #[inline]
    pub fn world3(&self, u: f64, v: f64) -> [f64; 3] {
        let mut p = [0.0; 3];
        p[self.free[0]] = self.center[0] + self.scale * u;
        p[self.free[1]] = self.center[1] + self.scale * v;
        p[self.fixed] = self.fixed_value;
        p
    }

    /// The world (free-axis) coordinates of normalized (u, v).
    #[inline]
    pub fn world2(&self, q: [f64; 2]) -> [f64; 2] {
        [
            self.center[0] + self.scale * q[0],
            self.center[1] + self.scale * q[1],
        ]
    }

    /// Normalized coordinates of world (free-axis) coordinates.
    #[inline]
    pub fn normalized(&self, w: [f64; 2]) -> [f64; 2] {
        [
            (w[0] - self.center[0]) / self.scale,
            (w[1] - self.center[1]) / self.scale,
        ]
    }
}

/// Every minor of a robot as a polynomial on one slice.
#[derive(Debug, Clone)]
pub struct SlicePolys {
    /// The polynomials, indexed like [`MinorSet::minors`], in normalized coordinates.
    pub polys: Vec<Poly2>,
    /// Per minor, the largest Hadamard bound (product of scaled column norms) over the nodes:
    /// the magnitude a non-degenerate minor has on this slice.
    pub magnitude: Vec<f64>,
    /// Per minor, the positive factor between the polynomial and the minor of the structure
    /// matrix with unit-free rows (the product of the row scalings used to evaluate it); only
    /// its sign matters outside the tests, and it is positive.
    #[cfg(test)]
    pub factor: Vec<f64>,
}

/// How one minor is evaluated accurately: as `sign · det[c_o0, c_o1 − c_o0, c_o2 − c_o1, …]`
/// (the same determinant), its cables chained nearest first and the differences taken from the
/// cables' geometry, with moments about a point that nearly coincident cables share, and rows
/// scaled to be dimensionless. Shared or almost shared anchors and attachments then cost no
/// precision: the minors of three cables through one anchor are exact zeros, and those of
/// anchors 1e-9 apart are computed to full relative precision.
struct MinorPlan {
    order: Vec<usize>,
    sign: f64,
    about: MomentPoint,
    rows: Vec<f64>,
    /// Evaluated through [`Frame::column_about`] and [`Frame::difference_about`]; otherwise
    /// from the plain, globally row-scaled columns.
    accurate: bool,
}

/// Whether two cables have anchors (or attachments) nearly but not exactly shared: closer than
/// [`NEARLY_SHARED`] of the robot's size (the platform's, for attachments).
pub fn nearly_shared(frame: &Frame) -> bool {
    let m = frame.cables();
    let anchors = frame.effective_anchors();
    let mut size = 0.0f64;
    for a in &anchors {
        for b in &anchors {
            size = size.max(
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt(),
            );
        }
    }
    let radius = frame.attachment_radius();
    (0..m).any(|i| {
        (i + 1..m).any(|j| {
            let da = frame.anchor_distance(i, j);
            let db = frame.attachment_distance(i, j);
            (da > 0.0 && da <= NEARLY_SHARED * size) || (db > 0.0 && db <= NEARLY_SHARED * radius)
        })
    })
}

impl MinorPlan {
    fn new(frame: &Frame, cols: &[usize], length: f64, radius: f64) -> MinorPlan {
        // The closest pair of anchors and of attachments, relative to the robot's sizes.
        let mut about = MomentPoint::Platform;
        let rigid = frame.kind().rigid();
        let (mut best_a, mut best_b) = ((f64::INFINITY, 0), (f64::INFINITY, 0));
        for (x, &i) in cols.iter().enumerate() {
            for &j in &cols[x + 1..] {
                let da = frame.anchor_distance(i, j) / length;
                if da < best_a.0 {
                    best_a = (da, i);
                }
                if rigid {
                    let db = frame.attachment_distance(i, j) / radius;
                    if db < best_b.0 {
                        best_b = (db, i);
                    }
                }
            }
        }
        if rigid {
            if best_a.0 <= NEARLY_SHARED && best_a.0 <= best_b.0 {
                about = MomentPoint::Anchor(best_a.1);
            } else if best_b.0 <= NEARLY_SHARED {
                about = MomentPoint::Attachment(best_b.1);
            }
        }
        // Point masses have no moments: nearly shared anchors call for the chained differences.
        let near_points = !rigid && best_a.0 <= NEARLY_SHARED;
        if about == MomentPoint::Platform && !near_points {
            // Nothing nearly shared: the plain columns lose no precision.
            return MinorPlan {
                order: cols.to_vec(),
                sign: 1.0,
                about,
                rows: row_scales(frame, MomentPoint::Platform, cols, length, true),
                accurate: false,
            };
        }
        let mut rest: Vec<usize> = cols.to_vec();
        let mut order = vec![rest.remove(0)];
        while !rest.is_empty() {
            let last = order[order.len() - 1];
            let mut best = 0;
            for (i, &c) in rest.iter().enumerate() {
                if frame.cable_distance(last, c) < frame.cable_distance(last, rest[best]) {
                    best = i;
                }
            }
            order.push(rest.remove(best));
        }
        let pos: Vec<usize> = order
            .iter()
            .map(|c| cols.iter().position(|x| x == c).unwrap_or(0))
            .collect();
        let mut inversions = 0;
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                if pos[i] > pos[j] {
                    inversions += 1;
                }
            }
        }
        MinorPlan {
            order,
            sign: if inversions % 2 == 0 { 1.0 } else { -1.0 },
            about,
            rows: row_scales(frame, about, cols, length, false),
            accurate: true,
        }
    }
}

/// Positive row factors that make the structure matrix dimensionless: force rows (a length)
/// divided by `length`, moment rows (a length squared) by `length` times a lever length, the
/// platform's attachment radius (`global`, the same for every minor) or the largest lever of
/// this minor's cables about its moment point. Positive row factors multiply a minor by a
/// positive constant, so no sign changes, while magnitudes (and every relative threshold on
/// them) no longer depend on the unit of length or on the platform's size.
fn row_scales(
    frame: &Frame,
    about: MomentPoint,
    cols: &[usize],
    length: f64,
    global: bool,
) -> Vec<f64> {
    let lever = if global {
        frame.attachment_radius()
    } else {
        cols.iter()
            .map(|&i| frame.lever(i, about).norm())
            .fold(0.0, f64::max)
    };
    let forces = frame.kind().dim();
    let moment_length = if lever > 0.0 { lever } else { length };
    (0..frame.dof())
        .map(|r| {
            if r < forces {
                1.0 / length
            } else {
                1.0 / (length * moment_length)
            }
        })
        .collect()
}

/// Interpolation nodes for total degree d: the triangular grid on [-1, 1]², unisolvent.
fn nodes(d: usize) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for i in 0..=d {
        for j in 0..=(d - i) {
            let t = |k: usize| {
                if d == 0 {
                    0.0
                } else {
                    -1.0 + 2.0 * k as f64 / d as f64
                }
            };
            out.push([t(i), t(j)]);
        }
    }
    out
}

/// Evaluates every minor of a set at positions, each by its [`MinorPlan`]: the value of the
/// minor with unit-free rows and its Hadamard bound (the magnitude a non-degenerate minor has).
struct MinorEvaluator {
    plans: Vec<MinorPlan>,
    global: Vec<f64>,
    n: usize,
    m: usize,
}

impl MinorEvaluator {
    /// Plans for the minors of `set`, with `length` the unit of length of the rows (the box's
    /// half side).
    fn new(frame: &Frame, set: &MinorSet, length: f64) -> MinorEvaluator {
        let radius = frame.attachment_radius().max(f64::MIN_POSITIVE);
        MinorEvaluator {
            plans: set
                .minors
                .iter()
                .map(|cols| MinorPlan::new(frame, cols, length, radius))
                .collect(),
            global: row_scales(frame, MomentPoint::Platform, &[], length, true),
            n: set.n,
            m: set.m,
        }
    }

    /// Calls `out(k, value, hadamard)` for every minor k at the world position `p`.
    fn eval(&self, frame: &Frame, p: &[f64; 3], mut out: impl FnMut(usize, f64, f64)) {
        let (n, m) = (self.n, self.m);
        let mut mat = [[0.0f64; 6]; 6];
        let mut col = [0.0f64; 6];
        let mut a = vec![0.0; n * m];
        let mut norms = vec![0.0; m];
        frame.scaled_matrix_into(p, &mut a);
        for (c, nrm) in a.chunks_exact_mut(n).zip(norms.iter_mut()) {
            let mut s2 = 0.0;
            for (x, f) in c.iter_mut().zip(&self.global) {
                *x *= f;
                s2 += *x * *x;
            }
            *nrm = s2.sqrt();
        }
        for (k, plan) in self.plans.iter().enumerate() {
            if !plan.accurate {
                let h: f64 = plan.order.iter().map(|&c| norms[c]).product();
                out(k, det_columns(&a, n, &plan.order), h);
                continue;
            }
            let mut h = 1.0;
            for (j, &c) in plan.order.iter().enumerate() {
                if j == 0 {
                    frame.column_about(c, p, plan.about, &mut col);
                } else {
                    frame.difference_about(plan.order[j - 1], c, p, plan.about, &mut col);
                }
                let mut nrm = 0.0;
                for (i, row) in mat.iter_mut().enumerate().take(n) {
                    let x = col[i] * plan.rows[i];
                    row[j] = x;
                    nrm += x * x;
                }
                h *= nrm.sqrt();
            }
            out(k, plan.sign * det_in_place(&mut mat, n), h);
        }
    }
}

impl SlicePolys {
    /// Interpolates every minor of `set` on the slice `map` at the rotation captured by `frame`.
    pub fn new(frame: &Frame, set: &MinorSet, map: &PlaneMap, degree: usize) -> SlicePolys {
        let nc = coefficient_count(degree);
        let pts = nodes(degree);
        let vand = DMatrix::from_fn(nc, nc, |r, k| {
            let (a, b) = MONOMIALS[k];
            pts[r][0].powi(a as i32) * pts[r][1].powi(b as i32)
        });
        // The node set is unisolvent, so the inverse exists; fall back to zero if not.
        let inv = vand.try_inverse().unwrap_or_else(|| DMatrix::zeros(nc, nc));
        let mut values = vec![0.0; nc * set.minors.len()];
        let mut magnitude = vec![0.0f64; set.minors.len()];
        // Each minor is evaluated as det[c_o0, c_o1 − c_o0, c_o2 − c_o1, …] (the same
        // determinant, up to the permutation's sign), its cables chained nearest first, with
        // the differences taken from the cables' geometry: nearly coincident cables (shared or
        // almost shared anchors) then cost no precision.
        let ev = MinorEvaluator::new(frame, set, map.scale);
        for (r, q) in pts.iter().enumerate() {
            let p = map.world3(q[0], q[1]);
            ev.eval(frame, &p, |k, v, h| {
                values[k * nc + r] = v;
                magnitude[k] = magnitude[k].max(h);
            });
        }
        let polys = (0..set.minors.len())
            .map(|k| {
                let mut c = [0.0; 10];
                for (i, ci) in c.iter_mut().enumerate().take(nc) {
                    *ci = (0..nc).map(|r| inv[(i, r)] * values[k * nc + r]).sum();
                }
                Poly2 { c }
            })
            .collect();
        SlicePolys {
            polys,
            magnitude,
            #[cfg(test)]
            factor: ev.plans.iter().map(|p| p.rows.iter().product()).collect(),
        }
    }
}

/// Every minor of a robot as a polynomial over a box of positions (the 3-D workspace at one
/// orientation), in normalized coordinates `q = (p − center) / scale`.
#[derive(Debug, Clone)]
pub struct BoxPolys {
    /// The polynomials, indexed like [`MinorSet::minors`].
    pub polys: Vec<Poly3>,
    /// Per minor, the largest Hadamard bound over the interpolation nodes.
    pub magnitude: Vec<f64>,
    /// World position of q = 0.
    pub center: [f64; 3],
    /// Metres per normalized unit.
    pub scale: f64,
}

impl BoxPolys {
    /// Interpolates every minor of `set` over the cube `center ± scale` (each axis) at the
    /// rotation captured by `frame`, on the 4×4×4 Chebyshev grid (a cubic in each variable is
    /// reproduced exactly up to rounding, and minors have total degree ≤ 3).
    pub fn new(frame: &Frame, set: &MinorSet, center: [f64; 3], scale: f64) -> BoxPolys {
        let x = chebyshev_nodes();
        let nm = set.minors.len();
        let mut values = vec![[[[0.0; 4]; 4]; 4]; nm];
        let mut magnitude = vec![0.0f64; nm];
        let ev = MinorEvaluator::new(frame, set, scale);
        for i in 0..4 {
            for j in 0..4 {
                for k in 0..4 {
                    let p = [
                        center[0] + scale * x[i],
                        center[1] + scale * x[j],
                        center[2] + scale * x[k],
                    ];
                    ev.eval(frame, &p, |m, v, h| {
                        values[m][i][j][k] = v;
                        magnitude[m] = magnitude[m].max(h);
                    });
                }
            }
        }
        BoxPolys {
            polys: values.iter().map(Poly3::interpolate).collect(),
            magnitude,
            center,
            scale,
        }
    }

    /// The world position of normalized `q`.
    pub fn world(&self, q: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|k| self.center[k] + self.scale * q[k])
    }

    /// The normalized coordinates of the world position `p`.
    pub fn normalized(&self, p: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|k| (p[k] - self.center[k]) / self.scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::builtin;

    #[test]
    fn combinations_lexicographic() {
        let c = combinations(4, 2);
        assert_eq!(
            c,
            vec![
                vec![0, 1],
                vec![0, 2],
                vec![0, 3],
                vec![1, 2],
                vec![1, 3],
                vec![2, 3]
            ]
        );
        assert_eq!(combinations(8, 6).len(), 28);
        assert_eq!(combinations(3, 3), vec![vec![0, 1, 2]]);
    }

    #[test]
    fn det_matches_nalgebra() {
        let a: Vec<f64> = (0..36)
            .map(|i| ((i * 7919) % 97) as f64 / 13.0 - 3.0)
            .collect();
        let d = det_columns(&a, 6, &[0, 1, 2, 3, 4, 5]);
        let m = DMatrix::from_column_slice(6, 6, &a);
        assert!((d - m.determinant()).abs() < 1e-9 * d.abs().max(1.0));
    }

    #[test]
    fn cramer_null_vector_is_in_kernel() {
        let set = MinorSet::new(4, 3).unwrap();
        let a: Vec<f64> = (0..12).map(|i| ((i * 31) % 11) as f64 - 5.0).collect();
        let mut mv = Vec::new();
        set.evaluate(&a, &mut mv);
        let s = &set.sub_robots[0];
        let f: Vec<f64> = s.terms.iter().map(|&(k, sg)| sg * mv[k]).collect();
        for r in 0..3 {
            let dot: f64 = s
                .cables
                .iter()
                .zip(&f)
                .map(|(&c, fj)| a[c * 3 + r] * fj)
                .sum();
            assert!(dot.abs() < 1e-9, "{dot}");
        }
    }

    #[test]
    fn minors_are_polynomials_of_the_stated_degree() {
        for name in ["kntu8", "ipanema1", "kntu-planar", "point-tetra"] {
            let r = builtin(name).unwrap();
            let frame = Frame::new(&r, [10.0, -20.0, 30.0]);
            let set = MinorSet::new(r.cable_count(), r.dof()).unwrap();
            let map = PlaneMap {
                free: [0, 1],
                fixed: 2,
                fixed_value: if r.kind.dim() == 3 { 0.1 } else { 0.0 },
                center: [0.05, -0.02],
                scale: 0.6,
            };
            let sp = SlicePolys::new(&frame, &set, &map, r.kind.minor_degree());
            let mut a = vec![0.0; set.n * set.m];
            for q in [[0.3, -0.7], [-0.91, 0.55], [0.01, 0.99]] {
                frame.scaled_matrix_into(&map.world3(q[0], q[1]), &mut a);
                for (k, cols) in set.minors.iter().enumerate() {
                    let d = det_columns(&a, set.n, cols) * sp.factor[k];
                    let p = sp.polys[k].eval(q[0], q[1]);
                    assert!(
                        (d - p).abs() <= 1e-12 * sp.magnitude[k],
                        "{name} minor {k}: {d} vs {p}"
                    );
                }
            }
        }
    }

    #[test]
    fn dividing_out_a_line_factor() {
        // F = (v - 0.75)·(u² + 2uv - 0.5) ; G = F + 1e-3 has no such factor.
        let q = Poly2 {
            c: [-0.5, 0.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        };
        let mut t = [[0.0; 4]; 4];
        let d = q.dense();
        for a in 0..3 {
            for b in 0..3 {
                t[a][b + 1] += d[a][b];
                t[a][b] -= 0.75 * d[a][b];
            }
        }
        let f = Poly2::from_dense(&t);
        let back = f.divide_line(1, 0.75, 1e-14).unwrap();
        for (x, y) in back.c.iter().zip(&q.c) {
            assert!((x - y).abs() < 1e-15);
        }
        let mut g = f;
        g.c[0] += 1e-3;
        assert!(g.divide_line(1, 0.75, 1e-14).is_none());
        assert!(f.divide_line(0, 0.75, 1e-14).is_none());
    }

    #[test]
    fn on_line_and_in_u_agree_with_eval() {
        let p = Poly2 {
            c: [0.3, -1.0, 2.0, 0.5, -0.25, 1.5, 0.7, -0.3, 0.2, -0.9],
        };
        let l = p.on_line([0.1, -0.2], [0.3, 0.4]);
        let s = 0.77;
        let direct = p.eval(0.1 + 0.3 * s, -0.2 + 0.4 * s);
        let via = l[0] + s * (l[1] + s * (l[2] + s * l[3]));
        assert!((direct - via).abs() < 1e-13);
        let q = p.in_u();
        let (u, v) = (0.37f64, -0.61f64);
        let via: f64 = (0..4)
            .map(|a| u.powi(a as i32) * (0..4).map(|b| q[a][b] * v.powi(b as i32)).sum::<f64>())
            .sum();
        assert!((p.eval(u, v) - via).abs() < 1e-13);
    }
}
