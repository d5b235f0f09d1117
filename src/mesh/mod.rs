//! The constant-orientation workspace in 3-D as a closed, oriented triangle mesh whose vertices
//! lie exactly on the minors' zero sets.
//!
//! **Method.** Every minor is recovered as a trivariate cubic over the box ([`BoxPolys`]). The box
//! is divided into a grid of cubes, each split into six tetrahedra along its main diagonal (the
//! Kuhn split: one rule for every cube, so neighbouring tetrahedra share faces exactly).
//! Membership (some sub-robot closed by the minors' signs) is decided exactly at every node. On
//! each edge whose ends differ, the minors restricted to the edge are univariate cubics; their
//! real roots split the edge into intervals of constant signs, so the point where membership
//! switches and the minor responsible are found exactly. Inside a tetrahedron the surface is the
//! polygon through its edge points; where two consecutive edge points lie on different minors K
//! and L, the crease point `Δ_K = Δ_L = 0` on the face between them is found by Newton's method
//! on {Δ_K, Δ_L, face plane}, once per face and shared by the two tetrahedra of that face. A
//! crease point counts only if the workspace's boundary passes through it (membership differs
//! around it). Roots beyond the face (a point where many minors vanish, such as an effective
//! anchor in the face's plane, attracts Newton's method) are deflated and the search repeated;
//! where two minors share a plane of zeros the crease is followed along one minor's curve until
//! the other changes sign; where the Jacobian is singular at the root a damped Gauss-Newton step
//! takes over. The polygon is then cut along its creases, so creases stay sharp: a run of one
//! minor whose neighbours lie on the same minor is a tongue cut off along its crease chord; m
//! patches left (up to [`MAX_CORNER_PATCHES`]) meet at m − 2 corners {Δ_K, Δ_L, Δ_M} joined by
//! creases, the first triangulation of the polygon of patches whose corners are all found. The
//! box closes the workspace: on each box face the triangles of the grid are clipped to the
//! workspace with the same edge and crease points. Where the cell rules cannot place the surface
//! in a tetrahedron (a crease not found on a face, a polygon that cannot be cut along its
//! creases, a corner beyond reach or taken from more than half a cell away, a crease edge with
//! no point of its crease across its midpoint), that tetrahedron is bisected by Maubach's rule
//! (see `refine`: the partition stays conforming, every face shared whole by two tetrahedra),
//! its triangles dropped and its descendants processed afresh, up to three levels of half-size
//! cubes; if the refined mesh fails the check below, the grid's own mesh is used. Triangles
//! whose centroids, and edges whose midpoints, are farther than the tolerance from their
//! surfaces are refined by edge bisection, each new vertex projected onto the surfaces its edge
//! lies on (a minor, a crease of two, or a minor and a box face), both triangles of an edge
//! split together so the mesh stays closed.
//! Edges of zero length (a corner found exactly at a crease point) are collapsed, and triangles of
//! zero area flipped away, before the check.
//!
//! **Guaranteed**, and checked before anything is returned ([`check_mesh`], with parry's
//! half-edge topology): the mesh is closed and manifold (every edge in exactly two triangles, in
//! opposite directions; every vertex star one fan), has no triangle of zero area, is
//! consistently oriented with a positive volume; every vertex lies on the surfaces it is labelled
//! with (minors to `|Δ|/‖∇Δ‖ ≤` [`MESH_ON_SURFACE`] × the box diagonal, box faces exactly). A
//! mesh that cannot be made so is an error ([`MeshError::Inconsistent`]), never a mesh with
//! holes. Self-intersection is counted, not refused (`crossing_pairs`, see `crossing`): where
//! four or more minors meet at one point, neighbouring tetrahedra each take a corner there (the
//! same point for different triples) and their triangles can fold over one another. Such
//! corners are merged into one vertex (and the pockets of no volume this leaves removed) when
//! the result passes the check with fewer crossings: on kntu8 at the default tolerance this
//! removes all 6 crossing pairs; 17 remain on it at (10°, −5°, 20°) (29 before), and 18 on
//! ipanema1, where edge bisection folds next to its effective anchors.
//!
//! **Not guaranteed**, and counted in [`MeshStats`] (for what is left after refinement): a face
//! whose trace passes a small patch of a third minor M gets the two creases K∩M and M∩L; where
//! none is found, the cell is fanned from a vertex on one of its minors (`unresolved_cells`); a
//! corner beyond reach, or more patches than [`MAX_CORNER_PATCHES`] meeting in one tetrahedron,
//! is closed by the polygon of its crease points (`chamfered_corners`); a corner more than half a
//! cell beyond its tetrahedron is used all the same (`distant_corners`); where neither a crease
//! point with the boundary through it nor a third minor's path is found, the nearest common zero
//! on the face is used (`off_boundary_creases`: harmless on a plane of zeros two minors share,
//! elsewhere the mesh can reach out to it by up to a cell); a grid whose check fails is tried
//! again with that fallback before the third minor. `max_deviation` reports how far triangle
//! centroids lie from their surfaces (first-order, bounded by the nearest vertex on the surface):
//! within the tolerance on kntu8, ipanema1 and kntu8 at (10°, −5°, 20°) at the default
//! tolerance, whose tip, where five patches meet within a third of a cell, is refined. Edge
//! bisection refines only triangles whose vertices lie on their minor, and moves a crease vertex
//! at most the edge's length: where two minors meet at a shallow angle (2° on rotated kntu8 at
//! 1.25e-4 of the diagonal) the crease can lie farther from its chord, and a triangle stays up to
//! 1.2× the tolerance from its surface. Refinement does not separate patches next to an
//! effective anchor or along a plane through several anchors, where many minors vanish
//! together. Features thinner than a cell whose nodes all agree are missed (a wedge along kntu8's
//! anchor plane z = −0.45: its cut 1 mm above the plane is 5.8 mm from the slice there, while
//! cuts 5 mm above and higher are within 2× the tolerance). Where the cell rules cannot join a
//! sharp feature consistently the check fails, the grid is made one cell finer (up to
//! [`MESH_RETRIES`] times, each also moving the grid's planes), and if every grid fails the
//! result is the error above (none of the 68 random and degenerate designs of the tests; 3 of 340
//! in the long run, each with four to six anchors in one plane).

use crate::kinematics::{effective_orientation, Frame};
use crate::minors::{BoxPolys, MinorSet, MinorsError};
use crate::poly::{cross, dot, lerp, norm, real_roots_in, sign_of, sub, Poly3};
use crate::robot::{Robot, RobotKind};
use crate::tolerance::{HULL_MARGIN, IDENTICALLY_ZERO};
use std::collections::HashMap;
use std::time::Instant;

mod crossing;
mod refine;

/// The default tolerance, as a fraction of the box diagonal: 1e-4 gives about 40 cells per
/// axis on a robot with curvature radii of the order of its size.
pub const DEFAULT_MESH_TOLERANCE_FRACTION: f64 = 1e-4;
/// Finest accepted tolerance, as a fraction of the box diagonal: beyond it the grid outgrows
/// memory (a million cells per axis).
pub const MIN_MESH_TOLERANCE_FRACTION: f64 = 1e-8;
/// Coarsest accepted tolerance, as a fraction of the box diagonal.
pub const MAX_MESH_TOLERANCE_FRACTION: f64 = 1e-2;
/// Most cells per axis: 256³ nodes take about half a minute to classify.
pub const MAX_CELLS_PER_AXIS: usize = 256;
/// Fewest cells per axis, so that a coarse tolerance still resolves the robot's shape.
pub const MIN_CELLS_PER_AXIS: usize = 8;
/// A vertex is accepted on a minor when `|Δ|/‖∇Δ‖` is at most this fraction of the box
/// diagonal: edge roots and Newton's method give about 1e-15.
pub const MESH_ON_SURFACE: f64 = 1e-10;
/// Interior grid planes are shifted by these fractions of a cell (different per axis), so that
/// the symmetry planes of a robot hold no node and no crease line of a symmetric robot lies in
/// the diagonal faces of the tetrahedra.
const GRID_SHIFT: [f64; 3] = [0.0907, 0.1307, 0.0539];
/// How far (fraction of a cell) each retry moves the interior planes further: fractional parts
/// of irrational numbers, so that no retry repeats an earlier grid's planes.
const RETRY_SHIFT: [f64; 3] = [
    0.381_966_011_250_105,
    0.236_067_977_499_790,
    0.414_213_562_373_095,
];
/// On the box, a minor whose value is below this fraction of its magnitude is taken to vanish
/// there, and its sign just inside the box is used.
const ON_BOX_VALUE: f64 = 1e-12;
/// The inward derivative of a minor vanishing at a box point gives its sign just inside only
/// when it is at least this fraction of the gradient (the minor's zero set is the face, or
/// leaves the box across it).
const ON_BOX_TRANSVERSAL: f64 = 1e-6;
/// Another minor stands for a crossing's minor (sharing its surface there) when it vanishes
/// within this normalized distance of the crossing ...
const ALIAS_DISTANCE: f64 = 1e-10;
/// ... with a tangent plane within this sine of the crossing's.
const ALIAS_SINE: f64 = 1e-6;
/// Roots on one edge closer than this (edge parameter) are one breakpoint, and roots this close
/// to an end are the node's: simple roots are accurate to about 1e-15, but minors sharing a
/// zero set (a plane through several anchors, or a box face through them) have roots there
/// spread by rounding to about 1e-11. A crossing moved to a node by this is still on its minor
/// to [`MESH_ON_SURFACE`]: an edge is at most an eighth of the box diagonal.
const EDGE_ROOT_MERGE: f64 = 5e-10;
/// A cubic's Bernstein coefficients on an edge must clear this fraction of its coefficients' sum
/// (rounding of the conversion) to prove it has no root there.
const BERNSTEIN_MARGIN: f64 = 1e-12;
/// Roots of one minor on one edge closer than this (edge parameter) are a multiple root split by
/// rounding (a double root by about the square root of the rounding, 1e-8): an even number of
/// them is no sign change and dropped, an odd number one root at their median.
const ROOT_CLUSTER: f64 = 1e-7;
/// A vertex whose minor's value is below this fraction of the minor's magnitude is on it whatever
/// the gradient (at a singular point of the zero set the distance estimate `|Δ|/‖∇Δ‖` fails):
/// about a thousand roundings of the cubic's evaluation.
const ON_MINOR_VALUE: f64 = 1e-13;
/// Edge parameters between two crossings from which Newton's method seeks their crease point,
/// the middle first.
const CREASE_STARTS: [f64; 5] = [0.5, 0.25, 0.75, 0.0, 1.0];
/// Corrector iterations per step of a crease march: a step of a 24th of the distance starts
/// close to the curve, so Newton's method converges in a few.
const MARCH_CORRECTOR_ITERS: usize = 8;
/// Steps between two crossings when a crease point is followed along one minor's curve.
const CREASE_MARCH_STEPS: usize = 24;
/// Distance (normalized, the box's half size is 1) at which membership is probed around a crease
/// or corner point to tell it is on the workspace's boundary: far above rounding (minors change
/// by about 1e-6 of their gradient there) and far below a cell (1e-2).
const BOUNDARY_PROBE: f64 = 1e-6;
/// Rounds of deflation for a crease or corner point whose Newton iterates all land beyond its
/// face or tetrahedron.
const DEFLATIONS: usize = 3;
/// Initial damping of the Levenberg-Marquardt fallback (relative to JᵀJ's diagonal).
const LM_DAMPING: f64 = 1e-3;
/// Damping is multiplied by this after a rejected step and divided after an accepted one.
const LM_FACTOR: f64 = 10.0;
/// Smallest damping (Gauss-Newton, quadratic where the root is regular).
const LM_MIN_DAMPING: f64 = 1e-9;
/// Damping beyond which no step lowers the residual: a local minimum that is not a root.
const LM_MAX_DAMPING: f64 = 1e12;
/// Iterations of the Levenberg-Marquardt fallback: it converges linearly at singular roots.
const LM_ITERS: usize = 200;
/// Damping floor, relative to JᵀJ's largest diagonal entry, so that a zero diagonal (an equation
/// with no gradient in some direction) still gives a regular system.
const LM_FLOOR: f64 = 1e-12;
/// A third minor is tried between two crossings only if its first-order distance from their
/// middle is within this many times the face's reach from there (a cubic's zero set bends, so
/// the estimate is given room).
const THIRD_MINOR_REACH: f64 = 4.0;
/// Newton's method gives up once an iterate is this far from the box's centre (normalized; the
/// box's corners are at √3): crease and corner points are wanted inside the box.
const NEWTON_ESCAPE: f64 = 4.0;
/// Newton's method stops when a step is below this fraction of the point's size (rounding).
const NEWTON_STEP: f64 = 1e-16;
/// Newton iterations for crease and corner points.
const NEWTON_ITERS: usize = 40;
/// Barycentric slack with which a crease point still counts as belonging to its face. Where a
/// crease passes close to a grid edge, the sharp corner of the region can poke across that edge
/// between two outside nodes; the crease point then lies just outside the face, and is kept
/// (shared by both tetrahedra of the face) so that the crease stays sharp. Larger slacks accept
/// crease points of other parts of the curves and make spikes (a centimetre on kntu8 at 0.25).
const INSIDE_SLACK: f64 = 0.1;
/// Barycentric slack for a corner: where three patches meet beyond the tetrahedron whose creases
/// reach them (a crease leaving through a face twice, next to an effective anchor), the corner
/// is still used (by this tetrahedron only, and only inside the box), keeping it sharp: 2 left
/// 7 corners of kntu8 at (10°, −5°, 20°) chamfered, 4 leaves 2 (beyond the box).
const CORNER_SLACK: f64 = 4.0;
/// A corner farther than this fraction of a grid cell from every node of its tetrahedron is
/// counted as distant, and its tetrahedron refined: the creases inside it were not placed as
/// they run (on kntu8 at (10°, −5°, 20°) a corner of its tip was taken from 7 cells away). A
/// fixed fraction of the grid's cell, not of the refined tetrahedron, so that a corner just
/// across a face (where four patches nearly meet at one point) does not refine without end.
const CORNER_NEAR: f64 = 0.5;
/// An effective anchor this close (fraction of the hull's size) to a default box face lies on it.
const ANCHOR_ON_FACE: f64 = 1e-9;
/// Grids tried, one cell finer per axis each time, when a mesh fails its check.
pub const MESH_RETRIES: usize = 3;
/// Corners closer than this fraction of the box diagonal are one point (Newton's method puts a
/// corner on its surfaces to about 1e-15; merged, a corner stays on the others' surfaces well
/// within [`MESH_ON_SURFACE`]).
const CORNER_MERGE: f64 = 1e-12;
/// Most patches meeting in one tetrahedron that are joined at corners (a hexagon has 14
/// triangulations to try); more are closed by the polygon of their crease points.
const MAX_CORNER_PATCHES: usize = 6;
/// Most rounds of edge flips that remove triangles without area (each round flips every sliver
/// whose neighbour is untouched; a flip can make a new sliver only where four vertices are
/// collinear).
const MAX_SLIVER_ROUNDS: usize = 8;
/// Edge bisection stops once it has made the mesh this many times larger than the grid's
/// triangles (a guard; on kntu8 it grows by about 1.6).
const MAX_REFINEMENT_GROWTH: usize = 16;
/// Most rounds of edge bisection that bring triangles within the tolerance of their surfaces.
const MAX_BISECTION_ROUNDS: usize = 24;
/// Distance from the face's plane (fraction of its size) within which a crease point lies on
/// it: Newton's method puts it there to rounding.
const ON_PLANE_SLACK: f64 = 1e-9;

