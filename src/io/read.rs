//! Reading a slice back from its JSON file (`cdpr-boundary/slice/1`), for `compare` and for
//! verifying a stored slice against the closure LP.
//!
//! Read: the method, robot, kind, plane, box, tolerance, the minors' cable sets, and the
//! workspace's regions with their labelled arcs. Not read: branches, intersections and
//! sub-robots (a comparison and a verification need only the union's boundary). Guaranteed: a
//! file that parses has a known schema, finite coordinates, two distinct free axes, a positive
//! tolerance and every arc label naming a minor of the file or a box side; anything else is a
//! [`ReadError`] naming the file and the field.

use crate::feasible::Required;
use crate::robot::{Robot, RobotFile, RobotKind};
use crate::slice::arrangement::{Arc, ArcLabel, BoxSide, Region, Regions};
use crate::slice::Axis;
use crate::verify::Classifier;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

use super::json::SLICE_SCHEMA;

/// Errors reading a slice file.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file cannot be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The file is larger than [`MAX_SLICE_FILE_BYTES`].
    #[error("{path}: {bytes} bytes, above the limit of {max} bytes for a slice file")]
    TooLarge {
        /// The file.
        path: String,
        /// Its size.
        bytes: u64,
        /// The limit.
        max: u64,
    },
    /// Not JSON, or JSON of another shape.
    #[error("{path}: not a slice JSON file: {source}")]
    Json {
        /// The file.
        path: String,
        /// The parser's message (with line and column).
        #[source]
        source: serde_json::Error,
    },
    /// Another schema (a mesh, a future version).
    #[error("{path}: schema `{found}` is not `{expected}`")]
    Schema {
        /// The file.
        path: String,
        /// What the file says.
        found: String,
        /// What this version reads.
        expected: &'static str,
    },
    /// A sampled slice (grid or rays) has no labelled boundary to compare.
    #[error("{path}: method `{method}` is a sampled slice; only traced slices (method `trace`) have an exact, labelled boundary")]
    Sampled {
        /// The file.
        path: String,
        /// Its method.
        method: String,
    },
    /// A field has a value this version cannot use.
    #[error("{path}: field `{field}`: {problem}")]
    Field {
        /// The file.
        path: String,
        /// The field, as a JSON path.
        field: String,
        /// What is wrong with it.
        problem: String,
    },
}

impl ReadError {
    /// What kind of failure this is: I/O, or bad input for everything else.
    pub fn class(&self) -> crate::error::ErrorClass {
        match self {
            ReadError::Io { .. } => crate::error::ErrorClass::Io,
            _ => crate::error::ErrorClass::BadInput,
        }
    }
}

/// Slice files larger than this are refused before parsing: a slice at the finest accepted
/// tolerance is a few tens of megabytes.
pub const MAX_SLICE_FILE_BYTES: u64 = 256 << 20;

#[derive(Deserialize)]
struct ArcIn {
    minor: Option<usize>,
    #[serde(default)]
    facet: Option<usize>,
    #[serde(rename = "box")]
    side: Option<String>,
    points: Vec<[f64; 2]>,
}

#[derive(Deserialize)]
struct RegionIn {
    area: f64,
    outer: Vec<ArcIn>,
    holes: Vec<Vec<ArcIn>>,
}

#[derive(Deserialize)]
struct MinorIn {
    id: usize,
    cables: Vec<usize>,
}

#[derive(Deserialize)]
struct FacetIn {
    id: usize,
    cables: Vec<usize>,
    sign: i8,
}

#[derive(Deserialize)]
struct FeasibleIn {
    limits: Vec<[f64; 2]>,
    wrenches: Vec<Vec<f64>>,
    wrench_box: Vec<[f64; 2]>,
    weight: Vec<f64>,
}

#[derive(Deserialize)]
struct WorkspaceIn {
    area: f64,
    regions: Vec<RegionIn>,
}

#[derive(Deserialize)]
struct PlaneIn {
    axes: [String; 2],
    fixed: BTreeMap<String, f64>,
    orientation_deg: Vec<f64>,
}

#[derive(Deserialize)]
struct SchemaIn {
    schema: String,
    method: String,
}

