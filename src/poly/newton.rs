//! Newton's method on the zero set of one polynomial: projection onto it, its nodes and critical
//! points, and the first-order distance to it.

use super::{norm2, Poly2};
use crate::tolerance::{
    COEFF_ZERO, CRITICAL_HESSIAN, NEWTON_RESIDUAL, NEWTON_STEP, NODE_VALUE, ON_CURVE, ROUNDING,
};

/// Newton iterations allowed per projection.
const NEWTON_ITERS: usize = 12;

/// Whether `y` lies on `F = 0` as closely as double precision can say: `|F|/|∇F| ≤`
/// [`ON_CURVE`], or `|F|` within the rounding of evaluating F there (where the gradient is so
/// small, next to a singular point, that no point is closer in the first-order sense).
#[inline]
pub fn on_curve(p: &Poly2, y: [f64; 2]) -> bool {
    let (f, fu, fv) = p.grad(y[0], y[1]);
    let g = norm2(fu, fv);
    (g > 0.0 && f.abs() / g <= ON_CURVE) || f.abs() <= ROUNDING * p.eval_bound(y[0], y[1])
}

/// Projects `x` onto `F = 0` by Newton's method along the gradient. `None` if it does not
/// converge or lands farther than `reach` away.
#[inline]
pub fn project(p: &Poly2, x: [f64; 2], reach: f64) -> Option<[f64; 2]> {
    let mut y = x;
    for _ in 0..NEWTON_ITERS {
        let (f, fu, fv) = p.grad(y[0], y[1]);
        let g2 = fu * fu + fv * fv;
        if !(g2 > 0.0) || !f.is_finite() {
            return None;
        }
        let k = f / g2;
        let d = [k * fu, k * fv];
        y = [y[0] - d[0], y[1] - d[1]];
        if d[0].abs().max(d[1].abs()) <= NEWTON_STEP * (1.0 + y[0].abs() + y[1].abs())
            || (f.abs() / g2.sqrt()) <= NEWTON_RESIDUAL
        {
            break;
        }
    }
    let dist = ((y[0] - x[0]).powi(2) + (y[1] - x[1]).powi(2)).sqrt();
    (on_curve(p, y) && dist <= reach).then_some(y)
}

/// A node (self-crossing) of `F = 0` near `x`: Newton's method on `∇F = 0`, accepted where the
/// Hessian has full rank (not a repeated factor), F vanishes to rounding (F normalized to unit
/// largest coefficient) and the point stays within `reach`.
pub fn find_node(f: &Poly2, x: [f64; 2], reach: f64) -> Option<[f64; 2]> {
    critical_point(f, x, reach).filter(|y| f.eval(y[0], y[1]).abs() <= NODE_VALUE)
}

/// A nondegenerate critical point of F (∇F = 0, Hessian of full rank) within `reach` of `x`, by
/// Newton's method on ∇F.
pub fn critical_point(f: &Poly2, x: [f64; 2], reach: f64) -> Option<[f64; 2]> {
    let mut y = x;
    for _ in 0..30 {
        let j = f.jet(y[0], y[1]);
        let det = j.fuu * j.fvv - j.fuv * j.fuv;
        if !(det.abs() > CRITICAL_HESSIAN * (j.fuu.abs() + j.fvv.abs() + j.fuv.abs()).powi(2)) {
            return None;
        }
        let du = (j.fu * j.fvv - j.fv * j.fuv) / det;
        let dv = (j.fuu * j.fv - j.fuv * j.fu) / det;
        y = [y[0] - du, y[1] - dv];
        if !(y[0].is_finite() && y[1].is_finite()) || norm2(y[0] - x[0], y[1] - x[1]) > reach {
            return None;
        }
        if du.abs().max(dv.abs()) <= NEWTON_STEP * (1.0 + y[0].abs().max(y[1].abs())) {
            break;
        }
    }
    Some(y)
}

/// Distance from the curve estimated to first order.
#[inline]
pub fn curve_distance(p: &Poly2, x: [f64; 2]) -> f64 {
    let (f, fu, fv) = p.grad(x[0], x[1]);
    let g = norm2(fu, fv);
    if g > 0.0 {
        f.abs() / g
    } else if f == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

/// [`curve_distance`], but 0 where `F` vanishes to [`COEFF_ZERO`] of its largest coefficient
/// (a point on the curve to rounding, also where the gradient vanishes): how far a slice's
/// vertex is from its curve, as the slice's self-check measures it.
pub fn vertex_distance(p: &Poly2, x: [f64; 2]) -> f64 {
    if p.eval(x[0], x[1]).abs() <= COEFF_ZERO * p.max_coefficient() {
        0.0
    } else {
        curve_distance(p, x)
    }
}

/// Distance from `p` to the segment `a b`.
pub fn seg_point_distance(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a[0] + t * d[0] - p[0]).powi(2) + (a[1] + t * d[1] - p[1]).powi(2)).sqrt()
}
