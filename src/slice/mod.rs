//! One exact planar slice of the constant-orientation workspace: minors → curves → arrangement →
//! union, in world coordinates (metres).
//!
//! A spatial or point-spatial robot is sliced at a fixed x, y or z; a planar or point-planar robot
//! is its (x, y) plane (planar robots at the orientation phi). The result keeps every label the 3-D
//! mesher will need: arcs carry the minor they lie on, corners the pair of minors that meet there.
//!
//! **Threads.** [`compute_slice_jobs`] traces the minors' curves, searches the intersections
//! (blocks of grid cells) and classifies the arcs (blocks of arcs) on several threads; each piece
//! is a function of its own input and the pieces are put back in one thread's order, so the
//! result is the same to the last bit for any number of threads (`tests/cli.rs` and the property
//! tests compare them). The rest of the assembly is serial.
//!
//! The slice is analysed in the requested box cut to the effective anchors' bounding box (see
//! [`analysis_bounds`]); box sides that are factors of a minor are divided out of it
//! ([`strip_box_sides`]).
//!
//! **Planes inside a minor's zero set.** Where some minor vanishes on the whole slice (every anchor
//! of its cables in the plane, anchors shared in pairs, symmetric platforms) the sub-robot union is
//! not the workspace: Carathéodory's reduction to n + 1 cables needs every n columns independent,
//! and on CAROCA's anchor plane no 7-cable subset closes where the full robot does (LP margin
//! 0.09). There the union is decided by the hyperplane test ([`MinorSet::closed_by_facets`]):
//! the columns positively span R^n iff they span it and no hyperplane spanned by n − 1 independent
//! columns has all the others on one closed side. *Proof.* If such a hyperplane with normal c
//! exists, c·A ≥ 0 and c·A f > 0 for every f > 0 unless c·A = 0 (then the columns lie in the
//! hyperplane and do not span), so no f > 0 has A f = 0. Conversely if the columns span R^n but
//! generate a proper cone, that cone is polyhedral and full-dimensional, so it has a facet, whose
//! hyperplane is spanned by n − 1 independent columns with every column on one side; and when the
//! cone is all of R^n, −Σ a_i lies in it, which gives f > 0 with A f = 0. Each side value is
//! `det[A_S | a_j] = ±Δ_{S∪{j}}`, so the test reads only the signs of the minors, which are constant
//! on every face of the arrangement (identically-zero minors have sign 0): the classification is
//! as exact there as the sub-robot union elsewhere. Every pair of curves is then intersected, a
//! chain of the union's boundary that does not close is refused, and the self-check asks the
//! closure LP (certified: its tensions survive the correction of its residual; where they do not,
//! the hyperplane test on the direct minors decides) instead of the sign test.
//!
//! **Near such a plane** the curves that coincide in it run about r apart (r, the smallest minor's
//! size over its Hadamard bound, falls linearly with the distance): when r is below the
//! tolerance's fraction of the box the curves are traced with tolerance r of the box (down to
//! [`NEAR_DEGENERATE_FLOOR`]), and closer than that floor the slice is taken in the degenerate
//! plane itself (found by Newton's method on the minor, snapped to an anchor coordinate within the
//! floor) and reports the distance ([`SliceResult::degenerate`]).
//!
//! Guaranteed (with the tolerance `tol` in metres): every polyline vertex lies on its curve to
//! `|Δ|/‖∇Δ‖ ≤ 1e-12 × scale` (scale = half the analysed box's larger side) or within the rounding
//! of Δ there; crossings merged at a multiple point lie within a twentieth of `tol` of every curve
//! through them (and where curves coincide but for rounding, an arc is cut at the crossings of
//! the others along it, each within a hundredth of `tol` of its curve, so that they share their
//! vertices); every polyline is within `tol` of its curve; every region's membership is decided
//! exactly from minor signs; and the result passed [`check_slice`] (otherwise the error is
//! [`SliceError::Inconsistent`]). A slice that fails that check is traced again 10, 100 and
//! 1 000 times finer, then at [`NEAR_DEGENERATE_FLOOR`] of the box (no retrace goes below it):
//! curves a hair apart, as where anchors are nearly shared, come apart only in a finer trace.
//! The first retrace that passes every check is the answer (`stats.retraced_after` keeps the
//! first trace's contradiction); the check, not the retrace, is what makes it trustworthy. Not
//! guaranteed: features smaller than `tol` (a loop of diameter below the tolerance, two
//! intersections closer than it, a sliver between a curve and a box side, a hole in no region
//! narrower than it) may be simplified.

pub mod arrangement;
mod check;
pub mod trace;

pub use check::check_slice;

use crate::error::{short, ErrorClass};
use crate::kinematics::{effective_orientation, Frame};
use crate::minors::{MinorSet, MinorsError, PlaneMap, SlicePolys};
use crate::poly::{curve_distance, norm2, Poly2};
use crate::robot::{Robot, RobotKind};
use crate::tolerance::*;
pub use arrangement::Face;
use arrangement::{Arc, ArcLabel, Region, Regions};
use std::time::Instant;
use trace::{trace_curve, Branch, Rect, TraceError, TraceOptions, MAX_POINTS};

