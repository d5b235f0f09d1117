//! Many requests in one process: JSON lines in, one JSON line out per line in, in the same order
//! (the `batch` command, and the engine-agnostic path for GNU parallel, Slurm arrays, Spark's
//! `rdd.pipe` or Dask bags).
//!
//! A request is one JSON object per line (blank lines and lines starting with `#` are skipped and
//! answer nothing):
//!
//! ```json
//! {"id": "a1", "robot": "kntu8", "slice": {"z": -0.05, "orientation": [0, 0, 10]}}
//! {"id": 2, "robot": "my.toml", "mesh": {"tolerance": 1e-3}}
//! {"id": 3, "robot": {"name": "r", "kind": "point-planar", "cables": [...]}, "pose": {"at": [0, 0]}}
//! ```
//!
//! `robot` is a built-in name, a robot file (TOML, JSON, CASPR XML; with `bodies` and `cable_set`
//! beside it for CASPR) or a robot object as in a robot file; absent, the default robot. Exactly
//! one of `slice` (`x`, `y` or `z`; `orientation`, `bounds`, `tolerance`, and `full` to include
//! the whole slice document), `mesh` (`orientation`, `bounds`, `tolerance`) or `pose` (`at`,
//! `orientation`, `wrench`). Orientations are in degrees as on the command line: three angles for
//! spatial robots, one (phi) for planar ones, none for point masses. An unknown field is an error
//! (a misspelt `orientaton` must not silently slice at zero rotation).
//!
//! Each answer is `{"id", "line", "status": "ok", "result": {…}, "elapsed_ms"}` or
//! `{"id", "line", "status": "error", "error": {"class", "message"}, "elapsed_ms"}`, where `id`
//! echoes the request's (null when it has none or the line is not JSON), `line` is the 1-based
//! line number, `class` is `bad-input`, `io`, `internal` or `solver` (the exit classes) and
//! `elapsed_ms` is null unless [`BatchOptions::timing`] (so that the same input writes the same
//! bytes, for any number of jobs).
//!
//! Guaranteed: every request line gets exactly one answer line, in input order, whatever the
//! line holds (malformed JSON, a robot that cannot be read, a solver failure, even a panic in
//! the library, reported as `internal`); results equal those of the single commands for the same
//! request. Not guaranteed: a bound on the time or memory of one request (a 14-cable mesh takes
//! what it takes).

use crate::closure::{analyze_pose, FeasibleSpec};
use crate::error::ErrorClass;
use crate::feasible::{analyze_feasible_pose, compute_feasible_slice};
use crate::io::{
    write_feasible_json, write_mesh_json, write_pose_json, write_slice_json, JsonOptions,
};
use crate::kinematics::Pose;
use crate::mesh::{compute_mesh, MeshSpec};
use crate::robot::{LoadOptions, Robot, DEFAULT_ROBOT};
use crate::slice::{compute_slice, Axis, SliceSpec};
use serde_json::{json, Map, Value};
use std::io::{BufRead, Write};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Requests read ahead and answered together, per job: enough to keep every job busy between
/// the ordered writes, few enough that memory stays small and answers stream out.
pub const BATCH_CHUNK_PER_JOB: usize = 16;

/// How a batch runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BatchOptions {
    /// Requests computed at once (threads); 1 computes them in turn. The output is the same
    /// bytes for any value.
    pub jobs: usize,
    /// Write each request's wall time as `elapsed_ms` (otherwise null).
    pub timing: bool,
}

impl Default for BatchOptions {
    fn default() -> Self {
        BatchOptions {
            jobs: 1,
            timing: false,
        }
    }
}

/// What a batch did: lines answered, and how many failed in each class.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct BatchSummary {
    /// Requests answered.
    pub answered: usize,
    /// Requests that failed on bad input or a file (`bad-input`, `io`).
    pub bad_input: usize,
    /// Requests that failed on an internal inconsistency or a solver (`internal`, `solver`).
    pub internal: usize,
}

