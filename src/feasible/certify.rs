//! Cells of a feasible slice proved feasible or infeasible throughout, by bounds on the facet
//! functions as polynomials.
//!
//! **The functions.** Write `â_j = L_j a_j` for cable j's scaled column (`d_j = a_j − p − R b_j`
//! and its moment `(R b_j) × d_j`, `L_j = |d_j|`): linear in the position p. For an (n−1)-subset S
//! let `C_S(p)` be the generalised cross product of the scaled columns of S, `C_S·x =
//! det[Â_S | x]`. Its components are polynomials in p of degree ≤ 3 (each column is a constant
//! plus `−[p; (R b_j) × p]`, and any four of those p-parts are dependent: their force parts are
//! the same p and their moment parts differ by vectors normal to p), and so are
//! `D_{S,j} = det[Â_S | â_j]` and `E_{S,w} = det[Â_S | w]` for a fixed wrench w. On a slice
//! plane they are bivariate polynomials of total degree ≤ 3, interpolated here exactly (up to
//! rounding) on a 4×4 tensor grid of Chebyshev nodes over the box.
//!
//! The facet function `m_{S,σ}` of the [module docs](super) is
//! `F_{S,σ} / (Π_{i∈S} L_i |C_S / Π_{i∈S} L_i|)` with
//! `F_{S,σ}(p) = Σ_{j∉S} (f_min,j σD_{S,j} + Δf_j max(0, σD_{S,j})) / L_j + min_{w∈W} σE_{S,w}`,
//! since `c_S·a_j = D_{S,j} / (|C_S| L_j)` and `c_S·w = E_{S,w} / |C_S|`: where S is independent
//! the two have the same sign, and where it is dependent `F_{S,σ} = 0`.
//!
//! **The bound.** Over a rectangle of the plane, each polynomial's range is enclosed by its
//! Taylor expansion at the centre (every term's magnitude at the corners, exact for a cubic),
//! widened by a rounding allowance ([`FACET_POLY_ROUNDING`] of the determinants' Hadamard
//! magnitude, plus the interpolant's dropped terms of degree > 3); `L_j`'s range is the exact
//! nearest and farthest distance from the effective anchor to the rectangle; the terms are
//! combined by interval arithmetic (`g(x) = f_min x + Δf max(0, x)` is increasing, the box's
//! `min(x lo, x hi)` concave and zero at 0). So:
//!
//! - **Feasible throughout** when every `F_{S,σ}` of every subset that is not dependent on the
//!   whole plane is > 0 on the rectangle: then every S is independent there (a dependent S has
//!   F = 0), every facet function is positive, and M > 0.
//! - **Infeasible throughout** when one `F_{S,σ}` is < 0 on the rectangle: then S is independent
//!   there and its facet function, hence M (the least), is negative.
//! - Otherwise unknown (the caller cuts the cell). A facet proved positive throughout a
//!   rectangle is positive throughout every part of it, so a part is decided by its whole's
//!   open facets alone ([`FacetPolys::open_facets`]).
//!
//! **Caveats.** Rigorous up to the stated rounding allowance; a subset whose cross product
//! vanishes at every node (within the allowance) is taken as dependent everywhere, as the
//! margin takes subsets below [`FACET_RANK_FRACTION`](super::FACET_RANK_FRACTION).

use super::Required;
use crate::kinematics::Frame;
use crate::minors::combinations;
use crate::poly::{chebyshev_nodes, det_in_place, inverse_vandermonde, Poly2};
use crate::robot::RobotKind;

/// The rounding allowance of an interpolated determinant, a fraction of its Hadamard magnitude
/// (the product of its columns' norms) over the nodes: a determinant of n ≤ 6 columns by
/// elimination with partial pivoting rounds by some n·1e-16 of that, and the interpolation's
/// Lebesgue constant on the 4×4 Chebyshev grid is below 4 per axis, some 1e-14 in all; 1e-12
/// leaves a factor 100. Not larger: the allowance is global, and in a box far larger than the
/// robot the magnitude far away dwarfs the determinants near it.
pub const FACET_POLY_ROUNDING: f64 = 1e-12;

