//! The constant-orientation workspace in 3-D as a closed, oriented triangle mesh that CAD can
//! trust: every vertex on its surfaces, every triangle inside one cell of a conforming
//! partition, no feature the tolerance can see missed, no two triangles crossing.
//!
//! **Method**, in the order of the modules (each a stage with its own tests):
//! 1. `surfaces`: every minor, recovered as a trivariate cubic over the box, is split into its
//!    linear factors and the rest, and equal factors of different minors merged (a plane
//!    through several effective anchors divides many minors), as are planes within
//!    [`PLANE_MERGE_FRACTION`] of the tolerance of each other over the box (anchors a hair
//!    apart); membership (some sub-robot's Cramer null vector of one strict sign) is a function
//!    of these surfaces' signs.
//! 2. `bernstein`: each surface's Bernstein coefficients on any simplex, from its polar form,
//!    with a rounding bound: coefficients of one strict sign prove the surface has no zero there.
//! 3. `partition`: the box as the Kuhn split of a coarse grid, refined by Maubach bisection
//!    (conforming: neighbours share whole faces).
//! 4. `certify`: per tetrahedron, the surfaces certified of one sign and membership tabulated
//!    over the sign patterns of the others: a tetrahedron is **uniform only when every pattern
//!    agrees**, so a feature thinner than a cell (CoGiRo's 0.1 m slab) cannot be skipped.
//! 5. `crossings`: on each edge, the exact points where membership switches (roots of the
//!    undecided cubics, membership between them).
//! 6. `traces`: on each face, the boundary from one crossing to the other, turning at a crease
//!    point (Newton's method on two surfaces in the face's plane) strictly inside the face;
//!    where two sectors of the workspace touch at a point of the face (a curve where all the
//!    minors of a sub-robot of `n + 1` cables vanish), each sector's arc turns at a gap point
//!    a fraction of the tolerance inside its own sector, so the two stay apart.
//! 7. `cells`: per tetrahedron, the traces' polygon on its boundary, fanned from a point
//!    strictly inside it (a point of the crease for two patches, the corner for three or more:
//!    where four cables' columns have rank three, six minors vanish in one isolated point);
//!    where two cones of the workspace touch at such a corner, the second cone's fan starts a
//!    quarter of the tolerance inside it, on no surface.
//! 8. `driver`: what the rules cannot place, or places farther from the surfaces than the
//!    tolerance (a Bernstein bound on each surface's flatness), is bisected, down to a floor; a
//!    node that a crossing comes too close to is moved away from the surface within its star.
//! 9. `assemble`: the triangles, and the box faces clipped to the workspace (ear clipping).
//! 10. `collapse`: clusters of vertices closer than `WELD_FRACTION` of the diagonal welded,
//!     edges shorter than [`MIN_EDGE_FRACTION`] collapsed and caps flipped (or, where the
//!     flip's edge is there already, the cap's end with only three triangles removed), each
//!     change kept only if it keeps the mesh manifold and crossing-free (exact predicates);
//!     pairs of vertices still closer than `SEPARATE_FRACTION` (two sheets a hair apart, where
//!     a weld would pinch the surface into two fans at one vertex) slid apart along their own
//!     surfaces, and the apex of a cap still lower than that slid off its edge; components
//!     smaller than the tolerance dropped.
//! 11. `check`: the second line (below); the STL/JSON writers are in `io`.
//!
//! Beside them, `geom` (vectors and exact predicates) and `boxes` (a bounding-volume hierarchy
//! of triangle boxes, which the sliver removal and the crossing check query: it follows the
//! mesh's grading, where a uniform grid put thousands of triangles in one bucket along kntu8's
//! singular line).
//!
//! The whole construction runs in box units (the box's half-side is 1) on the robot's geometry
//! rounded to [`UNIT_QUANTUM`], so the same robot in millimetres gives the same triangles,
//! scaled.
//!
//! **Guaranteed by construction** (before the sliver removal, which keeps what it changes
//! crossing-free by exact tests and moves a vertex only by a weld, within `WELD_FRACTION`, or
//! along its own surface, within four times `SEPARATE_FRACTION` of the diagonal): every vertex lies in the closed
//! tetrahedron that made it and every triangle inside one tetrahedron; inside a tetrahedron the fan from an interior
//! point over a simple polygon on its boundary is embedded; so no two triangles cross. Each
//! face's trace is computed once for both its tetrahedra, so the mesh is closed. A cell is
//! uniform only when proved so. Every triangle on a surface is within the tolerance of it to
//! first order (its surface's Bernstein net is within the tolerance of flat in the cell, scaled
//! by a certified lower bound of the gradient). Edge crossings and crease and corner points lie
//! on their surfaces to rounding.
//!
//! **Checked on every run** ([`check_mesh`] and the cuts; a failure is
//! [`MeshError::Inconsistent`], exit 3, and no file): closed, manifold and oriented (parry's
//! half-edge topology and our own fans), no triangle without area, no two triangles crossing
//! (exact orientation predicates on the f64 vertices, every pair whose boxes meet), every vertex
//! on the minors it is labelled with, every vertex distinct and every triangle with an area in
//! f32 (the binary STL), and the mesh cut at [`CUT_HEIGHTS`] heights or more (and just above every
//! effective anchor's height in the box) agreeing with the exact slice there: the areas within
//! the tolerance times the slice's perimeter (scaled by how steeply the surface crosses the
//! plane) and the same number of regions.
//!
//! **Refused** (bad input, exit 2, no file): a workspace thinner than the tolerance, before
//! any cell is made (more than [`THIN_SHARE`] of the exact cut slices' area in regions
//! narrower than the tolerance; the error names a tolerance that resolves them), the same after
//! meshing when more than [`THIN_SHARE`] of the mesh's volume lies in pieces (connected
//! components, the specks included) narrower than the tolerance (2·volume/area): a workspace
//! between the cut heights, and a partition that grows past [`MAX_TETRAHEDRA`].
//!
//! **Not guaranteed**: where the cell rules fail down to the floor (a point where many minors
//! vanish, such as an effective anchor inside the box), the floor's fallback triangulates what
//! the crossings give (counted, `fallback_cells`; such a cell is smaller than the tolerance, so
//! the mesh stays within it; the fan of such a cell is not proved embedded: a cell whose pieces
//! cross is refined below the floor, two more halvings, and the check refuses what is left); a
//! crossing next to a node whose moves are used up makes a short
//! edge (reported as `min_edge` and `min_angle_deg`) that the sliver removal may not be allowed
//! to collapse nor to slide apart (a vertex on a crease or a box face does not slide), and
//! then the check refuses the mesh. A workspace a few tolerances across is meshed within the
//! tolerance, and its volume is off by up to the tolerance times its surface (the long run of
//! `tests/mesh.rs` at 1e-3 of the diagonal, `MESH_CASES=100`: 29 of 158 meshed designs more than
//! 0.2 % off, at most 1.72 %; those and 7 more, again at the default tolerance: at most 0.24 %,
//! 5 of them refused past [`MAX_TETRAHEDRA`]); a shell thinner than the tolerance around a cavity is not measured
//! as thin (a cavity's wall is left out). A gap point lies on no surface: the triangles at it
//! are measured against the tolerance, not bounded. Speed: the floor is the tolerance, and
//! along singular curves (an anchor plane, near-coincident anchors, the curves where five
//! cables' columns are dependent) many cells reach it: kntu8 at the default tolerance takes
//! about 0.7 s, not the 0.3 s wanted; the 220 designs of the `MESH_CASES=100` long run at 1e-3 of
//! the diagonal take up to 257 s (median 1.7 s), and one of them needs more than
//! [`MAX_TETRAHEDRA`] (a cubic minor within 1e-8 of a plane that divides other minors: planes are
//! merged with planes only); a generic 10-cable robot at the default tolerance 11.8 s and
//! 268 MB (`tests/data/mesh-random10-close-vertices.toml`).

