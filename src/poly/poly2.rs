//! Bivariate polynomials of total degree ≤ 3 with their jets (value, gradient, Hessian).

/// `sqrt(a² + b²)` without `hypot`'s overflow guard: our coordinates are of order one, and
/// `hypot` costs several times more in the tracing loop.
#[inline]
pub fn norm2(a: f64, b: f64) -> f64 {
    (a * a + b * b).sqrt()
}

/// -1, 0 or 1.
#[inline]
pub fn sign_of(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

/// Number of coefficients of a bivariate polynomial of total degree ≤ d.
pub const fn coefficient_count(d: usize) -> usize {
    (d + 1) * (d + 2) / 2
}

/// Exponents `(a, b)` of the monomials `u^a v^b`, total degree ≤ 3, in storage order.
pub const MONOMIALS: [(u8, u8); 10] = [
    (0, 0),
    (1, 0),
    (0, 1),
    (2, 0),
    (1, 1),
    (0, 2),
    (3, 0),
    (2, 1),
    (1, 2),
    (0, 3),
];

/// A bivariate polynomial of total degree ≤ 3 in normalized slice coordinates (u, v).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Poly2 {
    /// Coefficients in [`MONOMIALS`] order (unused ones zero).
    pub c: [f64; 10],
}

/// Gradient and Hessian of a [`Poly2`] at a point.
#[derive(Debug, Clone, Copy)]
pub struct Jet {
    /// ∂F/∂u.
    pub fu: f64,
    /// ∂F/∂v.
    pub fv: f64,
    /// ∂²F/∂u².
    pub fuu: f64,
    /// ∂²F/∂u∂v.
    pub fuv: f64,
    /// ∂²F/∂v².
    pub fvv: f64,
}

impl Jet {
    /// |∇F|.
    #[inline]
    pub fn grad_norm(&self) -> f64 {
        norm2(self.fu, self.fv)
    }

    /// Curvature of the level curve through the point.
    #[inline]
    pub fn curvature(&self) -> f64 {
        let g2 = self.fu * self.fu + self.fv * self.fv;
        if g2 == 0.0 {
            return f64::INFINITY;
        }
        let num = self.fvv * self.fu * self.fu - 2.0 * self.fuv * self.fu * self.fv
            + self.fuu * self.fv * self.fv;
        num.abs() / (g2 * g2.sqrt())
    }
}

impl Poly2 {
    /// F(u, v).
    #[inline]
    pub fn eval(&self, u: f64, v: f64) -> f64 {
        let c = &self.c;
        c[0] + u * (c[1] + u * (c[3] + u * c[6]) + v * (c[4] + v * c[8]))
            + v * (c[2] + v * (c[5] + v * c[9]) + u * u * c[7])
    }

    /// F and ∇F.
    #[inline]
    pub fn grad(&self, u: f64, v: f64) -> (f64, f64, f64) {
        let c = &self.c;
        let f = self.eval(u, v);
        let fu = c[1]
            + 2.0 * c[3] * u
            + c[4] * v
            + 3.0 * c[6] * u * u
            + 2.0 * c[7] * u * v
            + c[8] * v * v;
        let fv = c[2]
            + c[4] * u
            + 2.0 * c[5] * v
            + c[7] * u * u
            + 2.0 * c[8] * u * v
            + 3.0 * c[9] * v * v;
        (f, fu, fv)
    }

    /// Gradient and Hessian.
    #[inline]
    pub fn jet(&self, u: f64, v: f64) -> Jet {
        let c = &self.c;
        let (_, fu, fv) = self.grad(u, v);
        Jet {
            fu,
            fv,
            fuu: 2.0 * c[3] + 6.0 * c[6] * u + 2.0 * c[7] * v,
            fuv: c[4] + 2.0 * c[7] * u + 2.0 * c[8] * v,
            fvv: 2.0 * c[5] + 2.0 * c[8] * u + 6.0 * c[9] * v,
        }
    }

    /// The sum of the terms' magnitudes at (u, v): evaluating F there rounds by about
    /// `ε` times this.
    #[inline]
    pub fn eval_bound(&self, u: f64, v: f64) -> f64 {
        let (au, av) = (u.abs(), v.abs());
        MONOMIALS
            .iter()
            .zip(self.c.iter())
            .map(|(&(a, b), c)| c.abs() * au.powi(a as i32) * av.powi(b as i32))
            .sum()
    }

