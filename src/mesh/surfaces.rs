//! The surfaces the workspace's boundary lies on, and membership as a function of their signs.
//!
//! Every minor over the box is a cubic; many share factors. A plane through several effective
//! anchors (kntu8's z = −0.45, CAROCA's anchor plane, every minor of a point-mass robot) divides
//! every minor of the cables whose lines lie in it, and two minors can be proportional. Two
//! minors sharing a zero set would make every crossing of that set ambiguous (which minor is it
//! on?) and every crease between them singular. So each minor is split here into its linear
//! factors (planes) and the rest, and factors equal up to scale are merged: the **surfaces**.
//! A minor's sign is its constant sign times the product of its surfaces' signs, so membership
//! (some sub-robot's Cramer null vector of one strict sign) is a function of the surfaces'
//! signs, and the surfaces are what the mesher certifies, crosses and labels.
//!
//! **Guaranteed**: every surface is a factor of at least one minor to within
//! [`FACTOR_RESIDUAL`] of the minor's size; a plane is reported only when the minor vanishes on
//! it to that accuracy (and then its quotient is recovered by least squares and checked at
//! points of the box). **Not guaranteed**: that every linear factor is found (a plane met by
//! the probe lines only where the quotient also vanishes is missed, and the minor stays one
//! surface). Two planes whose zero sets lie within the `merge` distance of each other over the
//! whole box (the mesher's [`PLANE_MERGE_FRACTION`](super::PLANE_MERGE_FRACTION) of its
//! tolerance), neither of them a box face, are one surface, so a sliver of the workspace between
//! them is dropped; nearly shared factors of higher degree stay distinct surfaces.

use super::bernstein::Tensor;
use crate::minors::{one_strict_sign, BoxPolys, MinorSet};
use crate::poly::{real_roots_in, Poly3, MONOMIALS3};
use crate::tolerance::IDENTICALLY_ZERO;
use nalgebra::{DMatrix, DVector};

/// A minor is a product of its factors to within this fraction of its largest coefficient
/// (checked at points of the box): factoring loses no more than a few roundings of the cubic.
pub(super) const FACTOR_RESIDUAL: f64 = 1e-11;

/// A candidate plane divides a minor when the minor, normalized to a largest coefficient of 1,
/// is below this on the plane at every probe point: roots on the probe lines are accurate to
/// about 1e-15, so a true factor gives about 1e-14.
const ON_PLANE: f64 = 1e-11;

/// Coefficients below this fraction of the largest do not count towards a polynomial's degree.
const DEGREE_ZERO: f64 = 1e-10;

/// Two planes (unit normals, offsets) or two normalized quotients closer than this are one
/// surface.
const SAME_SURFACE: f64 = 1e-9;

/// How far along the probe lines (normalized units) candidate planes are sought: planes that
/// cross the box cross these lines within this reach unless nearly parallel to them.
const PROBE_REACH: f64 = 6.0;

/// One term `f_j` of a sub-robot's Cramer null vector: its sign is `sign · Π_f sign(surface f)`.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Term {
    /// The constant sign (the alternating sign of Cramer's rule times the minor's own).
    pub sign: i8,
    /// The surfaces whose product the minor is (each once).
    pub factors: Vec<u16>,
}

/// The surfaces of a robot over a box, and its sub-robots in terms of them.
#[derive(Debug, Clone)]
pub(super) struct Surfaces {
    /// Each surface as a polynomial in normalized coordinates, largest coefficient 1.
    pub polys: Vec<Poly3>,
    /// Their polar forms, for Bernstein coefficients.
    pub tensors: Vec<Tensor>,
    /// Whether the surface is a plane.
    pub plane: Vec<bool>,
    /// The minors that have the surface as a factor (the first labels its patches).
    pub minors: Vec<Vec<usize>>,
    /// A sign the surface has throughout the open box (a plane that is a box face), else 0.
    pub fixed: Vec<i8>,
    /// The sub-robots none of whose minors vanishes identically, as their terms.
    pub subs: Vec<Vec<Term>>,
    /// For each minor, its surfaces (empty when it is a nonzero constant or identically zero).
    pub minor_factors: Vec<Vec<u16>>,
}

