//! Every numerical tolerance of the crate, in one place, each with the reason for its value.
//!
//! Units: "normalized" means the slice's coordinates, in which the analysed box is centred at
//! the origin with its larger half-side 1 (so it spans about 2); polynomials are compared after
//! scaling to unit largest coefficient unless a constant says otherwise. The tolerance a user
//! passes (metres) is separate: it bounds the distance between a traced polyline and its curve
//! (checked at each chord's midpoint after the step, except when the step is already at
//! [`MIN_STEP`], where a singular point is being crossed) and sets the vertex-merge radius.

// ---- Polynomials and Newton's method (normalized units: the slice box spans about 2) ----

/// An emitted vertex is accepted when its first-order distance to the curve, `|F|/|∇F|`, is at
/// most this (normalized units, where the box spans about 2): Newton converges to about 1e-15,
/// so this leaves room for rounding near nearly singular points.
pub const ON_CURVE: f64 = 1e-12;

/// A critical point where |F| (normalized to unit largest coefficient) is at most this is a node:
/// F vanishes there to rounding. A larger value is a saddle near the curve, where the two
/// branches of a hyperbola pass without crossing, and the tracer must follow the turn.
pub const NODE_VALUE: f64 = 1e-13;

/// Rounding of evaluating a cubic, in units of ε times the sum of its terms' magnitudes.
pub const ROUNDING: f64 = 16.0 * f64::EPSILON;

/// Newton's method stops when its step is below this relative to the size of the point: the
/// step is then rounding.
pub const NEWTON_STEP: f64 = 1e-16;

/// Projection stops when the first-order distance `|F|/|∇F|` is below this (normalized): far
/// below [`ON_CURVE`], it is rounding.
pub const NEWTON_RESIDUAL: f64 = 1e-17;

/// A critical point whose Hessian determinant is below this fraction of the Hessian's squared
/// size is degenerate (a repeated factor or a cusp), and Newton's method on ∇F is not used there.
pub const CRITICAL_HESSIAN: f64 = 1e-10;

/// A leading coefficient below this fraction of the largest is rounding: the degree drops.
pub const LEADING_ZERO: f64 = 1e-14;

/// Roots (and edge parameters) closer than this, relative to their size, are one root: real
/// roots found by bracketing are accurate to a few ulps.
pub const ROOT_DUPLICATE: f64 = 1e-14;

/// A coefficient below this fraction of a polynomial's largest is zero (rounding of its
/// interpolation is about 1e-15).
pub const COEFF_ZERO: f64 = 1e-13;

/// Absolute slack (normalized) added where a distance is compared with a multiple of the
/// tolerance, so that a point exactly at the limit is not decided by rounding.
pub const SLACK: f64 = 1e-12;

// ---- Tracing one curve (normalized units) ----

/// A step is refused when the tangent turns by more than acos(0.8) ≈ 37°: a sign that the corrector
/// landed on another branch or the step straddles a singular point.
pub const MAX_TURN_COS: f64 = 0.8;

/// A point whose gradient is below this fraction of the branch's recent gradient is near a
/// singular point (a node or a cusp).
pub const NEAR_SINGULAR: f64 = 0.05;

/// Per-step decay of the branch's reference gradient, so that slow legitimate changes of |∇F|
/// along a long branch never look singular.
pub const GRAD_DECAY: f64 = 0.8;

/// Turn (radians) and corrector move (fraction of the step) allowed beyond what the curvature
/// explains: rounding and the change of curvature along one step.
pub const TURN_SLACK: f64 = 0.05;

/// Largest step, as a fraction of the box's larger side: keeps straight and gently curved branches
/// finely enough sampled for drawing and for finding intersections by segment tests.
pub const MAX_STEP_FRACTION: f64 = 1.0 / 32.0;

/// Smallest step, normalized units, before the tracer tries to step over a singular point.
pub const MIN_STEP: f64 = 1e-9;

