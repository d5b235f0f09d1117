//! The methods users run today, for side-by-side comparison with the traced slice.
//!
//! * [`grid_slice`]: the closure LP at every point of an N×N grid, the boundary by marching
//!   squares between grid points (how CASPR's point workspace and cdpyr work). Boundary error
//!   about half a grid step.
//! * [`ray_slice`]: CASPR's ray method: along R parallel rays, the exact intervals where closure
//!   holds, from the real roots of the minors restricted to each ray (the sign test between
//!   roots). Exact along each ray; between rays the boundary is unknown.
//!
//! Both return a [`SampledSlice`], written by [`crate::export`] with the same file layout as a
//! traced slice (`method` tells them apart).

use crate::closure::lp_closed;
use crate::kinematics::Frame;
use crate::minors::{MinorSet, SlicePolys};
use crate::poly::{real_roots_in, Poly2};
use crate::robot::{Robot, RobotKind};
use crate::slice::{
    reported_orientation, slice_plane, Axis, SliceError, SlicePlane, SliceResult, SliceSpec,
};
use crate::tolerance::{BOUNDARY_ERROR_MARGIN, CONTOUR_JOIN, IDENTICALLY_ZERO, RAY_CUT_DUPLICATE};
use std::time::Instant;

/// The largest grid accepted, points per side: 1000×1000 closure LPs take about a minute (about
/// 50 µs each); a finer grid would run for hours without a word.
pub const MAX_GRID_SIDE: usize = 1000;

/// The most rays accepted: a million rays take about ten seconds.
pub const MAX_RAYS: usize = 1_000_000;

/// A slice computed by sampling: a grid or rays.
#[derive(Debug, Clone)]
pub struct SampledSlice {
    /// `grid` or `rays`.
    pub method: &'static str,
    /// Grid points per side, or number of rays.
    pub resolution: usize,
    /// Robot name.
    pub robot: String,
    /// Robot kind.
    pub kind: RobotKind,
    /// Free axes.
    pub axes: [Axis; 2],
    /// Fixed axis and value, spatial kinds.
    pub fixed: Option<(Axis, f64)>,
    /// Orientation as reported.
    pub orientation_deg: Vec<f64>,
    /// Box in the free axes.
    pub bounds: [[f64; 2]; 2],
    /// Estimated area.
    pub area: f64,
    /// Boundary polylines (grid: marching squares; rays: none).
    pub boundary: Vec<Vec<[f64; 2]>>,
    /// Boundary points (grid: polyline vertices; rays: interval ends inside the box).
    pub boundary_points: Vec<[f64; 2]>,
    /// Rays: `(second coordinate, closed intervals along the first)`; grid: runs of inside
    /// points per row, as intervals between cell edges.
    pub runs: Vec<(f64, Vec<[f64; 2]>)>,
    /// Row or ray spacing, metres.
    pub spacing: f64,
    /// Closure tests made (grid points or ray intervals).
    pub samples: usize,
    /// Wall time, milliseconds.
    pub elapsed_ms: f64,
}

fn header(
    robot: &Robot,
    spec: &SliceSpec,
    plane: &SlicePlane,
    method: &'static str,
    n: usize,
) -> SampledSlice {
    SampledSlice {
        method,
        resolution: n,
        robot: robot.name.clone(),
        kind: robot.kind,
        axes: plane.axes.map(|a| Axis::ALL[a]),
        fixed: spec.fixed.filter(|_| robot.kind.dim() == 3),
        orientation_deg: reported_orientation(robot.kind, plane.orientation),
        bounds: plane.bounds,
        area: 0.0,
        boundary: Vec::new(),
        boundary_points: Vec::new(),
        runs: Vec::new(),
        spacing: 0.0,
        samples: 0,
        elapsed_ms: 0.0,
    }
}

/// The closure LP at every point of an `n`×`n` grid (cell centres), boundary by marching squares.
pub fn grid_slice(robot: &Robot, spec: &SliceSpec, n: usize) -> Result<SampledSlice, SliceError> {
    grid_slice_with_progress(robot, spec, n, &mut |_, _| {})
}