impl BatchSummary {
    /// The worst class of failure, if any: internal before bad input.
    pub fn worst(&self) -> Option<ErrorClass> {
        if self.internal > 0 {
            Some(ErrorClass::Inconsistent)
        } else if self.bad_input > 0 {
            Some(ErrorClass::BadInput)
        } else {
            None
        }
    }
}

/// Why a request could not be read (the class is always bad input).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RequestError {
    /// The line is not a JSON object.
    #[error("not a JSON object: {message}")]
    Json {
        /// The parser's message.
        message: String,
    },
    /// A field has the wrong type or value.
    #[error("{field}: {message}")]
    Field {
        /// The field's path, as `slice.z`.
        field: String,
        /// What is wrong with it.
        message: String,
    },
}

impl RequestError {
    /// Always [`ErrorClass::BadInput`].
    pub fn class(&self) -> ErrorClass {
        ErrorClass::BadInput
    }
}

fn field_error(field: &str, message: impl Into<String>) -> RequestError {
    RequestError::Field {
        field: field.to_string(),
        message: message.into(),
    }
}

/// A failed request: its class and message.
struct Failure {
    class: ErrorClass,
    message: String,
}

impl Failure {
    fn of(e: &(dyn std::error::Error + 'static)) -> Failure {
        Failure {
            class: crate::error_class(e).unwrap_or(ErrorClass::Inconsistent),
            message: e.to_string(),
        }
    }
}

/// The exit class's name in answers.
pub fn class_name(class: ErrorClass) -> &'static str {
    match class {
        ErrorClass::BadInput => "bad-input",
        ErrorClass::Io => "io",
        ErrorClass::Inconsistent => "internal",
        ErrorClass::Solver => "solver",
    }
}

/// Takes `key` out of `obj`, or complains with the allowed keys when others remain.
fn check_keys(
    obj: &Map<String, Value>,
    prefix: &str,
    allowed: &[&str],
) -> Result<(), RequestError> {
    for k in obj.keys() {
        if !allowed.contains(&k.as_str()) {
            return Err(field_error(
                &format!("{prefix}{k}"),
                format!("unknown field (expected one of: {})", allowed.join(", ")),
            ));
        }
    }
    Ok(())
}

fn number(v: &Value, field: &str) -> Result<f64, RequestError> {
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        _ => Err(field_error(
            field,
            format!("expected a finite number, got {v}"),
        )),
    }
}

fn numbers(v: &Value, field: &str, counts: &[usize]) -> Result<Vec<f64>, RequestError> {
    let Some(a) = v.as_array() else {
        return Err(field_error(
            field,
            format!("expected an array of numbers, got {v}"),
        ));
    };
    if !counts.contains(&a.len()) {
        let want: Vec<String> = counts.iter().map(|c| c.to_string()).collect();
        return Err(field_error(
            field,
            format!(
                "expected {} number{}, got {}",
                want.join(" or "),
                if counts == [1] { "" } else { "s" },
                a.len()
            ),
        ));
    }
    a.iter()
        .enumerate()
        .map(|(i, x)| number(x, &format!("{field}[{i}]")))
        .collect()
}

fn string<'a>(v: &'a Value, field: &str) -> Result<&'a str, RequestError> {
    v.as_str()
        .ok_or_else(|| field_error(field, format!("expected a string, got {v}")))
}

/// The orientation in degrees from `[a, b, g]` (spatial), `[phi]` or a number (planar).
fn orientation(robot: &Robot, v: Option<&Value>, field: &str) -> Result<[f64; 3], RequestError> {
    let Some(v) = v else { return Ok([0.0; 3]) };
    let angles = robot.kind.orientation_angles();
    if angles == 0 {
        return Err(field_error(
            field,
            format!(
                "robot `{}` is a point mass ({}) and has no orientation",
                robot.name, robot.kind
            ),
        ));
    }
    // Planar robots may give phi as a plain number.
    let given = if angles == 1 && v.is_number() {
        vec![number(v, field)?]
    } else {
        numbers(v, field, &[angles])?
    };
    robot
        .kind
        .orientation_from_angles(&given)
        .ok_or_else(|| field_error(field, format!("expected {angles} angle(s)")))
}