/// Errors of [`compute_mesh`].
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// Planar robots have a planar workspace.
    #[error("robot `{robot}` is {kind}: its workspace is planar; a mesh needs a spatial robot (a slice shows a planar one)")]
    NotSpatial {
        /// The robot.
        robot: String,
        /// Its kind.
        kind: RobotKind,
    },
    /// A number is NaN or infinite.
    #[error("{what} {value} is not a finite number")]
    NotFinite {
        /// Which number.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// The box is empty on an axis.
    #[error("the box is empty on {axis}: [{lo}, {hi}]")]
    EmptyBounds {
        /// The axis name.
        axis: &'static str,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// The tolerance is outside the accepted range.
    #[error("tolerance {tolerance:e} m is outside [{min:e}, {max:e}] m for this box")]
    Tolerance {
        /// The tolerance.
        tolerance: f64,
        /// The finest accepted.
        min: f64,
        /// The coarsest accepted.
        max: f64,
    },
    /// Too many minors.
    #[error(transparent)]
    Minors(#[from] MinorsError),
    /// The mesh failed its own checks.
    #[error("internal inconsistency: {0}; this is a bug in cdpr-boundary, please report it with the robot file and the request")]
    Inconsistent(String),
}

impl MeshError {
    /// What kind of failure this is.
    pub fn class(&self) -> crate::error::ErrorClass {
        match self {
            MeshError::Minors(e) => e.class(),
            MeshError::Inconsistent(_) => crate::error::ErrorClass::Inconsistent,
            _ => crate::error::ErrorClass::BadInput,
        }
    }
}

/// What to mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshSpec {
    /// Orientation in degrees `[a, b, g]` (R = Rz(g)·Ry(b)·Rx(a)); point masses ignore it.
    pub orientation_deg: [f64; 3],
    /// The box `[x0, x1, y0, y1, z0, z1]`; default: the robot's bounds cut to the effective
    /// anchors' bounding box, which holds every wrench-closed position.
    pub bounds: Option<[f64; 6]>,
    /// Largest distance from the mesh to the true surface, metres; default
    /// [`DEFAULT_MESH_TOLERANCE_FRACTION`] × the box diagonal.
    pub tolerance: Option<f64>,
}

impl Default for MeshSpec {
    fn default() -> Self {
        MeshSpec {
            orientation_deg: [0.0; 3],
            bounds: None,
            tolerance: None,
        }
    }
}

/// How far a mesh run has come, for a progress display: `done` of `total` units of `stage`
/// (a stage's total can grow while it runs, as cells the surface crosses are found).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeshProgress {
    /// What is being done: `"nodes"`, `"cells"`, `"refine"` or `"check"`.
    pub stage: &'static str,
    /// Units done.
    pub done: usize,
    /// Units known so far.
    pub total: usize,
    /// The grid being tried: 0 for the first, then one cell finer per retry.
    pub retry: usize,
}

/// Nodes or cells between two progress reports: rare enough to cost nothing, frequent enough for
/// a display to move every few milliseconds.
const PROGRESS_EVERY: usize = 4096;

/// A face of the box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BoxFace {
    /// x at its minimum.
    XMin,
    /// x at its maximum.
    XMax,
    /// y at its minimum.
    YMin,
    /// y at its maximum.
    YMax,
    /// z at its minimum.
    ZMin,
    /// z at its maximum.
    ZMax,
}

impl BoxFace {
    /// The face of axis `axis` (0, 1, 2) at its upper end (`hi`) or lower end.
    pub fn of(axis: usize, hi: bool) -> BoxFace {
        [
            [BoxFace::XMin, BoxFace::XMax],
            [BoxFace::YMin, BoxFace::YMax],
            [BoxFace::ZMin, BoxFace::ZMax],
        ][axis.min(2)][hi as usize]
    }

    /// The axis it is perpendicular to and whether it is the upper end.
    pub fn axis(self) -> (usize, bool) {
        match self {
            BoxFace::XMin => (0, false),
            BoxFace::XMax => (0, true),
            BoxFace::YMin => (1, false),
            BoxFace::YMax => (1, true),
            BoxFace::ZMin => (2, false),
            BoxFace::ZMax => (2, true),
        }
    }

    /// `xmin` … `zmax`.
    pub fn as_str(self) -> &'static str {
        match self {
            BoxFace::XMin => "xmin",
            BoxFace::XMax => "xmax",
            BoxFace::YMin => "ymin",
            BoxFace::YMax => "ymax",
            BoxFace::ZMin => "zmin",
            BoxFace::ZMax => "zmax",
        }
    }
}

/// What a triangle lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PatchLabel {
    /// The zero set of a minor (index into [`MinorSet::minors`]).
    Minor(usize),
    /// A face of the box.
    Box(BoxFace),
}

/// A surface a vertex lies on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Surface {
    /// A minor's zero set.
    Minor(usize),
    /// A box face.
    Box(BoxFace),
}

/// Counts and measures of a mesh run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeshStats {
    /// Cells per axis of the final grid.
    pub cells: [usize; 3],
    /// Tetrahedra that met the surface.
    pub surface_tetrahedra: usize,
    /// Crease vertices (two minors, or a minor and a box face).
    pub creases: usize,
    /// Corner vertices (three surfaces).
    pub corners: usize,
    /// Corners where three patches meet just outside the tetrahedron whose creases reach
    /// them, closed by the small polygon of their crease points.
    pub chamfered_corners: usize,
    /// Corners used farther than half a grid cell from every node of their tetrahedron (within
    /// the barycentric slack of four), where refinement did not bring them in.
    pub distant_corners: usize,
    /// Tetrahedra whose creases could not be placed (triangulated without them).
    pub unresolved_cells: usize,
    /// Crease points where two minors meet on a face but the workspace's boundary does not pass
    /// through them, used as a last resort (10 on kntu8, 4 of them on its anchor plane, where
    /// two minors share a plane of zeros; its mesh stays within the tolerance). In general the
    /// mesh can reach out to such a point by up to a cell.
    pub off_boundary_creases: usize,
    /// Edges crossed more than once (a sharp part of the workspace poking across them).
    pub ambiguous_edges: usize,
    /// Faces crossed six times or more (next to an effective anchor).
    pub crowded_faces: usize,
    /// Tetrahedra bisected where the cell rules could not place the surface (see
    /// [`compute_mesh`]'s refinement).
    pub refined_tetrahedra: usize,
    /// Pairs of triangles that cross (self-intersection: an edge of one passes through the
    /// other by more than 1e-7 of the box diagonal), left where a fold of the cell rules is not
    /// mended.
    pub crossing_pairs: usize,
    /// Attempts that failed the mesh's check before this one (each grid is tried with both
    /// orders of the crease fallbacks, then the grid is made one cell finer and shifted).
    pub retries: usize,
    /// Largest first-order distance from a triangle's centroid to its surface, metres.
    pub max_deviation: f64,
    /// Wall time, milliseconds.
    pub elapsed_ms: f64,
}

/// A closed, oriented triangle mesh of the workspace's boundary.
#[derive(Debug, Clone)]
pub struct Mesh {
    /// Robot name.
    pub robot: String,
    /// Robot kind.
    pub kind: RobotKind,
    /// Orientation used, degrees (`[]` for point masses).
    pub orientation_deg: Vec<f64>,
    /// The box, `[[x0, x1], [y0, y1], [z0, z1]]`.
    pub bounds: [[f64; 2]; 3],
    /// The tolerance, metres.
    pub tolerance: f64,
    /// Vertices, metres.
    pub vertices: Vec<[f64; 3]>,
    /// The surfaces each vertex lies on.
    pub vertex_surfaces: Vec<Vec<Surface>>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// What each triangle lies on.
    pub labels: Vec<PatchLabel>,
    /// Per minor, its cables (1-based).
    pub minor_cables: Vec<Vec<usize>>,
    /// Counts.
    pub stats: MeshStats,
    pub(crate) polys: BoxPolys,
}

