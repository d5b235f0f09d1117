//! JSON writers: slice (`cdpr-boundary/slice/1`), sampled slice (same schema, another
//! `method`) and pose reports. Compact by default; the same result gives the same bytes (the
//! one measured field is `stats.elapsed_ms`, which [`JsonOptions::timing`] turns off).

use crate::closure::PoseReport;
use crate::robot::{Robot, RobotFile};
use crate::sampled::SampledSlice;
use crate::slice::arrangement::{Arc, ArcLabel, Region};
use crate::slice::{Axis, SliceResult};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{self, Write};

/// The slice JSON schema identifier.
pub const SLICE_SCHEMA: &str = "cdpr-boundary/slice/1";

/// Options for [`write_slice_json`].
#[derive(Debug, Clone, Copy)]
pub struct JsonOptions<'a> {
    /// The robot the result was computed for: embedded as `robot_file` (the robot-file fields)
    /// with its `fingerprint` ([`Robot::fingerprint`]), so that the file carries its robot.
    pub robot: Option<&'a Robot>,
    /// Write `stats.elapsed_ms` (otherwise `null`, for byte-reproducible files; the default).
    pub timing: bool,
    /// The method that produced the result (`trace`, `grid`, `rays`).
    pub method: &'static str,
    /// Indented, one value per line (otherwise compact, one line).
    pub pretty: bool,
}

/// The robot a file was computed for, as written into it: `fingerprint` and `robot_file`.
#[derive(Serialize)]
pub struct EmbeddedRobot {
    /// [`Robot::fingerprint`].
    pub fingerprint: String,
    /// The robot-file fields (`robots --export` as JSON), enough to rebuild the robot.
    pub robot_file: RobotFile,
}

impl EmbeddedRobot {
    /// The embedding of `robot`.
    pub fn of(robot: &Robot) -> EmbeddedRobot {
        EmbeddedRobot {
            fingerprint: robot.fingerprint(),
            robot_file: robot.to_file(),
        }
    }
}

/// Writes `value` as compact or indented JSON, then a newline.
pub fn write_json(value: &impl Serialize, mut w: impl Write, pretty: bool) -> io::Result<()> {
    if pretty {
        serde_json::to_writer_pretty(&mut w, value)?;
    } else {
        serde_json::to_writer(&mut w, value)?;
    }
    w.write_all(b"\n")
}

impl Default for JsonOptions<'_> {
    fn default() -> Self {
        JsonOptions {
            robot: None,
            timing: false,
            method: "trace",
            pretty: false,
        }
    }
}

/// An arc: on a minor (controllable slices), a facet (wrench-feasible ones) or a box side.
#[derive(Serialize)]
struct ArcJson {
    #[serde(skip_serializing_if = "Option::is_none")]
    minor: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    facet: Option<usize>,
    #[serde(rename = "box", skip_serializing_if = "Option::is_none")]
    side: Option<&'static str>,
    points: Vec<[f64; 2]>,
}

#[derive(Serialize)]
struct RegionJson {
    area: f64,
    outer: Vec<ArcJson>,
    holes: Vec<Vec<ArcJson>>,
}

#[derive(Serialize)]
struct BranchJson<'a> {
    closed: bool,
    points: &'a [[f64; 2]],
}

#[derive(Serialize)]
struct MinorJson<'a> {
    id: usize,
    cables: &'a [usize],
    degree: usize,
    identically_zero: bool,
    branches: Vec<BranchJson<'a>>,
}

#[derive(Serialize)]
struct IntersectionJson {
    minors: [usize; 2],
    point: [f64; 2],
    active: bool,
}

#[derive(Serialize)]
struct SubRobotJson<'a> {
    cables: &'a [usize],
    removed: &'a [usize],
    area: f64,
    regions: Vec<RegionJson>,
    active_points: Vec<[f64; 2]>,
}

#[derive(Serialize)]
struct WorkspaceJson {
    area: f64,
    regions: Vec<RegionJson>,
}

