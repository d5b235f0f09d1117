//! Comparing the exact boundaries of two slices: a regression check for a design.
//!
//! Reported: the Hausdorff distance between the two workspaces' boundaries, the areas and their
//! difference, the region and hole counts, and per loop the cyclic sequence of what its arcs lie
//! on (a minor, named by its cables, or a box side). Two slices **match** when they are in the
//! same plane, their topology is the same (the same regions and holes with the same label
//! sequences, up to the order of regions and the starting arc of each loop), the Hausdorff
//! distance is at most the tolerance and the area difference at most the tolerance times the
//! longer boundary. A wrench-feasible slice (its arcs on facets) compared with a controllable one
//! (arcs on minors) matches on its regions and holes, not on the labels.
//!
//! Guaranteed: the Hausdorff distance is measured between the two boundary polylines at every
//! vertex and segment midpoint of each, to the nearest point of the other (exactly, by a
//! segment grid); it never overestimates, and it underestimates only where the other boundary
//! bends inside one segment, by at most a quarter of that segment. The polylines themselves are
//! within their tracing tolerance of the exact curves. Not compared: branches that bound
//! nothing, intersections, sub-robots.

use crate::io::SliceFile;
use crate::poly::seg_point_distance;
use crate::slice::arrangement::{ArcLabel, Regions};
use serde::Serialize;

/// The default tolerance of a comparison: the sum of the two slices' tracing tolerances, the
/// largest distance two correct tracings of the same boundary can be apart.
pub fn default_compare_tolerance(a: &SliceFile, b: &SliceFile) -> f64 {
    a.tolerance + b.tolerance
}

/// One loop's labels in boundary order, consecutive repeats merged, rotated to start at the
/// least label sequence.
pub type LabelCycle = Vec<String>;

/// The topology of one workspace: per region its outer loop's cycle and its holes' cycles,
/// regions and holes in a canonical order.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub struct RegionTopology {
    /// The outer loop.
    pub outer: LabelCycle,
    /// The holes, sorted.
    pub holes: Vec<LabelCycle>,
}

/// What one side of a comparison is.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompareSide {
    /// The file.
    pub file: String,
    /// Robot name.
    pub robot: String,
    /// The robot's fingerprint, when the file carries its robot.
    pub fingerprint: Option<String>,
    /// The plane in words (`slice z = -0.05 m` or `planar`) with the orientation.
    pub plane: String,
    /// Workspace area, m².
    pub area: f64,
    /// Total length of the boundary, m.
    pub perimeter: f64,
    /// Number of regions.
    pub regions: usize,
    /// Number of holes.
    pub holes: usize,
    /// The topology, canonical.
    pub topology: Vec<RegionTopology>,
}

/// The result of comparing two slices.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The schema of the comparison report.
    pub schema: &'static str,
    /// The two slices.
    pub sides: [CompareSide; 2],
    /// The tolerance used, m.
    pub tolerance: f64,
    /// Hausdorff distance between the boundaries, m (`None` when exactly one is empty: infinite).
    pub hausdorff: Option<f64>,
    /// A point (of either boundary) where that distance is attained.
    pub hausdorff_at: Option<[f64; 2]>,
    /// |area A − area B|, m².
    pub area_difference: f64,
    /// The largest area difference accepted: tolerance × the longer boundary.
    pub area_limit: f64,
    /// The two slices lie in the same plane (axes, fixed value and orientation).
    pub same_plane: bool,
    /// Same regions, holes and label cycles.
    pub same_topology: bool,
    /// Both files carry their robot and it is the same one (same fingerprint); `None` when either
    /// file is older and carries none. A different robot is reported, not failed: comparing a
    /// changed design with its pinned slice is what the comparison is for.
    pub same_robot: Option<bool>,
    /// Everything within tolerance.
    pub matches: bool,
}

/// The schema identifier of the comparison report.
pub const COMPARE_SCHEMA: &str = "cdpr-boundary/compare/1";

fn label(file: &SliceFile, l: ArcLabel) -> String {
    match l {
        ArcLabel::Minor(k) => {
            let cables: Vec<String> = file.minor_cables[k].iter().map(|c| c.to_string()).collect();
            match file.facet_signs.get(k) {
                Some(s) => format!(
                    "facet {} {}",
                    cables.join(","),
                    if *s > 0 { '+' } else { '-' }
                ),
                None => format!("minor {}", cables.join(",")),
            }
        }
        ArcLabel::Box(s) => format!("box {}", s.as_str()),
    }
}