impl Mesh {
    /// The enclosed volume, m³ (divergence theorem).
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize]);
                dot(a, cross(b, c)) / 6.0
            })
            .sum()
    }

    /// The surface area, m².
    pub fn area(&self) -> f64 {
        self.triangles.iter().map(|t| self.triangle_area(t)).sum()
    }

    fn triangle_area(&self, t: &[u32; 3]) -> f64 {
        let [a, b, c] = t.map(|i| self.vertices[i as usize]);
        norm(cross(sub(b, a), sub(c, a))) / 2.0
    }

    /// Area per patch label, sorted by label.
    pub fn patch_areas(&self) -> Vec<(PatchLabel, f64)> {
        let mut m: std::collections::BTreeMap<PatchLabel, f64> = Default::default();
        for (t, l) in self.triangles.iter().zip(&self.labels) {
            *m.entry(*l).or_default() += self.triangle_area(t);
        }
        m.into_iter().collect()
    }

    /// Box diagonal, metres.
    pub fn diagonal(&self) -> f64 {
        self.bounds
            .iter()
            .map(|b| (b[1] - b[0]).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// The first-order distance (metres) from a world point to minor `k`'s zero set.
    pub fn minor_distance(&self, k: usize, p: [f64; 3]) -> f64 {
        let (f, g) = self.polys.polys[k].grad(self.polys.normalized(p));
        let gn = norm(g);
        if gn > 0.0 {
            f.abs() / gn * self.polys.scale
        } else if f == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    }

    /// Connected components (by shared vertices) with their Euler characteristic V − E + F.
    pub fn components(&self) -> Vec<(usize, i64)> {
        let n = self.vertices.len();
        let mut parent: Vec<usize> = (0..n).collect();
        fn find(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        for t in &self.triangles {
            let r0 = find(&mut parent, t[0] as usize);
            for &v in &t[1..] {
                let r = find(&mut parent, v as usize);
                if r != r0 {
                    parent[r.max(r0)] = r.min(r0);
                }
            }
        }
        let mut comps: std::collections::BTreeMap<usize, (usize, i64)> = Default::default();
        let mut seen = vec![false; n];
        for t in &self.triangles {
            let r = find(&mut parent, t[0] as usize);
            let e = comps.entry(r).or_default();
            e.0 += 1;
            for &v in t {
                if !seen[v as usize] {
                    seen[v as usize] = true;
                    e.1 += 1;
                }
            }
        }
        // χ = V − E + F with E = 3F/2 on a closed mesh.
        comps
            .values()
            .map(|&(f, v)| (f, v - (3 * f / 2) as i64 + f as i64))
            .collect()
    }
}

/// Solves the 3×3 system `J x = r` by Cramer's rule; `None` when singular.
fn solve3(j: [[f64; 3]; 3], r: [f64; 3]) -> Option<[f64; 3]> {
    let det = dot(j[0], cross(j[1], j[2]));
    let scale = norm(j[0]) * norm(j[1]) * norm(j[2]);
    if !(det.abs() > 1e-14 * scale) {
        return None;
    }
    let col = |k: usize| [j[0][k], j[1][k], j[2][k]];
    let (c0, c1, c2) = (col(0), col(1), col(2));
    Some([
        dot(r, cross(c1, c2)) / det,
        dot(c0, cross(r, c2)) / det,
        dot(c0, cross(c1, r)) / det,
    ])
}

/// A point where membership switches on a grid edge.
#[derive(Debug, Clone, Copy)]
struct Crossing {
    /// The mesh vertex.
    vertex: u32,
    /// The minor it lies on.
    minor: usize,
}

/// The trace of the surface on a grid face: from the crossing `a` (where the perimeter walk
/// leaves the workspace) to the crossing `b` (where it re-enters), through a crease point when
/// their minors differ.
#[derive(Debug, Clone)]
struct FaceCurve {
    a: u32,
    b: u32,
    /// Crease points from `a` to `b`, each with the minor of the piece that follows it.
    creases: Vec<(u32, usize)>,
}

/// One perimeter crossing of a face, in walk order.
#[derive(Debug, Clone, Copy)]
struct Perimeter {
    vertex: u32,
    minor: usize,
    entering: bool,
}

/// A pass's mesh: vertices, their surfaces and outward directions, triangles and their labels.
type MeshParts = (
    Vec<[f64; 3]>,
    Vec<Vec<Surface>>,
    Vec<[f64; 3]>,
    Vec<[u32; 3]>,
    Vec<PatchLabel>,
);

/// The shared state of one grid pass.
struct Pass<'a> {
    polys: &'a [Poly3],
    magnitude: &'a [f64],
    zero: &'a [bool],
    set: &'a MinorSet,
    /// Node coordinates per axis, normalized.
    axes: [Vec<f64>; 3],
    inside: Vec<bool>,
    verts: Vec<[f64; 3]>,
    surfaces: Vec<Vec<Surface>>,
    /// Per vertex, the direction along its grid edge towards the outside (zero for others).
    out_dir: Vec<[f64; 3]>,
    tris: Vec<[u32; 3]>,
    labels: Vec<PatchLabel>,
    edges: HashMap<(u32, u32), Vec<Crossing>>,
    faces: HashMap<[u32; 3], Vec<FaceCurve>>,
    nodes: HashMap<u32, u32>,
    /// Vertices at nodes within rounding of a minor, by node and minor.
    node_minor: HashMap<(u32, usize), u32>,
    stats: MeshStats,
    /// Whether a path through a third minor is sought before a common zero of the two minors
    /// that the boundary does not pass through (the other order on a second attempt).
    third_minor_first: bool,
    /// Cells per axis of the grid.
    cells: [usize; 3],
    /// The grid's nodes have ids below this; midpoints made by refinement follow.
    coarse_nodes: u32,
    /// Midpoint nodes: position (normalized) and the box faces they lie on.
    extra: Vec<([f64; 3], Vec<BoxFace>)>,
    /// Midpoint node of each bisected edge.
    midpoints: HashMap<(u32, u32), u32>,
    /// The tetrahedra made so far (grid cells on first use, then bisections).
    tets: Vec<refine::Tet>,
    /// A cell's first tetrahedron in `tets`.
    cell_tets: HashMap<usize, u32>,
    /// The unsplit children of bisections around each edge.
    edge_tets: HashMap<(u32, u32), Vec<u32>>,
    /// The counts made while computing each edge's crossings, and each face's trace.
    edge_counts: HashMap<(u32, u32), MeshStats>,
    face_counts: HashMap<[u32; 3], MeshStats>,
    /// Triangles of split tetrahedra, to drop.
    dead: Vec<std::ops::Range<usize>>,
    /// The grid's own mesh, while refinement is tried.
    unrefined: Option<refine::Unrefined>,
    /// The mesh's tolerance (normalized).
    tol: f64,
}

/// Kuhn split of a cube: the six tetrahedra along the diagonal from corner 0 to corner 7
/// (corner bits: 1 = x, 2 = y, 4 = z).
const KUHN: [[usize; 4]; 6] = [
    [0, 1, 3, 7],
    [0, 1, 5, 7],
    [0, 2, 3, 7],
    [0, 2, 6, 7],
    [0, 4, 5, 7],
    [0, 4, 6, 7],
];

impl<'a> Pass<'a> {
    /// A pass holding just this mesh (what edge bisection and the check need).
    fn finishing(&self, mesh: MeshParts, stats: MeshStats) -> Pass<'a> {
        let mut work = new_pass_on(
            self.polys,
            self.magnitude,
            self.zero,
            self.set,
            self.axes.clone(),
            self.third_minor_first,
        );
        (
            work.verts,
            work.surfaces,
            work.out_dir,
            work.tris,
            work.labels,
        ) = mesh;
        work.stats = stats;
        work
    }

    /// The grid's smallest cell edge (normalized).
    fn cell_size(&self) -> f64 {
        (0..3)
            .map(|k| {
                let a = &self.axes[k];
                (a[a.len() - 1] - a[0]) / (a.len() - 1) as f64
            })
            .fold(f64::INFINITY, f64::min)
    }

    fn n(&self, k: usize) -> usize {
        self.axes[k].len()
    }

    fn node_id(&self, i: [usize; 3]) -> u32 {
        (i[0] + self.n(0) * (i[1] + self.n(1) * i[2])) as u32
    }

    fn node_index(&self, id: u32) -> [usize; 3] {
        let id = id as usize;
        let (nx, ny) = (self.n(0), self.n(1));
        [id % nx, (id / nx) % ny, id / (nx * ny)]
    }

    fn node_pos(&self, id: u32) -> [f64; 3] {
        if id >= self.coarse_nodes {
            return self.extra[(id - self.coarse_nodes) as usize].0;
        }
        let i = self.node_index(id);
        [self.axes[0][i[0]], self.axes[1][i[1]], self.axes[2][i[2]]]
    }

    /// The box faces a node lies on.
    fn node_faces(&self, id: u32) -> Vec<BoxFace> {
        if id >= self.coarse_nodes {
            return self.extra[(id - self.coarse_nodes) as usize].1.clone();
        }
        let i = self.node_index(id);
        let mut out = Vec::new();
        for (k, &ik) in i.iter().enumerate() {
            if ik == 0 {
                out.push(BoxFace::of(k, false));
            }
            if ik + 1 == self.n(k) {
                out.push(BoxFace::of(k, true));
            }
        }
        out
    }

    /// The sign of minor k at `q`: of its value, or where that is rounding and `q` lies on the
    /// box (`inward` nonzero), of its derivative into the box, so that a minor vanishing on a
    /// box face takes the sign it has just inside.
    fn sign(&self, k: usize, q: [f64; 3], value: f64, inward: [f64; 3]) -> i8 {
        if self.zero[k] {
            return 0;
        }
        if inward != [0.0; 3] && value.abs() <= ON_BOX_VALUE * self.magnitude[k] {
            // Only a minor vanishing on the box face itself has a sign just inside; one whose
            // zero set meets the box along this point's edge or corner transversally has none.
            let (_, g) = self.polys[k].grad(q);
            let d = dot(g, inward);
            return if d.abs() > ON_BOX_TRANSVERSAL * norm(g) * norm(inward) {
                sign_of(d)
            } else {
                0
            };
        }
        sign_of(value)
    }

    /// The box faces all the given nodes lie on.
    fn common_faces(&self, nodes: &[u32]) -> Vec<BoxFace> {
        let mut faces = self.node_faces(nodes[0]);
        for &n in &nodes[1..] {
            let f = self.node_faces(n);
            faces.retain(|x| f.contains(x));
        }
        faces
    }

    /// Whether node `id` is in the workspace (`signs` is scratch space, one per minor).
    fn node_inside(&self, id: u32, signs: &mut [i8]) -> bool {
        let inward = self.inward(&[id]);
        self.signs_at(self.node_pos(id), inward, signs);
        closed(self.set, signs)
    }

    /// The sum of the inward normals of the box faces shared by the given nodes.
    fn inward(&self, nodes: &[u32]) -> [f64; 3] {
        let mut d = [0.0; 3];
        for f in self.common_faces(nodes) {
            let (axis, hi) = f.axis();
            d[axis] += if hi { -1.0 } else { 1.0 };
        }
        d
    }

    /// Whether `q` lies in the box (normalized), where the minors' cubics are exact to rounding
    /// (beyond it their recovered coefficients extrapolate).
    fn in_box(&self, q: [f64; 3]) -> bool {
        (0..3).all(|k| {
            let a = &self.axes[k];
            q[k] >= a[0] && q[k] <= a[a.len() - 1]
        })
    }

    /// Whether the workspace's boundary passes through `q`: membership differs among points at
    /// [`BOUNDARY_PROBE`] around it, on a circle in the plane spanned by `plane`'s two unit
    /// vectors, or (`None`) in 14 directions in space. A crease or corner point where the zero
    /// sets meet away from the boundary (inside or outside alike) fails.
    fn mixed_around(&self, q: [f64; 3], plane: Option<([f64; 3], [f64; 3])>) -> bool {
        let dirs: Vec<[f64; 3]> = match plane {
            Some((u, v)) => (0..8)
                .map(|i| {
                    let a = std::f64::consts::FRAC_PI_4 * i as f64;
                    [0, 1, 2].map(|x| a.cos() * u[x] + a.sin() * v[x])
                })
                .collect(),
            None => {
                let mut d: Vec<[f64; 3]> = Vec::new();
                for x in 0..3 {
                    for s in [-1.0, 1.0] {
                        let mut e = [0.0; 3];
                        e[x] = s;
                        d.push(e);
                    }
                }
                let c = 1.0 / 3f64.sqrt();
                for i in 0..8 {
                    d.push([0, 1, 2].map(|x| if i >> x & 1 == 1 { c } else { -c }));
                }
                d
            }
        };
        let mut signs = vec![0i8; self.polys.len()];
        let (mut inside, mut outside) = (false, false);
        for d in dirs {
            let r = [0, 1, 2].map(|x| q[x] + BOUNDARY_PROBE * d[x]);
            self.signs_at(r, [0.0; 3], &mut signs);
            if closed(self.set, &signs) {
                inside = true;
            } else {
                outside = true;
            }
            if inside && outside {
                return true;
            }
        }
        false
    }

    fn signs_at(&self, q: [f64; 3], inward: [f64; 3], signs: &mut [i8]) {
        for (k, p) in self.polys.iter().enumerate() {
            signs[k] = self.sign(k, q, p.eval(q), inward);
        }
    }

    /// What `f` returns, with the counts it made (kept out of `self.stats`).
    fn counted<T>(&mut self, f: impl FnOnce(&mut Self) -> T) -> (T, MeshStats) {
        let before = std::mem::take(&mut self.stats);
        let out = f(self);
        (out, std::mem::replace(&mut self.stats, before))
    }

    /// Records that vertex `v` also lies on `surface`.
    fn add_surface(&mut self, v: u32, surface: Surface) {
        let on = &mut self.surfaces[v as usize];
        if !on.contains(&surface) {
            on.push(surface);
        }
    }

    fn add_vertex(&mut self, q: [f64; 3], on: Vec<Surface>, out_dir: [f64; 3]) -> u32 {
        self.verts.push(q);
        self.surfaces.push(on);
        self.out_dir.push(out_dir);
        (self.verts.len() - 1) as u32
    }

    /// The crossings of edge (a, b), computed once, ordered from `a` to `b`.
    fn crossings(&mut self, a: u32, b: u32) -> Vec<Crossing> {
        let key = (a.min(b), a.max(b));
        if !self.edges.contains_key(&key) {
            // Counts made here are kept with the edge (see `refine`).
            let (c, counts) = self.counted(|this| this.compute_crossings(key.0, key.1));
            self.edges.insert(key, c);
            if counts != MeshStats::default() {
                self.edge_counts.insert(key, counts);
            }
        }
        let mut c = self.edges[&key].clone();
        if a > b {
            c.reverse();
        }
        c
    }

    fn compute_crossings(&mut self, a: u32, b: u32) -> Vec<Crossing> {
        let (ina, inb) = (self.inside[a as usize], self.inside[b as usize]);
        let (qa, qb) = (self.node_pos(a), self.node_pos(b));
        let nm = self.polys.len();
        let mut cubics = Vec::with_capacity(nm);
        let mut roots: Vec<(f64, usize)> = Vec::new();
        for k in 0..nm {
            if self.zero[k] {
                cubics.push([0.0; 4]);
                continue;
            }
            let c = self.polys[k].on_segment(qa, qb);
            // Bernstein coefficients on [0, 1] of one strict sign: no root on the edge.
            let bern = [
                c[0],
                c[0] + c[1] / 3.0,
                c[0] + (2.0 * c[1] + c[2]) / 3.0,
                c[0] + c[1] + c[2] + c[3],
            ];
            let bound = c.iter().map(|x| x.abs()).sum::<f64>() * BERNSTEIN_MARGIN;
            if bern.iter().all(|&b| b > bound) || bern.iter().all(|&b| b < -bound) {
                cubics.push(c);
                continue;
            }
            let mut ts = real_roots_in(&c, -ROOT_CLUSTER, 1.0 + ROOT_CLUSTER);
            ts.sort_by(f64::total_cmp);
            let mut i = 0;
            while i < ts.len() {
                let mut j = i + 1;
                while j < ts.len() && ts[j] - ts[j - 1] <= ROOT_CLUSTER {
                    j += 1;
                }
                // A cluster of one minor's roots: its parity decides.
                let (t, margin) = match j - i {
                    1 => (ts[i], EDGE_ROOT_MERGE),
                    n if n % 2 == 0 => {
                        i = j;
                        continue;
                    }
                    n => (ts[i + n / 2], ROOT_CLUSTER),
                };
                // Roots at the ends are the nodes' own (a minor vanishing on a box face, or
                // through a node): the nodes' verdicts account for them.
                if t > margin && t < 1.0 - margin {
                    roots.push((t, k));
                }
                i = j;
            }
            cubics.push(c);
        }
        roots.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        // Roots of several minors at one point (minors sharing a zero set, or meeting on the
        // edge) are one breakpoint: no interval between them.
        roots.dedup_by(|x, y| x.0 - y.0 <= EDGE_ROOT_MERGE);
        // Membership on each interval between consecutive roots, from the cubics' signs.
        let mut signs = vec![0i8; nm];
        let mut member = Vec::with_capacity(roots.len() + 1);
        let inward = self.inward(&[a, b]);
        for w in 0..=roots.len() {
            let t0 = if w == 0 { 0.0 } else { roots[w - 1].0 };
            let t1 = if w < roots.len() { roots[w].0 } else { 1.0 };
            let t = (t0 + t1) / 2.0;
            let q = lerp(qa, qb, t);
            for (k, c) in cubics.iter().enumerate() {
                signs[k] = self.sign(k, q, c[0] + t * (c[1] + t * (c[2] + t * c[3])), inward);
            }
            member.push(closed(self.set, &signs));
        }
        // Where membership changes: at roots, and at a node whose own verdict differs from the
        // interval beside it (a node within rounding of the surface).
        let nearest = |q: [f64; 3]| {
            (0..nm)
                .filter(|&k| !self.zero[k])
                .min_by(|&x, &y| {
                    let (fx, gx) = self.polys[x].grad(q);
                    let (fy, gy) = self.polys[y].grad(q);
                    (fx.abs() / norm(gx).max(f64::MIN_POSITIVE))
                        .total_cmp(&(fy.abs() / norm(gy).max(f64::MIN_POSITIVE)))
                })
                .unwrap_or(0)
        };
        let mut changes: Vec<(f64, usize, bool)> = Vec::new(); // t, minor, inside after
        if member[0] != ina {
            changes.push((0.0, nearest(qa), member[0]));
        }
        for w in 0..roots.len() {
            if member[w] != member[w + 1] {
                changes.push((roots[w].0, roots[w].1, member[w + 1]));
            }
        }
        if member[roots.len()] != inb {
            changes.push((1.0, nearest(qb), inb));
        }
        if changes.len() > 1 {
            self.stats.ambiguous_edges += 1;
        }
        let dir = sub(qb, qa);
        let on_box = self.common_faces(&[a, b]);
        let mut out = Vec::with_capacity(changes.len());
        for (t, k, after) in changes {
            // Towards the outside along the edge: forward when the walk a → b leaves.
            let od = if after { dir.map(|x| -x) } else { dir };
            let vertex = if t == 0.0 || t == 1.0 {
                // A node within rounding of minor k: one vertex per node and minor.
                let node = if t == 0.0 { a } else { b };
                match self.node_minor.get(&(node, k)) {
                    Some(&v) => v,
                    None => {
                        let mut on = vec![Surface::Minor(k)];
                        on.extend(self.node_faces(node).into_iter().map(Surface::Box));
                        let v = self.add_vertex(self.node_pos(node), on, od);
                        self.node_minor.insert((node, k), v);
                        v
                    }
                }
            } else {
                let q = lerp(qa, qb, t);
                let k = self.canonical_minor(k, q);
                let mut on = vec![Surface::Minor(k)];
                on.extend(on_box.iter().map(|&f| Surface::Box(f)));
                let v = self.add_vertex(q, on, od);
                out.push(Crossing {
                    vertex: v,
                    minor: k,
                });
                continue;
            };
            out.push(Crossing { vertex, minor: k });
        }
        out
    }

    /// Among the minors that vanish at `q` with the same tangent plane as minor `k` (minors
    /// sharing a factor, or coincident zero sets), the one of lowest index: surfaces shared by
    /// several minors then carry one label, and no false crease runs between them.
    fn canonical_minor(&self, k: usize, q: [f64; 3]) -> usize {
        let (_, gk) = self.polys[k].grad(q);
        let nk = norm(gk);
        if !(nk > 0.0) {
            return k;
        }
        for j in 0..k {
            if self.zero[j] {
                continue;
            }
            let (f, g) = self.polys[j].grad(q);
            let ng = norm(g);
            if ng > 0.0
                && f.abs() / ng <= ALIAS_DISTANCE
                && norm(cross(g, gk)) <= ALIAS_SINE * ng * nk
            {
                return j;
            }
        }
        k
    }

    /// The crossings around face `f` (nodes in the given order), in walk order.
    fn perimeter(&mut self, f: [u32; 3]) -> Vec<Perimeter> {
        let mut state = self.inside[f[0] as usize];
        let mut out = Vec::new();
        for i in 0..3 {
            for c in self.crossings(f[i], f[(i + 1) % 3]) {
                state = !state;
                out.push(Perimeter {
                    vertex: c.vertex,
                    minor: c.minor,
                    entering: state,
                });
            }
        }
        out
    }

    /// The surface's trace on face `f`, computed once per face (shared by its tetrahedra and,
    /// on the box, by the box's own triangles).
    fn face_curves(&mut self, f: [u32; 3]) -> Vec<FaceCurve> {
        let mut key = f;
        key.sort_unstable();
        if let Some(c) = self.faces.get(&key) {
            return c.clone();
        }
        let per = self.perimeter(key);
        // Counts made here are kept with the face (see `refine`).
        let (curves, counts) = self.counted(|this| this.trace_face(key, &per));
        self.faces.insert(key, curves.clone());
        if counts != MeshStats::default() {
            self.face_counts.insert(key, counts);
        }
        curves
    }

    /// The curves of face `key` (sorted) between its perimeter crossings `per`.
    fn trace_face(&mut self, key: [u32; 3], per: &[Perimeter]) -> Vec<FaceCurve> {
        let n = per.len();
        let mut curves = Vec::new();
        if n > 0 {
            // Pair each exit with the next entry (the inside parts joined across the face), or
            // each entry with its own exit's... i.e. each inside arc's exit with the entry
            // before it. Both are non-crossing; with more than one inside arc, the pairing
            // whose ends lie on the same minors more often follows the creases.
            let exits: Vec<usize> = (0..n).filter(|&i| !per[i].entering).collect();
            let join: Vec<(usize, usize)> = exits.iter().map(|&i| (i, (i + 1) % n)).collect();
            let split: Vec<(usize, usize)> = exits.iter().map(|&i| (i, (i + n - 1) % n)).collect();
            let mismatches = |pairs: &[(usize, usize)]| {
                pairs
                    .iter()
                    .filter(|&&(x, y)| per[x].minor != per[y].minor)
                    .count()
            };
            let pairs = if n > 2 && mismatches(&split) < mismatches(&join) {
                split
            } else {
                join
            };
            if n > 4 {
                // Three or more inside arcs on one face (next to an effective anchor, where
                // many minors meet): paired across the face. A finer grid does not separate
                // them, so this is counted, not refined.
                self.stats.crowded_faces += 1;
            }
            for (x, y) in pairs {
                let (a, b) = (per[x], per[y]);
                let creases = if a.minor != b.minor {
                    self.creases_between(key, a, b)
                } else {
                    Vec::new()
                };
                curves.push(FaceCurve {
                    a: a.vertex,
                    b: b.vertex,
                    creases,
                });
            }
        }
        curves
    }

    /// The crease points on face `key` between crossings `a` and `b` on different minors K and
    /// L: the point of Δ_K = Δ_L = 0 on the face; or, where the trace passes a small patch of a
    /// third minor M inside the face, the two points K∩M and M∩L; or the crossing itself when
    /// the crease runs through it. Empty (counted) when none is found.
    fn creases_between(&mut self, key: [u32; 3], a: Perimeter, b: Perimeter) -> Vec<(u32, usize)> {
        let (k, l) = (a.minor, b.minor);
        let ends = [self.verts[a.vertex as usize], self.verts[b.vertex as usize]];
        let on = |m: usize, q: [f64; 3]| on_minor(self.polys, m, q);
        if on(l, ends[0]) {
            // The crease passes through a crossing: that vertex is the crease point.
            self.add_surface(a.vertex, Surface::Minor(l));
            return vec![(a.vertex, l)];
        }
        if on(k, ends[1]) {
            self.add_surface(b.vertex, Surface::Minor(k));
            return vec![(b.vertex, l)];
        }
        if let Some(q) = self.crease_point(key, k, l, ends, THOROUGH) {
            return vec![(self.add_crease(key, k, l, q), l)];
        }
        if !self.third_minor_first {
            if let Some(c) = self.off_boundary_crease(key, k, l, ends) {
                return c;
            }
        }
        // A third minor between them: the shortest path a → K∩M → M∩L → b.
        let mut best: Option<(f64, usize, [f64; 3], [f64; 3])> = None;
        let corners = key.map(|i| self.node_pos(i));
        let mid = lerp(ends[0], ends[1], 0.5);
        let reach = corners
            .iter()
            .map(|c| norm(sub(*c, mid)))
            .fold(0.0, f64::max);
        for m in 0..self.polys.len() {
            if m == k || m == l || self.zero[m] {
                continue;
            }
            // Only a minor whose zero set comes near the face can hold the path.
            let (f, g) = self.polys[m].grad(mid);
            if f.abs() > THIRD_MINOR_REACH * reach * norm(g) {
                continue;
            }
            // With the fallbacks' second order, candidates may be common zeros off the boundary
            // too (as before that order's last resort).
            let lenient = !self.third_minor_first;
            let find = |this: &Self, x: usize, y: usize| {
                this.crease_point(key, x, y, ends, QUICK).or_else(|| {
                    lenient
                        .then(|| this.crease_point(key, x, y, ends, QUICK_LAST_RESORT))
                        .flatten()
                })
            };
            let Some(c1) = find(self, k, m) else {
                continue;
            };
            let Some(c2) = find(self, m, l) else {
                continue;
            };
            let len = norm(sub(c1, ends[0])) + norm(sub(c2, c1)) + norm(sub(ends[1], c2));
            if best.is_none_or(|b| len < b.0) {
                best = Some((len, m, c1, c2));
            }
        }
        match best {
            Some((_, m, c1, c2)) => {
                let v1 = self.add_crease(key, k, m, c1);
                let v2 = self.add_crease(key, m, l, c2);
                vec![(v1, m), (v2, l)]
            }
            None => {
                // Last: a common zero of K and L on the face the boundary does not pass through
                // (counted).
                if self.third_minor_first {
                    if let Some(c) = self.off_boundary_crease(key, k, l, ends) {
                        return c;
                    }
                }
                self.stats.unresolved_cells += 1;
                Vec::new()
            }
        }
    }

    /// The last resort for the crease between crossings on K and L: a common zero of the two in
    /// the face that the boundary does not pass through (counted).
    fn off_boundary_crease(
        &mut self,
        key: [u32; 3],
        k: usize,
        l: usize,
        ends: [[f64; 3]; 2],
    ) -> Option<Vec<(u32, usize)>> {
        let q = self.crease_point(key, k, l, ends, LAST_RESORT)?;
        self.stats.off_boundary_creases += 1;
        Some(vec![(self.add_crease(key, k, l, q), l)])
    }

    /// A crease vertex of minors K and L at `q` on face `key`.
    fn add_crease(&mut self, key: [u32; 3], k: usize, l: usize, q: [f64; 3]) -> u32 {
        let mut on = vec![Surface::Minor(k), Surface::Minor(l)];
        on.extend(self.common_faces(&key).into_iter().map(Surface::Box));
        self.stats.creases += 1;
        self.add_vertex(q, on, [0.0; 3])
    }

    /// The point of Δ_K = Δ_L = 0 on face `key` (sorted), by Newton's method on {Δ_K, Δ_L,
    /// face plane} from several points between `ends`, nearest their middle.
    fn crease_point(
        &self,
        key: [u32; 3],
        k: usize,
        l: usize,
        ends: [[f64; 3]; 2],
        effort: Effort,
    ) -> Option<[f64; 3]> {
        let p = key.map(|i| self.node_pos(i));
        let normal = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        let nn = norm(normal);
        if !(nn > 0.0) {
            return None;
        }
        let n = normal.map(|x| x / nn);
        let d = dot(n, p[0]);
        let system = |q: [f64; 3]| {
            let (fk, gk) = self.polys[k].grad(q);
            let (fl, gl) = self.polys[l].grad(q);
            ([fk, fl, dot(n, q) - d], [gk, gl, n])
        };
        // On the face plane exactly when it is a grid plane (one coordinate constant).
        let snap = |mut q: [f64; 3]| {
            for axis in 0..3 {
                if p[0][axis] == p[1][axis] && p[1][axis] == p[2][axis] {
                    q[axis] = p[0][axis];
                }
            }
            q
        };
        let on = |q: [f64; 3]| {
            let q = snap(q);
            on_minor(self.polys, k, q) && on_minor(self.polys, l, q)
        };
        // Two curves on a face can meet twice: start from several points between the two
        // crossings and keep the crease nearest their middle.
        let starts = CREASE_STARTS.map(|t| lerp(ends[0], ends[1], t));
        let mid = lerp(ends[0], ends[1], 0.5);
        let u = sub(p[1], p[0]);
        let u = u.map(|x| x / norm(u));
        let plane = Some((u, cross(n, u)));
        let accept = |q: [f64; 3]| {
            let q = snap(q);
            inside_triangle(q, p) && self.mixed_around(q, plane)
        };
        if effort.last_resort {
            // No point of K∩L on the face with the boundary through it: the nearest point of
            // K∩L in the face (where the two share a plane of zeros, a point of that plane's
            // line).
            let in_face = |q: [f64; 3]| inside_triangle(snap(q), p);
            return deflated_roots(system, &starts, on, in_face, mid, effort).map(snap);
        }
        if let Some(q) = deflated_roots(system, &starts, on, accept, mid, effort) {
            return Some(snap(q));
        }
        // Where K and L share a curve of zeros in the face (a plane through several anchors
        // cutting it), Newton's method lands on that curve: follow K's curve from its crossing
        // (or L's from its own) until L changes sign, and solve there.
        let steps = |from: [f64; 3], toward: [f64; 3], along: usize, other: usize| {
            let h = norm(sub(toward, from)) / CREASE_MARCH_STEPS as f64;
            if !(h > 0.0) {
                return None;
            }
            let project = |mut q: [f64; 3]| {
                for _ in 0..MARCH_CORRECTOR_ITERS {
                    let (f, g) = self.polys[along].grad(q);
                    let gp = sub(g, n.map(|x| x * dot(g, n)));
                    let gg = dot(gp, gp);
                    if !(gg > 0.0) {
                        return None;
                    }
                    let step = gp.map(|x| x * f / gg);
                    q = sub(q, step);
                    if norm(step) <= NEWTON_STEP * (1.0 + norm(q)) {
                        break;
                    }
                }
                Some(q)
            };
            let mut q = from;
            let mut dir = sub(toward, from);
            let mut fo = self.polys[other].eval(q);
            for _ in 0..CREASE_MARCH_STEPS * 2 {
                let (_, g) = self.polys[along].grad(q);
                let mut t = cross(n, g);
                let tn = norm(t);
                if !(tn > 0.0) {
                    return None;
                }
                t = t.map(|x| x / tn);
                if dot(t, dir) < 0.0 {
                    t = t.map(|x| -x);
                }
                let next = project([0, 1, 2].map(|x| q[x] + h * t[x]))?;
                if !inside_triangle(next, p) {
                    return None;
                }
                let fn_ = self.polys[other].eval(next);
                if sign_of(fn_) != sign_of(fo) {
                    let bracket = [lerp(q, next, 0.5), q, next];
                    return deflated_roots(system, &bracket, on, accept, bracket[0], effort);
                }
                dir = sub(next, q);
                q = next;
                fo = fn_;
            }
            None
        };
        if effort.thorough {
            if let Some(q) = steps(ends[0], ends[1], k, l).or_else(|| steps(ends[1], ends[0], l, k))
            {
                return Some(snap(q));
            }
        }
        None
    }

    /// Processes one tetrahedron: its faces on the box, and the surface inside it.
    fn tetra(&mut self, t: [u32; 4]) -> Vec<[u32; 3]> {
        let faces: [[u32; 3]; 4] = [
            [t[1], t[2], t[3]],
            [t[0], t[2], t[3]],
            [t[0], t[1], t[3]],
            [t[0], t[1], t[2]],
        ];
        for f in faces {
            if let Some(&bf) = self.common_faces(&f).first() {
                self.box_triangle(f, bf);
            }
        }
        // Each face's curves, directed so that the polygons come out oriented: walking a face
        // counter-clockwise seen from outside the tetrahedron, a curve runs from the crossing
        // where the walk enters the workspace to the one where it leaves (the curves are stored
        // from exit to entry of the walk in the face's sorted node order).
        let mut next: HashMap<u32, (u32, Vec<(u32, usize)>)> = HashMap::new();
        let mut consistent = true;
        let mut crossed = Vec::new();
        for (skip, f) in faces.iter().enumerate() {
            let curves = self.face_curves(*f);
            if curves.is_empty() {
                continue;
            }
            crossed.push(*f);
            let mut key = *f;
            key.sort_unstable();
            let p = key.map(|i| self.node_pos(i));
            let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
            let opp = self.node_pos(t[skip]);
            let out_of_t = dot(n, sub(p[0], opp)) > 0.0;
            for c in curves {
                let (from, to, creases) = if out_of_t {
                    // Backwards: each crease is followed by the piece before it going forwards.
                    let mut labels: Vec<usize> = vec![self.vertex_minor(c.a)];
                    labels.extend(c.creases.iter().map(|x| x.1));
                    let rev: Vec<(u32, usize)> = c
                        .creases
                        .iter()
                        .enumerate()
                        .rev()
                        .map(|(i, x)| (x.0, labels[i]))
                        .collect();
                    (c.b, c.a, rev)
                } else {
                    (c.a, c.b, c.creases.clone())
                };
                if next.insert(from, (to, creases)).is_some() {
                    consistent = false;
                }
            }
        }
        if next.is_empty() {
            return crossed;
        }
        if !consistent {
            self.stats.unresolved_cells += 1;
            return crossed;
        }
        self.stats.surface_tetrahedra += 1;
        let mut starts: Vec<u32> = next.keys().copied().collect();
        starts.sort_unstable();
        let mut used: std::collections::HashSet<u32> = Default::default();
        for start in starts {
            if used.contains(&start) {
                continue;
            }
            let mut pts: Vec<(u32, Option<usize>)> = Vec::new();
            // Per entry of `pts`: for a crease point, the minor of the piece after it.
            let mut after: Vec<Option<usize>> = Vec::new();
            let mut cur = start;
            let mut closed_loop = false;
            for _ in 0..=next.len() {
                used.insert(cur);
                pts.push((cur, Some(self.vertex_minor(cur))));
                after.push(None);
                let Some((to, creases)) = next.get(&cur).cloned() else {
                    break;
                };
                for (c, l) in creases {
                    pts.push((c, None));
                    after.push(Some(l));
                }
                if to == start {
                    closed_loop = true;
                    break;
                }
                cur = to;
            }
            if closed_loop && pts.len() == 2 {
                // Two crossings joined by the same segment on two faces (a sliver poking
                // across an edge, with no crease placed): the polygon has no area, and leaving
                // it out lets the neighbours across those faces meet along the segment.
                continue;
            }
            if !closed_loop {
                self.stats.unresolved_cells += 1;
                continue;
            }
            self.triangulate(&pts, &after, t);
        }
        crossed
    }

    /// The minor an edge crossing lies on.
    fn vertex_minor(&self, v: u32) -> usize {
        self.surfaces[v as usize]
            .iter()
            .find_map(|s| match s {
                Surface::Minor(k) => Some(*k),
                Surface::Box(_) => None,
            })
            .unwrap_or(0)
    }

    fn push_triangle(&mut self, tri: [u32; 3], label: PatchLabel) {
        if tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2] {
            self.tris.push(tri);
            self.labels.push(label);
        }
    }

    /// Triangulates a surface polygon (edge crossings with their minors, crease points
    /// between), cutting it along its creases.
    fn triangulate(&mut self, pts: &[(u32, Option<usize>)], after: &[Option<usize>], t: [u32; 4]) {
        let fan = |this: &mut Self, poly: &[u32], label: PatchLabel| {
            for j in 1..poly.len().saturating_sub(1) {
                this.push_triangle([poly[0], poly[j], poly[j + 1]], label);
            }
        };
        let ids: Vec<u32> = pts.iter().map(|p| p.0).collect();
        let creases: Vec<usize> = (0..pts.len()).filter(|&i| pts[i].1.is_none()).collect();
        // The runs of one minor between consecutive crease points.
        let mut runs: Vec<(Vec<u32>, usize)> = Vec::new();
        let mut uniform = true;
        for w in 0..creases.len() {
            let (i0, i1) = (creases[w], creases[(w + 1) % creases.len()]);
            let mut seg = vec![pts[i0].0];
            let mut label = None;
            let hint = after[i0];
            let mut j = (i0 + 1) % pts.len();
            while j != i1 {
                let k = pts[j].1.unwrap_or(usize::MAX);
                if label.is_some_and(|l| l != k) {
                    uniform = false;
                }
                label = Some(k);
                seg.push(pts[j].0);
                j = (j + 1) % pts.len();
            }
            seg.push(pts[i1].0);
            if label.is_some() && hint.is_some() && label != hint {
                uniform = false;
            }
            match label.or(hint) {
                Some(l) => runs.push((seg, l)),
                None => uniform = false,
            }
        }
        let mut labels: Vec<usize> = pts.iter().filter_map(|p| p.1).collect();
        labels.sort_unstable();
        labels.dedup();
        if creases.is_empty() && labels.len() == 1 {
            fan(self, &ids, PatchLabel::Minor(labels[0]));
            return;
        }
        // A run of just two crease points is a sliver of a third minor between two creases:
        // it takes area only from a corner or the crease polygon below.
        if !uniform || runs.len() < 2 {
            // A crease the face rules could not place: the polygon is fanned from a new vertex
            // on one of its minors (a vertex of this tetrahedron alone, so no fan edge can
            // coincide with a neighbour's), and counted.
            self.stats.unresolved_cells += 1;
            let k = labels.first().copied().unwrap_or(0);
            let mut c = [0.0; 3];
            for &v in &ids {
                let p = self.verts[v as usize];
                for x in 0..3 {
                    c[x] += p[x] / ids.len() as f64;
                }
            }
            let size = ids
                .iter()
                .map(|&v| norm(sub(self.verts[v as usize], c)))
                .fold(0.0, f64::max);
            let a = match project_onto(self.polys, &[Surface::Minor(k)], c, [0.0; 3], 2.0 * size) {
                Some(apex) => self.add_vertex(apex, vec![Surface::Minor(k)], [0.0; 3]),
                // Not on any surface, and not claimed to be.
                None => self.add_vertex(c, Vec::new(), [0.0; 3]),
            };
            for j in 0..ids.len() {
                let (p0, p1) = (pts[j], pts[(j + 1) % ids.len()]);
                let l = p0.1.or(p1.1).unwrap_or(k);
                self.push_triangle([a, p0.0, p1.0], PatchLabel::Minor(l));
            }
            return;
        }
        // A run whose neighbours lie on one minor X is a tongue of its minor L across the
        // polygon, bounded by the crease X∩L between its two crease points: it is cut off along
        // that chord, and its neighbours become one run of X. Repeated, this leaves two runs (no
        // corner), three (one corner) or four (two corners joined by a crease).
        while runs.len() > 2 {
            let m = runs.len();
            let Some(i) = (0..m).find(|&i| {
                runs[(i + m - 1) % m].1 == runs[(i + 1) % m].1 && runs[i].1 != runs[(i + 1) % m].1
            }) else {
                break;
            };
            let (seg, l) = runs.remove(i);
            fan(self, &seg, PatchLabel::Minor(l));
            let m = runs.len();
            let (before, after) = ((i + m - 1) % m, i % m);
            if before == after {
                break;
            }
            // The chord joins the end of the run before to the start of the run after.
            let (tail, _) = runs.remove(after);
            let before = if after < before { before - 1 } else { before };
            runs[before].0.extend(tail);
        }
        let tet = t.map(|n| self.node_pos(n));
        let crease_of = |this: &Self, r: usize| this.verts[runs[r].0[0] as usize];
        let centroid = |pts: &[[f64; 3]]| {
            let mut c = [0.0; 3];
            for p in pts {
                for k in 0..3 {
                    c[k] += p[k] / pts.len() as f64;
                }
            }
            c
        };
        if runs.len() <= 2 {
            for (seg, l) in &runs {
                fan(self, seg, PatchLabel::Minor(*l));
            }
            return;
        }
        // m ≥ 3 patches meet in this tetrahedron at m − 2 corners joined by creases: a
        // triangulation of the m-gon of patches (each triangle a corner of its three minors,
        // each diagonal an inner crease). The first triangulation whose corners are all found
        // near the tetrahedron is used.
        if runs.len() <= MAX_CORNER_PATCHES {
            let m = runs.len();
            let cs: Vec<[f64; 3]> = (0..m).map(|r| crease_of(self, r)).collect();
            let all = centroid(&cs);
            let ls: Vec<usize> = runs.iter().map(|r| r.1).collect();
            let mut cache: HashMap<[usize; 3], Option<[f64; 3]>> = HashMap::new();
            let mut chosen = None;
            for tri in polygon_triangulations(m) {
                let mut points = Vec::with_capacity(tri.len());
                for &[a, b, c] in &tri {
                    let ks = [ls[a], ls[b], ls[c]];
                    if ks[0] == ks[1] || ks[1] == ks[2] || ks[0] == ks[2] {
                        break;
                    }
                    let q = *cache.entry([a, b, c]).or_insert_with(|| {
                        // Near the creases of the polygon's sides this corner has.
                        let near: Vec<[f64; 3]> = [(a, b), (b, c), (a, c)]
                            .iter()
                            .filter(|&&(x, y)| y == (x + 1) % m || x == (y + 1) % m)
                            .map(|&(x, y)| if y == (x + 1) % m { cs[y] } else { cs[x] })
                            .collect();
                        let mut starts = Vec::new();
                        if !near.is_empty() {
                            starts.push(centroid(&near));
                        }
                        starts.push(all);
                        starts.extend(&near);
                        corner(
                            self.polys,
                            ks,
                            &starts,
                            tet,
                            |q| self.in_box(q),
                            |q| self.mixed_around(q, None),
                        )
                    });
                    match q {
                        Some(q) => points.push(q),
                        None => break,
                    }
                }
                let distinct = points
                    .iter()
                    .enumerate()
                    .all(|(x, p)| points[..x].iter().all(|q| q != p));
                if points.len() == tri.len() && distinct {
                    chosen = Some((tri, points));
                    break;
                }
            }
            if let Some((tri, points)) = chosen {
                let ids: Vec<u32> = tri
                    .iter()
                    .zip(&points)
                    .map(|(t3, q)| {
                        let on = t3.iter().map(|&r| Surface::Minor(ls[r])).collect();
                        self.add_vertex(*q, on, [0.0; 3])
                    })
                    .collect();
                self.stats.corners += ids.len();
                let near = CORNER_NEAR * self.cell_size();
                self.stats.distant_corners += points
                    .iter()
                    .filter(|q| tet.iter().all(|p| norm(sub(**q, *p)) > near))
                    .count();
                for (r, (seg, l)) in runs.iter().enumerate() {
                    // The corners around patch r, from the one at its side with patch r + 1 to
                    // the one at its side with patch r − 1.
                    let mut around: Vec<(usize, u32)> = tri
                        .iter()
                        .zip(&ids)
                        .filter(|(t3, _)| t3.contains(&r))
                        .map(|(t3, &v)| {
                            let first = t3
                                .iter()
                                .filter(|&&x| x != r)
                                .map(|&x| (x + m - r) % m)
                                .min()
                                .unwrap_or(0);
                            (first, v)
                        })
                        .collect();
                    around.sort_unstable();
                    let apex = around[0].1;
                    for w in seg.windows(2) {
                        self.push_triangle([apex, w[0], w[1]], PatchLabel::Minor(*l));
                    }
                    // Back from the last corner to the run's start, fanned from the first.
                    let mut chain: Vec<u32> = around.iter().map(|x| x.1).collect();
                    chain.push(seg[0]);
                    for w in chain.windows(2).skip(1) {
                        self.push_triangle([apex, w[0], w[1]], PatchLabel::Minor(*l));
                    }
                }
                return;
            }
        }
        // The corner lies beyond this tetrahedron: each patch up to its creases, and the small
        // polygon of the crease points between them.
        for (seg, l) in &runs {
            fan(self, seg, PatchLabel::Minor(*l));
        }
        let inner: Vec<u32> = runs.iter().map(|r| r.0[0]).collect();
        let c = centroid(
            &inner
                .iter()
                .map(|&v| self.verts[v as usize])
                .collect::<Vec<_>>(),
        );
        let best = runs
            .iter()
            .map(|r| r.1)
            .min_by(|&x, &y| {
                let d = |k: usize| {
                    let (f, g) = self.polys[k].grad(c);
                    f.abs() / norm(g).max(f64::MIN_POSITIVE)
                };
                d(x).total_cmp(&d(y))
            })
            .unwrap_or(0);
        self.stats.chamfered_corners += 1;
        fan(self, &inner, PatchLabel::Minor(best));
    }

    /// The part of a grid triangle on the box face `face` inside the workspace.
    fn box_triangle(&mut self, f: [u32; 3], face: BoxFace) {
        // Walk in the sorted node order, as the face's curves were made.
        let mut f = f;
        f.sort_unstable();
        let inside = f.map(|i| self.inside[i as usize]);
        let curves = self.face_curves(f);
        if curves.is_empty() && !inside[0] {
            return;
        }
        // The perimeter as a sequence of inside nodes and crossings, in walk order from f[0].
        #[derive(Clone, Copy)]
        enum Item {
            Node(u32),
            Cross(u32, bool),
        }
        let mut items = Vec::new();
        let mut state = inside[0];
        for i in 0..3 {
            if state {
                items.push(Item::Node(f[i]));
            }
            for c in self.crossings(f[i], f[(i + 1) % 3]) {
                state = !state;
                items.push(Item::Cross(c.vertex, state));
            }
        }
        let vertex_of = |this: &mut Self, n: u32| match this.nodes.get(&n) {
            Some(&v) => v,
            None => {
                let on = this.node_faces(n).into_iter().map(Surface::Box).collect();
                let v = this.add_vertex(this.node_pos(n), on, [0.0; 3]);
                this.nodes.insert(n, v);
                v
            }
        };
        let mut polys: Vec<Vec<u32>> = Vec::new();
        if curves.is_empty() {
            let p = f.map(|n| vertex_of(self, n)).to_vec();
            polys.push(p);
        } else {
            // From each entry, walk the perimeter to the next exit, then follow the face curve
            // from that exit to its entry, until back at the start.
            let mut partner: HashMap<u32, (u32, Vec<(u32, usize)>)> = HashMap::new();
            for c in &curves {
                partner.insert(c.a, (c.b, c.creases.clone()));
            }
            let pos = |v: u32| {
                items
                    .iter()
                    .position(|it| matches!(it, Item::Cross(x, _) if *x == v))
            };
            let mut done: Vec<u32> = Vec::new();
            for it in items.clone() {
                let Item::Cross(e, true) = it else { continue };
                if done.contains(&e) {
                    continue;
                }
                let mut poly = Vec::new();
                let mut cur = e;
                for _ in 0..=items.len() {
                    done.push(cur);
                    let Some(mut i) = pos(cur) else { break };
                    poly.push(cur);
                    // Along the perimeter to the next exit.
                    let exit = loop {
                        i = (i + 1) % items.len();
                        match items[i] {
                            Item::Node(n) => {
                                let v = vertex_of(self, n);
                                poly.push(v);
                            }
                            Item::Cross(x, _) => break x,
                        }
                    };
                    poly.push(exit);
                    let Some((next, creases)) = partner.get(&exit).cloned() else {
                        break;
                    };
                    poly.extend(creases.iter().map(|c| c.0));
                    if next == e {
                        break;
                    }
                    cur = next;
                }
                polys.push(poly);
            }
        }
        // The polygons run counter-clockwise about the walk's normal; the box's outward
        // normal decides.
        let (axis, hi) = face.axis();
        let p = f.map(|i| self.node_pos(i));
        let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        for mut poly in polys {
            if (n[axis] > 0.0) != hi {
                poly.reverse();
            }
            for j in 1..poly.len().saturating_sub(1) {
                self.push_triangle([poly[0], poly[j], poly[j + 1]], PatchLabel::Box(face));
            }
        }
    }
}