/// Errors raised while computing a slice.
#[derive(Debug, thiserror::Error)]
pub enum SliceError {
    /// A planar kind was given a slice axis: its workspace is the (x, y) plane.
    #[error("robot `{robot}` is {kind}: its workspace is the (x, y) plane, with no slice axis (got {axis})")]
    AxisNotAllowed {
        /// The robot.
        robot: String,
        /// Its kind.
        kind: RobotKind,
        /// The axis asked for.
        axis: Axis,
    },
    /// A spatial kind was given no slice axis.
    #[error("robot `{robot}` is {kind}: a slice needs a fixed axis and its value (on the command line, --x, --y or --z)")]
    AxisMissing {
        /// The robot.
        robot: String,
        /// Its kind.
        kind: RobotKind,
    },
    /// A [`SliceContext`] was asked for a slice at another orientation than its own.
    #[error("the slice asks for orientation {requested:?} deg but the context was prepared at {context:?} deg")]
    OrientationMismatch {
        /// The context's orientation, as reported for the robot's kind.
        context: Vec<f64>,
        /// The requested one.
        requested: Vec<f64>,
    },
    /// A number of the request is NaN or infinite.
    #[error("{what} {} is not a finite number", short(*.value))]
    NotFinite {
        /// Which number (`slice value`, `orientation`).
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// A range of the box is empty or not finite.
    #[error("bounds: {axis} range [{}, {}] must be finite with min < max (a box of zero size has no area)", short(*.lo), short(*.hi))]
    EmptyBounds {
        /// The axis.
        axis: Axis,
        /// Its lower end.
        lo: f64,
        /// Its upper end.
        hi: f64,
    },
    /// The tolerance is not positive, or finer than double precision can place vertices.
    #[error("tolerance {} m must be positive and at least {min:.3e} m ({MIN_TOLERANCE_FRACTION:e} × the analysed box's diagonal)", short(*.tolerance))]
    ToleranceTooSmall {
        /// The tolerance asked for.
        tolerance: f64,
        /// The smallest accepted.
        min: f64,
    },
    /// The tolerance is coarser than anything that describes the boundary.
    #[error("tolerance {} m is above the largest accepted, {max:.4e} m ({MAX_TOLERANCE_FRACTION:e} × the box diagonal)", short(*.tolerance))]
    ToleranceTooLarge {
        /// The tolerance asked for.
        tolerance: f64,
        /// The largest accepted.
        max: f64,
    },
    /// The tolerance asks for more polyline vertices than [`MAX_VERTICES`].
    #[error("tolerance {tolerance:e} m would need about {estimate:.1e} vertices for {minors} minors, above the limit of {MAX_VERTICES:e}: choose a larger tolerance")]
    TooManyVertices {
        /// The tolerance.
        tolerance: f64,
        /// Vertices estimated (or counted).
        estimate: f64,
        /// Minors.
        minors: usize,
    },
    /// A sampled method's size is out of range.
    #[error("{what} {value}: must be between {min} and {max}")]
    SampleCount {
        /// `grid resolution` or `ray count`.
        what: &'static str,
        /// The value asked for.
        value: usize,
        /// The least accepted.
        min: usize,
        /// The most accepted.
        max: usize,
    },
    /// The plane is closer to one where minors vanish identically than double precision can
    /// tell their curves apart, and the workspace changes across that plane.
    #[error("{axis} = {value} is {:.2e} m from {axis} = {plane}, where minors vanish identically, closer than their curves can be told apart; the workspace changes there (area {area:.6} m² in that plane, {probe_area:.6} m² at {axis} = {probe}), so no answer is guessed: slice at {axis} = {plane} or at least as far as {axis} = {probe}", (.value - .plane).abs())]
    NearDegenerate {
        /// The fixed axis.
        axis: Axis,
        /// The value asked for.
        value: f64,
        /// The degenerate plane.
        plane: f64,
        /// The workspace area in it.
        area: f64,
        /// The nearest value that can be sliced, on the requested side.
        probe: f64,
        /// The area there.
        probe_area: f64,
    },
    /// The closure LP failed.
    #[error(transparent)]
    Closure(#[from] crate::closure::ClosureError),
    /// Too many minors.
    #[error(transparent)]
    Minors(#[from] MinorsError),
    /// Tracing failed.
    #[error(transparent)]
    Trace(#[from] TraceError),
    /// The result contradicts itself: a bug, caught before anything is written.
    #[error("internal inconsistency: {0}; this is a bug in cdpr-boundary, please report it with the robot file and the request")]
    Inconsistent(#[from] Inconsistency),
}

impl SliceError {
    /// What kind of failure this is.
    pub fn class(&self) -> ErrorClass {
        match self {
            SliceError::Minors(e) => e.class(),
            SliceError::Trace(e) => e.class(),
            SliceError::Closure(e) => e.class(),
            SliceError::Inconsistent(_) => ErrorClass::Inconsistent,
            _ => ErrorClass::BadInput,
        }
    }
}

/// A way a computed slice can contradict itself, found by [`check_slice`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Inconsistency {
    /// A boundary chain did not close into a loop.
    #[error("{count} boundary chain(s) did not close")]
    OpenBoundary {
        /// How many.
        count: usize,
    },
    /// On a plane where minors vanish identically, a chain of the union's boundary did not close: the check's
    /// sample cannot stand in for the sub-robots there, so the slice is refused.
    #[error("{count} boundary chain(s) did not close on a plane where minors vanish identically")]
    OpenChainOnDegeneratePlane {
        /// How many.
        count: usize,
    },
    /// A hole lies in no outer loop.
    #[error("{count} hole(s) lie in no region")]
    OrphanHole {
        /// How many.
        count: usize,
    },
    /// The union is smaller than one of its parts.
    #[error("the workspace area {union} m² is smaller than sub-robot {cables:?}'s {part} m²")]
    UnionSmallerThanPart {
        /// The sub-robot's cables, 1-based.
        cables: Vec<usize>,
        /// Its area.
        part: f64,
        /// The union's area.
        union: f64,
    },
    /// A reported area is not the area of the emitted loops.
    #[error("reported area {reported} m² but the emitted loops enclose {loops} m²")]
    AreaMismatch {
        /// The area reported.
        reported: f64,
        /// The polygons' area.
        loops: f64,
    },
    /// Two boundary segments cross.
    #[error("the boundary crosses itself near ({}, {})", .point[0], .point[1])]
    SelfCrossing {
        /// Near where.
        point: [f64; 2],
    },
    /// A boundary vertex is off the curve it names.
    #[error("a boundary vertex ({}, {}) lies {distance:e} m off {label}", .point[0], .point[1])]
    OffCurve {
        /// The vertex.
        point: [f64; 2],
        /// Its first-order distance to the curve.
        distance: f64,
        /// The curve (`minor 3`, `box xmin`).
        label: String,
    },
    /// The direct sign test at a point far from the boundary disagrees with the regions.
    #[error("at ({}, {}), {distance:e} m from the boundary, the {test} says {} but the regions say {}", .point[0], .point[1], if *.closed { "inside" } else { "outside" }, if *.closed { "outside" } else { "inside" })]
    SignTest {
        /// The point.
        point: [f64; 2],
        /// The test's verdict.
        closed: bool,
        /// Its distance to the traced boundary.
        distance: f64,
        /// Which test: `sign test` or `closure LP` (on planes where a minor vanishes).
        test: &'static str,
    },
    /// The closure LP of the self-check failed at a sample point.
    #[error("the self-check's closure LP failed at ({}, {}): {message}", .point[0], .point[1])]
    CheckSolver {
        /// The point.
        point: [f64; 2],
        /// The solver's message.
        message: String,
    },
}

/// The most polyline vertices a slice may emit: beyond it the files would be gigabytes.
pub const MAX_VERTICES: usize = 10_000_000;

/// A coordinate axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Axis {
    /// x.
    X,
    /// y.
    Y,
    /// z.
    Z,
}

impl Axis {
    /// All three, in index order.
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// The axis of index 0, 1 or 2; `None` for anything larger.
    pub fn from_index(i: usize) -> Option<Axis> {
        Axis::ALL.get(i).copied()
    }

    /// `x`, `y` or `z` as an axis (case-insensitive).
    pub fn parse(s: &str) -> Option<Axis> {
        Axis::ALL
            .into_iter()
            .find(|a| a.name().eq_ignore_ascii_case(s.trim()))
    }

    /// Its index: 0, 1 or 2.
    pub fn index(self) -> usize {
        self as usize
    }

    /// `x`, `y` or `z`.
    pub fn name(self) -> &'static str {
        AXIS_NAMES[self.index()]
    }
}

impl std::fmt::Display for Axis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Names of the coordinate axes.
pub const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];

/// What to slice.
#[derive(Debug, Clone, PartialEq)]
pub struct SliceSpec {
    /// The fixed axis and its value, metres; `None` for planar kinds.
    pub fixed: Option<(Axis, f64)>,
    /// Orientation in degrees `[a, b, g]` (planar kinds use g as phi).
    pub orientation_deg: [f64; 3],
    /// The box in the two free axes, `[min0, max0, min1, max1]`; default: the robot's bounds, else
    /// the anchors' bounding box.
    pub bounds: Option<[f64; 4]>,
    /// Tolerance, metres; default [`DEFAULT_TOLERANCE_FRACTION`] × box diagonal.
    pub tolerance: Option<f64>,
    /// Also compute the arrangement's faces with their sub-robot counts (for `--count`).
    pub faces: bool,
    /// The wrench-feasible workspace's request (limits, required wrenches, grid), for
    /// [`compute_feasible_slice`](crate::compute_feasible_slice); ignored by [`compute_slice`].
    pub feasible: Option<crate::closure::FeasibleSpec>,
}

impl SliceSpec {
    /// The horizontal slice `z = value` at zero orientation.
    pub fn z(value: f64) -> SliceSpec {
        SliceSpec {
            fixed: Some((Axis::Z, value)),
            orientation_deg: [0.0; 3],
            bounds: None,
            tolerance: None,
            faces: false,
            feasible: None,
        }
    }

    /// The plane of a planar robot at zero orientation.
    pub fn planar() -> SliceSpec {
        SliceSpec {
            fixed: None,
            orientation_deg: [0.0; 3],
            bounds: None,
            tolerance: None,
            faces: false,
            feasible: None,
        }
    }

    /// The slice `x = value` at zero orientation.
    pub fn x(value: f64) -> SliceSpec {
        SliceSpec {
            fixed: Some((Axis::X, value)),
            ..SliceSpec::planar()
        }
    }

    /// The slice `y = value` at zero orientation.
    pub fn y(value: f64) -> SliceSpec {
        SliceSpec {
            fixed: Some((Axis::Y, value)),
            ..SliceSpec::planar()
        }
    }

