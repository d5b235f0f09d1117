//! Bernstein forms of the surfaces' cubics on simplices: the certificates every decision of the
//! mesher rests on.
//!
//! A cubic `f` on a simplex with vertices `V_i` is `Σ b_α B_α(λ)` in the barycentric coordinates λ;
//! its coefficients are the polar form (blossom) of `f` at the vertices, `b_{ijk} = P(V_i, V_j,
//! V_k)`, and `f` lies between the least and the greatest of them on the whole closed simplex.
//! So coefficients of one strict sign *prove* that `f` has no zero there. The polar form is the
//! symmetric trilinear form of the homogenized cubic ([`Tensor`]), evaluated directly from the
//! global polynomial for every simplex (no error accumulates through refinement).
//!
//! **Guaranteed**: with normalized coordinates in `[-1, 1]` (the box's), every computed
//! coefficient is within [`Tensor::error`] of the exact coefficient of the stored polynomial, so
//! [`Tensor::sign_on`] never certifies a sign the polynomial does not have, and a certified sign
//! agrees with the sign of [`crate::poly::Poly3::eval`] at every point of the simplex (the margin
//! is twice the bound). Directional derivatives and products of two quadratics carry their own
//! bounds. **Not guaranteed**: that a sign is certified where it holds (the bound is not tight
//! on large simplices; refinement tightens it quadratically).

use crate::poly::{Poly3, MONOMIALS3};

/// The sorted vertex triples `i ≤ j ≤ k` of a simplex with `n` vertices, in lexicographic
/// order (`M` of them: 20 for a tetrahedron, 10 for a triangle).
const fn sorted_triples<const M: usize>(n: usize) -> [[usize; 3]; M] {
    let mut out = [[0usize; 3]; M];
    let mut m = 0;
    let mut i = 0;
    while i < n {
        let mut j = i;
        while j < n {
            let mut k = j;
            while k < n {
                out[m] = [i, j, k];
                m += 1;
                k += 1;
            }
            j += 1;
        }
        i += 1;
    }
    out
}

/// The 20 sorted vertex triples `i ≤ j ≤ k` of a tetrahedron: the multisets indexing the cubic
/// Bernstein coefficients.
pub(super) const TRIPLES: [[usize; 3]; 20] = sorted_triples(4);

/// The 10 sorted vertex pairs `i ≤ j` of a tetrahedron (quadratic coefficients).
pub(super) const PAIRS: [[usize; 2]; 10] = {
    let mut out = [[0usize; 2]; 10];
    let mut n = 0;
    let mut i = 0;
    while i < 4 {
        let mut j = i;
        while j < 4 {
            out[n] = [i, j];
            n += 1;
            j += 1;
        }
        i += 1;
    }
    out
};

/// The 10 sorted vertex triples of a triangle (cubic coefficients on a face).
pub(super) const TRI_TRIPLES: [[usize; 3]; 10] = sorted_triples(3);

/// Rounding of one coefficient, in units of `ε · ‖T‖₁`: each is a sum of 64 products of tensor
/// entries with coordinates of magnitude ≤ 1 (about 70 roundings), doubled for safety.
const COEFF_ROUNDING: f64 = 128.0 * f64::EPSILON;

/// The symmetric trilinear form of a cubic in homogeneous coordinates `(x, y, z, w)`:
/// `f(q) = Σ T[a][b][c] X_a X_b X_c` with `X = (q, 1)`.
#[derive(Debug, Clone)]
pub(super) struct Tensor {
    t: [[[f64; 4]; 4]; 4],
    /// `‖T‖₁`, the bound of every polar value at points of the unit cube (and of `f` itself).
    l1: f64,
}