#[derive(Serialize)]
struct PlaneJson {
    axes: [&'static str; 2],
    fixed: BTreeMap<&'static str, f64>,
    orientation_deg: Vec<f64>,
}

#[derive(Serialize)]
struct StatsJson {
    curves: usize,
    branches: usize,
    intersections: usize,
    active_intersections: usize,
    vertices: usize,
    stuck_ends: usize,
    joined_ends: usize,
    open_chains: usize,
    short_open_chains: usize,
    sliver_holes: usize,
    trace_tolerance: f64,
    retraced_after: Option<String>,
    elapsed_ms: Option<f64>,
}

#[derive(Serialize)]
struct SliceJson<'a> {
    schema: &'static str,
    method: &'static str,
    robot: &'a str,
    kind: &'static str,
    plane: PlaneJson,
    bounds: BTreeMap<&'static str, [f64; 2]>,
    tolerance: f64,
    minors: Vec<MinorJson<'a>>,
    intersections: Vec<IntersectionJson>,
    sub_robots: Vec<SubRobotJson<'a>>,
    workspace: WorkspaceJson,
    #[serde(skip_serializing_if = "Option::is_none")]
    degenerate: Option<DegenerateJson<'a>>,
    stats: StatsJson,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    model: Option<EmbeddedRobot>,
}

/// The slice's plane lies in or near one where some minor vanishes identically.
#[derive(Serialize)]
struct DegenerateJson<'a> {
    identically_zero: &'a [Vec<usize>],
    near_degenerate: bool,
    smallest_relative_minor: Option<(&'a [usize], f64)>,
    distance: Option<f64>,
    snapped_from: Option<f64>,
    trace_tolerance: f64,
}

/// The `plane` object and the `bounds` map shared by every slice file.
fn plane_json(
    axes: [Axis; 2],
    fixed: Option<(Axis, f64)>,
    orientation_deg: &[f64],
    b: [[f64; 2]; 2],
) -> (PlaneJson, BTreeMap<&'static str, [f64; 2]>) {
    let names = [axes[0].name(), axes[1].name()];
    let fixed = fixed.map(|(a, v)| (a.name(), v)).into_iter().collect();
    let bounds = [(names[0], b[0]), (names[1], b[1])].into_iter().collect();
    (
        PlaneJson {
            axes: names,
            fixed,
            orientation_deg: orientation_deg.to_vec(),
        },
        bounds,
    )
}

/// An arc as JSON; `facets`: its `ArcLabel::Minor` index names a facet (a feasible slice).
fn arc_json(a: &Arc, facets: bool) -> ArcJson {
    let (label, side) = match a.label {
        ArcLabel::Minor(k) => (Some(k), None),
        ArcLabel::Box(s) => (None, Some(s.as_str())),
    };
    let (minor, facet) = if facets { (None, label) } else { (label, None) };
    ArcJson {
        minor,
        facet,
        side,
        points: a.points.clone(),
    }
}

fn region_json(r: &Region, facets: bool) -> RegionJson {
    RegionJson {
        area: r.area,
        outer: r.outer.iter().map(|a| arc_json(a, facets)).collect(),
        holes: r
            .holes
            .iter()
            .map(|h| h.iter().map(|a| arc_json(a, facets)).collect())
            .collect(),
    }
}

/// Writes a slice as JSON (schema [`SLICE_SCHEMA`], documented in the README).
pub fn write_slice_json(s: &SliceResult, w: impl Write, opts: JsonOptions) -> io::Result<()> {
    let (plane, bounds) = plane_json(s.axes, s.fixed, &s.orientation_deg, s.bounds);
    let doc = SliceJson {
        schema: SLICE_SCHEMA,
        method: opts.method,
        robot: &s.robot,
        kind: s.kind.as_str(),
        plane,
        bounds,
        tolerance: s.tolerance,
        minors: s
            .minors
            .iter()
            .map(|m| MinorJson {
                id: m.id,
                cables: &m.cables,
                degree: m.degree,
                identically_zero: m.identically_zero,
                branches: m
                    .branches
                    .iter()
                    .map(|b| BranchJson {
                        closed: b.closed,
                        points: &b.points,
                    })
                    .collect(),
            })
            .collect(),
        intersections: s
            .intersections
            .iter()
            .map(|i| IntersectionJson {
                minors: i.minors,
                point: i.point,
                active: i.active,
            })
            .collect(),
        sub_robots: s
            .sub_robots
            .iter()
            .map(|r| SubRobotJson {
                cables: &r.cables,
                removed: &r.removed,
                area: r.regions.area,
                regions: r
                    .regions
                    .regions
                    .iter()
                    .map(|r| region_json(r, false))
                    .collect(),
                active_points: r.regions.corners.iter().map(|c| c.0).collect(),
            })
            .collect(),
        workspace: WorkspaceJson {
            area: s.workspace.area,
            regions: s
                .workspace
                .regions
                .iter()
                .map(|r| region_json(r, false))
                .collect(),
        },
        degenerate: s.degenerate.as_ref().map(|d| DegenerateJson {
            identically_zero: &d.identically_zero,
            near_degenerate: d.near() || d.snapped_from.is_some(),
            smallest_relative_minor: d
                .smallest_relative_minor
                .as_ref()
                .map(|(c, r)| (c.as_slice(), *r)),
            distance: d.distance.filter(|x| x.is_finite()),
            snapped_from: d.snapped_from,
            trace_tolerance: d.trace_tolerance,
        }),
        stats: StatsJson {
            curves: s.stats.curves,
            branches: s.stats.branches,
            intersections: s.stats.intersections,
            active_intersections: s.stats.active_intersections,
            vertices: s.stats.vertices,
            stuck_ends: s.stats.stuck_ends,
            joined_ends: s.stats.joined_ends,
            open_chains: s.stats.open_chains,
            short_open_chains: s.stats.short_open_chains,
            sliver_holes: s.stats.sliver_holes,
            trace_tolerance: s.stats.trace_tolerance,
            retraced_after: s.stats.retraced_after.as_ref().map(|e| e.to_string()),
            elapsed_ms: opts.timing.then_some(s.stats.elapsed_ms),
        },
        model: opts.robot.map(EmbeddedRobot::of),
    };
    write_json(&doc, w, opts.pretty)
}