    /// The slice at `axis = value` at zero orientation.
    pub fn at(axis: Axis, value: f64) -> SliceSpec {
        SliceSpec {
            fixed: Some((axis, value)),
            ..SliceSpec::planar()
        }
    }

    /// This slice at orientation `deg` (`[a, b, g]` degrees, R = Rz(g)·Ry(b)·Rx(a)).
    pub fn orientation(mut self, deg: [f64; 3]) -> SliceSpec {
        self.orientation_deg = deg;
        self
    }

    /// This slice of a planar robot at the angle `phi` (degrees).
    pub fn phi(mut self, phi: f64) -> SliceSpec {
        self.orientation_deg = [0.0, 0.0, phi];
        self
    }

    /// This slice in the box `[min0, max0, min1, max1]` of its two free axes.
    pub fn bounds(mut self, bounds: [f64; 4]) -> SliceSpec {
        self.bounds = Some(bounds);
        self
    }

    /// This slice with tolerance `metres`.
    pub fn tolerance(mut self, metres: f64) -> SliceSpec {
        self.tolerance = Some(metres);
        self
    }

    /// The wrench-feasible workspace's request, for
    /// [`compute_feasible_slice`](crate::compute_feasible_slice).
    pub fn feasible(mut self, request: crate::closure::FeasibleSpec) -> SliceSpec {
        self.feasible = Some(request);
        self
    }

    /// This slice with the arrangement's faces and their sub-robot counts.
    pub fn with_faces(mut self) -> SliceSpec {
        self.faces = true;
        self
    }
}

/// One minor's curve on the slice.
#[derive(Debug, Clone, PartialEq)]
pub struct MinorCurve {
    /// Index (0-based, lexicographic order of cable sets).
    pub id: usize,
    /// Its cables, 1-based.
    pub cables: Vec<usize>,
    /// Degree of the polynomial on this slice.
    pub degree: usize,
    /// The minor vanishes on the whole slice (then it has no branches).
    pub identically_zero: bool,
    /// Real branches in the box, world coordinates.
    pub branches: Vec<Branch>,
}

/// An intersection point of two minors, world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct SliceIntersection {
    /// The minors' ids.
    pub minors: [usize; 2],
    /// The point.
    pub point: [f64; 2],
    /// A vertex of the workspace boundary.
    pub active: bool,
}

/// A sub-robot's region.
#[derive(Debug, Clone, PartialEq)]
pub struct SubRobotRegion {
    /// Its cables, 1-based.
    pub cables: Vec<usize>,
    /// The cables removed from the full robot, 1-based.
    pub removed: Vec<usize>,
    /// Its regions, area and corners (its active intersection points).
    pub regions: Regions,
}

/// Counts and time.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SliceStats {
    /// Minors with a curve in the box.
    pub curves: usize,
    /// Branches traced.
    pub branches: usize,
    /// Intersection points.
    pub intersections: usize,
    /// Of which vertices of the workspace boundary.
    pub active_intersections: usize,
    /// Polyline vertices in the workspace boundary.
    pub vertices: usize,
    /// Continuation runs that stopped short (neither the box, a singular point nor their start).
    pub stuck_ends: usize,
    /// Branch ends joined to a nearby vertex because they stopped at none.
    pub joined_ends: usize,
    /// Boundary chains (of the union or a sub-robot) longer than the tolerance that did not
    /// close and were left out (slivers between curves closer than rounding can separate); the
    /// checks of [`check_slice`] passed all the same.
    pub open_chains: usize,
    /// Chains shorter than the tolerance left out (slivers at multiple points).
    pub short_open_chains: usize,
    /// Holes narrower than the tolerance that lay in no region, left out (slivers between
    /// curves closer than the tolerance).
    pub sliver_holes: usize,
    /// The tolerance the curves were traced with, metres: the requested one, or finer near a
    /// degenerate plane or after a retrace (0 for a slice with nothing to trace).
    pub trace_tolerance: f64,
    /// The contradiction of a first trace that failed its self-check, where a finer retrace
    /// (this slice) passed every check.
    pub retraced_after: Option<Inconsistency>,
    /// Wall time, milliseconds.
    pub elapsed_ms: f64,
}

/// A slice in, or a hair off, a plane where some minor vanishes identically (every anchor of its
/// cables in the plane, anchors shared in pairs): see [`SliceResult::degenerate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Degeneracy {
    /// Minors identically zero on the slice (cable sets, 1-based): where there are any, the
    /// workspace was decided by the hyperplane test ([`MinorSet::closed_by_facets`]), not as the
    /// union of the sub-robots, and the self-check asked the closure LP.
    pub identically_zero: Vec<Vec<usize>>,
    /// The smallest nonzero minor relative to its Hadamard bound (its coefficients' size over the
    /// largest value its columns allow), with its cables: below the requested tolerance's
    /// fraction of the box the slice is near a degenerate plane.
    pub smallest_relative_minor: Option<(Vec<usize>, f64)>,
    /// Estimated distance (metres, along the fixed axis) to the plane where that minor vanishes
    /// identically, from the minor's slice polynomial here and at a shifted plane; set when
    /// the slice is near such a plane.
    pub distance: Option<f64>,
    /// The tolerance the curves were traced with (metres): finer than the requested one near a
    /// degenerate plane, where curves of different minors run closer than the requested
    /// tolerance and must be told apart.
    pub trace_tolerance: f64,
    /// The fixed value asked for, when the slice was closer to a degenerate plane than
    /// [`NEAR_DEGENERATE_FLOOR`] of the box (or than [`NEAR_DEGENERATE_PROBE`] where no finer
    /// trace passed the self-checks) and was taken in that plane instead (`distance` away); the
    /// result's plane is the one sliced.
    pub snapped_from: Option<f64>,
}

impl Degeneracy {
    /// Whether the slice lies near (not in) a degenerate plane, `distance` away: closer than the
    /// tolerance's reach (its curves then traced finer, or, on the anchors' hull, its closure
    /// margins within rounding of zero).
    pub fn near(&self) -> bool {
        self.distance.is_some()
    }
}

/// A computed slice.
#[derive(Debug, Clone)]
pub struct SliceResult {
    /// Robot name.
    pub robot: String,
    /// Robot kind.
    pub kind: RobotKind,
    /// The two free axes, in drawing order.
    pub axes: [Axis; 2],
    /// The fixed axis and value, for spatial kinds.
    pub fixed: Option<(Axis, f64)>,
    /// Orientation used, degrees: `[a, b, g]` spatial, `[phi]` planar, `[]` point kinds.
    pub orientation_deg: Vec<f64>,
    /// The box: `[[min0, max0], [min1, max1]]`.
    pub bounds: [[f64; 2]; 2],
    /// The part of the box that was analysed (the box cut to the effective anchors' bounding box, enlarged by [`tolerance::HULL_MARGIN`](crate::tolerance::HULL_MARGIN)); `None` when the slice
    /// misses the effective anchors' hull and the workspace is empty without computation.
    pub analysis_bounds: Option<[[f64; 2]; 2]>,
    /// The tolerance, metres.
    pub tolerance: f64,
    /// Every minor.
    pub minors: Vec<MinorCurve>,
    /// Every pairwise intersection.
    pub intersections: Vec<SliceIntersection>,
    /// Every sub-robot's region.
    pub sub_robots: Vec<SubRobotRegion>,
    /// The union.
    pub workspace: Regions,
    /// The arrangement's faces with their sub-robot counts, largest first (if asked for).
    pub faces: Vec<Face>,
    /// Counts and time.
    pub stats: SliceStats,
    /// Set when the slice lies in or near a plane where some minor vanishes identically.
    pub degenerate: Option<Degeneracy>,
    /// Normalized ↔ world map.
    pub(crate) map: PlaneMap,
    /// Minor polynomials in normalized coordinates (for checks).
    pub(crate) polys: Vec<Poly2>,
    /// The minors and sub-robots.
    pub minor_set: MinorSet,
}