    /// The largest coefficient magnitude.
    pub fn max_coefficient(&self) -> f64 {
        self.c.iter().fold(0.0, |a, &b| a.max(b.abs()))
    }

    /// Highest total degree with a coefficient above `eps · max_coefficient`.
    pub fn degree(&self, eps: f64) -> usize {
        let t = eps * self.max_coefficient();
        MONOMIALS
            .iter()
            .zip(self.c.iter())
            .filter(|(_, c)| c.abs() > t)
            .map(|((a, b), _)| (*a + *b) as usize)
            .max()
            .unwrap_or(0)
    }

    /// The coefficients as a dense table: `t[a][b]` multiplies `u^a v^b`.
    pub fn dense(&self) -> [[f64; 4]; 4] {
        let mut t = [[0.0; 4]; 4];
        for (k, &(a, b)) in MONOMIALS.iter().enumerate() {
            t[a as usize][b as usize] = self.c[k];
        }
        t
    }

    /// The polynomial with the dense coefficients `t` (terms above total degree 3 dropped).
    pub fn from_dense(t: &[[f64; 4]; 4]) -> Poly2 {
        let mut c = [0.0; 10];
        for (k, &(a, b)) in MONOMIALS.iter().enumerate() {
            c[k] = t[a as usize][b as usize];
        }
        Poly2 { c }
    }

    /// Divides by the line `x_axis - at` (axis 0 = u, 1 = v) when the polynomial vanishes on it
    /// to within `eps` (every coefficient of the restriction to the line at most `eps`):
    /// `F = (x_axis - at)·Q`, returns `Q`. `None` when the line is not a factor.
    pub fn divide_line(&self, axis: usize, at: f64, eps: f64) -> Option<Poly2> {
        let scale = self.max_coefficient();
        if scale == 0.0 {
            return None;
        }
        // Work with t[i][j], i the power of the axis variable, j of the other.
        let d = self.dense();
        let mut t = [[0.0; 4]; 4];
        for (a, row) in d.iter().enumerate() {
            for (b, &x) in row.iter().enumerate() {
                if axis == 0 {
                    t[a][b] = x;
                } else {
                    t[b][a] = x;
                }
            }
        }
        // Synthetic division in the axis variable, column by column of the other variable.
        let mut q = [[0.0; 4]; 4];
        for j in 0..4 {
            let mut carry = 0.0;
            for i in (1..4).rev() {
                carry = t[i][j] + at * carry;
                q[i - 1][j] = carry;
            }
            let remainder = t[0][j] + at * carry;
            if !(remainder.abs() <= eps) {
                return None;
            }
        }
        let mut out = [[0.0; 4]; 4];
        for (i, row) in q.iter().enumerate() {
            for (j, &x) in row.iter().enumerate() {
                if axis == 0 {
                    out[i][j] = x;
                } else {
                    out[j][i] = x;
                }
            }
        }
        Some(Poly2::from_dense(&out))
    }

    /// The restriction to the line `p + s·d` as a cubic in s: coefficients `[c0, c1, c2, c3]`.
    pub fn on_line(&self, p: [f64; 2], d: [f64; 2]) -> [f64; 4] {
        // Exact for degree ≤ 3: evaluate at 4 points and interpolate (Newton form on -1,0,1,2).
        let f = |s: f64| self.eval(p[0] + s * d[0], p[1] + s * d[1]);
        let (fm, f0, f1, f2) = (f(-1.0), f(0.0), f(1.0), f(2.0));
        // Solve the Vandermonde system for nodes -1, 0, 1, 2.
        let c0 = f0;
        let c2 = (fm + f1) / 2.0 - f0;
        // f1 - fm = 2 c1 + 2 c3 ; f2 = c0 + 2c1 + 4c2 + 8c3
        let a = (f1 - fm) / 2.0; // c1 + c3
        let b = (f2 - c0 - 4.0 * c2) / 2.0; // c1 + 4 c3
        let c3 = (b - a) / 3.0;
        let c1 = a - c3;
        [c0, c1, c2, c3]
    }

    /// Coefficients of F as a polynomial in u whose coefficients are cubics in v:
    /// `F = Σ_a P_a(v) u^a`, `P_a` given as `[v^0, v^1, v^2, v^3]`.
    pub fn in_u(&self) -> [[f64; 4]; 4] {
        let mut out = [[0.0; 4]; 4];
        for (k, &(a, b)) in MONOMIALS.iter().enumerate() {
            out[a as usize][b as usize] += self.c[k];
        }
        out
    }
}