/// The canonical label cycle of a loop.
fn cycle(file: &SliceFile, arcs: &[crate::slice::arrangement::Arc]) -> LabelCycle {
    let mut seq: Vec<String> = Vec::with_capacity(arcs.len());
    for a in arcs {
        let l = label(file, a.label);
        if seq.last() != Some(&l) {
            seq.push(l);
        }
    }
    while seq.len() > 1 && seq.first() == seq.last() {
        seq.pop();
    }
    (0..seq.len())
        .map(|r| {
            let mut s = seq.clone();
            s.rotate_left(r);
            s
        })
        .min()
        .unwrap_or(seq)
}

fn topology(file: &SliceFile) -> Vec<RegionTopology> {
    let mut t: Vec<RegionTopology> = file
        .workspace
        .regions
        .iter()
        .map(|r| {
            let mut holes: Vec<LabelCycle> = r.holes.iter().map(|h| cycle(file, h)).collect();
            holes.sort();
            RegionTopology {
                outer: cycle(file, &r.outer),
                holes,
            }
        })
        .collect();
    t.sort();
    t
}

/// Every boundary segment of a workspace.
fn segments(w: &Regions) -> Vec<[[f64; 2]; 2]> {
    let mut out = Vec::new();
    for r in &w.regions {
        for lp in std::iter::once(&r.outer).chain(&r.holes) {
            for a in lp {
                for s in a.points.windows(2) {
                    out.push([s[0], s[1]]);
                }
            }
        }
    }
    out
}

/// Segments bucketed in a uniform grid for nearest-segment queries.
struct SegmentGrid<'a> {
    segs: &'a [[[f64; 2]; 2]],
    lo: [f64; 2],
    cell: f64,
    n: [usize; 2],
    cells: Vec<Vec<u32>>,
}

