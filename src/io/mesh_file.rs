//! Reading a mesh back (its binary STL and the JSON summary beside it), to verify it against the
//! closure LP: point containment by ray casting, distance to the surface by brute force.
//!
//! Guaranteed: containment is exact for the stored f32 triangles up to rays through an edge or a
//! vertex (a random point's ray meets none but with probability zero). Not guaranteed: the f32
//! rounding of STL moves the surface by about 1e-7 of the coordinates.

use crate::poly::point_triangle_distance;
use crate::robot::RobotKind;
use crate::verify::{orientation_triple, Classifier};
use serde::Deserialize;
use std::path::Path;

use super::read::ReadError;

/// Most buckets per axis of the (y, z) grid that point containment casts its rays through: about
/// √n for n triangles, capped so that the grid stays small next to the mesh.
const MAX_GRID_CELLS: usize = 512;

#[derive(Deserialize)]
struct SummaryIn {
    schema: String,
    robot: String,
    kind: String,
    orientation_deg: Vec<f64>,
    bounds: [[f64; 2]; 3],
    tolerance: f64,
    volume: f64,
    #[serde(default)]
    fingerprint: Option<String>,
    #[serde(default)]
    robot_file: Option<crate::robot::RobotFile>,
}

/// A mesh read back from its STL and JSON summary.
#[derive(Debug, Clone)]
pub struct MeshFile {
    /// The STL file.
    pub path: String,
    /// Robot name.
    pub robot: String,
    /// Robot kind.
    pub kind: RobotKind,
    /// Orientation, degrees, as reported.
    pub orientation_deg: Vec<f64>,
    /// The box.
    pub bounds: [[f64; 2]; 3],
    /// The tolerance the mesh was made at, metres.
    pub tolerance: f64,
    /// The volume the summary reports, m³.
    pub volume: f64,
    /// The triangles, metres.
    pub triangles: Vec<[[f64; 3]; 3]>,
    /// The robot the mesh was computed for, when its summary carries it, with its fingerprint.
    pub embedded: Option<(crate::robot::Robot, String)>,
    /// Triangles bucketed by the (y, z) cell their projection's box covers.
    grid: Vec<Vec<u32>>,
    cells: usize,
}

impl MeshFile {
    /// Reads `path` (binary STL) and the JSON summary beside it (`.json`).
    pub fn read(path: &Path) -> Result<MeshFile, ReadError> {
        let name = path.display().to_string();
        let io = |p: &Path| {
            let n = p.display().to_string();
            move |source| ReadError::Io { path: n, source }
        };
        let stl = std::fs::read(path).map_err(io(path))?;
        let json_path = path.with_extension("json");
        let text = std::fs::read_to_string(&json_path).map_err(io(&json_path))?;
        let field = |field: &str, problem: String| ReadError::Field {
            path: name.clone(),
            field: field.to_string(),
            problem,
        };
        let s: SummaryIn = serde_json::from_str(&text).map_err(|source| ReadError::Json {
            path: json_path.display().to_string(),
            source,
        })?;
        if s.schema != super::MESH_SCHEMA {
            return Err(ReadError::Schema {
                path: json_path.display().to_string(),
                found: s.schema,
                expected: super::MESH_SCHEMA,
            });
        }
        let kind = RobotKind::parse(&s.kind)
            .ok_or_else(|| field("kind", format!("`{}` is not a robot kind", s.kind)))?;
        // stl_io reads binary and ASCII STL; a truncated file is an I/O error of the reader.
        let mut cursor = std::io::Cursor::new(&stl);
        let triangles: Vec<[[f64; 3]; 3]> = stl_io::create_stl_reader(&mut cursor)
            .and_then(|reader| {
                reader
                    .map(|t| t.map(|t| t.vertices.map(|v| v.0.map(f64::from))))
                    .collect()
            })
            .map_err(|e| field("stl", format!("not a readable STL file ({e})")))?;
        if triangles.iter().flatten().flatten().any(|x| !x.is_finite()) {
            return Err(field("stl", "a vertex is not finite".into()));
        }
        let cells = ((triangles.len() as f64).sqrt() as usize).clamp(1, MAX_GRID_CELLS);
        let embedded = super::read::embedded_robot(
            &json_path.display().to_string(),
            s.fingerprint,
            s.robot_file,
        )?;
        let mut m = MeshFile {
            embedded,
            path: name,
            robot: s.robot,
            kind,
            orientation_deg: s.orientation_deg,
            bounds: s.bounds,
            tolerance: s.tolerance,
            volume: s.volume,
            triangles,
            grid: vec![Vec::new(); cells * cells],
            cells,
        };
        for (i, t) in m.triangles.iter().enumerate() {
            let (lo, hi) = (
                m.cell(t.map(|v| v[1]).into_iter().fold(f64::MAX, f64::min), 1),
                m.cell(t.map(|v| v[1]).into_iter().fold(f64::MIN, f64::max), 1),
            );
            let (zlo, zhi) = (
                m.cell(t.map(|v| v[2]).into_iter().fold(f64::MAX, f64::min), 2),
                m.cell(t.map(|v| v[2]).into_iter().fold(f64::MIN, f64::max), 2),
            );
            for y in lo..=hi {
                for z in zlo..=zhi {
                    m.grid[y * cells + z].push(i as u32);
                }
            }
        }
        Ok(m)
    }

