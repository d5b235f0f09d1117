//! The self-check every slice passes before it is returned: cheap invariants that any correct
//! slice satisfies, so that a wrong answer is caught by the tool (exit 3), not shipped.
//!
//! Checked: boundary vertices on the curves or box sides they name; loops simple and enclosing
//! the reported area; the union not smaller than any sub-robot; and the direct sign test at a
//! Halton sample of points away from the boundary. Not checked: features smaller than the sample
//! spacing that are wrong in a way that keeps every invariant.

use super::arrangement::{self, ArcLabel, Regions};
use super::{Inconsistency, SliceResult};
use crate::kinematics::Frame;
use crate::poly::{norm2, vertex_distance};
use crate::tolerance::*;

/// Points of the sign-test sample in [`check_slice`]: a Halton sample that meets any lost or
/// spurious region of about an eighth of the box, at about the cost of the minors'
/// interpolation (each point is one sign test and one point-in-polygon).
pub const CHECK_POINTS: usize = 8;

/// Points of the sign-test sample when two cables nearly (not exactly) share an anchor or an
/// attachment: such robots can have regions bounded by curves that nearly overlap.
pub const CHECK_POINTS_NEARLY_SHARED: usize = 512;

/// Points of the sign-test sample when some minor vanishes on the whole slice (three cables
/// through one point, symmetric frames): the arrangement then has many coincident curves.
pub const CHECK_POINTS_DEGENERATE: usize = 64;

/// Every this-many interior vertex of a boundary arc is checked against its curve.
pub const CHECK_INTERIOR_STRIDE: usize = 8;

/// The `i`-th point of the Halton sequence in base `b`, in [0, 1).
fn halton(mut i: usize, b: usize) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

/// The loops of a set of regions as point lists.
fn loops_of(regions: &Regions) -> Vec<Vec<[f64; 2]>> {
    regions
        .regions
        .iter()
        .flat_map(|r| std::iter::once(&r.outer).chain(r.holes.iter()))
        .map(|lp| {
            let mut pts: Vec<[f64; 2]> = Vec::new();
            for a in lp {
                for &q in &a.points {
                    if pts.last() != Some(&q) {
                        pts.push(q);
                    }
                }
            }
            pts
        })
        .collect()
}

/// Shoelace area and perimeter of closed point loops.
fn polygon_area(loops: &[Vec<[f64; 2]>]) -> (f64, f64) {
    let (mut area, mut perimeter) = (0.0, 0.0);
    for lp in loops {
        for i in 0..lp.len() {
            let (a, b) = (lp[i], lp[(i + 1) % lp.len()]);
            area += a[0] * b[1] - b[0] * a[1];
            perimeter += norm2(b[0] - a[0], b[1] - a[1]);
        }
    }
    (area / 2.0, perimeter)
}

/// A proper crossing of two segments of the loops (segments sharing an end point are allowed to
/// touch there), found by a sweep over the segments sorted by their leftmost x.
fn self_crossing(loops: &[Vec<[f64; 2]>]) -> Option<[f64; 2]> {
    // (segment, its bounding box [x0, x1, y0, y1])
    let mut segs: Vec<([f64; 2], [f64; 2], [f64; 4])> = Vec::new();
    let mut size = f64::MIN_POSITIVE;
    for lp in loops {
        for i in 0..lp.len() {
            let (a, b) = (lp[i], lp[(i + 1) % lp.len()]);
            if a != b {
                size = size.max(a[0].abs()).max(a[1].abs());
                segs.push((
                    a,
                    b,
                    [
                        a[0].min(b[0]),
                        a[0].max(b[0]),
                        a[1].min(b[1]),
                        a[1].max(b[1]),
                    ],
                ));
            }
        }
    }
    if segs.len() < 3 {
        return None;
    }
    segs.sort_unstable_by(|p, q| p.2[0].total_cmp(&q.2[0]));
    let eps = ORIENT_ZERO * size * size;
    let orient = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    };
    let opposite = |x: f64, y: f64| (x > eps && y < -eps) || (x < -eps && y > eps);
    for (i, &(a, b, bx)) in segs.iter().enumerate() {
        for &(c, d, cx) in &segs[i + 1..] {
            if cx[0] > bx[1] {
                break;
            }
            if cx[3] < bx[2] || cx[2] > bx[3] || a == c || a == d || b == c || b == d {
                continue;
            }
            if opposite(orient(a, b, c), orient(a, b, d))
                && opposite(orient(c, d, a), orient(c, d, b))
            {
                return Some(a);
            }
        }
    }
    None
}