use crate::error::short;
use crate::kinematics::{effective_orientation, Frame};
use crate::minors::{BoxPolys, MinorSet, MinorsError};
use crate::poly::{cross, dot, norm, sub};
use crate::robot::{Robot, RobotKind};
use crate::slice::SliceError;
use crate::tolerance::HULL_MARGIN;
use std::time::Instant;

/// What to do about a workspace thinner than the tolerance: mesh at `needed` (rounded down to
/// two digits, so that the advice is enough), or slice it when that is finer than `finest`.
fn thin_advice(needed: f64, finest: f64) -> String {
    let e = needed.log10().floor() - 1.0;
    let down = (needed / 10f64.powf(e)).floor() * 10f64.powf(e);
    if down >= finest {
        format!("mesh at --tolerance {} or finer", short3(down))
    } else {
        format!(
            "that is finer than the finest tolerance accepted for this box ({} m): slices show it",
            short3(finest)
        )
    }
}

/// A computed limit in a message: three significant digits (`1.41e-3`), not seventeen.
fn short3(x: f64) -> String {
    short(format!("{x:.2e}").parse().unwrap_or(x))
}

mod assemble;
mod bernstein;
mod boxes;
mod cells;
mod certify;
mod check;
mod collapse;
mod crossings;
mod driver;
mod geom;
mod mesher;
mod partition;
mod surfaces;
mod traces;

pub use check::{check_mesh, MIN_SEPARATION_FRACTION};
pub use collapse::MIN_EDGE_FRACTION;
pub use driver::MAX_TETRAHEDRA;

