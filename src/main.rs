//! The `cdpr-boundary` command line: parses, calls the library, prints.

use anyhow::{bail, Result};
use cdpr_boundary::{
    analyze_pose, compute_slice, grid_slice, orientation_label, plane_label, ray_slice,
    safe_file_stem, verify, write_atomic_pair, write_pose_json, write_sampled_json,
    write_sampled_svg, write_slice_json, write_slice_svg, Axis, ErrorClass, JsonOptions,
    LoadOptions, Pose, Robot, RobotKind, SliceResult, SliceSpec, SvgOptions, BUILTIN_NAMES,
    DEFAULT_ROBOT, DEFAULT_SAMPLES, MAX_SAMPLES,
};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "cdpr-boundary",
    version,
    about = "Exact wrench-closure workspace boundaries of cable-driven parallel robots",
    long_about = "Computes the exact controllable (wrench-closure) workspace of cable-driven parallel \
robots: at a pose (`pose`), or as an exact planar slice traced by continuation (`slice`), and checks \
the slice against an independent linear program (`verify`).",
    after_help = "Examples:\n  cdpr-boundary slice --z -0.05\n  cdpr-boundary slice --robot ipanema1 --z 1 --count\n  \
cdpr-boundary pose --at 0,0,-0.05 --json\n  cdpr-boundary verify --z -0.05\n  cdpr-boundary robots --show kntu8"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Wrench closure, closure margin, fundamental wrenches and tensions at one pose.
    #[command(after_help = "Examples:\n  cdpr-boundary pose --at 0,0,-0.05\n  \
cdpr-boundary pose --robot ipanema1 --at 0,0,1 --wrench 0,0,-98.1,0,0,0 --json\n  \
cdpr-boundary pose --robot kntu-planar --at 0.1,0 --orientation 10")]
    Pose(PoseArgs),
    /// An exact workspace slice as SVG and JSON.
    #[command(after_help = "Examples:\n  cdpr-boundary slice --z -0.05\n  \
cdpr-boundary slice --robot ipanema1 --z 1 -o figs/ipanema.svg\n  \
cdpr-boundary slice --robot kntu-planar --orientation 15 --count\n  \
cdpr-boundary slice --robot my_robot.toml --x 0.1 --bounds -1,1,0,2 --tolerance 1e-6\n  \
cdpr-boundary slice --z -0.05 --method grid --resolution 300\n  \
cdpr-boundary slice --z -0.05 --method rays --rays 2000")]
    Slice(SliceArgs),
    /// Checks a slice against the closure LP at random points.
    #[command(
        after_help = "Exit status: 0 when every disagreement lies within 2x the tolerance of the \
traced boundary, 1 otherwise, 2 on bad input.\n\nExamples:\n  cdpr-boundary verify --z -0.05\n  \
cdpr-boundary verify --robot ipanema1 --z 1 --samples 100000 --seed 7"
    )]
    Verify(VerifyArgs),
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
}

#[derive(Args)]
struct RobotArg {
    /// A built-in robot name (see `robots`), a robot file (TOML or JSON), or a CASPR model's
    /// NAME_cables.xml (its NAME_bodies.xml is read from beside it).
    #[arg(long, default_value = DEFAULT_ROBOT, value_name = "NAME|FILE")]
    robot: String,
    /// CASPR models: the bodies file, if it is not NAME_bodies.xml beside the cables file.
    #[arg(long, value_name = "PATH")]
    bodies: Option<PathBuf>,
    /// CASPR models: the cable set's id (default: the file's default_cable_set).
    #[arg(long, value_name = "ID")]
    cable_set: Option<String>,
}

#[derive(Args)]
struct PoseArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// Position of the platform frame origin, metres: x,y,z (planar kinds: x,y).
    #[arg(long, allow_hyphen_values = true, value_name = "X,Y[,Z]")]
    at: String,
    /// Orientation in degrees: a,b,g with R = Rz(g)·Ry(b)·Rx(a) (planar: phi).
    #[arg(long, allow_hyphen_values = true, value_name = "A,B,G|PHI")]
    orientation: Option<String>,
    /// External wrench to balance: fx,fy,fz,mx,my,mz (planar: fx,fy,mz; point kinds: forces).
    #[arg(long, allow_hyphen_values = true, value_name = "W,...")]
    wrench: Option<String>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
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
    /// Orientation in degrees: a,b,g (planar: phi). Default 0.
    #[arg(long, allow_hyphen_values = true, value_name = "A,B,G|PHI")]
    orientation: Option<String>,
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
    /// Grid points per side for --method grid.
    #[arg(long, default_value_t = 200)]
    resolution: usize,
    /// Number of rays for --method rays.
    #[arg(long, default_value_t = 1000)]
    rays: usize,
    /// Colour each face by how many sub-robots contain it (the paper's Fig. 4).
    #[arg(long)]
    count: bool,
    /// Output SVG path (the JSON goes beside it); default out/<robot>-<axis><value>.svg.
    #[arg(short = 'o', long, value_name = "PATH")]
    output: Option<PathBuf>,
    /// Write `stats.elapsed_ms` as null, so that the JSON is byte-for-byte reproducible.
    #[arg(long)]
    no_timing: bool,
}