/// Whether `q` lies on minor `k`'s zero set to [`MESH_ON_SURFACE`] (normalized first-order
/// distance).
fn on_minor(polys: &[Poly3], k: usize, q: [f64; 3]) -> bool {
    let (f, g) = polys[k].grad(q);
    f.abs() <= MESH_ON_SURFACE * norm(g).max(f64::MIN_POSITIVE)
}

/// Whether some sub-robot is closed by these minor signs.
fn closed(set: &MinorSet, signs: &[i8]) -> bool {
    set.sub_robots
        .iter()
        .any(|s| s.closed_by_signs(|k| signs[k]))
}

/// Whether `q` lies in the triangle `p` (within [`INSIDE_SLACK`], barycentric).
fn inside_triangle(q: [f64; 3], p: [[f64; 3]; 3]) -> bool {
    let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
    let nn = dot(n, n);
    if !(nn > 0.0) || !q.iter().all(|x| x.is_finite()) {
        return false;
    }
    let d = dot(n, sub(q, p[0])) / nn.sqrt();
    let size = norm(sub(p[1], p[0])).max(norm(sub(p[2], p[0])));
    if d.abs() > ON_PLANE_SLACK * size {
        return false;
    }
    (0..3).all(|i| {
        let (a, b) = (p[(i + 1) % 3], p[(i + 2) % 3]);
        dot(cross(sub(b, a), sub(q, a)), n) / nn >= -INSIDE_SLACK
    })
}