/// The default tolerance, as a fraction of the box diagonal.
pub const DEFAULT_MESH_TOLERANCE_FRACTION: f64 = 1e-4;
/// Finest accepted tolerance, as a fraction of the box diagonal: twice the sliver removal's
/// length ([`MIN_EDGE_FRACTION`]; it moves the surface by less than that, and the deviation is
/// measured after it).
pub const MIN_MESH_TOLERANCE_FRACTION: f64 = 2e-5;
/// The thinnest accepted side of the box, as a fraction of its diagonal: a thinner box has
/// box-face triangles lower than the sliver removal keeps ([`MIN_EDGE_FRACTION`]) at any
/// useful size.
pub const MIN_BOX_SIDE_FRACTION: f64 = 1e-3;
/// Coarsest accepted tolerance, as a fraction of the box diagonal.
pub const MAX_MESH_TOLERANCE_FRACTION: f64 = 1e-2;
/// Cells of the initial grid along the box's longest axis (the others in proportion): coarse,
/// since certification prunes what needs no refinement and refinement goes where it is needed.
pub const INITIAL_CELLS: usize = 4;
/// Two planes whose zero sets lie within this fraction of the tolerance of each other over the
/// whole box are one surface (see `surfaces`): the partition cannot tell them apart above its
/// floor (the tolerance), and every tetrahedron along them refined down to it (a point mass on
/// four anchors, two of them 1e-8 apart: a flat tetrahedron of a workspace between two planes
/// a hair apart took more than [`MAX_TETRAHEDRA`] and was refused). The sliver between them,
/// narrower than this, is dropped.
pub const PLANE_MERGE_FRACTION: f64 = 1e-2;
/// The floor: a tetrahedron whose longest edge is at most this fraction of the tolerance is
/// not bisected (what the cell rules cannot place there is within the tolerance anyway).
pub const FLOOR_FRACTION: f64 = 1.0;
/// Heights (evenly spaced) at which every mesh is cut and compared with the exact slice, besides
/// the effective anchors' heights.
pub const CUT_HEIGHTS: usize = 8;
/// A mesh is refused (`ThinnerThanTolerance`) when more than this share of the area of the
/// exact slices at the `CUT_HEIGHTS` heights lies in regions narrower than the tolerance
/// (2·area/perimeter). Of 40 random 7–9-cable robots at 1e-3 of the diagonal, two have all of
/// their area in such regions (slivers 0.1 mm wide at a 1.7 mm tolerance, whose meshes kept
/// 69 % of the volume) and the others at most 0.3 %: a thin part below this share costs the
/// volume at most about this share.
pub const THIN_SHARE: f64 = 0.02;
/// A vertex is accepted on a minor when `|Δ|/‖∇Δ‖` is at most this fraction of the box
/// diagonal: edge roots and Newton's method give about 1e-15.
pub const MESH_ON_SURFACE: f64 = 1e-10;
/// An effective anchor this close (fraction of the hull's size) to a default box face lies on it.
const ANCHOR_ON_FACE: f64 = 1e-9;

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
    /// The box is too thin on an axis for a solid mesh.
    #[error("the box is {} m thick on {axis}, below {MIN_BOX_SIDE_FRACTION} of its diagonal ({} m): too thin for a solid mesh; a slice shows it", short(*extent), short3(*min))]
    ThinBounds {
        /// The axis name.
        axis: &'static str,
        /// The box's extent on that axis.
        extent: f64,
        /// The thinnest accepted extent.
        min: f64,
    },
    /// A face of the requested box passes through an effective anchor.
    #[error("the box face {axis} = {} passes within the tolerance ({} m) of the effective anchor ({}, {}, {}): every minor vanishes there, and the mesher does not place a box face through that point; move the face by more than the tolerance", short(*face), short3(*tolerance), short(anchor[0]), short(anchor[1]), short(anchor[2]))]
    AnchorOnBoxFace {
        /// The axis name.
        axis: &'static str,
        /// The face's coordinate.
        face: f64,
        /// The effective anchor.
        anchor: [f64; 3],
        /// The tolerance.
        tolerance: f64,
    },
    /// The workspace is thinner than the tolerance: the exact slices at the cut heights hold
    /// more than [`THIN_SHARE`] of their area in regions narrower than it.
    #[error("the workspace is thinner than the tolerance ({} m): {:.0} % of its cross-sections' area lies in regions narrower than that (2·area/perimeter, down to {} m), and a mesh within the tolerance of them can miss most of their volume; {}", short3(*tolerance), 100.0 * share, short3(*narrowest), thin_advice(*needed, *finest))]
    ThinnerThanTolerance {
        /// The tolerance asked for, metres.
        tolerance: f64,
        /// The share of the cross-sections' area in regions narrower than the tolerance.
        share: f64,
        /// The narrowest region's width, metres.
        narrowest: f64,
        /// The coarsest tolerance that leaves at most [`THIN_SHARE`] narrower than itself.
        needed: f64,
        /// The finest tolerance accepted for this box.
        finest: f64,
    },
    /// The mesh is thinner than the tolerance where the cut slices did not look: more than
    /// [`THIN_SHARE`] of its volume lies in pieces (connected components) narrower than it.
    #[error("the workspace is thinner than the tolerance ({} m): {:.0} % of the meshed volume lies in pieces narrower than that (2·volume/area, down to {} m) between the heights where the cross-sections are tested, and a mesh within the tolerance of them can miss most of their volume; {}", short3(*tolerance), 100.0 * share, short3(*narrowest), thin_advice(*needed, *finest))]
    ThinPieces {
        /// The tolerance asked for, metres.
        tolerance: f64,
        /// The share of the meshed volume in pieces narrower than the tolerance.
        share: f64,
        /// The narrowest piece's width, metres.
        narrowest: f64,
        /// The tolerance advised: half the coarsest that leaves at most [`THIN_SHARE`] of the
        /// volume in pieces narrower than itself (by the widths measured on this mesh, which
        /// the refused mesh's own error blurs).
        needed: f64,
        /// The finest tolerance accepted for this box.
        finest: f64,
    },
    /// The partition grew past [`MAX_TETRAHEDRA`].
    #[error("the mesh needs more than {} tetrahedra at the tolerance {} m: parts of the workspace finer than the tolerance refine down to it; mesh at a coarser --tolerance or in a smaller --bounds (slices show the workspace at any tolerance)", limit, short3(*tolerance))]
    TooManyTetrahedra {
        /// The limit, [`MAX_TETRAHEDRA`].
        limit: usize,
        /// Tetrahedra made when it stopped.
        made: usize,
        /// The tolerance, metres.
        tolerance: f64,
    },
    /// The tolerance is outside the accepted range.
    #[error("tolerance {} m is outside [{}, {}] m for this box", short(*tolerance), short3(*min), short3(*max))]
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
    /// An exact slice that the mesh's cuts are checked against failed.
    #[error("the exact slice at z = {height} m that the mesh's cuts are checked against fails")]
    CutSlice {
        /// The slice's height, metres.
        height: f64,
        /// Why it failed.
        #[source]
        source: Box<SliceError>,
    },
    /// The mesh failed its own checks.
    #[error("internal inconsistency: {0}; this is a bug in cdpr-boundary, please report it with the robot file and the request")]
    Inconsistent(MeshInconsistency),
}

/// A point as the check's messages print it, to the micrometre.
fn point_mm(p: &[f64; 3]) -> String {
    format!("({:.6}, {:.6}, {:.6}) m", p[0], p[1], p[2])
}

/// A point as the f32 check prints it, to the nanometre.
fn point_nm(p: &[f64; 3]) -> String {
    format!("({:.9}, {:.9}, {:.9}) m", p[0], p[1], p[2])
}

