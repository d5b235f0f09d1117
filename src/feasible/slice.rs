//! A slice of the wrench-feasible workspace: the region where the capacity margin is ≥ 0.
//!
//! **Method.** The margin M (see the [module docs](super)) is the least of the facet functions
//! `m_{S,σ}`: continuous, smooth where one facet binds, with creases where two do. The slice
//! box is cut into a grid of square-ish cells ([`DEFAULT_FEASIBLE_CELLS`] along the longer side,
//! or as asked); M's sign at the nodes gives each cell's pattern (a node with M = 0 counts as
//! inside: the feasible set is closed), saddles are decided by M at the cell's centre. The nodes
//! are evaluated coarse to fine: a cell of [`COARSE`]² grid cells, or any of its quarters, is
//! *settled* without evaluating the nodes inside it when a bound **proves** it uniform (see
//! *Proved cells* below), four poses at a time ([`Facets::margin_values`], compiled for AVX2
//! where the processor has it, with the same bits). On every cell edge whose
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
//! ends) is inserted first. Pieces along the box sides are straight.
//!
//! **Following.** Where the finest grid still has pieces it could not refine or nodes on the
//! wrong side (a horn or a sliver narrower than its cells, which it cuts into fragments), the
//! boundary is followed by continuation instead ([`follow`]): from the grid's vertices, a step
//! along the binding facet's tangent and back onto its zero set, creases found along it where
//! another facet crosses, tips and kinks by where the boundary leaves a small circle, the box
//! walked by the grid's nodes on its sides. The followed loops replace the grid's when every
//! grid vertex lies on one and they pass the certification and the self-checks below
//! ([`FeasibleStats::followed_loops`]); else the grid's loops stand, flagged.
//!
//! **Proved cells.** Behind the grid every cell not settled is proved uniform, or cut into
//! quarters that are proved or cut again (see `certify`), down to [`CERTIFY_DEPTH`] levels (a
//! 256th of a cell); the cells the boundary crosses are traced. Beside the boundary (within a
//! cell's diagonal) the quadtree has a budget of its own and claims nothing: it looks for parts
//! of a cell proved of the other side (a horn or an island the trace did not reach), and the
//! cell's edge midpoints and centre are compared with the regions. Every node this quadtree
//! evaluates is compared with the regions, and one on the other side
//! (farther than twice the tolerance from their boundary) is a feature the grid missed: the grid
//! is doubled, as it is for a piece that could not be refined to the tolerance (it crosses a
//! feature thinner than its cell), up to [`MAX_FEASIBLE_CELLS`]. A rectangle is proved
//!
//! - by the facet functions as polynomials ([`certify`](super::certify)): with scaled columns
//!   every `m_{S,σ}` has the sign of `F_{S,σ} = Σ_{j∉S} g_j(σD_{S,j}) / L_j + min_W σE_{S,w}`,
//!   `D` and `E` cubic polynomials of the position and `L_j` the cable lengths; interval bounds
//!   over the rectangle (each cubic's Taylor expansion at its centre, the lengths' exact nearest
//!   and farthest values) prove every F positive (feasible throughout) or one negative
//!   (infeasible throughout);
//! - or, where that fails (beside a pose where a facet's cables are dependent, so F = 0 there),
//!   by the margin's change bound: the available set's support function moves by at most
//!   `Σ_j f_max,j |Δa_j|` when the columns move by `Δa_j`, and a unit column turns by at most
//!   the chord of `asin(r / L_j)` within `r` of a pose, so M keeps its sign within `r` of a
//!   corner whose |M| exceeds `Σ_j f_max,j √(1 + ρ²) · chord` (ρ the attachment radius; for a
//!   feasible corner M is the distance to the boundary of the available set, 1-Lipschitz in
//!   it; for an infeasible one the facet value bounds that distance from below). Each corner
//!   covers its own quarter of the rectangle.
//!
//! Both are rigorous up to a stated rounding allowance
//! ([`FACET_POLY_ROUNDING`](super::certify::FACET_POLY_ROUNDING), [`CERTIFY_ROUNDING`]). **So every pose farther than 1.5 grid-cell diagonals
//! ([`FeasibleSlice::proved_distance`]) from the boundary and from the effective anchors lies
//! in a proved cell**, on the side the regions give it
//! (its cell's corners are nodes of the grid or of the quadtree, each compared with the
//! regions), unless the slice reports unresolved cells ([`FeasibleStats::unresolved_cells`],
//! and a note on the command line): cells of the floor (a 256th of a grid cell, or where the
//! quadtree's budget of one sub-cell per grid cell ran out) away from the boundary that neither
//! bound could decide: a near tangency (margins within a small fraction of the force scale
//! over a valley), a feature thinner than the floor, a small margin beside dependent facet
//! cables. At an effective anchor `a_j − R b_j` cable j has zero length and the margin is
//! undefined; the cells around one are counted apart ([`FeasibleStats::anchor_cells`]). Where
//! the largest grid still has a node on the wrong side, nothing is claimed
//! ([`FeasibleStats::missed`]). In 400 random designs of the property test (`PROPTEST_CASES=400
//! cargo test --release --test feasible random_feasible`), 52 slices were followed by
//! continuation, and 11 end flagged (missed, or pieces not refined to the tolerance), 58 before
//! the follower: 3 followed with a horn's tip cut off below the tolerance, 8 where the follower
//! gave up (a ridge of zero margin, a cusp); 26 had unresolved cells (degenerate designs, in
//! boxes up to 100 times the robot) and 71 anchor cells.
//!
//! **Self-checks on every run** (a failure is an error of class "inconsistent", exit 3):
//! every boundary vertex within [`VERTEX_ON_FACET`] of the box diagonal of its facet's zero
//! set (|m| / |∇m|); every vertex linked in exactly one loop; no two boundary segments crossing;
//! and at [`FEASIBLE_CHECK_POINTS`] points of the box away from the boundary, the region's
//! verdict equals the tension LP's (clarabel, one problem per vertex of the required set).
//!
//! **Not guaranteed:** within [`FeasibleSlice::proved_distance`] of the boundary, a feature of the feasible
//! set (or a hole) too thin to hold a proved sub-cell of the quadtree, that none of its nodes
//! lands in, is not seen; where the follower gives up, a horn the grid cuts into pieces is cut
//! off where it is thinner than the finest grid (`tests/data/feasible-thin-cusp.toml`), and
//! the slice says so (`missed`, `unrefined`): raise the resolution to see finer features. The
//! chords are within the tolerance of the curve by their midpoints' distance, not by a bound.

