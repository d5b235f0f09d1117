//! Numeric primitives every later stage shares: bivariate polynomials of degree ≤ 3 with their
//! jets, real roots of a univariate polynomial in an interval, Newton's method onto a zero set,
//! and small determinants.
//!
//! Guaranteed: [`real_roots_in`] finds every sign change and every double root within rounding
//! in the interval; [`project`] and [`find_node`] return only points that [`on_curve`] accepts.
//! Not guaranteed: roots closer together than about 1e-14 (relative) are reported once.
//!
//! Coordinates here are normalized (the slice box spans about 2), so absolute thresholds are
//! meaningful; the tolerances are in [`crate::tolerance`].

mod det;
mod newton;
mod poly2;
mod poly3;
mod roots;
mod vec3;

pub use det::{det_columns, det_in_place};
pub use newton::{
    critical_point, curve_distance, find_node, on_curve, project, seg_point_distance,
    vertex_distance,
};
pub use poly2::{coefficient_count, norm2, sign_of, Jet, Poly2, MONOMIALS};
pub use poly3::{chebyshev_nodes, inverse_vandermonde, Poly3, MONOMIALS3};
pub use roots::real_roots_in;
pub use vec3::{cross, dot, lerp, norm, point_triangle_distance, sub};

/// For unit tests: a xorshift generator from `seed`, uniform in [0, 1) with 53 bits, so that a
/// test's random inputs are the same on every run and machine.
#[cfg(test)]
pub(crate) fn test_uniform(mut state: u64) -> impl FnMut() -> f64 {
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}