/// A polynomial normalized to unit largest coefficient whose restriction to a box edge has all
/// coefficients below this contains the edge (rounding leaves about 1e-16).
pub const EDGE_ZERO: f64 = 1e-13;

/// A point this close (normalized) to a box edge is on it: rounding of exact edge crossings.
pub const BOUNDARY_EPS: f64 = 1e-13;

/// Seeds where |∇F| (F normalized to unit largest coefficient) is below this are singular
/// points or lie on a repeated factor; a repeated factor never changes the minor's sign, so it
/// bounds nothing, and crossings are traced from regular seeds.
pub const SINGULAR_GRAD: f64 = 1e-9;

/// A continuation run that stops short (no step accepted) having seen |∇F| (F normalized to
/// unit largest coefficient, normalized coordinates) below this at every point is on a
/// repeated factor split by rounding: F = L·g² + ε has zero sets 2·sqrt(|ε/L|) apart with
/// |∇F| ≈ 2·sqrt(|εL|) on them (about 3e-8 for ε of 1e-15), which the tracer follows until the
/// two meet in the noise. Such a run bounds no sign change wider than
/// |∇F|/|L| ≈ 1e-6 (normalized; the slice tolerance is 1e-4 of the diagonal by default), so it
/// is dropped instead of being kept with a free end. A simple branch that is traced cleanly
/// never has its whole length this flat, and one whose run ends elsewhere is kept as traced.
pub const MULTIPLE_GRAD: f64 = 1e-6;

/// Chord parameters below this are the chord's own start: an edge seed leaving inward, not an exit.
pub const EXIT_T_MIN: f64 = 1e-9;

/// A node of a curve found within this (normalized) of a box side lies on the side: nodes are
/// placed by Newton's method to about 1e-15, and a side through a node is a factor's zero set.
pub const NODE_ON_SIDE: f64 = 1e-9;

/// The step over a singular point is at least this many [`MIN_STEP`]s, so that it leaves the
/// node's neighbourhood where the gradient is rounding.
pub const STEP_OVER_MIN: f64 = 1e3;

/// The resultant used for interior seeds vanishes identically when all its sampled values are
/// below this fraction of their magnitude bound; then u and v swap roles.
pub const RESULTANT_ZERO: f64 = 1e-11;

/// A candidate horizontal-tangent point is kept when the polynomial there is below this fraction
/// of its largest coefficient; each is then projected onto the curve and checked exactly.
pub const TANGENT_CANDIDATE: f64 = 1e-6;

/// Interior seeds are projected onto the curve within this fraction of the box size.
pub const SEED_REACH: f64 = 1e-3;

/// An edge seed whose tangent is within this (cosine) of the edge runs along it and gives no
/// inward direction; such a branch is seeded from its other crossings.
pub const TANGENT_ALONG_EDGE: f64 = 1e-9;

/// A regular step is refused when the corrector moves the predicted point by more than this
/// fraction of the step beyond what the curvature explains (a sign of a jump to another branch).
pub const CORRECTOR_MOVE: f64 = 0.5;

/// The same bound for the jumps across a singular point, stricter because the tangent there
/// is the regular one carried across.
pub const JUMP_CORRECTOR_MOVE: f64 = 0.35;

/// Near a collapsing gradient, a node is searched within this many regular steps.
pub const NODE_SEARCH_STEPS: f64 = 4.0;

/// Steps tried, in regular steps, to cross a node along the tangent (the first that lands
/// on a regular point is taken).
pub const NODE_CROSSING_STEPS: [f64; 4] = [1.0, 2.0, 4.0, 8.0];

/// The node is kept as a vertex when it lies within this fraction of the step from the chord.
pub const NODE_ON_CHORD: f64 = 0.25;

/// Last resort when no step is accepted down to [`MIN_STEP`]: steps along the tangent, in
/// multiples of the curvature step, tried in order.
pub const STEP_OVER_STEPS: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];

// ---- The arrangement of curves (normalized units) ----