impl<'a> SegmentGrid<'a> {
    /// A grid over `extent` (which must contain every query point and segment).
    fn new(segs: &'a [[[f64; 2]; 2]], extent: [[f64; 2]; 2]) -> SegmentGrid<'a> {
        let span = [extent[0][1] - extent[0][0], extent[1][1] - extent[1][0]];
        let cell = (span[0].max(span[1]) / (segs.len() as f64).sqrt().max(1.0))
            .max(span[0].max(span[1]) * 1e-6)
            .max(f64::MIN_POSITIVE);
        let n = [0, 1].map(|k| ((span[k] / cell).ceil() as usize).clamp(1, 4096));
        let mut cells = vec![Vec::new(); n[0] * n[1]];
        let lo = [extent[0][0], extent[1][0]];
        let idx = |x: f64, k: usize| (((x - lo[k]) / cell).floor().max(0.0) as usize).min(n[k] - 1);
        for (i, s) in segs.iter().enumerate() {
            let (x0, x1) = (idx(s[0][0].min(s[1][0]), 0), idx(s[0][0].max(s[1][0]), 0));
            let (y0, y1) = (idx(s[0][1].min(s[1][1]), 1), idx(s[0][1].max(s[1][1]), 1));
            for y in y0..=y1 {
                for x in x0..=x1 {
                    cells[y * n[0] + x].push(i as u32);
                }
            }
        }
        SegmentGrid {
            segs,
            lo,
            cell,
            n,
            cells,
        }
    }

    /// Distance from `p` (inside the grid's extent) to the nearest segment.
    fn distance(&self, p: [f64; 2]) -> f64 {
        let idx = |x: f64, k: usize| {
            (((x - self.lo[k]) / self.cell).floor().max(0.0) as usize).min(self.n[k] - 1)
        };
        let (cx, cy) = (idx(p[0], 0) as isize, idx(p[1], 1) as isize);
        let mut best = f64::INFINITY;
        let rmax = self.n[0].max(self.n[1]) as isize;
        for r in 0..=rmax {
            for y in (cy - r)..=(cy + r) {
                for x in (cx - r)..=(cx + r) {
                    let ring = (x - cx).abs() == r || (y - cy).abs() == r;
                    if !ring || x < 0 || y < 0 {
                        continue;
                    }
                    let (x, y) = (x as usize, y as usize);
                    if x >= self.n[0] || y >= self.n[1] {
                        continue;
                    }
                    for &i in &self.cells[y * self.n[0] + x] {
                        let s = &self.segs[i as usize];
                        best = best.min(seg_point_distance(s[0], s[1], p));
                    }
                }
            }
            // Every cell beyond ring r is at least r cells away from p.
            if best <= r as f64 * self.cell {
                break;
            }
        }
        best
    }
}

/// The directed Hausdorff distance from `a`'s segments (sampled at their ends and midpoints) to
/// `b`'s, and where it is attained.
fn directed(a: &[[[f64; 2]; 2]], grid: &SegmentGrid) -> (f64, [f64; 2]) {
    let mut worst = (0.0, [f64::NAN; 2]);
    for s in a {
        let mid = [(s[0][0] + s[1][0]) / 2.0, (s[0][1] + s[1][1]) / 2.0];
        for p in [s[0], mid, s[1]] {
            let d = grid.distance(p);
            if d > worst.0 {
                worst = (d, p);
            }
        }
    }
    worst
}

/// The Hausdorff distance between two workspaces' boundaries: `Some(0)` when both are empty,
/// `None` (infinite) when exactly one is, with a point where it is attained.
pub fn boundary_hausdorff(a: &Regions, b: &Regions) -> (Option<f64>, Option<[f64; 2]>) {
    let (sa, sb) = (segments(a), segments(b));
    match (sa.is_empty(), sb.is_empty()) {
        (true, true) => return (Some(0.0), None),
        (true, false) | (false, true) => return (None, None),
        _ => {}
    }
    let mut ext = [[f64::INFINITY, f64::NEG_INFINITY]; 2];
    for s in sa.iter().chain(&sb) {
        for p in s {
            for k in 0..2 {
                ext[k][0] = ext[k][0].min(p[k]);
                ext[k][1] = ext[k][1].max(p[k]);
            }
        }
    }
    let (ga, gb) = (SegmentGrid::new(&sa, ext), SegmentGrid::new(&sb, ext));
    let (dab, pab) = directed(&sa, &gb);
    let (dba, pba) = directed(&sb, &ga);
    if dab >= dba {
        (Some(dab), Some(pab).filter(|p| p[0].is_finite()))
    } else {
        (Some(dba), Some(pba).filter(|p| p[0].is_finite()))
    }
}

fn side(f: &SliceFile) -> CompareSide {
    let perimeter = segments(&f.workspace)
        .iter()
        .map(|s| (s[1][0] - s[0][0]).hypot(s[1][1] - s[0][1]))
        .sum();
    CompareSide {
        file: f.path.clone(),
        robot: f.robot.clone(),
        fingerprint: f.embedded.as_ref().map(|e| e.1.clone()),
        plane: format!(
            "{}{}",
            crate::slice::plane_label(f.fixed, "planar"),
            crate::slice::orientation_label(&f.orientation_deg, "°", "")
        ),
        area: f.workspace.area,
        perimeter,
        regions: f.workspace.regions.len(),
        holes: f.workspace.regions.iter().map(|r| r.holes.len()).sum(),
        topology: topology(f),
    }
}

/// Compares two slices (see the module docs); `tolerance` defaults to
/// [`default_compare_tolerance`].
///
/// ```
/// use cdpr_boundary::{builtin, compare_slices, compute_slice, write_slice_json};
/// use cdpr_boundary::{JsonOptions, SliceFile, SliceSpec};
///
/// let robot = builtin("kntu8").unwrap();
/// let file = |z: f64| {
///     let mut json = Vec::new();
///     let s = compute_slice(&robot, &SliceSpec::z(z)).unwrap();
///     write_slice_json(&s, &mut json, JsonOptions::default()).unwrap();
///     SliceFile::from_json_str(std::str::from_utf8(&json).unwrap(), "slice.json").unwrap()
/// };
/// let (a, b) = (file(-0.05), file(-0.04));
/// assert!(compare_slices(&a, &a, None).matches);
/// let c = compare_slices(&a, &b, None);
/// assert!(!c.matches && c.hausdorff.unwrap() > 1e-4);
/// ```
pub fn compare_slices(a: &SliceFile, b: &SliceFile, tolerance: Option<f64>) -> Comparison {
    let tol = tolerance.unwrap_or_else(|| default_compare_tolerance(a, b));
    let (hausdorff, hausdorff_at) = boundary_hausdorff(&a.workspace, &b.workspace);
    let sides = [side(a), side(b)];
    let same_plane = a.axes == b.axes
        && a.kind.dim() == b.kind.dim()
        && match (a.fixed, b.fixed) {
            (Some((x, u)), Some((y, v))) => x == y && (u - v).abs() <= tol,
            (None, None) => true,
            _ => false,
        }
        && a.orientation_deg.len() == b.orientation_deg.len()
        && a.orientation_deg
            .iter()
            .zip(&b.orientation_deg)
            .all(|(x, y)| (x - y).abs() <= ORIENTATION_MATCH_DEG);
    // A wrench-feasible slice's arcs lie on facets, a controllable one's on minors: between the
    // two only the regions and their holes can be compared, not the labels.
    let same_topology = if a.feasible.is_some() == b.feasible.is_some() {
        sides[0].topology == sides[1].topology
    } else {
        let shape = |t: &[RegionTopology]| {
            let mut h: Vec<usize> = t.iter().map(|r| r.holes.len()).collect();
            h.sort();
            h
        };
        shape(&sides[0].topology) == shape(&sides[1].topology)
    };
    let area_difference = (a.workspace.area - b.workspace.area).abs();
    let area_limit = tol * sides[0].perimeter.max(sides[1].perimeter);
    let matches = same_plane
        && same_topology
        && hausdorff.is_some_and(|h| h <= tol)
        && area_difference <= area_limit;
    Comparison {
        schema: COMPARE_SCHEMA,
        sides,
        tolerance: tol,
        hausdorff,
        hausdorff_at,
        area_difference,
        area_limit,
        same_plane,
        same_topology,
        same_robot: match (&a.embedded, &b.embedded) {
            (Some((_, x)), Some((_, y))) => Some(x == y),
            _ => None,
        },
        matches,
    }
}

/// Orientations closer than this (degrees, each angle) are the same plane: orientations are
/// given by hand to a few decimals.
pub const ORIENTATION_MATCH_DEG: f64 = 1e-9;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slice::arrangement::{Arc, Region};