impl Surfaces {
    /// Factors every minor of `bp` (over the box `bounds`, normalized) and merges equal factors,
    /// and planes within `merge` (normalized distance) of each other over the box.
    pub(super) fn new(
        bp: &BoxPolys,
        set: &MinorSet,
        bounds_n: &[[f64; 2]; 3],
        merge: f64,
    ) -> Surfaces {
        let mut s = Surfaces {
            polys: Vec::new(),
            tensors: Vec::new(),
            plane: Vec::new(),
            minors: Vec::new(),
            fixed: Vec::new(),
            subs: Vec::new(),
            minor_factors: Vec::new(),
        };
        // Per minor: None when identically zero, else its constant sign and surfaces.
        let mut minor_model: Vec<Option<(i8, Vec<u16>)>> = Vec::with_capacity(bp.polys.len());
        for (k, p) in bp.polys.iter().enumerate() {
            if p.max_coefficient() <= IDENTICALLY_ZERO * bp.magnitude[k] {
                minor_model.push(None);
                s.minor_factors.push(Vec::new());
                continue;
            }
            let f = normalized(p);
            let factors = factor(&f);
            let mut ids = Vec::with_capacity(factors.len());
            for g in &factors {
                let id = s.intern(g, k, bounds_n, merge);
                ids.push(id);
            }
            let sign = constant_sign(
                &f,
                &ids.iter().map(|&i| s.polys[i as usize]).collect::<Vec<_>>(),
            );
            s.minor_factors.push(ids.clone());
            // A surface that divides the minor twice (two planes a hair apart merged into one)
            // does not change its sign: the sign model keeps each surface once, and only those
            // of odd multiplicity.
            let mut odd: Vec<u16> = Vec::with_capacity(ids.len());
            for &id in &ids {
                match odd.iter().position(|&x| x == id) {
                    Some(at) => {
                        odd.remove(at);
                    }
                    None => odd.push(id),
                }
            }
            minor_model.push(Some((sign, odd)));
        }
        for sub in &set.sub_robots {
            let terms: Option<Vec<Term>> = sub
                .terms
                .iter()
                .map(|&(k, sg)| {
                    minor_model[k].as_ref().map(|(ms, f)| Term {
                        sign: if sg > 0.0 { *ms } else { -*ms },
                        factors: f.clone(),
                    })
                })
                .collect();
            if let Some(t) = terms {
                s.subs.push(t);
            }
        }
        s
    }

    /// The number of surfaces.
    pub(super) fn len(&self) -> usize {
        self.polys.len()
    }

    /// The index of surface `g` (normalized), adding it if new; `k` is a minor it divides. A
    /// plane within `merge` of an earlier plane over the box is that plane.
    fn intern(&mut self, g: &Poly3, k: usize, bounds_n: &[[f64; 2]; 3], merge: f64) -> u16 {
        let canon = canonical(g);
        let plane = degree(&canon) <= 1;
        let fixed = if plane {
            box_face_sign(&canon, bounds_n)
        } else {
            0
        };
        for (i, p) in self.polys.iter().enumerate() {
            let same =
                p.c.iter()
                    .zip(&canon.c)
                    .all(|(a, b)| (a - b).abs() <= SAME_SURFACE);
            // A box face keeps its own surface: its sign is fixed in the box, and the box
            // faces are clipped by it (a plane a hair inside the box is not a face).
            let near = plane
                && self.plane[i]
                && fixed == 0
                && self.fixed[i] == 0
                && plane_separation(p, &canon, bounds_n) <= merge;
            if same || near {
                if !self.minors[i].contains(&k) {
                    self.minors[i].push(k);
                }
                return i as u16;
            }
        }
        self.tensors.push(Tensor::new(&canon));
        self.polys.push(canon);
        self.plane.push(plane);
        self.minors.push(vec![k]);
        self.fixed.push(fixed);
        (self.polys.len() - 1) as u16
    }

    /// The minor that labels surface `s`'s patches (the first that has it as a factor).
    pub(super) fn label(&self, s: usize) -> usize {
        self.minors[s][0]
    }