/// What the mesh's own checks ([`check_mesh`], the assembly and the cuts) found wrong: the first
/// violation, with where it is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshInconsistency {
    /// A triangle repeats a vertex or has no area.
    #[error("triangle {index} at {} on {label:?} is degenerate (no area)", point_mm(.at))]
    DegenerateTriangle {
        /// The triangle.
        index: usize,
        /// Its first vertex.
        at: [f64; 3],
        /// Its patch.
        label: PatchLabel,
    },
    /// Two vertices closer than [`MIN_SEPARATION_FRACTION`] of the box diagonal.
    #[error("two vertices are {separation:e} m apart, below {:e} of the box diagonal: an STL reader could merge them", MIN_SEPARATION_FRACTION)]
    VerticesTooClose {
        /// Their distance, metres.
        separation: f64,
    },
    /// Two triangles cross.
    #[error("triangles {first} ({first_label:?}) and {second} ({second_label:?}) cross near {}", point_mm(.near))]
    Crossing {
        /// One triangle.
        first: usize,
        /// Its patch.
        first_label: PatchLabel,
        /// The other.
        second: usize,
        /// Its patch.
        second_label: PatchLabel,
        /// The first triangle's first vertex.
        near: [f64; 3],
    },
    /// The enclosed volume is not positive.
    #[error("the mesh encloses a volume of {volume:e} m³: not oriented outward")]
    NotOutward {
        /// The volume, m³.
        volume: f64,
    },
    /// Two vertices round to one f32 point.
    #[error("vertices {} and {} round to the same f32 point: the STL would not be closed", point_nm(.first), point_nm(.second))]
    SameInF32 {
        /// One vertex.
        first: [f64; 3],
        /// The other.
        second: [f64; 3],
    },
    /// A triangle loses its area in f32.
    #[error("triangle {index} on {label:?} has no area once rounded to f32")]
    NoAreaInF32 {
        /// The triangle.
        index: usize,
        /// Its patch.
        label: PatchLabel,
    },
    /// parry's triangle mesh refuses the triangles.
    #[error("parry refuses the mesh: {0}")]
    Parry(parry3d_f64::shape::TriMeshBuilderError),
    /// An edge is used twice in one direction.
    #[error("edge {edge:?} at {} is used twice in the same direction (triangles {} on {:?} and {} on {:?}): not manifold or not oriented", point_mm(.at), .triangles[0], .labels[0], .triangles[1], .labels[1])]
    SameDirection {
        /// The edge's vertices.
        edge: (u32, u32),
        /// Its first vertex.
        at: [f64; 3],
        /// The two triangles.
        triangles: [u32; 2],
        /// Their patches.
        labels: [PatchLabel; 2],
    },
    /// parry's topology check fails otherwise.
    #[error("parry's topology check fails: {0}")]
    Topology(parry3d_f64::shape::TopologyError),
    /// parry computed no topology.
    #[error("parry computed no topology")]
    NoTopology,
    /// A half-edge without its twin.
    #[error("edge ({from}, {to}) at {} has no twin: the mesh has a hole", point_mm(.at))]
    NoTwin {
        /// Its first vertex.
        from: u32,
        /// Its second.
        to: u32,
        /// Where the first is.
        at: [f64; 3],
    },
    /// A vertex whose triangles make more than one fan.
    #[error("vertex {vertex} at {} is shared by separate fans of triangles: not manifold", point_mm(.at))]
    SeparateFans {
        /// The vertex.
        vertex: usize,
        /// Where it is.
        at: [f64; 3],
    },
    /// A vertex off a minor it is labelled with.
    #[error("vertex {} (on {on:?}) is {distance:e} m from minor {minor}", point_mm(.at))]
    OffMinor {
        /// Where it is.
        at: [f64; 3],
        /// Its surfaces.
        on: Vec<Surface>,
        /// The first-order distance, metres.
        distance: f64,
        /// The minor.
        minor: usize,
    },
    /// A vertex off a box face it is labelled with.
    #[error("a vertex labelled {} is off that face", .face.as_str())]
    OffBoxFace {
        /// The face.
        face: BoxFace,
    },
    /// A cut's area differs from the exact slice's by more than the allowance.
    #[error("the mesh cut at z = {z} m has area {mesh_area:.9} m² where the exact slice has {slice_area:.9} m² (allowed difference {allowed:.3e} m²)")]
    CutArea {
        /// The height, metres.
        z: f64,
        /// The cut's area, m².
        mesh_area: f64,
        /// The slice's, m².
        slice_area: f64,
        /// The allowance, m².
        allowed: f64,
    },
    /// A cut's regions are not those of the exact slice.
    #[error("the mesh cut at z = {z} m has {mesh_regions} region(s) where the exact slice has {slice_regions}")]
    CutRegions {
        /// The height, metres.
        z: f64,
        /// The cut's regions.
        mesh_regions: usize,
        /// The slice's.
        slice_regions: usize,
    },
    /// A tetrahedron of the partition was left unprocessed.
    #[error("tetrahedron {0} was never processed")]
    Unprocessed(u32),
    /// An edge of a box face between nodes that differ has no crossing.
    #[error("edge ({0}, {1}) of a box face has no crossing")]
    BoxEdgeWithoutCrossing(u32, u32),
    /// A node of a box face whose membership was never decided.
    #[error("node {0} of a box face has no membership")]
    NodeWithoutMembership(u32),
    /// A box face of a surface cell without its trace.
    #[error("a box face of a surface cell has no trace")]
    BoxFaceWithoutTrace,
    /// Entries and exits of a box face's boundary do not alternate.
    #[error("a box face's crossings do not alternate")]
    BoxCrossingsDoNotAlternate,
    /// An exit of a box face without its arc.
    #[error("a box face's exit has no arc")]
    BoxExitWithoutArc,
    /// An arc of a box face that ends off it.
    #[error("a box face's arc ends off the face")]
    BoxArcOffFace,
    /// A box face's patch that ear clipping cannot triangulate (at this point, normalized).
    #[error("the box patch at {0:?} (normalized) cannot be triangulated")]
    BoxPatchNotTriangulable([f64; 3]),
}

