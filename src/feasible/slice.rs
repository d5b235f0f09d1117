//! A slice of the wrench-feasible workspace: the region where the capacity margin is ≥ 0.
//!
//! **Method.** The margin M (see the [module docs](super)) is the least of the facet functions
//! `m_{S,σ}`: continuous, smooth where one facet binds, with creases where two do. The slice
//! box is cut into a grid of square-ish cells ([`DEFAULT_FEASIBLE_CELLS`] along the longer side,
//! or as asked); M's sign at the nodes gives each cell's pattern (a node with M = 0 counts as
//! inside: the feasible set is closed), saddles are decided by M at the cell's centre. The nodes
//! are evaluated coarse to fine (a cell whose margin is large for its slope at its corners, or
//! at its corners and centre, is settled, see `grid_values`), four poses at a time
//! ([`Facets::margin_values`], compiled for AVX2 where the processor has it, with the same
//! bits). On every cell edge whose
//! ends differ the boundary point is found by bracketed root finding to the last bits (Illinois
//! steps, bisection when they stall), on one facet function at a time and M checked at the
//! bracket's inside end (see `Field::bracket`): **every vertex is on the boundary to
//! rounding**, and on its binding facet function. Each piece between two such
//! points is then refined until the curve is within the tolerance of the chord (the chord's
//! midpoint is projected onto M = 0 along the chord's normal, by the same root finding, inside
//! the piece's cell; where M does not change sign in the cell, as across a horn narrower than the
//! grid, the projection marches on beyond it, and when such reaches make the boundary cross itself
//! the slice is traced again without them); where the two ends bind different facets, the crease
//! point (both facet functions zero, Newton's method on the two, kept only between the chord's
//! ends) is inserted first. Cells whose
//! corners agree but whose margin is small for its slope are probed, and a probe that disagrees
//! with the regions (farther than twice the tolerance from their boundary) doubles the grid, as
//! does a piece that could not be refined to the tolerance (it crosses a feature thinner than its
//! cell), up to [`MAX_FEASIBLE_CELLS`]. Pieces along the box sides are straight.
//!
//! **Self-checks on every run** (a failure is an error of class "inconsistent", exit 3):
//! every boundary vertex within [`VERTEX_ON_FACET`] of the box diagonal of its facet's zero
//! set (|m| / |∇m|); every vertex linked in exactly one loop; no two boundary segments crossing;
//! and at [`FEASIBLE_CHECK_POINTS`] points of the box away from the boundary, the region's
//! verdict equals the tension LP's (clarabel, one problem per vertex of the required set).
//!
//! **Not guaranteed:** a piece of the feasible set that fits between the grid's nodes (narrower
//! than a cell, or a hole smaller than one) and that no probe lands in is not seen, and a horn
//! the grid cuts into pieces whose reaches overlap is cut off where it is thinner than the finest
//! grid (`tests/data/feasible-thin-cusp.toml`, `tests/data/feasible-corner-horn.toml`: about 2
//! in 1 000 random designs of the property test): raise the resolution to see finer features. Unlike the controllable slice, the facet functions are not polynomials (cable
//! lengths no longer cancel), so there is no resultant to prove every branch found.

use super::{unit_matrix_into, FacetId, Facets, FeasibleError, FeasibleSpec, Required};
use crate::closure::ClosureError;
use crate::error::ErrorClass;
use crate::kinematics::Frame;
use crate::robot::{Robot, RobotKind};
use crate::slice::arrangement::{point_in_loop, Arc, ArcLabel, BoxSide, Region, Regions};
use crate::slice::{reported_orientation, slice_plane, Axis, SliceError, SliceSpec};
use crate::tolerance::{
    DEFAULT_TOLERANCE_FRACTION, MAX_TOLERANCE_FRACTION, MIN_TOLERANCE_FRACTION,
};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::time::Instant;

/// Grid cells along the box's longer side by default: features down to 1/64 of the box are
/// seen; each cell costs one margin evaluation (a few microseconds at 8 cables).
pub const DEFAULT_FEASIBLE_CELLS: usize = 64;

/// The largest grid accepted, cells along the longer side (a million margin evaluations).
pub const MAX_FEASIBLE_CELLS: usize = 1000;

/// Points of the box where the self-check compares the region with the tension LP.
pub const FEASIBLE_CHECK_POINTS: usize = 24;

/// A boundary vertex farther than this fraction of the box diagonal from its facet function's
/// zero set (first order: |m| / |∇m|) fails the self-check. Root finding reaches rounding, some
/// 1e-15; this leaves room for the finite-difference gradient.
pub const VERTEX_ON_FACET: f64 = 1e-9;

/// The self-check compares the region with the LP only where |M| exceeds this fraction of the
/// force scale (the largest limit or required component): the LP's answers are accurate to
/// about 1e-8 of the scale, so closer to the boundary (in newtons) it cannot decide. With
/// `f_max = 1e12 N` and `f_min = 1 N` that leaves out the points just outside the controllable
/// workspace, whose margins are fractions of a newton.
pub const LP_DECISIVE: f64 = 1e-6;

/// Deepest chord refinement of one grid piece (a piece is halved at most this often).
const MAX_REFINE_DEPTH: u32 = 30;

/// Root finding stops when the bracket is this fraction of the box diagonal.
const ROOT_WIDTH: f64 = 1e-15;

/// The label of a boundary arc of a feasible slice: which facet binds along it.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct FeasibleArcLabel {
    /// The facet's cables, 1-based (n−1 of them).
    pub cables: Vec<usize>,
    /// Its side, +1 or −1 (see [`FacetId::sign`]).
    pub sign: i8,
}

/// Counts and checks of one feasible slice.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FeasibleStats {
    /// Grid cells along each free axis.
    pub cells: [usize; 2],
    /// Margin evaluations (every facet).
    pub evaluations: usize,
    /// Evaluations of one facet's function (root finding and creases).
    pub facet_evaluations: usize,
    /// Boundary vertices.
    pub vertices: usize,
    /// Crease points (two facets binding) inserted.
    pub creases: usize,
    /// Pieces whose refinement stopped before the tolerance was met (no bracket along the chord's
    /// normal, or the depth limit).
    pub unrefined: usize,
    /// The largest first-order distance of a vertex from its facet's zero set, metres.
    pub max_vertex_distance: f64,
    /// Points compared with the LP by the self-check.
    pub checked_points: usize,
    /// Wall time, milliseconds.
    pub elapsed_ms: f64,
}

/// A slice of the wrench-feasible workspace.
#[derive(Debug, Clone)]
pub struct FeasibleSlice {
    /// Robot name.
    pub robot: String,
    /// Robot kind.
    pub kind: RobotKind,
    /// Free axes.
    pub axes: [Axis; 2],
    /// Fixed axis and value, spatial kinds.
    pub fixed: Option<(Axis, f64)>,
    /// Orientation as reported.
    pub orientation_deg: Vec<f64>,
    /// Box in the free axes.
    pub bounds: [[f64; 2]; 2],
    /// Tolerance, metres.
    pub tolerance: f64,
    /// The request as given.
    pub spec: FeasibleSpec,
    /// The resolved limits and required set.
    pub required: Required,
    /// The facets that bind along the boundary; an arc's `ArcLabel::Minor(i)` names `facets[i]`.
    pub facets: Vec<FeasibleArcLabel>,
    /// The feasible workspace.
    pub workspace: Regions,
    /// Counts and checks.
    pub stats: FeasibleStats,
}

impl FeasibleSlice {
    /// Whether the free-axis point `p` is in the feasible region (point in polygon).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        self.workspace.contains(p)
    }

    /// The box diagonal, metres.
    pub fn diagonal(&self) -> f64 {
        let b = self.bounds;
        (b[0][1] - b[0][0]).hypot(b[1][1] - b[1][0])
    }
}

