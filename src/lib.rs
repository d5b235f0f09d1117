//! # cdpr-boundary
//!
//! Exact controllable (wrench-closure) workspaces of cable-driven parallel robots.
//!
//! A robot with m cables and n degrees of freedom is wrench-closed at a pose when its structure
//! matrix A (n×m) has rank n and some strictly positive tension vector f has `A f = 0`. The
//! boundary of that set lies on the zero sets of the n×n minors of A, which at fixed orientation
//! are polynomials in position (degree ≤ 3 spatial, ≤ 2 planar, ≤ 1 point masses). This crate
//! traces those curves in a planar slice by continuation, intersects them, classifies every arc
//! exactly from minor signs and assembles the union of the (n+1)-cable sub-robots' regions.
//!
//! The modules follow the data flow, each using only those before it:
//! [`error`] (error classes) → [`robot`] → [`kinematics`] → [`minors`] → [`closure`] → [`trace`] →
//! [`arrangement`] → [`slice`](mod@slice) → [`peers`] → [`verify`](mod@verify) → [`export`].
//!
//! Errors: every error type has a `class()` ([`ErrorClass`]: bad input, I/O, the tool caught
//! itself wrong, a solver failure), and [`error_class`] finds it anywhere in a chain of sources.
//!
//! ```
//! use cdpr_boundary::{builtin, compute_slice, SliceSpec};
//!
//! let robot = builtin("point-triangle").unwrap();
//! let slice = compute_slice(&robot, &SliceSpec::planar()).unwrap();
//! assert!((slice.workspace.area - 0.5).abs() < 1e-12);
//! assert!(slice.contains([0.2, 0.2]) && !slice.contains([0.6, 0.6]));
//! ```
//!
//! At one pose:
//!
//! ```
//! use cdpr_boundary::{analyze_pose, builtin, Pose};
//!
//! let robot = builtin("kntu8").unwrap();
//! let report = analyze_pose(&robot, &Pose::at([0.05, 0.02, -0.05]), None).unwrap();
//! assert!(report.wrench_closure && report.sign_test);
//! assert!(report.fundamental.unbalanced.is_empty());
//! ```
#![warn(missing_docs)]
// `!(x > 0.0)` is deliberate throughout: it is true for NaN as well, which must be refused too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod error;

pub mod arrangement;
pub mod closure;
pub mod export;
pub mod kinematics;
pub mod minors;
pub mod peers;
pub mod robot;
pub mod slice;
pub mod trace;
pub mod verify;

pub use arrangement::{Arc, ArcLabel, BoxSide, Region, Regions};
pub use closure::{
    analyze_pose, closure_margin, equilibrated, fundamental_analysis, lp_closed, rank, sign_test,
    tension_distribution, ClosureError, PoseReport, SignTest, Tension,
};
pub use error::ErrorClass;
pub use export::{
    safe_file_stem, write_atomic, write_atomic_pair, write_pose_json, write_sampled_json,
    write_sampled_svg, write_slice_json, write_slice_svg, ExportError, JsonOptions, SvgOptions,
    SLICE_SCHEMA,
};
pub use kinematics::{structure_matrix, Frame, KinematicsError, MomentPoint, Pose};
pub use minors::{MinorSet, MinorsError, PlaneMap, Poly2, SlicePolys, SubRobot};
pub use peers::{boundary_error, grid_slice, ray_slice, SampledSlice};
pub use robot::{
    builtin, Bounds, Cable, LoadOptions, Robot, RobotError, RobotKind, BUILTIN_NAMES, DEFAULT_ROBOT,
};
pub use slice::{
    check_slice, compute_slice, Axis, Inconsistency, MinorCurve, SliceError, SliceIntersection,
    SliceResult, SliceSpec, SliceStats, SubRobotRegion, AXIS_NAMES, DEFAULT_TOLERANCE_FRACTION,
};
pub use trace::{trace_curve, Branch, Rect, TraceError, TraceOptions};
pub use verify::{
    verify, Classifier, Disagreement, VerifyError, VerifyReport, DEFAULT_SAMPLES, MAX_SAMPLES,
};

/// The class of the first error of this crate in `e`'s chain of sources, if any: whether it is
/// bad input, an I/O failure, or the tool catching itself wrong or a solver failing (bugs).
pub fn error_class(e: &(dyn std::error::Error + 'static)) -> Option<ErrorClass> {
    let mut cur: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(err) = cur {
        let class = err
            .downcast_ref::<RobotError>()
            .map(RobotError::class)
            .or_else(|| {
                err.downcast_ref::<KinematicsError>()
                    .map(KinematicsError::class)
            })
            .or_else(|| err.downcast_ref::<MinorsError>().map(MinorsError::class))
            .or_else(|| err.downcast_ref::<ClosureError>().map(ClosureError::class))
            .or_else(|| err.downcast_ref::<TraceError>().map(TraceError::class))
            .or_else(|| err.downcast_ref::<SliceError>().map(SliceError::class))
            .or_else(|| err.downcast_ref::<ExportError>().map(ExportError::class))
            .or_else(|| err.downcast_ref::<VerifyError>().map(VerifyError::class));
        if class.is_some() {
            return class;
        }
        cur = err.source();
    }
    None
}