impl Tensor {
    /// The tensor of `p` (its monomials in [`MONOMIALS3`] order).
    pub(super) fn new(p: &Poly3) -> Tensor {
        let mut t = [[[0.0; 4]; 4]; 4];
        for (&(a, b, c), &coef) in MONOMIALS3.iter().zip(&p.c) {
            let mut slots = Vec::with_capacity(3);
            slots.extend(std::iter::repeat_n(0usize, a as usize));
            slots.extend(std::iter::repeat_n(1usize, b as usize));
            slots.extend(std::iter::repeat_n(2usize, c as usize));
            while slots.len() < 3 {
                slots.push(3);
            }
            let perms = [
                [0, 1, 2],
                [0, 2, 1],
                [1, 0, 2],
                [1, 2, 0],
                [2, 0, 1],
                [2, 1, 0],
            ];
            // Each of the 6 orderings of the three slots gets a sixth (repeated slots add up).
            for p in perms {
                t[slots[p[0]]][slots[p[1]]][slots[p[2]]] += coef / 6.0;
            }
        }
        let l1 = t.iter().flatten().flatten().map(|x| x.abs()).sum();
        Tensor { t, l1 }
    }

    /// The bound on the rounding of any coefficient from [`Tensor::cubic`] or
    /// [`Tensor::cubic_tri`] (and of [`Poly3::eval`] in the unit cube, which is smaller).
    pub(super) fn error(&self) -> f64 {
        COEFF_ROUNDING * self.l1
    }

    /// `M[b][c] = Σ_a T[a][b][c] X_a` for the homogeneous point `x`.
    #[inline]
    fn contract(&self, x: &[f64; 4]) -> [[f64; 4]; 4] {
        let mut m = [[0.0; 4]; 4];
        for (a, ta) in self.t.iter().enumerate() {
            let xa = x[a];
            if xa == 0.0 {
                continue;
            }
            for b in 0..4 {
                for c in 0..4 {
                    m[b][c] += ta[b][c] * xa;
                }
            }
        }
        m
    }

    /// The 20 Bernstein coefficients on the tetrahedron `v`, in [`TRIPLES`] order.
    pub(super) fn cubic(&self, v: &[[f64; 3]; 4]) -> [f64; 20] {
        let h = v.map(homogeneous);
        let m = h.map(|x| self.contract(&x));
        let mut w = [[0.0f64; 4]; 10];
        for (n, &[i, j]) in PAIRS.iter().enumerate() {
            for c in 0..4 {
                w[n][c] = (0..4).map(|b| m[i][b][c] * h[j][b]).sum();
            }
        }
        let mut out = [0.0; 20];
        for (n, &[i, j, k]) in TRIPLES.iter().enumerate() {
            let p = pair_index(i, j);
            out[n] = (0..4).map(|c| w[p][c] * h[k][c]).sum();
        }
        out
    }

    /// The 10 Bernstein coefficients on the triangle `v`, in [`TRI_TRIPLES`] order.
    pub(super) fn cubic_tri(&self, v: &[[f64; 3]; 3]) -> [f64; 10] {
        let h = v.map(homogeneous);
        let m = h.map(|x| self.contract(&x));
        let mut out = [0.0; 10];
        for (n, &[i, j, k]) in TRI_TRIPLES.iter().enumerate() {
            let mut s = 0.0;
            for b in 0..4 {
                for c in 0..4 {
                    s += m[i][b][c] * h[j][b] * h[k][c];
                }
            }
            out[n] = s;
        }
        out
    }

    /// The 4 Bernstein coefficients on the segment `a b`.
    pub(super) fn cubic_edge(&self, a: [f64; 3], b: [f64; 3]) -> [f64; 4] {
        let (ha, hb) = (homogeneous(a), homogeneous(b));
        let (ma, mb) = (self.contract(&ha), self.contract(&hb));
        let q = |m: &[[f64; 4]; 4], x: &[f64; 4], y: &[f64; 4]| {
            let mut s = 0.0;
            for b in 0..4 {
                for c in 0..4 {
                    s += m[b][c] * x[b] * y[c];
                }
            }
            s
        };
        [
            q(&ma, &ha, &ha),
            q(&ma, &ha, &hb),
            q(&mb, &ha, &hb),
            q(&mb, &hb, &hb),
        ]
    }