/// The most cables [`FacetPolys::rectangle`] takes (more are never proved).
const MAX_CABLES: usize = 64;

/// A polynomial with its rounding allowance.
#[derive(Debug, Clone, Copy)]
struct Bounded {
    p: Poly2,
    slack: f64,
}

impl Bounded {
    /// An enclosure of the values over the normalized rectangle `centre ± half`.
    #[inline]
    fn range(&self, c: [f64; 2], h: [f64; 2]) -> [f64; 2] {
        let k = &self.p.c;
        let f = self.p.eval(c[0], c[1]);
        let j = self.p.jet(c[0], c[1]);
        let (hu, hv) = (h[0], h[1]);
        // The cubic's Taylor expansion at the centre: first, second and third order terms.
        let r = j.fu.abs() * hu
            + j.fv.abs() * hv
            + 0.5 * (j.fuu.abs() * hu * hu + j.fvv.abs() * hv * hv)
            + j.fuv.abs() * hu * hv
            + k[6].abs() * hu * hu * hu
            + k[7].abs() * hu * hu * hv
            + k[8].abs() * hu * hv * hv
            + k[9].abs() * hv * hv * hv;
        // Outward for the expansion's own rounding.
        let r = r * (1.0 + 1e-12) + self.slack + f.abs() * 1e-15;
        [f - r, f + r]
    }
}

/// One (n−1)-subset's polynomials.
#[derive(Debug, Clone)]
struct Subset {
    /// `D_{S,j}` for every cable j outside S.
    others: Vec<(usize, Bounded)>,
    /// `C_S`'s components, where the required set has a box (else empty).
    cross: Vec<Bounded>,
    /// `E_{S,w}` for every listed wrench plus the payload's weight.
    points: Vec<Bounded>,
}

/// What [`FacetPolys::open_facets`] is asked for.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Goal<'a> {
    /// Every open facet (to prove a rectangle feasible, or to hand the list to its parts).
    Open,
    /// One facet proved negative (to prove a rectangle infeasible), the facets `hint` names
    /// tried first.
    Outside {
        /// Facet codes to try first.
        hint: &'a [u32],
    },
}

/// The facet functions of one slice as polynomials, for [`FacetPolys::open_facets`].
#[derive(Debug, Clone)]
pub(crate) struct FacetPolys {
    free: [usize; 2],
    fixed: usize,
    value: f64,
    centre: [f64; 2],
    half: [f64; 2],
    /// Effective anchors `a_j − R b_j`.
    anchors: Vec<[f64; 3]>,
    /// Lengths measured in the xy plane (planar kinds).
    plane_length: bool,
    limits: Vec<[f64; 2]>,
    range: Vec<[f64; 2]>,
    /// Indexed like [`Facets::subsets`](super::Facets::subsets); `None`: dependent everywhere.
    subsets: Vec<Option<Subset>>,
}

