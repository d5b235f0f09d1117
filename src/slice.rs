//! One exact planar slice of the constant-orientation workspace: minors → curves → arrangement →
//! union, in world coordinates (metres).
//!
//! A spatial or point-spatial robot is sliced at a fixed x, y or z; a planar or point-planar robot
//! is its (x, y) plane (planar robots at the orientation phi). The result keeps every label the 3-D
//! mesher will need: arcs carry the minor they lie on, corners the pair of minors that meet there.
//!
//! The slice is analysed in the requested box cut to the effective anchors' bounding box (see
//! [`analysis_bounds`]); box sides that are factors of a minor are divided out of it
//! ([`strip_box_sides`]).
//!
//! Guaranteed (with the tolerance `tol` in metres): every polyline vertex lies on its curve to
//! `|Δ|/‖∇Δ‖ ≤ 1e-12 × scale` (scale = half the analysed box's larger side) or within the rounding
//! of Δ there; crossings merged at a multiple point lie within a twentieth of `tol` of every curve
//! through them; every polyline is within `tol` of its curve; every region's membership is decided
//! exactly from minor signs; and the result passed [`check_slice`] (otherwise the error is
//! [`SliceError::Inconsistent`]). Not guaranteed: features smaller than `tol` (a loop of diameter
//! below the tolerance, two intersections closer than it, a sliver between a curve and a box side)
//! may be simplified.

use crate::arrangement::{self, Arc, ArcLabel, Region, Regions};
use crate::error::ErrorClass;
use crate::kinematics::{effective_orientation, Frame};
use crate::minors::norm2;
use crate::minors::{MinorSet, MinorsError, PlaneMap, Poly2, SlicePolys};
use crate::robot::{Robot, RobotKind};
use crate::trace::{
    curve_distance, trace_curve_counted, Branch, Rect, TraceError, TraceOptions, MAX_POINTS,
};
use std::time::Instant;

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
    #[error("robot `{robot}` is {kind}: a slice needs a fixed axis (x, y or z) and its value")]
    AxisMissing {
        /// The robot.
        robot: String,
        /// Its kind.
        kind: RobotKind,
    },
    /// A number of the request is NaN or infinite.
    #[error("{what} {value} is not a finite number")]
    NotFinite {
        /// Which number (`slice value`, `orientation`).
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// A range of the box is empty or not finite.
    #[error("bounds: {axis} range [{lo}, {hi}] must be finite with min < max (a box of zero size has no area)")]
    EmptyBounds {
        /// The axis.
        axis: Axis,
        /// Its lower end.
        lo: f64,
        /// Its upper end.
        hi: f64,
    },
    /// The tolerance is not positive, or finer than double precision can place vertices.
    #[error("tolerance {tolerance} m must be positive and at least {min:.3e} m ({MIN_TOLERANCE_FRACTION:e} × the analysed box's diagonal)")]
    ToleranceTooSmall {
        /// The tolerance asked for.
        tolerance: f64,
        /// The smallest accepted.
        min: f64,
    },
    /// The tolerance is coarser than anything that describes the boundary.
    #[error("tolerance {tolerance} m is above the largest accepted, {max:.4e} m ({MAX_TOLERANCE_FRACTION:e} × the box diagonal)")]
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
    #[error("at ({}, {}), {distance:e} m from the boundary, the sign test says {} but the regions say {}", .point[0], .point[1], if *.closed { "inside" } else { "outside" }, if *.closed { "outside" } else { "inside" })]
    SignTest {
        /// The point.
        point: [f64; 2],
        /// The sign test's verdict.
        closed: bool,
        /// Its distance to the traced boundary.
        distance: f64,
    },
}

/// Default tolerance, as a fraction of the box diagonal: 1e-5 gives curves indistinguishable from
/// exact at any printable size (1e-5 of a 20 cm figure is 2 µm) at about a millisecond a slice.
pub const DEFAULT_TOLERANCE_FRACTION: f64 = 1e-5;

/// Smallest tolerance accepted, as a fraction of the box diagonal: below it the polyline would
/// need more vertices than double precision can place distinctly along a curve.
pub const MIN_TOLERANCE_FRACTION: f64 = 1e-12;

/// The most polyline vertices a slice may emit: beyond it the files would be gigabytes.
pub const MAX_VERTICES: usize = 10_000_000;

/// A minor counts as identically zero on the slice when all its coefficients are below this
/// fraction of its Hadamard bound: rounding in the interpolation is about 1e-15 of that bound.
pub const IDENTICALLY_ZERO: f64 = 1e-11;

