//! Robot models: the file format (TOML or JSON), validation and the built-in robots.
//!
//! A [`Robot`] is a list of cables, each a frame anchor (`base`, world frame) and, for rigid
//! platforms, an attachment point (`platform`, platform frame). Cables are numbered 1..m in file
//! order in every output; internally they are indexed from 0.
//!
//! Guaranteed: a [`Robot`] that this module returns has finite coordinates, at least n cables
//! (n the degrees of freedom), no two identical cables, consistent force limits and a non-empty
//! box if `[bounds]` is given. Not checked: that the robot can reach wrench closure anywhere
//! (a suspended robot whose cables all pull upward is a valid model with an empty workspace).
//! Exactly n cables load too (a crane, [`Robot::can_be_wrench_closed`] false): its
//! controllable workspace is empty, its wrench-feasible workspace is what it is for.

use crate::error::ErrorClass;

pub mod caspr;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

/// Errors raised while reading or validating a robot model.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid TOML or JSON, or a field has the wrong type.
    #[error("{file}: {message}")]
    Syntax {
        /// The file.
        file: String,
        /// The parser's message (it names the field or line).
        message: String,
    },
    /// A field has a value the model cannot accept.
    #[error("{file}: field `{field}` = {value}: {reason}")]
    Invalid {
        /// The file (or built-in name).
        file: String,
        /// The field, e.g. `cables[3].base`.
        field: String,
        /// The offending value as written.
        value: String,
        /// Why it is refused.
        reason: String,
    },
    /// The file is larger than any robot file needs to be.
    #[error("{file}: {bytes} bytes, above the limit of {max} bytes for a robot file")]
    TooLarge {
        /// The file.
        file: String,
        /// Its size.
        bytes: u64,
        /// The limit.
        max: u64,
    },
    /// Neither a built-in name nor an existing file.
    #[error("robot `{name}`: no such file, and no built-in robot of that name{}; the built-in robots are {}", .suggestion.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default(), BUILTIN_NAMES.join(", "))]
    Unknown {
        /// The name or path given.
        name: String,
        /// The built-in name closest to it, when one is close (a typo).
        suggestion: Option<&'static str>,
    },
}

impl RobotError {
    /// What kind of failure this is.
    pub fn class(&self) -> ErrorClass {
        match self {
            RobotError::Io { .. } => ErrorClass::Io,
            _ => ErrorClass::BadInput,
        }
    }
}

/// How to read a CASPR model (ignored for other files).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// The bodies file (default: `NAME_bodies.xml` beside `NAME_cables.xml`).
    pub bodies: Option<std::path::PathBuf>,
    /// The cable set's id (default: the file's `default_cable_set`, or its only set).
    pub cable_set: Option<String>,
}

/// The largest robot file read, bytes: far above any real robot (a thousand cables take about
/// 100 kB) and far below what would make parsing use hundreds of megabytes.
pub const MAX_FILE_BYTES: u64 = 4 << 20;

/// The kind of robot, which fixes the degrees of freedom and the structure matrix's rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RobotKind {
    /// Rigid platform in space: 6 DOF (x, y, z and three angles).
    Spatial,
    /// Rigid platform in the plane: 3 DOF (x, y, phi).
    Planar,
    /// Point mass in space: 3 DOF.
    PointSpatial,
    /// Point mass in the plane: 2 DOF.
    PointPlanar,
}

impl RobotKind {
    /// All kinds, in documentation order.
    pub const ALL: [RobotKind; 4] = [
        RobotKind::Spatial,
        RobotKind::Planar,
        RobotKind::PointSpatial,
        RobotKind::PointPlanar,
    ];

    /// Degrees of freedom n (rows of the structure matrix).
    pub fn dof(self) -> usize {
        match self {
            RobotKind::Spatial => 6,
            RobotKind::Planar => 3,
            RobotKind::PointSpatial => 3,
            RobotKind::PointPlanar => 2,
        }
    }