impl FacetPolys {
    /// The polynomials over the box `b` (`[[x0, x1], [y0, y1]]` in the free axes `free`, the
    /// axis `fixed` at `value`).
    pub(crate) fn new(
        frame: &Frame,
        req: &Required,
        free: [usize; 2],
        fixed: usize,
        value: f64,
        b: [[f64; 2]; 2],
    ) -> FacetPolys {
        let n = frame.dof();
        let m = frame.cables();
        let centre = [(b[0][0] + b[0][1]) / 2.0, (b[1][0] + b[1][1]) / 2.0];
        let half = [
            ((b[0][1] - b[0][0]) / 2.0).max(f64::MIN_POSITIVE),
            ((b[1][1] - b[1][0]) / 2.0).max(f64::MIN_POSITIVE),
        ];
        let nodes = chebyshev_nodes();
        let inv = inverse_vandermonde(nodes);
        // Scaled columns at the 16 nodes (row b, column a: u = nodes[a], v = nodes[b]).
        let mut cols = vec![[0.0f64; 6]; 16 * m];
        let mut norms = vec![0.0f64; 16 * m];
        for bi in 0..4 {
            for ai in 0..4 {
                let mut p = [0.0; 3];
                p[free[0]] = centre[0] + half[0] * nodes[ai];
                p[free[1]] = centre[1] + half[1] * nodes[bi];
                p[fixed] = value;
                for j in 0..m {
                    let c = &mut cols[(bi * 4 + ai) * m + j];
                    frame.scaled_column(j, &p, &mut c[..n]);
                    norms[(bi * 4 + ai) * m + j] = c[..n].iter().map(|x| x * x).sum::<f64>().sqrt();
                }
            }
        }
        let wrenches: Vec<Vec<f64>> = req
            .points
            .iter()
            .map(|w| w.iter().zip(&req.weight).map(|(a, g)| a + g).collect())
            .collect();
        let has_box = req.range.iter().any(|r| r[0] != 0.0 || r[1] != 0.0);
        let fit = |values: &[f64; 16], magnitude: f64| -> Bounded {
            let mut t = [[0.0f64; 4]; 4];
            for (i, row) in t.iter_mut().enumerate() {
                for (j, tij) in row.iter_mut().enumerate() {
                    let mut s = 0.0;
                    for bi in 0..4 {
                        for ai in 0..4 {
                            s += inv[i][ai] * inv[j][bi] * values[bi * 4 + ai];
                        }
                    }
                    *tij = s;
                }
            }
            let dropped: f64 = (0..4)
                .flat_map(|i| (0..4).map(move |j| (i, j)))
                .filter(|(i, j)| i + j > 3)
                .map(|(i, j)| t[i][j].abs())
                .sum();
            Bounded {
                p: Poly2::from_dense(&t),
                slack: dropped + FACET_POLY_ROUNDING * magnitude,
            }
        };
        let subsets = combinations(m, n - 1)
            .into_iter()
            .map(|s| {
                // C_S at every node, and the Hadamard magnitude of S's columns.
                let mut cross = [[0.0f64; 6]; 16];
                let mut hadamard = 0.0f64;
                for (node, cr) in cross.iter_mut().enumerate() {
                    let mut h = 1.0;
                    for &i in &s {
                        h *= norms[node * m + i];
                    }
                    hadamard = hadamard.max(h);
                    for (k, ck) in cr.iter_mut().enumerate().take(n) {
                        let mut a = [[0.0f64; 6]; 6];
                        for (c, &i) in s.iter().enumerate() {
                            for r in 0..n {
                                a[r][c] = cols[node * m + i][r];
                            }
                        }
                        a[k][n - 1] = 1.0;
                        *ck = det_in_place(&mut a, n);
                    }
                }
                if cross.iter().all(|c| {
                    c[..n].iter().map(|x| x.abs()).sum::<f64>() <= FACET_POLY_ROUNDING * hadamard
                }) {
                    return None;
                }
                let dot = |node: usize, x: &[f64]| -> f64 {
                    cross[node][..n].iter().zip(x).map(|(a, b)| a * b).sum()
                };
                let others = (0..m)
                    .filter(|j| !s.contains(j))
                    .map(|j| {
                        let mut v = [0.0; 16];
                        let mut mag = 0.0f64;
                        for (node, vn) in v.iter_mut().enumerate() {
                            *vn = dot(node, &cols[node * m + j][..n]);
                            mag = mag.max(norms[node * m + j]);
                        }
                        (j, fit(&v, hadamard * mag))
                    })
                    .collect();
                let unit = |x: &[f64]| x.iter().map(|a| a * a).sum::<f64>().sqrt();
                let points = wrenches
                    .iter()
                    .map(|w| {
                        let v: [f64; 16] = std::array::from_fn(|node| dot(node, w));
                        fit(&v, hadamard * unit(w))
                    })
                    .collect();
                let cross = if has_box {
                    (0..n)
                        .map(|k| {
                            let v: [f64; 16] = std::array::from_fn(|node| cross[node][k]);
                            fit(&v, hadamard)
                        })
                        .collect()
                } else {
                    Vec::new()
                };
                Some(Subset {
                    others,
                    cross,
                    points,
                })
            })
            .collect();
        FacetPolys {
            free,
            fixed,
            value,
            centre,
            half,
            anchors: frame.effective_anchors(),
            plane_length: matches!(frame.kind(), RobotKind::Planar | RobotKind::PointPlanar),
            limits: req.limits.clone(),
            range: req.range.clone(),
            subsets,
        }
    }