impl MeshError {
    /// What kind of failure this is.
    pub fn class(&self) -> crate::error::ErrorClass {
        match self {
            MeshError::Minors(e) => e.class(),
            MeshError::Inconsistent(_) => crate::error::ErrorClass::Inconsistent,
            MeshError::CutSlice { source, .. } => source.class(),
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
/// (a stage's total can grow while it runs, as cells to refine are found).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeshProgress {
    /// What is being done: `"cells"` or `"check"`.
    pub stage: &'static str,
    /// Units done.
    pub done: usize,
    /// Units known so far.
    pub total: usize,
    /// Always 0 (kept for displays written against earlier versions).
    pub retry: usize,
}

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

    fn from_bit(bit: u8) -> BoxFace {
        BoxFace::of((bit / 2) as usize, bit % 2 == 1)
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

impl PatchLabel {
    /// The label as one integer (PLY files, Python): the minor's index (0-based), or −1 … −6 for
    /// the box faces xmin, xmax, ymin, ymax, zmin, zmax.
    pub fn code(&self) -> i32 {
        match self {
            PatchLabel::Minor(k) => *k as i32,
            PatchLabel::Box(f) => {
                let (axis, hi) = f.axis();
                -(1 + 2 * axis as i32 + hi as i32)
            }
        }
    }
}

/// A surface a vertex lies on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Surface {
    /// A minor's zero set.
    Minor(usize),
    /// A box face.
    Box(BoxFace),
}

/// The mesh cut by one horizontal plane, against the exact slice there.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshCut {
    /// Height of the plane, metres.
    pub z: f64,
    /// Area of the mesh's cross-section, m².
    pub mesh_area: f64,
    /// Area of the exact slice, m².
    pub slice_area: f64,
    /// The largest difference the tolerance allows, m².
    pub allowance: f64,
    /// Regions of the cross-section (larger than their own allowance).
    pub mesh_regions: usize,
    /// Regions of the slice (likewise).
    pub slice_regions: usize,
}

/// Counts and measures of a mesh run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeshStats {
    /// Cells per axis of the initial grid.
    pub cells: [usize; 3],
    /// Distinct surfaces the minors factor into.
    pub surfaces: usize,
    /// How many of them are planes.
    pub planes: usize,
    /// Tetrahedra of the final partition.
    pub tetrahedra: usize,
    /// Tetrahedra the surface passes through.
    pub surface_tetrahedra: usize,
    /// Bisections made.
    pub bisections: usize,
    /// Nodes moved away from the surface.
    pub node_moves: usize,
    /// Tetrahedra at the floor whose surface the cell rules could not place (triangulated from
    /// their crossings; each is smaller than the tolerance).
    pub fallback_cells: usize,
    /// Edges shorter than `MIN_EDGE_FRACTION` of the box diagonal collapsed (where the surface grazes
    /// the partition; see the module docs).
    pub collapsed_edges: usize,
    /// Edges flipped to remove caps (a vertex a hair from the opposite edge) below the same
    /// length.
    pub flipped_edges: usize,
    /// Connected components smaller than the tolerance dropped (specks of workspace, or the
    /// detached tips of wedges thinner than the tolerance).
    pub dropped_specks: usize,
    /// Vertices welded into a neighbour closer than `WELD_FRACTION` of the box diagonal.
    pub welded_vertices: usize,
    /// Vertices moved apart along their surfaces from one closer than `SEPARATE_FRACTION` of
    /// the box diagonal that no weld could join (two sheets a hair apart), and apexes of caps
    /// lower than that slid off their edge.
    pub separated_vertices: usize,
    /// Crease vertices (on two surfaces).
    pub creases: usize,
    /// Corner vertices (on three or more surfaces, box faces included).
    pub corners: usize,
    /// Pairs of crossing triangles: always 0 in a returned mesh (the check refuses any).
    pub crossing_pairs: usize,
    /// Largest distance from a triangle's centroid or edge midpoint to its surface, metres:
    /// the first-order distance, or where it is larger the distance to the nearest of the
    /// triangle's vertices on that surface (an upper bound; the first order overestimates
    /// near a singular point of the surface).
    pub max_deviation: f64,
    /// Smallest angle of any triangle, degrees.
    pub min_angle_deg: f64,
    /// Shortest edge, metres.
    pub min_edge: f64,
    /// Smallest distance between two vertices, metres.
    pub min_vertex_distance: f64,
    /// The cuts compared with exact slices.
    pub cuts: Vec<MeshCut>,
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
    /// Whether the workspace is empty in the box (no triangle).
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The enclosed volume, m³ (divergence theorem; exactly 0 when empty).
    pub fn volume(&self) -> f64 {
        if self.triangles.is_empty() {
            return 0.0;
        }
        // About the box centre, so that far-off boxes lose no digits.
        let c = self.bounds.map(|b| (b[0] + b[1]) / 2.0);
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, d] = t.map(|i| sub(self.vertices[i as usize], c));
                dot(a, cross(b, d)) / 6.0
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
        let mut parent: Vec<u32> = (0..n as u32).collect();
        for t in &self.triangles {
            let r0 = collapse::root(&mut parent, t[0]);
            for &v in &t[1..] {
                let r = collapse::root(&mut parent, v);
                if r != r0 {
                    parent[r.max(r0) as usize] = r.min(r0);
                }
            }
        }
        let mut comps: std::collections::BTreeMap<u32, (usize, i64)> = Default::default();
        let mut seen = vec![false; n];
        for t in &self.triangles {
            let r = collapse::root(&mut parent, t[0]);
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

/// The box [`compute_mesh`] uses when [`MeshSpec::bounds`] is `None`, as
/// `[x0, x1, y0, y1, z0, z1]`: the robot's bounds (or its anchors' box) cut to the effective
/// anchors' bounding box at this orientation, which holds every wrench-closed position.
///
/// ```
/// let robot = cdpr_boundary::builtin("point-tetra").unwrap();
/// let b = cdpr_boundary::default_mesh_bounds(&robot, [0.0; 3]);
/// assert!(b[0] < b[1] && b[2] < b[3] && b[4] < b[5]);
/// ```
pub fn default_mesh_bounds(robot: &Robot, orientation_deg: [f64; 3]) -> [f64; 6] {
    let frame = Frame::new(robot, effective_orientation(robot.kind, orientation_deg));
    let b = default_bounds(robot, &frame);
    [b[0][0], b[0][1], b[1][0], b[1][1], b[2][0], b[2][1]]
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
    // box face on the minors' common zero plane there: such a face is moved out by the margin.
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

/// Refuses a requested box with a face through an effective anchor inside the face (within
/// `tol`): every minor vanishes at the anchor, so the box face meets all the surfaces in one
/// point, which the cell rules do not place (the default box moves such faces out).
fn anchor_off_faces(frame: &Frame, bounds: &[[f64; 2]; 3], tol: f64) -> Result<(), MeshError> {
    for a in frame.effective_anchors() {
        let inside = (0..3).all(|k| a[k] >= bounds[k][0] - tol && a[k] <= bounds[k][1] + tol);
        if !inside {
            continue;
        }
        for k in 0..3 {
            for face in bounds[k] {
                if (a[k] - face).abs() <= tol {
                    return Err(MeshError::AnchorOnBoxFace {
                        axis: ["x", "y", "z"][k],
                        face,
                        anchor: a,
                        tolerance: tol,
                    });
                }
            }
        }
    }
    Ok(())
}

/// The share of the tolerance a triangle that the sliver removal makes anew (in place of a
/// cap's three, [`collapse`]) may deviate from its surface: the cells' triangles are within
/// the tolerance by the flatness bound, and a change below the collapse length that kept
/// them there keeps this triangle there too; half leaves room for the measure's first order.
const DROP_DEVIATION: f64 = 0.5;

/// The grid the normalized problem is rounded to (box units; the box's half-side is 1): far
/// below every tolerance (at least [`MIN_MESH_TOLERANCE_FRACTION`] of the diagonal, about
/// 3.5e-5 units), far above the rounding of a change of units (about 1e-16 units).
pub const UNIT_QUANTUM: f64 = 1.0 / (1u64 << 40) as f64;

/// Rounds a normalized coordinate to [`UNIT_QUANTUM`].
fn quantize(x: f64) -> f64 {
    (x / UNIT_QUANTUM).round() * UNIT_QUANTUM
}

/// Rounds a positive normalized length (a tolerance) to 30 significant bits.
fn quantize_relative(x: f64) -> f64 {
    let b = x.to_bits();
    f64::from_bits((b + (1 << 21)) & !((1u64 << 22) - 1))
}

/// Slides a vertex on one minor along that minor's factor through it (`collapse::separate`).
struct OnSurface<'a>(&'a surfaces::Surfaces);

/// Newton steps of the projection onto a factor (quadratic convergence from a point a few
/// separations off: two or three suffice).
const SLIDE_NEWTON: usize = 8;

impl OnSurface<'_> {
    /// The factor of the vertex's one minor nearest to `p` (first order), if the vertex is on
    /// one minor and nothing else.
    fn factor(&self, on: &[Surface], p: [f64; 3]) -> Option<&crate::poly::Poly3> {
        let [Surface::Minor(k)] = on else {
            return None;
        };
        self.0
            .minor_factors
            .get(*k)?
            .iter()
            .map(|&f| &self.0.polys[f as usize])
            .map(|poly| {
                let (v, g) = poly.grad(p);
                (v.abs() / norm(g), poly)
            })
            .filter(|(d, _)| d.is_finite())
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, poly)| poly)
    }
}

