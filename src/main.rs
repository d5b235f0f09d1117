//! The `cdpr-boundary` command line: parses, calls the library, prints.

use anyhow::{bail, Context, Result};
use cdpr_boundary::run_batch;
use cdpr_boundary::{
    analyze_feasible_pose, analyze_pose, class_name, compare_slices, compute_feasible_slice,
    compute_mesh, compute_mesh_with_progress, compute_slice, grid_slice_with_progress, needs_faces,
    orientation_from_caspr_xyz, orientation_label, plane_label, ray_slice_with_progress,
    safe_file_stem, verify_with_progress, write_atomic, write_atomic_pair, write_feasible_json,
    write_feasible_svg, write_json, write_mesh_json, write_mesh_svg, write_ply, write_pose_json,
    write_sampled_json, write_sampled_svg, write_slice_json, write_slice_svg, write_stl, Axis,
    BatchOptions, BatchSummary, Classifier, Comparison, ErrorClass, FeasibleSpec, JsonOptions,
    LoadOptions, MeshFile, MeshProgress, MeshSpec, MinorSet, Pose, Robot, RobotKind, SliceFile,
    SliceResult, SliceSpec, SvgOptions, VerifyReport, BUILTIN_NAMES, DEFAULT_ROBOT,
    DEFAULT_SAMPLES, MAX_SAMPLES,
};
use clap::{Args, CommandFactory, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Parser)]
#[command(
    name = "cdpr-boundary",
    version,
    about = "Exact wrench-closure workspace boundaries of cable-driven parallel robots",
    long_about = "Computes the exact controllable (wrench-closure) workspace of cable-driven parallel \
robots: at a pose (`pose`), as an exact planar slice traced by continuation (`slice`), as a closed 3-D \
mesh (`mesh`), or many requests at once as JSON lines (`batch`), and checks slices and meshes against an \
independent linear program (`verify`).",
    after_help = "Exit status: 0 ok; 1 a check failed (verify, compare); 2 bad input, usage or a file \
that cannot be read or written; 3 the tool caught itself wrong or a solver failed (a bug: please \
report it with the robot file).\n\nExamples:\n  cdpr-boundary slice --z -0.05\n  \
cdpr-boundary slice --robot ipanema1 --z 1 --count\n  cdpr-boundary pose --at 0,0,-0.05 --json\n  \
cdpr-boundary verify --z -0.05\n  cdpr-boundary compare pinned.json out/kntu8-z-0.05.json\n  \
cdpr-boundary robots --show kntu8"
)]
struct Cli {
    /// Print nothing but errors and what was asked for (no summaries, no "wrote" lines).
    #[arg(short, long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Wrench closure, closure margin, fundamental wrenches and tensions at one pose.
    #[command(after_help = "Examples:\n  cdpr-boundary pose --at 0,0,-0.05\n  \
cdpr-boundary pose --robot ipanema1 --at 0,0,1 --wrench 0,0,-98.1,0,0,0 --json\n  \
cdpr-boundary pose --robot kntu-planar --at 0.1,0 --orientation 10
  \
cdpr-boundary pose --at 0,0,0 --feasible --force-min 10 --force-max 500 --payload 10")]
    Pose(PoseArgs),
    /// An exact workspace slice as SVG and JSON.
    #[command(after_help = "Examples:\n  cdpr-boundary slice --z -0.05\n  \
cdpr-boundary slice --robot ipanema1 --z 1 -o figs/ipanema.svg\n  \
cdpr-boundary slice --robot kntu-planar --orientation 15 --count\n  \
cdpr-boundary slice --robot my_robot.toml --x 0.1 --bounds -1,1,0,2 --tolerance 1e-6\n  \
cdpr-boundary slice --robot big14.toml --z 0 --jobs 2\n  \
cdpr-boundary slice --z -0.05 --method grid --resolution 300\n  \
cdpr-boundary slice --z -0.05 --method rays --rays 2000
  \
cdpr-boundary slice --z -0.05 --feasible --force-min 10 --force-max 500 --payload 10
  \
cdpr-boundary slice --robot kntu-planar --feasible --force-max 100 --wrench-box=-5:5,-5:5,0:0")]
    Slice(SliceArgs),
    /// Checks a slice against the closure LP at random points.
    #[command(
        after_help = "Exit status: 0 when every disagreement lies within 2x the tolerance of the \
traced boundary (or where the LP's margin is within its resolution of zero and the sign test on \
the exact minors agrees with the traced result), 1 otherwise, 2 on bad input.\n\nExamples:\n  cdpr-boundary verify --z -0.05\n  \
cdpr-boundary verify --robot ipanema1 --z 1 --samples 100000 --seed 7\n  \
cdpr-boundary verify --slice out/kntu8-z-0.05.json"
    )]
    Verify(VerifyArgs),
    /// The constant-orientation workspace in 3-D as a closed mesh: binary STL and a JSON summary.
    #[command(
        after_help = "Exit status: 0 ok, 2 bad input, 3 when the mesh fails its own checks (closed, \
oriented, vertices on their surfaces): nothing is written then.\n\nExamples:\n  \
cdpr-boundary mesh\n  cdpr-boundary mesh --robot point-tetra -o out/tetra.stl\n  \
cdpr-boundary mesh --orientation 10,-5,20 --tolerance 1e-4"
    )]
    Mesh(MeshArgs),
    /// Many requests, one JSON line each (slice, mesh or pose), answered one JSON line each.
    #[command(
        after_help = "Each input line is a JSON object: {\"id\": ..., \"robot\": NAME | FILE | {robot object}, \
and one of \"slice\": {\"z\": -0.05, \"orientation\": [a, b, g], \"bounds\": [..], \"tolerance\": t, \"full\": false}, \
\"mesh\": {\"orientation\", \"bounds\", \"tolerance\"} or \"pose\": {\"at\": [x, y, z], \"orientation\", \"wrench\"}}. \
Each output line: {\"id\", \"line\", \"status\": \"ok\" | \"error\", \"result\" | \"error\": {\"class\", \"message\"}, \"elapsed_ms\"}, \
in input order, for any --jobs. Blank lines and lines starting with # are skipped. A bad line never stops the batch.\n\n\
Exit status: 0 when every line succeeded, else that of the worst failure (2 bad input, 3 internal) \
after every line is written.\n\nExamples:\n  \
echo '{\"id\": 1, \"slice\": {\"z\": -0.05}}' | cdpr-boundary batch\n  \
cdpr-boundary batch designs.jsonl -o answers.jsonl --jobs 2\n  \
parallel --pipe -N 100 cdpr-boundary batch < designs.jsonl > answers.jsonl"
    )]
    Batch(BatchArgs),
    /// Compares two slice JSON files: boundary distance, areas, regions, holes, loop labels.
    #[command(
        after_help = "Exit status: 0 when the slices lie in the same plane, have the same topology \
(regions, holes and the cyclic sequence of minors and box sides along every loop) and their \
boundaries are within the tolerance (Hausdorff distance; area difference within tolerance x the \
longer boundary); 1 otherwise; 2 on bad input.\n\nExamples:\n  \
cdpr-boundary compare pinned/kntu8-z-0.05.json out/kntu8-z-0.05.json\n  \
cdpr-boundary compare a.json b.json --tolerance 1e-4\n  \
cdpr-boundary compare a.json b.json --json --pretty"
    )]
    Compare(CompareArgs),
    /// Lists the built-in robots, or prints one as TOML.
    #[command(
        after_help = "Examples:\n  cdpr-boundary robots\n  cdpr-boundary robots --show ipanema1\n  \
cdpr-boundary robots --export IPAnema_1_cables.xml -o ipanema.toml"
    )]
    Robots {
        /// Print this robot's file (a built-in name or any robot file, CASPR included).
        #[arg(long, value_name = "NAME|FILE", conflicts_with = "export")]
        show: Option<String>,
        /// Write this robot (a built-in or any robot file, CASPR included) as this project's TOML.
        #[arg(long, value_name = "NAME|FILE")]
        export: Option<String>,
        /// With --export: the file to write (default: stdout).
        #[arg(short = 'o', long, value_name = "FILE", requires = "export")]
        output: Option<PathBuf>,
        /// CASPR models: the bodies file, if it is not NAME_bodies.xml beside the cables file.
        #[arg(long, value_name = "PATH")]
        bodies: Option<PathBuf>,
        /// CASPR models: the cable set's id (default: the file's default_cable_set).
        #[arg(long, value_name = "ID")]
        cable_set: Option<String>,
    },
    /// Prints a shell completion script.
    #[command(
        after_help = "Examples:\n  cdpr-boundary completions bash > ~/.local/share/bash-completion/completions/cdpr-boundary\n  \
cdpr-boundary completions zsh > ~/.zfunc/_cdpr-boundary\n  \
cdpr-boundary completions fish > ~/.config/fish/completions/cdpr-boundary.fish"
    )]
    Completions {
        /// The shell.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
    /// Writes the man pages (one per subcommand) into a folder.
    #[command(
        after_help = "Examples:\n  cdpr-boundary man\n  cdpr-boundary man -o ~/.local/share/man/man1\n  \
man -l man/cdpr-boundary.1"
    )]
    Man {
        /// The folder.
        #[arg(short = 'o', long, value_name = "DIR", default_value = "man")]
        output: PathBuf,
    },
}

#[derive(Args)]
struct RobotArg {
    /// A built-in robot name (see `robots`), a robot file (TOML or JSON), or a CASPR model's
    /// NAME_cables.xml (its NAME_bodies.xml is read from beside it) [default: kntu8]
    #[arg(long, value_name = "NAME|FILE")]
    robot: Option<String>,
    /// CASPR models: the bodies file, if it is not NAME_bodies.xml beside the cables file.
    #[arg(long, value_name = "PATH")]
    bodies: Option<PathBuf>,
    /// CASPR models: the cable set's id (default: the file's default_cable_set).
    #[arg(long, value_name = "ID")]
    cable_set: Option<String>,
}