/// Errors found by a feasible slice's self-check, and bad grid sizes.
#[derive(Debug, thiserror::Error)]
pub enum FeasibleSliceError {
    /// The request is not usable.
    #[error(transparent)]
    Request(#[from] FeasibleError),
    /// The plane or box is not usable.
    #[error(transparent)]
    Slice(#[from] SliceError),
    /// The LP failed.
    #[error(transparent)]
    Closure(#[from] ClosureError),
    /// A grid size out of range.
    #[error("--resolution {value}: the feasible slice's grid takes 4 to {max} cells along the longer side")]
    Cells {
        /// Asked.
        value: usize,
        /// Largest.
        max: usize,
    },
    /// The region and the LP disagree at a point away from the boundary.
    #[error("internal inconsistency: at ({}, {}) the feasible region says {region} but the tension LP says {lp} (margin {margin:e} N)", .point[0], .point[1])]
    Disagrees {
        /// The point.
        point: [f64; 2],
        /// The region's verdict.
        region: bool,
        /// The LP's.
        lp: bool,
        /// The margin there.
        margin: f64,
    },
    /// A vertex is off its facet's zero set.
    #[error("internal inconsistency: boundary vertex ({}, {}) is {distance:e} m from its facet's zero set", .point[0], .point[1])]
    OffFacet {
        /// The vertex.
        point: [f64; 2],
        /// Its distance.
        distance: f64,
    },
    /// The boundary's pieces do not close into loops.
    #[error("internal inconsistency: the boundary does not close at ({}, {})", .point[0], .point[1])]
    Unlinked {
        /// Where.
        point: [f64; 2],
    },
    /// Two boundary segments cross.
    #[error("internal inconsistency: the boundary crosses itself near ({}, {})", .point[0], .point[1])]
    Crossing {
        /// Where.
        point: [f64; 2],
    },
}

impl FeasibleSliceError {
    /// What kind of failure this is.
    pub fn class(&self) -> ErrorClass {
        match self {
            FeasibleSliceError::Request(e) => e.class(),
            FeasibleSliceError::Slice(e) => e.class(),
            FeasibleSliceError::Closure(e) => e.class(),
            FeasibleSliceError::Cells { .. } => ErrorClass::BadInput,
            _ => ErrorClass::Inconsistent,
        }
    }
}

/// The margin on the plane: the frame, the facets, the required set and a buffer.
struct Field<'a> {
    frame: Frame,
    facets: &'a Facets,
    req: &'a Required,
    free: [usize; 2],
    fixed: usize,
    value: f64,
    a: Vec<f64>,
    evaluations: usize,
    facet_evaluations: usize,
    /// The vertex bound: [`VERTEX_ON_FACET`] of the box diagonal.
    delta: f64,
    /// The box, `[[x0, y0], [x1, y1]]`.
    bbox: [[f64; 2]; 2],
    /// The grid's cell size (the longer side), set by each contouring pass.
    cell: f64,
    /// Whether a piece's refinement may reach beyond its cell (see [`reach_beyond`]).
    reach: bool,
    /// M and the binding facet where [`Field::binding_value`] has been evaluated (a root's
    /// bracket ends with it at the root, which is then labelled).
    bound: FastMap<[u64; 2], (f64, Option<FacetId>)>,
}

/// A hash map with [`PointHasher`].
type FastMap<K, V> = HashMap<K, V, BuildHasherDefault<PointHasher>>;

/// A multiply-rotate hasher for the slice's own keys (points' bits, grid indices, facets):
/// SipHash's protection against chosen keys is not needed for keys the slice itself generates,
/// and it cost several percent of a slice.
#[derive(Default)]
struct PointHasher(u64);

impl Hasher for PointHasher {
    fn finish(&self) -> u64 {
        // Murmur3's finaliser: the table indexes by the low bits, and coordinates' bits differ
        // mostly in the high ones.
        let mut h = self.0;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^= h >> 33;
        h
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x517c_c1b7_2722_0a95);
    }

    fn write_usize(&mut self, x: usize) {
        self.write_u64(x as u64);
    }
}

impl Field<'_> {
    fn point(&self, q: [f64; 2]) -> [f64; 3] {
        let mut p = [0.0; 3];
        p[self.free[0]] = q[0];
        p[self.free[1]] = q[1];
        p[self.fixed] = self.value;
        p
    }

    fn matrix(&mut self, q: [f64; 2]) -> bool {
        let p = self.point(q);
        unit_matrix_into(&self.frame, &p, &mut self.a)
    }

    /// M at q (−∞ where a cable has zero length: such a pose balances nothing).
    fn m(&mut self, q: [f64; 2]) -> f64 {
        self.binding_value(q).0
    }

    /// M at every point of `qs`, [`LANES`] at a time ([`Facets::margin_bindings`]: the same
    /// values as [`Field::m`], bit for bit), remembered with their binding facets.
    fn m_many(&mut self, qs: &[[f64; 2]]) -> Vec<f64> {
        let mut out = Vec::with_capacity(qs.len());
        let n = self.a.len();
        let mut bufs: [Vec<f64>; LANES] = std::array::from_fn(|_| vec![0.0; n]);
        let mut chunks = qs.chunks_exact(LANES);
        for chunk in &mut chunks {
            self.evaluations += LANES;
            let mut ok = [true; LANES];
            for l in 0..LANES {
                let p = self.point(chunk[l]);
                ok[l] = unit_matrix_into(&self.frame, &p, &mut bufs[l]);
            }
            let v = self
                .facets
                .margin_bindings::<LANES>(std::array::from_fn(|l| &bufs[l][..]), self.req);
            for l in 0..LANES {
                let v = if ok[l] {
                    v[l]
                } else {
                    (f64::NEG_INFINITY, None)
                };
                self.bound
                    .insert([chunk[l][0].to_bits(), chunk[l][1].to_bits()], v);
                out.push(v.0);
            }
        }
        for &q in chunks.remainder() {
            out.push(self.m(q));
        }
        out
    }

    /// M and the facet binding at q.
    fn binding_value(&mut self, q: [f64; 2]) -> (f64, Option<FacetId>) {
        let key = [q[0].to_bits(), q[1].to_bits()];
        if let Some(&known) = self.bound.get(&key) {
            return known;
        }
        self.evaluations += 1;
        let v = if self.matrix(q) {
            self.facets.margin_binding(&self.a, self.req)
        } else {
            (f64::NEG_INFINITY, None)
        };
        self.bound.insert(key, v);
        v
    }

    /// The binding facet at q.
    fn binding(&mut self, q: [f64; 2]) -> Option<FacetId> {
        self.binding_value(q).1
    }

    /// One facet's function at q.
    fn facet(&mut self, f: FacetId, q: [f64; 2]) -> Option<f64> {
        self.facet_evaluations += 1;
        if !self.matrix(q) {
            return None;
        }
        self.facets.facet_margin(&self.a, f, self.req)
    }

    /// The boundary point between `a` (M ≥ 0) and `b` (M < 0), to the last bits.
    fn root(&mut self, a: [f64; 2], b: [f64; 2], fa: f64, fb: f64, width: f64) -> [f64; 2] {
        self.bracket(a, b, fa, fb, width, None).0
    }

    /// A value with M's sign at q (M < 0 exactly when it is negative) and the facet it is of:
    /// one of the `hints` when its function is negative there (M is the least facet function),
    /// else M itself and its binding facet.
    fn outside(&mut self, q: [f64; 2], hints: &[Option<FacetId>]) -> (f64, Option<FacetId>) {
        for f in hints.iter().flatten() {
            if let Some(v) = self.facet(*f, q) {
                if v < 0.0 {
                    return (v, Some(*f));
                }
            }
        }
        self.binding_value(q)
    }