    /// The first-order distance from `x` to surface `s` (its value over its gradient's norm;
    /// infinite where the gradient vanishes).
    pub(super) fn deviation(&self, s: u16, x: [f64; 3]) -> f64 {
        let (f, g) = self.polys[s as usize].grad(x);
        let gn = crate::poly::norm(g);
        if gn > 0.0 {
            f.abs() / gn
        } else {
            f64::INFINITY
        }
    }

    /// Whether some sub-robot is closed, given every surface's sign (−1, 0, 1).
    pub(super) fn closed(&self, signs: &[i8]) -> bool {
        self.subs.iter().any(|terms| closed_by(terms, signs))
    }
}

/// Whether a sub-robot's terms all have one strict sign.
#[inline]
pub(super) fn closed_by(terms: &[Term], signs: &[i8]) -> bool {
    one_strict_sign(
        terms
            .iter()
            .map(|t| t.factors.iter().fold(t.sign, |v, &f| v * signs[f as usize])),
    )
}

/// `p` divided by its largest coefficient.
fn normalized(p: &Poly3) -> Poly3 {
    let m = p.max_coefficient();
    Poly3 {
        c: p.c.map(|x| x / m),
    }
}

/// `p` scaled to a largest coefficient of 1 in magnitude, that coefficient positive (the first
/// of the largest, within rounding): equal surfaces get equal coefficients.
fn canonical(p: &Poly3) -> Poly3 {
    let m = p.max_coefficient();
    let lead =
        p.c.iter()
            .find(|x| x.abs() >= m * (1.0 - 1e-9))
            .copied()
            .unwrap_or(m);
    Poly3 {
        c: p.c.map(|x| x / lead.abs() * lead.signum()),
    }
}

/// The total degree of `p` (coefficients below [`DEGREE_ZERO`] of the largest ignored).
fn degree(p: &Poly3) -> usize {
    let m = p.max_coefficient();
    MONOMIALS3
        .iter()
        .zip(&p.c)
        .filter(|(_, c)| c.abs() > DEGREE_ZERO * m)
        .map(|(&(a, b, c), _)| (a + b + c) as usize)
        .max()
        .unwrap_or(0)
}

/// The sign a plane has throughout the open box when it is one of the box's faces, else 0.
fn box_face_sign(p: &Poly3, bounds_n: &[[f64; 2]; 3]) -> i8 {
    // p = c0 + c1 u + c2 v + c3 w in MONOMIALS3 order: degree 0 first, then u, v, w.
    let lin = linear_part(p);
    let (n, c) = (lin.0, lin.1);
    for axis in 0..3 {
        let others = (0..3)
            .filter(|&k| k != axis)
            .all(|k| n[k].abs() <= SAME_SURFACE);
        if !others || n[axis].abs() <= SAME_SURFACE {
            continue;
        }
        let at = -c / n[axis];
        for end in bounds_n[axis] {
            if (at - end).abs() <= SAME_SURFACE * (1.0 + end.abs()) {
                let mid = (bounds_n[axis][0] + bounds_n[axis][1]) / 2.0;
                return if c + n[axis] * mid > 0.0 { 1 } else { -1 };
            }
        }
    }
    0
}

/// The largest distance from a point of plane `p`'s zero set in the box (`bounds_n`, symmetric
/// about the origin) to plane `g`'s. With `g` scaled by ±1 (canonical forms of one plane can
/// differ in sign where two coefficients nearly tie for the largest), `|g(q)| = |(g ∓ p)(q)|`
/// there, at most the difference's largest value over the box (at a corner), divided by `|∇g|`.
fn plane_separation(p: &Poly3, g: &Poly3, bounds_n: &[[f64; 2]; 3]) -> f64 {
    let ((np, cp), (ng, cg)) = (linear_part(p), linear_part(g));
    let grad = crate::poly::norm(ng);
    if !(grad > 0.0) {
        return f64::INFINITY;
    }
    let most = |sign: f64| {
        (cg - sign * cp).abs()
            + (0..3)
                .map(|k| {
                    (ng[k] - sign * np[k]).abs() * bounds_n[k][0].abs().max(bounds_n[k][1].abs())
                })
                .sum::<f64>()
    };
    most(1.0).min(most(-1.0)) / grad
}