    /// Number of coordinates of a point (3 in space, 2 in the plane).
    pub fn dim(self) -> usize {
        match self {
            RobotKind::Spatial | RobotKind::PointSpatial => 3,
            RobotKind::Planar | RobotKind::PointPlanar => 2,
        }
    }

    /// Whether the platform is a rigid body with attachment points (not a point mass).
    pub fn rigid(self) -> bool {
        matches!(self, RobotKind::Spatial | RobotKind::Planar)
    }

    /// How many orientation angles a user gives: 3 spatial (a, b, g), 1 planar (phi), none for
    /// point masses (they have no orientation).
    pub fn orientation_angles(self) -> usize {
        match self {
            RobotKind::Spatial => 3,
            RobotKind::Planar => 1,
            RobotKind::PointSpatial | RobotKind::PointPlanar => 0,
        }
    }

    /// The orientation `[a, b, g]` (degrees) from the [`Self::orientation_angles`] angles a user
    /// gives (planar: phi is g); `None` when their number is not that.
    pub fn orientation_from_angles(self, angles: &[f64]) -> Option<[f64; 3]> {
        match (self, angles) {
            (RobotKind::Spatial, &[a, b, g]) => Some([a, b, g]),
            (RobotKind::Planar, &[phi]) => Some([0.0, 0.0, phi]),
            (RobotKind::PointSpatial | RobotKind::PointPlanar, []) => Some([0.0; 3]),
            _ => None,
        }
    }

    /// Upper bound on the degree of every n×n minor as a polynomial in position at fixed
    /// orientation (columns scaled by cable length): 3 spatial, 2 planar, 1 point masses.
    pub fn minor_degree(self) -> usize {
        match self {
            RobotKind::Spatial => 3,
            RobotKind::Planar => 2,
            RobotKind::PointSpatial | RobotKind::PointPlanar => 1,
        }
    }

    /// The name used in files.
    pub fn as_str(self) -> &'static str {
        match self {
            RobotKind::Spatial => "spatial",
            RobotKind::Planar => "planar",
            RobotKind::PointSpatial => "point-spatial",
            RobotKind::PointPlanar => "point-planar",
        }
    }

    /// Parses the name used in files.
    pub fn parse(s: &str) -> Option<RobotKind> {
        RobotKind::ALL.into_iter().find(|k| k.as_str() == s)
    }
}

impl fmt::Display for RobotKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One cable: a frame anchor and a platform attachment, plus optional tension limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Cable {
    /// Frame anchor in the world frame, metres (z = 0 for planar kinds).
    pub base: [f64; 3],
    /// Attachment in the platform frame, metres (zero for point kinds; z = 0 for planar).
    pub platform: [f64; 3],
    /// Least tension, newtons, if given.
    pub force_min: Option<f64>,
    /// Greatest tension, newtons, if given.
    pub force_max: Option<f64>,
}

/// An axis-aligned analysis box, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// x range.
    pub x: [f64; 2],
    /// y range.
    pub y: [f64; 2],
    /// z range (spatial kinds only).
    pub z: Option<[f64; 2]>,
}

impl Bounds {
    /// The range of coordinate `axis` (0 = x, 1 = y, 2 = z).
    pub fn axis(&self, axis: usize) -> Option<[f64; 2]> {
        match axis {
            0 => Some(self.x),
            1 => Some(self.y),
            _ => self.z,
        }
    }
}

/// A validated cable robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// Short name, used in output file names.
    pub name: String,
    /// The kind of robot.
    pub kind: RobotKind,
    /// Free text.
    pub description: String,
    /// Default analysis box, if the file gives one.
    pub bounds: Option<Bounds>,
    /// The cables, in file order.
    pub cables: Vec<Cable>,
}

/// The file's fields, before validation. Public so that other formats can produce it.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// Short name.
    pub name: String,
    /// `spatial`, `planar`, `point-spatial` or `point-planar`.
    pub kind: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Optional default box.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounds: Option<BoundsFile>,
    /// The cables.
    pub cables: Vec<CableFile>,
}

