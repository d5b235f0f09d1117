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
//! The source follows the data flow, each module using only those before it (modules are private;
//! everything a user needs is re-exported here):
//! `error` (error classes) → [`tolerance`] (every numerical tolerance, with its reason) →
//! `parallel` (work on threads with one thread's results) → `poly`
//! (polynomials, roots, Newton) → `robot` (model, files, CASPR import) → `kinematics` (structure
//! matrix) → `minors` (minors, sub-robots, slice polynomials) → `closure` (pose tests, LP) →
//! `slice` (trace, arrangement, union, self-check) → `sampled` (grid and ray methods) → `feasible`
//! (the wrench-feasible workspace: capacity margin, slices) → `verify`
//! (LP check of a result) → `mesh` (the 3-D workspace as a closed mesh) → `io` (JSON, SVG and
//! STL writers, slice files read back, atomic writes) → `compare` (two slices' boundaries) →
//! `batch` (many requests as JSON lines, [`run_batch`]).
//!
//! Entry points: [`Robot::load`] or [`builtin`] for a robot; [`compute_slice`] (or a
//! [`SliceContext`] for many slices at one orientation) for an exact slice; [`analyze_pose`] for
//! one pose; [`verify`] to check a result against the closure LP; the `write_*` functions to
//! write it (every writer takes `impl std::io::Write` and is deterministic).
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
//! Five heights of one robot at one orientation, with the builders of [`SliceSpec`] (the context
//! keeps the minors and the frame for every slice, and its orientation: given once):
//!
//! ```
//! use cdpr_boundary::{builtin, compute_slice, SliceContext, SliceSpec};
//!
//! let robot = builtin("kntu8").unwrap();
//! let ctx = SliceContext::new(&robot, [0.0, 0.0, 10.0]).unwrap();
//! let areas: Vec<f64> = [-0.2, -0.1, 0.0, 0.1, 0.2]
//!     .iter()
//!     .map(|&z| ctx.slice(&SliceSpec::z(z).tolerance(1e-5)).unwrap().workspace.area)
//!     .collect();
//! assert!(areas.iter().all(|&a| a > 0.0));
//! // The same as slicing directly with the orientation in the spec.
//! let direct = compute_slice(&robot, &SliceSpec::z(0.0).orientation([0.0, 0.0, 10.0]).tolerance(1e-5));
//! assert_eq!(direct.unwrap().workspace.area, areas[2]);
//! // Each arc names its minor and cables: "minor 12 (cables 1, 2, 4, 5, 6, 8)".
//! let s = ctx.slice(&SliceSpec::z(0.0)).unwrap();
//! println!("{}", s.label_cables(&s.workspace.regions[0].outer[0].label));
//! // Other axes: SliceSpec::x(0.1), SliceSpec::y(-0.2).bounds([-0.5, 0.5, -0.5, 0.5]).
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

mod error;
pub mod tolerance;

mod parallel;

mod poly;

mod robot;

mod kinematics;

mod minors;

mod closure;

mod slice;

mod sampled;

mod feasible;

mod verify;

mod mesh;

mod io;

mod compare;

mod batch;