    /// The rectangle `r` in normalized coordinates (centre, half sides) and `1 / L_j`'s range
    /// over it per cable; `None` where a cable can reach zero length in it (or too many cables).
    #[allow(clippy::type_complexity)]
    fn rectangle(&self, r: [[f64; 2]; 2]) -> Option<([f64; 2], [f64; 2], [[f64; 2]; MAX_CABLES])> {
        let c = [
            ((r[0][0] + r[1][0]) / 2.0 - self.centre[0]) / self.half[0],
            ((r[0][1] + r[1][1]) / 2.0 - self.centre[1]) / self.half[1],
        ];
        let h = [
            (r[1][0] - r[0][0]).abs() / 2.0 / self.half[0] * (1.0 + 1e-12),
            (r[1][1] - r[0][1]).abs() / 2.0 / self.half[1] * (1.0 + 1e-12),
        ];
        let mut inv_len = [[0.0f64; 2]; MAX_CABLES];
        if self.anchors.len() > MAX_CABLES {
            return None;
        }
        for (g, il) in self.anchors.iter().zip(inv_len.iter_mut()) {
            let (gx, gy) = (g[self.free[0]], g[self.free[1]]);
            let perp = if self.plane_length {
                0.0
            } else {
                g[self.fixed] - self.value
            };
            let near = |lo: f64, hi: f64, x: f64| (lo - x).max(x - hi).max(0.0);
            let far = |lo: f64, hi: f64, x: f64| (x - lo).abs().max((x - hi).abs());
            let dmin = near(r[0][0], r[1][0], gx).hypot(near(r[0][1], r[1][1], gy));
            let dmax = far(r[0][0], r[1][0], gx).hypot(far(r[0][1], r[1][1], gy));
            let lmin = dmin.hypot(perp) * (1.0 - 1e-12);
            let lmax = dmax.hypot(perp) * (1.0 + 1e-12);
            if !(lmin > 0.0) {
                return None;
            }
            *il = [1.0 / lmax, 1.0 / lmin];
        }
        Some((c, h, inv_len))
    }

    /// The facet functions not proved positive throughout the rectangle `r`, as codes
    /// `2 k + (σ < 0)` (k the subset's index), among `among` (every facet when `None`), and
    /// whether one of them is proved negative throughout it. `None` when no bound holds (a cable
    /// can reach zero length in it). A facet positive throughout a rectangle is positive
    /// throughout every part of it, so a part's proof needs only its whole's open facets: empty
    /// proves it feasible, one negative proves it infeasible.
    ///
    /// To prove a rectangle infeasible one negative facet is enough: given `Outside { hint }`
    /// the facets `hint` names (say, those binding at its corners) are tried first, and the
    /// first proved negative is returned alone; the list is then not the open facets and must
    /// not be handed to the parts.
    pub(crate) fn open_facets(
        &self,
        r: [[f64; 2]; 2],
        among: Option<&[u32]>,
        goal: Goal<'_>,
    ) -> Option<(Vec<u32>, bool)> {
        let (c, h, inv_len) = self.rectangle(r)?;
        let inv_len = &inv_len[..self.anchors.len()];
        let stop = match goal {
            Goal::Open => false,
            Goal::Outside { hint } => {
                for (i, &code) in hint.iter().enumerate() {
                    let k = (code / 2) as usize;
                    if hint[..i].contains(&code) {
                        continue;
                    }
                    let Some(Some(s)) = self.subsets.get(k) else {
                        continue;
                    };
                    if self.ranges(s, c, h, inv_len)[(code % 2) as usize][1] < 0.0 {
                        return Some((vec![code], true));
                    }
                }
                true
            }
        };
        let mut open = Vec::new();
        let mut negative = None;
        let mut visit = |k: usize, want: [bool; 2]| -> bool {
            let Some(Some(s)) = self.subsets.get(k) else {
                return false;
            };
            let f = self.ranges(s, c, h, inv_len);
            for (side, fr) in f.iter().enumerate() {
                if want[side] && !(fr[0] > 0.0) {
                    let code = 2 * k as u32 + side as u32;
                    open.push(code);
                    if fr[1] < 0.0 {
                        negative = negative.or(Some(code));
                    }
                }
            }
            stop && negative.is_some()
        };
        match among {
            None => {
                for k in 0..self.subsets.len() {
                    if visit(k, [true, true]) {
                        break;
                    }
                }
            }
            Some(codes) => {
                // Codes come sorted, both sides of a subset together.
                let mut i = 0;
                while i < codes.len() {
                    let k = (codes[i] / 2) as usize;
                    let mut want = [false; 2];
                    while i < codes.len() && (codes[i] / 2) as usize == k {
                        want[(codes[i] % 2) as usize] = true;
                        i += 1;
                    }
                    if visit(k, want) {
                        break;
                    }
                }
            }
        }
        match negative {
            Some(code) if stop => Some((vec![code], true)),
            _ => Some((open, negative.is_some())),
        }
    }