/// `[bounds]` as written.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundsFile {
    /// x range.
    pub x: Vec<f64>,
    /// y range.
    pub y: Vec<f64>,
    /// z range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<Vec<f64>>,
}

/// `[[cables]]` as written.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CableFile {
    /// Frame anchor.
    pub base: Vec<f64>,
    /// Platform attachment.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platform: Option<Vec<f64>>,
    /// Least tension.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_min: Option<f64>,
    /// Greatest tension.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_max: Option<f64>,
}

fn fmt_list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
    format!("[{}]", items.join(", "))
}

impl RobotFile {
    /// Validates the fields into a [`Robot`]; `file` names the source in error messages.
    pub fn validate(&self, file: &str) -> Result<Robot, RobotError> {
        let invalid = |field: String, value: String, reason: String| RobotError::Invalid {
            file: file.to_string(),
            field,
            value,
            reason,
        };
        let kind = RobotKind::parse(&self.kind).ok_or_else(|| {
            invalid(
                "kind".into(),
                format!("{:?}", self.kind),
                "unknown kind; expected spatial, planar, point-spatial or point-planar".into(),
            )
        })?;
        if self.name.trim().is_empty() {
            return Err(invalid(
                "name".into(),
                "\"\"".into(),
                "must not be empty".into(),
            ));
        }
        let dim = kind.dim();
        let point = |field: String, v: &[f64]| -> Result<[f64; 3], RobotError> {
            if v.len() != dim {
                return Err(invalid(
                    field,
                    fmt_list(v),
                    format!(
                        "expected {dim} coordinates for kind {kind}, got {}",
                        v.len()
                    ),
                ));
            }
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return Err(invalid(
                    field,
                    fmt_list(v),
                    format!("coordinate {x} is not a finite number"),
                ));
            }
            let mut p = [0.0; 3];
            p[..dim].copy_from_slice(v);
            Ok(p)
        };
        let mut cables = Vec::with_capacity(self.cables.len());
        for (i, c) in self.cables.iter().enumerate() {
            let base = point(format!("cables[{}].base", i + 1), &c.base)?;
            let platform = match (&c.platform, kind.rigid()) {
                (Some(p), true) => point(format!("cables[{}].platform", i + 1), p)?,
                (None, true) => {
                    return Err(invalid(
                        format!("cables[{}].platform", i + 1),
                        "(missing)".into(),
                        format!("kind {kind} needs a platform attachment for every cable"),
                    ))
                }
                (Some(p), false) => {
                    return Err(invalid(
                        format!("cables[{}].platform", i + 1),
                        fmt_list(p),
                        format!("kind {kind} is a point mass: omit `platform`"),
                    ))
                }
                (None, false) => [0.0; 3],
            };
            for (name, v) in [("force_min", c.force_min), ("force_max", c.force_max)] {
                if let Some(x) = v {
                    if !x.is_finite() || x < 0.0 {
                        return Err(invalid(
                            format!("cables[{}].{name}", i + 1),
                            format!("{x}"),
                            "must be a finite number >= 0".into(),
                        ));
                    }
                }
            }
            if let (Some(lo), Some(hi)) = (c.force_min, c.force_max) {
                if lo > hi {
                    return Err(invalid(
                        format!("cables[{}].force_max", i + 1),
                        format!("{hi}"),
                        format!("is below force_min = {lo}"),
                    ));
                }
            }
            cables.push(Cable {
                base,
                platform,
                force_min: c.force_min,
                force_max: c.force_max,
            });
        }
        let n = kind.dof();
        if cables.len() < n {
            return Err(invalid(
                "cables".into(),
                format!("{} cables", cables.len()),
                format!(
                    "a {kind} robot has {n} DOF and needs at least {n} cables: {n} for a suspended robot (its wrench-feasible workspace, gravity acting as one more cable), {} for a wrench-closed pose",
                    n + 1
                ),
            ));
        }
        for i in 0..cables.len() {
            for j in 0..i {
                if cables[i].base == cables[j].base && cables[i].platform == cables[j].platform {
                    return Err(invalid(
                        format!("cables[{}]", i + 1),
                        format!(
                            "base {} platform {}",
                            fmt_list(&cables[i].base[..dim]),
                            fmt_list(&cables[i].platform[..dim])
                        ),
                        format!("is identical to cable {}", j + 1),
                    ));
                }
            }
        }
        let bounds = match &self.bounds {
            None => None,
            Some(b) => {
                let range = |name: &str, v: &[f64]| -> Result<[f64; 2], RobotError> {
                    let field = format!("bounds.{name}");
                    if v.len() != 2 {
                        return Err(invalid(field, fmt_list(v), "expected [min, max]".into()));
                    }
                    if !(v[0].is_finite() && v[1].is_finite() && v[0] < v[1]) {
                        return Err(invalid(
                            field,
                            fmt_list(v),
                            "expected finite numbers with min < max".into(),
                        ));
                    }
                    Ok([v[0], v[1]])
                };
                let z = match (&b.z, dim) {
                    (Some(z), 3) => Some(range("z", z)?),
                    (Some(z), _) => {
                        return Err(invalid(
                            "bounds.z".into(),
                            fmt_list(z),
                            format!("kind {kind} is planar: omit bounds.z"),
                        ))
                    }
                    (None, _) => None,
                };
                Some(Bounds {
                    x: range("x", &b.x)?,
                    y: range("y", &b.y)?,
                    z,
                })
            }
        };
        Ok(Robot {
            name: self.name.clone(),
            kind,
            description: self.description.clone(),
            bounds,
            cables,
        })
    }
}

