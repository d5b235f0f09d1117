//! Trivariate polynomials of total degree ≤ 3 (the minors over a box of positions), recovered by
//! interpolation on a 4×4×4 Chebyshev grid, and their restrictions to segments.

/// Exponents `(a, b, c)` of the monomials `u^a v^b w^c`, total degree ≤ 3, in storage order.
pub const MONOMIALS3: [(u8, u8, u8); 20] = {
    let mut out = [(0u8, 0u8, 0u8); 20];
    let mut n = 0;
    let mut d = 0;
    while d <= 3 {
        let mut a = d;
        loop {
            let mut b = d - a;
            loop {
                let c = d - a - b;
                out[n] = (a as u8, b as u8, c as u8);
                n += 1;
                if b == 0 {
                    break;
                }
                b -= 1;
            }
            if a == 0 {
                break;
            }
            a -= 1;
        }
        d += 1;
    }
    out
};

/// The 1-D interpolation nodes: the Chebyshev points of the first kind for degree 3.
pub fn chebyshev_nodes() -> [f64; 4] {
    [0, 1, 2, 3].map(|i| ((2 * i + 1) as f64 * std::f64::consts::PI / 8.0).cos())
}

/// The inverse of the 4×4 Vandermonde matrix `V[r][k] = x_r^k` of `nodes`: row k gives the
/// coefficient of `x^k` as a combination of the four values.
pub fn inverse_vandermonde(nodes: [f64; 4]) -> [[f64; 4]; 4] {
    // Lagrange basis polynomials, expanded: L_r(x) = Π_{s≠r} (x - x_s) / (x_r - x_s).
    let mut inv = [[0.0; 4]; 4];
    for r in 0..4 {
        let mut poly = [1.0, 0.0, 0.0, 0.0];
        let mut denom = 1.0;
        let mut deg = 0;
        for (s, &xs) in nodes.iter().enumerate() {
            if s == r {
                continue;
            }
            // poly *= (x - xs)
            let mut next = [0.0; 4];
            for k in 0..=deg {
                next[k + 1] += poly[k];
                next[k] -= xs * poly[k];
            }
            poly = next;
            deg += 1;
            denom *= nodes[r] - xs;
        }
        for k in 0..4 {
            inv[k][r] = poly[k] / denom;
        }
    }
    inv
}

/// A trivariate polynomial of total degree ≤ 3 in normalized coordinates (u, v, w).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Poly3 {
    /// Coefficients in [`MONOMIALS3`] order.
    pub c: [f64; 20],
}

impl Poly3 {
    /// The polynomial through the values `f[i][j][k]` at the Chebyshev grid points
    /// `(x_i, x_j, x_k)` ([`chebyshev_nodes`]); terms of total degree above 3 (zero for a minor,
    /// up to rounding) are dropped.
    pub fn interpolate(f: &[[[f64; 4]; 4]; 4]) -> Poly3 {
        let inv = inverse_vandermonde(chebyshev_nodes());
        let mut c = [0.0; 20];
        for (n, &(a, b, cc)) in MONOMIALS3.iter().enumerate() {
            let (a, b, cc) = (a as usize, b as usize, cc as usize);
            let mut s = 0.0;
            for (i, fi) in f.iter().enumerate() {
                for (j, fij) in fi.iter().enumerate() {
                    for (k, &v) in fij.iter().enumerate() {
                        s += inv[a][i] * inv[b][j] * inv[cc][k] * v;
                    }
                }
            }
            c[n] = s;
        }
        Poly3 { c }
    }

    /// F(q).
    #[inline]
    pub fn eval(&self, q: [f64; 3]) -> f64 {
        // The terms of MONOMIALS3 in its order, summed as before (unrolled: this is the
        // mesher's innermost call).
        let [x, y, z] = powers(q);
        let c = &self.c;
        [
            c[0] * x[0] * y[0] * z[0],
            c[1] * x[1] * y[0] * z[0],
            c[2] * x[0] * y[1] * z[0],
            c[3] * x[0] * y[0] * z[1],
            c[4] * x[2] * y[0] * z[0],
            c[5] * x[1] * y[1] * z[0],
            c[6] * x[1] * y[0] * z[1],
            c[7] * x[0] * y[2] * z[0],
            c[8] * x[0] * y[1] * z[1],
            c[9] * x[0] * y[0] * z[2],
            c[10] * x[3] * y[0] * z[0],
            c[11] * x[2] * y[1] * z[0],
            c[12] * x[2] * y[0] * z[1],
            c[13] * x[1] * y[2] * z[0],
            c[14] * x[1] * y[1] * z[1],
            c[15] * x[1] * y[0] * z[2],
            c[16] * x[0] * y[3] * z[0],
            c[17] * x[0] * y[2] * z[1],
            c[18] * x[0] * y[1] * z[2],
            c[19] * x[0] * y[0] * z[3],
        ]
        .into_iter()
        .sum()
    }