#[derive(Args)]
struct VerifyArgs {
    #[command(flatten)]
    common: SliceCommon,
    /// Number of random points.
    #[arg(long, default_value_t = DEFAULT_SAMPLES)]
    samples: usize,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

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

macro_rules! say {
    ($($t:tt)*) => {
        emit(format!($($t)*))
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
            "--{what} {s:?}: expected {} numbers, got {}",
            want.join(" or "),
            vals.len()
        )));
    }
    if let Some(v) = vals.iter().find(|v| !v.is_finite()) {
        bail!(Usage(format!("--{what} {s:?}: {v} is not a finite number")));
    }
    Ok(vals)
}

fn orientation(robot: &Robot, s: Option<&str>) -> Result<[f64; 3]> {
    let Some(s) = s else { return Ok([0.0; 3]) };
    match robot.kind {
        RobotKind::Spatial => {
            let v = parse_list("orientation", s, &[3])?;
            Ok([v[0], v[1], v[2]])
        }
        RobotKind::Planar => {
            let v = parse_list("orientation", s, &[1])?;
            Ok([0.0, 0.0, v[0]])
        }
        _ => bail!(Usage(format!(
            "--orientation {s:?}: robot `{}` is a point mass ({}) and has no orientation",
            robot.name, robot.kind
        ))),
    }
}

fn load(arg: &RobotArg) -> Result<Robot> {
    let opts = LoadOptions {
        bodies: arg.bodies.clone(),
        cable_set: arg.cable_set.clone(),
    };
    Ok(Robot::load_with(&arg.robot, &opts)?)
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
        orientation_deg: orientation(robot, c.orientation.as_deref())?,
        bounds,
        tolerance: c.tolerance,
        faces,
    })
}

fn default_stem(r: &SliceResult) -> String {
    stem_of(&r.robot, r.fixed, &r.orientation_deg)
}