    fn square(x0: f64, y0: f64, s: f64) -> Regions {
        let p = [
            [x0, y0],
            [x0 + s, y0],
            [x0 + s, y0 + s],
            [x0, y0 + s],
            [x0, y0],
        ];
        Regions {
            regions: vec![Region {
                outer: (0..4)
                    .map(|i| Arc {
                        label: ArcLabel::Minor(i),
                        points: vec![p[i], p[i + 1]],
                    })
                    .collect(),
                holes: Vec::new(),
                area: s * s,
            }],
            area: s * s,
            corners: Vec::new(),
        }
    }

    #[test]
    fn hausdorff_of_shifted_squares_is_the_shift() {
        let (h, at) = boundary_hausdorff(&square(0.0, 0.0, 1.0), &square(0.25, 0.0, 1.0));
        assert!((h.unwrap() - 0.25).abs() < 1e-15, "{h:?}");
        assert!(at.is_some());
        let (h, _) = boundary_hausdorff(&square(0.0, 0.0, 1.0), &square(0.0, 0.0, 1.0));
        assert_eq!(h, Some(0.0));
    }

    #[test]
    fn hausdorff_sees_a_point_between_vertices() {
        // A square against the same square with its top edge bent up at the middle: the
        // farthest point is the bend, 0.1 above the straight edge.
        let mut b = square(0.0, 0.0, 1.0);
        b.regions[0].outer[2].points = vec![[1.0, 1.0], [0.5, 1.1], [0.0, 1.0]];
        let (h, at) = boundary_hausdorff(&square(0.0, 0.0, 1.0), &b);
        assert!((h.unwrap() - 0.1).abs() < 1e-12, "{h:?}");
        assert_eq!(at, Some([0.5, 1.1]));
    }

    #[test]
    fn one_empty_boundary_is_infinitely_far() {
        let empty = Regions {
            regions: Vec::new(),
            area: 0.0,
            corners: Vec::new(),
        };
        assert_eq!(boundary_hausdorff(&square(0.0, 0.0, 1.0), &empty).0, None);
        assert_eq!(boundary_hausdorff(&empty, &empty).0, Some(0.0));
    }
}
