//! Real roots of univariate polynomials in an interval.

use crate::tolerance::{LEADING_ZERO, ROOT_DUPLICATE};

/// Real roots of `Σ c[k] x^k` in `[a, b]`, sorted, double roots included (as the critical point
/// where |p| is within rounding of zero). Identically zero polynomials give no roots.
pub fn real_roots_in(c: &[f64], a: f64, b: f64) -> Vec<f64> {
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