fn summary(r: &SliceResult) {
    let plane = plane_label(r.fixed, "(x, y) plane");
    let orient = orientation_label(&r.orientation_deg, "", " deg");
    let [a0, a1] = r.axes;
    say!(
        "{}: {plane}{orient}; box {} [{}, {}], {} [{}, {}]; tolerance {:.3e} m",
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
        say!("workspace: empty in this slice (no pose of it is wrench-closed)");
    } else {
        say!(
            "workspace area {:.9} m^2 in {} region(s), {} hole(s)",
            r.workspace.area,
            r.workspace.regions.len(),
            holes
        );
    }
    let zero = r.minors.iter().filter(|m| m.identically_zero).count();
    say!(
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
    let (stuck, joined, open) = (r.stats.stuck_ends, r.stats.joined_ends, r.stats.open_chains);
    if stuck + joined + open > 0 {
        say!(
            "note: {stuck} continuation run(s) stopped short, {joined} branch end(s) joined to a nearby vertex, {open} boundary chain(s) left open; the self-checks passed"
        );
    }
}

fn output_paths(output: &Option<PathBuf>, stem: &str) -> (PathBuf, PathBuf) {
    let svg_path = match output {
        Some(p) if p.extension().is_some_and(|e| e == "json") => p.with_extension("svg"),
        Some(p) if p.extension().is_some_and(|e| e == "svg") => p.clone(),
        Some(p) => {
            let mut s = p.as_os_str().to_owned();
            s.push(".svg");
            PathBuf::from(s)
        }
        None => PathBuf::from("out").join(format!("{stem}.svg")),
    };
    let json_path = svg_path.with_extension("json");
    (svg_path, json_path)
}

fn stem_of(robot: &str, fixed: Option<(Axis, f64)>, orientation: &[f64]) -> String {
    let robot = safe_file_stem(robot);
    match fixed {
        Some((a, v)) => format!("{robot}-{a}{v}"),
        None => match orientation.first() {
            Some(phi) => format!("{robot}-phi{phi}"),
            None => robot.to_string(),
        },
    }
}

fn run_sampled(a: &SliceArgs, robot: &Robot, sp: &SliceSpec) -> Result<()> {
    let s = match a.method {
        Method::Grid => grid_slice(robot, sp, a.resolution)?,
        _ => ray_slice(robot, sp, a.rays)?,
    };
    let stem = format!(
        "{}-{}",
        stem_of(&s.robot, s.fixed, &s.orientation_deg),
        s.method
    );
    let (svg_path, json_path) = output_paths(&a.output, &stem);
    say!(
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
    write_atomic_pair(
        &svg_path,
        |w| write_sampled_svg(&s, w),
        &json_path,
        |w| write_sampled_json(&s, w, !a.no_timing),
    )?;
    say!("wrote {}", svg_path.display());
    say!("wrote {}", json_path.display());
    Ok(())
}

fn run_slice(a: &SliceArgs) -> Result<()> {
    let robot = load(&a.common.robot)?;
    let sp = spec(&robot, &a.common, a.count)?;
    if a.method != Method::Trace {
        return run_sampled(a, &robot, &sp);
    }
    let r = compute_slice(&robot, &sp)?;
    let (svg_path, json_path) = output_paths(&a.output, &default_stem(&r));
    summary(&r);
    let opts = JsonOptions {
        timing: !a.no_timing,
        method: "trace",
    };
    write_atomic_pair(
        &svg_path,
        |w| write_slice_svg(&r, w, SvgOptions { count: a.count }),
        &json_path,
        |w| write_slice_json(&r, w, opts),
    )?;
    say!("wrote {}", svg_path.display());
    say!("wrote {}", json_path.display());
    Ok(())
}

fn run_verify(a: &VerifyArgs) -> Result<bool> {
    let robot = load(&a.common.robot)?;
    let sp = spec(&robot, &a.common, false)?;
    if !(1..=MAX_SAMPLES).contains(&a.samples) {
        bail!(Usage(format!(
            "--samples {}: must be between 1 and {MAX_SAMPLES} (a million closure LPs take about a minute)",
            a.samples
        )));
    }
    let r = compute_slice(&robot, &sp)?;
    summary(&r);
    let rep = verify(&robot, &r, a.samples, a.seed)?;
    say!(
        "LP vs traced at {} random points (seed {}): {} agree, {} disagree{}",
        rep.samples,
        a.seed,
        rep.agree,
        rep.disagreements.len(),
        if rep.skipped > 0 {
            format!(", {} skipped (a cable of zero length)", rep.skipped)
        } else {
            String::new()
        }
    );
    for d in &rep.disagreements {
        say!(
            "  at ({:.9}, {:.9}): LP {} traced {}, {:.3e} m from the traced boundary{}",
            d.point[0],
            d.point[1],
            if d.lp { "inside" } else { "outside" },
            if d.traced { "inside" } else { "outside" },
            d.distance,
            if d.distance <= rep.accept_distance {
                ""
            } else {
                "  <-- beyond 2x tolerance"
            }
        );
    }
    say!(
        "area: traced {:.9} m^2, LP Monte Carlo {:.6} ± {:.6} m^2 (difference {:.2} standard errors)",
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
    say!(
        "{}",
        if ok {
            format!(
                "PASS: every disagreement lies within {:.3e} m (2x tolerance) of the boundary",
                rep.accept_distance
            )
        } else {
            "FAIL: some disagreement lies farther than 2x tolerance from the boundary".to_string()
        }
    );
    Ok(ok)
}

fn run_pose(a: &PoseArgs) -> Result<()> {
    let robot = load(&a.robot)?;
    let dim = robot.kind.dim();
    let at = parse_list("at", &a.at, &[dim])?;
    let mut position = [0.0; 3];
    position[..dim].copy_from_slice(&at);
    let pose = Pose {
        position,
        orientation_deg: orientation(&robot, a.orientation.as_deref())?,
    };
    let n = robot.dof();
    let wrench = match &a.wrench {
        Some(w) => Some(parse_list("wrench", w, &[n])?),
        None => None,
    };
    let rep = analyze_pose(&robot, &pose, wrench.as_deref())?;
    if a.json {
        write_pose_json(&rep, std::io::stdout().lock())?;
        return Ok(());
    }
    let m = robot.cable_count();
    say!(
        "{} ({}, {} cables, {} DOF) at position {:?}, orientation {:?} deg",
        rep.robot,
        rep.kind,
        m,
        n,
        rep.pose.position,
        rep.pose.orientation_deg
    );
    say!(
        "rank {} of {n}; wrench closure: {} (LP margin {}); sign test: {}{}",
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
    say!("smallest relative minor {:.3e}", rep.min_relative_minor);
    say!("structure matrix A (rows: wrench components; columns: cables 1..{m}):");
    for row in &rep.structure_matrix {
        let cells: Vec<String> = row.iter().map(|v| format!("{v:>9.4}")).collect();
        say!("  {}", cells.join(" "));
    }
    say!("fundamental wrenches: T* (column i balances w_i = A_i; '-' where none exists):");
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
                say!("wrote {}", path.display());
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
                    "{:<15} {:<13} {:>2} cables  {}",
                    name,
                    r.kind.as_str(),
                    r.cable_count(),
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
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion)
                || matches!(
                    e.kind(),
                    ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
                )
            {
                e.exit();
            }
            // One line: clap's message without the usage block.
            let text = e.render().to_string();
            let first = text.lines().next().unwrap_or("invalid arguments").trim();
            eprintln!("{first} (see --help)");
            return ExitCode::from(2);
        }
    };
    let result = match &cli.command {
        Command::Pose(a) => run_pose(a).map(|_| true),
        Command::Slice(a) => run_slice(a).map(|_| true),
        Command::Verify(a) => run_verify(a),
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
            eprintln!("error: {msg}");
            ExitCode::from(exit_code(&e))
        }
    }
}