    /// Shrinks the bracket `a` (M ≥ 0), `b` (M < 0) to `width` or less; returns it with values
    /// of the same signs (Illinois-weighted) and, when known, a facet negative at the new `b`,
    /// to go on from. `hint`: a facet whose function is `fb < 0` at `b` (so M(b) < 0 too).
    ///
    /// The root is found on one facet function at a time (one normal an evaluation, not every
    /// facet's): on the facet `f` binding at `b` (or the hint), `m_f(a) ≥ M(a) ≥ 0 > m_f(b)`, so
    /// `m_f` has a root in the bracket; its own bracket `[a', b']` has `M(b') ≤ m_f(b') < 0`
    /// (M is the least facet function, and [`Facets::facet_margin`] computes `m_f` bit for bit as
    /// [`Facets::margin_binding`] does), and M is evaluated at `a'` only: when `M(a') ≥ 0`,
    /// `[a', b']` is M's bracket; else M's root lies in `[a, a']`, where the facet binding at
    /// `a'` is followed next. After [`MAX_FACET_SWITCHES`] facets, or where a facet is
    /// dependent, M itself is bracketed.
    fn bracket(
        &mut self,
        a: [f64; 2],
        b: [f64; 2],
        fa: f64,
        fb: f64,
        width: f64,
        hint: Option<FacetId>,
    ) -> ([f64; 2], [f64; 2], f64, f64, Option<FacetId>) {
        let (mut b, mut fb) = (b, fb);
        let (mut mb, mut fac) = match hint {
            Some(f) => (fb, Some(f)),
            None => self.binding_value(b),
        };
        for _ in 0..MAX_FACET_SWITCHES {
            let Some(f) = fac else { break };
            if !(mb < 0.0) {
                break;
            }
            let Some(ga) = self.facet(f, a) else { break };
            if !(ga >= 0.0) {
                break;
            }
            let Some((a2, b2, _, gb2)) = self.illinois(Some(f), a, b, ga, mb, width) else {
                break;
            };
            let (ma2, f2) = self.binding_value(a2);
            if ma2 >= 0.0 {
                return (a2, b2, ma2, gb2, Some(f));
            }
            (b, fb, mb, fac) = (a2, ma2, ma2, f2);
        }
        let (a, b, fa, fb) = self
            .illinois(None, a, b, fa, fb, width)
            .expect("M is defined everywhere");
        (a, b, fa, fb, None)
    }

    /// Illinois steps (bisection where they stall) on facet `f`'s function, or on M (`None`),
    /// from `a` (≥ 0) and `b` (< 0) until they are `width` apart or adjacent floats; `None` when
    /// the facet is dependent at a step.
    fn illinois(
        &mut self,
        f: Option<FacetId>,
        mut a: [f64; 2],
        mut b: [f64; 2],
        mut fa: f64,
        mut fb: f64,
        width: f64,
    ) -> Option<([f64; 2], [f64; 2], f64, f64)> {
        let mut side = 0i8;
        // The bracket's length three steps ago: when three steps have not halved it (a kink
        // where the slopes differ by orders of magnitude, as with f_max ≫ f_min), bisect.
        let mut before = [f64::INFINITY; 3];
        for step in 0..400 {
            let d = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            if d <= width {
                break;
            }
            let stalled = d > 0.5 * before[step % 3];
            before[step % 3] = d;
            let t = if stalled {
                0.5
            } else if fa.is_finite() && fb.is_finite() && fa != fb {
                (fa / (fa - fb)).clamp(0.02, 0.98)
            } else {
                0.5
            };
            let x = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            if x == a || x == b {
                break;
            }
            let fx = match f {
                Some(f) => self.facet(f, x)?,
                None => self.m(x),
            };
            if fx >= 0.0 {
                a = x;
                fa = fx;
                if side == 1 {
                    fb *= 0.5;
                }
                side = 1;
            } else {
                b = x;
                fb = fx;
                if side == -1 {
                    fa *= 0.5;
                }
                side = -1;
            }
            // Illinois halving leaves the bracket correct; fall back to bisection when the
            // weighted values lose their sign meaning.
            if !(fa >= 0.0) || !(fb < 0.0) {
                fa = 1.0;
                fb = -1.0;
            }
        }
        Some((a, b, fa, fb))
    }
}

/// Poses whose margins are evaluated together by [`Field::m_many`].
const LANES: usize = 4;

/// The most facets [`Field::bracket`] follows one after another before it brackets the margin
/// itself (a root where many facets meet).
const MAX_FACET_SWITCHES: usize = 8;

/// A boundary vertex (an edge crossing or a box corner).
#[derive(Debug, Clone, Copy)]
struct Vertex {
    p: [f64; 2],
}

/// Computes a slice of the wrench-feasible workspace (see the module docs).
///
/// The request is `spec.feasible` (limits, required wrenches; without one: the file's limits and
/// the zero wrench), its `resolution` the grid's size along the box's longer side (default
/// [`DEFAULT_FEASIBLE_CELLS`]); `spec.tolerance` bounds the distance between the boundary and
/// its chords.
///
/// ```
/// use cdpr_boundary::{builtin, compute_feasible_slice, FeasibleSpec, SliceSpec};
///
/// let robot = builtin("kntu-planar").unwrap();
/// let request = FeasibleSpec {
///     force_min: Some(1.0),
///     force_max: Some(100.0),
///     wrench_box: Some(vec![[-5.0, 5.0], [-5.0, 5.0], [-0.5, 0.5]]),
///     ..FeasibleSpec::default()
/// };
/// let s = compute_feasible_slice(&robot, &SliceSpec::planar().feasible(request)).unwrap();
/// assert!(s.workspace.area > 3.0 && s.workspace.area < 3.88);
/// assert!(s.contains([0.0, 0.0]));
/// ```
pub fn compute_feasible_slice(
    robot: &Robot,
    spec: &SliceSpec,
) -> Result<FeasibleSlice, FeasibleSliceError> {
    let t0 = Instant::now();
    let request = spec.feasible.clone().unwrap_or_default();
    let feasible = &request;
    let cells = request.resolution.unwrap_or(DEFAULT_FEASIBLE_CELLS);
    if !(4..=MAX_FEASIBLE_CELLS).contains(&cells) {
        return Err(FeasibleSliceError::Cells {
            value: cells,
            max: MAX_FEASIBLE_CELLS,
        });
    }
    let plane = slice_plane(robot, spec)?;
    let required = Required::new(robot, spec.orientation_deg, feasible)?;
    let facets = Facets::new(robot.cable_count(), robot.dof());
    let b = plane.bounds;
    let diag = (b[0][1] - b[0][0]).hypot(b[1][1] - b[1][0]);
    let tol = spec.tolerance.unwrap_or(DEFAULT_TOLERANCE_FRACTION * diag);
    if !(tol.is_finite() && tol >= MIN_TOLERANCE_FRACTION * diag) {
        return Err(SliceError::ToleranceTooSmall {
            tolerance: tol,
            min: MIN_TOLERANCE_FRACTION * diag,
        }
        .into());
    }
    if tol > MAX_TOLERANCE_FRACTION * diag {
        return Err(SliceError::ToleranceTooLarge {
            tolerance: tol,
            max: MAX_TOLERANCE_FRACTION * diag,
        }
        .into());
    }
    let mut field = Field {
        frame: Frame::new(robot, plane.orientation),
        facets: &facets,
        req: &required,
        free: plane.map.free,
        fixed: plane.map.fixed,
        value: plane.map.fixed_value,
        a: vec![0.0; robot.dof() * robot.cable_count()],
        evaluations: 0,
        facet_evaluations: 0,
        delta: VERTEX_ON_FACET * diag,
        bbox: [[b[0][0], b[1][0]], [b[0][1], b[1][1]]],
        cell: diag,
        reach: true,
        bound: HashMap::default(),
    };
    // First with pieces allowed to reach beyond their cells (horns narrower than the grid); if
    // that makes the boundary cross itself (a horn cut into pieces by the grid, whose reaches
    // overlap), once more with every piece kept in its cell.
    let first_cells = cells;
    let mut outcome = None;
    for reach in [true, false] {
        field.reach = reach;
        let mut cells = first_cells;
        let traced = loop {
            let c = contour(&mut field, &facets, b, cells, tol, diag)?;
            // A piece that could not be refined to the tolerance crosses a feature thinner than
            // its cell, like a probe on the wrong side: both double the grid.
            if cells * 2 > MAX_FEASIBLE_CELLS
                || (c.stats.unrefined == 0
                    && !missed_feature(&mut field, &c.regions, &c.val, c.nc, b, tol))
            {
                break c;
            }
            cells *= 2;
        };
        let ids = traced.ids;
        let slice = assembled(
            robot,
            spec,
            &plane,
            tol,
            &required,
            traced.labels,
            traced.regions,
            traced.stats,
        );
        match check_slice(&mut field, slice, &ids, diag) {
            Err(FeasibleSliceError::Crossing { .. }) if reach => continue,
            done => {
                outcome = Some(done);
                break;
            }
        }
    }
    let mut slice = outcome.expect("the second pass always ends the loop")?;
    slice.stats.evaluations = field.evaluations;
    slice.stats.facet_evaluations = field.facet_evaluations;
    slice.stats.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(slice)
}