    /// The 10 Bernstein coefficients (in [`PAIRS`] order) on the tetrahedron `v` of the
    /// derivative along `d` (a vector), with their rounding bound.
    pub(super) fn derivative(&self, v: &[[f64; 3]; 4], d: [f64; 3]) -> ([f64; 10], f64) {
        let h = v.map(homogeneous);
        let md = self.contract(&[d[0], d[1], d[2], 0.0]);
        let mut out = [0.0; 10];
        for (n, &[i, j]) in PAIRS.iter().enumerate() {
            let mut s = 0.0;
            for b in 0..4 {
                for c in 0..4 {
                    s += md[b][c] * h[i][b] * h[j][c];
                }
            }
            out[n] = 3.0 * s;
        }
        let dmax = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        (out, 3.0 * COEFF_ROUNDING * self.l1 * dmax)
    }
}

#[inline]
fn homogeneous(p: [f64; 3]) -> [f64; 4] {
    [p[0], p[1], p[2], 1.0]
}

/// The index of the sorted pair `(i, j)`, `i ≤ j < 4`, in [`PAIRS`].
#[inline]
pub(super) fn pair_index(i: usize, j: usize) -> usize {
    let (i, j) = if i <= j { (i, j) } else { (j, i) };
    // Rows of 4, 3, 2, 1 entries.
    [0, 4, 7, 9][i] + (j - i)
}

/// The sign of a Bernstein polynomial on its whole simplex, when its coefficients prove one:
/// `1` when every coefficient exceeds `2 · err`, `-1` when every one is below `-2 · err`, `0`
/// when they do not decide.
#[inline]
pub(super) fn sign_of_coefficients(b: &[f64], err: f64) -> i8 {
    let m = 2.0 * err;
    if b.iter().all(|&x| x > m) {
        1
    } else if b.iter().all(|&x| x < -m) {
        -1
    } else {
        0
    }
}

/// The largest distance of a cubic's control net from the linear interpolation of its vertex
/// coefficients (`TRIPLES` order on a tetrahedron): the cubic differs from the linear function
/// through its vertex values by at most this on the simplex.
pub(super) fn flatness(b: &[f64; 20]) -> f64 {
    let vertex = [0, 10, 16, 19].map(|n| b[n]);
    TRIPLES
        .iter()
        .zip(b)
        .map(|(&[i, j, k], &x)| (x - (vertex[i] + vertex[j] + vertex[k]) / 3.0).abs())
        .fold(0.0, f64::max)
}