/// The orientation options every command that takes a pose or a plane shares.
#[derive(Args)]
struct OrientationArg {
    /// Orientation in degrees: a,b,g with R = Rz(g)·Ry(b)·Rx(a) (planar: phi). Default 0.
    #[arg(long, allow_hyphen_values = true, value_name = "A,B,G|PHI")]
    orientation: Option<String>,
    /// Orientation as a CASPR model's joint coordinates, radians: SPATIAL_EULER_XYZ alpha,beta,gamma
    /// with R = Rx(alpha)·Ry(beta)·Rz(gamma) (planar: theta); converted to --orientation.
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "ALPHA,BETA,GAMMA|THETA",
        conflicts_with = "orientation"
    )]
    caspr_orientation: Option<String>,
}

/// The wrench-feasible workspace's request: tension limits and the required wrench set.
#[derive(Args)]
struct FeasibleArgs {
    /// The wrench-feasible workspace instead of the controllable one: every required wrench
    /// (--wrench, --wrench-box, --payload; default the zero wrench) balanced with every tension
    /// within [force_min, force_max] (the robot file's, or --force-min/--force-max).
    #[arg(long)]
    feasible: bool,
    /// With --feasible: every cable's least tension, newtons (default: the file's, else 0).
    #[arg(long, requires = "feasible", value_name = "N")]
    force_min: Option<f64>,
    /// With --feasible: every cable's greatest tension, newtons (default: the file's).
    #[arg(long, requires = "feasible", value_name = "N")]
    force_max: Option<f64>,
    /// With --feasible: a box of external wrenches, lo:hi per component (fx,fy,fz,mx,my,mz;
    /// planar fx,fy,mz), added to the required set. Write `--wrench-box=-5:5,...` when it starts
    /// with a minus sign.
    #[arg(
        long,
        requires = "feasible",
        allow_hyphen_values = true,
        value_name = "LO:HI,..."
    )]
    wrench_box: Option<String>,
    /// With --feasible: a payload's mass, kg; its weight (g = 9.80665 m/s², along -z; planar
    /// kinds -y) acts at --com.
    #[arg(long, requires = "feasible", value_name = "KG")]
    payload: Option<f64>,
    /// With --payload: its centre of mass in the platform frame, metres (default the origin).
    #[arg(
        long,
        requires = "payload",
        allow_hyphen_values = true,
        value_name = "X,Y,Z"
    )]
    com: Option<String>,
}

#[derive(Args)]
struct PoseArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// Position of the platform frame origin, metres: x,y,z (planar kinds: x,y).
    #[arg(long, allow_hyphen_values = true, value_name = "X,Y[,Z]")]
    at: String,
    #[command(flatten)]
    orientation: OrientationArg,
    /// External wrench to balance: fx,fy,fz,mx,my,mz (planar: fx,fy,mz; point kinds: forces).
    /// With --feasible it may be repeated: the required set is the wrenches' convex hull.
    #[arg(long, allow_hyphen_values = true, value_name = "W,...")]
    wrench: Vec<String>,
    #[command(flatten)]
    feasible: FeasibleArgs,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// With --json: indented JSON (default: one compact line).
    #[arg(long, requires = "json")]
    pretty: bool,
}

#[derive(Args)]
struct SliceCommon {
    #[command(flatten)]
    robot: RobotArg,
    /// Slice at this x (spatial kinds).
    #[arg(long, allow_hyphen_values = true, conflicts_with_all = ["y", "z"])]
    x: Option<f64>,
    /// Slice at this y (spatial kinds).
    #[arg(long, allow_hyphen_values = true, conflicts_with_all = ["x", "z"])]
    y: Option<f64>,
    /// Slice at this z (spatial kinds).
    #[arg(long, allow_hyphen_values = true, conflicts_with_all = ["x", "y"])]
    z: Option<f64>,
    #[command(flatten)]
    orientation: OrientationArg,
    /// Box in the two free axes: min0,max0,min1,max1 (default: the robot's bounds).
    #[arg(long, allow_hyphen_values = true, value_name = "MIN0,MAX0,MIN1,MAX1")]
    bounds: Option<String>,
    /// Largest distance between drawn polylines and the true curves, metres
    /// (default 1e-5 × box diagonal).
    #[arg(long, allow_hyphen_values = true)]
    tolerance: Option<f64>,
}

/// How `slice` computes the workspace.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Method {
    /// Exact: trace every minor curve by continuation and classify the arrangement (default).
    Trace,
    /// The closure LP on an N×N grid, boundary by marching squares (CASPR's point workspace, cdpyr).
    Grid,
    /// CASPR's ray method: exact closure intervals along R parallel rays.
    Rays,
}

#[derive(Args)]
struct SliceArgs {
    #[command(flatten)]
    common: SliceCommon,
    /// Method: trace (exact), grid or rays (the peers' methods, for comparison).
    #[arg(long, value_enum, default_value = "trace")]
    method: Method,
    /// Grid points per side for --method grid (default 200); with --feasible, grid cells along
    /// the box's longer side (default 64): cells farther than one from the boundary are proved
    /// uniform; within a cell of it, features too thin for the quadtree's nodes can be missed.
    #[arg(long)]
    resolution: Option<usize>,
    /// Number of rays for --method rays.
    #[arg(long, default_value_t = 1000)]
    rays: usize,
    /// Colour each face by how many sub-robots contain it (the paper's Fig. 4).
    #[arg(long)]
    count: bool,
    /// Threads for the traced slice (the same bytes for any number). Default: 1 below 12 cables,
    /// every core from 12 cables up, where a slice takes hundreds of milliseconds.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    jobs: Option<u16>,
    #[command(flatten)]
    feasible: FeasibleArgs,
    /// With --feasible: an external wrench the robot must balance, fx,fy,fz,mx,my,mz (planar
    /// fx,fy,mz); repeat it for several, the required set is their convex hull.
    #[arg(
        long,
        requires = "feasible",
        allow_hyphen_values = true,
        value_name = "W,..."
    )]
    wrench: Vec<String>,
    /// Output SVG path (the JSON goes beside it), or a folder (ending in `/`, or existing) for
    /// the default names. Default: out/NAME.svg in the working folder, where NAME carries
    /// everything that changes the result: robot (a file's stem, not its `name` field; a
    /// built-in's name), plane, and when given orientation (`rot`),
    /// box (`box`), tolerance (`tol`), --count, method and resolution.
    #[arg(short = 'o', long, value_name = "PATH")]
    output: Option<PathBuf>,
    /// Replace output files that answer a different request (another robot, by fingerprint, or
    /// other parameters); without it they are refused and nothing is written.
    #[arg(long)]
    force: bool,
    /// Write the wall time as `stats.elapsed_ms` in the JSON. By default it is null, so that the
    /// same request writes the same bytes (the summary line prints the time either way).
    #[arg(long)]
    timing: bool,
    /// The default now (no timing in the JSON); accepted for older scripts.
    #[arg(long, hide = true, conflicts_with = "timing")]
    no_timing: bool,
    /// Indented JSON (default: one compact line).
    #[arg(long)]
    pretty: bool,
}

#[derive(Args)]
struct VerifyArgs {
    #[command(flatten)]
    common: SliceCommon,
    /// Verify this slice file (written by `slice`) instead of computing the slice; its robot is
    /// --robot, or else the built-in robot the file names.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["x", "y", "z", "orientation", "caspr_orientation", "bounds", "tolerance"])]
    slice: Option<PathBuf>,
    /// Verify this mesh (an STL written by `mesh`, its JSON summary beside it) instead: random
    /// points of its box, closure LP against point-in-mesh; its robot is --robot, or else the
    /// built-in robot the summary names.
    #[arg(long, value_name = "FILE.stl", conflicts_with_all = ["slice", "x", "y", "z", "orientation", "caspr_orientation", "bounds", "tolerance"])]
    mesh: Option<PathBuf>,
    /// Number of random points.
    #[arg(long, default_value_t = DEFAULT_SAMPLES)]
    samples: usize,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    feasible: FeasibleArgs,
    /// With --feasible: an external wrench the robot must balance (repeatable; the required set
    /// is their convex hull).
    #[arg(
        long,
        requires = "feasible",
        allow_hyphen_values = true,
        value_name = "W,..."
    )]
    wrench: Vec<String>,
    /// Print the report as JSON on stdout (every disagreement; the text lists at most 20).
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct BatchArgs {
    /// The requests, one JSON object a line; `-` (the default) reads stdin.
    #[arg(value_name = "FILE|-", default_value = "-")]
    input: PathBuf,
    /// Where the answers go; `-` (the default) is stdout. A file is written whole or not at all.
    #[arg(short = 'o', long, value_name = "FILE|-", default_value = "-")]
    output: PathBuf,
    /// Requests computed at once (threads); the answers are the same bytes for any number.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..))]
    jobs: u16,
    /// Write each request's wall time as `elapsed_ms` (otherwise null, so that the same input
    /// writes the same bytes).
    #[arg(long)]
    timing: bool,
}

#[derive(Args)]
struct MeshArgs {
    #[command(flatten)]
    robot: RobotArg,
    #[command(flatten)]
    orientation: OrientationArg,
    /// The box: x0,x1,y0,y1,z0,z1 (default: the robot's bounds cut to the effective anchors'
    /// bounding box, which holds the whole workspace).
    #[arg(long, allow_hyphen_values = true, value_name = "X0,X1,Y0,Y1,Z0,Z1")]
    bounds: Option<String>,
    /// Largest distance between the mesh and the true surface, metres (default 1e-4 × box
    /// diagonal).
    #[arg(long, allow_hyphen_values = true)]
    tolerance: Option<f64>,
    /// Output STL path, or NAME.ply for binary PLY with f64 vertices and a label per face (the
    /// JSON summary goes beside it), or a folder ending in `/`; default out/NAME.stl.
    #[arg(short = 'o', long, value_name = "PATH")]
    output: Option<PathBuf>,
    /// Also write one mesh (and its JSON) per nonempty sub-robot, NAME-sub-C1-C2-….stl beside
    /// the main one (C: the sub-robot's cables).
    #[arg(long)]
    sub_robots: bool,
    /// The preview figure (two views of the mesh); default NAME-mesh.svg beside the STL.
    #[arg(long, value_name = "PATH")]
    preview: Option<PathBuf>,
    /// Write no preview figure.
    #[arg(long, conflicts_with = "preview")]
    no_preview: bool,
    /// Replace output files that answer a different request (another robot, by fingerprint, or
    /// other parameters); without it they are refused and nothing is written.
    #[arg(long)]
    force: bool,
    /// Write the wall time as `stats.elapsed_ms` in the JSON. By default it is null, so that the
    /// same request writes the same bytes (the summary line prints the time either way).
    #[arg(long)]
    timing: bool,
    /// The default now (no timing in the JSON); accepted for older scripts.
    #[arg(long, hide = true, conflicts_with = "timing")]
    no_timing: bool,
    /// Indented JSON (default: one compact line).
    #[arg(long)]
    pretty: bool,
}