impl Robot {
    /// Parses a robot from TOML text (`file` names it in error messages).
    pub fn from_toml_str(text: &str, file: &str) -> Result<Robot, RobotError> {
        let raw: RobotFile = toml::from_str(text).map_err(|e| RobotError::Syntax {
            file: file.to_string(),
            message: one_line(&e.to_string()),
        })?;
        raw.validate(file)
    }

    /// Parses a robot from JSON text with the same fields as the TOML format.
    pub fn from_json_str(text: &str, file: &str) -> Result<Robot, RobotError> {
        let syntax = |e: serde_json::Error| RobotError::Syntax {
            file: file.to_string(),
            message: one_line(&e.to_string()),
        };
        let value: serde_json::Value = serde_json::from_str(text).map_err(syntax)?;
        // serde_json's type errors give a line and column but no field: find the field.
        if let Some((field, value, expected)) = json_type_error(&value) {
            return Err(RobotError::Invalid {
                file: file.to_string(),
                field,
                value,
                reason: format!("expected {expected}"),
            });
        }
        let raw: RobotFile = serde_json::from_value(value).map_err(syntax)?;
        raw.validate(file)
    }

    /// Reads a robot file: JSON if the name ends in `.json` (or the text starts with `{`), else TOML.
    pub fn from_file(path: &Path) -> Result<Robot, RobotError> {
        let file = path.display().to_string();
        let io = |source| RobotError::Io {
            file: file.clone(),
            source,
        };
        // Refuse an oversized file before reading it: a robot of 20 000 cables is under 2 MB.
        let bytes = std::fs::metadata(path).map_err(io)?.len();
        if bytes > MAX_FILE_BYTES {
            return Err(RobotError::TooLarge {
                file,
                bytes,
                max: MAX_FILE_BYTES,
            });
        }
        let text = std::fs::read_to_string(path).map_err(io)?;
        let is_json = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"))
            || text.trim_start().starts_with('{');
        if is_json {
            Robot::from_json_str(&text, &file)
        } else {
            Robot::from_toml_str(&text, &file)
        }
    }