/// [`grid_slice`], calling `progress(done, total)` after each row of the grid (for a progress
/// bar: a 300×300 grid is 90 000 LPs, tens of seconds).
pub fn grid_slice_with_progress(
    robot: &Robot,
    spec: &SliceSpec,
    n: usize,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<SampledSlice, SliceError> {
    let t0 = Instant::now();
    if !(2..=MAX_GRID_SIDE).contains(&n) {
        return Err(SliceError::SampleCount {
            what: "grid resolution (points per side)",
            value: n,
            min: 2,
            max: MAX_GRID_SIDE,
        });
    }
    let plane = slice_plane(robot, spec)?;
    let frame = Frame::new(robot, plane.orientation);
    let b = plane.bounds;
    let (dx, dy) = (
        (b[0][1] - b[0][0]) / n as f64,
        (b[1][1] - b[1][0]) / n as f64,
    );
    let at = |i: usize, j: usize| {
        [
            b[0][0] + (i as f64 + 0.5) * dx,
            b[1][0] + (j as f64 + 0.5) * dy,
        ]
    };
    let mut inside = vec![false; n * n];
    for j in 0..n {
        for i in 0..n {
            let p = at(i, j);
            let q = plane.map.normalized(p);
            let pos = plane.map.world3(q[0], q[1]);
            inside[j * n + i] = match frame.structure_matrix(&pos) {
                Ok(a) => lp_closed(&a)?,
                Err(_) => false,
            };
        }
        progress((j + 1) * n, n * n);
    }
    // Beyond the grid, a point is as its nearest grid point: the box sides are exact in every
    // method, so the contours should not run along them.
    let get = |i: isize, j: isize| -> bool {
        let c = |k: isize| k.clamp(0, n as isize - 1) as usize;
        inside[c(j) * n + c(i)]
    };
    // Marching squares over the dual cells (corners at grid points).
    let mut segs: Vec<([f64; 2], [f64; 2])> = Vec::new();
    let mid = |i0: isize, j0: isize, i1: isize, j1: isize| {
        [
            b[0][0] + ((i0 + i1) as f64 / 2.0 + 0.5) * dx,
            b[1][0] + ((j0 + j1) as f64 / 2.0 + 0.5) * dy,
        ]
    };
    for j in 0..n as isize - 1 {
        for i in 0..n as isize - 1 {
            let c = [get(i, j), get(i + 1, j), get(i + 1, j + 1), get(i, j + 1)];
            // Edge midpoints: bottom, right, top, left.
            let e = [
                mid(i, j, i + 1, j),
                mid(i + 1, j, i + 1, j + 1),
                mid(i, j + 1, i + 1, j + 1),
                mid(i, j, i, j + 1),
            ];
            let crossing: Vec<usize> = (0..4).filter(|&k| c[k] != c[(k + 1) % 4]).collect();
            match crossing.len() {
                2 => segs.push((e[crossing[0]], e[crossing[1]])),
                4 => {
                    segs.push((e[0], e[1]));
                    segs.push((e[2], e[3]));
                }
                _ => {}
            }
        }
    }
    let mut out = header(robot, spec, &plane, "grid", n);
    out.boundary = join_segments(segs);
    out.boundary_points = out.boundary.iter().flatten().copied().collect();
    out.area = inside.iter().filter(|&&x| x).count() as f64 * dx * dy;
    for j in 0..n {
        let y = b[1][0] + (j as f64 + 0.5) * dy;
        let mut runs = Vec::new();
        let mut i = 0;
        while i < n {
            if inside[j * n + i] {
                let s = i;
                while i < n && inside[j * n + i] {
                    i += 1;
                }
                runs.push([b[0][0] + s as f64 * dx, b[0][0] + i as f64 * dx]);
            } else {
                i += 1;
            }
        }
        if !runs.is_empty() {
            out.runs.push((y, runs));
        }
    }
    out.spacing = dy;
    out.samples = n * n;
    out.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(out)
}

/// Joins segments sharing end points into polylines (deterministic order).
fn join_segments(segs: Vec<([f64; 2], [f64; 2])>) -> Vec<Vec<[f64; 2]>> {
    use std::collections::HashMap;
    let key = |p: [f64; 2]| {
        (
            (p[0] / CONTOUR_JOIN).round() as i64,
            (p[1] / CONTOUR_JOIN).round() as i64,
        )
    };
    let mut at: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (i, s) in segs.iter().enumerate() {
        at.entry(key(s.0)).or_default().push(i);
        at.entry(key(s.1)).or_default().push(i);
    }
    let mut used = vec![false; segs.len()];
    let mut lines = Vec::new();
    for start in 0..segs.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let mut line = vec![segs[start].0, segs[start].1];
        for forward in [true, false] {
            loop {
                let end = if forward {
                    line[line.len() - 1]
                } else {
                    line[0]
                };
                let next = at[&key(end)].iter().copied().find(|&k| !used[k]);
                let Some(k) = next else { break };
                used[k] = true;
                let p = if key(segs[k].0) == key(end) {
                    segs[k].1
                } else {
                    segs[k].0
                };
                if forward {
                    line.push(p);
                } else {
                    line.insert(0, p);
                }
            }
        }
        lines.push(line);
    }
    lines
}