#[derive(Args)]
struct CompareArgs {
    /// The first slice JSON (e.g. the pinned one).
    #[arg(value_name = "A.json")]
    a: PathBuf,
    /// The second slice JSON.
    #[arg(value_name = "B.json")]
    b: PathBuf,
    /// Largest accepted Hausdorff distance between the boundaries, metres (default: the sum of
    /// the two files' tolerances).
    #[arg(long, allow_hyphen_values = true)]
    tolerance: Option<f64>,
    /// Print the comparison as one JSON object instead of a report.
    #[arg(long)]
    json: bool,
    /// With --json: indented JSON (default: one compact line).
    #[arg(long, requires = "json")]
    pretty: bool,
}

/// Grid points per side of `slice --method grid` when --resolution is not given.
const DEFAULT_GRID_SIDE: usize = 200;

/// Set by `-q`: summary lines are not printed.
static QUIET: AtomicBool = AtomicBool::new(false);

/// Prints a line on stdout; a closed pipe (`| head`) ends the program quietly instead of
/// panicking, and any other failure to write stdout is an I/O error (exit code 2).
fn emit(line: String) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{line}") {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: stdout: cannot write: {e}");
        std::process::exit(2);
    }
}

/// A line of the output that was asked for (printed even with `-q`).
macro_rules! say {
    ($($t:tt)*) => {
        emit(format!($($t)*))
    };
}

/// A summary or progress line (silenced by `-q`).
macro_rules! info {
    ($($t:tt)*) => {
        if !QUIET.load(Ordering::Relaxed) {
            emit(format!($($t)*))
        }
    };
}

/// Bad input: reported in one line, exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct Usage(String);

fn parse_list(what: &str, s: &str, counts: &[usize]) -> Result<Vec<f64>> {
    let vals: Result<Vec<f64>, _> = s.split(',').map(|t| t.trim().parse::<f64>()).collect();
    let vals =
        vals.map_err(|_| Usage(format!("--{what} {s:?}: expected comma-separated numbers")))?;
    if !counts.contains(&vals.len()) {
        let want: Vec<String> = counts.iter().map(|c| c.to_string()).collect();
        bail!(Usage(format!(
            "--{what} {s:?}: expected {} number{}, got {}",
            want.join(" or "),
            if counts == [1] { "" } else { "s" },
            vals.len()
        )));
    }
    if let Some(v) = vals.iter().find(|v| !v.is_finite()) {
        bail!(Usage(format!("--{what} {s:?}: {v} is not a finite number")));
    }
    Ok(vals)
}

/// The orientation `[a, b, g]` in degrees from `--orientation` or `--caspr-orientation`.
fn orientation(robot: &Robot, arg: &OrientationArg) -> Result<[f64; 3]> {
    let (ours, caspr) = (arg.orientation.as_deref(), arg.caspr_orientation.as_deref());
    if let Some(c) = caspr {
        return match robot.kind {
            RobotKind::Spatial => {
                let v = parse_list("caspr-orientation", c, &[3])?;
                Ok(orientation_from_caspr_xyz([v[0], v[1], v[2]]))
            }
            RobotKind::Planar => {
                let v = parse_list("caspr-orientation", c, &[1])?;
                Ok([0.0, 0.0, v[0].to_degrees()])
            }
            _ => bail!(Usage(format!(
                "--caspr-orientation {c:?}: robot `{}` is a point mass ({}) and has no orientation",
                robot.name, robot.kind
            ))),
        };
    }
    let Some(s) = ours else { return Ok([0.0; 3]) };
    let angles = robot.kind.orientation_angles();
    if angles == 0 {
        bail!(Usage(format!(
            "--orientation {s:?}: robot `{}` is a point mass ({}) and has no orientation",
            robot.name, robot.kind
        )));
    }
    let v = parse_list("orientation", s, &[angles])?;
    match robot.kind.orientation_from_angles(&v) {
        Some(o) => Ok(o),
        None => bail!(Usage(format!(
            "--orientation {s:?}: expected {angles} angle(s)"
        ))),
    }
}

fn load(arg: &RobotArg) -> Result<Robot> {
    let opts = LoadOptions {
        bodies: arg.bodies.clone(),
        cable_set: arg.cable_set.clone(),
    };
    Ok(Robot::load_with(
        arg.robot.as_deref().unwrap_or(DEFAULT_ROBOT),
        &opts,
    )?)
}

/// The stem of default output names: the robot file's stem (a CASPR `NAME_cables.xml` gives
/// NAME), with `-SET` for a CASPR cable set given by `--cable-set`, or the built-in robot's name.
/// Not the file's `name` field: two edited copies of one robot file, both named `kntu8`, must not
/// write the same figure.
fn robot_stem(arg: &RobotArg) -> String {
    let given = arg.robot.as_deref().unwrap_or(DEFAULT_ROBOT);
    let path = std::path::Path::new(given);
    let mut stem = if path.is_file() {
        let s = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| given.to_string());
        match s.strip_suffix("_cables") {
            Some(base) if given.ends_with(".xml") => base.to_string(),
            _ => s,
        }
    } else {
        given.to_string()
    };
    if let Some(set) = &arg.cable_set {
        stem.push('-');
        stem.push_str(set);
    }
    safe_file_stem(&stem)
}

fn spec(robot: &Robot, c: &SliceCommon, faces: bool) -> Result<SliceSpec> {
    let fixed = match (c.x, c.y, c.z) {
        (Some(v), _, _) => Some((Axis::X, v)),
        (_, Some(v), _) => Some((Axis::Y, v)),
        (_, _, Some(v)) => Some((Axis::Z, v)),
        _ => None,
    };
    if let Some((a, v)) = fixed {
        if !v.is_finite() {
            bail!(Usage(format!("--{a} {v}: not a finite number")));
        }
    }
    let bounds = match &c.bounds {
        Some(b) => {
            let v = parse_list("bounds", b, &[4])?;
            Some([v[0], v[1], v[2], v[3]])
        }
        None => None,
    };
    Ok(SliceSpec {
        fixed,
        orientation_deg: orientation(robot, &c.orientation)?,
        bounds,
        tolerance: c.tolerance,
        faces,
        feasible: None,
    })
}

/// Why a robot of exactly n cables has an empty controllable workspace, and what to ask instead.
fn note_cannot_be_closed(robot: &Robot) {
    if !robot.can_be_wrench_closed() {
        info!(
            "note: {} cables cannot wrench-close {} DOF (that takes at least {}); for a suspended robot, --feasible with --payload KG gives its wrench-feasible workspace",
            robot.cable_count(),
            robot.dof(),
            robot.dof() + 1
        );
    }
}

fn summary(r: &SliceResult) {
    let plane = plane_label(r.fixed, "(x, y) plane");
    let orient = orientation_label(&r.orientation_deg, "", " deg");
    let [a0, a1] = r.axes;
    info!(
        "{}: {plane}{orient}; box {} [{}, {}] m, {} [{}, {}] m; tolerance {:.3e} m",
        r.robot,
        a0,
        r.bounds[0][0],
        r.bounds[0][1],
        a1,
        r.bounds[1][0],
        r.bounds[1][1],
        r.tolerance
    );
    let holes: usize = r.workspace.regions.iter().map(|g| g.holes.len()).sum();
    if r.workspace.regions.is_empty() {
        info!("workspace: empty in this slice (no pose of it is wrench-closed)");
    } else {
        info!(
            "workspace area {:.9} m^2 in {} region(s), {} hole(s)",
            r.workspace.area,
            r.workspace.regions.len(),
            holes
        );
    }
    let zero = r.minors.iter().filter(|m| m.identically_zero).count();
    info!(
        "{} of {} minors have curves in the box ({} branches traced{}); {} intersections ({} active); {} boundary vertices; {:.2} ms",
        r.stats.curves,
        r.minors.len(),
        r.stats.branches,
        if zero > 0 {
            format!(", {zero} minors identically zero on this slice")
        } else {
            String::new()
        },
        r.stats.intersections,
        r.stats.active_intersections,
        r.stats.vertices,
        r.stats.elapsed_ms
    );
    if let Some(d) = &r.degenerate {
        let axis = r
            .fixed
            .map_or("the plane".to_string(), |(a, v)| format!("{a} = {v}"));
        if let Some(from) = d.snapped_from {
            info!(
                "note: the requested plane is {:.3e} m from a plane where minors vanish identically ({axis}): closer than the curves can be told apart, so the slice is taken in that plane (asked: {from})",
                d.distance.unwrap_or(0.0)
            );
        } else if let Some(dist) = d.distance {
            if d.trace_tolerance < r.tolerance {
                info!(
                    "note: {axis} is {dist:.3e} m from a plane where minors vanish identically: curves traced with tolerance {:.3e} m to tell them apart",
                    d.trace_tolerance
                );
            } else {
                info!(
                    "note: {axis} is {dist:.3e} m from a plane where minors vanish identically, on the anchors' hull: closure margins shrink to zero toward it (the LP resolves about 1e-8), and the boundary there is at the limit of double precision"
                );
            }
        }
        if !d.identically_zero.is_empty() {
            info!(
                "note: {} minor(s) vanish on the whole plane: the workspace is decided by the hyperplane test on every minor's sign, not as the union of the sub-robots (which can miss closing sets of more than n + 1 cables here), and checked by the closure LP",
                d.identically_zero.len()
            );
        }
    }
    if let Some(first) = &r.stats.retraced_after {
        info!(
            "note: the first trace contradicted itself ({first}); traced again at {} m, which passes every check",
            format!("{:.3e}", r.stats.trace_tolerance)
        );
    }
    let (stuck, joined, open) = (r.stats.stuck_ends, r.stats.joined_ends, r.stats.open_chains);
    if stuck + joined + open > 0 {
        info!(
            "note: {stuck} continuation run(s) stopped short, {joined} branch end(s) joined to a nearby vertex, {open} boundary chain(s) left open; the self-checks passed"
        );
    }
}