/// Newton's method for three equations in three unknowns (`system` gives their values and
/// gradients), deflated at the roots in `found` so that it converges elsewhere: the system is
/// multiplied by Π (1/‖q − r‖² + 1), which turns the step into J' δ = F with J' = J + F wᵀ,
/// w the logarithmic gradient of that product.
fn deflated_newton(
    system: impl Fn([f64; 3]) -> ([f64; 3], [[f64; 3]; 3]),
    start: [f64; 3],
    found: &[[f64; 3]],
) -> Option<[f64; 3]> {
    let mut q = start;
    for _ in 0..NEWTON_ITERS {
        let (f, j) = system(q);
        let mut w = [0.0; 3];
        for r in found {
            let e = sub(q, *r);
            let e2 = dot(e, e).max(f64::MIN_POSITIVE);
            let m = 1.0 / e2 + 1.0;
            for x in 0..3 {
                w[x] += -2.0 * e[x] / (e2 * e2) / m;
            }
        }
        let row = |i: usize| [0, 1, 2].map(|x| j[i][x] + f[i] * w[x]);
        let step = solve3([row(0), row(1), row(2)], f)?;
        q = sub(q, step);
        if !(norm(q) <= NEWTON_ESCAPE) {
            // Far outside the box (whose half size is 1): no root wanted there.
            return None;
        }
        if norm(step) <= NEWTON_STEP * (1.0 + norm(q)) {
            break;
        }
    }
    Some(q)
}

/// Roots of `system` from `starts`, accepted by `accept`, deflating the rejected ones for up to
/// [`DEFLATIONS`] more rounds (a point where many minors vanish, such as an effective anchor,
/// attracts Newton's method from everywhere near it). The accepted root nearest `target`.
fn deflated_roots(
    system: impl Fn([f64; 3]) -> ([f64; 3], [[f64; 3]; 3]),
    starts: &[[f64; 3]],
    on: impl Fn([f64; 3]) -> bool,
    accept: impl Fn([f64; 3]) -> bool,
    target: [f64; 3],
    effort: Effort,
) -> Option<[f64; 3]> {
    let mut rejected: Vec<[f64; 3]> = Vec::new();
    for _ in 0..=effort.deflations {
        let roots: Vec<[f64; 3]> = starts
            .iter()
            .filter_map(|&q0| deflated_newton(&system, q0, &rejected))
            .filter(|&q| on(q))
            .collect();
        let best = roots
            .iter()
            .filter(|q| accept(**q))
            .min_by(|x, y| norm(sub(**x, target)).total_cmp(&norm(sub(**y, target))));
        if let Some(q) = best {
            return Some(*q);
        }
        let before = rejected.len();
        for q in roots {
            if rejected.iter().all(|r| norm(sub(q, *r)) > ON_PLANE_SLACK) {
                rejected.push(q);
            }
        }
        if rejected.len() == before {
            break;
        }
    }
    if !effort.thorough {
        return None;
    }
    // Newton's method fails where the Jacobian is singular at the roots.
    starts
        .iter()
        .filter_map(|&q0| levenberg(&system, q0))
        .filter(|&q| on(q) && accept(q))
        .min_by(|x, y| norm(sub(*x, target)).total_cmp(&norm(sub(*y, target))))
}

/// How hard [`deflated_roots`] tries.
#[derive(Debug, Clone, Copy)]
struct Effort {
    /// Rounds of deflation after the first.
    deflations: usize,
    /// Whether the Levenberg-Marquardt fallback runs (and, for a crease point, the march
    /// along one minor's curve).
    thorough: bool,
    /// For a crease point: only the last resort, a common zero of the two minors in the face
    /// whether or not the boundary passes through it.
    last_resort: bool,
}

/// For a point that must be found (a crease between two crossings, a corner).
const THOROUGH: Effort = Effort {
    deflations: DEFLATIONS,
    thorough: true,
    last_resort: false,
};
/// For candidates among many (a third minor between two crossings): Newton's method once.
const QUICK: Effort = Effort {
    deflations: 0,
    thorough: false,
    last_resort: false,
};
/// A third minor's candidate's last resort, with the fallbacks' second order.
const QUICK_LAST_RESORT: Effort = Effort {
    deflations: 0,
    thorough: false,
    last_resort: true,
};
/// A crease point's last resort (see [`Effort::last_resort`]).
const LAST_RESORT: Effort = Effort {
    deflations: DEFLATIONS,
    thorough: true,
    last_resort: true,
};