#[derive(Serialize)]
struct PoseOut<'a> {
    #[serde(flatten)]
    report: &'a PoseReport,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    model: Option<EmbeddedRobot>,
}

/// Writes a pose report as JSON, compact or indented, with `robot`'s fingerprint and file fields
/// when given.
pub fn write_pose_json(
    r: &PoseReport,
    robot: Option<&Robot>,
    w: impl Write,
    pretty: bool,
) -> io::Result<()> {
    write_json(
        &PoseOut {
            report: r,
            model: robot.map(EmbeddedRobot::of),
        },
        w,
        pretty,
    )
}

#[derive(Serialize)]
struct RunJson {
    at: f64,
    intervals: Vec<[f64; 2]>,
}

#[derive(Serialize)]
struct SampledWorkspaceJson<'a> {
    area: f64,
    boundary: &'a [Vec<[f64; 2]>],
    boundary_points: &'a [[f64; 2]],
}

#[derive(Serialize)]
struct SampledStatsJson {
    samples: usize,
    elapsed_ms: Option<f64>,
}

#[derive(Serialize)]
struct SampledJson<'a> {
    schema: &'static str,
    method: &'static str,
    robot: &'a str,
    kind: &'static str,
    plane: PlaneJson,
    bounds: BTreeMap<&'static str, [f64; 2]>,
    resolution: usize,
    spacing: f64,
    workspace: SampledWorkspaceJson<'a>,
    runs: Vec<RunJson>,
    stats: SampledStatsJson,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    model: Option<EmbeddedRobot>,
}

/// Writes a grid or ray slice as JSON: the same schema and plane fields as a traced slice, with
/// `method`, `resolution`, the workspace's estimated `area`, its sampled `boundary` (grid:
/// marching-squares polylines) and `boundary_points`, and `runs` (per row or ray, at the second
/// coordinate `at`, the intervals of the first coordinate inside the workspace).
pub fn write_sampled_json(s: &SampledSlice, w: impl Write, opts: JsonOptions) -> io::Result<()> {
    let (plane, bounds) = plane_json(s.axes, s.fixed, &s.orientation_deg, s.bounds);
    let doc = SampledJson {
        schema: SLICE_SCHEMA,
        method: s.method,
        robot: &s.robot,
        kind: s.kind.as_str(),
        plane,
        bounds,
        resolution: s.resolution,
        spacing: s.spacing,
        workspace: SampledWorkspaceJson {
            area: s.area,
            boundary: &s.boundary,
            boundary_points: &s.boundary_points,
        },
        runs: s
            .runs
            .iter()
            .map(|(at, iv)| RunJson {
                at: *at,
                intervals: iv.clone(),
            })
            .collect(),
        stats: SampledStatsJson {
            samples: s.samples,
            elapsed_ms: opts.timing.then_some(s.elapsed_ms),
        },
        model: opts.robot.map(EmbeddedRobot::of),
    };
    write_json(&doc, w, opts.pretty)
}

