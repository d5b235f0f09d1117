//! One exact planar slice of the constant-orientation workspace: minors → curves → arrangement →
//! union, in world coordinates (metres).
//!
//! A spatial or point-spatial robot is sliced at a fixed x, y or z; a planar or point-planar robot
//! is its (x, y) plane (planar robots at the orientation phi). The result keeps every label the 3-D
//! mesher will need: arcs carry the minor they lie on, corners the pair of minors that meet there.
//!
//! Guaranteed (with the tolerance `tol` in metres): every emitted curve vertex and every
//! intersection point lies on its curve(s) to `|Δ|/‖∇Δ‖ ≤ 1e-12 × scale` (scale = half the box's
//! larger side), every polyline is within `tol` of its curve, and every region's membership is
//! decided exactly from minor signs. Not guaranteed: features smaller than `tol` (a loop of
//! diameter below the tolerance, two intersections closer than it) may be simplified.

use crate::arrangement::{self, Arc, ArcLabel, Region, Regions};
use crate::kinematics::{effective_orientation, Frame};
use crate::minors::norm2;
use crate::minors::{MinorSet, MinorsError, PlaneMap, Poly2, SlicePolys};
use crate::robot::{Robot, RobotKind};
use crate::trace::{trace_curve, Branch, Rect, TraceError, TraceOptions, MAX_POINTS};
use std::time::Instant;

/// Errors raised while computing a slice.
#[derive(Debug, thiserror::Error)]
pub enum SliceError {
    /// The request does not fit the robot or is out of range.
    #[error("{0}")]
    Spec(String),
    /// Too many minors.
    #[error(transparent)]
    Minors(#[from] MinorsError),
    /// Tracing failed.
    #[error(transparent)]
    Trace(#[from] TraceError),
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
            return Err(SliceError::Spec(format!(
                "robot `{}` is {}: its workspace is the (x, y) plane; drop --{}",
                robot.name, robot.kind, AXIS_NAMES[a]
            )))
        }
        (_, None) => {
            return Err(SliceError::Spec(format!(
                "robot `{}` is {}: choose the slice with one of --x, --y, --z",
                robot.name, robot.kind
            )))
        }
        (_, Some((a, v))) => {
            if a > 2 || !v.is_finite() {
                return Err(SliceError::Spec(format!(
                    "slice value {v} is not a finite number"
                )));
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
            return Err(SliceError::Spec(format!(
                "bounds: {} range [{}, {}] must be finite with min < max (a box of zero size has no area)",
                AXIS_NAMES[axes[i]], b[0], b[1]
            )));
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

/// Checks a request and sets up its plane.
pub fn slice_plane(robot: &Robot, spec: &SliceSpec) -> Result<SlicePlane, SliceError> {
    if let Some(v) = spec.orientation_deg.iter().find(|v| !v.is_finite()) {
        return Err(SliceError::Spec(format!(
            "orientation {v} is not a finite number"
        )));
    }
    let (axes, bounds) = plane_of(robot, spec)?;
    let center = [
        (bounds[0][0] + bounds[0][1]) / 2.0,
        (bounds[1][0] + bounds[1][1]) / 2.0,
    ];
    let scale = ((bounds[0][1] - bounds[0][0]) / 2.0).max((bounds[1][1] - bounds[1][0]) / 2.0);
    let map = PlaneMap {
        free: axes,
        fixed: 3 - axes[0] - axes[1],
        fixed_value: spec.fixed.map(|f| f.1).unwrap_or(0.0),
        center,
        scale,
    };
    let rect = Rect {
        lo: map.normalized([bounds[0][0], bounds[1][0]]),
        hi: map.normalized([bounds[0][1], bounds[1][1]]),
    };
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

/// Computes one slice.
pub fn compute_slice(robot: &Robot, spec: &SliceSpec) -> Result<SliceResult, SliceError> {
    let t0 = Instant::now();
    let plane = slice_plane(robot, spec)?;
    let SlicePlane {
        axes,
        bounds,
        map,
        rect,
        orientation,
    } = plane;
    let diag = plane.diagonal();
    let tol = spec.tolerance.unwrap_or(DEFAULT_TOLERANCE_FRACTION * diag);
    if !(tol.is_finite() && tol > 0.0) || tol < MIN_TOLERANCE_FRACTION * diag {
        return Err(SliceError::Spec(format!(
            "tolerance {tol} m must be positive and at least {MIN_TOLERANCE_FRACTION:e} × the box diagonal ({} m)",
            MIN_TOLERANCE_FRACTION * diag
        )));
    }
    let scale = map.scale;
    let frame = Frame::new(robot, orientation);
    let set = MinorSet::new(robot.cable_count(), robot.dof())?;
    let sp = SlicePolys::new(&frame, &set, &map, robot.kind.minor_degree());
    let opts = TraceOptions {
        tolerance: tol / scale,
        max_points: MAX_POINTS,
    };
    // Refuse before tracing when the tolerance asks for more vertices than MAX_VERTICES: a curve
    // with curvature radius about the box needs steps of sqrt(8·tol·size).
    let size = rect.size();
    let step = (size * crate::trace::MAX_STEP_FRACTION).min((8.0 * opts.tolerance * size).sqrt());
    let estimate = set.minors.len() as f64 * 2.0 * size / step;
    if estimate > MAX_VERTICES as f64 {
        return Err(SliceError::Spec(format!(
            "tolerance {tol:e} m would need about {estimate:.1e} vertices for {} minors, above the limit of {MAX_VERTICES:e}: raise --tolerance",
            set.minors.len()
        )));
    }
    let mut total_points = 0usize;
    let mut minors = Vec::with_capacity(set.minors.len());
    let mut nbranches = Vec::with_capacity(set.minors.len());
    for (k, cols) in set.minors.iter().enumerate() {
        let p = &sp.polys[k];
        let zero = p.max_coefficient() <= IDENTICALLY_ZERO * sp.magnitude[k];
        let branches = if zero {
            Vec::new()
        } else {
            trace_curve(p, &rect, &opts)?
        };
        total_points += branches.iter().map(|b| b.points.len()).sum::<usize>();
        if total_points > MAX_VERTICES {
            return Err(SliceError::Spec(format!(
                "the curves need more than {MAX_VERTICES:e} vertices at tolerance {tol:e} m: raise --tolerance"
            )));
        }
        minors.push(MinorCurve {
            id: k,
            cables: cols.iter().map(|c| c + 1).collect(),
            degree: if zero { 0 } else { p.degree(1e-9) },
            identically_zero: zero,
            branches: Vec::new(),
        });
        nbranches.push(branches);
    }
    let polys: Vec<Poly2> = sp
        .polys
        .iter()
        .zip(&minors)
        .map(|(p, m)| {
            if m.identically_zero {
                Poly2 { c: [0.0; 10] }
            } else {
                *p
            }
        })
        .collect();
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
        elapsed_ms: t0.elapsed().as_secs_f64() * 1e3,
    };
    let orientation_deg = reported_orientation(robot.kind, orientation);
    Ok(SliceResult {
        robot: robot.name.clone(),
        kind: robot.kind,
        axes,
        fixed: spec.fixed.filter(|_| robot.kind.dim() == 3),
        orientation_deg,
        bounds,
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
    })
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
