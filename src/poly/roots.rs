//! Real roots of univariate polynomials in an interval.

use crate::tolerance::{LEADING_ZERO, ROOT_DUPLICATE};

/// Real roots of `Σ c[k] x^k` in `[a, b]`, sorted, double roots included (as the critical point
/// where |p| is within rounding of zero). Identically zero polynomials give no roots.
///
/// Polynomials of degree up to [`SMALL_DEGREE`] are solved on the stack (the mesher asks for
/// the roots of millions of cubics on edges, most with none: no allocation then); it is one
/// algorithm over either list, so the roots are bit for bit the same.
pub fn real_roots_in(c: &[f64], a: f64, b: f64) -> Vec<f64> {
    if c.len() <= SMALL_DEGREE + 1 {
        let mut out = Stack::default();
        if roots_into(c, a, b, &mut out) {
            return out.roots().to_vec();
        }
    }
    let mut out = Vec::new();
    roots_into(c, a, b, &mut out);
    out
}

/// The highest degree [`real_roots_in`] solves without the heap.
pub const SMALL_DEGREE: usize = 8;

/// Room for the roots of one call before duplicates go (never more than twice the critical
/// points and three more: at most 2 · SMALL_DEGREE + 1 at the top level, fewer below).
const STACK_ROOTS: usize = 4 * SMALL_DEGREE;

/// Where [`roots_into`] collects roots: a `Vec`, or a [`Stack`] of fixed room.
trait RootList: Default {
    /// Appends `x`; `false` when there is no room.
    fn push_root(&mut self, x: f64) -> bool;
    /// The roots so far.
    fn roots(&mut self) -> &mut [f64];
    /// Keeps the first `n`.
    fn keep(&mut self, n: usize);
}

impl RootList for Vec<f64> {
    fn push_root(&mut self, x: f64) -> bool {
        self.push(x);
        true
    }
    fn roots(&mut self) -> &mut [f64] {
        self
    }
    fn keep(&mut self, n: usize) {
        self.truncate(n);
    }
}

/// A fixed-capacity list of roots.
struct Stack {
    x: [f64; STACK_ROOTS],
    n: usize,
}

impl Default for Stack {
    fn default() -> Self {
        Stack {
            x: [0.0; STACK_ROOTS],
            n: 0,
        }
    }
}

impl RootList for Stack {
    #[inline]
    fn push_root(&mut self, x: f64) -> bool {
        if self.n == STACK_ROOTS {
            return false;
        }
        self.x[self.n] = x;
        self.n += 1;
        true
    }
    fn roots(&mut self) -> &mut [f64] {
        &mut self.x[..self.n]
    }
    fn keep(&mut self, n: usize) {
        self.n = n;
    }
}

/// The roots of [`real_roots_in`] into `out` (the critical points, recursively, into a list of
/// the same kind); `false` if `out` ran out of room (a [`Stack`]; never seen: the caller then
/// solves on the heap).
fn roots_into<L: RootList>(c: &[f64], a: f64, b: f64, out: &mut L) -> bool {
    let scale = c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if scale == 0.0 {
        return true;
    }
    let mut deg = c.len() - 1;
    while deg > 0 && c[deg].abs() <= LEADING_ZERO * scale {
        deg -= 1;
    }
    let c = &c[..=deg];
    let eval = |x: f64| c.iter().rev().fold(0.0, |acc, &k| acc * x + k);
    let bound = |x: f64| c.iter().rev().fold(0.0, |acc, &k| acc * x.abs() + k.abs());
    let near_zero = |x: f64| eval(x).abs() <= 64.0 * f64::EPSILON * bound(x);
    if deg == 0 {
        return true;
    }
    if deg == 1 {
        let r = -c[0] / c[1];
        if (a..=b).contains(&r) {
            return out.push_root(r);
        }
        // A root just outside by rounding (a line through a box corner): the end it rounds to.
        return match [a, b].into_iter().find(|&x| near_zero(x)) {
            Some(x) => out.push_root(x),
            None => true,
        };
    }
    // The derivative's coefficients (on the stack when they fit).
    let (mut small, large): ([f64; SMALL_DEGREE], Vec<f64>);
    let dc: &[f64] = if deg <= SMALL_DEGREE {
        small = [0.0; SMALL_DEGREE];
        for k in 1..=deg {
            small[k - 1] = k as f64 * c[k];
        }
        &small[..deg]
    } else {
        large = (1..=deg).map(|k| k as f64 * c[k]).collect();
        &large
    };
    let mut crit = L::default();
    if !roots_into(dc, a, b, &mut crit) {
        return false;
    }
    let crit = crit.roots();
    // Sign changes between consecutive points of a, the critical points inside, b.
    let mut ok = true;
    let mut x0 = a;
    for x1 in crit.iter().copied().filter(|&x| x > a && x < b).chain([b]) {
        let (f0, f1) = (eval(x0), eval(x1));
        if f0 == 0.0 {
            ok &= out.push_root(x0);
        } else if f0 * f1 < 0.0 {
            let mut conv = Converge;
            if let Ok(r) = roots::find_root_brent(x0, x1, eval, &mut conv) {
                ok &= out.push_root(r);
            }
        }
        x0 = x1;
    }
    // Roots at the interval's ends (box corners) within rounding: a sign test cannot see them.
    for x in [a, b] {
        if near_zero(x) {
            ok &= out.push_root(x);
        }
    }
    // Double roots: critical points where the value is within rounding of zero.
    for &x in crit.iter() {
        if near_zero(x) {
            ok &= out.push_root(x);
        }
    }
    if !ok {
        return false;
    }
    // Sorted in the total order (equal only when bit for bit equal, so any sort gives the same
    // list), then duplicates dropped against the last kept.
    let x = out.roots();
    x.sort_unstable_by(f64::total_cmp);
    let mut kept = 0;
    for i in 0..x.len() {
        let duplicate =
            kept > 0 && (x[i] - x[kept - 1]).abs() <= ROOT_DUPLICATE * (1.0 + x[kept - 1].abs());
        if !duplicate {
            x[kept] = x[i];
            kept += 1;
        }
    }
    out.keep(kept);
    true
}

