//! Output: slice and pose JSON, slice SVG figures, and atomic file writes.
//!
//! Every writer takes `impl Write` and is deterministic: the same result gives the same bytes
//! (the JSON's `stats.elapsed_ms` is the one measured field; [`JsonOptions::timing`] turns it off).

mod files;
mod json;
mod mesh;
mod mesh_file;
mod read;
mod svg;

pub use self::svg::{
    needs_faces, palette, write_feasible_svg, write_mesh_svg, write_sampled_svg, write_slice_svg,
    SvgOptions, MAX_LEGEND_SUB_ROBOTS,
};
pub use files::{safe_file_stem, write_atomic, write_atomic_pair, ExportError};
pub use json::{
    write_feasible_json, write_json, write_pose_json, write_sampled_json, write_slice_json,
    JsonOptions, SLICE_SCHEMA,
};
pub use mesh::{write_mesh_json, write_ply, write_stl, MESH_SCHEMA};
pub use mesh_file::MeshFile;
pub use read::{ReadError, SliceFile, MAX_SLICE_FILE_BYTES};