pub use batch::{
    class_name, run_batch, BatchOptions, BatchSummary, RequestError, BATCH_CHUNK_PER_JOB,
};
pub use closure::{
    analyze_pose, closure_margin, equilibrated, fundamental_analysis, lp_closed,
    lp_closed_with_margin, rank, sign_test, tension_distribution, ClosureError, Fundamental,
    PoseReport, SignTest, Tension,
};
pub use compare::{
    boundary_hausdorff, compare_slices, default_compare_tolerance, CompareSide, Comparison,
    LabelCycle, RegionTopology, COMPARE_SCHEMA, ORIENTATION_MATCH_DEG,
};
pub use error::ErrorClass;
pub use feasible::{
    analyze_feasible_pose, compute_feasible_slice, facet_normal, lp_feasible, FacetId, Facets,
    FeasibleArcLabel, FeasibleError, FeasibleReport, FeasibleSlice, FeasibleSliceError,
    FeasibleSpec, FeasibleStats, Margin, Required, CERTIFY_DEPTH, CERTIFY_ROUNDING,
    DEFAULT_FEASIBLE_CELLS, FACET_POLY_ROUNDING, FACET_RANK_FRACTION, FEASIBLE_CHECK_POINTS,
    GRAVITY, MAX_FEASIBLE_CELLS, MAX_REQUIRED_VERTICES, VERTEX_ON_FACET,
};
pub use io::{
    needs_faces, palette, safe_file_stem, write_atomic, write_atomic_pair, write_feasible_json,
    write_feasible_svg, write_json, write_mesh_json, write_mesh_svg, write_ply, write_pose_json,
    write_sampled_json, write_sampled_svg, write_slice_json, write_slice_svg, write_stl,
    ExportError, JsonOptions, MeshFile, ReadError, SliceFile, SvgOptions, MAX_LEGEND_SUB_ROBOTS,
    MAX_SLICE_FILE_BYTES, MESH_SCHEMA, SLICE_SCHEMA,
};
pub use kinematics::{
    orientation_from_caspr_xyz, rotation_matrix, structure_matrix, Frame, KinematicsError,
    MomentPoint, Pose,
};
pub use mesh::{
    check_mesh, compute_mesh, compute_mesh_with_progress, default_mesh_bounds, BoxFace, Mesh,
    MeshCut, MeshError, MeshInconsistency, MeshProgress, MeshSpec, MeshStats, PatchLabel, Surface,
    DEFAULT_MESH_TOLERANCE_FRACTION, MAX_TETRAHEDRA, MIN_EDGE_FRACTION,
    MIN_MESH_TOLERANCE_FRACTION, MIN_SEPARATION_FRACTION, THIN_SHARE,
};
pub use minors::{MinorSet, MinorsError, SubRobot, MAX_MINORS, MAX_SUB_ROBOTS};
pub use robot::{
    builtin, Bounds, BoundsFile, Cable, CableFile, LoadOptions, Robot, RobotError, RobotFile,
    RobotKind, BUILTIN_NAMES, DEFAULT_ROBOT, MAX_FILE_BYTES,
};
pub use sampled::{
    boundary_error, grid_slice, grid_slice_with_progress, ray_slice, ray_slice_with_progress,
    SampledSlice, MAX_GRID_SIDE, MAX_RAYS,
};
pub use slice::arrangement::{Arc, ArcLabel, BoxSide, Region, Regions};
pub use slice::trace::{Branch, TraceError};
pub use slice::{
    check_slice, compute_slice, compute_slice_jobs, default_slice_jobs, orientation_label,
    plane_label, Axis, Face, Inconsistency, MinorCurve, SliceContext, SliceError,
    SliceIntersection, SliceResult, SliceSpec, SliceStats, SubRobotRegion, MAX_VERTICES,
    PARALLEL_CABLES,
};
pub use tolerance::DEFAULT_TOLERANCE_FRACTION;
pub use verify::{
    verify, verify_with_progress, Classifier, Disagreement, SplitMix64, VerifyError, VerifyReport,
    DEFAULT_SAMPLES, MAX_SAMPLES, VERIFY_PROGRESS_STRIDE,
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
            .or_else(|| err.downcast_ref::<ReadError>().map(ReadError::class))
            .or_else(|| err.downcast_ref::<MeshError>().map(MeshError::class))
            .or_else(|| {
                err.downcast_ref::<FeasibleError>()
                    .map(FeasibleError::class)
            })
            .or_else(|| {
                err.downcast_ref::<FeasibleSliceError>()
                    .map(FeasibleSliceError::class)
            })
            .or_else(|| err.downcast_ref::<VerifyError>().map(VerifyError::class))
            .or_else(|| err.downcast_ref::<RequestError>().map(RequestError::class));
        if class.is_some() {
            return class;
        }
        cur = err.source();
    }
    None
}