/// The analysis box is the request's box cut down to the bounding box of the effective anchors
/// `a_i - R b_i`, enlarged on every side by this fraction of that bounding box's largest side.
/// Every wrench-closed position lies in the open convex hull of those points, so nothing outside
/// can be in the workspace; the margin keeps the workspace strictly inside the analysis box, away
/// from its cut sides. Working in this box makes every relative threshold independent of how
/// much larger than the robot the requested box is.
pub const HULL_MARGIN: f64 = 1.0 / 8.0;

/// The largest tolerance accepted, as a fraction of the box diagonal: a coarser polyline would
/// no longer describe the boundary (at 1e-2 a 1 m box is drawn to 1.4 cm).
pub const MAX_TOLERANCE_FRACTION: f64 = 1e-2;

/// Curves are traced at no coarser than this fraction of the analysis box's diagonal, whatever
/// the tolerance asked for: intersections are found by segment tests padded by the tolerance,
/// and much coarser polylines would pass between nearby crossings. The result then still lies
/// within the requested (larger) tolerance.
pub const MAX_TRACE_FRACTION: f64 = 1e-3;

/// A minor whose curve lies within this many tolerances of a box side along all of it has the
/// side divided out (see [`strip_box_sides`]): the sliver between the curve and the side can
/// neither be drawn nor be resolved reliably from the minors' signs.
pub const SIDE_SNAP: f64 = 1e-3;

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
    /// The axis of index 0, 1 or 2 (anything larger is z).
    pub fn from_index(i: usize) -> Axis {
        match i {
            0 => Axis::X,
            1 => Axis::Y,
            _ => Axis::Z,
        }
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
    /// The fixed axis (0 = x, 1 = y, 2 = z) and its value, metres; `None` for planar kinds.
    pub fixed: Option<(usize, f64)>,
    /// Orientation in degrees `[a, b, g]` (planar kinds use g as phi).
    pub orientation_deg: [f64; 3],
    /// The box in the two free axes, `[min0, max0, min1, max1]`; default: the robot's bounds, else
    /// the anchors' bounding box.
    pub bounds: Option<[f64; 4]>,
    /// Tolerance, metres; default [`DEFAULT_TOLERANCE_FRACTION`] × box diagonal.
    pub tolerance: Option<f64>,
    /// Also compute the arrangement's faces with their sub-robot counts (for `--count`).
    pub faces: bool,
}