#[derive(Deserialize)]
struct SliceIn {
    robot: String,
    #[serde(default)]
    fingerprint: Option<String>,
    #[serde(default)]
    robot_file: Option<RobotFile>,
    kind: String,
    plane: PlaneIn,
    bounds: BTreeMap<String, [f64; 2]>,
    tolerance: f64,
    #[serde(default)]
    minors: Vec<MinorIn>,
    #[serde(default)]
    facets: Vec<FacetIn>,
    #[serde(default)]
    feasible: Option<FeasibleIn>,
    workspace: WorkspaceIn,
}

/// A traced slice read back from its JSON file.
#[derive(Debug, Clone, PartialEq)]
pub struct SliceFile {
    /// Where it was read from (for messages).
    pub path: String,
    /// Robot name.
    pub robot: String,
    /// Robot kind.
    pub kind: RobotKind,
    /// The two free axes, in drawing order.
    pub axes: [Axis; 2],
    /// The fixed axis and value (spatial kinds).
    pub fixed: Option<(Axis, f64)>,
    /// Orientation, degrees, as reported (`[a, b, g]`, `[phi]` or `[]`).
    pub orientation_deg: Vec<f64>,
    /// The box in the free axes.
    pub bounds: [[f64; 2]; 2],
    /// The tolerance the slice was traced at, metres.
    pub tolerance: f64,
    /// Per minor id, its cables (1-based); for a wrench-feasible slice, per facet id its cables
    /// (and [`SliceFile::facet_signs`] its side).
    pub minor_cables: Vec<Vec<usize>>,
    /// A wrench-feasible slice (`method: "feasible"`): its limits and required set, which
    /// `verify` checks with the tension LP; `None` for a controllable slice.
    pub feasible: Option<Required>,
    /// Per facet id, its side (+1 or −1); empty for a controllable slice.
    pub facet_signs: Vec<i8>,
    /// The workspace (corners are not stored in the file and are left empty).
    pub workspace: Regions,
    /// The robot the slice was computed for, when the file carries it (files written since the
    /// robot was embedded), with its fingerprint.
    pub embedded: Option<(Robot, String)>,
}

/// The robot a slice, mesh or pose file carries: `robot_file` validated into a [`Robot`] whose
/// fingerprint must be the file's `fingerprint`. `None` for files without one.
pub(crate) fn embedded_robot(
    path: &str,
    fingerprint: Option<String>,
    file: Option<RobotFile>,
) -> Result<Option<(Robot, String)>, ReadError> {
    let field = |field: &str, problem: String| ReadError::Field {
        path: path.to_string(),
        field: field.to_string(),
        problem,
    };
    match (file, fingerprint) {
        (None, None) => Ok(None),
        (Some(f), Some(fp)) => {
            let robot = f
                .validate(path)
                .map_err(|e| field("robot_file", e.to_string()))?;
            let own = robot.fingerprint();
            if own != fp {
                return Err(field(
                    "fingerprint",
                    format!("{fp} is not the embedded robot's ({own}): the file was edited"),
                ));
            }
            Ok(Some((robot, fp)))
        }
        (Some(_), None) => Err(field("fingerprint", "missing beside robot_file".into())),
        (None, Some(_)) => Err(field("robot_file", "missing beside fingerprint".into())),
    }
}

impl SliceFile {
    /// Reads a slice JSON file.
    pub fn read(path: &Path) -> Result<SliceFile, ReadError> {
        let name = path.display().to_string();
        let io = |source| ReadError::Io {
            path: name.clone(),
            source,
        };
        let bytes = std::fs::metadata(path).map_err(io)?.len();
        if bytes > MAX_SLICE_FILE_BYTES {
            return Err(ReadError::TooLarge {
                path: name,
                bytes,
                max: MAX_SLICE_FILE_BYTES,
            });
        }
        let text = std::fs::read_to_string(path).map_err(io)?;
        SliceFile::from_json_str(&text, &name)
    }