    /// Enclosures of `F_{S,+}` and `F_{S,−}` over the normalized rectangle `c ± h`, each
    /// polynomial's range computed once for both sides.
    fn ranges(&self, s: &Subset, c: [f64; 2], h: [f64; 2], inv_len: &[[f64; 2]]) -> [[f64; 2]; 2] {
        // [lo, hi] of F_{S,+} and of F_{S,−}.
        let mut f = [[0.0f64; 2]; 2];
        for (j, d) in &s.others {
            let [a, b] = d.range(c, h);
            let [fmin, fmax] = self.limits[*j];
            let g = |x: f64| fmin * x + (fmax - fmin) * x.max(0.0);
            let [il, ih] = inv_len[*j];
            // g(σD) / L over the rectangle: g increasing, L positive.
            for (fs, (lo, hi)) in f.iter_mut().zip([(a, b), (-b, -a)]) {
                let (gl, gh) = (g(lo), g(hi));
                fs[0] += if gl < 0.0 { gl * ih } else { gl * il };
                fs[1] += if gh < 0.0 { gh * il } else { gh * ih };
            }
        }
        // min over the listed wrenches (plus the weight) of σE.
        let mut e = [[f64::INFINITY; 2]; 2];
        for p in &s.points {
            let [a, b] = p.range(c, h);
            for (es, (lo, hi)) in e.iter_mut().zip([(a, b), (-b, -a)]) {
                es[0] = es[0].min(lo);
                es[1] = es[1].min(hi);
            }
        }
        for (fs, es) in f.iter_mut().zip(e) {
            fs[0] += es[0];
            fs[1] += es[1];
        }
        // The box: Σ_k min(σC_k lo_k, σC_k hi_k), concave in C_k.
        for (k, x) in s.cross.iter().enumerate() {
            let [rlo, rhi] = self.range[k];
            if rlo == 0.0 && rhi == 0.0 {
                continue;
            }
            let [a, b] = x.range(c, h);
            // Concave with w(0) = 0: the least value at an end, the greatest at an end or at 0.
            let w = |x: f64| (x * rlo).min(x * rhi);
            for (fs, (lo, hi)) in f.iter_mut().zip([(a, b), (-b, -a)]) {
                let (wl, wh) = (w(lo), w(hi));
                fs[0] += wl.min(wh);
                fs[1] += if lo <= 0.0 && hi >= 0.0 {
                    wl.max(wh).max(0.0)
                } else {
                    wl.max(wh)
                };
            }
        }
        // The sums' own rounding, outward.
        f.map(|[lo, hi]| {
            let pad = (lo.abs() + hi.abs()) * 1e-14;
            [lo - pad, hi + pad]
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::feasible::{lp_feasible, unit_matrix_into, FacetId, Facets, FeasibleSpec};
    use crate::poly::test_uniform;
    use crate::robot::{builtin, Robot};

    /// The margin at a plane point, by the facet enumeration (not the polynomials).
    fn margin(frame: &Frame, facets: &Facets, req: &Required, p: [f64; 3]) -> f64 {
        let mut a = vec![0.0; frame.dof() * frame.cables()];
        assert!(unit_matrix_into(frame, &p, &mut a));
        facets.margin_value(&a, req)
    }

    fn cases() -> Vec<(Robot, FeasibleSpec, [[f64; 2]; 2], f64)> {
        let kntu = builtin("kntu8").unwrap();
        let planar = builtin("kntu-planar").unwrap();
        let spec =
            |lo: f64, hi: f64, payload: Option<f64>, bx: Option<Vec<[f64; 2]>>| FeasibleSpec {
                force_min: Some(lo),
                force_max: Some(hi),
                payload,
                wrench_box: bx,
                ..FeasibleSpec::default()
            };
        vec![
            (
                kntu.clone(),
                spec(10.0, 500.0, Some(10.0), None),
                [[-0.5, 0.5], [-0.5, 0.5]],
                -0.05,
            ),
            (
                kntu,
                spec(
                    5.0,
                    300.0,
                    None,
                    // Ranges on one side of zero too (the box term's other branches).
                    Some(vec![
                        [2.0, 6.0],
                        [-5.0, 5.0],
                        [-8.0, -3.0],
                        [-1.0, 1.0],
                        [0.0, 0.0],
                        [0.0, 0.0],
                    ]),
                ),
                [[-0.5, 0.5], [-0.5, 0.5]],
                0.1,
            ),
            (
                planar,
                spec(
                    1.0,
                    100.0,
                    None,
                    Some(vec![[1.0, 4.0], [-5.0, 5.0], [0.0, 0.0]]),
                ),
                [[-1.0, 1.0], [-1.0, 1.0]],
                0.0,
            ),
        ]
    }

    /// Whatever a rectangle is proved to be, every pose sampled in it is: by the facet
    /// enumeration's margin everywhere, and by the tension LP at some.
    #[test]
    fn proved_rectangles_are_uniform_by_the_margin_and_the_lp() {
        let mut u = test_uniform(0x5EED_CE27);
        let mut uni = |lo: f64, hi: f64| lo + (hi - lo) * u();
        let (mut inside, mut outside) = (0, 0);
        for (robot, spec, b, z) in cases() {
            let frame = Frame::new(&robot, [0.0; 3]);
            let req = Required::new(&robot, [0.0; 3], &spec).unwrap();
            let facets = Facets::new(robot.cable_count(), robot.dof());
            let (free, fixed) = ([0, 1], 2);
            let polys = FacetPolys::new(&frame, &req, free, fixed, z, b);
            let at = |q: [f64; 2]| {
                let mut p = [0.0; 3];
                p[free[0]] = q[0];
                p[free[1]] = q[1];
                p[fixed] = z;
                p
            };
            for _ in 0..400 {
                let x = uni(b[0][0], b[0][1]);
                let y = uni(b[1][0], b[1][1]);
                let w = uni(0.0, 0.25) * (b[0][1] - b[0][0]);
                let h = uni(0.0, 0.25) * (b[1][1] - b[1][0]);
                let r = [[x, y], [(x + w).min(b[0][1]), (y + h).min(b[1][1])]];
                let Some((open, negative)) = polys.open_facets(r, None, Goal::Open) else {
                    continue;
                };
                // A part of the rectangle needs only its open facets, and gets the same verdict.
                let part = [r[0], [(r[0][0] + r[1][0]) / 2.0, (r[0][1] + r[1][1]) / 2.0]];
                let (open2, negative2) = polys.open_facets(part, Some(&open), Goal::Open).unwrap();
                assert!(!open.is_empty() || open2.is_empty());
                assert!(!negative || negative2);
                // Asked for one negative facet, hinted or not, it finds one exactly when there
                // is one, and returns it alone (or, when there is none, every open facet).
                let hint: Vec<u32> = open.iter().rev().take(3).copied().collect();
                for hint in [&hint[..], &[]] {
                    let (one, neg) = polys.open_facets(r, None, Goal::Outside { hint }).unwrap();
                    assert_eq!(neg, negative, "{}: {r:?}", robot.name);
                    if neg {
                        assert_eq!(one.len(), 1);
                        let (all, _) = polys.open_facets(r, Some(&one), Goal::Open).unwrap();
                        assert_eq!(all, one);
                    } else {
                        assert_eq!(one, open);
                    }
                }
                for want in [true, false] {
                    if (want && !open.is_empty()) || (!want && !negative) {
                        continue;
                    }
                    if want {
                        inside += 1;
                    } else {
                        outside += 1;
                    }
                    for k in 0..20 {
                        let q = [uni(r[0][0], r[1][0]), uni(r[0][1], r[1][1])];
                        let m = margin(&frame, &facets, &req, at(q));
                        assert!(
                            (m > 0.0) == want,
                            "{}: {r:?} proved {want}, M({q:?}) = {m}",
                            robot.name
                        );
                        if k == 0 {
                            let a = frame.structure_matrix(&at(q)).unwrap();
                            assert_eq!(
                                lp_feasible(&a, &req).unwrap(),
                                want,
                                "{}: {q:?}",
                                robot.name
                            );
                        }
                    }
                }
            }
        }
        // The bound decides most such rectangles: it is not vacuous.
        assert!(
            inside > 100 && outside > 100,
            "inside {inside}, outside {outside}"
        );
    }

    /// A rectangle shrunk to a point gives F's value there: its sign is the facet function's.
    #[test]
    fn the_polynomials_have_the_facet_functions_signs() {
        let mut u = test_uniform(0xF0_CE75);
        let mut uni = |lo: f64, hi: f64| lo + (hi - lo) * u();
        for (robot, spec, b, z) in cases() {
            let frame = Frame::new(&robot, [0.0; 3]);
            let req = Required::new(&robot, [0.0; 3], &spec).unwrap();
            let facets = Facets::new(robot.cable_count(), robot.dof());
            let polys = FacetPolys::new(&frame, &req, [0, 1], 2, z, b);
            let n = robot.dof();
            for _ in 0..50 {
                let q = [uni(b[0][0], b[0][1]), uni(b[1][0], b[1][1])];
                let p = [q[0], q[1], z];
                let mut a = vec![0.0; n * robot.cable_count()];
                assert!(unit_matrix_into(&frame, &p, &mut a));
                let c = [
                    (q[0] - polys.centre[0]) / polys.half[0],
                    (q[1] - polys.centre[1]) / polys.half[1],
                ];
                let inv_len: Vec<[f64; 2]> = polys
                    .anchors
                    .iter()
                    .map(|g| {
                        let l = ((g[0] - p[0]).powi(2)
                            + (g[1] - p[1]).powi(2)
                            + if polys.plane_length {
                                0.0
                            } else {
                                (g[2] - p[2]).powi(2)
                            })
                        .sqrt();
                        [1.0 / l, 1.0 / l]
                    })
                    .collect();
                for (k, s) in polys.subsets.iter().enumerate() {
                    let Some(s) = s else { continue };
                    let f = polys.ranges(s, c, [0.0, 0.0], &inv_len);
                    for (sign, fr) in [(1i8, f[0]), (-1, f[1])] {
                        let Some(m) = facets.facet_margin(
                            &a,
                            FacetId {
                                subset: k as u32,
                                sign,
                            },
                            &req,
                        ) else {
                            continue;
                        };
                        let scale = fr[1] - fr[0];
                        if m.abs() > 1e-6 * req.force_scale() && fr[0].abs() > scale {
                            assert_eq!(
                                m > 0.0,
                                fr[0] > 0.0,
                                "{}: subset {k} sign {sign} at {q:?}: m {m}, F {fr:?}",
                                robot.name
                            );
                        }
                    }
                }
            }
        }
    }
}