impl collapse::Slide for OnSurface<'_> {
    fn normal(&self, on: &[Surface], p: [f64; 3]) -> Option<[f64; 3]> {
        let (_, g) = self.factor(on, p)?.grad(p);
        let l = norm(g);
        (l > 0.0 && l.is_finite()).then(|| g.map(|x| x / l))
    }

    fn project(&self, on: &[Surface], p: [f64; 3]) -> Option<[f64; 3]> {
        let poly = self.factor(on, p)?;
        let mut x = p;
        for _ in 0..SLIDE_NEWTON {
            let (v, g) = poly.grad(x);
            let gg = dot(g, g);
            if !(gg > 0.0) {
                return None;
            }
            let step = g.map(|c| c * v / gg);
            x = [x[0] - step[0], x[1] - step[1], x[2] - step[2]];
        }
        let (v, g) = poly.grad(x);
        (v.abs() <= 1e-3 * MESH_ON_SURFACE * norm(g)).then_some(x)
    }
}

/// Computes the mesh of the constant-orientation workspace of `robot`.
///
/// ```
/// use cdpr_boundary::{builtin, compute_mesh, MeshSpec};
///
/// let cube = builtin("point-cube").unwrap();
/// let mesh = compute_mesh(&cube, &MeshSpec::default()).unwrap();
/// assert!((mesh.volume() - 1.0).abs() < 1e-9);
/// assert_eq!(mesh.stats.crossing_pairs, 0);
/// ```
pub fn compute_mesh(robot: &Robot, spec: &MeshSpec) -> Result<Mesh, MeshError> {
    compute_mesh_with_progress(robot, spec, &mut |_| {})
}

/// [`compute_mesh`], reporting how far it has come to `progress` (called from this thread every
/// few thousand cells and at every stage).
pub fn compute_mesh_with_progress(
    robot: &Robot,
    spec: &MeshSpec,
    progress: &mut dyn FnMut(MeshProgress),
) -> Result<Mesh, MeshError> {
    mesh_within(robot, spec, progress, MAX_TETRAHEDRA)
}

/// [`compute_mesh_with_progress`] with at most `max_tetrahedra` tetrahedra.
/// The partition's part of the statistics: the grid, the surfaces, the live tetrahedra (with a
/// surface, at the floor), bisections and node moves.
fn partition_stats(
    m: &mesher::Mesher<'_>,
    surf: &surfaces::Surfaces,
    cells: [usize; 3],
) -> MeshStats {
    let live: Vec<u32> = (0..m.p.tets.len() as u32)
        .filter(|&t| m.p.tets[t as usize].alive)
        .collect();
    MeshStats {
        cells,
        surfaces: surf.len(),
        planes: surf.plane.iter().filter(|&&p| p).count(),
        tetrahedra: live.len(),
        surface_tetrahedra: live
            .iter()
            .filter(|&&t| matches!(m.state[t as usize], mesher::State::Surface { .. }))
            .count(),
        bisections: m.counters.bisections,
        node_moves: m.counters.moves,
        fallback_cells: live
            .iter()
            .filter(|&&t| {
                matches!(
                    m.state[t as usize],
                    mesher::State::Surface { fallback: true, .. }
                )
            })
            .count(),
        ..Default::default()
    }
}

/// A mesh request checked: the orientation in effect, the frame, the minors, the box, its
/// diagonal, the tolerance and the finest tolerance accepted for the box.
struct Request {
    orientation: [f64; 3],
    frame: Frame,
    set: MinorSet,
    bounds: [[f64; 2]; 3],
    diag: f64,
    tol: f64,
    tmin: f64,
}

/// Checks a request (a spatial robot, finite numbers, a box of some thickness, a tolerance in
/// the accepted range, no box face through an effective anchor) before anything is computed.
fn request(robot: &Robot, spec: &MeshSpec) -> Result<Request, MeshError> {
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
    for (k, b) in bounds.iter().enumerate() {
        if b[1] - b[0] < MIN_BOX_SIDE_FRACTION * diag {
            return Err(MeshError::ThinBounds {
                axis: ["x", "y", "z"][k],
                extent: b[1] - b[0],
                min: MIN_BOX_SIDE_FRACTION * diag,
            });
        }
    }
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
    if spec.bounds.is_some() {
        anchor_off_faces(&frame, &bounds, tol)?;
    }
    Ok(Request {
        orientation,
        frame,
        set,
        bounds,
        diag,
        tol,
        tmin,
    })
}

