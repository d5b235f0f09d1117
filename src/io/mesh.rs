//! Mesh writers: binary STL (f32, metres) and the JSON summary (`cdpr-boundary/mesh/1`).

use super::json::write_json;
use crate::mesh::{Mesh, PatchLabel};
use serde::Serialize;
use std::io::{self, Write};

/// The mesh summary JSON schema identifier.
pub const MESH_SCHEMA: &str = "cdpr-boundary/mesh/1";

/// Writes the mesh as binary STL: an 80-byte header naming the robot, the triangle count, and
/// per triangle its unit normal and three vertices as little-endian f32 in metres (STL has no
/// other precision; the vertices are exact in f64, see [`Mesh`]).
pub fn write_stl(mesh: &Mesh, mut w: impl Write) -> io::Result<()> {
    let mut header = [b' '; 80];
    let title = format!("cdpr-boundary mesh of {} (metres)", mesh.robot);
    for (h, b) in header.iter_mut().zip(title.bytes()) {
        *h = b;
    }
    w.write_all(&header)?;
    w.write_all(&(mesh.triangles.len() as u32).to_le_bytes())?;
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let n = if len > 0.0 {
            n.map(|x| x / len)
        } else {
            [0.0; 3]
        };
        for x in n.iter().chain(a.iter()).chain(b.iter()).chain(c.iter()) {
            w.write_all(&(*x as f32).to_le_bytes())?;
        }
        w.write_all(&[0, 0])?;
    }
    Ok(())
}

#[derive(Serialize)]
struct PatchJson {
    #[serde(skip_serializing_if = "Option::is_none")]
    minor: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    cables: Option<Vec<usize>>,
    #[serde(rename = "box", skip_serializing_if = "Option::is_none")]
    side: Option<&'static str>,
    area: f64,
}

#[derive(Serialize)]
struct ComponentJson {
    triangles: usize,
    euler_characteristic: i64,
}

#[derive(Serialize)]
struct MeshStatsJson {
    cells: [usize; 3],
    surface_tetrahedra: usize,
    unresolved_cells: usize,
    chamfered_corners: usize,
    ambiguous_edges: usize,
    crowded_faces: usize,
    retries: usize,
    max_deviation: f64,
    elapsed_ms: Option<f64>,
}

#[derive(Serialize)]
struct MeshJson<'a> {
    schema: &'static str,
    robot: &'a str,
    kind: &'static str,
    orientation_deg: &'a [f64],
    bounds: [[f64; 2]; 3],
    tolerance: f64,
    volume: f64,
    surface_area: f64,
    vertices: usize,
    triangles: usize,
    components: Vec<ComponentJson>,
    creases: usize,
    corners: usize,
    patches: Vec<PatchJson>,
    stats: MeshStatsJson,
}

/// Writes the mesh's summary as JSON (schema [`MESH_SCHEMA`]): robot, orientation, box,
/// tolerance, volume, surface area, counts, components with their Euler characteristic, the
/// patches (minor and cables, or box face, with areas) and stats. `timing` false writes
/// `stats.elapsed_ms` as null.
pub fn write_mesh_json(mesh: &Mesh, w: impl Write, timing: bool, pretty: bool) -> io::Result<()> {
    let doc = MeshJson {
        schema: MESH_SCHEMA,
        robot: &mesh.robot,
        kind: mesh.kind.as_str(),
        orientation_deg: &mesh.orientation_deg,
        bounds: mesh.bounds,
        tolerance: mesh.tolerance,
        volume: mesh.volume(),
        surface_area: mesh.area(),
        vertices: mesh.vertices.len(),
        triangles: mesh.triangles.len(),
        components: mesh
            .components()
            .into_iter()
            .map(|(t, e)| ComponentJson {
                triangles: t,
                euler_characteristic: e,
            })
            .collect(),
        creases: mesh.stats.creases,
        corners: mesh.stats.corners,
        patches: mesh
            .patch_areas()
            .into_iter()
            .map(|(l, area)| match l {
                PatchLabel::Minor(k) => PatchJson {
                    minor: Some(k),
                    cables: Some(mesh.minor_cables[k].clone()),
                    side: None,
                    area,
                },
                PatchLabel::Box(f) => PatchJson {
                    minor: None,
                    cables: None,
                    side: Some(f.as_str()),
                    area,
                },
            })
            .collect(),
        stats: MeshStatsJson {
            cells: mesh.stats.cells,
            surface_tetrahedra: mesh.stats.surface_tetrahedra,
            unresolved_cells: mesh.stats.unresolved_cells,
            chamfered_corners: mesh.stats.chamfered_corners,
            ambiguous_edges: mesh.stats.ambiguous_edges,
            crowded_faces: mesh.stats.crowded_faces,
            retries: mesh.stats.retries,
            max_deviation: mesh.stats.max_deviation,
            elapsed_ms: timing.then_some(mesh.stats.elapsed_ms),
        },
    };
    write_json(&doc, w, pretty)
}

/// Writes the mesh as binary little-endian PLY with f64 vertices (metres) and, per face, its
/// label: the minor's index (0-based, as in the JSON), or −1 … −6 for the box faces xmin, xmax,
/// ymin, ymax, zmin, zmax.
pub fn write_ply(mesh: &Mesh, mut w: impl Write) -> io::Result<()> {
    write!(
        w,
        "ply\nformat binary_little_endian 1.0\ncomment cdpr-boundary mesh of {} (metres)\n\
element vertex {}\nproperty double x\nproperty double y\nproperty double z\n\
element face {}\nproperty list uchar int vertex_indices\nproperty int label\nend_header\n",
        mesh.robot.replace(['\n', '\r'], " "),
        mesh.vertices.len(),
        mesh.triangles.len()
    )?;
    for v in &mesh.vertices {
        for x in v {
            w.write_all(&x.to_le_bytes())?;
        }
    }
    for (t, l) in mesh.triangles.iter().zip(&mesh.labels) {
        w.write_all(&[3u8])?;
        for &i in t {
            w.write_all(&(i as i32).to_le_bytes())?;
        }
        let label: i32 = match l {
            PatchLabel::Minor(k) => *k as i32,
            PatchLabel::Box(f) => {
                let (axis, hi) = f.axis();
                -(1 + 2 * axis as i32 + hi as i32)
            }
        };
        w.write_all(&label.to_le_bytes())?;
    }
    Ok(())
}