impl SliceResult {
    /// Whether a world point of the slice lies in the traced workspace (point in polygon).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        arrangement::regions_contain(&self.workspace.regions, p)
    }

    /// Distance from a world point to the traced workspace boundary, metres.
    pub fn boundary_distance(&self, p: [f64; 2]) -> f64 {
        arrangement::boundary_distance(&self.workspace.regions, p)
    }

    /// The 3-D position of a world point of the slice.
    pub fn position(&self, p: [f64; 2]) -> [f64; 3] {
        let q = self.map.normalized(p);
        self.map.world3(q[0], q[1])
    }

    /// First-order distance (metres) from a world point to minor `k`'s curve.
    pub fn minor_distance(&self, k: usize, p: [f64; 2]) -> f64 {
        curve_distance(&self.polys[k], self.map.normalized(p)) * self.map.scale
    }

    /// An arc's label with the cables of its minor, 1-based as in the figures:
    /// `minor 12 (cables 1, 2, 4, 5, 6, 8)`, or `box xmin`.
    ///
    /// ```
    /// use cdpr_boundary::{builtin, compute_slice, SliceSpec};
    ///
    /// let s = compute_slice(&builtin("point-triangle").unwrap(), &SliceSpec::planar()).unwrap();
    /// let arc = &s.workspace.regions[0].outer[0];
    /// assert!(s.label_cables(&arc.label).starts_with("minor "));
    /// assert!(s.label_cables(&arc.label).contains("(cables "));
    /// ```
    pub fn label_cables(&self, label: &ArcLabel) -> String {
        match label {
            ArcLabel::Minor(k) => match self.minors.get(*k) {
                Some(m) => {
                    let c: Vec<String> = m.cables.iter().map(|c| c.to_string()).collect();
                    format!("minor {k} (cables {})", c.join(", "))
                }
                None => label.to_string(),
            },
            ArcLabel::Box(_) => label.to_string(),
        }
    }

    /// Length of the box diagonal, metres.
    pub fn diagonal(&self) -> f64 {
        norm2(
            self.bounds[0][1] - self.bounds[0][0],
            self.bounds[1][1] - self.bounds[1][0],
        )
    }
}

fn to_world_regions(r: Regions, map: &PlaneMap) -> Regions {
    let w = |p: [f64; 2]| map.world2(p);
    let arcs = |v: Vec<Arc>| -> Vec<Arc> {
        v.into_iter()
            .map(|a| Arc {
                label: a.label,
                points: a.points.into_iter().map(w).collect(),
            })
            .collect()
    };
    let s2 = map.scale * map.scale;
    Regions {
        regions: r
            .regions
            .into_iter()
            .map(|g| Region {
                outer: arcs(g.outer),
                holes: g.holes.into_iter().map(arcs).collect(),
                area: g.area * s2,
            })
            .collect(),
        area: r.area * s2,
        corners: r.corners.into_iter().map(|(p, k)| (w(p), k)).collect(),
    }
}

/// The free axes and box of a slice request.
fn plane_of(robot: &Robot, spec: &SliceSpec) -> Result<([usize; 2], [[f64; 2]; 2]), SliceError> {
    let axes = match (robot.kind.dim(), spec.fixed) {
        (2, None) => [0, 1],
        (2, Some((a, _))) => {
            return Err(SliceError::AxisNotAllowed {
                robot: robot.name.clone(),
                kind: robot.kind,
                axis: a,
            })
        }
        (_, None) => {
            return Err(SliceError::AxisMissing {
                robot: robot.name.clone(),
                kind: robot.kind,
            })
        }
        (_, Some((a, v))) => {
            if !v.is_finite() {
                return Err(SliceError::NotFinite {
                    what: "slice value",
                    value: v,
                });
            }
            match a {
                Axis::X => [1, 2],
                Axis::Y => [0, 2],
                Axis::Z => [0, 1],
            }
        }
    };
    let bounds = match spec.bounds {
        Some(b) => [[b[0], b[1]], [b[2], b[3]]],
        None => {
            let anchor = robot.anchor_box();
            let rb = robot.bounds;
            let pick = |a: usize| rb.and_then(|b| b.axis(a)).unwrap_or(anchor[a]);
            [pick(axes[0]), pick(axes[1])]
        }
    };
    for (i, b) in bounds.iter().enumerate() {
        if !(b[0].is_finite() && b[1].is_finite() && b[1] > b[0]) {
            return Err(SliceError::EmptyBounds {
                axis: Axis::ALL[axes[i]],
                lo: b[0],
                hi: b[1],
            });
        }
    }
    Ok((axes, bounds))
}

/// The geometry of a slice request: free axes, box, normalized map and orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlicePlane {
    /// The two free axes.
    pub axes: [usize; 2],
    /// The box in the free axes.
    pub bounds: [[f64; 2]; 2],
    /// Normalized ↔ world map.
    pub map: PlaneMap,
    /// The box in normalized coordinates.
    pub rect: Rect,
    /// The orientation the robot's kind uses.
    pub orientation: [f64; 3],
}

impl SlicePlane {
    /// The box diagonal, metres.
    pub fn diagonal(&self) -> f64 {
        norm2(
            self.bounds[0][1] - self.bounds[0][0],
            self.bounds[1][1] - self.bounds[1][0],
        )
    }
}

/// The part of the box `bounds` (free axes `axes`, fixed axis at `fixed_value`) that can hold
/// wrench-closed positions: the box cut to the effective anchors' bounding box enlarged by
/// [`HULL_MARGIN`]. `None` when nothing of the slice can be in the workspace.
pub fn analysis_bounds(
    frame: &Frame,
    axes: [usize; 2],
    bounds: [[f64; 2]; 2],
    fixed_value: f64,
) -> Option<[[f64; 2]; 2]> {
    let pts = frame.effective_anchors();
    let dim = frame.kind().dim();
    let mut hull = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
    for p in &pts {
        for k in 0..3 {
            hull[k][0] = hull[k][0].min(p[k]);
            hull[k][1] = hull[k][1].max(p[k]);
        }
    }
    if dim == 3 {
        let fixed = 3 - axes[0] - axes[1];
        // The open hull meets the plane only strictly between the anchors' extremes.
        if !(fixed_value > hull[fixed][0] && fixed_value < hull[fixed][1]) {
            return None;
        }
    }
    let extent = (0..dim)
        .map(|k| hull[k][1] - hull[k][0])
        .fold(0.0, f64::max);
    if !(extent > 0.0) {
        return None;
    }
    let margin = HULL_MARGIN * extent;
    let mut out = bounds;
    for (i, &a) in axes.iter().enumerate() {
        out[i][0] = bounds[i][0].max(hull[a][0] - margin);
        out[i][1] = bounds[i][1].min(hull[a][1] + margin);
        if !(out[i][1] > out[i][0]) {
            return None;
        }
    }
    Some(out)
}

/// The total length of the loops of `regions` (their polylines).
fn boundary_length(regions: &Regions) -> f64 {
    regions
        .regions
        .iter()
        .flat_map(|r| std::iter::once(&r.outer).chain(r.holes.iter()))
        .flat_map(|l| arrangement::chord_lengths(l))
        .sum()
}