/// The slice from its parts.
#[allow(clippy::too_many_arguments)]
fn assembled(
    robot: &Robot,
    spec: &SliceSpec,
    plane: &crate::slice::SlicePlane,
    tol: f64,
    required: &Required,
    labels: Vec<FeasibleArcLabel>,
    regions: Regions,
    stats: FeasibleStats,
) -> FeasibleSlice {
    let b = plane.bounds;
    FeasibleSlice {
        robot: robot.name.clone(),
        kind: robot.kind,
        axes: plane.axes.map(|a| Axis::ALL[a]),
        fixed: spec.fixed.filter(|_| robot.kind.dim() == 3),
        orientation_deg: reported_orientation(robot.kind, plane.orientation),
        bounds: b,
        tolerance: tol,
        spec: spec.feasible.clone().unwrap_or_default(),
        required: required.clone(),
        facets: labels,
        workspace: regions,
        stats,
    }
}

/// [`check`], handing the slice back when it passes.
fn check_slice(
    field: &mut Field,
    mut slice: FeasibleSlice,
    ids: &[Option<FacetId>],
    diag: f64,
) -> Result<FeasibleSlice, FeasibleSliceError> {
    check(field, &mut slice, ids, diag)?;
    Ok(slice)
}

/// What [`contour`] traced on one grid.
struct Contour {
    regions: Regions,
    /// The arcs' labels (`ArcLabel::Minor(k)` is `labels[k]`).
    labels: Vec<FeasibleArcLabel>,
    /// Each label's facet (`None` for the placeholder of facet-less pieces).
    ids: Vec<Option<FacetId>>,
    stats: FeasibleStats,
    /// The margin at the grid's nodes (row-major, `nc[0] + 1` a row; ±∞ for a settled cell's
    /// nodes that were not evaluated).
    val: Vec<f64>,
    /// The grid's cells along x and y.
    nc: [usize; 2],
}

/// The regions, their facet labels and counts on an `nc`-cell grid of the box `b`, and the
/// margin at the grid's nodes.
fn contour(
    field: &mut Field,
    facets: &Facets,
    b: [[f64; 2]; 2],
    cells: usize,
    tol: f64,
    diag: f64,
) -> Result<Contour, FeasibleSliceError> {
    let span = [b[0][1] - b[0][0], b[1][1] - b[1][0]];
    let longer = span[0].max(span[1]);
    let nc = [
        ((cells as f64 * span[0] / longer).ceil() as usize).max(1),
        ((cells as f64 * span[1] / longer).ceil() as usize).max(1),
    ];
    let node = |i: usize, j: usize| -> [f64; 2] {
        [
            if i == nc[0] {
                b[0][1]
            } else {
                b[0][0] + span[0] * i as f64 / nc[0] as f64
            },
            if j == nc[1] {
                b[1][1]
            } else {
                b[1][0] + span[1] * j as f64 / nc[1] as f64
            },
        ]
    };
    let nx = nc[0] + 1;
    field.cell = (span[0] / nc[0] as f64).max(span[1] / nc[1] as f64);
    let val = grid_values(field, nc, &node);
    let inside = |i: usize, j: usize| val[j * nx + i] >= 0.0;
    let width = ROOT_WIDTH * diag;
    let b_box = [[b[0][0], b[1][0]], [b[0][1], b[1][1]]];

    // Edge crossings: vertex ids keyed by edge (horizontal: 0, vertical: 1).
    let mut verts: Vec<Vertex> = Vec::new();
    let mut edge_vertex: FastMap<(u8, usize, usize), usize> = FastMap::default();
    let mut crossing =
        |field: &mut Field, verts: &mut Vec<Vertex>, dir: u8, i: usize, j: usize| -> usize {
            if let Some(&v) = edge_vertex.get(&(dir, i, j)) {
                return v;
            }
            let (p, q) = if dir == 0 {
                ((i, j), (i + 1, j))
            } else {
                ((i, j), (i, j + 1))
            };
            let (vp, vq) = (val[p.1 * nx + p.0], val[q.1 * nx + q.0]);
            let (a, bb) = (node(p.0, p.1), node(q.0, q.1));
            let x = if vp >= 0.0 {
                field.root(a, bb, vp, vq, width)
            } else {
                field.root(bb, a, vq, vp, width)
            };
            verts.push(Vertex { p: x });
            let id = verts.len() - 1;
            edge_vertex.insert((dir, i, j), id);
            id
        };

    // Directed pieces (inside on the left): from -> to, with the box side when along the box.
    let mut pieces: Vec<(usize, usize, Option<BoxSide>)> = Vec::new();
    // Per piece, the cell it crosses (its refinement stays inside it).
    let mut piece_cell: Vec<[[f64; 2]; 2]> = Vec::new();
    for j in 0..nc[1] {
        for i in 0..nc[0] {
            let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let ins: Vec<bool> = corners.iter().map(|&(a, c)| inside(a, c)).collect();
            let edges: [(u8, usize, usize); 4] =
                [(0, i, j), (1, i + 1, j), (0, i, j + 1), (1, i, j)];
            // Crossings in CCW order: (vertex, exit = in -> out).
            let mut xs: Vec<(usize, bool)> = Vec::new();
            for k in 0..4 {
                let (a, c) = (ins[k], ins[(k + 1) % 4]);
                if a != c {
                    let (d, ei, ej) = edges[k];
                    let v = crossing(field, &mut verts, d, ei, ej);
                    xs.push((v, a));
                }
            }
            match xs.len() {
                0 => {}
                2 => {
                    let (e, n) = if xs[0].1 {
                        (xs[0].0, xs[1].0)
                    } else {
                        (xs[1].0, xs[0].0)
                    };
                    pieces.push((e, n, None));
                    piece_cell.push([node(i, j), node(i + 1, j + 1)]);
                }
                4 => {
                    let c = node(i, j);
                    let d = node(i + 1, j + 1);
                    let centre_in = field.m([(c[0] + d[0]) / 2.0, (c[1] + d[1]) / 2.0]) >= 0.0;
                    for k in 0..4 {
                        if xs[k].1 {
                            let other = if centre_in { (k + 1) % 4 } else { (k + 3) % 4 };
                            pieces.push((xs[k].0, xs[other].0, None));
                            piece_cell.push([node(i, j), node(i + 1, j + 1)]);
                        }
                    }
                }
                _ => unreachable!("a cell has 0, 2 or 4 sign changes"),
            }
        }
    }
    // The box's sides, counter-clockwise: corners and crossings in order.
    let mut ring: Vec<(usize, bool, BoxSide)> = Vec::new(); // (vertex, inside after it, side after it)
    let corner_vertex = |verts: &mut Vec<Vertex>, i: usize, j: usize| {
        verts.push(Vertex { p: node(i, j) });
        verts.len() - 1
    };
    let walk: [(BoxSide, Vec<(usize, usize)>); 4] = [
        (BoxSide::YMin, (0..=nc[0]).map(|i| (i, 0)).collect()),
        (BoxSide::XMax, (0..=nc[1]).map(|j| (nc[0], j)).collect()),
        (
            BoxSide::YMax,
            (0..=nc[0]).rev().map(|i| (i, nc[1])).collect(),
        ),
        (BoxSide::XMin, (0..=nc[1]).rev().map(|j| (0, j)).collect()),
    ];
    for (side, nodes) in &walk {
        let (ci, cj) = nodes[0];
        if inside(ci, cj) {
            let v = corner_vertex(&mut verts, ci, cj);
            ring.push((v, true, *side));
        }
        for w in nodes.windows(2) {
            let (p, q) = (w[0], w[1]);
            let (a, c) = (inside(p.0, p.1), inside(q.0, q.1));
            if a != c {
                let key = if p.1 == q.1 {
                    (0u8, p.0.min(q.0), p.1)
                } else {
                    (1u8, p.0, p.1.min(q.1))
                };
                let v = crossing(field, &mut verts, key.0, key.1, key.2);
                ring.push((v, c, *side));
            }
        }
    }
    for k in 0..ring.len() {
        if ring[k].1 {
            let next = ring[(k + 1) % ring.len()].0;
            if next != ring[k].0 {
                pieces.push((ring[k].0, next, Some(ring[k].2)));
                piece_cell.push(b_box);
            }
        }
    }

    // Link the pieces into loops.
    let mut next: Vec<Option<usize>> = vec![None; verts.len()];
    let mut incoming = vec![0u8; verts.len()];
    for (k, p) in pieces.iter().enumerate() {
        if next[p.0].is_some() {
            return Err(FeasibleSliceError::Unlinked {
                point: verts[p.0].p,
            });
        }
        next[p.0] = Some(k);
        incoming[p.1] += 1;
    }
    for (v, vert) in verts.iter().enumerate() {
        if next[v].is_some() != (incoming[v] == 1) || incoming[v] > 1 {
            return Err(FeasibleSliceError::Unlinked { point: vert.p });
        }
    }
    let mut stats = FeasibleStats {
        cells: nc,
        ..FeasibleStats::default()
    };
    let mut labels: Vec<FeasibleArcLabel> = Vec::new();
    let mut ids: Vec<Option<FacetId>> = Vec::new();
    let mut label_of: FastMap<FacetId, usize> = FastMap::default();
    let mut used = vec![false; pieces.len()];
    let mut loops: Vec<Vec<Arc>> = Vec::new();
    for start in 0..pieces.len() {
        if used[start] {
            continue;
        }
        let mut arcs: Vec<Arc> = Vec::new();
        let mut k = start;
        while !used[k] {
            used[k] = true;
            let (from, to, side) = pieces[k];
            let (p, q) = (verts[from].p, verts[to].p);
            match side {
                Some(sd) => push_arc(&mut arcs, ArcLabel::Box(sd), vec![p, q]),
                None => {
                    let cell = piece_cell[k];
                    // Remembered by the field: each vertex's margin is evaluated once.
                    let (fp, fq) = (field.binding(p), field.binding(q));
                    let mut pts: Vec<End> = Vec::new();
                    refine_piece(field, cell, (p, fp), (q, fq), tol, 0, &mut pts, &mut stats);
                    let mut prev = p;
                    for (x, f) in pts {
                        let id = match f {
                            Some(f) => {
                                let next_id = labels.len();
                                *label_of.entry(f).or_insert_with(|| {
                                    labels.push(FeasibleArcLabel {
                                        cables: facets.cables(f),
                                        sign: f.sign,
                                    });
                                    ids.push(Some(f));
                                    next_id
                                })
                            }
                            None => 0,
                        };
                        push_arc(&mut arcs, ArcLabel::Minor(id), vec![prev, x]);
                        prev = x;
                    }
                }
            }
            match next[to] {
                Some(n) => k = n,
                None => return Err(FeasibleSliceError::Unlinked { point: verts[to].p }),
            }
        }
        // The loop may start in the middle of an arc: join its last arc to its first.
        if arcs.len() > 1 && arcs[0].label == arcs[arcs.len() - 1].label {
            let first = arcs.remove(0);
            let last = arcs.last_mut().expect("more than one arc");
            last.points.extend_from_slice(&first.points[1..]);
        }
        loops.push(arcs);
    }
    if labels.is_empty()
        && loops
            .iter()
            .flatten()
            .any(|a| matches!(a.label, ArcLabel::Minor(_)))
    {
        labels.push(FeasibleArcLabel {
            cables: Vec::new(),
            sign: 0,
        });
        ids.push(None);
    }
    Ok(Contour {
        regions: assemble(loops),
        labels,
        ids,
        stats,
        val,
        nc,
    })
}