/// What one request asks for, read and checked.
enum Job {
    Slice {
        spec: SliceSpec,
        full: bool,
    },
    Mesh(MeshSpec),
    Pose {
        pose: Pose,
        wrench: Option<Vec<f64>>,
        feasible: Option<FeasibleSpec>,
    },
}

/// The `feasible` object of a slice or pose request: the fields of [`FeasibleSpec`].
fn feasible_request(v: Option<&Value>, field: &str) -> Result<Option<FeasibleSpec>, RequestError> {
    match v {
        None => Ok(None),
        Some(v) => serde_json::from_value(v.clone())
            .map(Some)
            .map_err(|e| field_error(field, e.to_string())),
    }
}

/// A request read from its line: the id to echo and either what to do or why not.
struct Request {
    id: Value,
    line: usize,
    work: Result<(Robot, Job), Failure>,
}

/// The robots a batch run has read, by name or path, bodies file and cable set: a robot file is
/// read once per run, not once per line (a CASPR model's XML parse costs more than a slice).
type RobotCache =
    std::sync::Mutex<std::collections::HashMap<(String, Option<String>, Option<String>), Robot>>;

fn read_robot(obj: &Map<String, Value>, cache: &RobotCache) -> Result<Robot, Failure> {
    let bad = |e: RequestError| Failure {
        class: e.class(),
        message: e.to_string(),
    };
    let opts = LoadOptions {
        bodies: match obj.get("bodies") {
            Some(v) => Some(string(v, "bodies").map_err(bad)?.into()),
            None => None,
        },
        cable_set: match obj.get("cable_set") {
            Some(v) => Some(string(v, "cable_set").map_err(bad)?.to_string()),
            None => None,
        },
    };
    let load = |name: &str| -> Result<Robot, Failure> {
        let key = (
            name.to_string(),
            opts.bodies
                .as_ref()
                .map(|b| b.to_string_lossy().into_owned()),
            opts.cable_set.clone(),
        );
        if let Some(r) = cache.lock().ok().and_then(|c| c.get(&key).cloned()) {
            return Ok(r);
        }
        let r = Robot::load_with(name, &opts).map_err(|e| Failure::of(&e))?;
        if let Ok(mut c) = cache.lock() {
            c.insert(key, r.clone());
        }
        Ok(r)
    };
    match obj.get("robot") {
        None => load(DEFAULT_ROBOT),
        Some(Value::String(s)) => load(s),
        Some(v @ Value::Object(_)) => {
            Robot::from_json_str(&v.to_string(), "robot").map_err(|e| Failure::of(&e))
        }
        Some(v) => Err(bad(field_error(
            "robot",
            format!("expected a robot name, a file or a robot object, got {v}"),
        ))),
    }
}