/// The offset along the fixed axis from the slice `map` to the plane where minor `k` vanishes
/// identically: Newton's method on its slice polynomial P(v) = (v − v0)·Q(v), least squares over
/// the coefficients, with central differences of width `1e-3 · size` and then `1e-5 · size`
/// (two steps reach rounding when the minor is smooth in v). `None` when P does not change.
fn degenerate_plane_distance(
    frame: &Frame,
    set: &MinorSet,
    map: &PlaneMap,
    robot: &Robot,
    k: usize,
    size: f64,
) -> Option<f64> {
    let at = |v: f64| {
        let m = PlaneMap {
            fixed_value: v,
            ..*map
        };
        let sp = SlicePolys::new(frame, set, &m, robot.kind.minor_degree());
        (sp.polys[k], sp.magnitude[k].max(f64::MIN_POSITIVE))
    };
    let poly_at = |v: f64| at(v).0;
    let (start, _) = at(map.fixed_value);
    let mut v = map.fixed_value;
    for h in [1e-3 * size, 1e-5 * size] {
        let (p, lo, hi) = (poly_at(v), poly_at(v - h), poly_at(v + h));
        let (mut pq, mut qq) = (0.0, 0.0);
        for ((a, l), u) in p.c.iter().zip(&lo.c).zip(&hi.c) {
            let d = (u - l) / (2.0 * h);
            pq += a * d;
            qq += d * d;
        }
        if !(qq > 0.0) {
            return None;
        }
        v -= pq / qq;
    }
    if !v.is_finite() {
        return None;
    }
    // Only a plane where the minor does vanish (to rounding) counts: a minor small everywhere
    // (cables whose anchors nearly coincide) has no such plane, and Newton's step goes nowhere.
    let (end, magnitude) = at(v);
    let (end, start) = (end.max_coefficient(), start.max_coefficient());
    let vanishes = end <= 1e2 * ROUNDING_RELATIVE * magnitude
        && (end <= 1e-3 * start || end <= ROUNDING_RELATIVE * magnitude);
    vanishes.then_some(v - map.fixed_value)
}

/// The normalized map and box of the analysis box `bounds`.
fn normalized_plane(axes: [usize; 2], bounds: [[f64; 2]; 2], fixed_value: f64) -> (PlaneMap, Rect) {
    let center = [
        (bounds[0][0] + bounds[0][1]) / 2.0,
        (bounds[1][0] + bounds[1][1]) / 2.0,
    ];
    let scale = ((bounds[0][1] - bounds[0][0]) / 2.0).max((bounds[1][1] - bounds[1][0]) / 2.0);
    let map = PlaneMap {
        free: axes,
        fixed: 3 - axes[0] - axes[1],
        fixed_value,
        center,
        scale,
    };
    let rect = Rect {
        lo: map.normalized([bounds[0][0], bounds[1][0]]),
        hi: map.normalized([bounds[0][1], bounds[1][1]]),
    };
    (map, rect)
}

/// Checks a request and sets up its plane.
pub fn slice_plane(robot: &Robot, spec: &SliceSpec) -> Result<SlicePlane, SliceError> {
    if let Some(v) = spec.orientation_deg.iter().find(|v| !v.is_finite()) {
        return Err(SliceError::NotFinite {
            what: "orientation",
            value: *v,
        });
    }
    let (axes, bounds) = plane_of(robot, spec)?;
    let (map, rect) = normalized_plane(axes, bounds, spec.fixed.map(|f| f.1).unwrap_or(0.0));
    Ok(SlicePlane {
        axes,
        bounds,
        map,
        rect,
        orientation: effective_orientation(robot.kind, spec.orientation_deg),
    })
}

/// The orientation as reported: `[a, b, g]` spatial, `[phi]` planar, `[]` point kinds.
pub fn reported_orientation(kind: RobotKind, orientation: [f64; 3]) -> Vec<f64> {
    match kind {
        RobotKind::Spatial => orientation.to_vec(),
        RobotKind::Planar => vec![orientation[2]],
        _ => Vec::new(),
    }
}

/// Removes from `p` every factor that is a side of `rect`, keeping the sign inside the box: a
/// side's line has one strict sign in the open box, so the quotient (sign-corrected) has the sign
/// of `p` there, and its curve is `p`'s curve without the side. A side is a factor when `p`
/// vanishes on it to within `eps` (its rounding) and to [`SIDE_FACTOR_RELATIVE`] of its largest
/// coefficient, or, when `snap > 0`, when `p`'s curve lies
/// within `snap` (normalized distance) of the side all along it (`|p| ≤ snap·|∂p/∂n|` at
/// [`SIDE_SAMPLES`] points): the sliver between such a curve and the side is below the
/// tolerance and below what the minors' signs resolve. Returns the polynomial and how many sides
/// were removed.
pub fn strip_box_sides(p: &Poly2, rect: &Rect, eps: f64, snap: f64) -> (Poly2, usize) {
    let mut q = *p;
    let mut removed = 0;
    // (axis, value, sign of the line x_axis - value inside the box)
    let sides = [
        (0, rect.lo[0], 1.0),
        (0, rect.hi[0], -1.0),
        (1, rect.lo[1], 1.0),
        (1, rect.hi[1], -1.0),
    ];
    let near_side = |q: &Poly2, axis: usize, at: f64| {
        let (lo, hi) = (rect.lo[1 - axis], rect.hi[1 - axis]);
        (0..=SIDE_SAMPLES).all(|i| {
            let t = lo + (hi - lo) * i as f64 / SIDE_SAMPLES as f64;
            let (u, v) = if axis == 0 { (at, t) } else { (t, at) };
            let (f, fu, fv) = q.grad(u, v);
            let normal = if axis == 0 { fu } else { fv };
            f.abs() <= snap * normal.abs()
        })
    };
    'outer: while removed < 3 {
        for &(axis, at, sign) in &sides {
            // Rounding is measured against the minor's magnitude; a faint minor (a plane a hair
            // off a degenerate one) can be that small everywhere, so a side counts as a factor
            // only where the minor is also small on it against its own coefficients.
            let zero = eps.min(SIDE_FACTOR_RELATIVE * q.max_coefficient());
            let quotient = q.divide_line(axis, at, zero).or_else(|| {
                (snap > 0.0 && near_side(&q, axis, at))
                    .then(|| q.divide_line(axis, at, f64::INFINITY))
                    .flatten()
            });
            if let Some(mut d) = quotient {
                if sign < 0.0 {
                    d.c.iter_mut().for_each(|c| *c = -*c);
                }
                q = d;
                removed += 1;
                continue 'outer;
            }
        }
        break;
    }
    (q, removed)
}

/// Points along a side at which [`strip_box_sides`] checks that a curve stays near the side.
pub const SIDE_SAMPLES: usize = 16;

/// A slice in which nothing can be wrench-closed (the plane misses the effective anchors' open
/// hull): every minor listed, no curve, every region empty.
fn empty_slice(
    robot: &Robot,
    spec: &SliceSpec,
    set: MinorSet,
    plane: &SlicePlane,
    tol: f64,
    t0: Instant,
) -> SliceResult {
    let minors = set
        .minors
        .iter()
        .enumerate()
        .map(|(k, cols)| MinorCurve {
            id: k,
            cables: cols.iter().map(|c| c + 1).collect(),
            degree: 0,
            identically_zero: false,
            branches: Vec::new(),
        })
        .collect();
    let sub_robots = set
        .sub_robots
        .iter()
        .map(|s| SubRobotRegion {
            cables: s.cables.iter().map(|c| c + 1).collect(),
            removed: s.removed(set.m).iter().map(|c| c + 1).collect(),
            regions: Regions::default(),
        })
        .collect();
    SliceResult {
        robot: robot.name.clone(),
        kind: robot.kind,
        axes: plane.axes.map(|a| Axis::ALL[a]),
        fixed: spec.fixed.filter(|_| robot.kind.dim() == 3),
        orientation_deg: reported_orientation(robot.kind, plane.orientation),
        bounds: plane.bounds,
        analysis_bounds: None,
        tolerance: tol,
        minors,
        intersections: Vec::new(),
        sub_robots,
        workspace: Regions::default(),
        faces: Vec::new(),
        stats: SliceStats {
            elapsed_ms: t0.elapsed().as_secs_f64() * 1e3,
            ..SliceStats::default()
        },
        map: plane.map,
        polys: vec![Poly2 { c: [0.0; 10] }; set.minors.len()],
        minor_set: set,
        degenerate: None,
    }
}