/// Numbers in file names: `-` kept, `.` kept, anything else as Rust prints it.
fn num(v: f64) -> String {
    format!("{v}")
}

/// The default file stem of a slice request: the robot and the plane, then only what was given
/// beyond the defaults (orientation, box, tolerance, --count, a sampled method with its
/// resolution), so that two different requests never write the same file.
fn default_stem(
    base: &str,
    robot: &Robot,
    sp: &SliceSpec,
    count: bool,
    method: Option<String>,
) -> String {
    let mut stem = base.to_string();
    let o = sp.orientation_deg;
    match (sp.fixed, robot.kind) {
        (Some((a, v)), _) => stem.push_str(&format!("-{a}{}", num(v))),
        (None, RobotKind::Planar) => stem.push_str(&format!("-phi{}", num(o[2]))),
        (None, _) => {}
    }
    stem.push_str(&request_suffix(
        robot.kind,
        o,
        sp.bounds.as_ref().map(|b| &b[..]),
        sp.tolerance,
    ));
    if count {
        stem.push_str("-count");
    }
    if let Some(m) = method {
        stem.push('-');
        stem.push_str(&m);
    }
    safe_file_stem(&stem)
}

/// The part of a default file name for what was given beyond the defaults: an orientation
/// (`-rot…`, spatial robots), a box (`-box…`) and a tolerance (`-tol…`).
fn request_suffix(
    kind: RobotKind,
    o: [f64; 3],
    bounds: Option<&[f64]>,
    tolerance: Option<f64>,
) -> String {
    let mut s = String::new();
    if kind == RobotKind::Spatial && o != [0.0; 3] {
        s.push_str(&format!("-rot{}_{}_{}", num(o[0]), num(o[1]), num(o[2])));
    }
    if let Some(b) = bounds {
        let b: Vec<String> = b.iter().map(|&v| num(v)).collect();
        s.push_str(&format!("-box{}", b.join("_")));
    }
    if let Some(t) = tolerance {
        s.push_str(&format!("-tol{t:e}"));
    }
    s
}

/// The SVG and JSON paths: `-o FILE.svg` (or `.json`, or a name without extension), `-o DIR/`
/// (or an existing folder) for the default name in it, or `out/NAME.svg`.
fn output_paths(output: &Option<PathBuf>, stem: &str) -> (PathBuf, PathBuf) {
    let default = format!("{stem}.svg");
    let svg_path = match output {
        Some(p) if p.as_os_str().to_string_lossy().ends_with(['/', '\\']) || p.is_dir() => {
            p.join(default)
        }
        Some(p) if p.extension().is_some_and(|e| e == "json") => p.with_extension("svg"),
        Some(p) if p.extension().is_some_and(|e| e == "svg") => p.clone(),
        Some(p) => {
            let mut s = p.as_os_str().to_owned();
            s.push(".svg");
            PathBuf::from(s)
        }
        None => PathBuf::from("out").join(default),
    };
    let json_path = svg_path.with_extension("json");
    (svg_path, json_path)
}

/// Refuses, before anything is computed, an output that cannot be written: `-o` naming a special
/// file (`/dev/full`, a pipe) instead of a file or folder, or a folder (the nearest one that
/// exists) where no file can be created.
/// The fields of a slice file that name its request: the same request writes them the same.
const SLICE_REQUEST: &[&str] = &[
    "schema",
    "fingerprint",
    "method",
    "plane",
    "bounds",
    "tolerance",
    "resolution",
    "feasible",
];

/// The fields of a mesh summary that name its request.
const MESH_REQUEST: &[&str] = &[
    "schema",
    "fingerprint",
    "orientation_deg",
    "bounds",
    "tolerance",
];

/// The fields of an output JSON that name its request (the rest of the file is skipped).
#[derive(serde::Deserialize)]
struct RequestFields {
    schema: Option<serde_json::Value>,
    fingerprint: Option<serde_json::Value>,
    method: Option<serde_json::Value>,
    plane: Option<serde_json::Value>,
    bounds: Option<serde_json::Value>,
    tolerance: Option<serde_json::Value>,
    resolution: Option<serde_json::Value>,
    orientation_deg: Option<serde_json::Value>,
    feasible: Option<serde_json::Value>,
}

impl RequestFields {
    fn get(&self, key: &str) -> Option<&serde_json::Value> {
        match key {
            "schema" => self.schema.as_ref(),
            "fingerprint" => self.fingerprint.as_ref(),
            "method" => self.method.as_ref(),
            "plane" => self.plane.as_ref(),
            "bounds" => self.bounds.as_ref(),
            "tolerance" => self.tolerance.as_ref(),
            "resolution" => self.resolution.as_ref(),
            "orientation_deg" => self.orientation_deg.as_ref(),
            "feasible" => self.feasible.as_ref(),
            _ => None,
        }
    }
}

/// Refuses to replace `json_path` (and the files written beside it) when it answers a different
/// request than `new_doc`, the JSON about to be written: another robot (fingerprint) or other
/// `keys`. A file that is not such a JSON document is refused too; `force` replaces anything.
/// Files from before fingerprints are compared by their parameters alone.
fn refuse_other_request(
    json_path: &Path,
    new_doc: &[u8],
    keys: &[&str],
    force: bool,
) -> Result<()> {
    if force || !json_path.is_file() {
        return Ok(());
    }
    // Only the request's fields are read (a slice file of a 12-cable robot is megabytes).
    let old: Option<RequestFields> = std::fs::File::open(json_path)
        .ok()
        .and_then(|f| serde_json::from_reader(std::io::BufReader::new(f)).ok())
        .filter(|h: &RequestFields| h.schema.is_some());
    let Some(old) = old else {
        bail!(Usage(format!(
            "{}: exists and is not a cdpr-boundary file; nothing was written (--force replaces it, or give -o another path)",
            json_path.display()
        )));
    };
    let new: RequestFields = serde_json::from_slice(new_doc)?;
    let text = |v: Option<&serde_json::Value>| v.map_or("none".to_string(), |v| v.to_string());
    let differ: Vec<String> = keys
        .iter()
        .filter(|k| !(**k == "fingerprint" && old.get(k).is_none()))
        .filter(|k| old.get(k) != new.get(k))
        .map(|k| match *k {
            "fingerprint" => format!(
                "another robot (fingerprint {} there, {} here)",
                text(old.get(k)),
                text(new.get(k))
            ),
            _ => format!("{k} {} there, {} here", text(old.get(k)), text(new.get(k))),
        })
        .collect();
    if !differ.is_empty() {
        bail!(Usage(format!(
            "{} answers a different request ({}); nothing was written (--force replaces it, or give -o another path)",
            json_path.display(),
            differ.join("; ")
        )));
    }
    Ok(())
}

fn check_output(given: &Option<PathBuf>, paths: &[&Path]) -> Result<()> {
    if let Some(p) = given {
        if p.exists() && !p.is_file() && !p.is_dir() {
            bail!(Usage(format!(
                "-o {}: not a regular file or folder; give a file path (the figure and its JSON are written beside each other) or a folder",
                p.display()
            )));
        }
    }
    for path in paths {
        if path.exists() && !path.is_file() {
            bail!(Usage(format!(
                "{}: exists and is not a regular file",
                path.display()
            )));
        }
        let mut dir = path.parent().unwrap_or(Path::new("."));
        while !dir.as_os_str().is_empty() && !dir.exists() {
            dir = dir.parent().unwrap_or(Path::new("."));
        }
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        let probe = dir.join(format!(".cdpr-boundary-probe-{}", std::process::id()));
        match std::fs::File::create(&probe) {
            Ok(_) => {
                let _ = std::fs::remove_file(&probe);
            }
            Err(e) => bail!(Usage(format!(
                "{}: cannot write into {} ({e}); nothing was computed",
                path.display(),
                dir.display()
            ))),
        }
    }
    Ok(())
}

fn run_sampled(a: &SliceArgs, robot: &Robot, sp: &SliceSpec) -> Result<()> {
    let method = match a.method {
        Method::Grid => format!("grid{}", a.resolution.unwrap_or(DEFAULT_GRID_SIDE)),
        _ => format!("rays{}", a.rays),
    };
    let stem = default_stem(&robot_stem(&a.common.robot), robot, sp, false, Some(method));
    let (svg_path, json_path) = output_paths(&a.output, &stem);
    check_output(&a.output, &[&svg_path, &json_path])?;
    let s = match a.method {
        Method::Grid => {
            let mut bar = Bar::new(&robot.name);
            grid_slice_with_progress(
                robot,
                sp,
                a.resolution.unwrap_or(DEFAULT_GRID_SIDE),
                &mut |d, t| bar.show(|| "grid LPs".into(), d, t),
            )?
        }
        _ => {
            let mut bar = Bar::new(&robot.name);
            ray_slice_with_progress(robot, sp, a.rays, &mut |d, t| {
                bar.show(|| "rays".into(), d, t)
            })?
        }
    };
    info!(
        "{}: method {} ({} {}), {} closure tests; workspace area {:.9} m^2; {:.2} ms",
        s.robot,
        s.method,
        s.resolution,
        if s.method == "grid" {
            "points per side"
        } else {
            "rays"
        },
        s.samples,
        s.area,
        s.elapsed_ms
    );
    let opts = JsonOptions {
        robot: Some(robot),
        timing: a.timing,
        method: s.method,
        pretty: a.pretty,
    };
    let mut doc = Vec::new();
    write_sampled_json(&s, &mut doc, opts)?;
    refuse_other_request(&json_path, &doc, SLICE_REQUEST, a.force)?;
    write_atomic_pair(
        &svg_path,
        |w| write_sampled_svg(&s, w),
        &json_path,
        |w| w.write_all(&doc),
    )?;
    info!("wrote {}", svg_path.display());
    info!("wrote {}", json_path.display());
    Ok(())
}