/// The gradient and constant of a polynomial of degree ≤ 1.
fn linear_part(p: &Poly3) -> ([f64; 3], f64) {
    let mut n = [0.0; 3];
    let mut c = 0.0;
    for (&(a, b, cc), &k) in MONOMIALS3.iter().zip(&p.c) {
        match (a, b, cc) {
            (0, 0, 0) => c = k,
            (1, 0, 0) => n[0] = k,
            (0, 1, 0) => n[1] = k,
            (0, 0, 1) => n[2] = k,
            _ => {}
        }
    }
    (n, c)
}

/// The probe lines: fixed generic points and directions through the box.
fn probe_lines(set: usize) -> [([f64; 3], [f64; 3]); 3] {
    let raw: [[[f64; 3]; 2]; 6] = [
        [[0.1234, -0.2345, 0.0456], [0.8012, 0.3517, 0.4841]],
        [[-0.3141, 0.1592, -0.2653], [-0.2718, 0.8281, 0.4901]],
        [[0.2236, 0.3606, -0.1414], [0.4472, -0.3162, 0.8367]],
        [[-0.0577, -0.1732, 0.3317], [0.6932, 0.5772, -0.4323]],
        [[0.4142, -0.0316, -0.2449], [-0.1618, -0.6180, 0.7693]],
        [[-0.1732, 0.2646, 0.1000], [0.9000, -0.3000, -0.3162]],
    ];
    std::array::from_fn(|i| {
        let [o, d] = raw[3 * set + i];
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        (o, d.map(|x| x / n))
    })
}

/// Points of `f = 0` on each probe line of `set`.
fn probe_roots(f: &Poly3, set: usize) -> [Vec<[f64; 3]>; 3] {
    probe_lines(set).map(|(o, d)| {
        let a = [0, 1, 2].map(|k| o[k] - PROBE_REACH * d[k]);
        let b = [0, 1, 2].map(|k| o[k] + PROBE_REACH * d[k]);
        let c = f.on_segment(a, b);
        real_roots_in(&c, 0.0, 1.0)
            .into_iter()
            .map(|t| [0, 1, 2].map(|k| a[k] + t * (b[k] - a[k])))
            .collect()
    })
}

/// The linear factors of `f` (normalized) and its remaining factor (if not constant).
fn factor(f: &Poly3) -> Vec<Poly3> {
    let mut out = Vec::new();
    let mut rest = *f;
    for _ in 0..3 {
        match degree(&rest) {
            0 => return out,
            1 => {
                out.push(rest);
                return out;
            }
            _ => {}
        }
        match find_plane(&rest) {
            Some((plane, quotient)) => {
                out.push(plane);
                rest = normalized(&quotient);
            }
            None => break,
        }
    }
    if degree(&rest) > 0 {
        out.push(rest);
    }
    out
}

/// A plane on which `f` vanishes, with the quotient `f / plane`.
fn find_plane(f: &Poly3) -> Option<(Poly3, Poly3)> {
    for set in 0..2 {
        let roots = probe_roots(f, set);
        for p1 in &roots[0] {
            for p2 in &roots[1] {
                for p3 in &roots[2] {
                    let Some(plane) = plane_through(*p1, *p2, *p3) else {
                        continue;
                    };
                    if !vanishes_on(f, &plane) {
                        continue;
                    }
                    if let Some(q) = quotient(f, &plane) {
                        return Some((plane, q));
                    }
                }
            }
        }
    }
    None
}