/// A robot prepared for slicing at one orientation: its rotated attachments and its minors and
/// sub-robots, built once and reused by every [`SliceContext::slice`] (a stack of slices, a
/// sweep over heights, a batch over many boxes).
///
/// ```
/// use cdpr_boundary::{builtin, SliceContext, SliceSpec};
///
/// let robot = builtin("kntu8").unwrap();
/// let ctx = SliceContext::new(&robot, [0.0; 3]).unwrap();
/// let areas: Vec<f64> = [-0.1, -0.05, 0.0]
///     .iter()
///     .map(|&z| ctx.slice(&SliceSpec::z(z)).unwrap().workspace.area)
///     .collect();
/// assert!(areas.iter().all(|&a| a > 0.0));
/// ```
#[derive(Debug, Clone)]
pub struct SliceContext {
    robot: Robot,
    orientation_deg: [f64; 3],
    frame: Frame,
    set: MinorSet,
}

impl SliceContext {
    /// Prepares `robot` at `orientation_deg` (`[a, b, g]`, degrees; planar kinds use g as phi,
    /// point kinds ignore it). Fails when an angle is not finite or the robot has more minors or
    /// sub-robots than the limits allow.
    pub fn new(robot: &Robot, orientation_deg: [f64; 3]) -> Result<SliceContext, SliceError> {
        if let Some(v) = orientation_deg.iter().find(|v| !v.is_finite()) {
            return Err(SliceError::NotFinite {
                what: "orientation",
                value: *v,
            });
        }
        let orientation = effective_orientation(robot.kind, orientation_deg);
        Ok(SliceContext {
            robot: robot.clone(),
            orientation_deg,
            frame: Frame::new(robot, orientation),
            set: MinorSet::new(robot.cable_count(), robot.dof())?,
        })
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The orientation it was prepared at, degrees, as given.
    pub fn orientation_deg(&self) -> [f64; 3] {
        self.orientation_deg
    }

    /// Its minors and sub-robots.
    pub fn minor_set(&self) -> &MinorSet {
        &self.set
    }

    /// Computes one slice at the context's orientation: a spec left at zero rotation (the
    /// builders' default) takes it, so the orientation is given once. A spec with another
    /// nonzero orientation (after the robot kind's reduction: a planar robot compares phi only, a
    /// point mass nothing) is refused with [`SliceError::OrientationMismatch`].
    pub fn slice(&self, spec: &SliceSpec) -> Result<SliceResult, SliceError> {
        let kind = self.robot.kind;
        let inherited;
        let spec = if spec.orientation_deg == [0.0; 3] {
            inherited = SliceSpec {
                orientation_deg: self.orientation_deg,
                ..spec.clone()
            };
            &inherited
        } else {
            spec
        };
        let (want, have) = (
            effective_orientation(kind, spec.orientation_deg),
            effective_orientation(kind, self.orientation_deg),
        );
        if want != have && spec.orientation_deg.iter().all(|v| v.is_finite()) {
            return Err(SliceError::OrientationMismatch {
                context: reported_orientation(kind, have),
                requested: reported_orientation(kind, want),
            });
        }
        slice_prepared(&self.robot, &self.frame, self.set.clone(), spec, true, 1)
    }
}

/// Computes one slice of `robot` (see [`SliceContext`] to compute many at one orientation).
///
/// ```
/// use cdpr_boundary::{builtin, compute_slice, Axis, SliceSpec};
///
/// let robot = builtin("point-tetra").unwrap();
/// // The slice x = 0.25 of the open tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1).
/// let spec = SliceSpec { fixed: Some((Axis::X, 0.25)), ..SliceSpec::z(0.0) };
/// let slice = compute_slice(&robot, &spec).unwrap();
/// assert_eq!(slice.axes, [Axis::Y, Axis::Z]);
/// assert!((slice.workspace.area - 0.75 * 0.75 / 2.0).abs() < 1e-12);
/// ```
pub fn compute_slice(robot: &Robot, spec: &SliceSpec) -> Result<SliceResult, SliceError> {
    compute_slice_jobs(robot, spec, 1)
}

/// [`compute_slice`] on up to `jobs` threads: the minors' curves are traced, their intersections
/// found and the arcs classified in parallel (see [`default_slice_jobs`] for when that pays).
/// The result is the same for any `jobs`, to the last bit.
///
/// ```
/// use cdpr_boundary::{builtin, compute_slice, compute_slice_jobs, SliceSpec};
///
/// let robot = builtin("kntu8").unwrap();
/// let one = compute_slice(&robot, &SliceSpec::z(-0.05)).unwrap();
/// let two = compute_slice_jobs(&robot, &SliceSpec::z(-0.05), 2).unwrap();
/// assert_eq!(one.workspace, two.workspace);
/// ```
pub fn compute_slice_jobs(
    robot: &Robot,
    spec: &SliceSpec,
    jobs: usize,
) -> Result<SliceResult, SliceError> {
    // As SliceContext::new then slice, without copying the robot and the minors.
    let plane = slice_plane(robot, spec)?;
    let frame = Frame::new(robot, plane.orientation);
    let set = MinorSet::new(robot.cable_count(), robot.dof())?;
    slice_prepared(robot, &frame, set, spec, true, jobs.max(1))
}

/// Threads a slice uses by default: one below [`PARALLEL_CABLES`] cables (the work of a slice
/// of 8 cables, a few milliseconds, gains nothing from threads that cost tens of microseconds to
/// start for each phase), else the machine's cores.
pub fn default_slice_jobs(cables: usize) -> usize {
    if cables < PARALLEL_CABLES {
        1
    } else {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    }
}

/// Minors traced per round of a slice's parallel tracing: the vertex limit and a failed trace
/// are seen after each round, so a slice that exceeds the limit stops within a round.
const TRACE_ROUND: usize = 128;

/// From this many cables up a slice uses every core by default ([`default_slice_jobs`]): at 12
/// cables a slice takes some hundreds of milliseconds, most of it in the parallel phases.
pub const PARALLEL_CABLES: usize = 12;

/// One slice with the frame and minors prepared (`set` as [`MinorSet::new`] makes it for the
/// robot). A slice that contradicts itself is traced again, finer, at each of [`RETRACE`]
/// times the trace tolerance (no finer than [`NEAR_DEGENERATE_FLOOR`] of the box, and 0 is that
/// floor), and the first that passes every check is the answer: the checks decide, not the
/// retrace, and a slice no retrace makes consistent is refused with the first trace's
/// contradiction, unless it lies nearer a degenerate plane than [`NEAR_DEGENERATE_PROBE`] of the
/// box: then it is the slice in that plane when the workspace is continuous through it (as for
/// a faint minor, below), else refused as [`SliceError::NearDegenerate`].
fn slice_prepared(
    robot: &Robot,
    frame: &Frame,
    set: MinorSet,
    spec: &SliceSpec,
    may_snap: bool,
    jobs: usize,
) -> Result<SliceResult, SliceError> {
    let t0 = Instant::now();
    let snap = if may_snap { Snap::Faint } else { Snap::No };
    let first = match slice_traced(robot, frame, set, spec, snap, 1.0, jobs) {
        Err(SliceError::Inconsistent(e)) => e,
        r => return r,
    };
    for refine in RETRACE {
        let set = MinorSet::new(robot.cable_count(), robot.dof())?;
        match slice_traced(robot, frame, set, spec, snap, refine, jobs) {
            // A retrace is taken only when it is clean: every check passed and no continuation
            // run stopped short.
            Ok(mut r) if r.stats.stuck_ends == 0 => {
                r.stats.retraced_after = Some(first);
                r.stats.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
                return Ok(r);
            }
            Ok(_) | Err(SliceError::Inconsistent(_)) => {}
            // A finer trace the limits refuse (too many vertices): the first contradiction is
            // the answer, not a complaint about a tolerance the user did not ask for.
            Err(_) => break,
        }
    }
    if may_snap {
        // Nearer a degenerate plane than the probes, where no trace passed its checks: the
        // slice in the plane if the workspace is continuous through it, else a refusal that
        // says so (`SliceError::NearDegenerate`); with no such plane, the contradiction.
        let set = MinorSet::new(robot.cable_count(), robot.dof())?;
        match slice_traced(robot, frame, set, spec, Snap::Near, 1.0, jobs) {
            Ok(mut r)
                if r.degenerate
                    .as_ref()
                    .is_some_and(|d| d.snapped_from.is_some()) =>
            {
                r.stats.retraced_after = Some(first);
                r.stats.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
                return Ok(r);
            }
            Err(e @ SliceError::NearDegenerate { .. }) => return Err(e),
            _ => {}
        }
    }
    Err(SliceError::Inconsistent(first))
}

/// When a slice near a plane where minors vanish identically is taken in that plane instead.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Snap {
    /// Never: the slices in and beside the plane that decide a snap.
    No,
    /// When a minor too faint to trace apart shows the plane much closer than the probes
    /// ([`NEAR_DEGENERATE_PROBE`]).
    Faint,
    /// Whenever the plane is nearer than the probes: after every trace of the slice asked for
    /// failed its checks there (curves a hair apart, minors that vanish there to second order
    /// below rounding).
    Near,
}