/// Checks a computed slice against what must hold for any correct one, cheaply: every boundary
/// vertex lies on the curve or box side it names (an arc's end, a merged crossing, to the merge
/// distance; on a loop smaller than the tolerance, which the slice does not resolve, to the
/// tolerance); the workspace's loops do not cross and enclose
/// the reported area (to the chords' curvature correction); the union is not smaller than any
/// sub-robot; and the direct sign test (minors of the structure matrix, no arrangement) agrees
/// with the regions at a Halton sample of points away from the boundary. `tol` is the tracing
/// tolerance in metres.
pub fn check_slice(r: &SliceResult, frame: &Frame, tol: f64) -> Result<(), Inconsistency> {
    let map = &r.map;
    let scale = map.scale;
    let Some(work) = r.analysis_bounds else {
        return Ok(());
    };
    let box_area = (work[0][1] - work[0][0]) * (work[1][1] - work[1][0]);
    // Vertices on their curves.
    let lo = map.normalized([work[0][0], work[1][0]]);
    let hi = map.normalized([work[0][1], work[1][1]]);
    for region in &r.workspace.regions {
        for lp in std::iter::once(&region.outer).chain(region.holes.iter()) {
            // A loop smaller than the tolerance is a feature the slice does not resolve (the
            // module's "not guaranteed"): its merged crossings need only be within the
            // tolerance of their curves.
            let (mut lo_p, mut hi_p) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for w in lp.iter().flat_map(|a| a.points.iter()) {
                for k in 0..2 {
                    lo_p[k] = lo_p[k].min(w[k]);
                    hi_p[k] = hi_p[k].max(w[k]);
                }
            }
            let tiny = (hi_p[0] - lo_p[0]).hypot(hi_p[1] - lo_p[1]) < tol;
            let end_allowed = if tiny {
                CHECK_ON_CURVE + tol / scale
            } else {
                CHECK_ON_CURVE + MERGE_FRACTION * tol / scale
            };
            for arc in lp {
                let last = arc.points.len().saturating_sub(1);
                for (i, &w) in arc.points.iter().enumerate() {
                    // Interior vertices come from Newton's method with the same test: a sample
                    // of them suffices; the ends (merged crossings) are all checked.
                    if i != 0 && i != last && i % CHECK_INTERIOR_STRIDE != 0 {
                        continue;
                    }
                    let q = map.normalized(w);
                    // An arc's end is a vertex shared with the next arc: crossings closer than
                    // the merge distance are one vertex, which lies on every curve through it
                    // to that distance.
                    let allowed = if i == 0 || i == last {
                        end_allowed
                    } else {
                        CHECK_ON_CURVE
                    };
                    let d = match arc.label {
                        ArcLabel::Minor(k) => vertex_distance(&r.polys[k], q),
                        ArcLabel::Box(side) => match side {
                            arrangement::BoxSide::XMin => (q[0] - lo[0]).abs(),
                            arrangement::BoxSide::XMax => (q[0] - hi[0]).abs(),
                            arrangement::BoxSide::YMin => (q[1] - lo[1]).abs(),
                            arrangement::BoxSide::YMax => (q[1] - hi[1]).abs(),
                        },
                    };
                    if !(d <= allowed) {
                        return Err(Inconsistency::OffCurve {
                            point: w,
                            distance: d * scale,
                            label: r.label_cables(&arc.label),
                        });
                    }
                }
            }
        }
    }
    // Areas.
    let loops = loops_of(&r.workspace);
    let (poly_area, perimeter) = polygon_area(&loops);
    let slack = perimeter * tol + AREA_SLACK * box_area;
    if !((r.workspace.area - poly_area).abs() <= slack) {
        return Err(Inconsistency::AreaMismatch {
            reported: r.workspace.area,
            loops: poly_area,
        });
    }
    if let Some(point) = self_crossing(&loops) {
        return Err(Inconsistency::SelfCrossing { point });
    }
    for sr in &r.sub_robots {
        let (_, per) = polygon_area(&loops_of(&sr.regions));
        if sr.regions.area > r.workspace.area + per * tol + AREA_SLACK * box_area {
            return Err(Inconsistency::UnionSmallerThanPart {
                cables: sr.cables.clone(),
                part: sr.regions.area,
                union: r.workspace.area,
            });
        }
    }
    // The direct sign test at points of a Halton sequence; many more where two cables nearly
    // share an anchor or attachment, whose minors nearly factor and whose curves nearly overlap.
    let set = &r.minor_set;
    let degenerate = r.minors.iter().any(|m| m.identically_zero);
    let count = if crate::minors::nearly_shared(frame) {
        CHECK_POINTS_NEARLY_SHARED
    } else if degenerate {
        CHECK_POINTS_DEGENERATE
    } else {
        CHECK_POINTS
    };
    // The sign test on the scaled structure matrix (positive column factors change no sign),
    // with its buffers kept across points.
    let (n, m) = (set.n, set.m);
    let mut a = vec![0.0; n * m];
    let mut norms = vec![0.0; m];
    let mut values = Vec::with_capacity(set.minors.len());
    for i in 1..=count {
        let w = [
            work[0][0] + (work[0][1] - work[0][0]) * halton(i, 2),
            work[1][0] + (work[1][1] - work[1][0]) * halton(i, 3),
        ];
        let shortest = frame.scaled_matrix_into(&r.position(w), &mut a);
        if !(shortest > 0.0) {
            continue; // a cable of zero length
        }
        for (c, nrm) in a.chunks_exact(n).zip(norms.iter_mut()) {
            *nrm = c.iter().map(|x| x * x).sum::<f64>().sqrt();
        }
        set.evaluate(&a, &mut values);
        // Minors that vanish on the whole slice are zeros, not curves to keep away from.
        for (v, m) in values.iter_mut().zip(&r.minors) {
            if m.identically_zero {
                *v = 0.0;
            }
        }
        let near_curve = set
            .minors
            .iter()
            .zip(&values)
            .zip(&r.minors)
            .any(|((cols, v), m)| {
                !m.identically_zero
                    && v.abs() < CHECK_SKIP * cols.iter().map(|&c| norms[c]).product::<f64>()
            });
        if near_curve {
            continue; // within rounding of a curve
        }
        // Where a minor vanishes on the whole plane the sub-robot union is not the workspace
        // (a closing set can need up to 2n cables), and the arrangement decided it by the
        // hyperplane test: the check then asks the closure LP, independent of both.
        let closed = if degenerate {
            let lp_error = |e: crate::closure::ClosureError| Inconsistency::CheckSolver {
                point: w,
                message: e.to_string(),
            };
            let m_a = crate::closure::equilibrated(&nalgebra::DMatrix::from_column_slice(n, m, &a));
            match crate::closure::certified_closure(&m_a).map_err(lp_error)? {
                Some(true) => true,
                // An LP that finds no margin cannot tell open from a margin below its
                // resolution (near an anchor plane), nor can it where its tensions do not survive
                // the correction of its residual (cables nearly concurrent): there the hyperplane
                // test on the direct minors (not the arrangement's curves) decides.
                _ => {
                    set.closing_sub_robot(&values).is_some()
                        || set.closed_by_facets(|k| crate::poly::sign_of(values[k]))
                }
            }
        } else {
            set.closing_sub_robot(&values).is_some()
        };
        if closed != r.contains(w) {
            let distance = r.boundary_distance(w);
            if distance > 2.0 * tol {
                return Err(Inconsistency::SignTest {
                    point: w,
                    closed,
                    distance,
                    test: if degenerate {
                        "closure LP"
                    } else {
                        "sign test"
                    },
                });
            }
        }
    }
    Ok(())
}