/// Two curves cross transversally when the sine of the angle between their gradients exceeds
/// this; below it the pair's Newton system is too ill-conditioned to place the point exactly.
pub const TRANSVERSAL: f64 = 1e-7;

/// Two points closer than this (normalized units) are one vertex: far below the tolerance, and
/// above the spread of the pairwise intersections at a multiple point where curves cross at small
/// angles (there the pairwise points scatter along the common tangent by rounding/sin(angle),
/// about 1e-9, while staying within 1e-15 of each curve across it).
pub const MERGE_EPS: f64 = 1e-8;

/// Vertices closer than this fraction of the tolerance are one vertex (with [`MERGE_EPS`] as
/// the floor): see `assemble`.
pub const MERGE_FRACTION: f64 = 0.05;

/// A minor whose first-order distance to a point is below this (normalized) vanishes there.
pub const ON_EPS: f64 = 1e-9;

/// A minor with a branch on another minor's curve (a shared factor, or nearly coincident
/// cables) counts as vanishing on an arc of that curve when it stays within this fraction of the
/// tolerance of the whole arc: nearly coincident curves (cables whose anchors are 1e-9 apart)
/// are one curve for classification, as the sliver between them is far below the tolerance and
/// their signs there are rounding.
pub const ALIAS_FRACTION: f64 = 1e-2;

/// A traced branch that stays within this fraction of the tolerance of a lower minor's curve
/// along its whole length is that curve (one curve with two labels): the sliver between them is
/// below what the tolerance resolves, and tracing both would make their chords cross each other
/// at random (slices a hair off a plane where minors coincide: anchors shared in pairs, every
/// anchor in the plane). Where a curve runs along another only for part of a branch, each arc is
/// cut at the other's crossings within this fraction of the tolerance, so that the two share
/// their vertices there (anchors 1e-9 apart: ten minors through three cables nearly share a
/// line, and crossed each other at random along it).
pub const COINCIDE_FRACTION: f64 = 1e-2;

/// Near a plane where a minor vanishes identically (its coefficients a fraction r of its Hadamard
/// bound, r below the tolerance's fraction of the box), the curves are traced with tolerance
/// `NEAR_DEGENERATE_REFINE · r` of the box: curves that coincide on that plane are about r apart
/// here (they separate linearly with the distance), and must be told apart for the sub-robots'
/// regions between them to come out (measured: a random CAROCA-style frame 1e-6 off its anchor
/// plane loses a 0.015 m² region at 1e-5 of the box and is exact at 5e-8).
pub const NEAR_DEGENERATE_REFINE: f64 = 1.0;

/// A slice that fails its self-check is traced again with the trace tolerance times each of
/// these in turn (no finer than [`NEAR_DEGENERATE_FLOOR`] of the box), and the first retrace
/// that passes every check is the answer. Curves a hair apart (anchors nearly shared, 1e-6 of
/// the box) are told apart only by a finer trace: a planar design of the degenerate long run
/// lost its whole workspace at the requested 1e-5 of the box and is exact at 1e-7. Tracing
/// finer everywhere up front did worse (designs exact at 1e-5 contradicted themselves at the
/// floor), so it is done only where the checks ask for it. The last entry (0) is the floor
/// itself: anchors 1e-8 of the box apart make curves about that far apart, which a trace at a
/// thousandth of 2e-5 of the box (2e-8) still merges and one at the floor tells apart (a
/// 9-cable design of the mesh long run, `tests/data/slice-curves-at-the-floor.toml`).
pub const RETRACE: [f64; 4] = [0.1, 0.01, 0.001, 0.0];

/// The finest trace tolerance [`NEAR_DEGENERATE_REFINE`] goes to, as a fraction of the box:
/// closer to the degenerate plane than this the curves are not told apart, and a slice that
/// cannot be had is refused by the self-check rather than shipped.
pub const NEAR_DEGENERATE_FLOOR: f64 = 1e-8;