/// Grid cells per coarse cell along each axis: the margin is evaluated first at the coarse
/// nodes, and finer nodes only inside cells that are not settled (see [`grid_values`]).
const COARSE: usize = 4;

/// The margin at the fine grid's nodes (row-major), where it can matter, coarse to fine: first
/// at every [`COARSE`]-th node; a cell is *settled* when its corners agree in sign and its
/// smallest |M| exceeds [`SLOPE_SAFETY`] × (the largest difference quotient along the edges of
/// it and its evaluated neighbours at its level, and its parent's) × half its diagonal (the
/// disks of radius |M| / (safety × slope) around its corners cover it). A cell whose corners
/// agree but fall short is looked at in its centre first: it is settled when the centre has the
/// same sign and the five values (the slope now also over the centre's quotients) exceed the
/// safety × slope × half the cell's longer side (each quarter cell is covered by the disks of
/// its outer corner and of the centre). An unsettled cell is halved (its edge midpoints and
/// centre evaluated) down to the fine cells.
/// A settled cell's fine nodes that no unsettled cell evaluated take its sign (±∞, "not
/// evaluated"). Where a node on a settled cell's side, evaluated for a finer neighbour, has the
/// other sign, the fine edge between them is a crossing like any other: its root is found on M
/// itself (a filled value stands only for its sign), and a wrong sign there would fail the
/// vertex check, never pass silently.
fn grid_values(
    field: &mut Field,
    nc: [usize; 2],
    node: &dyn Fn(usize, usize) -> [f64; 2],
) -> Vec<f64> {
    let nx = nc[0] + 1;
    let mut val = vec![f64::NAN; nx * (nc[1] + 1)];
    // The margin at the nodes `ks` (row-major indices) not yet known, evaluated together.
    let evaluate = |field: &mut Field, val: &mut [f64], ks: &mut Vec<usize>| {
        ks.sort_unstable();
        ks.dedup();
        ks.retain(|&k| val[k].is_nan());
        let qs: Vec<[f64; 2]> = ks.iter().map(|&k| node(k % nx, k / nx)).collect();
        for (&k, v) in ks.iter().zip(field.m_many(&qs)) {
            val[k] = v;
        }
        ks.clear();
    };
    let mut todo = Vec::new();
    let cc = [nc[0].div_ceil(COARSE), nc[1].div_ceil(COARSE)];
    if cc[0] < 3 || cc[1] < 3 {
        todo.extend(0..val.len());
        evaluate(field, &mut val, &mut todo);
        return val;
    }
    // A cell: fine index ranges [i0, i1] × [j0, j1], and the slope bound it inherits.
    type Cell = ([usize; 4], f64);
    let mut cells: Vec<Cell> = Vec::new();
    for cj in 0..cc[1] {
        for ci in 0..cc[0] {
            let c = [
                ci * COARSE,
                ((ci + 1) * COARSE).min(nc[0]),
                cj * COARSE,
                ((cj + 1) * COARSE).min(nc[1]),
            ];
            todo.extend([
                c[2] * nx + c[0],
                c[2] * nx + c[1],
                c[3] * nx + c[0],
                c[3] * nx + c[1],
            ]);
            cells.push((c, 0.0));
        }
    }
    evaluate(field, &mut val, &mut todo);
    let mut settled: Vec<([usize; 4], bool)> = Vec::new();
    let mut step = COARSE;
    while !cells.is_empty() {
        let corners = |val: &[f64], c: &[usize; 4]| {
            [
                val[c[2] * nx + c[0]],
                val[c[2] * nx + c[1]],
                val[c[3] * nx + c[1]],
                val[c[3] * nx + c[0]],
            ]
        };
        let size = |c: &[usize; 4]| {
            let (p, q) = (node(c[0], c[2]), node(c[1], c[3]));
            [q[0] - p[0], q[1] - p[1]]
        };
        // Each cell's own largest difference quotient, keyed by its position at this level.
        let mut own: FastMap<(usize, usize), f64> = FastMap::default();
        own.reserve(cells.len());
        for (c, _) in &cells {
            let v = corners(&val, c);
            let h = size(c);
            let q = if v.iter().all(|x| x.is_finite()) {
                ((v[1] - v[0]).abs() / h[0])
                    .max((v[2] - v[3]).abs() / h[0])
                    .max((v[3] - v[0]).abs() / h[1])
                    .max((v[2] - v[1]).abs() / h[1])
            } else {
                f64::INFINITY
            };
            own.insert((c[0] / step, c[2] / step), q);
        }
        let mut next: Vec<Cell> = Vec::new();
        // Halve: the children's corners.
        let mut halve = |c: &[usize; 4], slope: f64, todo: &mut Vec<usize>| {
            let mi = (c[0] + step / 2).min(c[1]);
            let mj = (c[2] + step / 2).min(c[3]);
            for (a0, a1) in [(c[0], mi), (mi, c[1])] {
                for (b0, b1) in [(c[2], mj), (mj, c[3])] {
                    if a0 < a1 && b0 < b1 {
                        todo.extend([b0 * nx + a0, b0 * nx + a1, b1 * nx + a0, b1 * nx + a1]);
                        next.push(([a0, a1, b0, b1], slope));
                    }
                }
            }
        };
        // Cells whose corners agree but do not settle them: their centres are looked at first.
        let centre = |c: &[usize; 4]| (c[2] + step / 2) * nx + c[0] + step / 2;
        let mut centred: Vec<([usize; 4], f64, bool)> = Vec::new();
        for (c, inherited) in &cells {
            let v = corners(&val, c);
            let (ci, cj) = (c[0] / step, c[2] / step);
            let mut slope = *inherited;
            for nj in cj.saturating_sub(1)..=cj + 1 {
                for ni in ci.saturating_sub(1)..=ci + 1 {
                    if let Some(q) = own.get(&(ni, nj)) {
                        slope = slope.max(*q);
                    }
                }
            }
            let inside = v[0] >= 0.0;
            let agree = v.iter().all(|&x| (x >= 0.0) == inside && x.is_finite());
            let h = size(c);
            let least = v.iter().map(|x| x.abs()).fold(f64::INFINITY, f64::min);
            if agree && least > SLOPE_SAFETY * slope * h[0].hypot(h[1]) / 2.0 {
                settled.push((*c, inside));
                continue;
            }
            if step == 1 {
                continue;
            }
            if agree && c[1] - c[0] == step && c[3] - c[2] == step {
                todo.push(centre(c));
                centred.push((*c, slope, inside));
            } else {
                halve(c, slope, &mut todo);
            }
        }
        // A centre of the corners' sign settles its cell when the five disks of radius
        // |M| / (safety × slope) cover it: each quarter cell is covered by the disks of its
        // outer corner and the centre once both radii reach the larger half side.
        evaluate(field, &mut val, &mut todo);
        for (c, slope, inside) in centred {
            let v = corners(&val, &c);
            let mc = val[centre(&c)];
            let h = size(&c);
            let half = h[0].hypot(h[1]) / 2.0;
            let slope = v.iter().fold(slope, |q, &x| q.max((mc - x).abs() / half));
            let least = v.iter().fold(mc.abs(), |a, x| a.min(x.abs()));
            if mc.is_finite()
                && (mc >= 0.0) == inside
                && least > SLOPE_SAFETY * slope * h[0].max(h[1]) / 2.0
            {
                settled.push((c, inside));
            } else {
                halve(&c, slope, &mut todo);
            }
        }
        evaluate(field, &mut val, &mut todo);
        cells = next;
        step /= 2;
    }
    for (c, inside) in settled {
        for j in c[2]..=c[3] {
            for i in c[0]..=c[1] {
                let v = &mut val[j * nx + i];
                if v.is_nan() {
                    *v = if inside {
                        f64::INFINITY
                    } else {
                        f64::NEG_INFINITY
                    };
                }
            }
        }
    }
    val
}