use super::certify::{FacetPolys, Goal};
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
use std::rc::Rc;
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

/// The rounding allowance of the margin's change bound, a fraction of the force scale: the
/// margin's facet normals come from Householder steps on unit columns, accurate to some 1e-15
/// for subsets far from dependent; 1e-9 leaves room for subsets a millionth from dependent.
pub const CERTIFY_ROUNDING: f64 = 1e-9;

/// Levels of the quadtree below a grid cell away from the boundary that the certification may
/// descend (a cell's 256th), budget permitting (as many sub-cells in all as the grid has
/// cells): a sub-cell that small still not proved is counted as unresolved
/// ([`FeasibleStats::unresolved_cells`]). Deep enough for the crease of two facets whose margins
/// are a thousandth of their slope times the cell.
pub const CERTIFY_DEPTH: u32 = 8;

/// Deepest chord refinement of one grid piece (a piece is halved at most this often).
const MAX_REFINE_DEPTH: u32 = 30;

/// Root finding stops when the bracket is this fraction of the box diagonal.
const ROOT_WIDTH: f64 = 1e-15;

/// The shortest step of the boundary follower ([`follow`]), as a fraction of the tolerance: a
/// step that finds no boundary ahead, or no crease, is halved down to this before the point is
/// taken as a kink or a tip (left by where the boundary crosses a circle of four times this
/// around it), so such a turn is within a small fraction of the tolerance of its point.
const FOLLOW_STEP_FLOOR: f64 = 1.0 / 64.0;

/// The most steps the boundary follower takes over all loops of a slice before it gives up
/// (the grid's loops then stand, flagged): about 25 steps a finest-grid cell of the box's
/// perimeter (a step is at most a cell; halvings at creases and tips count as steps).
const FOLLOW_MAX_STEPS: usize = 50_000;