fn read_job(robot: &Robot, obj: &Map<String, Value>) -> Result<Job, RequestError> {
    let asked: Vec<&str> = ["slice", "mesh", "pose"]
        .into_iter()
        .filter(|k| obj.contains_key(*k))
        .collect();
    let what = match asked[..] {
        [one] => one,
        [] => return Err(field_error("request", "give one of slice, mesh or pose")),
        _ => {
            return Err(field_error(
                "request",
                format!(
                    "give one of slice, mesh or pose, not {}",
                    asked.join(" and ")
                ),
            ))
        }
    };
    let Some(args) = obj[what].as_object() else {
        return Err(field_error(
            what,
            format!("expected an object, got {}", obj[what]),
        ));
    };
    let f = |k: &str| format!("{what}.{k}");
    match what {
        "slice" => {
            check_keys(
                args,
                "slice.",
                &[
                    "x",
                    "y",
                    "z",
                    "orientation",
                    "bounds",
                    "tolerance",
                    "full",
                    "feasible",
                ],
            )?;
            let axes: Vec<Axis> = [Axis::X, Axis::Y, Axis::Z]
                .into_iter()
                .filter(|a| args.contains_key(a.name()))
                .collect();
            let mut spec = match axes[..] {
                [] => SliceSpec::planar(),
                [a] => SliceSpec::at(a, number(&args[a.name()], &f(a.name()))?),
                _ => return Err(field_error("slice", "give at most one of x, y and z")),
            };
            spec = spec.orientation(orientation(
                robot,
                args.get("orientation"),
                &f("orientation"),
            )?);
            if let Some(b) = args.get("bounds") {
                let b = numbers(b, &f("bounds"), &[4])?;
                spec = spec.bounds([b[0], b[1], b[2], b[3]]);
            }
            if let Some(t) = args.get("tolerance") {
                spec = spec.tolerance(number(t, &f("tolerance"))?);
            }
            if let Some(fs) = feasible_request(args.get("feasible"), &f("feasible"))? {
                spec = spec.feasible(fs);
            }
            let full = match args.get("full") {
                None => false,
                Some(Value::Bool(b)) => *b,
                Some(v) => {
                    return Err(field_error(
                        &f("full"),
                        format!("expected true or false, got {v}"),
                    ))
                }
            };
            Ok(Job::Slice { spec, full })
        }
        "mesh" => {
            check_keys(args, "mesh.", &["orientation", "bounds", "tolerance"])?;
            let bounds = match args.get("bounds") {
                Some(b) => {
                    let b = numbers(b, &f("bounds"), &[6])?;
                    Some([b[0], b[1], b[2], b[3], b[4], b[5]])
                }
                None => None,
            };
            let tolerance = match args.get("tolerance") {
                Some(t) => Some(number(t, &f("tolerance"))?),
                None => None,
            };
            Ok(Job::Mesh(MeshSpec {
                orientation_deg: orientation(robot, args.get("orientation"), &f("orientation"))?,
                bounds,
                tolerance,
            }))
        }
        _ => {
            check_keys(args, "pose.", &["at", "orientation", "wrench", "feasible"])?;
            let dim = robot.kind.dim();
            let Some(at) = args.get("at") else {
                return Err(field_error("pose.at", "missing: the position, metres"));
            };
            let at = numbers(at, &f("at"), &[dim])?;
            let mut position = [0.0; 3];
            position[..dim].copy_from_slice(&at);
            let wrench = match args.get("wrench") {
                Some(w) => Some(numbers(w, &f("wrench"), &[robot.dof()])?),
                None => None,
            };
            Ok(Job::Pose {
                pose: Pose {
                    position,
                    orientation_deg: orientation(
                        robot,
                        args.get("orientation"),
                        &f("orientation"),
                    )?,
                },
                wrench,
                feasible: feasible_request(args.get("feasible"), &f("feasible"))?,
            })
        }
    }
}

/// Reads one request line (1-based `line`).
fn read_request(text: &str, line: usize, cache: &RobotCache) -> Request {
    let not_object = |message: String| Request {
        id: Value::Null,
        line,
        work: Err(Failure::of(&RequestError::Json { message })),
    };
    let value: Value = match serde_json::from_str(text) {
        Ok(v) => v,
        Err(e) => return not_object(e.to_string()),
    };
    let Value::Object(obj) = value else {
        return not_object(format!("got {value}"));
    };
    let id = obj.get("id").cloned().unwrap_or(Value::Null);
    let work = (|| {
        check_keys(
            &obj,
            "",
            &[
                "id",
                "robot",
                "bodies",
                "cable_set",
                "slice",
                "mesh",
                "pose",
            ],
        )
        .map_err(|e| Failure::of(&e))?;
        let robot = read_robot(&obj, cache)?;
        let job = read_job(&robot, &obj).map_err(|e| Failure::of(&e))?;
        Ok((robot, job))
    })();
    Request { id, line, work }
}

/// A document written by one of the JSON writers, as a value.
fn document(write: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>) -> Result<Value, Failure> {
    let mut buf = Vec::new();
    let internal = |message: String| Failure {
        class: ErrorClass::Inconsistent,
        message,
    };
    write(&mut buf).map_err(|e| internal(e.to_string()))?;
    serde_json::from_slice(&buf).map_err(|e| internal(e.to_string()))
}