/// Damped Gauss-Newton (Levenberg-Marquardt) for three equations: converges, more slowly, where
/// the Jacobian is singular at the root, as where two minors share a plane of their zero sets
/// (a plane through several effective anchors) and a whole curve of points solves the system;
/// it then ends at a solution near `start`.
fn levenberg(
    system: impl Fn([f64; 3]) -> ([f64; 3], [[f64; 3]; 3]),
    start: [f64; 3],
) -> Option<[f64; 3]> {
    let cost = |f: [f64; 3]| dot(f, f);
    let mut q = start;
    let (mut f, mut j) = system(q);
    let mut lambda = LM_DAMPING;
    for _ in 0..LM_ITERS {
        if cost(f) == 0.0 {
            break;
        }
        // (JᵀJ + λ diag(JᵀJ) + λ·tiny I) δ = Jᵀ F
        let mut a = [[0.0; 3]; 3];
        let mut g = [0.0; 3];
        for r in 0..3 {
            for c in 0..3 {
                a[r][c] = (0..3).map(|i| j[i][r] * j[i][c]).sum();
            }
            g[r] = (0..3).map(|i| j[i][r] * f[i]).sum();
        }
        let scale = (0..3)
            .map(|d| a[d][d])
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        for (d, row) in a.iter_mut().enumerate() {
            row[d] += lambda * (row[d] + LM_FLOOR * scale);
        }
        let Some(step) = solve3(a, g) else {
            lambda *= LM_FACTOR;
            continue;
        };
        let trial = sub(q, step);
        let (ft, jt) = system(trial);
        if cost(ft) < cost(f) {
            q = trial;
            f = ft;
            j = jt;
            lambda = (lambda / LM_FACTOR).max(LM_MIN_DAMPING);
            if norm(step) <= NEWTON_STEP * (1.0 + norm(q)) {
                break;
            }
        } else {
            lambda *= LM_FACTOR;
            if lambda > LM_MAX_DAMPING {
                break;
            }
        }
    }
    q.iter().all(|x| x.is_finite()).then_some(q)
}

/// Every triangulation of the convex polygon 0, 1, …, m − 1, each as its triangles (vertex
/// indices ascending): Catalan(m − 2) of them, 14 for a hexagon.
fn polygon_triangulations(m: usize) -> Vec<Vec<[usize; 3]>> {
    fn of(v: &[usize]) -> Vec<Vec<[usize; 3]>> {
        if v.len() < 3 {
            return vec![Vec::new()];
        }
        let (first, last) = (v[0], v[v.len() - 1]);
        let mut out = Vec::new();
        // The triangle on the side (first, last) has its apex at some v[j].
        for j in 1..v.len() - 1 {
            for left in of(&v[..=j]) {
                for right in of(&v[j..]) {
                    let mut t = vec![[first, v[j], last]];
                    t.extend(left.iter().copied());
                    t.extend(right.iter().copied());
                    out.push(t);
                }
            }
        }
        out
    }
    of(&(0..m).collect::<Vec<_>>())
}

/// Whether `q` lies in the tetrahedron `tet` within [`CORNER_SLACK`] (barycentric).
fn in_tetrahedron(q: [f64; 3], tet: [[f64; 3]; 4]) -> bool {
    let e = [
        sub(tet[1], tet[0]),
        sub(tet[2], tet[0]),
        sub(tet[3], tet[0]),
    ];
    let j = [
        [e[0][0], e[1][0], e[2][0]],
        [e[0][1], e[1][1], e[2][1]],
        [e[0][2], e[1][2], e[2][2]],
    ];
    solve3(j, sub(q, tet[0])).is_some_and(|b| {
        b.iter().all(|&x| x >= -CORNER_SLACK) && b.iter().sum::<f64>() <= 1.0 + CORNER_SLACK
    })
}

/// The point where minors K, L, M meet in (or just beyond) the tetrahedron `tet`, by Newton's
/// method from `starts`, nearest the first start.
fn corner(
    polys: &[Poly3],
    k: [usize; 3],
    starts: &[[f64; 3]],
    tet: [[f64; 3]; 4],
    in_box: impl Fn([f64; 3]) -> bool,
    on_boundary: impl Fn([f64; 3]) -> bool,
) -> Option<[f64; 3]> {
    let system = |q: [f64; 3]| {
        let (f0, g0) = polys[k[0]].grad(q);
        let (f1, g1) = polys[k[1]].grad(q);
        let (f2, g2) = polys[k[2]].grad(q);
        ([f0, f1, f2], [g0, g1, g2])
    };
    let on = |q: [f64; 3]| k.iter().all(|&m| on_minor(polys, m, q));
    // A corner with the boundary through it first; else where the three zero sets meet (the
    // boundary test fails where they share a plane, along which the corner then lies).
    let target = *starts.first()?;
    deflated_roots(
        system,
        starts,
        on,
        |q| in_tetrahedron(q, tet) && in_box(q) && on_boundary(q),
        target,
        THOROUGH,
    )
    .or_else(|| {
        deflated_roots(
            system,
            starts,
            on,
            |q| in_tetrahedron(q, tet) && in_box(q),
            target,
            THOROUGH,
        )
    })
}

/// The default box: the robot's bounds (or its anchors' box) cut to the effective anchors'
/// bounding box (which holds the open convex hull of every wrench-closed position) enlarged by
/// [`HULL_MARGIN`] of its size; a robot bound through an effective anchor is moved out by the
/// same margin.
fn default_bounds(robot: &Robot, frame: &Frame) -> [[f64; 2]; 3] {
    let anchor = robot.anchor_box();
    let mut hull = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
    for p in frame.effective_anchors() {
        for k in 0..3 {
            hull[k][0] = hull[k][0].min(p[k]);
            hull[k][1] = hull[k][1].max(p[k]);
        }
    }
    let extent = (0..3).map(|k| hull[k][1] - hull[k][0]).fold(0.0, f64::max);
    let margin = HULL_MARGIN * extent;
    // A robot bound through effective anchors (IPAnema's floor anchors at z = 0) would put a
    // box face on the minors' common zero plane there, where every minor of those cables
    // vanishes: such a face is moved out by the margin (the workspace lies inside the hull).
    let anchors = frame.effective_anchors();
    let through = |k: usize, v: f64| {
        anchors
            .iter()
            .any(|a| (a[k] - v).abs() <= ANCHOR_ON_FACE * extent.max(f64::MIN_POSITIVE))
    };
    [0, 1, 2].map(|k| {
        let b = robot.bounds.and_then(|b| b.axis(k)).unwrap_or(anchor[k]);
        let lo = if through(k, b[0]) {
            b[0] - margin
        } else {
            b[0]
        };
        let hi = if through(k, b[1]) {
            b[1] + margin
        } else {
            b[1]
        };
        [lo.max(hull[k][0] - margin), hi.min(hull[k][1] + margin)]
    })
}

/// Computes the mesh of the constant-orientation workspace of `robot`.
///
/// ```
/// use cdpr_boundary::{builtin, compute_mesh, MeshSpec};
///
/// let cube = builtin("point-cube").unwrap();
/// let mesh = compute_mesh(&cube, &MeshSpec::default()).unwrap();
/// assert!((mesh.volume() - 1.0).abs() < 1e-9);
/// ```
pub fn compute_mesh(robot: &Robot, spec: &MeshSpec) -> Result<Mesh, MeshError> {
    compute_mesh_with_progress(robot, spec, &mut |_| {})
}

/// [`compute_mesh`], reporting how far it has come to `progress` (called from this thread every
/// few thousand nodes or cells and at every stage).
pub fn compute_mesh_with_progress(
    robot: &Robot,
    spec: &MeshSpec,
    progress: &mut dyn FnMut(MeshProgress),
) -> Result<Mesh, MeshError> {
    let t0 = Instant::now();
    if robot.kind.dim() != 3 {
        return Err(MeshError::NotSpatial {
            robot: robot.name.clone(),
            kind: robot.kind,
        });
    }
    if let Some(v) = spec.orientation_deg.iter().find(|v| !v.is_finite()) {
        return Err(MeshError::NotFinite {
            what: "orientation",
            value: *v,
        });
    }
    let orientation = effective_orientation(robot.kind, spec.orientation_deg);
    let frame = Frame::new(robot, orientation);
    let set = MinorSet::new(robot.cable_count(), robot.dof())?;
    let bounds = match spec.bounds {
        Some(b) => [[b[0], b[1]], [b[2], b[3]], [b[4], b[5]]],
        None => default_bounds(robot, &frame),
    };
    for (k, b) in bounds.iter().enumerate() {
        if !(b[0].is_finite() && b[1].is_finite() && b[1] > b[0]) {
            return Err(MeshError::EmptyBounds {
                axis: ["x", "y", "z"][k],
                lo: b[0],
                hi: b[1],
            });
        }
    }
    let diag = bounds
        .iter()
        .map(|b| (b[1] - b[0]).powi(2))
        .sum::<f64>()
        .sqrt();
    let tol = spec
        .tolerance
        .unwrap_or(DEFAULT_MESH_TOLERANCE_FRACTION * diag);
    let (tmin, tmax) = (
        MIN_MESH_TOLERANCE_FRACTION * diag,
        MAX_MESH_TOLERANCE_FRACTION * diag,
    );
    if !(tol >= tmin && tol <= tmax) {
        return Err(MeshError::Tolerance {
            tolerance: tol,
            min: tmin,
            max: tmax,
        });
    }
    let center = bounds.map(|b| (b[0] + b[1]) / 2.0);
    let scale = bounds
        .iter()
        .map(|b| (b[1] - b[0]) / 2.0)
        .fold(0.0, f64::max);
    let bp = BoxPolys::new(&frame, &set, center, scale);
    let zero: Vec<bool> = bp
        .polys
        .iter()
        .zip(&bp.magnitude)
        .map(|(p, m)| p.max_coefficient() <= IDENTICALLY_ZERO * m)
        .collect();
    // Cell size from the chord error h²κ/8 ≤ tol with curvature radii about the box's half
    // size: h = sqrt(8·tol·R).
    let h0 = (8.0 * tol * scale).sqrt();
    let cells0 = bounds.map(|b| {
        (((b[1] - b[0]) / h0).ceil() as usize).clamp(MIN_CELLS_PER_AXIS, MAX_CELLS_PER_AXIS)
    });
    let minor_cables: Vec<Vec<usize>> = set
        .minors
        .iter()
        .map(|k| k.iter().map(|c| c + 1).collect())
        .collect();
    let orientation_deg = match robot.kind {
        RobotKind::Spatial => orientation.to_vec(),
        _ => Vec::new(),
    };
    // Where the cell rules cannot join a sharp feature consistently, the check below fails;
    // the same request on a slightly finer grid meets the feature with other cells.
    let mut last_error = None;
    // Once refinement has been seen not to mend a design (troubles multiplying), later grids are
    // not refined.
    let mut refine_mended = true;
    for attempt in 0..2 * (MESH_RETRIES + 1) {
        // Each grid is tried with both orders of the crease fallbacks (see below).
        let retry = attempt / 2;
        let cells = cells0.map(|c| (c + retry).min(MAX_CELLS_PER_AXIS));
        let mut report = |stage, done, total| {
            progress(MeshProgress {
                stage,
                done,
                total,
                retry,
            })
        };
        // Each retry also moves the interior planes (by an irrational step of a cell), so that a
        // coincidence of the grid with the robot's geometry is not met again.
        let shift = [0, 1, 2].map(|k| (GRID_SHIFT[k] + retry as f64 * RETRY_SHIFT[k]).fract());
        // A third minor's path is sought before a crease point off the boundary (no spikes to
        // such points); where that joins inconsistently (many minors vanishing together), the
        // same grid is tried with the other order.
        let third_minor_first = attempt % 2 == 0;
        let grid = GridChoice {
            cells,
            shift,
            third_minor_first,
            tol: tol / bp.scale,
            refine: refine_mended,
        };
        let (mut pass, mended) = run_pass(&bp, &zero, &set, &bounds, grid, &mut report);
        refine_mended &= mended;
        // The refined mesh and the grid's own, the one with fewer troubles first: if it fails
        // its check, the other.
        for mut work in pass.candidates() {
            work.stats.cells = cells;
            bisect(&mut work, tol / bp.scale, &mut report);
            report("check", 0, 1);
            work.stats.max_deviation = max_deviation(&work, &bp);
            work.stats.retries = attempt;
            let mut stats = work.stats.clone();
            let vertices: Vec<[f64; 3]> = work.verts.iter().map(|&q| bp.world(q)).collect();
            let mut mesh = Mesh {
                robot: robot.name.clone(),
                kind: robot.kind,
                orientation_deg: orientation_deg.clone(),
                bounds,
                tolerance: tol,
                vertices,
                vertex_surfaces: work.surfaces,
                triangles: work.tris,
                labels: work.labels,
                minor_cables: minor_cables.clone(),
                stats: MeshStats::default(),
                polys: bp.clone(),
            };
            // Box-face vertices exactly on their faces (normalization rounds them by an ulp).
            for (v, on) in mesh.vertices.iter_mut().zip(&mesh.vertex_surfaces) {
                for s in on {
                    if let Surface::Box(f) = s {
                        let (axis, hi) = f.axis();
                        v[axis] = bounds[axis][hi as usize];
                    }
                }
            }
            flip_slivers(&mut mesh);
            // Where four or more minors meet, neighbouring tetrahedra take the same point as
            // corners of different triples: one vertex there, with the pockets that leaves
            // removed, if that passes the check (it folds less: on kntu8 no crossing is left).
            // Each mesh is checked once.
            let checked = match merge_coincident_corners(&mesh) {
                Some(merged) if check_mesh(&merged).is_ok() => Ok(merged),
                _ => check_mesh(&mesh).map(|()| mesh),
            };
            match checked {
                Ok(mut mesh) => {
                    stats.crossing_pairs =
                        crossing::crossings(&mesh.vertices, &mesh.triangles, mesh.diagonal()).len();
                    stats.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
                    mesh.stats = stats;
                    return Ok(mesh);
                }
                Err(e) => last_error = Some(e),
            }
        }
    }
    Err(last_error.unwrap_or_else(|| MeshError::Inconsistent("no grid was tried".into())))
}

/// What one grid pass tries: its cells per axis, the shift of its interior planes (fractions of a
/// cell), the order of the crease fallbacks, and whether it refines.
#[derive(Debug, Clone, Copy)]
struct GridChoice {
    cells: [usize; 3],
    shift: [f64; 3],
    third_minor_first: bool,
    /// The mesh's tolerance, normalized.
    tol: f64,
    /// Whether troubled tetrahedra are refined.
    refine: bool,
}