impl SliceSpec {
    /// The horizontal slice `z = value` at zero orientation.
    pub fn z(value: f64) -> SliceSpec {
        SliceSpec {
            fixed: Some((2, value)),
            orientation_deg: [0.0; 3],
            bounds: None,
            tolerance: None,
            faces: false,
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
        }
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
    /// Wall time, milliseconds.
    pub elapsed_ms: f64,
}

/// A computed slice.
#[derive(Debug, Clone)]
pub struct SliceResult {
    /// Robot name.
    pub robot: String,
    /// Robot kind.
    pub kind: RobotKind,
    /// The two free axes (indices into [`AXIS_NAMES`]).
    pub axes: [usize; 2],
    /// The fixed axis and value, for spatial kinds.
    pub fixed: Option<(usize, f64)>,
    /// Orientation used, degrees: `[a, b, g]` spatial, `[phi]` planar, `[]` point kinds.
    pub orientation_deg: Vec<f64>,
    /// The box: `[[min0, max0], [min1, max1]]`.
    pub bounds: [[f64; 2]; 2],
    /// The part of the box that was analysed (see [`analysis_bounds`]); `None` when the slice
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
    pub faces: Vec<(Vec<Arc>, usize, f64)>,
    /// Counts and time.
    pub stats: SliceStats,
    /// Normalized ↔ world map.
    pub map: PlaneMap,
    /// Minor polynomials in normalized coordinates (for checks).
    pub polys: Vec<Poly2>,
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
        crate::trace::curve_distance(&self.polys[k], self.map.normalized(p)) * self.map.scale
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
                axis: Axis::from_index(a),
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
                0 => [1, 2],
                1 => [0, 2],
                _ => [0, 1],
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
                axis: Axis::from_index(axes[i]),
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
/// vanishes on it to within `eps` (its rounding), or, when `snap > 0`, when `p`'s curve lies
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
            let quotient = q.divide_line(axis, at, eps).or_else(|| {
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
        axes: plane.axes,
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
    }
}

/// Computes one slice.
pub fn compute_slice(robot: &Robot, spec: &SliceSpec) -> Result<SliceResult, SliceError> {
    let t0 = Instant::now();
    let plane = slice_plane(robot, spec)?;
    let SlicePlane {
        axes,
        bounds,
        orientation,
        ..
    } = plane;
    let diag = plane.diagonal();
    let frame = Frame::new(robot, orientation);
    let set = MinorSet::new(robot.cable_count(), robot.dof())?;
    let fixed_value = plane.map.fixed_value;
    let work = analysis_bounds(&frame, axes, bounds, fixed_value);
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
    let sp = SlicePolys::new(&frame, &set, &map, robot.kind.minor_degree());
    let opts = TraceOptions {
        tolerance: tol.min(MAX_TRACE_FRACTION * work_diag) / scale,
        max_points: MAX_POINTS,
    };
    // Refuse before tracing when the tolerance asks for more vertices than MAX_VERTICES: a curve
    // with curvature radius about the box needs steps of sqrt(8·tol·size).
    let size = rect.size();
    let step = (size * crate::trace::MAX_STEP_FRACTION).min((8.0 * opts.tolerance * size).sqrt());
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
    for (k, cols) in set.minors.iter().enumerate() {
        let noise = IDENTICALLY_ZERO * sp.magnitude[k];
        let zero = sp.polys[k].max_coefficient() <= noise;
        let p = if zero {
            Poly2 { c: [0.0; 10] }
        } else {
            // A side is divided out when the minor vanishes on it to rounding, or its curve
            // lies within a sliver of SIDE_SNAP tolerances of it along the whole side.
            strip_box_sides(&sp.polys[k], &rect, noise, SIDE_SNAP * opts.tolerance).0
        };
        let branches = if zero {
            Vec::new()
        } else {
            let (b, stuck) = trace_curve_counted(&p, &rect, &opts)?;
            stuck_ends += stuck;
            b
        };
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
            cables: cols.iter().map(|c| c + 1).collect(),
            degree: if zero { 0 } else { sp.polys[k].degree(1e-9) },
            identically_zero: zero,
            branches: Vec::new(),
        });
        nbranches.push(branches);
        polys.push(p);
    }
    let arr = arrangement::build(&set, &polys, &nbranches, &rect, opts.tolerance, spec.faces);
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
        elapsed_ms: 0.0,
    };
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
        axes,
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
            .map(|(arcs, c, a)| {
                let arcs = arcs
                    .into_iter()
                    .map(|x| Arc {
                        label: x.label,
                        points: x.points.into_iter().map(|q| map.world2(q)).collect(),
                    })
                    .collect();
                (arcs, c, a * map.scale * map.scale)
            })
            .collect(),
        stats,
        map,
        polys,
        minor_set: set,
    };
    check_slice(&result, &frame, opts.tolerance * scale)?;
    result.stats.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(result)
}

/// Points of the sign-test sample in [`check_slice`]: a Halton sample that meets any lost or
/// spurious region of about an eighth of the box, at about the cost of the minors'
/// interpolation (each point is one sign test and one point-in-polygon).
pub const CHECK_POINTS: usize = 8;

/// Points of the sign-test sample when two cables nearly (not exactly) share an anchor or an
/// attachment: such robots can have regions bounded by curves that nearly overlap.
pub const CHECK_POINTS_NEARLY_SHARED: usize = 512;

/// Points of the sign-test sample when some minor vanishes on the whole slice (three cables
/// through one point, symmetric frames): the arrangement then has many coincident curves.
pub const CHECK_POINTS_DEGENERATE: usize = 64;

/// Sample points where some minor is below this fraction of its Hadamard bound are skipped: the
/// direct determinant's sign is rounding there (about 1e-15 of the bound).
pub const CHECK_SKIP: f64 = 1e-13;

/// Every this-many interior vertex of a boundary arc is checked against its curve.
pub const CHECK_INTERIOR_STRIDE: usize = 8;

/// A boundary vertex farther than this from the curve it names (first-order distance, as a
/// fraction of the analysis box's half side) is an error: a hundredfold the rounding seen at
/// nearly singular points, far below any tolerance.
pub const CHECK_ON_CURVE: f64 = 1e-8;

/// The `i`-th point of the Halton sequence in base `b`, in [0, 1).
fn halton(mut i: usize, b: usize) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

/// The loops of a set of regions as point lists.
fn loops_of(regions: &Regions) -> Vec<Vec<[f64; 2]>> {
    regions
        .regions
        .iter()
        .flat_map(|r| std::iter::once(&r.outer).chain(r.holes.iter()))
        .map(|lp| {
            let mut pts: Vec<[f64; 2]> = Vec::new();
            for a in lp {
                for &q in &a.points {
                    if pts.last() != Some(&q) {
                        pts.push(q);
                    }
                }
            }
            pts
        })
        .collect()
}