struct Converge;

impl roots::Convergency<f64> for Converge {
    fn is_root_found(&mut self, y: f64) -> bool {
        y == 0.0
    }
    fn is_converged(&mut self, x1: f64, x2: f64) -> bool {
        (x1 - x2).abs() <= 2.0 * f64::EPSILON * x1.abs().max(x2.abs()) + f64::MIN_POSITIVE
    }
    fn is_iteration_limit_reached(&mut self, iter: usize) -> bool {
        iter >= 200
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stack and the heap give the same roots, bit for bit, on random polynomials of
    /// degree 1 to 8 built to be hard: double and near-double roots, roots at the interval's
    /// ends, leading coefficients at the zero threshold, the zero polynomial.
    #[test]
    fn the_stack_and_the_heap_find_the_same_roots() {
        let mut next = crate::poly::test_uniform(0x2545f4914f6cdd1du64);
        let mut found = 0;
        for case in 0..20_000 {
            // Roots chosen in [-1.5, 1.5] (some repeated, some at ±1), then the product.
            let deg = 1 + case % SMALL_DEGREE;
            let mut c = vec![1.0f64];
            let mut last = 0.0;
            for k in 0..deg {
                let r = match case / SMALL_DEGREE % 4 {
                    0 if k > 0 => last,
                    1 if k == 0 => 1.0,
                    _ => 3.0 * next() - 1.5,
                };
                last = r;
                let mut d = vec![0.0; c.len() + 1];
                for (i, &x) in c.iter().enumerate() {
                    d[i] -= r * x;
                    d[i + 1] += x;
                }
                c = d;
            }
            match case % 7 {
                // A near-double root: nudged off.
                3 => c[0] += 1e-13 * (next() - 0.5),
                // A leading coefficient at the zero threshold.
                5 => c.push(LEADING_ZERO * 0.5),
                6 if case % 49 == 6 => c.iter_mut().for_each(|x| *x = 0.0),
                _ => {}
            }
            let (a, b) = (-1.0, 1.0);
            let mut out = Stack::default();
            if c.len() <= SMALL_DEGREE + 1 {
                assert!(roots_into(&c, a, b, &mut out), "room, case {case}");
                let mut heap = Vec::new();
                assert!(roots_into(&c, a, b, &mut heap));
                assert_eq!(
                    out.roots().iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    heap.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    "case {case}: {c:?}"
                );
                found += heap.len();
            }
        }
        assert!(found > 20_000, "{found} roots");
        // Above the stack's degree, the heap: (x² − 1/4)^5 has ±1/2 (five times each).
        let mut c = vec![1.0f64];
        for _ in 0..5 {
            let mut d = vec![0.0; c.len() + 2];
            for (i, &x) in c.iter().enumerate() {
                d[i] -= 0.25 * x;
                d[i + 2] += x;
            }
            c = d;
        }
        let r = real_roots_in(&c, -1.0, 1.0);
        assert!(
            r.iter().any(|x| (x + 0.5).abs() < 1e-2) && r.iter().any(|x| (x - 0.5).abs() < 1e-2),
            "{r:?}"
        );
    }
}