    /// A built-in robot by name, or else a file at that path (TOML, JSON, or a CASPR
    /// `NAME_cables.xml` with its bodies file beside it and its default cable set).
    ///
    /// ```
    /// use cdpr_boundary::Robot;
    ///
    /// let robot = Robot::load("ipanema1").unwrap();
    /// assert_eq!((robot.cable_count(), robot.dof()), (8, 6));
    /// let e = Robot::load("ipanemma1").unwrap_err().to_string();
    /// assert!(e.contains("did you mean `ipanema1`?"), "{e}");
    /// ```
    pub fn load(name_or_path: &str) -> Result<Robot, RobotError> {
        Robot::load_with(name_or_path, &LoadOptions::default())
    }

    /// [`Robot::load`] with the CASPR options.
    pub fn load_with(name_or_path: &str, opts: &LoadOptions) -> Result<Robot, RobotError> {
        if let Some(r) = builtin(name_or_path) {
            return Ok(r);
        }
        let path = Path::new(name_or_path);
        if !path.exists() {
            return Err(RobotError::Unknown {
                name: name_or_path.to_string(),
                suggestion: closest_builtin(name_or_path),
            });
        }
        let xml = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("xml"));
        if xml {
            let file = path.display().to_string();
            caspr::import(path, opts.bodies.as_deref(), opts.cable_set.as_deref())?.validate(&file)
        } else {
            Robot::from_file(path)
        }
    }

    /// Degrees of freedom n.
    pub fn dof(&self) -> usize {
        self.kind.dof()
    }

    /// Number of cables m.
    pub fn cable_count(&self) -> usize {
        self.cables.len()
    }

    /// Whether any pose can be wrench-closed: that takes m ≥ n + 1 cables. A robot with exactly
    /// n cables (a suspended crane such as NIST RoboCrane, or a point mass hung from three
    /// anchors) loads, and its controllable workspace is empty: n columns have no strictly
    /// positive null vector. Its wrench-feasible workspace (a payload's weight, tension limits)
    /// is not empty, and [`crate::compute_feasible_slice`] answers it.
    pub fn can_be_wrench_closed(&self) -> bool {
        self.cable_count() > self.dof()
    }

    /// A fingerprint of the robot's geometry and limits: FNV-1a (64 bits, as 16 hex digits) over
    /// its kind and, per cable in order, the bits of its anchor, its platform point (rigid kinds)
    /// and its tension limits. Name, description and bounds do not enter it: two files that
    /// describe the same cables have the same fingerprint, and any change of a cable changes it.
    pub fn fingerprint(&self) -> String {
        const PRIME: u64 = 0x0000_0100_0000_01b3;
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |bytes: &[u8]| {
            for &b in bytes {
                h ^= u64::from(b);
                h = h.wrapping_mul(PRIME);
            }
        };
        eat(self.kind.as_str().as_bytes());
        let dim = self.kind.dim();
        // -0.0 and 0.0 are the same coordinate.
        let bits = |x: f64| (x + 0.0).to_bits().to_le_bytes();
        for c in &self.cables {
            eat(b"|");
            for &x in &c.base[..dim] {
                eat(&bits(x));
            }
            if self.kind.rigid() {
                for &x in &c.platform[..dim] {
                    eat(&bits(x));
                }
            }
            for limit in [c.force_min, c.force_max] {
                match limit {
                    Some(v) => {
                        eat(b"s");
                        eat(&bits(v));
                    }
                    None => eat(b"n"),
                }
            }
        }
        format!("{h:016x}")
    }

    /// The file form of this robot (for writing it back as TOML or JSON).
    pub fn to_file(&self) -> RobotFile {
        let dim = self.kind.dim();
        RobotFile {
            name: self.name.clone(),
            kind: self.kind.as_str().to_string(),
            description: self.description.clone(),
            bounds: self.bounds.map(|b| BoundsFile {
                x: b.x.to_vec(),
                y: b.y.to_vec(),
                z: b.z.map(|z| z.to_vec()),
            }),
            cables: self
                .cables
                .iter()
                .map(|c| CableFile {
                    base: c.base[..dim].to_vec(),
                    platform: self.kind.rigid().then(|| c.platform[..dim].to_vec()),
                    force_min: c.force_min,
                    force_max: c.force_max,
                })
                .collect(),
        }
    }

    /// This robot as TOML text (the file format).
    pub fn to_toml(&self) -> String {
        // Serializing plain strings, numbers and arrays cannot fail.
        toml::to_string(&self.to_file()).unwrap_or_default()
    }

    /// The bounding box of the frame anchors, per axis.
    pub fn anchor_box(&self) -> [[f64; 2]; 3] {
        let mut b = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
        for c in &self.cables {
            for (k, bk) in b.iter_mut().enumerate() {
                bk[0] = bk[0].min(c.base[k]);
                bk[1] = bk[1].max(c.base[k]);
            }
        }
        b
    }
}

