//! Mesh writers: binary STL (f32, metres) and the JSON summary (`cdpr-boundary/mesh/1`).

use super::json::{write_json, EmbeddedRobot};
use crate::mesh::{Mesh, PatchLabel};
use crate::poly::{cross, norm, sub};
use crate::robot::Robot;
use serde::Serialize;
use std::io::{self, Write};

/// The mesh summary JSON schema identifier.
pub const MESH_SCHEMA: &str = "cdpr-boundary/mesh/2";

/// Writes the mesh as binary STL by `stl_io`: an 80-byte zero header, the triangle count, and per
/// triangle its unit normal and three vertices as little-endian f32 in metres. STL has no other
/// precision: the f64 vertices (exact, see [`Mesh`]) are rounded to about 1e-7 of the
/// coordinates, and a triangle below `f32::EPSILON` m² can lose its area (so `stl_io`'s
/// `IndexedMesh::validate` may reject a fine mesh); the PLY writer keeps f64.
pub fn write_stl(mesh: &Mesh, mut w: impl Write) -> io::Result<()> {
    let triangles = mesh.triangles.iter().map(|t| {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
        let n = cross(sub(b, a), sub(c, a));
        let len = norm(n);
        let n = if len > 0.0 {
            n.map(|x| x / len)
        } else {
            [0.0; 3]
        };
        let f32s = |p: [f64; 3]| stl_io::Vector::new(p.map(|x| x as f32));
        stl_io::Triangle {
            normal: f32s(n),
            vertices: [f32s(a), f32s(b), f32s(c)],
        }
    });
    stl_io::write_stl(&mut w, triangles)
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
struct CutJson {
    z: f64,
    mesh_area: f64,
    slice_area: f64,
    allowance: f64,
    mesh_regions: usize,
    slice_regions: usize,
}

#[derive(Serialize)]
struct MeshStatsJson {
    cells: [usize; 3],
    surfaces: usize,
    planes: usize,
    tetrahedra: usize,
    surface_tetrahedra: usize,
    bisections: usize,
    node_moves: usize,
    fallback_cells: usize,
    collapsed_edges: usize,
    flipped_edges: usize,
    dropped_specks: usize,
    welded_vertices: usize,
    separated_vertices: usize,
    crossing_pairs: usize,
    max_deviation: f64,
    min_angle_deg: f64,
    min_edge: f64,
    min_vertex_distance: f64,
    cuts: Vec<CutJson>,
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
    empty: bool,
    volume: f64,
    surface_area: f64,
    vertices: usize,
    triangles: usize,
    components: Vec<ComponentJson>,
    creases: usize,
    corners: usize,
    patches: Vec<PatchJson>,
    stats: MeshStatsJson,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    model: Option<EmbeddedRobot>,
}

/// Writes the mesh's summary as JSON (schema [`MESH_SCHEMA`]): robot, orientation, box,
/// tolerance, volume, surface area, counts, components with their Euler characteristic, the
/// patches (minor and cables, or box face, with areas) and stats. `timing` false writes
/// `stats.elapsed_ms` as null. With `robot`, its fingerprint and file fields are embedded.
pub fn write_mesh_json(
    mesh: &Mesh,
    robot: Option<&Robot>,
    w: impl Write,
    timing: bool,
    pretty: bool,
) -> io::Result<()> {
    let doc = MeshJson {
        schema: MESH_SCHEMA,
        robot: &mesh.robot,
        kind: mesh.kind.as_str(),
        orientation_deg: &mesh.orientation_deg,
        bounds: mesh.bounds,
        tolerance: mesh.tolerance,
        empty: mesh.is_empty(),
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
            surfaces: mesh.stats.surfaces,
            planes: mesh.stats.planes,
            tetrahedra: mesh.stats.tetrahedra,
            surface_tetrahedra: mesh.stats.surface_tetrahedra,
            bisections: mesh.stats.bisections,
            node_moves: mesh.stats.node_moves,
            fallback_cells: mesh.stats.fallback_cells,
            collapsed_edges: mesh.stats.collapsed_edges,
            flipped_edges: mesh.stats.flipped_edges,
            dropped_specks: mesh.stats.dropped_specks,
            welded_vertices: mesh.stats.welded_vertices,
            separated_vertices: mesh.stats.separated_vertices,
            crossing_pairs: mesh.stats.crossing_pairs,
            max_deviation: mesh.stats.max_deviation,
            min_angle_deg: mesh.stats.min_angle_deg,
            min_edge: mesh.stats.min_edge,
            min_vertex_distance: mesh.stats.min_vertex_distance,
            cuts: mesh
                .stats
                .cuts
                .iter()
                .map(|c| CutJson {
                    z: c.z,
                    mesh_area: c.mesh_area,
                    slice_area: c.slice_area,
                    allowance: c.allowance,
                    mesh_regions: c.mesh_regions,
                    slice_regions: c.slice_regions,
                })
                .collect(),
            elapsed_ms: timing.then_some(mesh.stats.elapsed_ms),
        },
        model: robot.map(EmbeddedRobot::of),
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
        w.write_all(&l.code().to_le_bytes())?;
    }
    Ok(())
}