mod follow;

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
    /// normal, or the depth limit); in a followed slice, horn tips cut off where they are
    /// thinner than the tolerance's samples.
    pub unrefined: usize,
    /// Loops followed by continuation (see the module docs, *Following*): the finest grid left
    /// pieces it could not refine or nodes on the wrong side, and the boundary was followed
    /// from the grid's vertices instead (0: the grid's loops stand).
    pub followed_loops: usize,
    /// Cells proved uniform by the facet bound (grid cells, counting those under a proved coarser
    /// cell, and the certification's sub-cells).
    pub certified_cells: usize,
    /// Cells of the certification's floor whose corners agree but that the bound could not
    /// prove uniform, or that its budget cut off (their centres compared with the regions),
    /// farther than a grid cell's diagonal from the boundary and from the effective anchors:
    /// where a feature between the nodes could still hide (a near tangency, a feature too thin for the finest
    /// level, a pose where a facet's cables are dependent and the margin is small). 0 means
    /// every pose farther than [`FeasibleSlice::proved_distance`] from the boundary is proved on
    /// its side.
    pub unresolved_cells: usize,
    /// Cells like the unresolved ones but within a grid cell's diagonal of an effective anchor
    /// (`a_j − R b_j`, where cable j has zero length and the margin is undefined): around such a
    /// point no bound holds, and the cells shrink towards it until the floor.
    pub anchor_cells: usize,
    /// The total area of the cells left unproved, square metres: those the boundary crosses
    /// (their quarters, where not proved), those beside it and the unresolved ones.
    pub unproved_area: f64,
    /// Whether the certification still found a node on the wrong side of the regions on the
    /// largest grid ([`MAX_FEASIBLE_CELLS`]): a feature too fine for it.
    pub missed: bool,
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

    /// The grid's cell size, metres: the longer side of a cell of the final grid.
    pub fn cell_size(&self) -> f64 {
        let h = self.cell_sides();
        h[0].max(h[1])
    }

    /// The sides of a cell of the final grid, metres.
    fn cell_sides(&self) -> [f64; 2] {
        let b = self.bounds;
        [0, 1].map(|k| (b[k][1] - b[k][0]) / self.stats.cells[k].max(1) as f64)
    }

    /// How far from the boundary (and from the effective anchors) the proof reaches, metres:
    /// 1.5 diagonals of a cell of the final grid. A pose farther than this from the regions'
    /// boundary lies in a grid cell whose centre is farther than a cell's diagonal from it,
    /// which the certification proves uniform or counts ([`FeasibleStats::unresolved_cells`],
    /// [`FeasibleStats::anchor_cells`]).
    pub fn proved_distance(&self) -> f64 {
        let h = self.cell_sides();
        1.5 * h[0].hypot(h[1])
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
    /// The facet functions as polynomials, for proving cells uniform.
    polys: FacetPolys,
    /// Per cable, `f_max · √(1 + ρ²)` (ρ the largest attachment radius), for
    /// [`Field::change_bound`].
    weight: Vec<f64>,
    /// The rounding allowance of [`Field::change_bound`], newtons: [`CERTIFY_ROUNDING`] of the
    /// force scale.
    rounding: f64,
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
    /// A bound on how much the margin can change from `q` to any pose of the plane within `r`
    /// of it, newtons: `Σ_j f_max,j √(1 + ρ²) · 2 sin(asin(r / L_j) / 2)`, plus the rounding
    /// allowance (see the [certification's docs](super::certify), *The fallback*). Infinite
    /// once a cable could reach zero length.
    fn change_bound(&self, q: [f64; 2], r: f64) -> f64 {
        let p = self.point(q);
        let mut col = [0.0; 6];
        let mut sum = 0.0;
        for (i, w) in self.weight.iter().enumerate() {
            let l = self
                .frame
                .scaled_column(i, &p, &mut col[..self.frame.dof()]);
            if !(r < l) {
                return f64::INFINITY;
            }
            // The chord of the angle asin(x), free of cancellation for small x.
            let x = r / l;
            sum += w * x * (2.0 / (1.0 + (1.0 - x * x).sqrt())).sqrt();
        }
        sum * (1.0 + 1e-12) + self.rounding
    }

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

    /// M at every point of `qs`: remembered values where known, the others evaluated together
    /// ([`Field::m_many`], each once).
    fn values(&mut self, qs: &[[f64; 2]]) -> Vec<f64> {
        let key = |q: &[f64; 2]| [q[0].to_bits(), q[1].to_bits()];
        let mut fresh: Vec<[f64; 2]> = Vec::new();
        let mut seen: FastMap<[u64; 2], ()> = FastMap::default();
        for q in qs {
            if !self.bound.contains_key(&key(q)) && seen.insert(key(q), ()).is_none() {
                fresh.push(*q);
            }
        }
        self.m_many(&fresh);
        qs.iter().map(|q| self.bound[&key(q)].0).collect()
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

    /// The binding facets already known at the points `qs`, as [`FacetPolys::open_facets`]'s
    /// codes `2 k + (σ < 0)`.
    fn binding_codes(&self, qs: &[[f64; 2]]) -> Vec<u32> {
        let mut codes: Vec<u32> = qs
            .iter()
            .filter_map(|q| self.bound.get(&[q[0].to_bits(), q[1].to_bits()]))
            .filter_map(|(_, f)| *f)
            .map(|f| 2 * f.subset + u32::from(f.sign < 0))
            .collect();
        codes.sort_unstable();
        codes.dedup();
        codes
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
    let frame = Frame::new(robot, plane.orientation);
    let weight = {
        let rho = frame.attachment_radius();
        let s = (1.0 + rho * rho).sqrt();
        required.limits.iter().map(|l| l[1] * s).collect()
    };
    let polys = FacetPolys::new(
        &frame,
        &required,
        plane.map.free,
        plane.map.fixed,
        plane.map.fixed_value,
        b,
    );
    let mut field = Field {
        frame,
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
        weight,
        rounding: CERTIFY_ROUNDING * required.force_scale(),
        polys,
    };
    // First with pieces allowed to reach beyond their cells (horns narrower than the grid); if
    // that makes the boundary cross itself (a horn cut into pieces by the grid, whose reaches
    // overlap), once more with every piece kept in its cell.
    let first_cells = cells;
    let mut outcome = None;
    for reach in [true, false] {
        field.reach = reach;
        let mut cells = first_cells;
        let mut traced = loop {
            let mut c = contour(&mut field, &facets, b, cells, tol, diag)?;
            // A piece that could not be refined to the tolerance crosses a feature thinner than
            // its cell, like a node on the wrong side: both double the grid.
            let last = cells * 2 > MAX_FEASIBLE_CELLS;
            if c.stats.unrefined == 0 || last {
                certify_contour(&mut field, &mut c, b, tol);
                if !c.stats.missed || last {
                    break c;
                }
            }
            cells *= 2;
        };
        // The finest grid left features finer than its cells: the boundary followed by
        // continuation instead, where it can be and passes the same checks.
        if traced.stats.unrefined > 0 || traced.stats.missed {
            if let Some(mut f) = followed(&mut field, &facets, &mut traced, b, tol) {
                certify_contour(&mut field, &mut f, b, tol);
                let slice = assembled(
                    robot, spec, &plane, tol, &required, f.labels, f.regions, f.stats,
                );
                if let Ok(done) = check_slice(&mut field, slice, &f.ids, diag) {
                    outcome = Some(Ok(done));
                    break;
                }
            }
        }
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

/// The grid's node (i, j) of `nc` cells over the box `b`: the same bits wherever it is asked
/// for (the remembered margins are keyed by them), the box's own sides at the last.
fn grid_node(b: [[f64; 2]; 2], nc: [usize; 2], i: usize, j: usize) -> [f64; 2] {
    let at = |k: usize, i: usize| {
        if i == nc[k] {
            b[k][1]
        } else {
            b[k][0] + (b[k][1] - b[k][0]) * i as f64 / nc[k] as f64
        }
    };
    [at(0, i), at(1, j)]
}

/// The corners of the rectangle from `lo` to `hi`, counter-clockwise from `lo`.
fn rect_corners(lo: [f64; 2], hi: [f64; 2]) -> [[f64; 2]; 4] {
    [lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]]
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
    /// Per grid cell (row-major), whether a certified coarser cell covers it.
    proven: Vec<bool>,
    /// Per grid cell not proved, the facets its last proof attempt left open (`None`: all).
    lists: Vec<Open>,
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
    let node = |i: usize, j: usize| grid_node(b, nc, i, j);
    let nx = nc[0] + 1;
    field.cell = (span[0] / nc[0] as f64).max(span[1] / nc[1] as f64);
    let (val, proven, lists) = grid_values(field, nc, &node);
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
        proven,
        lists,
        nc,
    })
}

/// Runs [`certify`] on a contour's regions and records what it proved in the contour's stats.
fn certify_contour(field: &mut Field, c: &mut Contour, b: [[f64; 2]; 2], tol: f64) {
    let cert = certify(
        field,
        &c.regions,
        &c.val,
        (&c.proven, &c.lists),
        c.nc,
        b,
        tol,
    );
    c.stats.certified_cells = cert.certified + c.proven.iter().filter(|&&p| p).count();
    c.stats.unresolved_cells = cert.unresolved;
    c.stats.anchor_cells = cert.anchor_cells;
    c.stats.unproved_area = cert.unproved_area;
    c.stats.missed = cert.missed;
}

/// The grid's loops followed by continuation ([`follow`]) from their vertices on facet arcs
/// (loops along the box alone kept as they are), as a contour on the same grid (which takes the
/// grid's node values and proofs from `c`: its loops, labels and stats stay for the fallback);
/// `None` when a loop cannot be followed.
fn followed(
    field: &mut Field,
    facets: &Facets,
    c: &mut Contour,
    b: [[f64; 2]; 2],
    tol: f64,
) -> Option<Contour> {
    let nx = c.nc[0] + 1;
    let ring = follow::Ring::new(
        c.nc,
        |i, j| grid_node(b, c.nc, i, j),
        |i, j| c.val[j * nx + i] >= 0.0,
    );
    let mut seeds: Vec<[f64; 2]> = Vec::new();
    let mut loops: Vec<Vec<Arc>> = Vec::new();
    for r in &c.regions.regions {
        for arcs in std::iter::once(&r.outer).chain(&r.holes) {
            if !arcs.iter().any(|a| matches!(a.label, ArcLabel::Minor(_))) {
                loops.push(arcs.clone());
                continue;
            }
            for a in arcs {
                if matches!(a.label, ArcLabel::Minor(_)) {
                    seeds.extend(a.points.iter().copied());
                }
            }
        }
    }
    let cap = field.cell;
    let (traced, cut) = follow::follow_all(field, &ring, &seeds, tol, cap)?;
    let mut labels: Vec<FeasibleArcLabel> = Vec::new();
    let mut ids: Vec<Option<FacetId>> = Vec::new();
    let mut label_of: FastMap<FacetId, usize> = FastMap::default();
    let followed = traced.len();
    for l in traced {
        let mut arcs: Vec<Arc> = Vec::new();
        for k in 0..l.len() {
            let (p, (q, along)) = (l[k].0, l[(k + 1) % l.len()]);
            let label = match along {
                follow::Along::Box(side) => ArcLabel::Box(side),
                follow::Along::Facet(f) => {
                    let next_id = labels.len();
                    ArcLabel::Minor(*label_of.entry(f).or_insert_with(|| {
                        labels.push(FeasibleArcLabel {
                            cables: facets.cables(f),
                            sign: f.sign,
                        });
                        ids.push(Some(f));
                        next_id
                    }))
                }
            };
            push_arc(&mut arcs, label, vec![p, q]);
        }
        if arcs.len() > 1 && arcs[0].label == arcs[arcs.len() - 1].label {
            let first = arcs.remove(0);
            let last = arcs.last_mut().expect("more than one arc");
            last.points.extend_from_slice(&first.points[1..]);
        }
        loops.push(arcs);
    }
    Some(Contour {
        regions: assemble(loops),
        labels,
        ids,
        stats: FeasibleStats {
            unrefined: cut,
            followed_loops: followed,
            ..c.stats.clone()
        },
        val: std::mem::take(&mut c.val),
        proven: std::mem::take(&mut c.proven),
        lists: std::mem::take(&mut c.lists),
        nc: c.nc,
    })
}

/// Grid cells per coarse cell along each axis: the margin is evaluated first at the coarse
/// nodes, and finer nodes only inside cells that are not settled (proved uniform).
const COARSE: usize = 4;

/// The facets a cell's proof left open, for its parts (codes of
/// [`FacetPolys::open_facets`]); `None`: all of them.
type Open = Option<Rc<[u32]>>;

/// The margin at the fine grid's nodes (row-major), where it can matter, coarse to fine; per
/// fine cell (row-major) whether a proved coarser cell covers it; and per fine cell the facets
/// its last proof attempt left open (for [`certify`]). First at every [`COARSE`]-th node; a
/// cell is *settled* when [`proved_among`] proves it uniform (its corners agree in sign, and
/// the change bound or the facet polynomials prove their side throughout). An unsettled cell
/// is halved (its edge midpoints and centre evaluated), its parts given the facets it left
/// open, down to the fine cells. A settled cell's fine nodes that no unsettled cell evaluated
/// take its sign (±∞, "not evaluated"). Where a node on a settled cell's side, evaluated for a
/// finer neighbour, has the other sign, the fine edge between them is a crossing like any
/// other: its root is found on M itself (a filled value stands only for its sign), and a wrong
/// sign there would fail the vertex check, never pass silently (it cannot happen: the settled
/// cell's sign is proved).
fn grid_values(
    field: &mut Field,
    nc: [usize; 2],
    node: &dyn Fn(usize, usize) -> [f64; 2],
) -> (Vec<f64>, Vec<bool>, Vec<Open>) {
    let nx = nc[0] + 1;
    let mut val = vec![f64::NAN; nx * (nc[1] + 1)];
    let mut proven = vec![false; nc[0] * nc[1]];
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
        return (val, proven, vec![None; nc[0] * nc[1]]);
    }
    // A cell: fine index ranges [i0, i1] × [j0, j1].
    let mut cells: Vec<[usize; 4]> = Vec::new();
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
            cells.push(c);
        }
    }
    evaluate(field, &mut val, &mut todo);
    let mut settled: Vec<([usize; 4], bool)> = Vec::new();
    let mut step = COARSE;
    let corners = |val: &[f64], c: &[usize; 4]| {
        [
            val[c[2] * nx + c[0]],
            val[c[2] * nx + c[1]],
            val[c[3] * nx + c[1]],
            val[c[3] * nx + c[0]],
        ]
    };
    let corner_points = |c: &[usize; 4]| {
        [
            node(c[0], c[2]),
            node(c[1], c[2]),
            node(c[1], c[3]),
            node(c[0], c[3]),
        ]
    };
    // The facets each cell's ancestors left open (`None`: all of them), and per fine cell the
    // ones its last proof attempt left, for `certify`.
    let mut cells: Vec<([usize; 4], Open)> = cells.into_iter().map(|c| (c, None)).collect();
    let mut lists: Vec<Open> = vec![None; nc[0] * nc[1]];
    while !cells.is_empty() {
        let mut next: Vec<([usize; 4], Open)> = Vec::new();
        // Halve: the children's corners.
        let mut halve = |c: &[usize; 4], open: &Open, todo: &mut Vec<usize>| {
            let mi = (c[0] + step / 2).min(c[1]);
            let mj = (c[2] + step / 2).min(c[3]);
            for (a0, a1) in [(c[0], mi), (mi, c[1])] {
                for (b0, b1) in [(c[2], mj), (mj, c[3])] {
                    if a0 < a1 && b0 < b1 {
                        todo.extend([b0 * nx + a0, b0 * nx + a1, b1 * nx + a0, b1 * nx + a1]);
                        next.push(([a0, a1, b0, b1], open.clone()));
                    }
                }
            }
        };
        for (c, among) in &cells {
            let v = corners(&val, c);
            let inside = v[0] >= 0.0;
            let pts = corner_points(c);
            let open = match proved_among(field, &v, pts[0], pts[2], among.as_deref()) {
                Ok(()) => {
                    settled.push((*c, inside));
                    continue;
                }
                // Where the corners disagree no facets were looked at: the ancestors' stand.
                Err(Some(open)) if v.iter().all(|&x| (x >= 0.0) == inside) => Some(Rc::from(open)),
                Err(_) => among.clone(),
            };
            if step > 1 {
                halve(c, &open, &mut todo);
            } else {
                lists[c[2] * nc[0] + c[0]] = open;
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
        for j in c[2]..c[3] {
            for i in c[0]..c[1] {
                proven[j * nc[0] + i] = true;
            }
        }
    }
    (val, proven, lists)
}

/// Whether the bound proves the rectangle with corners `lo`, `hi` uniform, of the sign of the
/// margins `v` at its corners (all finite and of one sign), given the facets an enclosing cell
/// left open (`among`; `None`: all): by the change bound ([`fallback`]) or the facet
/// polynomials ([`FacetPolys::open_facets`]). `Ok` when proved, else the facets this cell
/// leaves open, for its parts (`None`: all of them, or the corners disagree).
fn proved_among(
    field: &Field,
    v: &[f64; 4],
    lo: [f64; 2],
    hi: [f64; 2],
    among: Option<&[u32]>,
) -> Result<(), Option<Vec<u32>>> {
    let inside = v[0] >= 0.0;
    let agree = v.iter().all(|&x| x.is_finite() && (x >= 0.0) == inside);
    if !agree {
        return Err(None);
    }
    if fallback(field, v, lo, hi) {
        return Ok(());
    }
    let hint = if inside {
        Vec::new()
    } else {
        field.binding_codes(&rect_corners(lo, hi))
    };
    let goal = if inside {
        Goal::Open
    } else {
        Goal::Outside { hint: &hint }
    };
    match field.polys.open_facets([lo, hi], among, goal) {
        Some((open, negative)) => {
            if (inside && open.is_empty()) || (!inside && negative) {
                Ok(())
            } else {
                Err(Some(open))
            }
        }
        None => Err(None),
    }
}

/// The change-bound proof of [`proved_among`]: each corner's margin exceeds the change bound over half
/// the diagonal (the farthest its own quarter of the rectangle gets from it).
fn fallback(field: &Field, v: &[f64; 4], lo: [f64; 2], hi: [f64; 2]) -> bool {
    let r = (hi[0] - lo[0]).hypot(hi[1] - lo[1]) / 2.0;
    v.iter()
        .zip(rect_corners(lo, hi))
        .all(|(m, q)| m.abs() > field.change_bound(q, r))
}

/// What [`certify`] found on one grid.
#[derive(Debug, Clone, Copy, Default)]
struct Certification {
    /// A node of the quadtree on the other side of the regions' verdict, farther than twice the
    /// tolerance from their boundary: a feature the grid did not see.
    missed: bool,
    /// Cells (grid cells and quadtree sub-cells) the bound proved uniform.
    certified: usize,
    /// Floor cells whose corners agree, and cells the budget cut off, that no bound proved
    /// uniform, farther than a grid cell's diagonal from the regions' boundary and from the
    /// effective anchors.
    unresolved: usize,
    /// Such cells within a grid cell's diagonal of an effective anchor.
    anchor_cells: usize,
    /// The floor cells' total area, square metres.
    unproved_area: f64,
}

/// [`Certification`] while it is counted, with what sorts the floor's cells.
struct Tally {
    c: Certification,
    beside: f64,
    /// The effective anchors: plane coordinates and distance from the plane.
    anchors: Vec<[f64; 3]>,
}

impl Tally {
    /// Counts a floor cell of size `s` centred at `q`: `claimed` when it is away from the
    /// boundary (its grid cell's centre farther than a cell's diagonal) and its corners agree.
    fn unresolved(&mut self, q: [f64; 2], claimed: bool, s: &[f64; 2]) {
        self.c.unproved_area += s[0] * s[1];
        if !claimed {
            return;
        }
        let near = self
            .anchors
            .iter()
            .any(|g| (g[0] - q[0]).hypot(g[1] - q[1]).hypot(g[2]) <= self.beside);
        if near {
            self.c.anchor_cells += 1;
        } else {
            self.c.unresolved += 1;
        }
    }
}

/// The second line behind the grid: every grid cell not covered by a cell [`grid_values`]
/// settled and whose corners agree is proved uniform ([`proved_among`]) or cut into quarters, each
/// proved or cut again ([`descend`]): down to [`CERTIFY_DEPTH`] levels away from the boundary
/// (budget permitting); beside it, where nothing is claimed, the same quadtree on a budget of
/// its own looks for parts proved of the other side, and the cell's edge midpoints and centre
/// are compared with the regions. The cells the boundary crosses are traced, not checked. Every new node of that quadtree is compared with the regions: a node on the other
/// side of their verdict, farther than twice the tolerance `tol` from their boundary, means a
/// feature the grid did not see (the caller then doubles the grid). Nearer the boundary the
/// regions' chords may rightly disagree with M (they are within `tol` of the curve, not on it),
/// as they may with `verify`. The cells left at the floor are counted.
#[allow(clippy::too_many_arguments)]
fn certify(
    field: &mut Field,
    regions: &Regions,
    val: &[f64],
    (proven, lists): (&[bool], &[Open]),
    nc: [usize; 2],
    b: [[f64; 2]; 2],
    tol: f64,
) -> Certification {
    let wrong = |q: [f64; 2], m: f64| {
        (m >= 0.0) != regions.contains(q) && regions.boundary_distance(q) > 2.0 * tol
    };
    let nx = nc[0] + 1;
    let h = [
        (b[0][1] - b[0][0]) / nc[0] as f64,
        (b[1][1] - b[1][0]) / nc[1] as f64,
    ];
    // Floor cells nearer the boundary than this (a grid cell's diagonal) are its neighbourhood,
    // and so are those that near an effective anchor (a cable of zero length, where the
    // margin is undefined and no bound holds).
    let beside = h[0].hypot(h[1]);
    let spatial = field.frame.kind().dim() == 3;
    let mut out = Tally {
        c: Certification::default(),
        beside,
        anchors: field
            .frame
            .effective_anchors()
            .iter()
            .map(|g| {
                // Planar kinds measure lengths in the plane.
                let off = if spatial {
                    g[field.fixed] - field.value
                } else {
                    0.0
                };
                [g[field.free[0]], g[field.free[1]], off]
            })
            .collect(),
    };
    let agree = |v: &[f64; 4]| v.iter().all(|&x| (x >= 0.0) == (v[0] >= 0.0));
    // Cells beside the boundary, to be checked: lower-left corner, size, corners' margins.
    let mut check: Vec<([f64; 2], [f64; 2], [f64; 4])> = Vec::new();
    // Cells away from it, to be proved: lower-left corner, size, the side to prove (inside)
    // and the facets the parent left open (`None`: all).
    let mut away: Vec<Away> = Vec::new();
    let mut beside_tree: Vec<Away> = Vec::new();
    for j in 0..nc[1] {
        for i in 0..nc[0] {
            if proven[j * nc[0] + i] {
                continue;
            }
            let v = |i: usize, j: usize| val[j * nx + i];
            let c = [v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)];
            let x0 = grid_node(b, nc, i, j);
            let hi = grid_node(b, nc, i + 1, j + 1);
            let h = [hi[0] - x0[0], hi[1] - x0[1]];
            if !agree(&c) {
                // The boundary's own cells are traced, not checked.
                out.c.unproved_area += h[0] * h[1];
                continue;
            }
            // Beside the boundary nothing is claimed: a cell there the bound does not prove is
            // checked (see above). Away from it the cell is proved, or its quadtree goes as deep
            // as the budget allows.
            let centre = [x0[0] + h[0] / 2.0, x0[1] + h[1] / 2.0];
            let among = lists[j * nc[0] + i].as_deref();
            let Err(open) = proved_among(field, &c, x0, hi, among) else {
                out.c.certified += 1;
                continue;
            };
            let hint = field.binding_codes(&rect_corners(x0, hi)).into();
            let cell = (x0, h, c[0] >= 0.0, open.map(Rc::from), hint);
            if regions.boundary_distance(centre) <= beside {
                check.push((x0, h, c));
                beside_tree.push(cell);
            } else {
                away.push(cell);
            }
        }
    }
    // The checks beside the boundary: each cell's edge midpoints and centre.
    let mut qs: Vec<[f64; 2]> = Vec::with_capacity(5 * check.len());
    for (x0, s, _) in &check {
        let (hx, hy) = (s[0] / 2.0, s[1] / 2.0);
        qs.extend([
            [x0[0] + hx, x0[1]],
            [x0[0] + s[0], x0[1] + hy],
            [x0[0] + hx, x0[1] + s[1]],
            [x0[0], x0[1] + hy],
            [x0[0] + hx, x0[1] + hy],
        ]);
        out.c.unproved_area += s[0] * s[1];
    }
    let ms = field.values(&qs);
    if qs.iter().zip(&ms).any(|(q, m)| wrong(*q, *m)) {
        out.c.missed = true;
        return out.c;
    }
    // The quadtree away from the boundary, by the bound alone: a part of a cell whose corners
    // agree and that the bound proves of their side needs no margins (the regions there, away
    // from their boundary, are of that side too). Its budget: as many sub-cells as the grid has
    // cells, so that a slice where little can be proved (a box far larger than the robot,
    // dependent facets everywhere) costs at most a few bounds a cell more. A cell still not
    // proved at the floor has its corners and centre evaluated and compared with the regions,
    // is tried by the change bound, and is otherwise counted as unresolved; one left when the
    // budget runs out has its centre compared and is counted.
    let away = descend(field, away, nc[0] * nc[1], true);
    out.c.certified += away.certified;
    // Beside the boundary the same quadtree, with a budget of its own, looks for parts of a
    // cell proved of the other side (a horn or an island the trace did not reach, wider than a
    // few floor cells); what it cannot prove is left to the trace, as the cell was.
    let beside_tree = descend(field, beside_tree, nc[0] * nc[1], false);
    out.c.certified += beside_tree.certified;
    let mut floor = away.floor;
    let claimed = floor.len();
    floor.extend(beside_tree.floor);
    let mut qs: Vec<[f64; 2]> = Vec::with_capacity(5 * floor.len() + away.cut.len());
    for (x0, s) in &floor {
        qs.extend(rect_corners(*x0, [x0[0] + s[0], x0[1] + s[1]]));
        qs.push([x0[0] + s[0] / 2.0, x0[1] + s[1] / 2.0]);
    }
    // A cell the budget cut off has its centre alone compared, and is proved by the change
    // bound from there or counted as unresolved.
    let centres = qs.len();
    qs.extend(
        away.cut
            .iter()
            .map(|(x0, s)| [x0[0] + s[0] / 2.0, x0[1] + s[1] / 2.0]),
    );
    let ms = field.values(&qs);
    if qs.iter().zip(&ms).any(|(q, m)| wrong(*q, *m)) {
        out.c.missed = true;
        return out.c;
    }
    for (k, (x0, s)) in floor.iter().enumerate() {
        let v = [ms[5 * k], ms[5 * k + 1], ms[5 * k + 2], ms[5 * k + 3]];
        let hi = [x0[0] + s[0], x0[1] + s[1]];
        if agree(&v) && v.iter().all(|x| x.is_finite()) && fallback(field, &v, *x0, hi) {
            out.c.certified += 1;
        } else {
            let q = [x0[0] + s[0] / 2.0, x0[1] + s[1] / 2.0];
            out.unresolved(q, k < claimed, s);
        }
    }
    // A cut cell is still proved when its centre's margin exceeds the change bound over half
    // its diagonal (the margin keeps its sign over the cell; the sign is the regions', checked
    // above).
    for ((q, m), (_, s)) in qs[centres..].iter().zip(&ms[centres..]).zip(&away.cut) {
        if m.is_finite() && m.abs() > field.change_bound(*q, s[0].hypot(s[1]) / 2.0) {
            out.c.certified += 1;
        } else {
            out.unresolved(*q, true, s);
        }
    }
    out.c
}