/// How far beyond the grid's local slope a cell's corner values are trusted: a cell whose
/// corners agree in sign, but whose smallest |M| is within this many times (local slope × half
/// its diagonal), is probed inside. The local slope is the largest difference quotient along the
/// grid edges of the cell and its eight neighbours.
const SLOPE_SAFETY: f64 = 2.0;

/// Whether the grid may have missed a feature between its nodes: every cell whose corners agree
/// in sign, but whose margin could change sign inside it by the local slope estimate, is probed
/// at its centre and its four quarter points; a probe on the other side of the regions' verdict,
/// farther than twice the tolerance `tol` from their boundary, means a feature the grid did not
/// see (the caller then doubles the grid). Nearer the boundary the regions' chords may rightly
/// disagree with M (they are within `tol` of the curve, not on it), as they may with `verify`.
fn missed_feature(
    field: &mut Field,
    regions: &Regions,
    val: &[f64],
    nc: [usize; 2],
    b: [[f64; 2]; 2],
    tol: f64,
) -> bool {
    let wrong = |q: [f64; 2], m: f64| {
        (m >= 0.0) != regions.contains(q) && regions.boundary_distance(q) > 2.0 * tol
    };
    let nx = nc[0] + 1;
    let h = [
        (b[0][1] - b[0][0]) / nc[0] as f64,
        (b[1][1] - b[1][0]) / nc[1] as f64,
    ];
    let v = |i: usize, j: usize| val[j * nx + i];
    // Per cell, the largest difference quotient of its own four edges.
    let mut own = vec![0.0f64; nc[0] * nc[1]];
    for j in 0..nc[1] {
        for i in 0..nc[0] {
            let c = [v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)];
            if c.iter().all(|x| x.is_finite()) {
                own[j * nc[0] + i] = ((c[1] - c[0]).abs() / h[0])
                    .max((c[2] - c[3]).abs() / h[0])
                    .max((c[3] - c[0]).abs() / h[1])
                    .max((c[2] - c[1]).abs() / h[1]);
            } else {
                own[j * nc[0] + i] = 0.0; // settled on the coarse grid: no slope seen
            }
        }
    }
    let half = h[0].hypot(h[1]) / 2.0;
    let mut probes: Vec<([f64; 2], f64)> = Vec::new();
    for j in 0..nc[1] {
        for i in 0..nc[0] {
            let c = [v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)];
            let inside = c[0] >= 0.0;
            if c.iter().any(|&x| (x >= 0.0) != inside) {
                continue; // the cell's crossings are traced
            }
            if c.iter().any(|x| !x.is_finite()) {
                continue; // settled on the coarse grid (see grid_values)
            }
            let mut slope = 0.0f64;
            for dj in -1i64..=1 {
                for di in -1i64..=1 {
                    let (ii, jj) = (i as i64 + di, j as i64 + dj);
                    if ii >= 0 && jj >= 0 && (ii as usize) < nc[0] && (jj as usize) < nc[1] {
                        slope = slope.max(own[jj as usize * nc[0] + ii as usize]);
                    }
                }
            }
            let least = c.iter().map(|x| x.abs()).fold(f64::INFINITY, f64::min);
            if !(least <= SLOPE_SAFETY * slope * half) {
                continue;
            }
            let x0 = [b[0][0] + i as f64 * h[0], b[1][0] + j as f64 * h[1]];
            probes.push((x0, slope));
        }
    }
    // The centres (evaluated together), then the quarter points only where the centre's value
    // could still hide a sign change in a quarter cell.
    let centres: Vec<[f64; 2]> = probes
        .iter()
        .map(|(x0, _)| [x0[0] + 0.5 * h[0], x0[1] + 0.5 * h[1]])
        .collect();
    let mut quarters = Vec::new();
    for (((x0, slope), c), mc) in probes.iter().zip(&centres).zip(field.m_many(&centres)) {
        if wrong(*c, mc) {
            return true;
        }
        if mc.abs() <= SLOPE_SAFETY * slope * half / 2.0 {
            for (fx, fy) in [(0.25, 0.25), (0.75, 0.25), (0.75, 0.75), (0.25, 0.75)] {
                quarters.push([x0[0] + fx * h[0], x0[1] + fy * h[1]]);
            }
        }
    }
    let values = field.m_many(&quarters);
    quarters.iter().zip(values).any(|(q, m)| wrong(*q, m))
}

/// Appends a piece to the loop's arcs, joining it to the last arc when they share a label.
fn push_arc(arcs: &mut Vec<Arc>, label: ArcLabel, pts: Vec<[f64; 2]>) {
    if let Some(last) = arcs.last_mut() {
        if last.label == label {
            last.points.extend_from_slice(&pts[1..]);
            return;
        }
    }
    arcs.push(Arc { label, points: pts });
}

/// A point of the boundary with the facet binding there (`None`: no facet, a box corner or a
/// cable of zero length).
type End = ([f64; 2], Option<FacetId>);