/// Shoelace area and perimeter of closed point loops.
fn polygon_area(loops: &[Vec<[f64; 2]>]) -> (f64, f64) {
    let (mut area, mut perimeter) = (0.0, 0.0);
    for lp in loops {
        for i in 0..lp.len() {
            let (a, b) = (lp[i], lp[(i + 1) % lp.len()]);
            area += a[0] * b[1] - b[0] * a[1];
            perimeter += norm2(b[0] - a[0], b[1] - a[1]);
        }
    }
    (area / 2.0, perimeter)
}

/// A proper crossing of two segments of the loops (segments sharing an end point are allowed to
/// touch there), found by a sweep over the segments sorted by their leftmost x.
fn self_crossing(loops: &[Vec<[f64; 2]>]) -> Option<[f64; 2]> {
    // (segment, its bounding box [x0, x1, y0, y1])
    let mut segs: Vec<([f64; 2], [f64; 2], [f64; 4])> = Vec::new();
    let mut size = f64::MIN_POSITIVE;
    for lp in loops {
        for i in 0..lp.len() {
            let (a, b) = (lp[i], lp[(i + 1) % lp.len()]);
            if a != b {
                size = size.max(a[0].abs()).max(a[1].abs());
                segs.push((
                    a,
                    b,
                    [
                        a[0].min(b[0]),
                        a[0].max(b[0]),
                        a[1].min(b[1]),
                        a[1].max(b[1]),
                    ],
                ));
            }
        }
    }
    if segs.len() < 3 {
        return None;
    }
    segs.sort_unstable_by(|p, q| p.2[0].total_cmp(&q.2[0]));
    let eps = 1e-13 * size * size;
    let orient = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    };
    let opposite = |x: f64, y: f64| (x > eps && y < -eps) || (x < -eps && y > eps);
    for (i, &(a, b, bx)) in segs.iter().enumerate() {
        for &(c, d, cx) in &segs[i + 1..] {
            if cx[0] > bx[1] {
                break;
            }
            if cx[3] < bx[2] || cx[2] > bx[3] || a == c || a == d || b == c || b == d {
                continue;
            }
            if opposite(orient(a, b, c), orient(a, b, d))
                && opposite(orient(c, d, a), orient(c, d, b))
            {
                return Some(a);
            }
        }
    }
    None
}