    fn cell(&self, x: f64, axis: usize) -> usize {
        let [lo, hi] = self.bounds[axis];
        let t = ((x - lo) / (hi - lo) * self.cells as f64).floor();
        (t.max(0.0) as usize).min(self.cells - 1)
    }

    /// Whether `p` is inside: the parity of the triangles a ray from `p` along +x crosses.
    pub fn contains(&self, p: [f64; 3]) -> bool {
        let cell = &self.grid[self.cell(p[1], 1) * self.cells + self.cell(p[2], 2)];
        let mut crossings = 0;
        for &i in cell {
            let [a, b, c] = self.triangles[i as usize];
            // Barycentric coordinates of (p.y, p.z) in the triangle's (y, z) projection.
            let d = (b[1] - a[1]) * (c[2] - a[2]) - (c[1] - a[1]) * (b[2] - a[2]);
            if d == 0.0 {
                continue;
            }
            let u = ((p[1] - a[1]) * (c[2] - a[2]) - (c[1] - a[1]) * (p[2] - a[2])) / d;
            let v = ((b[1] - a[1]) * (p[2] - a[2]) - (p[1] - a[1]) * (b[2] - a[2])) / d;
            if u < 0.0 || v < 0.0 || u + v > 1.0 {
                continue;
            }
            let x = a[0] + u * (b[0] - a[0]) + v * (c[0] - a[0]);
            if x > p[0] {
                crossings += 1;
            }
        }
        crossings % 2 == 1
    }

    /// Distance from `p` to the nearest triangle, metres (every triangle is visited).
    pub fn surface_distance(&self, p: [f64; 3]) -> f64 {
        self.triangles
            .iter()
            .map(|t| point_triangle_distance(p, t))
            .fold(f64::INFINITY, f64::min)
    }
}

impl Classifier for MeshFile {
    fn dim(&self) -> usize {
        3
    }
    fn sample_box(&self) -> Vec<[f64; 2]> {
        self.bounds.to_vec()
    }
    fn inside(&self, p: &[f64]) -> bool {
        self.contains([p[0], p[1], p[2]])
    }
    fn boundary_distance(&self, p: &[f64]) -> f64 {
        self.surface_distance([p[0], p[1], p[2]])
    }
    fn position(&self, p: &[f64]) -> [f64; 3] {
        [p[0], p[1], p[2]]
    }
    fn tolerance(&self) -> f64 {
        self.tolerance
    }
    fn measure(&self) -> f64 {
        self.volume
    }
    fn orientation_deg(&self) -> [f64; 3] {
        orientation_triple(&self.orientation_deg)
    }
}