    /// Parses the text of a slice JSON file; `path` names it in messages.
    pub fn from_json_str(text: &str, path: &str) -> Result<SliceFile, ReadError> {
        let json = |source| ReadError::Json {
            path: path.to_string(),
            source,
        };
        let field = |field: &str, problem: String| ReadError::Field {
            path: path.to_string(),
            field: field.to_string(),
            problem,
        };
        let head: SchemaIn = serde_json::from_str(text).map_err(json)?;
        if head.schema != SLICE_SCHEMA {
            return Err(ReadError::Schema {
                path: path.to_string(),
                found: head.schema,
                expected: SLICE_SCHEMA,
            });
        }
        let is_feasible = head.method == "feasible";
        if head.method != "trace" && !is_feasible {
            return Err(ReadError::Sampled {
                path: path.to_string(),
                method: head.method,
            });
        }
        let s: SliceIn = serde_json::from_str(text).map_err(json)?;
        let kind = RobotKind::parse(&s.kind)
            .ok_or_else(|| field("kind", format!("`{}` is not a robot kind", s.kind)))?;
        let axis = |name: &str, at: &str| {
            Axis::parse(name).ok_or_else(|| field(at, format!("`{name}` is not x, y or z")))
        };
        let axes = [
            axis(&s.plane.axes[0], "plane.axes[0]")?,
            axis(&s.plane.axes[1], "plane.axes[1]")?,
        ];
        if axes[0] == axes[1] {
            return Err(field("plane.axes", format!("both axes are {}", axes[0])));
        }
        let fixed = match s.plane.fixed.iter().next() {
            None => None,
            Some((a, &v)) => {
                if s.plane.fixed.len() > 1 {
                    return Err(field("plane.fixed", "more than one fixed axis".into()));
                }
                let a = axis(a, "plane.fixed")?;
                if !v.is_finite() || axes.contains(&a) {
                    return Err(field("plane.fixed", format!("{a} = {v}")));
                }
                Some((a, v))
            }
        };
        let mut bounds = [[0.0; 2]; 2];
        for (i, a) in axes.iter().enumerate() {
            let b = s
                .bounds
                .get(a.name())
                .ok_or_else(|| field("bounds", format!("no range for {a}")))?;
            if !(b[0].is_finite() && b[1].is_finite() && b[0] < b[1]) {
                return Err(field(
                    &format!("bounds.{a}"),
                    format!("[{}, {}] is not a range", b[0], b[1]),
                ));
            }
            bounds[i] = *b;
        }
        if !(s.tolerance.is_finite() && s.tolerance > 0.0) {
            return Err(field(
                "tolerance",
                format!("{} is not positive", s.tolerance),
            ));
        }
        if s.plane.orientation_deg.iter().any(|v| !v.is_finite()) {
            return Err(field("plane.orientation_deg", "not finite".into()));
        }
        let mut minor_cables = vec![Vec::new(); s.minors.len()];
        let mut facet_signs = Vec::new();
        let feasible = match (is_feasible, &s.feasible) {
            (false, _) => None,
            (true, None) => return Err(field("feasible", "missing".into())),
            (true, Some(f)) => {
                let n = f.weight.len();
                if f.wrenches.is_empty()
                    || f.wrenches.iter().any(|w| w.len() != n)
                    || f.wrench_box.len() != n
                    || f.limits
                        .iter()
                        .any(|l| !(l[0] >= 0.0 && l[0] < l[1] && l[1].is_finite()))
                    || f.wrenches
                        .iter()
                        .flatten()
                        .chain(&f.weight)
                        .any(|v| !v.is_finite())
                {
                    return Err(field(
                        "feasible",
                        "limits, wrenches, wrench_box and weight do not describe a required set"
                            .into(),
                    ));
                }
                Some(Required {
                    limits: f.limits.clone(),
                    points: f.wrenches.clone(),
                    range: f.wrench_box.clone(),
                    weight: f.weight.clone(),
                })
            }
        };
        if is_feasible {
            minor_cables = vec![Vec::new(); s.facets.len()];
            for (i, f) in s.facets.iter().enumerate() {
                if f.id != i {
                    return Err(field(
                        &format!("facets[{i}].id"),
                        format!("{} where {i} was expected", f.id),
                    ));
                }
                minor_cables[i] = f.cables.clone();
                facet_signs.push(f.sign);
            }
        }
        for (i, m) in s.minors.iter().enumerate() {
            if m.id != i {
                return Err(field(
                    &format!("minors[{i}].id"),
                    format!("{} where {i} was expected", m.id),
                ));
            }
            minor_cables[i] = m.cables.clone();
        }
        let arc = |a: &ArcIn, at: &str| -> Result<Arc, ReadError> {
            let named = if is_feasible { a.facet } else { a.minor };
            if is_feasible == a.minor.is_some() && (a.minor.is_some() || a.facet.is_some()) {
                return Err(field(
                    at,
                    format!(
                        "a {} slice's arcs name a `{}`",
                        head.method,
                        if is_feasible { "facet" } else { "minor" }
                    ),
                ));
            }
            let label = match (named, a.side.as_deref()) {
                (Some(k), None) if k < minor_cables.len() => ArcLabel::Minor(k),
                (Some(k), None) => {
                    return Err(field(&format!("{at}.minor"), format!("no minor {k}")));
                }
                (None, Some(b)) => ArcLabel::Box(
                    BoxSide::CCW
                        .into_iter()
                        .find(|s| s.as_str() == b)
                        .ok_or_else(|| field(&format!("{at}.box"), format!("`{b}`")))?,
                ),
                _ => {
                    return Err(field(
                        at,
                        format!(
                            "needs exactly one of `{}` and `box`",
                            if is_feasible { "facet" } else { "minor" }
                        ),
                    ))
                }
            };
            if a.points.len() < 2 || a.points.iter().flatten().any(|v| !v.is_finite()) {
                return Err(field(
                    &format!("{at}.points"),
                    "fewer than two points, or not finite".into(),
                ));
            }
            Ok(Arc {
                label,
                points: a.points.clone(),
            })
        };
        let mut regions = Vec::with_capacity(s.workspace.regions.len());
        for (r, reg) in s.workspace.regions.iter().enumerate() {
            let at = format!("workspace.regions[{r}]");
            let outer = reg
                .outer
                .iter()
                .enumerate()
                .map(|(i, a)| arc(a, &format!("{at}.outer[{i}]")))
                .collect::<Result<Vec<_>, _>>()?;
            let mut holes = Vec::with_capacity(reg.holes.len());
            for (h, hole) in reg.holes.iter().enumerate() {
                holes.push(
                    hole.iter()
                        .enumerate()
                        .map(|(i, a)| arc(a, &format!("{at}.holes[{h}][{i}]")))
                        .collect::<Result<Vec<_>, _>>()?,
                );
            }
            if outer.is_empty() {
                return Err(field(&format!("{at}.outer"), "empty".into()));
            }
            regions.push(Region {
                outer,
                holes,
                area: reg.area,
            });
        }
        let embedded = embedded_robot(path, s.fingerprint, s.robot_file)?;
        Ok(SliceFile {
            embedded,
            path: path.to_string(),
            robot: s.robot,
            kind,
            axes,
            fixed,
            orientation_deg: s.plane.orientation_deg,
            bounds,
            tolerance: s.tolerance,
            minor_cables,
            feasible,
            facet_signs,
            workspace: Regions {
                regions,
                area: s.workspace.area,
                corners: Vec::new(),
            },
        })
    }