/// The assembled triangles over the points they use (in order of first use, in box units, a
/// point on a box face exactly on it), with each point's surfaces and each triangle's label.
struct Raw {
    vertices: Vec<[f64; 3]>,
    vertex_surfaces: Vec<Vec<Surface>>,
    triangles: Vec<[u32; 3]>,
    labels: Vec<PatchLabel>,
}

/// [`Raw`] from the mesher's points and the assembled triangles.
fn compact(
    m: &mesher::Mesher<'_>,
    asm: &assemble::Assembled,
    surf: &surfaces::Surfaces,
    bounds_n: &[[f64; 2]; 3],
) -> Raw {
    // Compact the points the triangles use, in order of first use.
    let mut index = vec![u32::MAX; m.points.len()];
    let mut vertices = Vec::new();
    let mut vertex_surfaces = Vec::new();
    let mut triangles = Vec::with_capacity(asm.tris.len());
    for tri in &asm.tris {
        triangles.push(tri.map(|p| {
            if index[p as usize] == u32::MAX {
                index[p as usize] = vertices.len() as u32;
                let pt = &m.points[p as usize];
                let mut w = pt.q;
                let mut on: Vec<Surface> = pt
                    .on
                    .iter()
                    .map(|&s| Surface::Minor(surf.label(s as usize)))
                    .collect();
                for bit in 0..6u8 {
                    if pt.faces & (1 << bit) != 0 {
                        let f = BoxFace::from_bit(bit);
                        let (axis, hi) = f.axis();
                        // Exactly on the face.
                        w[axis] = bounds_n[axis][hi as usize];
                        on.push(Surface::Box(f));
                    }
                }
                vertices.push(w);
                vertex_surfaces.push(on);
            }
            index[p as usize]
        }));
    }
    let labels: Vec<PatchLabel> = asm
        .labels
        .iter()
        .map(|l| match *l {
            assemble::Label::Surface(s) => PatchLabel::Minor(surf.label(s as usize)),
            assemble::Label::Box(bit) => PatchLabel::Box(BoxFace::from_bit(bit)),
        })
        .collect();
    Raw {
        vertices,
        vertex_surfaces,
        triangles,
        labels,
    }
}

/// The largest distance (box units, [`triangle_deviation`]) from a triangle's centroid or edge
/// midpoint to the surface it lies on, after the sliver removal (the factor, not the minor: a
/// minor's gradient vanishes where two of its factors meet; of a minor's factors, the nearest).
/// `factors` as [`label_factors`] gives them.
fn max_deviation(
    surf: &surfaces::Surfaces,
    factors: &[Vec<u16>],
    triangles: &[[u32; 3]],
    labels: &[PatchLabel],
    vertices: &[[f64; 3]],
    vertex_surfaces: &[Vec<Surface>],
) -> f64 {
    let mut deviation = 0.0f64;
    for (t, l) in triangles.iter().zip(labels) {
        if let PatchLabel::Minor(k) = *l {
            let p = t.map(|i| vertices[i as usize]);
            let on = t.map(|i| vertex_surfaces[i as usize].contains(&Surface::Minor(k)));
            deviation = deviation.max(triangle_deviation(surf, &factors[k], &p, on));
        }
    }
    deviation
}

/// Each minor's factors (the surfaces it labels).
fn label_factors(surf: &surfaces::Surfaces, minors: usize) -> Vec<Vec<u16>> {
    let mut factors: Vec<Vec<u16>> = vec![Vec::new(); minors];
    for s in 0..surf.len() {
        factors[surf.label(s)].push(s as u16);
    }
    factors
}

/// The largest distance (box units) from triangle `p`'s centroid or an edge midpoint to the
/// nearest of `factors` (the surfaces of its minor): the first-order distance, or, where it is
/// larger, the distance to the nearest of the triangle's vertices that lie on the surface (`on`),
/// an upper bound. (Near a singular point of a surface, where its gradient nearly vanishes, the
/// first order can exceed the true distance many times: a generic 8-cable design with coplanar
/// platform points had triangles a cell of 0.94 of the tolerance across, every vertex on the
/// surface, measured at 1.22 of the tolerance.)
fn triangle_deviation(
    surf: &surfaces::Surfaces,
    factors: &[u16],
    p: &[[f64; 3]; 3],
    on: [bool; 3],
) -> f64 {
    let at = |x: [f64; 3]| {
        let first = factors
            .iter()
            .map(|&s| surf.deviation(s, x))
            .fold(f64::INFINITY, f64::min);
        (0..3)
            .filter(|&i| on[i])
            .map(|i| geom::norm(geom::sub(x, p[i])))
            .fold(first, f64::min)
    };
    let mut deviation = at(geom::centroid(p));
    for i in 0..3 {
        deviation = deviation.max(at(geom::lerp(p[i], p[(i + 1) % 3], 0.5)));
    }
    deviation
}