/// `lo:hi,lo:hi,…`, one range per wrench component.
fn parse_ranges(s: &str, n: usize) -> Result<Vec<[f64; 2]>> {
    let mut out = Vec::new();
    for part in s.split(',') {
        let Some((lo, hi)) = part.split_once(':') else {
            bail!(Usage(format!(
                "--wrench-box {s:?}: expected lo:hi for each of {n} components, got {part:?}"
            )));
        };
        let (Ok(lo), Ok(hi)) = (lo.trim().parse::<f64>(), hi.trim().parse::<f64>()) else {
            bail!(Usage(format!("--wrench-box {s:?}: {part:?} is not lo:hi")));
        };
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            bail!(Usage(format!(
                "--wrench-box {s:?}: {part:?} needs finite lo <= hi"
            )));
        }
        out.push([lo, hi]);
    }
    if out.len() != n {
        bail!(Usage(format!(
            "--wrench-box {s:?}: expected {n} ranges for this robot, got {}",
            out.len()
        )));
    }
    Ok(out)
}

/// The wrench-feasibility request from the flags.
fn feasible_spec(
    robot: &Robot,
    f: &FeasibleArgs,
    wrenches: &[String],
    resolution: Option<usize>,
) -> Result<FeasibleSpec> {
    let n = robot.dof();
    for (flag, v) in [("force-min", f.force_min), ("force-max", f.force_max)] {
        if let Some(x) = v {
            if !(x.is_finite() && x >= 0.0) {
                bail!(Usage(format!(
                    "--{flag} {x}: expected a finite tension >= 0 N"
                )));
            }
        }
    }
    if let (Some(lo), Some(hi)) = (f.force_min, f.force_max) {
        if lo >= hi {
            bail!(Usage(format!(
                "--force-min {lo} is not below --force-max {hi}"
            )));
        }
    }
    let wrenches = wrenches
        .iter()
        .map(|w| parse_list("wrench", w, &[n]))
        .collect::<Result<Vec<_>>>()?;
    let wrench_box = match &f.wrench_box {
        Some(s) => Some(parse_ranges(s, n)?),
        None => None,
    };
    if let Some(m) = f.payload {
        if !(m.is_finite() && m >= 0.0) {
            bail!(Usage(format!(
                "--payload {m}: expected a finite mass >= 0 kg"
            )));
        }
    }
    let com = match &f.com {
        Some(c) => {
            let v = parse_list("com", c, &[2, 3])?;
            Some([v[0], v[1], v.get(2).copied().unwrap_or(0.0)])
        }
        None => None,
    };
    Ok(FeasibleSpec {
        force_min: f.force_min,
        force_max: f.force_max,
        wrenches,
        wrench_box,
        payload: f.payload,
        com,
        resolution,
    })
}

/// A short digest of a feasibility request for default file names (FNV-1a of its fields).
fn request_digest(fs: &FeasibleSpec) -> String {
    let text = format!("{fs:?}");
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{:08x}", h >> 32)
}

fn run_feasible_slice(a: &SliceArgs, robot: &Robot, sp: &SliceSpec) -> Result<()> {
    if a.method != Method::Trace || a.count {
        bail!(Usage(
            "--feasible traces the wrench-feasible boundary itself: it takes neither --method grid|rays nor --count"
                .into()
        ));
    }
    let fs = feasible_spec(robot, &a.feasible, &a.wrench, a.resolution)?;
    let method = format!("feasible-{}", request_digest(&fs));
    let sp = &sp.clone().feasible(fs);
    let stem = default_stem(&robot_stem(&a.common.robot), robot, sp, false, Some(method));
    let (svg_path, json_path) = output_paths(&a.output, &stem);
    check_output(&a.output, &[&svg_path, &json_path])?;
    let s = compute_feasible_slice(robot, sp)?;
    // The controllable workspace's outline for reference (not needed for the answer).
    let ctrl = compute_slice(
        robot,
        &SliceSpec {
            faces: false,
            ..sp.clone()
        },
    )
    .ok();
    info!(
        "{}: wrench-feasible workspace area {:.9} m^2 in {} region(s){}; {} facet(s) on the boundary, {} vertices (each within {:.1e} m of the boundary), {} crease(s); the LP agrees at {} points; {:.2} ms",
        s.robot,
        s.workspace.area,
        s.workspace.regions.len(),
        ctrl.as_ref()
            .map(|c| format!(" (controllable workspace {:.9} m^2)", c.workspace.area))
            .unwrap_or_default(),
        s.facets.len(),
        s.stats.vertices,
        s.stats.max_vertex_distance,
        s.stats.creases,
        s.stats.checked_points,
        s.stats.elapsed_ms
    );
    if s.workspace.regions.is_empty() {
        info!("workspace: empty in this slice (no pose of it balances the required wrenches within the limits)");
    }
    let cell = s.cell_size();
    if s.stats.missed {
        // The regions disagree with the margin at a node: nothing is claimed.
        info!("note: the largest grid still has a node on the wrong side of the regions (stats.missed): the feasible set has features finer than its cells; a larger --resolution sees more of them");
    } else if s.stats.unresolved_cells == 0
        && s.workspace.regions.is_empty()
        && s.stats.unproved_area == 0.0
    {
        info!(
            "proved: no pose of the box{} is feasible (bounds on the facet functions)",
            if s.stats.anchor_cells > 0 {
                " farther than 1.5 grid-cell diagonals from the effective anchors (zero cable length)"
            } else {
                ""
            }
        );
    } else if s.stats.unresolved_cells == 0 {
        info!(
            "proved: every pose farther than {:.3e} m (1.5 grid-cell diagonals) from the boundary{} is on its side (bounds on the facet functions; {:.3e} m^2 beside it left to the grid and the LP check)",
            s.proved_distance(),
            if s.stats.anchor_cells > 0 {
                " and from the effective anchors (zero cable length)"
            } else {
                ""
            },
            s.stats.unproved_area
        );
    } else {
        info!(
            "note: {} cell(s) away from the boundary could not be proved uniform (stats.unresolved_cells): a feature between their nodes, a near tangency (margins near zero) or a pose with dependent facet cables could hide there (the proof cuts a grid cell ({:.3e} m) down to 1/{} within a budget of one sub-cell per grid cell); a larger --resolution proves more",
            s.stats.unresolved_cells,
            cell,
            1u32 << cdpr_boundary::CERTIFY_DEPTH
        );
    }
    if s.stats.followed_loops > 0 {
        info!(
            "followed: the boundary has features thinner than the finest grid's cells (horns, slivers); its {} loop(s) were followed by continuation from the grid's vertices (stats.followed_loops)",
            s.stats.followed_loops
        );
    }
    if s.stats.unrefined > 0 && s.stats.followed_loops > 0 {
        info!(
            "note: {} horn tip(s) thinner than the tolerance were cut off where they narrow below its samples (stats.unrefined); a smaller --tolerance follows them further",
            s.stats.unrefined
        );
    } else if s.stats.unrefined > 0 {
        info!(
            "note: {} boundary piece(s) could not be refined to the tolerance (stats.unrefined): the boundary has features thinner than the grid's cells (a cusp?); a larger --resolution sees more of them",
            s.stats.unrefined
        );
    }
    let opts = JsonOptions {
        robot: Some(robot),
        timing: a.timing,
        method: "feasible",
        pretty: a.pretty,
    };
    let mut doc = Vec::new();
    write_feasible_json(&s, ctrl.as_ref().map(|c| c.workspace.area), &mut doc, opts)?;
    refuse_other_request(&json_path, &doc, SLICE_REQUEST, a.force)?;
    write_atomic_pair(
        &svg_path,
        |w| write_feasible_svg(&s, ctrl.as_ref().map(|c| &c.workspace), w),
        &json_path,
        |w| w.write_all(&doc),
    )?;
    info!("wrote {}", svg_path.display());
    info!("wrote {}", json_path.display());
    Ok(())
}

fn run_slice(a: &SliceArgs) -> Result<()> {
    let robot = load(&a.common.robot)?;
    if a.feasible.feasible {
        let sp = spec(&robot, &a.common, false)?;
        return run_feasible_slice(a, &robot, &sp);
    }
    let svg = SvgOptions { count: a.count };
    let sub_robots = MinorSet::new(robot.cable_count(), robot.dof())?
        .sub_robots
        .len();
    let sp = spec(&robot, &a.common, needs_faces(sub_robots, svg))?;
    if a.method != Method::Trace {
        if a.count {
            bail!(Usage(
                "--count colours the faces of the traced arrangement; it needs --method trace"
                    .into()
            ));
        }
        return run_sampled(a, &robot, &sp);
    }
    let stem = default_stem(&robot_stem(&a.common.robot), &robot, &sp, a.count, None);
    let (svg_path, json_path) = output_paths(&a.output, &stem);
    check_output(&a.output, &[&svg_path, &json_path])?;
    let jobs = a.jobs.map_or_else(
        || cdpr_boundary::default_slice_jobs(robot.cable_count()),
        usize::from,
    );
    let r = cdpr_boundary::compute_slice_jobs(&robot, &sp, jobs)?;
    summary(&r);
    note_cannot_be_closed(&robot);
    let opts = JsonOptions {
        robot: Some(&robot),
        timing: a.timing,
        method: "trace",
        pretty: a.pretty,
    };
    let mut doc = Vec::new();
    write_slice_json(&r, &mut doc, opts)?;
    refuse_other_request(&json_path, &doc, SLICE_REQUEST, a.force)?;
    write_atomic_pair(
        &svg_path,
        |w| write_slice_svg(&r, w, svg),
        &json_path,
        |w| w.write_all(&doc),
    )?;
    info!("wrote {}", svg_path.display());
    info!("wrote {}", json_path.display());
    Ok(())
}