/// Appends the points after `p` up to and including `q` (both on the boundary, inside on the
/// left) that bring the polyline within `tol` of the curve, each with the label of the segment
/// that ends at it: a crease point first when the ends bind different facets, else the chord's
/// midpoint projected onto the boundary along its normal (inside the piece's cell).
#[allow(clippy::too_many_arguments)]
fn refine_piece(
    field: &mut Field,
    cell: [[f64; 2]; 2],
    p: End,
    q: End,
    tol: f64,
    depth: u32,
    out: &mut Vec<End>,
    stats: &mut FeasibleStats,
) {
    let finish = |field: &mut Field, out: &mut Vec<End>| {
        let label = if p.1 == q.1 {
            q.1
        } else {
            field.binding([(p.0[0] + q.0[0]) / 2.0, (p.0[1] + q.0[1]) / 2.0])
        };
        out.push((q.0, label));
    };
    let d = [q.0[0] - p.0[0], q.0[1] - p.0[1]];
    let len = d[0].hypot(d[1]);
    if depth >= MAX_REFINE_DEPTH {
        stats.unrefined += 1;
        return finish(field, out);
    }
    if len <= tol {
        return finish(field, out);
    }
    if let (Some(a), Some(b)) = (p.1, q.1) {
        if a != b {
            if let Some(x) = crease(field, cell, (a, b), p.0, q.0, field.delta) {
                stats.creases += 1;
                refine_piece(field, cell, p, (x, Some(a)), tol, depth + 1, out, stats);
                refine_piece(field, cell, (x, Some(b)), q, tol, depth + 1, out, stats);
                return;
            }
        }
    }
    let mid = [(p.0[0] + q.0[0]) / 2.0, (p.0[1] + q.0[1]) / 2.0];
    let nrm = [d[1] / len, -d[0] / len]; // outward: inside is on the left
                                         // How far the normal line runs inside the cell on each side of the midpoint.
    let reach = |dir: f64| -> f64 {
        let mut t = f64::INFINITY;
        for k in 0..2 {
            let v = dir * nrm[k];
            if v > 0.0 {
                t = t.min((cell[1][k] - mid[k]) / v);
            } else if v < 0.0 {
                t = t.min((cell[0][k] - mid[k]) / v);
            }
        }
        t.max(0.0)
    };
    let (back, ahead) = (reach(-1.0), reach(1.0));
    let mut r = len / 2.0;
    let mut found = None;
    for _ in 0..4 {
        let a = [mid[0] - r.min(back) * nrm[0], mid[1] - r.min(back) * nrm[1]];
        let b = [
            mid[0] + r.min(ahead) * nrm[0],
            mid[1] + r.min(ahead) * nrm[1],
        ];
        let (fb, fbf) = field.outside(b, &[p.1, q.1]);
        if fb < 0.0 {
            let fa = field.m(a);
            if fa >= 0.0 {
                found = Some((a, b, fa, fb, fbf));
                break;
            }
        } else {
            // M ≥ 0 ahead (`fb` is M there): where the boundary is behind the chord (a short
            // piece that refinement left with the inside on its right, seen at a tight bend)
            // it is bracketed from the other side, instead of marching through the region.
            let (fa, faf) = field.outside(a, &[p.1, q.1]);
            if fa < 0.0 {
                found = Some((b, a, fb, fa, faf));
                break;
            }
        }
        r /= 4.0;
    }
    // Not in the cell: a horn narrower than the grid runs on along the normal (the piece closes
    // it across), or the curve bulges out of the cell. March on beyond the cell; the pieces of a
    // point found there are refined within the whole box.
    let mut cell = cell;
    if found.is_none() && field.reach {
        found = reach_beyond(field, mid, nrm, len / 2.0).map(|(a, b, fa, fb)| (a, b, fa, fb, None));
        cell = field.bbox;
    }
    let Some((a, b, fa, fb, fbf)) = found else {
        stats.unrefined += 1;
        return finish(field, out);
    };
    // To decide, the curve's point is needed to an eighth of the tolerance; only a point that is
    // kept is found to the last bits.
    let far = |p: [f64; 2]| (p[0] - mid[0]).hypot(p[1] - mid[1]);
    let (a, b, fa, fb, fbf) = field.bracket(a, b, fa, fb, tol / 8.0, fbf);
    if far(a).max(far(b)) <= tol {
        return finish(field, out);
    }
    let x = field
        .bracket(a, b, fa, fb, ROOT_WIDTH * len.max(tol), fbf)
        .0;
    if far(x) <= tol {
        return finish(field, out);
    }
    let fx = field.binding(x);
    refine_piece(field, cell, p, (x, fx), tol, depth + 1, out, stats);
    refine_piece(field, cell, (x, fx), q, tol, depth + 1, out, stats);
}

/// Steps along the chord's normal beyond its cell (at most this many).
const MAX_REACH: usize = 256;

/// The boundary along `nrm` (outward) from `mid`, marching until the margin's sign changes within
/// the box (steps from `first`, doubling up to half a grid cell): the bracket (inside point,
/// outside point and their values).
#[allow(clippy::type_complexity)]
fn reach_beyond(
    field: &mut Field,
    mid: [f64; 2],
    nrm: [f64; 2],
    first: f64,
) -> Option<([f64; 2], [f64; 2], f64, f64)> {
    let m0 = field.m(mid);
    // Inside at the midpoint: the boundary lies ahead (outward); outside: behind.
    let dir = if m0 >= 0.0 { 1.0 } else { -1.0 };
    let mut prev = (mid, m0);
    let bx = field.bbox;
    let (mut step, mut t) = (first.min(field.cell / 2.0), 0.0);
    for _ in 0..MAX_REACH {
        t += dir * step;
        step = (2.0 * step).min(field.cell / 2.0);
        let q = [mid[0] + t * nrm[0], mid[1] + t * nrm[1]];
        if (0..2).any(|i| q[i] < bx[0][i] || q[i] > bx[1][i]) {
            return None;
        }
        let mq = field.m(q);
        if (mq >= 0.0) != (m0 >= 0.0) {
            return Some(if m0 >= 0.0 {
                (prev.0, q, prev.1, mq)
            } else {
                (q, prev.0, mq, prev.1)
            });
        }
        prev = (q, mq);
    }
    None
}

/// The point between `p` and `q` where facets `a` and `b` both vanish (Newton's method on the
/// two with a finite-difference Jacobian), if it converges near the chord and both bind there.
fn crease(
    field: &mut Field,
    cell: [[f64; 2]; 2],
    (a, b): (FacetId, FacetId),
    p: [f64; 2],
    q: [f64; 2],
    delta: f64,
) -> Option<[f64; 2]> {
    let len = (q[0] - p[0]).hypot(q[1] - p[1]);
    let mid = [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0];
    let mut x = mid;
    let h = 1e-7 * len.max(1e-9);
    for _ in 0..30 {
        let fa = field.facet(a, x)?;
        let fb = field.facet(b, x)?;
        let ga = [
            (field.facet(a, [x[0] + h, x[1]])? - fa) / h,
            (field.facet(a, [x[0], x[1] + h])? - fa) / h,
        ];
        let gb = [
            (field.facet(b, [x[0] + h, x[1]])? - fb) / h,
            (field.facet(b, [x[0], x[1] + h])? - fb) / h,
        ];
        let det = ga[0] * gb[1] - ga[1] * gb[0];
        if !(det.abs() > 0.0) {
            return None;
        }
        let dx = [
            (fa * gb[1] - fb * ga[1]) / det,
            (ga[0] * fb - gb[0] * fa) / det,
        ];
        x = [x[0] - dx[0], x[1] - dx[1]];
        if (x[0] - mid[0]).hypot(x[1] - mid[1]) > len {
            return None;
        }
        if dx[0].hypot(dx[1]) <= 1e-14 * len {
            break;
        }
    }
    // A crease at an end of the chord is that end (already a vertex).
    let gap = (x[0] - p[0])
        .hypot(x[1] - p[1])
        .min((x[0] - q[0]).hypot(x[1] - q[1]));
    if !(gap > 1e-6 * len) {
        return None;
    }
    // Between the ends along the chord: where the two facets nearly coincide (a near-tangent
    // pair) the crease is ill-conditioned and can fall beyond an end, which would fold the
    // boundary back on itself.
    let t = ((x[0] - p[0]) * (q[0] - p[0]) + (x[1] - p[1]) * (q[1] - p[1])) / (len * len);
    if !(t > 0.0 && t < 1.0) {
        return None;
    }
    // It must be a point of the boundary (M changes sign within the vertex bound of it), and
    // inside the piece's cell.
    let inside_cell = (0..2).all(|k| x[k] >= cell[0][k] && x[k] <= cell[1][k]);
    (inside_cell && on_boundary(field, x, [q[0] - p[0], q[1] - p[1]], delta, Some(a))).then_some(x)
}

