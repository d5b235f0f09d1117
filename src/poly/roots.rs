//! Real roots of univariate polynomials in an interval.

use crate::tolerance::{LEADING_ZERO, ROOT_DUPLICATE};

/// Real roots of `Σ c[k] x^k` in `[a, b]`, sorted, double roots included (as the critical point
/// where |p| is within rounding of zero). Identically zero polynomials give no roots.
///
/// Polynomials of degree up to [`SMALL_DEGREE`] are solved on the stack (the mesher asks for
/// the roots of millions of cubics on edges, most with none: no allocation then); the
/// arithmetic is the same either way, so the roots are bit for bit the same.
pub fn real_roots_in(c: &[f64], a: f64, b: f64) -> Vec<f64> {
    if c.len() <= SMALL_DEGREE + 1 {
        let mut out = Stack::default();
        if roots_on_stack(c, a, b, &mut out) {
            return out.as_slice().to_vec();
        }
    }
    roots_on_heap(c, a, b)
}

/// The highest degree [`real_roots_in`] solves without the heap.
pub const SMALL_DEGREE: usize = 8;

/// Room for the roots of one call before duplicates go (never more than twice the critical
/// points and three more: at most 2 · SMALL_DEGREE + 1 at the top level, fewer below).
const STACK_ROOTS: usize = 4 * SMALL_DEGREE;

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

impl Stack {
    /// Appends `x`; `false` when full.
    #[inline]
    fn push(&mut self, x: f64) -> bool {
        if self.n == STACK_ROOTS {
            return false;
        }
        self.x[self.n] = x;
        self.n += 1;
        true
    }

    fn as_slice(&self) -> &[f64] {
        &self.x[..self.n]
    }
}

/// [`roots_on_heap`] for `c.len() ≤ SMALL_DEGREE + 1`, into `out`; `false` if `out` ran out
/// of room (never seen; the caller then solves on the heap).
fn roots_on_stack(c: &[f64], a: f64, b: f64, out: &mut Stack) -> bool {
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
    if deg == 0 {
        return true;
    }
    if deg == 1 {
        let r = -c[0] / c[1];
        if (a..=b).contains(&r) {
            return out.push(r);
        }
        if let Some(x) = [a, b]
            .into_iter()
            .find(|&x| eval(x).abs() <= 64.0 * f64::EPSILON * bound(x))
        {
            return out.push(x);
        }
        return true;
    }
    let mut dc = [0.0f64; SMALL_DEGREE];
    for k in 1..=deg {
        dc[k - 1] = k as f64 * c[k];
    }
    let mut crit = Stack::default();
    if !roots_on_stack(&dc[..deg], a, b, &mut crit) {
        return false;
    }
    let crit = crit.as_slice();
    let mut pts = [0.0f64; STACK_ROOTS + 2];
    let mut np = 0;
    pts[np] = a;
    np += 1;
    for &x in crit.iter().filter(|&&x| x > a && x < b) {
        pts[np] = x;
        np += 1;
    }
    pts[np] = b;
    np += 1;
    let mut ok = true;
    for w in pts[..np].windows(2) {
        let (x0, x1) = (w[0], w[1]);
        let (f0, f1) = (eval(x0), eval(x1));
        if f0 == 0.0 {
            ok &= out.push(x0);
        } else if f0 * f1 < 0.0 {
            let mut conv = Converge;
            if let Ok(r) = roots::find_root_brent(x0, x1, eval, &mut conv) {
                ok &= out.push(r);
            }
        }
    }
    for x in [a, b] {
        if eval(x).abs() <= 64.0 * f64::EPSILON * bound(x) {
            ok &= out.push(x);
        }
    }
    for &x in crit {
        if eval(x).abs() <= 64.0 * f64::EPSILON * bound(x) {
            ok &= out.push(x);
        }
    }
    if !ok {
        return false;
    }
    // Sorted in the total order (equal only when bit for bit equal, so any sort gives the
    // same list), then duplicates dropped against the last kept, as `Vec::dedup_by` does.
    let x = &mut out.x[..out.n];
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
    out.n = kept;
    true
}

/// [`real_roots_in`] with its lists on the heap (any degree).
fn roots_on_heap(c: &[f64], a: f64, b: f64) -> Vec<f64> {
    let scale = c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if scale == 0.0 {
        return Vec::new();
    }
    let mut deg = c.len() - 1;
    while deg > 0 && c[deg].abs() <= LEADING_ZERO * scale {
        deg -= 1;
    }
    let c = &c[..=deg];
    let eval = |x: f64| c.iter().rev().fold(0.0, |acc, &k| acc * x + k);
    let bound = |x: f64| c.iter().rev().fold(0.0, |acc, &k| acc * x.abs() + k.abs());
    if deg == 0 {
        return Vec::new();
    }
    if deg == 1 {
        let r = -c[0] / c[1];
        if (a..=b).contains(&r) {
            return vec![r];
        }
        // A root just outside by rounding (a line through a box corner): the end it rounds to.
        return [a, b]
            .into_iter()
            .filter(|&x| eval(x).abs() <= 64.0 * f64::EPSILON * bound(x))
            .take(1)
            .collect();
    }
    let dc: Vec<f64> = (1..=deg).map(|k| k as f64 * c[k]).collect();
    let crit = real_roots_in(&dc, a, b);
    let mut pts = Vec::with_capacity(crit.len() + 2);
    pts.push(a);
    pts.extend(crit.iter().copied().filter(|&x| x > a && x < b));
    pts.push(b);
    let mut roots = Vec::new();
    for w in pts.windows(2) {
        let (x0, x1) = (w[0], w[1]);
        let (f0, f1) = (eval(x0), eval(x1));
        if f0 == 0.0 {
            roots.push(x0);
        } else if f0 * f1 < 0.0 {
            let mut conv = Converge;
            if let Ok(r) = roots::find_root_brent(x0, x1, eval, &mut conv) {
                roots.push(r);
            }
        }
    }
    // Roots at the interval's ends (box corners) within rounding: a sign test cannot see them.
    for x in [a, b] {
        if eval(x).abs() <= 64.0 * f64::EPSILON * bound(x) {
            roots.push(x);
        }
    }
    // Double roots: critical points where the value is within rounding of zero.
    for &x in &crit {
        if eval(x).abs() <= 64.0 * f64::EPSILON * bound(x) {
            roots.push(x);
        }
    }
    roots.sort_by(f64::total_cmp);
    roots.dedup_by(|p, q| (*p - *q).abs() <= ROOT_DUPLICATE * (1.0 + q.abs()));
    roots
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
        let mut state = 0x2545f4914f6cdd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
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
                assert!(roots_on_stack(&c, a, b, &mut out), "room, case {case}");
                let heap = roots_on_heap(&c, a, b);
                assert_eq!(
                    out.as_slice()
                        .iter()
                        .map(|x| x.to_bits())
                        .collect::<Vec<_>>(),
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