/// `batch`: answers every line, then fails with the worst failure's class (after writing all).
fn run_batch_command(a: &BatchArgs) -> Result<bool> {
    let opts = BatchOptions {
        jobs: usize::from(a.jobs),
        timing: a.timing,
    };
    let dash = |p: &PathBuf| p.as_os_str() == "-";
    let input: Box<dyn std::io::BufRead> = if dash(&a.input) {
        Box::new(std::io::stdin().lock())
    } else {
        let f = std::fs::File::open(&a.input)
            .with_context(|| format!("cannot read {}", a.input.display()))?;
        Box::new(std::io::BufReader::new(f))
    };
    let show =
        std::io::IsTerminal::is_terminal(&std::io::stderr()) && !QUIET.load(Ordering::Relaxed);
    let progress = |s: &BatchSummary| {
        if show {
            eprint!(
                "\rbatch: {} answered, {} failed",
                s.answered,
                s.bad_input + s.internal
            );
        }
    };
    let summary = if dash(&a.output) {
        run_batch(input, std::io::stdout().lock(), &opts, progress)?
    } else {
        check_output(&Some(a.output.clone()), &[&a.output])?;
        let mut summary = BatchSummary::default();
        write_atomic(&a.output, |w| {
            summary = run_batch(input, w, &opts, progress)?;
            Ok(())
        })?;
        summary
    };
    if show {
        eprintln!();
    }
    // On stderr: stdout may be the answers.
    if !QUIET.load(Ordering::Relaxed) {
        eprintln!(
            "batch: {} line(s) answered, {} bad input, {} internal",
            summary.answered, summary.bad_input, summary.internal
        );
    }
    match summary.worst() {
        None => Ok(true),
        Some(class) => Err(BatchFailed(class).into()),
    }
}

/// `batch` answered every line but some failed: the exit code is the worst failure's.
#[derive(Debug)]
struct BatchFailed(ErrorClass);

impl std::fmt::Display for BatchFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "some requests failed (the worst: {}); every line was answered",
            class_name(self.0)
        )
    }
}

impl std::error::Error for BatchFailed {}

/// Prints a verification report; returns whether it passed.
fn report_verify(rep: &VerifyReport, seed: u64, dim: usize, json: bool) -> bool {
    if json {
        let mut out = std::io::stdout().lock();
        let _ = write_json(rep, &mut out, false);
        return rep.passed();
    }
    let (what, unit) = if dim == 3 {
        ("volume", "m^3")
    } else {
        ("area", "m^2")
    };
    let what_traced = if dim == 3 { "mesh" } else { "traced" };
    info!(
        "LP vs {what_traced} at {} random points (seed {seed}): {} agree, {} disagree{}",
        rep.samples,
        rep.agree,
        rep.disagreements.len(),
        if rep.skipped > 0 {
            format!(", {} skipped (a cable of zero length)", rep.skipped)
        } else {
            String::new()
        }
    );
    // The worst first (beyond the accepted distance, then farthest), at most SHOWN of them.
    const SHOWN: usize = 20;
    let mut order: Vec<&_> = rep.disagreements.iter().collect();
    order.sort_by(|a, b| b.distance.total_cmp(&a.distance));
    for d in order.iter().take(SHOWN) {
        let at: Vec<String> = d.point.iter().map(|x| format!("{x:.9}")).collect();
        info!(
            "  at ({}) m: LP {} {what_traced} {}, {:.3e} m from the {what_traced} boundary{}",
            at.join(", "),
            if d.lp { "inside" } else { "outside" },
            if d.traced { "inside" } else { "outside" },
            d.distance,
            if d.distance <= rep.accept_distance {
                ""
            } else if d.lp_blind {
                "  (the LP's margin is within its resolution of zero; the exact sign test agrees with the traced result)"
            } else {
                "  <-- beyond 2x tolerance"
            }
        );
    }
    if order.len() > SHOWN {
        info!(
            "  … and {} more (all of them in `verify --json`)",
            order.len() - SHOWN
        );
    }
    info!(
        "{what}: {what_traced} {:.9} {unit}, LP Monte Carlo {:.6} ± {:.6} {unit} (difference {:.2} standard errors)",
        rep.traced,
        rep.estimate,
        rep.std_error,
        if rep.std_error > 0.0 {
            (rep.traced - rep.estimate).abs() / rep.std_error
        } else {
            0.0
        }
    );
    let ok = rep.passed();
    if ok {
        let blind = rep
            .disagreements
            .iter()
            .filter(|d| d.lp_blind && d.distance > rep.accept_distance)
            .count();
        if blind > 0 {
            info!(
                "PASS: every disagreement lies within {:.3e} m (2x tolerance) of the boundary, or where the LP cannot decide ({blind} point(s): its margin within {:e} of zero, and the sign test on the exact minors agrees with the traced result)",
                rep.accept_distance,
                cdpr_boundary::tolerance::LP_RESOLUTION
            );
        } else {
            info!(
                "PASS: every disagreement lies within {:.3e} m (2x tolerance) of the boundary",
                rep.accept_distance
            );
        }
    } else {
        info!("FAIL: some disagreement lies farther than 2x tolerance from the boundary");
    }
    ok
}

/// The robot a slice or mesh file is checked against: the one it carries (refusing a `--robot`
/// with another fingerprint), or for older files `--robot`, else the built-in it names.
fn file_robot(
    arg: &RobotArg,
    named: &str,
    kind: RobotKind,
    path: &str,
    what: &str,
    embedded: &Option<(Robot, String)>,
) -> Result<Robot> {
    if let Some((robot, fp)) = embedded {
        if let Some(given) = &arg.robot {
            let other = load(arg)?;
            let ofp = other.fingerprint();
            if ofp != *fp {
                bail!(Usage(format!(
                    "{path}: the {what} is of robot `{}` (fingerprint {fp}), but --robot {given} is another robot (fingerprint {ofp}); leave out --robot to check against the {what}'s own robot",
                    robot.name
                )));
            }
        }
        return Ok(robot.clone());
    }
    let arg = RobotArg {
        robot: arg.robot.clone().or_else(|| Some(named.to_string())),
        bodies: arg.bodies.clone(),
        cable_set: arg.cable_set.clone(),
    };
    let robot = load(&arg)?;
    if robot.kind != kind {
        bail!(Usage(format!(
            "{path}: the {what} is of a {kind} robot, but robot `{}` is {}",
            robot.name, robot.kind
        )));
    }
    Ok(robot)
}

fn run_verify(a: &VerifyArgs) -> Result<bool> {
    if a.json {
        // Standard output is the report alone.
        QUIET.store(true, Ordering::Relaxed);
    }
    if !(1..=MAX_SAMPLES).contains(&a.samples) {
        bail!(Usage(format!(
            "--samples {}: must be between 1 and {MAX_SAMPLES} (a million closure LPs take about a minute)",
            a.samples
        )));
    }
    if let Some(path) = &a.mesh {
        let file = MeshFile::read(path)?;
        let robot = file_robot(
            &a.common.robot,
            &file.robot,
            file.kind,
            &file.path,
            "mesh",
            &file.embedded,
        )?;
        info!(
            "{}: {} mesh, {} triangles, tolerance {:.3e} m, volume {:.9} m^3",
            file.path,
            file.robot,
            file.triangles.len(),
            file.tolerance,
            file.volume
        );
        let rep = verify_with_bar(&robot, &file, a.samples, a.seed)?;
        return Ok(report_verify(&rep, a.seed, 3, a.json));
    }
    if let Some(path) = &a.slice {
        let file = SliceFile::read(path)?;
        let robot = file_robot(
            &a.common.robot,
            &file.robot,
            file.kind,
            &file.path,
            "slice",
            &file.embedded,
        )?;
        info!(
            "{}: {} ({}{}), tolerance {:.3e} m, workspace area {:.9} m^2",
            file.path,
            file.robot,
            plane_label(file.fixed, "(x, y) plane"),
            orientation_label(&file.orientation_deg, "", " deg"),
            file.tolerance,
            file.measure()
        );
        let rep = verify_with_bar(&robot, &file, a.samples, a.seed)?;
        return Ok(report_verify(&rep, a.seed, 2, a.json));
    }
    let robot = load(&a.common.robot)?;
    let sp = spec(&robot, &a.common, false)?;
    if a.feasible.feasible {
        let fs = feasible_spec(&robot, &a.feasible, &a.wrench, None)?;
        let s = compute_feasible_slice(&robot, &sp.clone().feasible(fs))?;
        info!(
            "{}: wrench-feasible workspace area {:.9} m^2 in {} region(s); checked with the tension LP over {} required wrench(es) per point",
            s.robot,
            s.workspace.area,
            s.workspace.regions.len(),
            s.required.vertices().len()
        );
        let rep = verify_with_bar(&robot, &s, a.samples, a.seed)?;
        return Ok(report_verify(&rep, a.seed, 2, a.json));
    }
    let jobs = cdpr_boundary::default_slice_jobs(robot.cable_count());
    let r = cdpr_boundary::compute_slice_jobs(&robot, &sp, jobs)?;
    summary(&r);
    note_cannot_be_closed(&robot);
    let rep = verify_with_bar(&robot, &r, a.samples, a.seed)?;
    Ok(report_verify(&rep, a.seed, 2, a.json))
}

fn report_compare(c: &Comparison) {
    for (name, s) in ["A", "B"].iter().zip(&c.sides) {
        info!(
            "{name}: {} — {}, {}; area {:.9} m^2, boundary {:.6} m, {} region(s), {} hole(s)",
            s.file, s.robot, s.plane, s.area, s.perimeter, s.regions, s.holes
        );
    }
    match (c.hausdorff, c.hausdorff_at) {
        (Some(h), Some(p)) => info!(
            "boundary distance (Hausdorff): {h:.3e} m, at ({:.6}, {:.6}) m; tolerance {:.3e} m",
            p[0], p[1], c.tolerance
        ),
        (Some(h), None) => info!(
            "boundary distance (Hausdorff): {h:.3e} m; tolerance {:.3e} m",
            c.tolerance
        ),
        (None, _) => {
            info!("boundary distance: infinite (one workspace is empty, the other is not)")
        }
    }
    info!(
        "area difference: {:.3e} m^2 (accepted up to {:.3e} m^2: tolerance x the longer boundary)",
        c.area_difference, c.area_limit
    );
    if !c.same_plane {
        info!("plane: the two slices lie in different planes or orientations");
    }
    match c.same_robot {
        Some(false) => info!(
            "robot: the two slices are of different robots (fingerprints {} and {})",
            c.sides[0].fingerprint.as_deref().unwrap_or("?"),
            c.sides[1].fingerprint.as_deref().unwrap_or("?")
        ),
        Some(true) => info!(
            "robot: the same robot (fingerprint {})",
            c.sides[0].fingerprint.as_deref().unwrap_or("?")
        ),
        None => {}
    }
    if c.same_topology {
        info!("topology: the same regions, holes and minor sequences along every loop");
    } else {
        info!("topology: differs");
        for (name, s) in ["A", "B"].iter().zip(&c.sides) {
            for (i, r) in s.topology.iter().enumerate() {
                info!(
                    "  {name} region {}: [{}]{}",
                    i + 1,
                    r.outer.join(" | "),
                    if r.holes.is_empty() {
                        String::new()
                    } else {
                        format!(" with {} hole(s)", r.holes.len())
                    }
                );
            }
        }
    }
    if c.matches {
        info!("MATCH");
    } else {
        info!("DIFFER");
    }
}