/// Loops into regions: counter-clockwise loops are outer boundaries, clockwise ones holes of the
/// smallest outer loop around them.
fn assemble(loops: Vec<Vec<Arc>>) -> Regions {
    let area = |arcs: &[Arc]| -> f64 {
        let mut s = 0.0;
        for a in arcs {
            for w in a.points.windows(2) {
                s += w[0][0] * w[1][1] - w[1][0] * w[0][1];
            }
        }
        s / 2.0
    };
    let mut outers: Vec<(Vec<Arc>, f64)> = Vec::new();
    let mut holes: Vec<(Vec<Arc>, f64)> = Vec::new();
    for l in loops {
        let a = area(&l);
        if a > 0.0 {
            outers.push((l, a));
        } else if a < 0.0 {
            holes.push((l, a));
        }
    }
    let mut regions: Vec<Region> = outers
        .iter()
        .map(|(o, a)| Region {
            outer: o.clone(),
            holes: Vec::new(),
            area: *a,
        })
        .collect();
    for (h, a) in holes {
        let p = h[0].points[0];
        let p2 = h[0].points[h[0].points.len() / 2];
        let probe = [(p[0] + p2[0]) / 2.0, (p[1] + p2[1]) / 2.0];
        let owner = outers
            .iter()
            .enumerate()
            .filter(|(_, (o, _))| point_in_loop(o, p) || point_in_loop(o, probe))
            .min_by(|x, y| x.1 .1.total_cmp(&y.1 .1))
            .map(|(i, _)| i);
        if let Some(i) = owner {
            regions[i].area += a;
            regions[i].holes.push(h);
        }
    }
    regions.sort_by(|x, y| y.area.total_cmp(&x.area));
    let total = regions.iter().map(|r| r.area).sum();
    Regions {
        regions,
        area: total,
        corners: Vec::new(),
    }
}

/// The self-check (see the module docs); `ids[k]` the facet of the arcs labelled k, whose
/// function shows M < 0 beside a vertex cheaply (see [`on_boundary`]).
fn check(
    field: &mut Field,
    s: &mut FeasibleSlice,
    ids: &[Option<FacetId>],
    diag: f64,
) -> Result<(), FeasibleSliceError> {
    let delta = VERTEX_ON_FACET * diag;
    let mut segs: Vec<[[f64; 2]; 2]> = Vec::new();
    let mut count = 0;
    for r in &s.workspace.regions {
        for arcs in std::iter::once(&r.outer).chain(&r.holes) {
            for a in arcs {
                for w in a.points.windows(2) {
                    segs.push([w[0], w[1]]);
                }
                let ArcLabel::Minor(id) = a.label else {
                    continue;
                };
                let hint = ids.get(id).copied().flatten();
                for w in a.points.windows(2) {
                    count += 1;
                    let along = [w[1][0] - w[0][0], w[1][1] - w[0][1]];
                    if !on_boundary(field, w[1], along, delta, hint) {
                        return Err(FeasibleSliceError::OffFacet {
                            point: w[1],
                            distance: delta,
                        });
                    }
                }
            }
        }
    }
    s.stats.vertices = count;
    s.stats.max_vertex_distance = delta;
    if let Some(p) = first_crossing(&segs) {
        return Err(FeasibleSliceError::Crossing { point: p });
    }
    // The LP at points of a Halton sequence in the box, away from the boundary.
    let b = s.bounds;
    let mut checked = 0;
    let margin = 2.0 * s.tolerance;
    let scale = field.req.force_scale();
    for k in 1..=4 * FEASIBLE_CHECK_POINTS {
        if checked == FEASIBLE_CHECK_POINTS {
            break;
        }
        let (u, v) = (halton(k, 2), halton(k, 3));
        let q = [
            b[0][0] + u * (b[0][1] - b[0][0]),
            b[1][0] + v * (b[1][1] - b[1][0]),
        ];
        if s.workspace.boundary_distance(q) <= margin {
            continue;
        }
        let m = field.m(q);
        if !(m.abs() > LP_DECISIVE * scale) {
            continue;
        }
        let p = field.point(q);
        let Ok(a) = field.frame.structure_matrix(&p) else {
            continue;
        };
        let lp = super::lp_feasible(&a, field.req)?;
        let region = s.workspace.contains(q);
        checked += 1;
        if lp != region {
            return Err(FeasibleSliceError::Disagrees {
                point: q,
                region,
                lp,
                margin: m,
            });
        }
    }
    s.stats.checked_points = checked;
    Ok(())
}

/// Whether the boundary (M = 0) passes within `delta` of `p`: M changes sign between points
/// within `delta` of it (across the polyline's normal at `p`, else in eight directions). M is
/// continuous, so a sign change proves a zero between. M < 0 is shown by the `hint` facet's
/// function where it is negative (M is the least of them), else by M itself.
fn on_boundary(
    field: &mut Field,
    p: [f64; 2],
    along: [f64; 2],
    delta: f64,
    hint: Option<FacetId>,
) -> bool {
    let len = along[0].hypot(along[1]);
    let mut signs = [false; 2];
    let mut see = |field: &mut Field, q: [f64; 2]| {
        // Once M < 0 has been seen, only M ≥ 0 is looked for: the hint cannot show it.
        let hints: &[Option<FacetId>] = if signs[0] { &[] } else { &[hint] };
        signs[usize::from(field.outside(q, hints).0 >= 0.0)] = true;
        signs[0] && signs[1]
    };
    if see(field, p) {
        return true;
    }
    if len > 0.0 {
        let nrm = [along[1] / len, -along[0] / len];
        for s in [1.0, -1.0] {
            if see(
                field,
                [p[0] + s * delta * nrm[0], p[1] + s * delta * nrm[1]],
            ) {
                return true;
            }
        }
    }
    (0..8).any(|k| {
        let t = k as f64 * std::f64::consts::FRAC_PI_4;
        see(field, [p[0] + delta * t.cos(), p[1] + delta * t.sin()])
    })
}

/// The k-th point of the van der Corput sequence in `base`.
fn halton(mut k: usize, base: usize) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while k > 0 {
        f /= base as f64;
        r += f * (k % base) as f64;
        k /= base;
    }
    r
}

/// A point where two non-adjacent segments cross (sweep over the segments sorted by their
/// least x; exact orientation predicates).
fn first_crossing(segs: &[[[f64; 2]; 2]]) -> Option<[f64; 2]> {
    let mut order: Vec<usize> = (0..segs.len()).collect();
    let lo = |s: &[[f64; 2]; 2]| s[0][0].min(s[1][0]);
    let hi = |s: &[[f64; 2]; 2]| s[0][0].max(s[1][0]);
    order.sort_by(|&a, &b| lo(&segs[a]).total_cmp(&lo(&segs[b])));
    let orient = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        robust::orient2d(
            robust::Coord { x: a[0], y: a[1] },
            robust::Coord { x: b[0], y: b[1] },
            robust::Coord { x: c[0], y: c[1] },
        )
    };
    for (k, &i) in order.iter().enumerate() {
        let s = segs[i];
        for &j in &order[k + 1..] {
            let t = segs[j];
            if lo(&t) > hi(&s) {
                break;
            }
            // Segments that share an end point are neighbours along a loop.
            if s.iter().any(|p| t.contains(p)) {
                continue;
            }
            let (ylo, yhi) = (s[0][1].min(s[1][1]), s[0][1].max(s[1][1]));
            if t[0][1].max(t[1][1]) < ylo || t[0][1].min(t[1][1]) > yhi {
                continue;
            }
            let d1 = orient(s[0], s[1], t[0]);
            let d2 = orient(s[0], s[1], t[1]);
            let d3 = orient(t[0], t[1], s[0]);
            let d4 = orient(t[0], t[1], s[1]);
            if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
                return Some(s[0]);
            }
        }
    }
    None
}