/// The first field of a JSON robot file whose value has the wrong type: `(field, value,
/// expected)`, e.g. `("cables[0].base", "\"a\"", "a list of numbers")`.
fn json_type_error(v: &serde_json::Value) -> Option<(String, String, &'static str)> {
    use serde_json::Value;
    let numbers = |v: &Value| v.as_array().is_some_and(|a| a.iter().all(Value::is_number));
    let show = |v: &Value| {
        let t = v.to_string();
        if t.len() > 60 {
            format!(
                "{}…",
                &t[..t.char_indices().nth(57).map_or(t.len(), |c| c.0)]
            )
        } else {
            t
        }
    };
    let Some(top) = v.as_object() else {
        return Some((
            "(top level)".into(),
            show(v),
            "an object with the robot's fields",
        ));
    };
    for (key, want) in [
        ("name", "a string"),
        ("kind", "a string"),
        ("description", "a string"),
    ] {
        if let Some(x) = top.get(key) {
            if !x.is_string() {
                return Some((key.into(), show(x), want));
            }
        }
    }
    if let Some(b) = top.get("bounds") {
        let Some(b) = b.as_object() else {
            return Some(("bounds".into(), show(b), "a table with x, y (and z) ranges"));
        };
        for (k, x) in b {
            if !numbers(x) {
                return Some((format!("bounds.{k}"), show(x), "a list of two numbers"));
            }
        }
    }
    if let Some(c) = top.get("cables") {
        let Some(list) = c.as_array() else {
            return Some(("cables".into(), show(c), "a list of cables"));
        };
        for (i, cable) in list.iter().enumerate() {
            let Some(obj) = cable.as_object() else {
                return Some((
                    format!("cables[{i}]"),
                    show(cable),
                    "a table with base, platform",
                ));
            };
            for (k, x) in obj {
                let ok = match k.as_str() {
                    "base" | "platform" => numbers(x),
                    "force_min" | "force_max" => x.is_number(),
                    _ => true,
                };
                if !ok {
                    let want = if k.starts_with("force") {
                        "a number (newtons)"
                    } else {
                        "a list of numbers"
                    };
                    return Some((format!("cables[{i}].{k}"), show(x), want));
                }
            }
        }
    }
    None
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The name of the default robot.
pub const DEFAULT_ROBOT: &str = "kntu8";

/// The built-in name within two edits (insertions, deletions, substitutions; case ignored) of
/// `name`, the closest first; `None` if none is that close.
pub fn closest_builtin(name: &str) -> Option<&'static str> {
    let name = name.to_ascii_lowercase();
    BUILTIN_NAMES
        .iter()
        .map(|b| (edit_distance(&name, b), *b))
        .filter(|&(d, _)| d <= 2)
        .min()
        .map(|(_, b)| b)
}

/// Levenshtein distance between two strings, by characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// The names of the built-in robots.
pub const BUILTIN_NAMES: [&str; 7] = [
    "kntu8",
    "ipanema1",
    "kntu-planar",
    "point-triangle",
    "point-square",
    "point-tetra",
    "point-cube",
];