fn run_compare(a: &CompareArgs) -> Result<bool> {
    if let Some(t) = a.tolerance {
        if !(t.is_finite() && t >= 0.0) {
            bail!(Usage(format!(
                "--tolerance {t}: must be a finite distance of at least 0 m"
            )));
        }
    }
    let fa = SliceFile::read(&a.a)?;
    let fb = SliceFile::read(&a.b)?;
    let c = compare_slices(&fa, &fb, a.tolerance);
    if a.json {
        write_json(&c, std::io::stdout().lock(), a.pretty)?;
    } else {
        report_compare(&c);
    }
    Ok(c.matches)
}

/// A long run (mesh, sampled slice, verify) shows a progress bar only once it has taken this long:
/// most runs end sooner.
const PROGRESS_DELAY: std::time::Duration = std::time::Duration::from_millis(300);

/// A progress bar on stderr for a long run, drawn only when stderr is a terminal, `-q` is not
/// given, and the run has lasted [`PROGRESS_DELAY`].
struct Bar {
    start: std::time::Instant,
    bar: Option<indicatif::ProgressBar>,
    enabled: bool,
    what: String,
}

impl Bar {
    fn new(what: &str) -> Bar {
        use std::io::IsTerminal;
        Bar {
            start: std::time::Instant::now(),
            bar: None,
            enabled: std::io::stderr().is_terminal() && !QUIET.load(Ordering::Relaxed),
            what: what.to_string(),
        }
    }

    fn update(&mut self, p: MeshProgress) {
        let retry = if p.retry > 0 {
            format!(" (grid {})", p.retry + 1)
        } else {
            String::new()
        };
        self.show(|| format!("{}{retry}", p.stage), p.done, p.total);
    }

    /// Shows `done` of `total` with the message `msg()` (asked only when the bar is drawn).
    fn show(&mut self, msg: impl FnOnce() -> String, done: usize, total: usize) {
        if !self.enabled || self.start.elapsed() < PROGRESS_DELAY {
            return;
        }
        let bar = self.bar.get_or_insert_with(|| {
            let bar = indicatif::ProgressBar::new(total as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{prefix} {msg:>7} [{bar:30}] {pos}/{len} {elapsed}",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            bar.set_prefix(self.what.clone());
            bar
        });
        bar.set_message(msg());
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// `verify` with a progress bar (see [`Bar`]).
fn verify_with_bar(
    robot: &Robot,
    traced: &dyn Classifier,
    samples: usize,
    seed: u64,
) -> Result<VerifyReport> {
    let mut bar = Bar::new(&robot.name);
    Ok(verify_with_progress(
        robot,
        traced,
        samples,
        seed,
        &mut |d, t| bar.show(|| "LP checks".into(), d, t),
    )?)
}

/// Meshes with a progress bar (see [`Bar`]).
fn mesh_with_bar(robot: &Robot, spec: &MeshSpec) -> Result<cdpr_boundary::Mesh> {
    let mut bar = Bar::new(&robot.name);
    Ok(compute_mesh_with_progress(robot, spec, &mut |p| {
        bar.update(p)
    })?)
}

fn run_mesh(a: &MeshArgs) -> Result<()> {
    let robot = load(&a.robot)?;
    if robot.kind.dim() != 3 {
        // Let the library say it, with its error class.
        compute_mesh(&robot, &MeshSpec::default())?;
    }
    let orientation_deg = orientation(&robot, &a.orientation)?;
    let bounds = match &a.bounds {
        Some(b) => {
            let v = parse_list("bounds", b, &[6])?;
            Some([v[0], v[1], v[2], v[3], v[4], v[5]])
        }
        None => None,
    };
    let spec = MeshSpec {
        orientation_deg,
        bounds,
        tolerance: a.tolerance,
    };
    let stem = safe_file_stem(&format!(
        "{}{}",
        robot_stem(&a.robot),
        request_suffix(
            robot.kind,
            orientation_deg,
            bounds.as_ref().map(|b| &b[..]),
            a.tolerance
        )
    ));
    let stl = match &a.output {
        Some(p) if p.as_os_str().to_string_lossy().ends_with(['/', '\\']) || p.is_dir() => {
            p.join(format!("{stem}.stl"))
        }
        Some(p) if p.extension().is_some_and(|e| e == "ply") => p.clone(),
        Some(p) => p.with_extension("stl"),
        None => PathBuf::from("out").join(format!("{stem}.stl")),
    };
    let ply = stl.extension().is_some_and(|e| e == "ply");
    let json = stl.with_extension("json");
    check_output(&a.output, &[&stl, &json])?;
    let m = mesh_with_bar(&robot, &spec)?;
    info!(
        "{}: mesh of the workspace{}; box x [{}, {}] m, y [{}, {}] m, z [{}, {}] m; tolerance {:.3e} m",
        m.robot,
        orientation_label(&m.orientation_deg, "", " deg"),
        m.bounds[0][0],
        m.bounds[0][1],
        m.bounds[1][0],
        m.bounds[1][1],
        m.bounds[2][0],
        m.bounds[2][1],
        m.tolerance
    );
    let s = &m.stats;
    if m.is_empty() {
        eprintln!("workspace: empty in this box");
        note_cannot_be_closed(&robot);
    } else {
        info!(
            "volume {:.9} m^3, surface {:.6} m^2; {} vertices, {} triangles, {} creases, {} corners; {} tetrahedra ({} bisections, {} node moves); {:.1} ms",
            m.volume(),
            m.area(),
            m.vertices.len(),
            m.triangles.len(),
            s.creases,
            s.corners,
            s.tetrahedra,
            s.bisections,
            s.node_moves,
            s.elapsed_ms
        );
        info!(
            "checked: closed, oriented, no crossing triangles; largest deviation {:.3e} m (tolerance {:.3e} m); smallest angle {:.2} deg, shortest edge {:.3e} m; {} cuts agree with the exact slices",
            s.max_deviation,
            m.tolerance,
            s.min_angle_deg,
            s.min_edge,
            s.cuts.len()
        );
        if s.fallback_cells > 0 {
            info!(
                "note: {} cell(s) at the floor (smaller than the tolerance) triangulated from their crossings where the cell rules could not place the surface",
                s.fallback_cells
            );
        }
    }
    // The mesh (STL or PLY) and its summary, together or not at all.
    let write_files = |mesh: &cdpr_boundary::Mesh, of: &Robot, path: &Path| -> Result<()> {
        let mut doc = Vec::new();
        write_mesh_json(mesh, Some(of), &mut doc, a.timing, a.pretty)?;
        refuse_other_request(&path.with_extension("json"), &doc, MESH_REQUEST, a.force)?;
        write_atomic_pair(
            path,
            |w| {
                if ply {
                    write_ply(mesh, w)
                } else {
                    write_stl(mesh, w)
                }
            },
            &path.with_extension("json"),
            |w| w.write_all(&doc),
        )?;
        Ok(())
    };
    if m.is_empty() {
        // Nothing to write as a surface: the summary says so.
        let mut doc = Vec::new();
        write_mesh_json(&m, Some(&robot), &mut doc, a.timing, a.pretty)?;
        refuse_other_request(&json, &doc, MESH_REQUEST, a.force)?;
        write_atomic(&json, |w| w.write_all(&doc))?;
        info!("wrote {}", json.display());
    } else {
        write_files(&m, &robot, &stl)?;
        info!("wrote {}", stl.display());
        info!("wrote {}", json.display());
    }
    if a.sub_robots {
        // Each sub-robot is a robot of its own n + 1 cables, meshed in the same box.
        let set = MinorSet::new(robot.cable_count(), robot.dof())?;
        let box6 = [0, 1, 2].map(|k| m.bounds[k]);
        for s in &set.sub_robots {
            let mut sub = robot.clone();
            sub.cables = s.cables.iter().map(|&c| robot.cables[c].clone()).collect();
            let names: Vec<String> = s.cables.iter().map(|c| (c + 1).to_string()).collect();
            sub.name = format!("{}-sub-{}", robot.name, names.join("-"));
            let spec = MeshSpec {
                orientation_deg,
                bounds: Some([
                    box6[0][0], box6[0][1], box6[1][0], box6[1][1], box6[2][0], box6[2][1],
                ]),
                tolerance: Some(m.tolerance),
            };
            let sm = mesh_with_bar(&sub, &spec)?;
            if sm.triangles.is_empty() {
                info!("sub-robot {}: empty", names.join(","));
                continue;
            }
            let path = stl.with_file_name(format!(
                "{}-sub-{}.{}",
                robot_stem(&a.robot),
                names.join("-"),
                if ply { "ply" } else { "stl" }
            ));
            write_files(&sm, &sub, &path)?;
            info!(
                "sub-robot {}: volume {:.9} m^3; wrote {}",
                names.join(","),
                sm.volume(),
                path.display()
            );
        }
    }
    if !a.no_preview {
        let preview = a.preview.clone().unwrap_or_else(|| {
            let name = stl
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default();
            stl.with_file_name(format!("{name}-mesh.svg"))
        });
        write_atomic(&preview, |w| write_mesh_svg(&m, w))?;
        info!("wrote {}", preview.display());
    }
    Ok(())
}

fn run_man(dir: &Path) -> Result<()> {
    let cmd = Cli::command();
    let mut pages = vec![(String::from("cdpr-boundary"), cmd.clone())];
    for sub in cmd.get_subcommands() {
        let name = format!("cdpr-boundary-{}", sub.get_name());
        pages.push((name.clone(), sub.clone().name(name)));
    }
    for (name, page) in pages {
        let path = dir.join(format!("{name}.1"));
        write_atomic(&path, |w| clap_mangen::Man::new(page).render(w))?;
        info!("wrote {}", path.display());
    }
    Ok(())
}

fn run_pose(a: &PoseArgs) -> Result<()> {
    let robot = load(&a.robot)?;
    let dim = robot.kind.dim();
    let at = parse_list("at", &a.at, &[dim])?;
    let mut position = [0.0; 3];
    position[..dim].copy_from_slice(&at);
    let pose = Pose {
        position,
        orientation_deg: orientation(&robot, &a.orientation)?,
    };
    let n = robot.dof();
    if a.feasible.feasible {
        return run_feasible_pose(a, &robot, &pose);
    }
    let wrench = match a.wrench.as_slice() {
        [] => None,
        [w] => Some(parse_list("wrench", w, &[n])?),
        _ => bail!(Usage(
            "--wrench given more than once: several wrenches form a required set, which needs --feasible"
                .into()
        )),
    };
    let rep = analyze_pose(&robot, &pose, wrench.as_deref())?;
    if a.json {
        write_pose_json(&rep, Some(&robot), std::io::stdout().lock(), a.pretty)?;
        return Ok(());
    }
    let m = robot.cable_count();
    say!(
        "{} ({}, {} cables, {} DOF) at position {:?} m{}",
        rep.robot,
        rep.kind,
        m,
        n,
        rep.pose.position,
        if robot.kind.rigid() {
            format!(", orientation {:?} deg", rep.pose.orientation_deg)
        } else {
            String::new()
        }
    );
    say!(
        "rank {} of {n}; wrench closure: {} (LP margin {}, dimensionless); sign test: {}{}",
        rep.rank,
        if rep.wrench_closure { "YES" } else { "no" },
        rep.closure_margin
            .map(|t| format!("{t:.6}"))
            .unwrap_or_else(|| "infeasible".into()),
        if rep.sign_test {
            "closed"
        } else {
            "not closed"
        },
        rep.closing_sub_robot
            .as_ref()
            .map(|c| format!(" by sub-robot {c:?}"))
            .unwrap_or_default()
    );
    say!(
        "smallest relative minor {:.3e} (|minor| over the product of its column norms)",
        rep.min_relative_minor
    );
    say!(
        "structure matrix A (columns: cables 1..{m}; rows: unit force directions, then moment arms in m):"
    );
    for row in &rep.structure_matrix {
        let cells: Vec<String> = row.iter().map(|v| format!("{v:>9.4}")).collect();
        say!("  {}", cells.join(" "));
    }
    say!(
        "fundamental wrenches: T* (column i: tensions, per unit tension of cable i, balancing w_i = A_i; '-' where none exists):"
    );
    for row in &rep.fundamental.t_star {
        let cells: Vec<String> = row
            .iter()
            .map(|v| {
                v.map(|x| format!("{x:>9.4}"))
                    .unwrap_or_else(|| format!("{:>9}", "-"))
            })
            .collect();
        say!("  {}", cells.join(" "));
    }
    if rep.fundamental.unbalanced.is_empty() {
        say!("every fundamental wrench is balanced by the other cables");
    } else {
        say!(
            "no antagonist for the fundamental wrench of cable(s) {:?}",
            rep.fundamental.unbalanced
        );
    }
    note_cannot_be_closed(&robot);
    if let Some(t) = &rep.tension {
        let f: Vec<String> = t.forces.iter().map(|v| format!("{v:.4}")).collect();
        if t.feasible {
            say!(
                "tensions balancing the wrench (least norm): [{}] N",
                f.join(", ")
            );
        } else {
            say!(
                "the wrench cannot be balanced within the tension limits; least residual {:.6} with tensions [{}] N",
                t.residual,
                f.join(", ")
            );
        }
    }
    Ok(())
}

fn run_feasible_pose(a: &PoseArgs, robot: &Robot, pose: &Pose) -> Result<()> {
    let fs = feasible_spec(robot, &a.feasible, &a.wrench, None)?;
    let rep = analyze_feasible_pose(robot, pose, &fs)?;
    if a.json {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            robot: &'a str,
            kind: &'a str,
            position: [f64; 3],
            orientation_deg: [f64; 3],
            #[serde(flatten)]
            report: &'a cdpr_boundary::FeasibleReport,
        }
        let out = Out {
            robot: &robot.name,
            kind: robot.kind.as_str(),
            position: pose.position,
            orientation_deg: pose.orientation_deg,
            report: &rep,
        };
        write_json(&out, std::io::stdout().lock(), a.pretty)?;
        return Ok(());
    }
    let vec = |v: &[f64]| -> String {
        let s: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
        format!("[{}]", s.join(", "))
    };
    say!(
        "{} ({}, {} cables, {} DOF) at position {:?} m{}",
        robot.name,
        robot.kind,
        robot.cable_count(),
        robot.dof(),
        &pose.position[..robot.kind.dim()],
        if robot.kind.rigid() {
            format!(", orientation {:?} deg", pose.orientation_deg)
        } else {
            String::new()
        }
    );
    let (lo, hi) = rep
        .limits
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), l| {
            (a.min(l[0]), b.max(l[1]))
        });
    say!(
        "tension limits within [{lo}, {hi}] N; required set: {} vertex(es)",
        rep.required_vertices
    );
    say!(
        "capacity margin {:.6} N: {} (the tension LP over every required wrench: {})",
        rep.margin,
        if rep.feasible {
            "FEASIBLE"
        } else {
            "not feasible"
        },
        if rep.lp_feasible {
            "all balanced"
        } else {
            "not all balanced"
        }
    );
    if !rep.facet_cables.is_empty() {
        say!(
            "binding facet: the hyperplane through cables {:?}, side {}; direction {}",
            rep.facet_cables,
            if rep.facet_sign > 0 { "+" } else { "-" },
            vec(&rep.direction)
        );
    }
    say!(
        "worst required wrench {}: tensions {} N (residual {:.3e})",
        vec(&rep.worst_wrench),
        vec(&rep.tensions),
        rep.residual
    );
    Ok(())
}