    /// The 3-D position of a point of the slice plane (free-axis coordinates).
    pub fn position(&self, p: [f64; 2]) -> [f64; 3] {
        let mut q = [0.0; 3];
        q[self.axes[0].index()] = p[0];
        q[self.axes[1].index()] = p[1];
        if let Some((a, v)) = self.fixed {
            q[a.index()] = v;
        }
        q
    }
}

impl Classifier for SliceFile {
    fn dim(&self) -> usize {
        2
    }
    fn sample_box(&self) -> Vec<[f64; 2]> {
        self.bounds.to_vec()
    }
    fn inside(&self, p: &[f64]) -> bool {
        self.workspace.contains([p[0], p[1]])
    }
    fn boundary_distance(&self, p: &[f64]) -> f64 {
        self.workspace.boundary_distance([p[0], p[1]])
    }
    fn position(&self, p: &[f64]) -> [f64; 3] {
        SliceFile::position(self, [p[0], p[1]])
    }
    fn tolerance(&self) -> f64 {
        self.tolerance
    }
    fn measure(&self) -> f64 {
        self.workspace.area
    }
    fn required(&self) -> Option<&Required> {
        self.feasible.as_ref()
    }
    fn orientation_deg(&self) -> [f64; 3] {
        crate::verify::orientation_triple(&self.orientation_deg)
    }
}