    /// F(q) and ∇F(q).
    #[inline]
    pub fn grad(&self, q: [f64; 3]) -> (f64, [f64; 3]) {
        let p = powers(q);
        let d = |x: &[f64; 4], e: u8| {
            if e == 0 {
                0.0
            } else {
                e as f64 * x[e as usize - 1]
            }
        };
        let (mut f, mut g) = (0.0, [0.0; 3]);
        for (&(a, b, c), &k) in MONOMIALS3.iter().zip(&self.c) {
            let (pa, pb, pc) = (p[0][a as usize], p[1][b as usize], p[2][c as usize]);
            f += k * pa * pb * pc;
            g[0] += k * d(&p[0], a) * pb * pc;
            g[1] += k * pa * d(&p[1], b) * pc;
            g[2] += k * pa * pb * d(&p[2], c);
        }
        (f, g)
    }

    /// The largest coefficient's magnitude.
    pub fn max_coefficient(&self) -> f64 {
        self.c.iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    /// The restriction to the segment `a + t (b − a)`, `t ∈ [0, 1]`: cubic coefficients in t,
    /// from the values at t = 0, 1/3, 2/3, 1 (exact up to rounding: the restriction is a cubic).
    pub fn on_segment(&self, a: [f64; 3], b: [f64; 3]) -> [f64; 4] {
        let at = |t: f64| self.eval([0, 1, 2].map(|k| a[k] + t * (b[k] - a[k])));
        let (f0, f1, f2, f3) = (at(0.0), at(1.0 / 3.0), at(2.0 / 3.0), at(1.0));
        // Inverse Vandermonde of the nodes 0, 1/3, 2/3, 1, exact in binary up to the last bit.
        [
            f0,
            (-11.0 * f0 + 18.0 * f1 - 9.0 * f2 + 2.0 * f3) / 2.0,
            (18.0 * f0 - 45.0 * f1 + 36.0 * f2 - 9.0 * f3) / 2.0,
            (-9.0 * f0 + 27.0 * f1 - 27.0 * f2 + 9.0 * f3) / 2.0,
        ]
    }
}

#[inline]
fn powers(q: [f64; 3]) -> [[f64; 4]; 3] {
    q.map(|x| [1.0, x, x * x, x * x * x])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unrolled_evaluation_has_the_table_s_bits() {
        let mut uniform = crate::poly::test_uniform(0x9e3779b97f4a7c15);
        let mut next = || uniform() * 4.0 - 2.0;
        for _ in 0..1000 {
            let p = Poly3 {
                c: std::array::from_fn(|_| next()),
            };
            let q = [next(), next(), next()];
            let pw = powers(q);
            let table: f64 = MONOMIALS3
                .iter()
                .zip(&p.c)
                .map(|(&(a, b, c), &k)| {
                    k * pw[0][a as usize] * pw[1][b as usize] * pw[2][c as usize]
                })
                .sum();
            assert_eq!(p.eval(q).to_bits(), table.to_bits());
        }
    }

    fn sample(f: impl Fn([f64; 3]) -> f64) -> [[[f64; 4]; 4]; 4] {
        let x = chebyshev_nodes();
        let mut v = [[[0.0; 4]; 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                for k in 0..4 {
                    v[i][j][k] = f([x[i], x[j], x[k]]);
                }
            }
        }
        v
    }

    #[test]
    fn monomials_are_the_twenty_of_degree_three() {
        let mut m: Vec<_> = MONOMIALS3.to_vec();
        assert!(m.iter().all(|&(a, b, c)| a + b + c <= 3));
        m.sort();
        m.dedup();
        assert_eq!(m.len(), 20);
    }

    #[test]
    fn interpolation_reproduces_a_cubic_and_its_gradient() {
        let f = |q: [f64; 3]| {
            1.5 - q[0] + 2.0 * q[1] * q[2] - 0.25 * q[0].powi(3) + q[0] * q[1] * q[2]
                - 3.0 * q[2] * q[2] * q[1]
        };
        let p = Poly3::interpolate(&sample(f));
        for q in [[0.3, -0.7, 0.1], [1.0, 1.0, 1.0], [-0.9, 0.2, 0.65]] {
            assert!((p.eval(q) - f(q)).abs() < 1e-13, "{q:?}");
        }
        let (_, g) = p.grad([0.3, -0.7, 0.1]);
        let (x, y, z) = (0.3, -0.7, 0.1);
        let want = [
            -1.0 - 0.75 * x * x + y * z,
            2.0 * z + x * z - 3.0 * z * z,
            2.0 * y + x * y - 6.0 * z * y,
        ];
        for k in 0..3 {
            assert!((g[k] - want[k]).abs() < 1e-12, "{g:?} {want:?}");
        }
    }

    #[test]
    fn restriction_to_a_segment_is_the_cubic_in_t() {
        let f = |q: [f64; 3]| q[0] * q[1] * q[2] - q[0] + 0.5;
        let p = Poly3::interpolate(&sample(f));
        let (a, b) = ([-1.0, 0.5, 0.2], [0.8, -0.3, 0.9]);
        let c = p.on_segment(a, b);
        for t in [0.0, 0.2, 0.77, 1.0] {
            let q = [0, 1, 2].map(|k| a[k] + t * (b[k] - a[k]));
            let v = c[0] + t * (c[1] + t * (c[2] + t * c[3]));
            assert!((v - f(q)).abs() < 1e-13);
        }
    }
}