/// CASPR's ray method: `rays` rays parallel to the first free axis, each cut at the real roots of
/// every minor restricted to it, each piece classified by the sign test.
pub fn ray_slice(robot: &Robot, spec: &SliceSpec, rays: usize) -> Result<SampledSlice, SliceError> {
    ray_slice_with_progress(robot, spec, rays, &mut |_, _| {})
}

/// [`ray_slice`], calling `progress(done, total)` after each ray.
pub fn ray_slice_with_progress(
    robot: &Robot,
    spec: &SliceSpec,
    rays: usize,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<SampledSlice, SliceError> {
    let t0 = Instant::now();
    if rays == 0 || rays > MAX_RAYS {
        return Err(SliceError::SampleCount {
            what: "ray count",
            value: rays,
            min: 1,
            max: MAX_RAYS,
        });
    }
    let plane = slice_plane(robot, spec)?;
    let frame = Frame::new(robot, plane.orientation);
    let set = MinorSet::new(robot.cable_count(), robot.dof())?;
    let sp = SlicePolys::new(&frame, &set, &plane.map, robot.kind.minor_degree());
    let polys: Vec<Option<Poly2>> = sp
        .polys
        .iter()
        .zip(&sp.magnitude)
        .map(|(p, &m)| (p.max_coefficient() > IDENTICALLY_ZERO * m).then_some(*p))
        .collect();
    let r = plane.rect;
    let b = plane.bounds;
    let dv = (r.hi[1] - r.lo[1]) / rays as f64;
    let mut out = header(robot, spec, &plane, "rays", rays);
    let mut values = vec![0.0; polys.len()];
    let mut area = 0.0;
    let mut samples = 0;
    for j in 0..rays {
        let v = r.lo[1] + (j as f64 + 0.5) * dv;
        let mut cuts = vec![r.lo[0], r.hi[0]];
        for p in polys.iter().flatten() {
            let c = p.on_line([0.0, v], [1.0, 0.0]);
            cuts.extend(real_roots_in(&c, r.lo[0], r.hi[0]));
        }
        cuts.sort_by(f64::total_cmp);
        cuts.dedup_by(|a, b| (*a - *b).abs() <= RAY_CUT_DUPLICATE);
        let mut intervals: Vec<[f64; 2]> = Vec::new();
        for w in cuts.windows(2) {
            let u = (w[0] + w[1]) / 2.0;
            for (k, p) in polys.iter().enumerate() {
                values[k] = p.map_or(0.0, |p| p.eval(u, v));
            }
            samples += 1;
            if set.closing_sub_robot(&values).is_some() {
                match intervals.last_mut() {
                    Some(last) if last[1] == w[0] => last[1] = w[1],
                    _ => intervals.push([w[0], w[1]]),
                }
            }
        }
        let y = plane.map.world2([0.0, v])[1];
        let world: Vec<[f64; 2]> = intervals
            .iter()
            .map(|iv| {
                [
                    plane.map.world2([iv[0], v])[0],
                    plane.map.world2([iv[1], v])[0],
                ]
            })
            .collect();
        for iv in &world {
            area += (iv[1] - iv[0]) * dv * plane.map.scale;
            for x in [iv[0], iv[1]] {
                if x > b[0][0] && x < b[0][1] {
                    out.boundary_points.push([x, y]);
                }
            }
        }
        out.runs.push((y, world));
        progress(j + 1, rays);
    }
    // The region the rays describe is a stack of strips one spacing high: where consecutive rays
    // differ, its boundary runs between them; sample those horizontal edges too.
    let gap = dv * plane.map.scale;
    for w in out.runs.windows(2) {
        let ((y0, a), (_, b2)) = (&w[0], &w[1]);
        let y = y0 + gap / 2.0;
        for (x0, x1) in symmetric_difference(a, b2) {
            let steps = ((x1 - x0) / gap).ceil().max(1.0) as usize;
            for k in 0..=steps {
                out.boundary_points
                    .push([x0 + (x1 - x0) * k as f64 / steps as f64, y]);
            }
        }
    }
    out.runs.retain(|r| !r.1.is_empty());
    out.area = area;
    out.spacing = dv * plane.map.scale;
    out.samples = samples;
    out.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(out)
}

/// The parts of the line covered by exactly one of two sorted interval lists.
fn symmetric_difference(a: &[[f64; 2]], b: &[[f64; 2]]) -> Vec<(f64, f64)> {
    let mut cuts: Vec<f64> = a.iter().chain(b).flat_map(|iv| [iv[0], iv[1]]).collect();
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let covers = |l: &[[f64; 2]], x: f64| l.iter().any(|iv| iv[0] < x && x < iv[1]);
    cuts.windows(2)
        .filter(|w| {
            let m = (w[0] + w[1]) / 2.0;
            covers(a, m) != covers(b, m)
        })
        .map(|w| (w[0], w[1]))
        .collect()
}

/// Hausdorff distance between a sampled boundary and the traced one, leaving out the box sides
/// (exact in every method): the larger of the farthest sampled boundary point from the traced
/// boundary and the farthest traced vertex (of minor arcs) from the sampled boundary points.
pub fn boundary_error(sampled: &SampledSlice, traced: &SliceResult) -> f64 {
    let b = traced.bounds;
    let margin = BOUNDARY_ERROR_MARGIN * traced.diagonal();
    let away = |p: &[f64; 2]| {
        p[0] > b[0][0] + margin
            && p[0] < b[0][1] - margin
            && p[1] > b[1][0] + margin
            && p[1] < b[1][1] - margin
    };
    let mut d1 = 0.0f64;
    for p in sampled.boundary_points.iter().filter(|p| away(p)) {
        d1 = d1.max(traced.boundary_distance(*p));
    }
    // Traced vertices of minor arcs, against the nearest sampled boundary point (rays: only the
    // points on the rays; so the distance includes the gap between rays, as it should).
    let pts: Vec<[f64; 2]> = sampled.boundary_points.clone();
    let mut d2 = 0.0f64;
    for r in &traced.workspace.regions {
        for lp in std::iter::once(&r.outer).chain(r.holes.iter()) {
            for a in lp {
                if !matches!(a.label, crate::slice::arrangement::ArcLabel::Minor(_)) {
                    continue;
                }
                for q in a.points.iter().filter(|q| away(q)) {
                    let d = pts
                        .iter()
                        .map(|p| (p[0] - q[0]).hypot(p[1] - q[1]))
                        .fold(f64::INFINITY, f64::min);
                    d2 = d2.max(d);
                }
            }
        }
    }
    d1.max(if pts.is_empty() { 0.0 } else { d2 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::builtin;

    /// The progress callbacks count every row and ray, up to their totals, and the result is the
    /// one without them.
    #[test]
    fn progress_reaches_its_total_and_changes_nothing() {
        let robot = builtin("point-square").unwrap();
        let spec = SliceSpec::planar();
        let mut calls = Vec::new();
        let g =
            grid_slice_with_progress(&robot, &spec, 20, &mut |d, t| calls.push((d, t))).unwrap();
        assert_eq!(calls.len(), 20);
        assert!(calls.windows(2).all(|w| w[0].0 < w[1].0));
        assert_eq!(calls.last(), Some(&(400, 400)));
        assert_eq!(g.area, grid_slice(&robot, &spec, 20).unwrap().area);
        let mut rays = Vec::new();
        let r = ray_slice_with_progress(&robot, &spec, 7, &mut |d, t| rays.push((d, t))).unwrap();
        assert_eq!(rays, (1..=7).map(|d| (d, 7)).collect::<Vec<_>>());
        assert_eq!(r.area, ray_slice(&robot, &spec, 7).unwrap().area);
    }
}