fn mesh_within(
    robot: &Robot,
    spec: &MeshSpec,
    progress: &mut dyn FnMut(MeshProgress),
    max_tetrahedra: usize,
) -> Result<Mesh, MeshError> {
    let t0 = Instant::now();
    let Request {
        orientation,
        frame,
        set,
        bounds,
        diag,
        tol,
        tmin,
    } = request(robot, spec)?;
    // The exact slices the check compares the mesh's cuts with, first: a workspace thinner
    // than the tolerance is refused before any cell is made.
    let slices = check::CutSlices::new(robot, orientation, &frame, &bounds, diag, tol)?;
    slices.refuse_thin(tol, tmin)?;
    let center = bounds.map(|b| (b[0] + b[1]) / 2.0);
    let half = bounds.map(|b| (b[1] - b[0]) / 2.0);
    let scale = half.iter().fold(0.0f64, |m, &x| m.max(x));
    // The problem in box units, rounded to UNIT_QUANTUM: the same robot in other units gives
    // bit-identical inputs, so the same decisions and the same triangles.
    let nframe = frame.normalized(center, scale, quantize);
    let mut bp = BoxPolys::new(&nframe, &set, [0.0; 3], 1.0);
    bp.center = center;
    bp.scale = scale;
    let bounds_n = [0, 1, 2].map(|k| {
        let h = quantize(half[k] / scale);
        [-h, h]
    });
    let tol_n = quantize_relative(tol / scale);
    let surf = surfaces::Surfaces::new(&bp, &set, &bounds_n, PLANE_MERGE_FRACTION * tol_n);
    let longest = half.iter().fold(0.0f64, |m, &x| m.max(x));
    let cells = half.map(|h| ((INITIAL_CELLS as f64 * h / longest).round() as usize).max(1));
    let part = partition::Partition::grid(bounds_n, cells);
    let floor = FLOOR_FRACTION * tol_n;
    let diag_n = bounds_n
        .iter()
        .map(|b| (b[1] - b[0]) * (b[1] - b[0]))
        .sum::<f64>()
        .sqrt();
    let mut m = mesher::Mesher::new(&surf, part, tol_n, floor, diag_n);
    m.run(progress, max_tetrahedra)
        .map_err(|made| MeshError::TooManyTetrahedra {
            limit: max_tetrahedra,
            made,
            tolerance: tol,
        })?;
    progress(MeshProgress {
        stage: "check",
        done: 0,
        total: 1,
        retry: 0,
    });
    let asm = m.assemble().map_err(MeshError::Inconsistent)?;
    let minor_cables: Vec<Vec<usize>> = set
        .minors
        .iter()
        .map(|k| k.iter().map(|c| c + 1).collect())
        .collect();
    let orientation_deg = match robot.kind {
        RobotKind::Spatial => orientation.to_vec(),
        _ => Vec::new(),
    };
    let Raw {
        mut vertices,
        mut vertex_surfaces,
        mut triangles,
        mut labels,
    } = compact(&m, &asm, &surf, &bounds_n);
    // The partition's counts, then its memory back before the clean-up and the check (at 10
    // cables the rows of signs, the states, the cached crossings and traces are most of it).
    let partition = partition_stats(&m, &surf, cells);
    drop(asm);
    drop(m);
    // Slivers go in box units too (the same decisions in any unit), on `diag_n`.
    // World coordinates, box vertices exactly on the box.
    let to_world = |v: [f64; 3], on: &[Surface]| {
        let mut w = bp.world(v);
        for s in on {
            if let Surface::Box(f) = *s {
                let (axis, hi) = f.axis();
                w[axis] = bounds[axis][hi as usize];
            }
        }
        w
    };
    let mut world = collapse::Parts::world_of(&vertices, &vertex_surfaces, &to_world);
    let mut parts = collapse::Parts {
        vertices: &mut vertices,
        surfaces: &mut vertex_surfaces,
        triangles: &mut triangles,
        labels: &mut labels,
        world: &mut world,
        to_world: &to_world,
    };
    let mut welded = collapse::weld_clusters(&mut parts, collapse::WELD_FRACTION * diag_n);
    // A triangle the sliver removal makes anew stays within DROP_DEVIATION of the tolerance
    // of its patch (a box face: exactly on it).
    let factors = label_factors(&surf, set.minors.len());
    let fits = |label: PatchLabel, p: [[f64; 3]; 3]| match label {
        PatchLabel::Minor(k) => {
            triangle_deviation(&surf, &factors[k], &p, [false; 3]) <= DROP_DEVIATION * tol_n
        }
        PatchLabel::Box(f) => {
            let (axis, hi) = f.axis();
            p.iter().all(|q| q[axis] == bounds_n[axis][hi as usize])
        }
    };
    let (collapsed, flipped) =
        collapse::remove_slivers(&mut parts, collapse::MIN_EDGE_FRACTION * diag_n, &fits);
    welded += collapse::weld_clusters(&mut parts, collapse::WELD_FRACTION * diag_n);
    let separated = collapse::separate(
        &mut parts,
        &OnSurface(&surf),
        collapse::SEPARATE_FRACTION * diag_n,
    ) + collapse::lift_caps(
        &mut parts,
        &OnSurface(&surf),
        collapse::SEPARATE_FRACTION * diag_n,
    );
    // The second thin test: pieces of the mesh itself narrower than the tolerance (specks
    // included), which the cut slices can pass between.
    let (pieces, of) = collapse::pieces(parts.vertices, parts.triangles);
    let widths: Vec<(f64, f64)> = pieces
        .iter()
        .map(|p| (p.width() * scale, p.volume * scale.powi(3)))
        .collect();
    check::refuse_thin_pieces(&widths, tol, tmin)?;
    let specks = collapse::drop_specks(&mut parts, tol_n, &pieces, &of);
    let deviation = max_deviation(
        &surf,
        &factors,
        &triangles,
        &labels,
        &vertices,
        &vertex_surfaces,
    ) * scale;
    // World coordinates (the images the sliver removal kept crossing-free).
    let vertices = world;
    let stats = MeshStats {
        collapsed_edges: collapsed,
        flipped_edges: flipped,
        dropped_specks: specks,
        welded_vertices: welded,
        separated_vertices: separated,
        creases: vertex_surfaces.iter().filter(|s| s.len() == 2).count(),
        corners: vertex_surfaces.iter().filter(|s| s.len() >= 3).count(),
        ..partition
    };
    let mut mesh = Mesh {
        robot: robot.name.clone(),
        kind: robot.kind,
        orientation_deg,
        bounds,
        tolerance: tol,
        vertices,
        vertex_surfaces,
        triangles,
        labels,
        minor_cables,
        stats,
        polys: bp,
    };
    check::run(&mut mesh, &slices, deviation)?;
    mesh.stats.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The limit on tetrahedra stops the partition and says so (bad input, exit 2), here at a
    /// thousand for kntu8 (which makes about 26 000 at 1e-3 of its diagonal).
    #[test]
    fn a_partition_past_its_limit_is_refused() {
        let robot = crate::robot::builtin("kntu8").unwrap();
        let spec = MeshSpec {
            tolerance: Some(1.7e-3),
            ..MeshSpec::default()
        };
        let e = mesh_within(&robot, &spec, &mut |_| {}, 1000).unwrap_err();
        assert!(
            matches!(e, MeshError::TooManyTetrahedra { limit: 1000, made, .. } if made > 1000),
            "{e}"
        );
        assert_eq!(e.class(), crate::error::ErrorClass::BadInput);
        assert!(e.to_string().contains("more than 1000 tetrahedra"), "{e}");
    }
}