/// One grid pass, with its troubled tetrahedra refined if `grid.refine`; `false` with it when
/// refinement was stopped because it did not mend them.
fn run_pass<'a>(
    bp: &'a BoxPolys,
    zero: &'a [bool],
    set: &'a MinorSet,
    bounds: &[[f64; 2]; 3],
    grid: GridChoice,
    report: &mut dyn FnMut(&'static str, usize, usize),
) -> (Pass<'a>, bool) {
    let GridChoice {
        cells,
        shift,
        third_minor_first,
        tol,
        refine,
    } = grid;
    let axes = [0, 1, 2].map(|k| {
        let (lo, hi) = (
            (bounds[k][0] - bp.center[k]) / bp.scale,
            (bounds[k][1] - bp.center[k]) / bp.scale,
        );
        let n = cells[k];
        (0..=n)
            .map(|i| match i {
                0 => lo,
                _ if i == n => hi,
                _ => lo + (hi - lo) * (i as f64 + shift[k]) / n as f64,
            })
            .collect::<Vec<f64>>()
    });
    let mut pass = new_pass(bp, zero, set, axes, third_minor_first);
    pass.tol = tol;
    let total = pass.coarse_nodes as usize;
    let mut signs = vec![0i8; bp.polys.len()];
    for id in 0..total as u32 {
        if id as usize % PROGRESS_EVERY == 0 {
            report("nodes", id as usize, total);
        }
        pass.inside[id as usize] = pass.node_inside(id, &mut signs);
    }
    // Cells to process: those whose corners disagree or that hold inside nodes on the box;
    // then, until none is left, the neighbours across every cube face the surface crosses (a
    // thin part of the workspace can cross a cell whose corners all agree).
    let cell_id = |c: [usize; 3]| c[0] + cells[0] * (c[1] + cells[1] * c[2]);
    let mut queued = vec![false; cells[0] * cells[1] * cells[2]];
    let mut queue: std::collections::VecDeque<[usize; 3]> = Default::default();
    for k in 0..cells[2] {
        for j in 0..cells[1] {
            for i in 0..cells[0] {
                let corners: [u32; 8] = std::array::from_fn(|c| {
                    pass.node_id([i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1)])
                });
                let ins = corners.map(|c| pass.inside[c as usize]);
                let mixed = ins.iter().any(|&x| x) && !ins.iter().all(|&x| x);
                let on_box = i == 0
                    || j == 0
                    || k == 0
                    || i + 1 == cells[0]
                    || j + 1 == cells[1]
                    || k + 1 == cells[2];
                if mixed || (on_box && ins.iter().any(|&x| x)) {
                    queued[cell_id([i, j, k])] = true;
                    queue.push_back([i, j, k]);
                }
            }
        }
    }
    let mut done = 0;
    while let Some(c) = queue.pop_front() {
        if done % PROGRESS_EVERY == 0 {
            report("cells", done, done + queue.len() + 1);
        }
        done += 1;
        let base = pass.materialize_cell(c);
        for k in 0..KUHN.len() as u32 {
            for f in pass.process_tet(base + k) {
                // A face on a side of the cube: the cell across it must be processed too.
                let idx = f.map(|n| pass.node_index(n));
                for axis in 0..3 {
                    let v = idx[0][axis];
                    if idx[1][axis] != v || idx[2][axis] != v {
                        continue;
                    }
                    let mut nb = c;
                    if v == c[axis] && c[axis] > 0 {
                        nb[axis] -= 1;
                    } else if v == c[axis] + 1 && c[axis] + 1 < cells[axis] {
                        nb[axis] += 1;
                    } else {
                        continue;
                    }
                    if !queued[cell_id(nb)] {
                        queued[cell_id(nb)] = true;
                        queue.push_back(nb);
                    }
                }
            }
        }
    }
    report("cells", 1, 1);
    let mended = if refine {
        pass.refine_troubled()
    } else {
        pass.stats = pass.totals();
        true
    };
    (pass, mended)
}

/// A pass over the grid with these node coordinates (normalized), nothing computed yet.
fn new_pass<'a>(
    bp: &'a BoxPolys,
    zero: &'a [bool],
    set: &'a MinorSet,
    axes: [Vec<f64>; 3],
    third_minor_first: bool,
) -> Pass<'a> {
    let mut pass = new_pass_on(&bp.polys, &bp.magnitude, zero, set, axes, third_minor_first);
    pass.inside = vec![false; pass.coarse_nodes as usize];
    pass
}

/// A pass with no node membership computed (what edge bisection and the check need).
fn new_pass_on<'a>(
    polys: &'a [Poly3],
    magnitude: &'a [f64],
    zero: &'a [bool],
    set: &'a MinorSet,
    axes: [Vec<f64>; 3],
    third_minor_first: bool,
) -> Pass<'a> {
    let total: usize = axes.iter().map(|a| a.len()).product();
    let cells = [0, 1, 2].map(|k| axes[k].len() - 1);
    Pass {
        polys,
        magnitude,
        zero,
        set,
        axes,
        // Node membership: only a pass over the grid needs it (see `new_pass`).
        inside: Vec::new(),
        verts: Vec::new(),
        surfaces: Vec::new(),
        out_dir: Vec::new(),
        tris: Vec::new(),
        labels: Vec::new(),
        edges: HashMap::new(),
        faces: HashMap::new(),
        nodes: HashMap::new(),
        node_minor: HashMap::new(),
        stats: MeshStats::default(),
        third_minor_first,
        cells,
        coarse_nodes: total as u32,
        extra: Vec::new(),
        midpoints: HashMap::new(),
        tets: Vec::new(),
        cell_tets: HashMap::new(),
        edge_tets: HashMap::new(),
        edge_counts: HashMap::new(),
        face_counts: HashMap::new(),
        dead: Vec::new(),
        unrefined: None,
        tol: 0.0,
    }
}

/// The first-order distance (normalized) from the centroid of triangle `t` to its surface.
fn centroid_deviation(pass: &Pass, t: [u32; 3], label: PatchLabel) -> f64 {
    let PatchLabel::Minor(k) = label else {
        return 0.0;
    };
    let p = t.map(|i| pass.verts[i as usize]);
    let q = [0, 1, 2].map(|x| (p[0][x] + p[1][x] + p[2][x]) / 3.0);
    let (f, g) = pass.polys[k].grad(q);
    let gn = norm(g);
    let estimate = if gn > 0.0 {
        f.abs() / gn
    } else {
        f64::INFINITY
    };
    // A vertex on the minor bounds the true distance from above: the first-order estimate
    // overstates it near a singular point of the zero set (an effective anchor).
    let bound = t
        .iter()
        .zip(&p)
        .filter(|(v, _)| pass.surfaces[**v as usize].contains(&Surface::Minor(k)))
        .map(|(_, x)| norm(sub(*x, q)))
        .fold(f64::INFINITY, f64::min);
    let d = estimate.min(bound);
    if d.is_finite() {
        d
    } else {
        0.0
    }
}

/// Newton's method from `q0` onto the surfaces `on` (one minor: along its gradient; two
/// surfaces: moving perpendicular to `along`; a box face keeps its coordinate); `None` if it
/// does not converge onto every minor within `reach`.
fn project_onto(
    polys: &[Poly3],
    on: &[Surface],
    q0: [f64; 3],
    along: [f64; 3],
    reach: f64,
) -> Option<[f64; 3]> {
    let mut q = q0;
    let minors: Vec<usize> = on
        .iter()
        .filter_map(|s| match s {
            Surface::Minor(k) => Some(*k),
            Surface::Box(_) => None,
        })
        .collect();
    let boxes: Vec<usize> = on
        .iter()
        .filter_map(|s| match s {
            Surface::Box(f) => Some(f.axis().0),
            Surface::Minor(_) => None,
        })
        .collect();
    for _ in 0..NEWTON_ITERS {
        let mut rows: Vec<[f64; 3]> = Vec::new();
        let mut rhs: Vec<f64> = Vec::new();
        for &k in &minors {
            let (f, g) = polys[k].grad(q);
            rows.push(g);
            rhs.push(f);
        }
        for &axis in &boxes {
            let mut e = [0.0; 3];
            e[axis] = 1.0;
            rows.push(e);
            rhs.push(q[axis] - q0[axis]);
        }
        let step = match rows.len() {
            1 => {
                // Along the gradient (orthogonal projection).
                let g = rows[0];
                let g2 = dot(g, g);
                if !(g2 > 0.0) {
                    return None;
                }
                g.map(|x| x * rhs[0] / g2)
            }
            2 => {
                // On both, moving perpendicular to `along` (the edge being split).
                solve3(
                    [rows[0], rows[1], along],
                    [rhs[0], rhs[1], dot(along, sub(q, q0))],
                )?
            }
            _ => return None,
        };
        q = sub(q, step);
        if norm(step) <= NEWTON_STEP * (1.0 + norm(q)) {
            break;
        }
    }
    let on_all = minors.iter().all(|&k| on_minor(polys, k, q));
    (on_all && norm(sub(q, q0)) <= reach && q.iter().all(|x| x.is_finite())).then_some(q)
}

/// Splits, until every minor triangle's centroid lies within `tol` (normalized) of its surface
/// or [`MAX_BISECTION_ROUNDS`] rounds have passed, the longest edge of every triangle that is
/// farther: the edge's midpoint is projected onto the surfaces both its ends lie on (one
/// minor, or the crease of two, or a minor and a box face), and both triangles sharing the
/// edge are split, so that the mesh stays closed and creases stay sharp.
fn bisect(pass: &mut Pass, tol: f64, report: &mut dyn FnMut(&'static str, usize, usize)) {
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    let mut owners: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (i, t) in pass.tris.iter().enumerate() {
        for e in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            owners.entry(key(e.0, e.1)).or_default().push(i);
        }
    }
    // Triangles to look at: all at first, then those changed or still too far.
    let mut active: Vec<usize> = (0..pass.tris.len()).collect();
    let budget = pass.tris.len().saturating_mul(MAX_REFINEMENT_GROWTH);
    for round in 0..MAX_BISECTION_ROUNDS {
        report("refine", round, MAX_BISECTION_ROUNDS);
        let mut split: Vec<(u32, u32)> = Vec::new();
        let mut again: Vec<usize> = Vec::new();
        if pass.tris.len() > budget {
            // Refinement that does not converge (near a singular point of a minor).
            return;
        }
        for &i in &active {
            let t = pass.tris[i];
            // Only a triangle whose vertices all lie on its minor comes closer to it when split
            // (one fanned or chamfered across a feature it could not place does not).
            let on_label = match pass.labels[i] {
                PatchLabel::Minor(k) => t
                    .iter()
                    .all(|&v| pass.surfaces[v as usize].contains(&Surface::Minor(k))),
                PatchLabel::Box(_) => false,
            };
            if !on_label || centroid_deviation(pass, t, pass.labels[i]) <= tol {
                continue;
            }
            again.push(i);
            let len = |a: u32, b: u32| norm(sub(pass.verts[a as usize], pass.verts[b as usize]));
            let e = [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]
                .into_iter()
                .max_by(|x, y| len(x.0, x.1).total_cmp(&len(y.0, y.1)))
                .unwrap_or((t[0], t[1]));
            split.push(key(e.0, e.1));
        }
        // Edges whose ends share a minor (patch edges, and crease edges of two surfaces) farther
        // than the tolerance from it at the midpoint: the centroid of a long thin triangle, or
        // of the two triangles of a crease, does not see that.
        let mut seen: std::collections::HashSet<(u32, u32)> = Default::default();
        for &i in &active {
            let t = pass.tris[i];
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                let (a, b) = key(a, b);
                if !seen.insert((a, b)) {
                    continue;
                }
                let (sa, sb) = (&pass.surfaces[a as usize], &pass.surfaces[b as usize]);
                let (pa, pb) = (pass.verts[a as usize], pass.verts[b as usize]);
                // The midpoint is within half the edge of the surface its ends lie on.
                if norm(sub(pb, pa)) <= 2.0 * tol {
                    continue;
                }
                let mid = lerp(pa, pb, 0.5);
                let off = sa.iter().filter(|s| sb.contains(s)).any(|s| match *s {
                    Surface::Minor(k) => {
                        let (f, g) = pass.polys[k].grad(mid);
                        f.abs() > tol * norm(g)
                    }
                    Surface::Box(_) => false,
                });
                if off {
                    split.push((a, b));
                    again.push(i);
                }
            }
        }
        if split.is_empty() {
            return;
        }
        split.sort_unstable();
        split.dedup();
        // Each edge once per round, and each triangle split by one edge per round.
        let mut taken = vec![false; pass.tris.len()];
        let mut changed = false;
        for e in split {
            let Some(ts) = owners.get(&e).cloned() else {
                continue;
            };
            if ts.len() != 2 || ts.iter().any(|&i| taken[i]) {
                continue;
            }
            let (a, b) = e;
            let (pa, pb) = (pass.verts[a as usize], pass.verts[b as usize]);
            let mid = lerp(pa, pb, 0.5);
            // The surfaces both ends lie on; where they share none (a polygon fanned across a
            // corner it could not place), the surface of the two triangles when they agree.
            let mut on: Vec<Surface> = pass.surfaces[a as usize]
                .iter()
                .filter(|s| pass.surfaces[b as usize].contains(s))
                .copied()
                .collect();
            if on.is_empty() && pass.labels[ts[0]] == pass.labels[ts[1]] {
                if let PatchLabel::Minor(k) = pass.labels[ts[0]] {
                    on.push(Surface::Minor(k));
                }
            }
            let n_minors = on.iter().filter(|s| matches!(s, Surface::Minor(_))).count();
            let q = if n_minors == 0 {
                Some(mid)
            } else {
                project_onto(pass.polys, &on, mid, sub(pb, pa), norm(sub(pb, pa)))
            };
            let Some(q) = q else { continue };
            let v = pass.add_vertex(q, on, [0.0; 3]);
            owners.remove(&e);
            for &ti in &ts {
                taken[ti] = true;
                let t = pass.tris[ti];
                // Rotate so that the split edge is (t0, t1) in the triangle's own direction.
                let r = (0..3)
                    .find(|&j| {
                        let (x, y) = (t[j], t[(j + 1) % 3]);
                        (x, y) == (a, b) || (x, y) == (b, a)
                    })
                    .unwrap_or(0);
                let (x, y, z) = (t[r], t[(r + 1) % 3], t[(r + 2) % 3]);
                let tn = pass.tris.len();
                pass.tris[ti] = [x, v, z];
                pass.tris.push([v, y, z]);
                let l = pass.labels[ti];
                pass.labels.push(l);
                taken.push(true);
                // Edge owners: (y, z) passes to the new triangle; (x, v), (v, z), (v, y) are new.
                if let Some(o) = owners.get_mut(&key(y, z)) {
                    for w in o.iter_mut().filter(|w| **w == ti) {
                        *w = tn;
                    }
                }
                owners.entry(key(x, v)).or_default().push(ti);
                owners.entry(key(v, z)).or_default().extend([ti, tn]);
                owners.entry(key(v, y)).or_default().push(tn);
                again.extend([ti, tn]);
            }
            changed = true;
        }
        if !changed {
            return;
        }
        again.sort_unstable();
        again.dedup();
        active = again;
    }
}

/// The largest first-order distance from a minor triangle's centroid to its minor, metres.
fn max_deviation(pass: &Pass, bp: &BoxPolys) -> f64 {
    pass.tris
        .iter()
        .zip(&pass.labels)
        .map(|(t, l)| centroid_deviation(pass, *t, *l) * bp.scale)
        .fold(0.0, f64::max)
}