/// Checks a computed slice against what must hold for any correct one, cheaply: every boundary
/// vertex lies on the curve or box side it names; the workspace's loops do not cross and enclose
/// the reported area (to the chords' curvature correction); the union is not smaller than any
/// sub-robot; and the direct sign test (minors of the structure matrix, no arrangement) agrees
/// with the regions at [`CHECK_POINTS`] points away from the boundary. `tol` is the tracing
/// tolerance in metres.
pub fn check_slice(r: &SliceResult, frame: &Frame, tol: f64) -> Result<(), Inconsistency> {
    let map = &r.map;
    let scale = map.scale;
    let Some(work) = r.analysis_bounds else {
        return Ok(());
    };
    let box_area = (work[0][1] - work[0][0]) * (work[1][1] - work[1][0]);
    // Vertices on their curves.
    let lo = map.normalized([work[0][0], work[1][0]]);
    let hi = map.normalized([work[0][1], work[1][1]]);
    for region in &r.workspace.regions {
        for lp in std::iter::once(&region.outer).chain(region.holes.iter()) {
            for arc in lp {
                let last = arc.points.len().saturating_sub(1);
                for (i, &w) in arc.points.iter().enumerate() {
                    // Interior vertices come from Newton's method with the same test: a sample
                    // of them suffices; the ends (merged crossings) are all checked.
                    if i != 0 && i != last && i % CHECK_INTERIOR_STRIDE != 0 {
                        continue;
                    }
                    let q = map.normalized(w);
                    // An arc's end is a vertex shared with the next arc: crossings closer than
                    // the merge distance are one vertex, which lies on every curve through it
                    // to that distance.
                    let allowed = if i == 0 || i == last {
                        CHECK_ON_CURVE + crate::arrangement::MERGE_FRACTION * tol / scale
                    } else {
                        CHECK_ON_CURVE
                    };
                    let d = match arc.label {
                        ArcLabel::Minor(k) => {
                            let p = &r.polys[k];
                            if p.eval(q[0], q[1]).abs() <= 1e-13 * p.max_coefficient() {
                                0.0
                            } else {
                                curve_distance(p, q)
                            }
                        }
                        ArcLabel::Box(side) => match side {
                            crate::arrangement::BoxSide::XMin => (q[0] - lo[0]).abs(),
                            crate::arrangement::BoxSide::XMax => (q[0] - hi[0]).abs(),
                            crate::arrangement::BoxSide::YMin => (q[1] - lo[1]).abs(),
                            crate::arrangement::BoxSide::YMax => (q[1] - hi[1]).abs(),
                        },
                    };
                    if !(d <= allowed) {
                        return Err(Inconsistency::OffCurve {
                            point: w,
                            distance: d * scale,
                            label: label_text(&arc.label),
                        });
                    }
                }
            }
        }
    }
    // Areas.
    let loops = loops_of(&r.workspace);
    let (poly_area, perimeter) = polygon_area(&loops);
    let slack = perimeter * tol + 1e-12 * box_area;
    if !((r.workspace.area - poly_area).abs() <= slack) {
        return Err(Inconsistency::AreaMismatch {
            reported: r.workspace.area,
            loops: poly_area,
        });
    }
    if let Some(point) = self_crossing(&loops) {
        return Err(Inconsistency::SelfCrossing { point });
    }
    for sr in &r.sub_robots {
        let (_, per) = polygon_area(&loops_of(&sr.regions));
        if sr.regions.area > r.workspace.area + per * tol + 1e-12 * box_area {
            return Err(Inconsistency::UnionSmallerThanPart {
                cables: sr.cables.clone(),
                part: sr.regions.area,
                union: r.workspace.area,
            });
        }
    }
    // The direct sign test at points of a Halton sequence; many more where two cables nearly
    // share an anchor or attachment, whose minors nearly factor and whose curves nearly overlap.
    let set = &r.minor_set;
    let count = if crate::minors::nearly_shared(frame) {
        CHECK_POINTS_NEARLY_SHARED
    } else if r.minors.iter().any(|m| m.identically_zero) {
        CHECK_POINTS_DEGENERATE
    } else {
        CHECK_POINTS
    };
    // The sign test on the scaled structure matrix (positive column factors change no sign),
    // with its buffers kept across points.
    let (n, m) = (set.n, set.m);
    let mut a = vec![0.0; n * m];
    let mut norms = vec![0.0; m];
    let mut values = Vec::with_capacity(set.minors.len());
    for i in 1..=count {
        let w = [
            work[0][0] + (work[0][1] - work[0][0]) * halton(i, 2),
            work[1][0] + (work[1][1] - work[1][0]) * halton(i, 3),
        ];
        let shortest = frame.scaled_matrix_into(&r.position(w), &mut a);
        if !(shortest > 0.0) {
            continue; // a cable of zero length
        }
        for (c, nrm) in a.chunks_exact(n).zip(norms.iter_mut()) {
            *nrm = c.iter().map(|x| x * x).sum::<f64>().sqrt();
        }
        set.evaluate(&a, &mut values);
        // Minors that vanish on the whole slice are zeros, not curves to keep away from.
        for (v, m) in values.iter_mut().zip(&r.minors) {
            if m.identically_zero {
                *v = 0.0;
            }
        }
        let near_curve = set
            .minors
            .iter()
            .zip(&values)
            .zip(&r.minors)
            .any(|((cols, v), m)| {
                !m.identically_zero
                    && v.abs() < CHECK_SKIP * cols.iter().map(|&c| norms[c]).product::<f64>()
            });
        if near_curve {
            continue; // within rounding of a curve
        }
        let closed = set.closing_sub_robot(&values).is_some();
        if closed != r.contains(w) {
            let distance = r.boundary_distance(w);
            if distance > 2.0 * tol {
                return Err(Inconsistency::SignTest {
                    point: w,
                    closed,
                    distance,
                });
            }
        }
    }
    Ok(())
}

/// The slice plane in words: `slice z = -0.05 m`, or `planar` for the robots without a fixed axis.
pub fn plane_label(fixed: Option<(usize, f64)>, planar: &str) -> String {
    match fixed {
        Some((a, v)) => format!("slice {} = {v} m", AXIS_NAMES[a]),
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

/// The label of an arc as text: `minor 12` or `box xmin`.
pub fn label_text(l: &ArcLabel) -> String {
    match l {
        ArcLabel::Minor(k) => format!("minor {k}"),
        ArcLabel::Box(s) => format!("box {}", s.as_str()),
    }
}