/// A cell for [`descend`]: lower-left corner, size, the side to prove (inside), the facets
/// its parent left open (`None`: all) and those binding at its grid cell's corners (tried
/// first to prove it infeasible).
type Away = ([f64; 2], [f64; 2], bool, Open, Rc<[u32]>);

/// The quadtree by the bound alone, breadth first: each cell is cut into quarters, each proved
/// of its side (counted), proved of the other side (a feature inside the cell: returned, for
/// its nodes to show it), or cut again, down to [`CERTIFY_DEPTH`] levels or until `budget`
/// sub-cells have been bounded (a level that does not fit is cut in order as far as it goes).
/// The cells left then are returned too when `keep_floor`.
fn descend(field: &Field, mut cells: Vec<Away>, mut budget: usize, keep_floor: bool) -> Descent {
    let mut floor: Vec<([f64; 2], [f64; 2])> = Vec::new();
    let mut cut: Vec<([f64; 2], [f64; 2])> = Vec::new();
    let mut certified = 0;
    let mut depth = 1;
    while !cells.is_empty() {
        if depth > CERTIFY_DEPTH {
            if keep_floor {
                floor.extend(cells.iter().map(|(x0, s, ..)| (*x0, *s)));
            }
            break;
        }
        // As many cells as the budget allows are cut into quarters (in order), the rest left.
        let fit = (budget / 4).min(cells.len());
        if fit < cells.len() && keep_floor {
            cut.extend(cells[fit..].iter().map(|(x0, s, ..)| (*x0, *s)));
        }
        cells.truncate(fit);
        if cells.is_empty() {
            break;
        }
        budget -= 4 * cells.len();
        let mut next: Vec<Away> = Vec::with_capacity(2 * cells.len());
        for (x0, s, inside, among, hint) in &cells {
            let half = [s[0] / 2.0, s[1] / 2.0];
            for y0 in [
                *x0,
                [x0[0] + half[0], x0[1]],
                [x0[0] + half[0], x0[1] + half[1]],
                [x0[0], x0[1] + half[1]],
            ] {
                let hi = [y0[0] + half[0], y0[1] + half[1]];
                let goal = if *inside {
                    Goal::Open
                } else {
                    Goal::Outside { hint }
                };
                match field.polys.open_facets([y0, hi], among.as_deref(), goal) {
                    Some((open, negative)) => {
                        if (*inside && open.is_empty()) || (!*inside && negative) {
                            certified += 1;
                        } else if (*inside && negative) || (!*inside && open.is_empty()) {
                            floor.push((y0, half));
                        } else {
                            next.push((y0, half, *inside, Some(Rc::from(open)), hint.clone()));
                        }
                    }
                    None => next.push((y0, half, *inside, None, hint.clone())),
                }
            }
        }
        cells = next;
        depth += 1;
    }
    Descent {
        floor,
        cut,
        certified,
    }
}

/// What [`descend`] left: lower-left corners and sizes.
struct Descent {
    /// Cells at the floor, and cells proved of the other side.
    floor: Vec<([f64; 2], [f64; 2])>,
    /// Cells left when the budget ran out.
    cut: Vec<([f64; 2], [f64; 2])>,
    /// Sub-cells proved of their side.
    certified: usize,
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
    // `+ 0.0`: an empty sum is −0, and an empty slice's area is 0.
    let total = regions.iter().map(|r| r.area).sum::<f64>() + 0.0;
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