/// Computes one request's result.
fn compute(robot: &Robot, job: &Job) -> Result<Value, Failure> {
    match job {
        Job::Slice { spec, full } if spec.feasible.is_some() => {
            let s = compute_feasible_slice(robot, spec).map_err(|e| Failure::of(&e))?;
            let holes: usize = s.workspace.regions.iter().map(|g| g.holes.len()).sum();
            let mut out = json!({
                "robot": s.robot,
                "fingerprint": robot.fingerprint(),
                "feasible": true,
                "area": s.workspace.area,
                "regions": s.workspace.regions.len(),
                "holes": holes,
                "boundary_vertices": s.stats.vertices,
                "facets": s.facets.len(),
                "tolerance": s.tolerance,
            });
            if *full {
                let opts = JsonOptions {
                    robot: Some(robot),
                    timing: false,
                    method: "feasible",
                    pretty: false,
                };
                out["slice"] = document(|w| write_feasible_json(&s, None, w, opts))?;
            }
            Ok(out)
        }
        Job::Slice { spec, full } => {
            let r = compute_slice(robot, spec).map_err(|e| Failure::of(&e))?;
            let holes: usize = r.workspace.regions.iter().map(|g| g.holes.len()).sum();
            let [a0, a1] = r.axes;
            let mut out = json!({
                "robot": r.robot,
                "fingerprint": robot.fingerprint(),
                "plane": {
                    "axes": [a0.name(), a1.name()],
                    "fixed": r.fixed.map(|(a, v)| {
                        let mut m = Map::new();
                        m.insert(a.name().to_string(), json!(v));
                        Value::Object(m)
                    }),
                    "orientation_deg": r.orientation_deg,
                },
                "bounds": r.bounds,
                "tolerance": r.tolerance,
                "area": r.workspace.area,
                "regions": r.workspace.regions.len(),
                "holes": holes,
                "boundary_vertices": r.stats.vertices,
                "active_intersections": r.stats.active_intersections,
                "near_degenerate": r.degenerate.as_ref().is_some_and(|d| d.near()),
            });
            if *full {
                let opts = JsonOptions {
                    robot: Some(robot),
                    timing: false,
                    method: "trace",
                    pretty: false,
                };
                out["slice"] = document(|w| write_slice_json(&r, w, opts))?;
            }
            Ok(out)
        }
        Job::Mesh(spec) => {
            let m = compute_mesh(robot, spec).map_err(|e| Failure::of(&e))?;
            let mut doc = document(|w| write_mesh_json(&m, None, w, false, false))?;
            doc["fingerprint"] = json!(robot.fingerprint());
            Ok(doc)
        }
        Job::Pose {
            pose,
            feasible: Some(fs),
            ..
        } => {
            let rep = analyze_feasible_pose(robot, pose, fs).map_err(|e| Failure::of(&e))?;
            let mut doc = serde_json::to_value(&rep).map_err(|e| Failure {
                class: ErrorClass::Inconsistent,
                message: e.to_string(),
            })?;
            doc["fingerprint"] = json!(robot.fingerprint());
            Ok(doc)
        }
        Job::Pose { pose, wrench, .. } => {
            let rep = analyze_pose(robot, pose, wrench.as_deref()).map_err(|e| Failure::of(&e))?;
            let mut doc = document(|w| write_pose_json(&rep, None, w, false))?;
            doc["fingerprint"] = json!(robot.fingerprint());
            Ok(doc)
        }
    }
}