/// The mesh with its corner vertices (three surfaces or more) at the same point (within
/// [`CORNER_MERGE`]) made one,
/// labelled with all their surfaces, and each pair of triangles that became one triangle in both
/// orientations (a pocket of no volume) removed; `None` when no corners coincide.
fn merge_coincident_corners(mesh: &Mesh) -> Option<Mesh> {
    let mut target: Vec<u32> = (0..mesh.vertices.len() as u32).collect();
    let corners: Vec<usize> = (0..mesh.vertices.len())
        .filter(|&v| mesh.vertex_surfaces[v].len() >= 3)
        .collect();
    let near = CORNER_MERGE * mesh.diagonal();
    let mut merged = false;
    for (x, &v) in corners.iter().enumerate() {
        if target[v] as usize != v {
            continue;
        }
        for &w in &corners[x + 1..] {
            if target[w] as usize == w && norm(sub(mesh.vertices[v], mesh.vertices[w])) <= near {
                target[w] = v as u32;
                merged = true;
            }
        }
    }
    if !merged {
        return None;
    }
    let mut out = mesh.clone();
    for (v, &t) in target.iter().enumerate() {
        let t = t as usize;
        if t != v {
            let extra = std::mem::take(&mut out.vertex_surfaces[v]);
            for s in extra {
                if !out.vertex_surfaces[t].contains(&s) {
                    out.vertex_surfaces[t].push(s);
                }
            }
        }
    }
    let tris: Vec<[u32; 3]> = mesh
        .triangles
        .iter()
        .map(|t| t.map(|v| target[v as usize]))
        .collect();
    // A triangle's vertex set with its orientation (rotated to start at its least vertex).
    let canonical = |t: [u32; 3]| {
        let r = (0..3).min_by_key(|&k| t[k]).unwrap_or(0);
        [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]
    };
    let mut seen: HashMap<[u32; 3], usize> = HashMap::new();
    let mut keep = vec![true; tris.len()];
    for (i, t) in tris.iter().enumerate() {
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            keep[i] = false;
            continue;
        }
        let c = canonical(*t);
        let opposite = canonical([t[0], t[2], t[1]]);
        match seen.remove(&opposite) {
            Some(j) => {
                keep[i] = false;
                keep[j] = false;
            }
            None => {
                seen.insert(c, i);
            }
        }
    }
    let mut triangles = Vec::new();
    let mut labels = Vec::new();
    for (i, t) in tris.iter().enumerate() {
        if keep[i] {
            triangles.push(*t);
            labels.push(mesh.labels[i]);
        }
    }
    out.triangles = triangles;
    out.labels = labels;
    // Renumbers the vertices still used.
    collapse_coincident(&mut out);
    Some(out)
}

/// Merges the ends of edges of zero length (a corner found exactly at a crease point): the
/// vertex keeps the surfaces of both, the two triangles of the edge go, and vertices no triangle
/// uses (any more, or since their tetrahedron was refined) are dropped.
fn collapse_coincident(mesh: &mut Mesh) {
    let mut target: Vec<u32> = (0..mesh.vertices.len() as u32).collect();
    for t in &mesh.triangles {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            let (a, b) = (resolve(&target, a), resolve(&target, b));
            if a != b && mesh.vertices[a as usize] == mesh.vertices[b as usize] {
                let (keep, gone) = (a.min(b), a.max(b));
                target[gone as usize] = keep;
            }
        }
    }
    fn resolve(target: &[u32], mut v: u32) -> u32 {
        while target[v as usize] != v {
            v = target[v as usize];
        }
        v
    }
    for v in 0..target.len() as u32 {
        let r = resolve(&target, v);
        if r != v {
            let extra = std::mem::take(&mut mesh.vertex_surfaces[v as usize]);
            for s in extra {
                if !mesh.vertex_surfaces[r as usize].contains(&s) {
                    mesh.vertex_surfaces[r as usize].push(s);
                }
            }
        }
    }
    let mut triangles = Vec::with_capacity(mesh.triangles.len());
    let mut labels = Vec::with_capacity(mesh.labels.len());
    for (t, l) in mesh.triangles.iter().zip(&mesh.labels) {
        let t = t.map(|v| resolve(&target, v));
        if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
            triangles.push(t);
            labels.push(*l);
        }
    }
    // Renumber the vertices still used, in their order.
    let mut used = vec![false; mesh.vertices.len()];
    for t in &triangles {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let mut index = vec![u32::MAX; mesh.vertices.len()];
    let (mut vertices, mut surfaces) = (Vec::new(), Vec::new());
    for v in 0..mesh.vertices.len() {
        if used[v] {
            index[v] = vertices.len() as u32;
            vertices.push(mesh.vertices[v]);
            surfaces.push(std::mem::take(&mut mesh.vertex_surfaces[v]));
        }
    }
    mesh.vertices = vertices;
    mesh.vertex_surfaces = surfaces;
    mesh.triangles = triangles
        .into_iter()
        .map(|t| t.map(|v| index[v as usize]))
        .collect();
    mesh.labels = labels;
}

/// Removes triangles without area whose third vertex lies on their longest edge (three crossings
/// of one grid edge, or a crease point on a grid line), by flipping that edge with the triangle
/// across it: the surface is unchanged, the neighbour is split at the vertex.
fn flip_slivers(mesh: &mut Mesh) {
    collapse_coincident(mesh);
    let area = |m: &Mesh, t: [u32; 3]| {
        let [a, b, c] = t.map(|v| m.vertices[v as usize]);
        norm(cross(sub(b, a), sub(c, a)))
    };
    for _ in 0..MAX_SLIVER_ROUNDS {
        let slivers: Vec<usize> = (0..mesh.triangles.len())
            .filter(|&i| !(area(mesh, mesh.triangles[i]) > 0.0))
            .collect();
        if slivers.is_empty() {
            return;
        }
        let mut owner: HashMap<(u32, u32), usize> = HashMap::new();
        for (i, t) in mesh.triangles.iter().enumerate() {
            for e in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                owner.insert(e, i);
            }
        }
        let mut touched = vec![false; mesh.triangles.len()];
        let mut changed = false;
        for i in slivers {
            let t = mesh.triangles[i];
            let p = t.map(|v| mesh.vertices[v as usize]);
            let len = |j: usize| norm(sub(p[(j + 1) % 3], p[j]));
            // The longest edge (a, b), the vertex c on it.
            let j = (0..3)
                .max_by(|&x, &y| len(x).total_cmp(&len(y)))
                .unwrap_or(0);
            let (a, b, c) = (t[j], t[(j + 1) % 3], t[(j + 2) % 3]);
            if p[(j + 2) % 3] == p[j] || p[(j + 2) % 3] == p[(j + 1) % 3] {
                continue;
            }
            let Some(&n) = owner.get(&(b, a)) else {
                continue;
            };
            if touched[i] || touched[n] || n == i {
                continue;
            }
            let tn = mesh.triangles[n];
            let Some(d) = tn.iter().copied().find(|&v| v != a && v != b) else {
                continue;
            };
            if d == c {
                continue;
            }
            touched[i] = true;
            touched[n] = true;
            let label = mesh.labels[n];
            mesh.triangles[i] = [a, d, c];
            mesh.triangles[n] = [d, b, c];
            mesh.labels[i] = label;
            changed = true;
        }
        if !changed {
            return;
        }
    }
}

/// Checks a mesh: closed and manifold (every directed edge once, with its reverse once),
/// no repeated vertex in a triangle, every vertex on its labelled surfaces, and a positive
/// volume when not empty. An error names the first violation.
pub fn check_mesh(mesh: &Mesh) -> Result<(), MeshError> {
    let bad = |s: String| Err(MeshError::Inconsistent(s));
    let at = |v: u32| {
        let p = mesh.vertices[v as usize];
        format!("({:.6}, {:.6}, {:.6}) m", p[0], p[1], p[2])
    };
    for (i, t) in mesh.triangles.iter().enumerate() {
        let [a, b, c] = t.map(|v| mesh.vertices[v as usize]);
        if !(norm(cross(sub(b, a), sub(c, a))) > 0.0) {
            return bad(format!(
                "triangle {i} at {} on {:?} is degenerate (no area)",
                at(t[0]),
                mesh.labels[i]
            ));
        }
    }
    if mesh.triangles.is_empty() {
        return Ok(());
    }
    // Topology by parry: `TriMesh::new`, then `set_flags`, which reports what `with_flags` would
    // swallow (repeated vertices, edges used twice in one direction).
    let vertices = mesh
        .vertices
        .iter()
        .map(|p| parry3d_f64::math::Vector::new(p[0], p[1], p[2]))
        .collect();
    let mut trimesh = parry3d_f64::shape::TriMesh::new(vertices, mesh.triangles.clone())
        .map_err(|e| MeshError::Inconsistent(format!("parry refuses the mesh: {e}")))?;
    use parry3d_f64::shape::{TopologyError, TriMeshFlags};
    if let Err(e) = trimesh.set_flags(TriMeshFlags::HALF_EDGE_TOPOLOGY | TriMeshFlags::ORIENTED) {
        return bad(match e {
            TopologyError::BadAdjacentTrianglesOrientation {
                edge,
                triangle1,
                triangle2,
            } => format!(
                "edge {edge:?} at {} is used twice in the same direction (triangles {triangle1} on {:?} and {triangle2} on {:?}): not manifold or not oriented",
                at(edge.0),
                mesh.labels[triangle1 as usize],
                mesh.labels[triangle2 as usize]
            ),
            e => format!("parry's topology check fails: {e}"),
        });
    }
    let Some(topology) = trimesh.topology() else {
        return bad("parry computed no topology".into());
    };
    // parry leaves a half-edge without a twin (a hole) unreported.
    let half_edges = &topology.half_edges;
    if let Some(h) = half_edges.iter().find(|h| h.twin == u32::MAX) {
        let next = half_edges[h.next as usize].vertex;
        return bad(format!(
            "edge ({}, {next}) at {} has no twin: the mesh has a hole",
            h.vertex,
            at(h.vertex)
        ));
    }
    // Every vertex star one fan: turning about a vertex (twin, then next) from one of its
    // outgoing half-edges visits all of them.
    let mut degree = vec![0u32; mesh.vertices.len()];
    for h in half_edges {
        degree[h.vertex as usize] += 1;
    }
    for (v, tv) in topology.vertices.iter().enumerate() {
        if degree[v] == 0 {
            continue;
        }
        let (start, mut h, mut turns) = (tv.half_edge, tv.half_edge, 0u32);
        loop {
            h = half_edges[half_edges[h as usize].twin as usize].next;
            turns += 1;
            if h == start || turns > degree[v] {
                break;
            }
        }
        if turns != degree[v] {
            return bad(format!(
                "vertex {v} at {} is shared by separate fans of triangles: not manifold",
                at(v as u32)
            ));
        }
    }
    let limit = MESH_ON_SURFACE * mesh.diagonal();
    for (v, on) in mesh.vertices.iter().zip(&mesh.vertex_surfaces) {
        for s in on {
            match *s {
                Surface::Minor(k) => {
                    let d = mesh.minor_distance(k, *v);
                    if d > limit
                        && !mesh.polys.polys[k]
                            .eval(mesh.polys.normalized(*v))
                            .abs()
                            .le(&(ON_MINOR_VALUE * mesh.polys.magnitude[k]))
                    {
                        return bad(format!(
                            "vertex ({:.6}, {:.6}, {:.6}) m (on {on:?}) is {d:e} m from minor {k}",
                            v[0], v[1], v[2]
                        ));
                    }
                }
                Surface::Box(f) => {
                    let (axis, hi) = f.axis();
                    if v[axis] != mesh.bounds[axis][hi as usize] {
                        return bad(format!("a vertex labelled {} is off that face", f.as_str()));
                    }
                }
            }
        }
    }
    if !mesh.triangles.is_empty() && !(mesh.volume() > 0.0) {
        return bad(format!(
            "the mesh encloses a volume of {:e} m³: not oriented outward",
            mesh.volume()
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::builtin;

    fn cube() -> Mesh {
        let spec = MeshSpec {
            tolerance: Some(0.02),
            ..MeshSpec::default()
        };
        compute_mesh(&builtin("point-cube").unwrap(), &spec).unwrap()
    }

    fn refusal(m: &Mesh) -> String {
        match check_mesh(m) {
            Err(MeshError::Inconsistent(s)) => s,
            other => panic!("expected a refusal, got {other:?}"),
        }
    }

    #[test]
    fn polygons_have_catalan_many_triangulations() {
        for (m, count) in [(3, 1), (4, 2), (5, 5), (6, 14)] {
            let all = polygon_triangulations(m);
            assert_eq!(all.len(), count, "{m}-gon");
            for t in &all {
                assert_eq!(t.len(), m - 2);
                // Every side of the polygon is in exactly one triangle.
                for i in 0..m {
                    let side = [i, (i + 1) % m];
                    let n = t
                        .iter()
                        .filter(|x| x.contains(&side[0]) && x.contains(&side[1]))
                        .count();
                    assert_eq!(n, 1, "{m}-gon {t:?} side {side:?}");
                }
            }
        }
    }

    /// Deflation finds the second root of x² − 1 (with y = z = 0) after the first is rejected.
    #[test]
    fn deflation_finds_the_other_root() {
        let system = |q: [f64; 3]| {
            (
                [q[0] * q[0] - 1.0, q[1], q[2]],
                [[2.0 * q[0], 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            )
        };
        let starts = [[2.0, 0.1, 0.1]];
        let root = deflated_roots(
            system,
            &starts,
            |_| true,
            |q| q[0] < 0.0,
            [0.0; 3],
            THOROUGH,
        )
        .unwrap();
        assert!((root[0] + 1.0).abs() < 1e-12, "{root:?}");
    }

    /// Where the Jacobian is singular on a whole curve of roots (x·y = 0, x·z = 0, y·z = 0 has
    /// the three axes), the Levenberg-Marquardt fallback still ends on a root.
    #[test]
    fn levenberg_reaches_a_singular_root() {
        let system = |q: [f64; 3]| {
            (
                [q[0] * q[1], q[0] * q[2], q[1] * q[2]],
                [[q[1], q[0], 0.0], [q[2], 0.0, q[0]], [0.0, q[2], q[1]]],
            )
        };
        let q = levenberg(system, [0.3, 0.2, 0.1]).unwrap();
        let (f, _) = system(q);
        assert!(f.iter().all(|x| x.abs() < 1e-12), "{q:?} {f:?}");
    }

    #[test]
    fn a_removed_triangle_is_a_hole() {
        let mut m = cube();
        check_mesh(&m).unwrap();
        m.triangles.pop();
        m.labels.pop();
        assert!(refusal(&m).contains("hole"), "{}", refusal(&m));
    }

    #[test]
    fn a_flipped_triangle_is_not_oriented() {
        let mut m = cube();
        m.triangles[3].swap(0, 1);
        assert!(refusal(&m).contains("same direction"), "{}", refusal(&m));
    }

    #[test]
    fn a_degenerate_triangle_is_refused() {
        let mut m = cube();
        let t = m.triangles[0];
        m.vertices[t[2] as usize] = m.vertices[t[0] as usize];
        assert!(refusal(&m).contains("degenerate"), "{}", refusal(&m));
    }

    /// Two cubes touching at one vertex: every edge has its twin, the volume is positive, but the
    /// shared vertex's star is two fans.
    #[test]
    fn two_fans_at_a_vertex_are_not_manifold() {
        let mut m = cube();
        let n = m.vertices.len() as u32;
        let sum = |i: usize| m.vertices[i].iter().sum::<f64>();
        let order = |a: &usize, b: &usize| sum(*a).total_cmp(&sum(*b));
        let lo = (0..n as usize).min_by(order).unwrap();
        let hi = (0..n as usize).max_by(order).unwrap();
        let shift = sub(m.vertices[hi], m.vertices[lo]);
        let (lo, hi) = (lo as u32, hi as u32);
        let copy: Vec<[f64; 3]> = m
            .vertices
            .iter()
            .map(|v| [v[0] + shift[0], v[1] + shift[1], v[2] + shift[2]])
            .collect();
        m.vertices.extend(copy);
        m.vertex_surfaces.extend(vec![Vec::new(); n as usize]);
        let tris: Vec<[u32; 3]> = m
            .triangles
            .iter()
            .map(|t| t.map(|v| if v == lo { hi } else { v + n }))
            .collect();
        m.triangles.extend(tris);
        m.labels.extend(m.labels.clone());
        assert!(refusal(&m).contains("separate fans"), "{}", refusal(&m));
    }
}