/// The plane `n · q + c = 0` through three points (unit normal), crossing the box's reach.
fn plane_through(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> Option<Poly3> {
    let u = [0, 1, 2].map(|k| b[k] - a[k]);
    let v = [0, 1, 2].map(|k| c[k] - a[k]);
    let n = crate::poly::cross(u, v);
    let len = crate::poly::norm(n);
    let scale = crate::poly::norm(u) * crate::poly::norm(v);
    if !(len > 1e-6 * scale) {
        return None;
    }
    let n = n.map(|x| x / len);
    let off = -crate::poly::dot(n, a);
    // Planes missing the box [-1, 1]³ leave the minor's sign alone there.
    if off.abs() > 3f64.sqrt() * 1.001 {
        return None;
    }
    let mut p = Poly3 { c: [0.0; 20] };
    for (i, &(x, y, z)) in MONOMIALS3.iter().enumerate() {
        p.c[i] = match (x, y, z) {
            (0, 0, 0) => off,
            (1, 0, 0) => n[0],
            (0, 1, 0) => n[1],
            (0, 0, 1) => n[2],
            _ => 0.0,
        };
    }
    Some(p)
}

/// Fixed probe points of the cube, for plane tests and fits.
fn cube_points() -> Vec<[f64; 3]> {
    let x = [-0.9, -0.45, 0.05, 0.5, 0.95];
    let mut out = Vec::with_capacity(125);
    for &a in &x {
        for &b in &x {
            for &c in &x {
                out.push([a + 0.013 * b, b - 0.021 * c, c + 0.017 * a]);
            }
        }
    }
    out
}

/// Whether `f` vanishes (to [`ON_PLANE`]) at points of the plane in the box.
fn vanishes_on(f: &Poly3, plane: &Poly3) -> bool {
    let (n, c) = linear_part(plane);
    let mut tested = 0;
    for q in cube_points().into_iter().step_by(7) {
        let d = crate::poly::dot(n, q) + c;
        let p = [0, 1, 2].map(|k| q[k] - d * n[k]);
        if p.iter().any(|x| x.abs() > 1.0) {
            continue;
        }
        tested += 1;
        if f.eval(p).abs() > ON_PLANE {
            return false;
        }
    }
    tested >= 6
}

/// `f / plane` by least squares on points away from the plane, if it reproduces `f`.
fn quotient(f: &Poly3, plane: &Poly3) -> Option<Poly3> {
    let basis: Vec<(usize, (u8, u8, u8))> = MONOMIALS3
        .iter()
        .enumerate()
        .filter(|(_, &(a, b, c))| a + b + c <= 2)
        .map(|(i, &m)| (i, m))
        .collect();
    let pts: Vec<[f64; 3]> = cube_points()
        .into_iter()
        .filter(|&q| plane.eval(q).abs() >= 0.25)
        .collect();
    if pts.len() < 3 * basis.len() {
        return None;
    }
    let mono = |q: [f64; 3], (a, b, c): (u8, u8, u8)| {
        q[0].powi(a as i32) * q[1].powi(b as i32) * q[2].powi(c as i32)
    };
    let a = DMatrix::from_fn(pts.len(), basis.len(), |r, j| {
        plane.eval(pts[r]) * mono(pts[r], basis[j].1)
    });
    let y = DVector::from_fn(pts.len(), |r, _| f.eval(pts[r]));
    let sol = a.svd(true, true).solve(&y, 1e-14).ok()?;
    let mut q = Poly3 { c: [0.0; 20] };
    for (j, &(i, _)) in basis.iter().enumerate() {
        q.c[i] = sol[j];
    }
    // The product must be the minor everywhere in the box, not only where it was fitted.
    let worst = cube_points()
        .iter()
        .map(|&p| (f.eval(p) - plane.eval(p) * q.eval(p)).abs())
        .fold(0.0, f64::max);
    (worst <= FACTOR_RESIDUAL).then_some(q)
}

/// The sign of `f / Π factors` (a constant): at the probe point where the factors are farthest
/// from zero.
fn constant_sign(f: &Poly3, factors: &[Poly3]) -> i8 {
    let best = cube_points()
        .into_iter()
        .max_by(|&a, &b| {
            let m = |q: [f64; 3]| {
                factors
                    .iter()
                    .map(|g| g.eval(q).abs())
                    .fold(f64::INFINITY, f64::min)
                    .min(f.eval(q).abs())
            };
            m(a).total_cmp(&m(b))
        })
        .unwrap_or([0.0; 3]);
    let prod: f64 = factors.iter().map(|g| g.eval(best)).product();
    if f.eval(best) * prod >= 0.0 {
        1
    } else {
        -1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Frame;
    use crate::robot::builtin;

    fn surfaces_of(name: &str, orientation: [f64; 3]) -> (Surfaces, BoxPolys, MinorSet) {
        let r = builtin(name).unwrap();
        let frame = Frame::new(&r, orientation);
        let set = MinorSet::new(r.cable_count(), r.dof()).unwrap();
        let bp = BoxPolys::new(&frame, &set, [0.0, 0.0, 0.0], 0.5);
        let b = [[-1.0, 1.0]; 3];
        (Surfaces::new(&bp, &set, &b, 0.0), bp, set)
    }

    /// Minors' signs are their factors' product signs wherever the factors are clear of zero.
    fn assert_sign_model(s: &Surfaces, bp: &BoxPolys) {
        for q in cube_points() {
            let signs: Vec<i8> = s
                .polys
                .iter()
                .map(|p| {
                    let v = p.eval(q);
                    if v.abs() < 1e-6 {
                        0
                    } else if v > 0.0 {
                        1
                    } else {
                        -1
                    }
                })
                .collect();
            for (k, p) in bp.polys.iter().enumerate() {
                let f = &s.minor_factors[k];
                if f.is_empty() || f.iter().any(|&i| signs[i as usize] == 0) {
                    continue;
                }
                let v = p.eval(q);
                if v.abs() < 1e-9 * bp.magnitude[k] {
                    continue;
                }
                let ids: Vec<Poly3> = f.iter().map(|&i| s.polys[i as usize]).collect();
                let cs = constant_sign(&normalized(p), &ids);
                let prod: i8 = cs * f.iter().map(|&i| signs[i as usize]).product::<i8>();
                assert_eq!(prod, if v > 0.0 { 1 } else { -1 }, "minor {k} at {q:?}");
            }
        }
    }

    #[test]
    fn point_tetra_minors_are_four_planes() {
        let (s, bp, _) = surfaces_of("point-tetra", [0.0; 3]);
        assert_eq!(s.len(), 4);
        assert!(s.plane.iter().all(|&p| p));
        assert_sign_model(&s, &bp);
    }

    #[test]
    fn point_cube_coplanar_corners_share_their_planes() {
        // 56 minors (planes through three corners) are 20 distinct planes: 6 faces, 6
        // diagonal planes, 8 corner planes.
        let (s, bp, _) = surfaces_of("point-cube", [0.0; 3]);
        assert_eq!(s.len(), 20);
        assert!(s.plane.iter().all(|&p| p));
        assert_sign_model(&s, &bp);
    }

    #[test]
    fn kntu8_minors_factor_consistently() {
        for o in [[0.0; 3], [10.0, -5.0, 20.0]] {
            let (s, bp, _) = surfaces_of("kntu8", o);
            assert!(s.len() >= 28, "{}", s.len());
            assert_sign_model(&s, &bp);
        }
    }

    #[test]
    fn a_cubic_times_a_plane_is_split() {
        let f = Poly3 {
            c: {
                // (w + 0.3)·(u² − v + 0.1)
                let mut c = [0.0; 20];
                for (i, &m) in MONOMIALS3.iter().enumerate() {
                    c[i] = match m {
                        (2, 0, 1) => 1.0,
                        (2, 0, 0) => 0.3,
                        (0, 1, 1) => -1.0,
                        (0, 1, 0) => -0.3,
                        (0, 0, 1) => 0.1,
                        (0, 0, 0) => 0.03,
                        _ => 0.0,
                    };
                }
                c
            },
        };
        let parts = factor(&normalized(&f));
        assert_eq!(parts.len(), 2);
        assert_eq!(degree(&parts[0]), 1);
        assert_eq!(degree(&parts[1]), 2);
        let (n, c) = linear_part(&parts[0]);
        assert!((c / n[2] - 0.3).abs() < 1e-12 && n[0].abs() < 1e-12);
    }
}