/// One answer line (without its newline) and its failure class, if it failed.
fn answer(req: &Request, timing: bool) -> (String, Option<ErrorClass>) {
    let t = Instant::now();
    let outcome = match &req.work {
        Err(f) => Err(Failure {
            class: f.class,
            message: f.message.clone(),
        }),
        Ok((robot, job)) => {
            // A panic in the library is a bug; it must not lose the line or stop the batch.
            match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| compute(robot, job))) {
                Ok(r) => r,
                Err(p) => Err(Failure {
                    class: ErrorClass::Inconsistent,
                    message: format!(
                        "the computation panicked ({}): this is a bug in cdpr-boundary, please report it with the request",
                        p.downcast_ref::<&str>()
                            .map(|s| s.to_string())
                            .or_else(|| p.downcast_ref::<String>().cloned())
                            .unwrap_or_else(|| "no message".into())
                    ),
                }),
            }
        }
    };
    let elapsed = timing.then(|| t.elapsed().as_secs_f64() * 1e3);
    let (doc, class) = match outcome {
        Ok(result) => (
            json!({"id": req.id, "line": req.line, "status": "ok", "result": result, "elapsed_ms": elapsed}),
            None,
        ),
        Err(f) => (
            json!({
                "id": req.id, "line": req.line, "status": "error",
                "error": {"class": class_name(f.class), "message": f.message},
                "elapsed_ms": elapsed,
            }),
            Some(f.class),
        ),
    };
    (doc.to_string(), class)
}

/// Answers every request line of `input` on `output`, one line each, in order; `progress` is
/// called after each written chunk with the summary so far. Fails only when reading the input
/// or writing the output fails (the lines already answered stay written).
///
/// ```
/// use cdpr_boundary::{run_batch, BatchOptions};
///
/// let input = "{\"id\": \"sq\", \"robot\": \"point-square\", \"slice\": {}}\nnot json\n";
/// let mut out = Vec::new();
/// let summary = run_batch(input.as_bytes(), &mut out, &BatchOptions::default(), |_| {}).unwrap();
/// assert_eq!((summary.answered, summary.bad_input), (2, 1));
/// let text = String::from_utf8(out).unwrap();
/// let lines: Vec<&str> = text.lines().collect();
/// assert!(lines[0].contains("\"id\":\"sq\"") && lines[0].contains("\"status\":\"ok\""));
/// assert!(lines[1].contains("\"class\":\"bad-input\"") && lines[1].contains("\"line\":2"));
/// ```
pub fn run_batch(
    input: impl BufRead,
    mut output: impl Write,
    opts: &BatchOptions,
    mut progress: impl FnMut(&BatchSummary),
) -> std::io::Result<BatchSummary> {
    let jobs = opts.jobs.max(1);
    let chunk = BATCH_CHUNK_PER_JOB * jobs;
    let mut summary = BatchSummary::default();
    let cache = RobotCache::default();
    let mut pending: Vec<(usize, String)> = Vec::with_capacity(chunk);
    let mut lines = input.lines().enumerate();
    loop {
        pending.clear();
        for (i, text) in lines.by_ref() {
            let text = text?;
            let trimmed = text.trim();
            if trimmed.is_empty() || trimmed.starts_with('#') {
                continue;
            }
            pending.push((i + 1, text));
            if pending.len() == chunk {
                break;
            }
        }
        if pending.is_empty() {
            break;
        }
        let answers = answer_all(&pending, jobs, opts.timing, &cache);
        for (text, class) in answers {
            output.write_all(text.as_bytes())?;
            output.write_all(b"\n")?;
            summary.answered += 1;
            match class {
                Some(ErrorClass::BadInput | ErrorClass::Io) => summary.bad_input += 1,
                Some(ErrorClass::Inconsistent | ErrorClass::Solver) => summary.internal += 1,
                None => {}
            }
        }
        output.flush()?;
        progress(&summary);
    }
    Ok(summary)
}