/// A slice closer than [`NEAR_DEGENERATE_FLOOR`] to a degenerate plane is taken in that plane
/// only when it agrees with the slice this fraction of the box off it (a hundred floors, where
/// the curves are told apart): then the workspace is continuous through the plane.
pub const NEAR_DEGENERATE_PROBE: f64 = 1e-6;

/// A minor whose coefficients are below this fraction of its Hadamard bound is rounding (the
/// interpolation's error is about 1e-15 of it): such a plane is taken to be the degenerate one.
pub const ROUNDING_RELATIVE: f64 = 1e-14;

/// Closure margins (and structure-matrix condition numbers) below this are beyond what the
/// closure LP resolves reliably: its solver tolerance is about 1e-8, and a hundredfold that is
/// left to rounding. The self-check then trusts the exact minors' hyperplane test instead.
pub const LP_RESOLUTION: f64 = 1e-6;

/// A vertex this close (normalized) to a side of the box lies on it: branch ends and crossings
/// on a side are computed on it to rounding.
pub const ON_BOX: f64 = 1e-12;

/// A minor (normalized to unit largest coefficient) whose value at a box side's midpoint is at
/// most this is taken to vanish on the side (its line is a factor left in by rounding): a
/// hundredfold the rounding of evaluating a unit cubic on the unit box.
pub const BOX_ROUNDING: f64 = 1e-13;

/// A branch end that stopped off the box at no other vertex (a continuation that ended at a
/// singular point it could not cross) joins the nearest vertex within this many tolerances; such
/// joins are counted in the slice's stats and are zero on a clean run.
pub const JOIN_REACH: f64 = 10.0;

/// Consecutive polyline points closer than this (normalized) are one point: exact crossings
/// and branch points coincide to about 1e-15, so this only removes rounding duplicates.
pub const POINT_DUPLICATE: f64 = 1e-13;

/// Arcs shorter than this (normalized) are rounding debris between vertices that did not merge,
/// and are dropped; ten times [`POINT_DUPLICATE`], far below any tolerance (at least 1e-12 of
/// the box, see [`MIN_TOLERANCE_FRACTION`]).
pub const ARC_MIN_LENGTH: f64 = 1e-12;

/// Newton's method on a pair `F = G = 0` stops when its Jacobian's determinant is below this
/// fraction of the product of the gradients' norms (the curves are parallel to rounding).
pub const PAIR_JACOBIAN: f64 = 1e-14;

/// Segment parameters within this of [0, 1] count as inside the segment when two polylines are
/// intersected; the crossing is then refined on the curves themselves.
pub const SEGMENT_PARAM_SLACK: f64 = 1e-9;

/// Turning angles (radians) below this are a straight continuation, not a turn, when loops are
/// chained at a vertex.
pub const ANGLE_ZERO: f64 = 1e-12;

/// A refined crossing of two curves must lie within this many tracing tolerances of both
/// branches' polylines that found it (every chord is within the tolerance of its curve, and a
/// step over a singular point keeps the point as a vertex). Newton's method on the pair can
/// leap from a near-tangency to another crossing of the same two curves on another branch (a
/// degenerate 9-cable robot: 0.0069 m, 250 tolerances away, at a point where 40 minors meet),
/// which split the branch there and put a spike into the workspace's boundary.
pub const HIT_ON_BRANCH: f64 = 4.0;

/// Loops of smaller area (normalized) are rounding debris and are dropped.
pub const LOOP_AREA_ZERO: f64 = 1e-14;

// ---- The slice request and its self-check ----

/// Default tolerance, as a fraction of the box diagonal: 1e-5 gives curves indistinguishable from
/// exact at any printable size (1e-5 of a 20 cm figure is 2 µm) at about a millisecond a slice.
pub const DEFAULT_TOLERANCE_FRACTION: f64 = 1e-5;

/// Smallest tolerance accepted, as a fraction of the box diagonal: below it the polyline would
/// need more vertices than double precision can place distinctly along a curve.
pub const MIN_TOLERANCE_FRACTION: f64 = 1e-12;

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