#[cfg(test)]
/// `n!/α!` for the multiplicities α of a sorted multiset.
fn multinomial(set: &[usize]) -> f64 {
    let mut f = (1..=set.len()).product::<usize>() as f64;
    let mut i = 0;
    while i < set.len() {
        let mut j = i;
        while j < set.len() && set[j] == set[i] {
            j += 1;
        }
        f /= (1..=(j - i)).product::<usize>() as f64;
        i = j;
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly(f: impl Fn([f64; 3]) -> f64) -> Poly3 {
        let x = crate::poly::chebyshev_nodes();
        let mut v = [[[0.0; 4]; 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                for k in 0..4 {
                    v[i][j][k] = f([x[i], x[j], x[k]]);
                }
            }
        }
        Poly3::interpolate(&v)
    }

    fn bernstein_eval(b: &[f64; 20], l: [f64; 4]) -> f64 {
        TRIPLES
            .iter()
            .zip(b)
            .map(|(&t, &c)| c * multinomial(&t) * t.iter().map(|&i| l[i]).product::<f64>())
            .sum()
    }

    const TET: [[f64; 3]; 4] = [
        [0.1, -0.2, 0.3],
        [0.7, -0.1, 0.2],
        [0.2, 0.6, 0.1],
        [0.3, 0.1, 0.9],
    ];

    fn at(l: [f64; 4]) -> [f64; 3] {
        [0, 1, 2].map(|k| (0..4).map(|i| l[i] * TET[i][k]).sum())
    }

    #[test]
    fn tetrahedron_coefficients_reproduce_the_cubic() {
        let f = |q: [f64; 3]| q[0] * q[1] * q[2] - 2.0 * q[0] * q[0] + 0.5 * q[2] - 0.3;
        let p = poly(f);
        let t = Tensor::new(&p);
        let b = t.cubic(&TET);
        for l in [
            [0.25, 0.25, 0.25, 0.25],
            [1.0, 0.0, 0.0, 0.0],
            [0.1, 0.2, 0.3, 0.4],
            [0.0, 0.5, 0.5, 0.0],
        ] {
            assert!((bernstein_eval(&b, l) - f(at(l))).abs() < 1e-13);
        }
        // The vertex coefficients are the values.
        assert!((b[0] - f(TET[0])).abs() < 1e-14 && (b[19] - f(TET[3])).abs() < 1e-14);
    }

    #[test]
    fn face_and_edge_coefficients_are_restrictions() {
        let f = |q: [f64; 3]| q[0] * q[0] * q[1] + q[2] * q[2] * q[2] - q[1];
        let t = Tensor::new(&poly(f));
        let full = t.cubic(&TET);
        let face = t.cubic_tri(&[TET[0], TET[1], TET[2]]);
        for (n, &[i, j, k]) in TRI_TRIPLES.iter().enumerate() {
            let m = TRIPLES.iter().position(|x| *x == [i, j, k]).unwrap();
            assert!((face[n] - full[m]).abs() < 1e-14);
        }
        let e = t.cubic_edge(TET[1], TET[3]);
        for (n, tr) in [[1, 1, 1], [1, 1, 3], [1, 3, 3], [3, 3, 3]]
            .iter()
            .enumerate()
        {
            let m = TRIPLES.iter().position(|x| x == tr).unwrap();
            assert!((e[n] - full[m]).abs() < 1e-14);
        }
    }

    #[test]
    fn derivative_coefficients_bound_the_derivative() {
        let f = |q: [f64; 3]| q[0] * q[1] * q[2] + q[0] * q[0] - q[1];
        let p = poly(f);
        let t = Tensor::new(&p);
        let d = [0.3, -0.5, 0.8];
        let (b, _) = t.derivative(&TET, d);
        // At a vertex the quadratic's coefficient is the derivative there.
        let (_, g) = p.grad(TET[2]);
        let want = g[0] * d[0] + g[1] * d[1] + g[2] * d[2];
        assert!((b[pair_index(2, 2)] - want).abs() < 1e-13);
    }

    #[test]
    fn certified_signs_hold_and_undecided_ones_are_honest() {
        // x - 0.05 changes sign in TET (x from 0.1 to 0.7? no: all x ≥ 0.1) → positive.
        let t = Tensor::new(&poly(|q| q[0] - 0.05));
        assert_eq!(sign_of_coefficients(&t.cubic(&TET), t.error()), 1);
        let t = Tensor::new(&poly(|q| q[0] - 0.5));
        assert_eq!(sign_of_coefficients(&t.cubic(&TET), t.error()), 0);
        let t = Tensor::new(&poly(|q| -q[2] * q[2] - 0.01));
        assert_eq!(sign_of_coefficients(&t.cubic(&TET), t.error()), -1);
    }

    #[test]
    fn linear_functions_are_flat() {
        let t = Tensor::new(&poly(|q| 2.0 * q[0] - q[1] + 0.3 * q[2] - 0.1));
        assert!(flatness(&t.cubic(&TET)) < 1e-14);
        let t = Tensor::new(&poly(|q| q[0] * q[0]));
        assert!(flatness(&t.cubic(&TET)) > 0.01);
    }
}