/// Answers a chunk of lines on `jobs` threads, in input order.
fn answer_all(
    pending: &[(usize, String)],
    jobs: usize,
    timing: bool,
    cache: &RobotCache,
) -> Vec<(String, Option<ErrorClass>)> {
    let one = |(line, text): &(usize, String)| answer(&read_request(text, *line, cache), timing);
    if jobs == 1 || pending.len() == 1 {
        return pending.iter().map(one).collect();
    }
    let next = AtomicUsize::new(0);
    let mut slots: Vec<Option<(String, Option<ErrorClass>)>> = vec![None; pending.len()];
    std::thread::scope(|s| {
        let workers: Vec<_> = (0..jobs.min(pending.len()))
            .map(|_| {
                s.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= pending.len() {
                            break;
                        }
                        done.push((i, one(&pending[i])));
                    }
                    done
                })
            })
            .collect();
        for w in workers {
            // `answer` catches the library's panics, so a worker ends normally.
            if let Ok(done) = w.join() {
                for (i, a) in done {
                    slots[i] = Some(a);
                }
            }
        }
    });
    slots
        .into_iter()
        .zip(pending)
        .map(|(a, (line, _))| {
            a.unwrap_or_else(|| {
                let doc = json!({
                    "id": Value::Null, "line": line, "status": "error",
                    "error": {"class": "internal", "message": "the worker answering this line stopped: this is a bug in cdpr-boundary"},
                    "elapsed_ms": Value::Null,
                });
                (doc.to_string(), Some(ErrorClass::Inconsistent))
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(input: &str, jobs: usize) -> (Vec<Value>, BatchSummary) {
        let mut out = Vec::new();
        let opts = BatchOptions {
            jobs,
            timing: false,
        };
        let s = run_batch(input.as_bytes(), &mut out, &opts, |_| {}).unwrap();
        let lines = String::from_utf8(out).unwrap();
        (
            lines
                .lines()
                .map(|l| serde_json::from_str(l).unwrap())
                .collect(),
            s,
        )
    }

    #[test]
    fn every_line_is_answered_in_order_and_bad_lines_name_their_cause() {
        let input = r#"{"id": "a", "robot": "point-square", "slice": {}}
# a comment

not json
{"id": 7, "robot": "point-square", "slice": {"tolerance": "fine"}}
{"id": 8, "robot": "no-such-robot", "slice": {}}
{"id": 9, "robot": "point-square", "slice": {}, "pose": {"at": [0, 0]}}
{"id": 10, "robot": "point-square", "slice": {"orientaton": [1]}}
{"id": 11, "robot": "point-square", "pose": {"at": [0.5, 0.25]}}"#;
        let (answers, summary) = run(input, 1);
        assert_eq!(answers.len(), 7);
        assert_eq!(summary.answered, 7);
        assert_eq!(summary.bad_input, 5);
        assert_eq!(summary.worst(), Some(ErrorClass::BadInput));
        let lines: Vec<u64> = answers
            .iter()
            .map(|a| a["line"].as_u64().unwrap())
            .collect();
        assert_eq!(lines, [1, 4, 5, 6, 7, 8, 9]);
        assert_eq!(answers[0]["status"], "ok");
        assert!((answers[0]["result"]["area"].as_f64().unwrap() - 4.0).abs() < 1e-9);
        assert_eq!(answers[1]["id"], Value::Null);
        assert!(answers[1]["error"]["message"]
            .as_str()
            .unwrap()
            .contains("not a JSON object"));
        assert!(answers[2]["error"]["message"]
            .as_str()
            .unwrap()
            .starts_with("slice.tolerance"));
        assert_eq!(answers[3]["error"]["class"], "bad-input");
        assert!(answers[4]["error"]["message"]
            .as_str()
            .unwrap()
            .contains("not slice and pose"));
        assert!(answers[5]["error"]["message"]
            .as_str()
            .unwrap()
            .contains("slice.orientaton: unknown field"));
        assert_eq!(answers[6]["result"]["wrench_closure"], true);
    }

    #[test]
    fn jobs_do_not_change_a_byte() {
        let input: String = (0..20)
            .map(|i| {
                format!(
                    "{{\"id\": {i}, \"robot\": \"kntu-planar\", \"slice\": {{\"orientation\": {}}}}}\n",
                    i as f64 * 3.0
                )
            })
            .collect();
        let mut one = Vec::new();
        let mut two = Vec::new();
        let o1 = BatchOptions {
            jobs: 1,
            timing: false,
        };
        let o2 = BatchOptions {
            jobs: 2,
            timing: false,
        };
        run_batch(input.as_bytes(), &mut one, &o1, |_| {}).unwrap();
        run_batch(input.as_bytes(), &mut two, &o2, |_| {}).unwrap();
        assert_eq!(one, two);
        assert_eq!(one.iter().filter(|&&b| b == b'\n').count(), 20);
    }
}