/// The TOML text of a built-in robot (the same text as `examples/robots/<name>.toml`).
pub fn builtin_toml(name: &str) -> Option<&'static str> {
    Some(match name {
        "kntu8" => include_str!("../../examples/robots/kntu8.toml"),
        "ipanema1" => include_str!("../../examples/robots/ipanema1.toml"),
        "kntu-planar" => include_str!("../../examples/robots/kntu-planar.toml"),
        "point-triangle" => include_str!("../../examples/robots/point-triangle.toml"),
        "point-square" => include_str!("../../examples/robots/point-square.toml"),
        "point-tetra" => include_str!("../../examples/robots/point-tetra.toml"),
        "point-cube" => include_str!("../../examples/robots/point-cube.toml"),
        _ => return None,
    })
}

/// A built-in robot by name.
pub fn builtin(name: &str) -> Option<Robot> {
    let text = builtin_toml(name)?;
    // The built-in files are checked by the tests, so this cannot fail on a release.
    Robot::from_toml_str(text, name).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_parses() {
        for name in BUILTIN_NAMES {
            let text = builtin_toml(name).expect("listed");
            let r = Robot::from_toml_str(text, name).expect("valid");
            assert_eq!(r.name, name);
            assert!(r.cables.len() > r.dof());
        }
    }

    #[test]
    fn toml_round_trip() {
        for name in BUILTIN_NAMES {
            let r = builtin(name).unwrap();
            let back = Robot::from_toml_str(&r.to_toml(), "x").unwrap();
            assert_eq!(r, back);
            let json = serde_json::to_string(&r.to_file()).unwrap();
            assert_eq!(Robot::from_json_str(&json, "x").unwrap(), r);
        }
    }

    #[test]
    fn wrong_coordinate_count_names_field() {
        let t = "name='a'\nkind='point-planar'\n[[cables]]\nbase=[0,0]\n[[cables]]\nbase=[1,0]\n[[cables]]\nbase=[0,1,2]\n";
        let e = Robot::from_toml_str(t, "f.toml").unwrap_err().to_string();
        assert!(
            e.contains("f.toml") && e.contains("cables[3].base") && e.contains("[0, 1, 2]"),
            "{e}"
        );
    }

    #[test]
    fn too_few_cables() {
        let t = "name='a'\nkind='point-planar'\n[[cables]]\nbase=[0,0]\n";
        let e = Robot::from_toml_str(t, "f.toml").unwrap_err().to_string();
        assert!(
            e.contains("f.toml") && e.contains("1 cables") && e.contains("at least 2 cables"),
            "{e}"
        );
    }

    #[test]
    fn n_cables_load_as_a_suspended_robot_that_cannot_be_closed() {
        let t = "name='a'\nkind='point-planar'\n[[cables]]\nbase=[0,0]\n[[cables]]\nbase=[1,0]\n";
        let r = Robot::from_toml_str(t, "f.toml").unwrap();
        assert!(!r.can_be_wrench_closed());
        let t3 = format!("{t}[[cables]]\nbase=[0,1]\n");
        assert!(Robot::from_toml_str(&t3, "f.toml")
            .unwrap()
            .can_be_wrench_closed());
    }

    #[test]
    fn unknown_names_suggest_the_closest_builtin() {
        assert_eq!(closest_builtin("kntu9"), Some("kntu8"));
        assert_eq!(closest_builtin("IPANEMA1"), Some("ipanema1"));
        assert_eq!(closest_builtin("point-cub"), Some("point-cube"));
        assert_eq!(closest_builtin("something-else"), None);
        let e = Robot::load("kntu-planr").unwrap_err().to_string();
        assert!(e.contains("did you mean `kntu-planar`?"), "{e}");
        assert!(e.contains("kntu8, "), "{e}");
        let e = Robot::load("zzz").unwrap_err().to_string();
        assert!(!e.contains("did you mean"), "{e}");
    }
}