/// One trace of a slice, with the trace tolerance multiplied by `refine` (≤ 1).
fn slice_traced(
    robot: &Robot,
    frame: &Frame,
    set: MinorSet,
    spec: &SliceSpec,
    snap: Snap,
    refine: f64,
    jobs: usize,
) -> Result<SliceResult, SliceError> {
    let t0 = Instant::now();
    let plane = slice_plane(robot, spec)?;
    let SlicePlane {
        axes,
        bounds,
        orientation,
        ..
    } = plane;
    let diag = plane.diagonal();
    let fixed_value = plane.map.fixed_value;
    let work = analysis_bounds(frame, axes, bounds, fixed_value);
    // The default tolerance is relative to the part of the box that can hold the workspace, so
    // that a box much larger than the robot does not coarsen its boundary.
    let work_diag = work.map_or(diag, |w| norm2(w[0][1] - w[0][0], w[1][1] - w[1][0]));
    let tol = spec
        .tolerance
        .unwrap_or(DEFAULT_TOLERANCE_FRACTION * work_diag);
    if !(tol.is_finite() && tol > 0.0) || tol < MIN_TOLERANCE_FRACTION * work_diag {
        return Err(SliceError::ToleranceTooSmall {
            tolerance: tol,
            min: MIN_TOLERANCE_FRACTION * work_diag,
        });
    }
    if tol > MAX_TOLERANCE_FRACTION * diag {
        return Err(SliceError::ToleranceTooLarge {
            tolerance: tol,
            max: MAX_TOLERANCE_FRACTION * diag,
        });
    }
    let Some(work) = work else {
        return Ok(empty_slice(robot, spec, set, &plane, tol, t0));
    };
    let (map, rect) = normalized_plane(axes, work, fixed_value);
    let scale = map.scale;
    let sp = SlicePolys::new(frame, &set, &map, robot.kind.minor_degree());
    let mut opts = TraceOptions {
        tolerance: tol.min(MAX_TRACE_FRACTION * work_diag) / scale,
        max_points: MAX_POINTS,
    };
    // Near a plane where a minor vanishes identically the curves of minors that coincide there
    // run closer together than the requested tolerance resolves: they are traced finer.
    let relative: Vec<f64> = (0..set.minors.len())
        .map(|k| sp.polys[k].max_coefficient() / sp.magnitude[k].max(f64::MIN_POSITIVE))
        .collect();
    let smallest = (0..set.minors.len())
        .filter(|&k| relative[k] > IDENTICALLY_ZERO)
        .min_by(|&a, &b| relative[a].total_cmp(&relative[b]));
    let near = smallest.filter(|&k| relative[k] * work_diag < opts.tolerance * scale);
    // Minors too small to trace apart but above rounding: the plane is a hair off a degenerate one.
    let faint = (0..set.minors.len())
        .filter(|&k| relative[k] > ROUNDING_RELATIVE && relative[k] < NEAR_DEGENERATE_FLOOR)
        .min_by(|&a, &b| relative[a].total_cmp(&relative[b]));
    let offset = faint.or(near).and_then(|k| {
        spec.fixed.filter(|_| robot.kind.dim() == 3)?;
        degenerate_plane_distance(frame, &set, &map, robot, k, work_diag)
    });
    // Near a plane only when one was found where that minor vanishes, and it cuts the anchors'
    // hull: a plane on the hull's boundary (ipanema1's z = 0, anchors on the box's floor) holds no
    // workspace, and the slices beside it are traced as asked.
    let found = offset;
    let offset = offset.filter(|&off| {
        spec.fixed
            .is_some_and(|(_, v)| analysis_bounds(frame, axes, bounds, v + off).is_some())
    });
    let near = near.filter(|_| offset.is_some());
    let snap_here = match snap {
        Snap::No => false,
        Snap::Faint => faint.is_some(),
        Snap::Near => true,
    };
    if let (Some(off), Some((axis, value)), true) = (offset, spec.fixed, snap_here) {
        // The plane through anchors, when the estimate is that close to one.
        let mut plane = value + off;
        let a = axis.index();
        if let Some(c) = robot
            .cables
            .iter()
            .map(|c| c.base[a])
            .filter(|c| (c - plane).abs() <= NEAR_DEGENERATE_FLOOR * work_diag)
            .min_by(|x, y| (x - plane).abs().total_cmp(&(y - plane).abs()))
        {
            plane = c;
        }
        // Closer to the degenerate plane than its curves can be told apart: the slice is taken
        // in it, provided the slice a hundred floors off it on the requested side (traced finer,
        // apart) agrees with it: the workspace is then continuous through the plane to the
        // tolerance. Where they differ (the plane is part of the workspace's boundary) no answer
        // is guessed.
        // Only a plane much closer than the probes is taken in the degenerate one; farther,
        // the slice is traced as asked at the finest trace tolerance (and when no such trace
        // passes its checks, any plane nearer than the probes: `Snap::Near`).
        let distance = (value - plane).abs();
        let close = match snap {
            Snap::Near => distance < NEAR_DEGENERATE_PROBE * work_diag,
            _ => distance <= 1e-2 * NEAR_DEGENERATE_PROBE * work_diag,
        };
        if close && analysis_bounds(frame, axes, bounds, plane).is_some() {
            let at = |v: f64| SliceSpec {
                fixed: Some((axis, v)),
                ..spec.clone()
            };
            let side = if value >= plane { 1.0 } else { -1.0 };
            let probe_value = plane + side * NEAR_DEGENERATE_PROBE * work_diag;
            let mut r = slice_prepared(robot, frame, set.clone(), &at(plane), false, jobs)?;
            let probe = slice_prepared(robot, frame, set.clone(), &at(probe_value), false, jobs)?;
            let far = slice_prepared(
                robot,
                frame,
                set,
                &at(2.0 * probe_value - plane),
                false,
                jobs,
            )?;
            let perimeter = boundary_length(&r.workspace).max(boundary_length(&probe.workspace));
            let slack = 2.0 * tol * perimeter + AREA_SLACK * work_diag * work_diag;
            // Continuous: the change from the plane to the probe is no jump (no larger than the
            // next step out, as for an area that varies smoothly), and scaled to the requested
            // distance it is within the tolerance.
            let jump = (r.workspace.area - probe.workspace.area).abs();
            let step = (probe.workspace.area - far.workspace.area).abs();
            let reach = (value - plane).abs() / (probe_value - plane).abs();
            if !(jump <= 3.0 * step + slack && reach * jump <= slack) {
                return Err(SliceError::NearDegenerate {
                    axis,
                    value,
                    plane,
                    area: r.workspace.area,
                    probe: probe_value,
                    probe_area: probe.workspace.area,
                });
            }
            if let Some(d) = r.degenerate.as_mut() {
                d.snapped_from = Some(value);
                d.distance = Some((plane - value).abs());
            }
            r.stats.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
            return Ok(r);
        }
    }
    if let Some(k) = near {
        let fine = (NEAR_DEGENERATE_REFINE * relative[k]).max(NEAR_DEGENERATE_FLOOR) * work_diag;
        opts.tolerance = opts.tolerance.min(fine / scale);
    }
    if refine < 1.0 {
        let floor = NEAR_DEGENERATE_FLOOR * work_diag / scale;
        opts.tolerance = (opts.tolerance * refine).max(floor.min(opts.tolerance));
    }
    // Refuse before tracing when the tolerance asks for more vertices than MAX_VERTICES: a curve
    // with curvature radius about the box needs steps of sqrt(8·tol·size).
    let size = rect.size();
    let step = (size * MAX_STEP_FRACTION).min((8.0 * opts.tolerance * size).sqrt());
    let estimate = set.minors.len() as f64 * 2.0 * size / step;
    if estimate > MAX_VERTICES as f64 {
        return Err(SliceError::TooManyVertices {
            tolerance: tol,
            estimate,
            minors: set.minors.len(),
        });
    }
    let mut total_points = 0usize;
    let mut stuck_ends = 0usize;
    let mut minors = Vec::with_capacity(set.minors.len());
    let mut nbranches = Vec::with_capacity(set.minors.len());
    let mut polys: Vec<Poly2> = Vec::with_capacity(set.minors.len());
    // Each minor's curve on its own (in parallel with `jobs`), a round of TRACE_ROUND minors at a
    // time, then taken in order: the first failure, and the vertex limit, are met where one
    // thread meets them, at most a round's work later.
    let trace_one = |k: usize| {
        let noise = IDENTICALLY_ZERO * sp.magnitude[k];
        let zero = sp.polys[k].max_coefficient() <= noise;
        if zero {
            return (zero, Poly2 { c: [0.0; 10] }, Ok((Vec::new(), 0)));
        }
        // A side is divided out when the minor vanishes on it to rounding, or its curve lies
        // within a sliver of SIDE_SNAP tolerances of it along the whole side.
        let p = strip_box_sides(&sp.polys[k], &rect, noise, SIDE_SNAP * opts.tolerance).0;
        let branches = trace_curve(&p, &rect, &opts);
        (zero, p, branches)
    };
    let nm = set.minors.len();
    for round in (0..nm).step_by(TRACE_ROUND) {
        let len = TRACE_ROUND.min(nm - round);
        let traced = crate::parallel::map_indexed(len, jobs, 4, |i| trace_one(round + i));
        for (k, (zero, p, branches)) in (round..).zip(traced) {
            let (branches, stuck) = branches?;
            stuck_ends += stuck;
            total_points += branches.iter().map(|b| b.points.len()).sum::<usize>();
            if total_points > MAX_VERTICES {
                return Err(SliceError::TooManyVertices {
                    tolerance: tol,
                    estimate: total_points as f64,
                    minors: set.minors.len(),
                });
            }
            minors.push(MinorCurve {
                id: k,
                cables: set.minors[k].iter().map(|c| c + 1).collect(),
                degree: if zero {
                    0
                } else {
                    sp.polys[k].degree(DEGREE_ZERO)
                },
                identically_zero: zero,
                branches: Vec::new(),
            });
            nbranches.push(branches);
            polys.push(p);
        }
    }
    let arr = arrangement::build(
        &set,
        &polys,
        &nbranches,
        &rect,
        opts.tolerance,
        spec.faces,
        jobs,
    );
    for (m, bs) in minors.iter_mut().zip(nbranches) {
        m.branches = bs
            .into_iter()
            .map(|b| Branch {
                closed: b.closed,
                points: b.points.into_iter().map(|q| map.world2(q)).collect(),
            })
            .collect();
    }
    let intersections: Vec<SliceIntersection> = arr
        .intersections
        .iter()
        .map(|i| SliceIntersection {
            minors: i.minors,
            point: map.world2(i.point),
            active: i.active,
        })
        .collect();
    let workspace = to_world_regions(arr.workspace, &map);
    let sub_robots = set
        .sub_robots
        .iter()
        .zip(arr.sub_robots)
        .map(|(s, r)| SubRobotRegion {
            cables: s.cables.iter().map(|c| c + 1).collect(),
            removed: s.removed(set.m).iter().map(|c| c + 1).collect(),
            regions: to_world_regions(r, &map),
        })
        .collect();
    let vertices = workspace
        .regions
        .iter()
        .flat_map(|r| std::iter::once(&r.outer).chain(r.holes.iter()))
        .flat_map(|l| l.iter())
        .map(|a| a.points.len().saturating_sub(1))
        .sum();
    let stats = SliceStats {
        curves: minors.iter().filter(|m| !m.branches.is_empty()).count(),
        branches: minors.iter().map(|m| m.branches.len()).sum(),
        intersections: intersections.len(),
        active_intersections: intersections.iter().filter(|i| i.active).count(),
        vertices,
        stuck_ends,
        joined_ends: arr.anomalies.joined_ends,
        open_chains: arr.anomalies.open_chains,
        short_open_chains: arr.anomalies.short_open_chains,
        sliver_holes: arr.anomalies.sliver_holes,
        trace_tolerance: opts.tolerance * scale,
        retraced_after: None,
        elapsed_ms: 0.0,
    };
    if arr.anomalies.union_open_chains > 0 && polys.iter().any(|p| p.max_coefficient() == 0.0) {
        return Err(Inconsistency::OpenChainOnDegeneratePlane {
            count: arr.anomalies.union_open_chains,
        }
        .into());
    }
    if arr.anomalies.orphan_holes > 0 {
        return Err(Inconsistency::OrphanHole {
            count: arr.anomalies.orphan_holes,
        }
        .into());
    }
    let orientation_deg = reported_orientation(robot.kind, orientation);
    let mut result = SliceResult {
        robot: robot.name.clone(),
        kind: robot.kind,
        axes: axes.map(|a| Axis::ALL[a]),
        fixed: spec.fixed.filter(|_| robot.kind.dim() == 3),
        orientation_deg,
        bounds,
        analysis_bounds: Some(work),
        tolerance: tol,
        minors,
        intersections,
        sub_robots,
        workspace,
        faces: arr
            .faces
            .into_iter()
            .map(|f| Face {
                boundary: f
                    .boundary
                    .into_iter()
                    .map(|x| Arc {
                        label: x.label,
                        points: x.points.into_iter().map(|q| map.world2(q)).collect(),
                    })
                    .collect(),
                count: f.count,
                area: f.area * map.scale * map.scale,
            })
            .collect(),
        stats,
        map,
        polys,
        minor_set: set,
        degenerate: None,
    };
    let zero_sets: Vec<Vec<usize>> = result
        .minors
        .iter()
        .filter(|m| m.identically_zero)
        .map(|m| m.cables.clone())
        .collect();
    if found.is_some() || !zero_sets.is_empty() {
        result.degenerate = Some(Degeneracy {
            identically_zero: zero_sets,
            smallest_relative_minor: smallest
                .map(|k| (result.minors[k].cables.clone(), relative[k])),
            distance: found.map(f64::abs),
            trace_tolerance: opts.tolerance * scale,
            snapped_from: None,
        });
    }
    check_slice(&result, frame, opts.tolerance * scale)?;
    result.stats.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(result)
}

/// The slice plane in words: `slice z = -0.05 m`, or `planar` for the robots without a fixed axis.
pub fn plane_label(fixed: Option<(Axis, f64)>, planar: &str) -> String {
    match fixed {
        Some((a, v)) => format!("slice {a} = {v} m"),
        None => planar.to_string(),
    }
}

/// The orientation in words, each angle followed by `each` and the list by `after`:
/// `, orientation (a°, b°, g°)` or `, orientation (a, b, g) deg`; `, phi = g°`; nothing for point
/// masses.
pub fn orientation_label(orientation_deg: &[f64], each: &str, after: &str) -> String {
    match orientation_deg {
        [a, b, g] => format!(", orientation ({a}{each}, {b}{each}, {g}{each}){after}"),
        [phi] => format!(", phi = {phi}{each}{after}"),
        _ => String::new(),
    }
}

impl std::fmt::Display for ArcLabel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ArcLabel::Minor(k) => write!(f, "minor {k}"),
            ArcLabel::Box(s) => write!(f, "box {}", s.as_str()),
        }
    }
}