#[derive(Serialize)]
struct FacetJson<'a> {
    id: usize,
    cables: &'a [usize],
    sign: i8,
}

/// The request and its resolved required set, enough to check the slice again (`verify`).
#[derive(Serialize)]
struct FeasibleRequestJson<'a> {
    limits: &'a [[f64; 2]],
    wrenches: &'a [Vec<f64>],
    wrench_box: &'a [[f64; 2]],
    weight: &'a [f64],
    payload: Option<f64>,
    com: Option<[f64; 3]>,
    gravity: f64,
    required_vertices: usize,
}

#[derive(Serialize)]
struct ControllableJson {
    area: f64,
}

#[derive(Serialize)]
struct FeasibleStatsJson {
    cells: [usize; 2],
    evaluations: usize,
    facet_evaluations: usize,
    vertices: usize,
    creases: usize,
    unrefined: usize,
    followed_loops: usize,
    max_vertex_distance: f64,
    checked_points: usize,
    certified_cells: usize,
    unresolved_cells: usize,
    anchor_cells: usize,
    unproved_area: f64,
    missed: bool,
    elapsed_ms: Option<f64>,
}

#[derive(Serialize)]
struct FeasibleSliceJson<'a> {
    schema: &'static str,
    method: &'static str,
    robot: &'a str,
    kind: &'static str,
    plane: PlaneJson,
    bounds: BTreeMap<&'static str, [f64; 2]>,
    tolerance: f64,
    resolution: usize,
    feasible: FeasibleRequestJson<'a>,
    facets: Vec<FacetJson<'a>>,
    workspace: WorkspaceJson,
    #[serde(skip_serializing_if = "Option::is_none")]
    controllable: Option<ControllableJson>,
    stats: FeasibleStatsJson,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    model: Option<EmbeddedRobot>,
}

/// Writes a wrench-feasible slice as JSON: the slice schema with `method: "feasible"`, the
/// request (`feasible`: per-cable limits, the listed wrenches, the box, the payload's weight),
/// the facets that bind along the boundary (`facets`: cables and side) and the regions whose
/// arcs name a facet (`facet`) or a box side (`box`); `controllable_area` when known.
pub fn write_feasible_json(
    s: &crate::feasible::FeasibleSlice,
    controllable_area: Option<f64>,
    w: impl Write,
    opts: JsonOptions,
) -> io::Result<()> {
    let (plane, bounds) = plane_json(s.axes, s.fixed, &s.orientation_deg, s.bounds);
    let req = &s.required;
    let doc = FeasibleSliceJson {
        schema: SLICE_SCHEMA,
        method: "feasible",
        robot: &s.robot,
        kind: s.kind.as_str(),
        plane,
        bounds,
        tolerance: s.tolerance,
        resolution: s.stats.cells[0].max(s.stats.cells[1]),
        feasible: FeasibleRequestJson {
            limits: &req.limits,
            wrenches: &req.points,
            wrench_box: &req.range,
            weight: &req.weight,
            payload: s.spec.payload,
            com: s.spec.com,
            gravity: crate::feasible::GRAVITY,
            required_vertices: req.vertices().len(),
        },
        facets: s
            .facets
            .iter()
            .enumerate()
            .map(|(id, f)| FacetJson {
                id,
                cables: &f.cables,
                sign: f.sign,
            })
            .collect(),
        workspace: WorkspaceJson {
            area: s.workspace.area,
            regions: s
                .workspace
                .regions
                .iter()
                .map(|r| region_json(r, true))
                .collect(),
        },
        controllable: controllable_area.map(|area| ControllableJson { area }),
        stats: FeasibleStatsJson {
            cells: s.stats.cells,
            evaluations: s.stats.evaluations,
            facet_evaluations: s.stats.facet_evaluations,
            vertices: s.stats.vertices,
            creases: s.stats.creases,
            unrefined: s.stats.unrefined,
            followed_loops: s.stats.followed_loops,
            max_vertex_distance: s.stats.max_vertex_distance,
            checked_points: s.stats.checked_points,
            certified_cells: s.stats.certified_cells,
            unresolved_cells: s.stats.unresolved_cells,
            missed: s.stats.missed,
            anchor_cells: s.stats.anchor_cells,
            unproved_area: s.stats.unproved_area,
            elapsed_ms: opts.timing.then_some(s.stats.elapsed_ms),
        },
        model: opts.robot.map(EmbeddedRobot::of),
    };
    write_json(&doc, w, opts.pretty)
}