/// A box side is a factor of a minor only when the minor's restriction to it is below this
/// fraction of the minor's largest coefficient (as well as below its rounding): a minor only a
/// few times its rounding everywhere (a plane a hair off a degenerate one, anchors 1e-8 apart)
/// is below the rounding on every side, and dividing out a side it does not contain would
/// trace another curve. 1e-6 puts the curve within about 1e-6 of the box (normalized) of the
/// side, far below any tolerance; a side that is a factor to rounding in a faint minor is still
/// found by the [`SIDE_SNAP`] test.
pub const SIDE_FACTOR_RELATIVE: f64 = 1e-6;

/// A minor whose curve lies within this many tolerances of a box side along all of it has the
/// side divided out (see `strip_box_sides`): the sliver between the curve and the side can
/// neither be drawn nor be resolved reliably from the minors' signs.
pub const SIDE_SNAP: f64 = 1e-3;

/// Sample points where some minor is below this fraction of its Hadamard bound are skipped: the
/// direct determinant's sign is rounding there (about 1e-15 of the bound).
pub const CHECK_SKIP: f64 = 1e-13;

/// A boundary vertex farther than this from the curve it names (first-order distance, as a
/// fraction of the analysis box's half side) is an error: a hundredfold the rounding seen at
/// nearly singular points, far below any tolerance.
pub const CHECK_ON_CURVE: f64 = 1e-8;

/// Orientation tests of the self-crossing sweep treat a cross product below this fraction of the
/// squared box size as zero (collinear to rounding).
pub const ORIENT_ZERO: f64 = 1e-13;

/// Area comparisons of the self-check allow this fraction of the box area beyond the chords'
/// curvature correction (rounding of the shoelace sums).
pub const AREA_SLACK: f64 = 1e-12;

/// A reported curve's degree counts coefficients above this fraction of its largest.
pub const DEGREE_ZERO: f64 = 1e-9;

// ---- Minors ----

/// Two points closer than this fraction of the geometry's size are "nearly shared": the moment
/// point is put at one of them.
pub const NEARLY_SHARED: f64 = 1e-3;

// ---- Closure tests (dimensionless: the structure matrix's rows are scaled to unit size) ----

/// Singular values below this fraction of the largest count as zero when computing rank.
/// Structure matrices have entries of order one, so 1e-10 sits far above rounding (1e-16) and
/// far below any physically meaningful singular value.
pub const RANK_TOL: f64 = 1e-10;

/// Closure margins at or below this count as "not closed": the LP solver's own accuracy is about
/// 1e-8, so smaller margins cannot be told from zero.
pub const MARGIN_TOL: f64 = 1e-8;

/// Least residuals below this count as "balanced" (the solver's accuracy is about 1e-8).
pub const RESIDUAL_TOL: f64 = 1e-6;

/// Ridge added to the least-residual tension QP (in the matrix's unit-free scaling) so that
/// its solution is unique; far below the residual tolerance.
pub const TENSION_RIDGE: f64 = 1e-12;

// ---- Verification ----

/// Disagreements closer than this many tolerances to the traced boundary are accepted: the
/// polyline may lie up to one tolerance from the curve, and the LP's own accuracy adds a little.
pub const ACCEPT_TOLERANCES: f64 = 2.0;

// ---- The sampled methods (grid and rays), for comparison

/// Marching-squares segment ends closer than this (metres) are joined into one contour: they are
/// computed identically from the same grid edge, so only rounding separates them.
pub const CONTOUR_JOIN: f64 = 1e-9;

/// Ray cut parameters closer than this are one cut.
pub const RAY_CUT_DUPLICATE: f64 = 1e-15;

/// Points within this fraction of the box diagonal of the box's sides are left out of the
/// boundary error of a sampled method (the box clips both boundaries there).
pub const BOUNDARY_ERROR_MARGIN: f64 = 1e-9;