fn run_robots(
    show: &Option<String>,
    export: &Option<String>,
    output: &Option<PathBuf>,
    opts: &LoadOptions,
) -> Result<()> {
    if let Some(name) = export {
        let r = Robot::load_with(name, opts)?;
        let text = r.to_toml();
        match output {
            Some(path) => {
                cdpr_boundary::write_atomic(path, |w| w.write_all(text.as_bytes()))?;
                info!("wrote {}", path.display());
            }
            None => emit(text.trim_end().to_string()),
        }
        return Ok(());
    }
    match show {
        Some(name) => {
            let r = Robot::load_with(name, opts)?;
            emit(r.to_toml().trim_end().to_string());
        }
        None => {
            for name in BUILTIN_NAMES {
                let r = Robot::load(name)?;
                say!(
                    "{:<15} {:<13} {:>2} cables, {} DOF  {}",
                    name,
                    r.kind.as_str(),
                    r.cable_count(),
                    r.dof(),
                    r.description
                );
            }
        }
    }
    Ok(())
}

/// The one place that maps a failure to an exit code: 2 for bad input, usage or a file that
/// cannot be read or written; 3 when the tool caught itself wrong or a solver failed (a bug,
/// and the message asks for the robot file); 3 for anything unexpected too.
fn exit_code(e: &anyhow::Error) -> u8 {
    for c in e.chain() {
        if let Some(BatchFailed(class)) = c.downcast_ref::<BatchFailed>() {
            return match class {
                ErrorClass::BadInput | ErrorClass::Io => 2,
                ErrorClass::Inconsistent | ErrorClass::Solver => 3,
            };
        }
        if c.is::<Usage>() {
            return 2;
        }
        if c.downcast_ref::<std::io::Error>().is_some() {
            return 2;
        }
        if let Some(class) = cdpr_boundary::error_class(c) {
            return match class {
                ErrorClass::BadInput | ErrorClass::Io => 2,
                ErrorClass::Inconsistent | ErrorClass::Solver => 3,
            };
        }
    }
    3
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        // clap's own message in full (the problem, the usage, the suggestions); exit code 2 for
        // usage errors, 0 for --help and --version.
        Err(e) => e.exit(),
    };
    QUIET.store(cli.quiet, Ordering::Relaxed);
    let result = match &cli.command {
        Command::Pose(a) => run_pose(a).map(|_| true),
        Command::Slice(a) => run_slice(a).map(|_| true),
        Command::Verify(a) => run_verify(a),
        Command::Compare(a) => run_compare(a),
        Command::Mesh(a) => run_mesh(a).map(|_| true),
        Command::Batch(a) => run_batch_command(a),
        Command::Robots {
            show,
            export,
            output,
            bodies,
            cable_set,
        } => {
            let opts = LoadOptions {
                bodies: bodies.clone(),
                cable_set: cable_set.clone(),
            };
            run_robots(show, export, output, &opts).map(|_| true)
        }
        Command::Completions { shell } => {
            clap_complete::generate(
                *shell,
                &mut Cli::command(),
                "cdpr-boundary",
                &mut std::io::stdout(),
            );
            Ok(true)
        }
        Command::Man { output } => run_man(output).map(|_| true),
    };
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            // A closed pipe on stdout (`| head`) ends the program quietly.
            let broken_pipe = e.chain().any(|c| {
                c.downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            });
            if broken_pipe {
                return ExitCode::SUCCESS;
            }
            let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
            let mut msg = chain[0].clone();
            for c in &chain[1..] {
                if !msg.contains(c.as_str()) {
                    msg.push_str(": ");
                    msg.push_str(c);
                }
            }
            let code = exit_code(&e);
            eprintln!("error: {msg}");
            if code == 3 && !msg.contains("this is a bug") {
                eprintln!(
                    "this is a bug in cdpr-boundary: please report it with the robot file and the command line"
                );
            }
            ExitCode::from(code)
        }
    }
}
