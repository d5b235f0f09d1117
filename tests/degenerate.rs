//! Degenerate designs (shared anchors, anchors on the box, symmetric frames, other units, huge
//! boxes, coarse and fine tolerances) against the closure LP, the tool's own invariants and, for
//! point masses, the exact convex-hull section.
//!
//! `cargo test --release --test degenerate` runs 120 designs in four units and origins each;
//! `DEGENERATE_CASES=2500` (designs) and `DEGENERATE_SEED` run a longer hunt. Every failure found is kept as a robot file under
//! `tests/data/` with a test named after the bug.

mod common;

use cdpr_boundary::{compute_slice, Inconsistency, Robot, SliceError, SliceSpec};
use common::degenerate::{
    degenerate_case, lp_disagreement, point_mass_area, Case, FAMILIES, VARIANTS,
};
use common::{assert_residuals, Rng};

fn env(k: &str) -> Option<u64> {
    std::env::var(k).ok().and_then(|v| v.parse().ok())
}

/// How a case ended.
enum Outcome {
    /// Computed, and every check holds.
    Passed,
    /// The tool caught itself wrong (exit code 3): no wrong answer was shipped.
    Caught(String),
}

/// Runs one case; `Err` describes a failure (a wrong answer, or an error of another kind).
fn check(case: &Case, seed: u64) -> Result<Outcome, String> {
    let r = case.robot();
    let s = match compute_slice(&r, &case.spec) {
        Ok(s) => s,
        Err(e @ SliceError::Inconsistent(_)) => return Ok(Outcome::Caught(e.to_string())),
        Err(e) => return Err(format!("error: {e}")),
    };
    if let Some((p, lp, d)) = lp_disagreement(&r, &s, 200, seed) {
        return Err(format!(
            "LP says {} at {p:?}, {d:e} m from the traced boundary (tolerance {:e})",
            if lp { "inside" } else { "outside" },
            s.tolerance
        ));
    }
    if let Some(exact) = point_mass_area(&r, &s) {
        let per: f64 = 4.0 * s.diagonal();
        if (s.workspace.area - exact).abs() > 1e-9 * per * per + 4.0 * s.tolerance * per {
            return Err(format!(
                "point-mass area {} but the hull section has {exact}",
                s.workspace.area
            ));
        }
    }
    if s.stats.stuck_ends > 0 {
        return Err(format!("{} stuck continuation ends", s.stats.stuck_ends));
    }
    std::panic::catch_unwind(|| assert_residuals(&r, &s)).map_err(|e| {
        let msg = e
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        format!("vertex residuals against direct determinants: {msg}")
    })?;
    Ok(Outcome::Passed)
}

/// At most this fraction of the degenerate cases may end with the tool catching itself wrong
/// (exit code 3), as the slice-plane issue asks of the long run (`DEGENERATE_CASES=2500`: 17 of
/// 10 000, all with anchors nearly, not exactly, shared, and each in only some of a design's
/// variants). The default run (480 cases) has none.
const CAUGHT_FRACTION: f64 = 0.002;

#[test]
fn degenerate_designs_agree_with_the_lp() {
    // Designs; each is run in every unit and origin of VARIANTS.
    let cases = env("DEGENERATE_CASES").unwrap_or(120);
    let mut rng = Rng(env("DEGENERATE_SEED").unwrap_or(0xDE9E_0E7A));
    let mut failures = Vec::new();
    let mut caught = Vec::new();
    let dump = |i: u64, case: &Case| {
        if let Ok(dir) = std::env::var("DEGENERATE_DUMP") {
            let _ = std::fs::create_dir_all(&dir);
            let _ = std::fs::write(format!("{dir}/case-{i}.toml"), &case.toml);
            let _ = std::fs::write(format!("{dir}/case-{i}.args"), case.args());
        }
    };
    let mut n = 0u64;
    for d in 0..cases {
        let seed = (rng.next() * 2f64.powi(53)) as u64;
        for variant in 0..VARIANTS.len() {
            let i = n;
            n += 1;
            let case = degenerate_case(seed, (d % FAMILIES as u64) as usize, variant);
            let describe = |why: &str| {
                format!(
                    "case {i} (design {d}, seed {seed}, kind {}, variant {variant}): {why}\n  features: {}\n  request: {}\n{}",
                    d % FAMILIES as u64,
                    case.features.join("; "),
                    case.args(),
                    case.toml
                )
            };
            match check(&case, seed) {
                Ok(Outcome::Passed) => {}
                Ok(Outcome::Caught(why)) => {
                    dump(i, &case);
                    caught.push(describe(&why));
                }
                Err(why) => {
                    dump(i, &case);
                    failures.push(describe(&why));
                }
            }
        }
    }
    let cases = n;
    eprintln!(
        "{cases} degenerate cases: {} passed, {} caught by the tool's own checks (exit 3), {} failed",
        cases as usize - caught.len() - failures.len(),
        caught.len(),
        failures.len()
    );
    if std::env::var("DEGENERATE_VERBOSE").is_ok() {
        eprintln!("caught:\n{}", caught.join("\n"));
    }
    assert!(
        failures.is_empty(),
        "{} of {cases} degenerate cases failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(
        caught.len() as f64 <= CAUGHT_FRACTION * cases as f64,
        "{} of {cases} cases caught:\n{}",
        caught.len(),
        caught.join("\n")
    );
}

fn data(name: &str) -> Robot {
    Robot::load(&format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// The slice agrees with the LP (or, where the LP cannot resolve closure, the exact sign test)
/// at `points` points of the analysed box, and every vertex lies on its curve.
fn assert_agrees(r: &Robot, spec: &SliceSpec, points: usize) -> cdpr_boundary::SliceResult {
    let s = compute_slice(r, spec).unwrap_or_else(|e| panic!("{}: {e}", r.name));
    if let Some((p, lp, d)) = lp_disagreement(r, &s, points, 11) {
        panic!(
            "{}: LP says {lp} at {p:?}, {d:e} m from the boundary",
            r.name
        );
    }
    assert_residuals(r, &s);
    assert_eq!(s.stats.stuck_ends, 0, "{}: stuck continuation ends", r.name);
    s
}

/// The slice at `z` agrees with the LP at the default tolerance and at each of `coarse`
/// tolerances, and each coarse area is within `rel` of the default one (of `floor`, for a speck
/// smaller than it). `points`: LP points at the default tolerance and at the coarse ones.
fn assert_coarse_tolerances_agree(
    r: &Robot,
    z: f64,
    coarse: &[f64],
    points: (usize, usize),
    rel: f64,
    floor: f64,
) {
    let fine = assert_agrees(r, &SliceSpec::z(z), points.0).workspace.area;
    for &tol in coarse {
        let a = assert_agrees(r, &SliceSpec::z(z).tolerance(tol), points.1)
            .workspace
            .area;
        assert!(
            (a - fine).abs() < rel * fine.max(floor),
            "{}, z = {z}, tolerance {tol}: area {a} vs {fine} at the default",
            r.name
        );
    }
}

fn planar(phi: f64) -> SliceSpec {
    SliceSpec {
        orientation_deg: [0.0, 0.0, phi],
        ..SliceSpec::planar()
    }
}

/// Regression (issue reproduction): `ipanema1` sliced at x = 0.1 (and 0, 1.0, ±1.8) was empty: its
/// anchors lie on the box sides z = 0 and z = 2, which are factors of many minors; the sides are
/// now divided out of every minor before tracing.
#[test]
fn regression_box_sides_through_the_anchors() {
    let r = cdpr_boundary::builtin("ipanema1").unwrap();
    for x in [0.1, 0.0, 1.0, 1.8, -1.8] {
        let spec = SliceSpec {
            fixed: Some((cdpr_boundary::Axis::X, x)),
            ..SliceSpec::z(0.0)
        };
        let s = assert_agrees(&r, &spec, 600);
        assert!(s.workspace.area > 5.0, "x = {x}: area {}", s.workspace.area);
    }
}

/// Regression (issue reproduction): `kntu8` in a ±300 m or ±1000 m box had minors flagged
/// identically zero (a test relative to the far nodes' Hadamard bound) and an empty workspace; the
/// analysis is now cut to the effective anchors' hull.
#[test]
fn regression_huge_boxes() {
    let r = cdpr_boundary::builtin("kntu8").unwrap();
    let small = compute_slice(&r, &SliceSpec::z(0.0)).unwrap();
    for half in [300.0, 1000.0] {
        let spec = SliceSpec {
            bounds: Some([-half, half, -half, half]),
            ..SliceSpec::z(0.0)
        };
        let s = assert_agrees(&r, &spec, 400);
        assert!(s.minors.iter().all(|m| !m.identically_zero));
        assert!(
            (s.workspace.area - small.workspace.area).abs() < 1e-6,
            "{}",
            s.workspace.area
        );
    }
}

/// Regression (issue reproduction): `kntu8` drawn in millimetres-of-metres (×1e-3) or ×1e5 had
/// up to 28 of 28 minors flagged identically zero: the structure matrix's rows are now made
/// unit-free, and the area scales exactly with the square of the unit.
#[test]
fn regression_other_units() {
    let base = compute_slice(
        &data("../../examples/robots/kntu8.toml"),
        &SliceSpec::z(-0.05),
    )
    .unwrap()
    .workspace
    .area;
    for (file, unit) in [("kntu8-mm.toml", 1e-3), ("kntu8-1e5.toml", 1e5)] {
        let r = data(file);
        let s = assert_agrees(&r, &SliceSpec::z(-0.05 * unit), 400);
        assert!(s.minors.iter().all(|m| !m.identically_zero), "{file}");
        let rel = (s.workspace.area / (unit * unit) - base).abs() / base;
        assert!(
            rel < 1e-9,
            "{file}: area {} ({rel:e} off)",
            s.workspace.area
        );
    }
}

/// Regression (issue reproduction): two pairs of cables sharing frame anchors. At phi = 0 the
/// crossing of two minors that share a factor line was taken at the other minor's node on that
/// line (the slice came out empty); at phi = 20 the tracer kept a node it had already passed, so
/// the polyline doubled back and a sliver near (0, 0.88) fell out of the loops.
#[test]
fn regression_shared_anchor_pairs() {
    let r = data("shared4.toml");
    for (phi, area) in [(0.0, 0.17135), (20.0, 0.21082)] {
        let s = assert_agrees(&r, &planar(phi), 3000);
        assert!(
            (s.workspace.area - area).abs() < 1e-4,
            "phi {phi}: {}",
            s.workspace.area
        );
    }
}

/// Regression: a box corner was merged with a curve's end 8e-9 beside it, which collapsed the
/// sliver workspace between the curve and the side.
#[test]
fn regression_sliver_along_a_box_side() {
    let r = data("sliver-on-box-side.toml");
    let s = assert_agrees(&r, &SliceSpec::planar(), 500);
    // The open triangle of the anchors, 1e-9 × 0.25 / 2, to within the tolerance times its
    // perimeter (a sliver far below the tolerance may be drawn as the side itself).
    assert!(
        (s.workspace.area - 1.25e-10).abs() <= 0.6 * s.tolerance,
        "{}",
        s.workspace.area
    );
}

/// Regression: a line through two box corners lost both edge roots to rounding (1 + 2e-16).
#[test]
fn regression_line_through_two_box_corners() {
    let r = data("corner-diagonal.toml");
    let s = assert_agrees(&r, &SliceSpec::planar(), 500);
    assert!(
        (s.workspace.area - 1.25e6).abs() < 1e-3,
        "{}",
        s.workspace.area
    );
}

/// Regression: anchors 1e-9 apart: the minors were evaluated as small differences of large
/// products; they are now evaluated from chained cable differences, exactly enough that every
/// vertex is on its curve.
#[test]
fn regression_nearly_shared_anchors_cost_no_precision() {
    let r = data("near-shared-point-anchors.toml");
    let s = assert_agrees(&r, &SliceSpec::planar(), 500);
    assert!(s.workspace.area >= 0.0);
}

/// Regression: the continuation stopped next to a near-node where no point met the first-order
/// bound; points within the rounding of the polynomial's value now count as on the curve.
#[test]
fn regression_no_stuck_continuation_next_to_a_near_node() {
    let r = data("stuck-near-singular.toml");
    let spec = SliceSpec {
        tolerance: Some(0.14283557051386045),
        ..planar(-21.103434927469173)
    };
    assert_agrees(&r, &spec, 500);
}

/// Regression (test oracle): where the closure needs tension ratios of 1e-9, the LP cannot see
/// the workspace; the exact sign test and the slice agree on it.
#[test]
fn regression_lp_blind_regions_are_decided_by_the_sign_test() {
    let r = data("collinear-anchors-lp-blind.toml");
    let spec = SliceSpec {
        tolerance: Some(0.0003522783004671165),
        ..planar(0.0)
    };
    let s = assert_agrees(&r, &spec, 1000);
    assert!(s.workspace.area > 1e-3);
    let r = data("nearly-concurrent-lp-blind.toml");
    assert_agrees(&r, &planar(-2.360291530927192), 1000);
}

/// Regression: where anchors 1e-9 apart make curves that overlap to within 1e-9 and cross,
/// these slices were refused (exit code 3) as a known limit. `caught-near-shared` contradicts
/// itself at the requested tolerance and, traced again finer (1e-7 m), passes every check;
/// `near-concurrent-triple` now slices at once. Both agree with the LP.
#[test]
fn regression_nearly_shared_anchors_are_answered() {
    for (file, phi, retraced) in [
        ("caught-near-shared.toml", 21.30383956118626, true),
        ("near-concurrent-triple.toml", -14.74445693986999, false),
    ] {
        let r = data(file);
        let s = compute_slice(&r, &planar(phi)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(s.stats.retraced_after.is_some(), retraced, "{file}");
        assert!(lp_disagreement(&r, &s, 2000, 5).is_none(), "{file}: wrong");
    }
}

/// Regression: at the symmetric 10-cable robot's multiple points (±0.4, ±0.4) the pairwise
/// crossings of curves meeting at small angles scattered by 1e-6, beyond the vertex merge
/// distance, and three sub-robots lost their regions (found by checking every sub-robot of
/// `cube10` against the LP). Vertices now merge within a twentieth of the tolerance.
#[test]
fn regression_scattered_crossings_at_symmetric_multiple_points() {
    let r = data("../../examples/robots/cube10.toml");
    let s = compute_slice(&r, &SliceSpec::z(-0.05)).unwrap();
    common::assert_sub_robots_agree(&r, &s, [0.0; 3], 150, 3);
}

/// Four cables through one anchor (one 1e-9 m off): no moment capacity, so nowhere closed. The
/// slice is empty; the minor of the three exactly concurrent cables is an exact zero (moments
/// about the shared anchor), where plain double-precision determinants give noise.
#[test]
fn regression_four_concurrent_cables_are_nowhere_closed() {
    let r = data("four-concurrent.toml");
    let s = compute_slice(&r, &planar(-28.52119062724398)).unwrap();
    assert_eq!(s.workspace.area, 0.0);
    assert!(s.minors.iter().any(|m| m.identically_zero));
}

/// Regression (was a known issue): a slice exactly through a plane of anchors in a box 100× the
/// robot had two continuation runs that stopped short, on a repeated factor split by rounding
/// (see `regression_runs_on_a_repeated_factor_do_not_stop_short`). They are now dropped.
#[test]
fn regression_stuck_continuation_on_an_anchor_plane() {
    let r = data("stuck-on-anchor-plane.toml");
    let spec = SliceSpec {
        fixed: Some((cdpr_boundary::Axis::X, 0.5)),
        orientation_deg: [0.0, 0.0, 22.990484843799237],
        tolerance: Some(0.00014283556979968257),
        ..SliceSpec::z(0.0)
    };
    let s = compute_slice(&r, &spec).unwrap();
    assert!(lp_disagreement(&r, &s, 500, 2).is_none());
    assert_eq!(s.stats.stuck_ends, 0, "{} stuck ends", s.stats.stuck_ends);
}

/// Known limit: the same robot drawn in millimetres-of-metres and in metres: in metres the slice
/// is right (0.1987 m², LP-checked); at the millimetre scale one extra crossing between two minors
/// that share a factor line (shared anchor and shared platform point) changes the classification,
/// and the tool must catch it (exit code 3) rather than return the empty workspace it computes.
/// Regression (self-check): robots with a minor that vanishes on the whole slice skipped every
/// sample point of the sign test, so that wrong answer shipped.
#[test]
fn known_limit_shared_factor_crossing_is_caught() {
    let r = data("shared-factor-unit-dependence.toml");
    let spec = planar(-7.836670727913845);
    match compute_slice(&r, &spec) {
        Ok(s) => assert!(
            lp_disagreement(&r, &s, 2000, 1).is_none(),
            "wrong answer shipped"
        ),
        Err(e) => assert!(matches!(e, SliceError::Inconsistent(_)), "{e}"),
    }
}

/// Regression (issue reproduction): CAROCA's `gazebo_sim` cable set has every anchor at
/// z = 3.5, shared in pairs; at `--z 3.5 --orientation 0,0,30` four minors vanish identically,
/// no 7-cable sub-robot closes anywhere, and the slice came back empty while the LP finds closed
/// poses (margin 0.09 at (0, 0.58)). The workspace is now decided by the hyperplane test.
#[test]
fn regression_caroca_anchor_plane_is_not_empty() {
    let opts = cdpr_boundary::LoadOptions {
        cable_set: Some("gazebo_sim".into()),
        ..Default::default()
    };
    let path = format!(
        "{}/tests/data/caspr/CAROCA_cables.xml",
        env!("CARGO_MANIFEST_DIR")
    );
    let r = Robot::load_with(&path, &opts).unwrap();
    let spec = SliceSpec {
        orientation_deg: [0.0, 0.0, 30.0],
        ..SliceSpec::z(3.5)
    };
    let s = assert_agrees(&r, &spec, 2000);
    assert!(s.workspace.contains([0.0, 0.58]));
    let d = s.degenerate.as_ref().expect("a degenerate plane");
    assert_eq!(d.identically_zero.len(), 4);
    // Just below the plane the area is continuous with it (27.7 m² at 3.499).
    let below = assert_agrees(
        &r,
        &SliceSpec {
            orientation_deg: [0.0, 0.0, 30.0],
            ..SliceSpec::z(3.499)
        },
        1000,
    );
    assert!(
        (s.workspace.area - below.workspace.area).abs() < 0.5,
        "{} vs {}",
        s.workspace.area,
        below.workspace.area
    );
}

/// Regression: a random frame with every anchor at z = 0 shared in pairs (the generator's plane
/// family). In the plane four minors vanish identically; 1e-6 off it the curves that coincide
/// there run 1e-4 m apart and a 0.015 m² region was lost at the default tolerance (now traced
/// finer, and reported near-degenerate); 1e-9 off it the curves cannot be told apart, and the
/// slice is taken in the plane and says so. The area is continuous through all of them.
#[test]
fn regression_slices_in_and_near_an_anchor_plane() {
    let r = data("anchor-plane-pairs.toml");
    let at = |z: f64| SliceSpec {
        orientation_deg: [0.0, 7.474272092016758, -14.592978186984254],
        ..SliceSpec::z(z)
    };
    let plane = assert_agrees(&r, &at(0.0), 1000);
    assert_eq!(plane.degenerate.as_ref().unwrap().identically_zero.len(), 4);
    let mut last = plane.workspace.area;
    for z in [1e-9, 1e-7, 1e-6, 1e-5] {
        let s = assert_agrees(&r, &at(z), 1000);
        let d = s
            .degenerate
            .as_ref()
            .unwrap_or_else(|| panic!("z = {z}: not reported"));
        assert!(d.distance.is_some(), "z = {z}: {d:?}");
        let dist = d.distance.unwrap();
        assert!((dist - z).abs() < 1e-3 * z, "z = {z}: distance {dist}");
        if d.snapped_from.is_some() {
            // Taken in the plane itself, exactly (the anchors' height).
            assert_eq!(d.snapped_from, Some(z));
            assert_eq!(s.fixed.unwrap().1, 0.0);
            assert!(z < 1e-6, "z = {z}: snapped");
        } else {
            assert!(d.trace_tolerance < s.tolerance, "z = {z}: {d:?}");
            assert!(z > 1e-8, "z = {z}: not snapped");
        }
        assert!(
            (s.workspace.area - last).abs() < 2e-3,
            "z = {z}: area {} after {last}",
            s.workspace.area
        );
        last = s.workspace.area;
    }
}

/// Regression (found by the mesh tests' refined slice integral, `degenerate19-1` of their long
/// run): four anchors on the plane z = −0.5, where minors vanish identically and the workspace
/// ends (0.099 m² just above it, none in it). Between 1e-8 and about 5e-7 m above it, and just
/// below it, no trace passed its checks (exit 3: boundary chains that did not close, a vertex
/// 8e-9 m off its curve): minors that vanish there to second order are below rounding. A slice
/// nearer the plane than the probes (1e-6 of the box) is now taken in the plane when the
/// workspace is continuous through it (below: empty), else refused with the reason, exit 2.
#[test]
fn regression_slices_beside_a_face_on_an_anchor_plane() {
    let r = data("near-anchor-plane-face.toml");
    for z in [-0.4999995, -0.4999998725117464, -0.49999995] {
        match compute_slice(&r, &SliceSpec::z(z)) {
            Err(e @ cdpr_boundary::SliceError::NearDegenerate { .. }) => {
                assert_eq!(e.class(), cdpr_boundary::ErrorClass::BadInput, "z = {z}");
            }
            other => panic!("z = {z}: {:?}", other.map(|s| s.workspace.area)),
        }
    }
    // Just below, in the plane and farther above: answered, and the LP agrees.
    let below = assert_agrees(&r, &SliceSpec::z(-0.5000001), 500);
    assert_eq!(below.workspace.area, 0.0);
    let d = below.degenerate.as_ref().unwrap();
    assert_eq!(d.snapped_from, Some(-0.5000001));
    assert_eq!(
        assert_agrees(&r, &SliceSpec::z(-0.5), 500).workspace.area,
        0.0
    );
    let above = assert_agrees(&r, &SliceSpec::z(-0.499999), 500);
    assert!(
        (above.workspace.area - 0.09938).abs() < 1e-4,
        "{}",
        above.workspace.area
    );
}

/// Regression (found by the plane family of the generator): in a plane where minors vanish
/// identically, two minors share a factor whose branches were traced through a node onto their
/// other factors, so the branch-level test kept both; their arcs between the same two vertices
/// were both on the union's boundary and its chain did not close (exit 3). Such arcs are now one
/// arc with two labels.
#[test]
fn regression_coincident_arcs_of_two_minors_in_an_anchor_plane() {
    let r = data("anchor-plane-shared-factor.toml");
    let spec = SliceSpec {
        orientation_deg: [-9.515758043031584, -7.901157551108719, -18.80478350703394],
        ..SliceSpec::z(0.37)
    };
    let s = assert_agrees(&r, &spec, 2000);
    assert!(
        (s.workspace.area - 0.2346).abs() < 2e-3,
        "{}",
        s.workspace.area
    );
}

/// Regression (issue reproduction): ipanema1's anchors lie on the box's floor z = 0, a plane
/// where minors vanish identically on the anchors' hull. Just above it the workspace is the full
/// 11.1744 m² (margins of 1e-9 and less), sliced as asked and reported near-degenerate with the
/// distance; in the plane itself there is no workspace.
#[test]
fn regression_ipanema1_just_above_its_anchor_plane_is_reported() {
    let r = cdpr_boundary::builtin("ipanema1").unwrap();
    for z in [1e-8, 1e-7, 1e-6] {
        let s = compute_slice(&r, &SliceSpec::z(z)).unwrap();
        assert!(
            (s.workspace.area - 11.1744).abs() < 1e-6,
            "z = {z}: {}",
            s.workspace.area
        );
        let d = s
            .degenerate
            .as_ref()
            .unwrap_or_else(|| panic!("z = {z}: not reported"));
        assert!(
            d.near() && (d.distance.unwrap() - z).abs() < 1e-3 * z,
            "z = {z}: {d:?}"
        );
        assert_eq!(d.snapped_from, None);
    }
}

/// Regression: a random 7-cable robot (`tests/data/crossing-chords-thin-strip.toml`) at
/// z = 0.4006 .. 0.4011 was refused with "the boundary crosses itself": its workspace has a
/// thin strip between two minors that meet at an acute angle, closer than the tracing tolerance
/// along a few centimetres, so a chord of one crossed the chords of the other. Crossing chords
/// of the union's boundary are now refined onto their curves until they do not cross.
#[test]
fn regression_crossing_chords_along_a_thin_strip() {
    let r = data("crossing-chords-thin-strip.toml");
    let area = |z: f64| assert_agrees(&r, &SliceSpec::z(z), 1000).workspace.area;
    let (lo, hi) = (area(0.4005), area(0.4012));
    for z in [0.4006, 0.4008, 0.40087890625, 0.4010] {
        let s = assert_agrees(&r, &SliceSpec::z(z), 1000);
        let a = s.workspace.area;
        assert!(a < lo && a > hi, "z = {z}: area {a} outside ({hi}, {lo})");
        if z == 0.4008 {
            // Inside the strip, 5e-4 m wide here.
            assert!(s.workspace.contains([-0.23, 0.41896]));
        }
    }
}

/// Regression: a random 9-cable robot at z = -0.0625 with a tolerance of 1e-3 m or coarser
/// (found by the mesh's cut check at 1.7e-2 m, whose slices are traced at a quarter of it) was
/// refused: "the workspace area 0 m² is smaller than sub-robot [1, 2, 3, 4, 5, 6, 7]'s
/// 0.119 m²". An intersection just before the seam of a closed branch (its last segment) was
/// located on the branch's first segment, the nearest within the window searched around the
/// segment pair that found it, which did not wrap round the seam; the arc cut there took a point
/// beyond its end, its classification read the signs of the next arc, and the union's boundary
/// did not close. The window now wraps, and a point whose nearest is the window's end is sought
/// along the whole branch.
#[test]
fn regression_an_intersection_next_to_a_closed_branch_seam_is_located() {
    let r = data("locate-across-closed-seam.toml");
    assert_coarse_tolerances_agree(&r, -0.0625, &[1e-3, 2e-3, 4.25e-3], (300, 1000), 1e-3, 0.0);
}

/// Regression: at a tolerance of 4.25e-3 m (the slices of a mesh's cut check at 1.7e-2 m),
/// two random 9-cable robots were refused with "a boundary vertex lies 8.3e-5 m (7.7e-5 m) off
/// minor 23 (61)". Both have a point where many minor curves nearly meet: their crossings, 19
/// curves' worth, spread wider than the merge distance, so no member of the merged cluster was
/// within it of every curve through the cluster. For the first (`concurrent-curves-cluster`,
/// z = -0.3125) the cluster's vertex is now the least-squares point of its curves. The
/// second's (`tiny-loop-near-multiple-point`, z = 0.3125) whole workspace is a speck of
/// 4e-8 m² there, smaller than the tolerance: its loop's merged crossings need only be within
/// the tolerance of their curves.
#[test]
fn regression_crossings_spread_at_a_near_multiple_point() {
    for (file, z, lp_points) in [
        ("concurrent-curves-cluster.toml", -0.3125, 1000),
        ("tiny-loop-near-multiple-point.toml", 0.3125, 300),
    ] {
        // The speck's area is within its own size times the tolerance.
        let r = data(file);
        let points = (lp_points, lp_points);
        assert_coarse_tolerances_agree(&r, z, &[4.25e-3, 1e-2], points, 1e-3, 1e-5);
    }
}

/// Regression: a random 9-cable robot, slices at z = -0.39 .. -0.17 with a tolerance of
/// 4.25e-3 m, refused with "a boundary vertex lies 3.4e-6 .. 4.5e-5 m off minor 83" (25 of 5 160
/// slices of the 40 random robots at that tolerance were refused, 16 at 1e-3 m). Where the
/// union's boundary passes straight through a merged crossing with curves that do not bound it,
/// its two arcs of one curve are joined into one and the crossing's vertex (a member of the
/// cluster, within the merge distance of this curve but not on it) became an interior vertex,
/// which the check holds to the curve itself. The joint is now projected onto the curve.
#[test]
fn regression_arcs_joined_at_a_merged_crossing_stay_on_their_curve() {
    let r = data("joined-arcs-at-a-merged-crossing.toml");
    for z in [-0.390625, -0.375, -0.3515625, -0.2265625, -0.171875] {
        assert_coarse_tolerances_agree(&r, z, &[4.25e-3], (200, 500), 2e-3, 0.0);
    }
}

/// Regression: a random 9-cable robot at z = 0.140625 with a tolerance of 2e-3 m or coarser
/// came back "a branch exceeds 2000000 vertices: choose a larger tolerance" (bad input, exit 2,
/// though a finer tolerance worked): a run from the box side left its branch for a closed one
/// with the long steps of the coarse tolerance and circled it until the vertex limit. A run
/// longer than any branch of a cubic can be (Crofton's bound) now has the curve traced again at a
/// quarter of the tolerance.
#[test]
fn regression_a_run_that_leaves_its_branch_is_traced_again() {
    let r = data("trace-runaway-at-coarse-tolerance.toml");
    assert_coarse_tolerances_agree(&r, 0.140625, &[2e-3, 4.25e-3, 1e-2], (300, 1000), 1e-3, 0.0);
}

/// Regression: vertices merged in a chain (each within the merge distance, 1/20 of the
/// tolerance, of the next) took the first one's position, farther from the chain's last curve
/// than the self-check allows, and the slice was refused: a random 7-cable robot at z = -0.4619
/// (four curve ends on the box side y = 0.5, 8.2e-7 m off minor 4) and a random 9-cable robot
/// at z = -0.2412 (2 of 40 980 slices of 20 random robots). Such a cluster's vertex is now the
/// member nearest to its farthest curve. (Taking the member nearest to the other members, by
/// position, fixed both but broke 3 of 10 000 degenerate cases.)
#[test]
fn regression_merge_chains_keep_their_vertex_central() {
    for (file, z) in [
        ("merge-chain-on-box-side.toml", -0.4619140625),
        ("merge-chain-interior.toml", -0.2412109375),
    ] {
        let r = data(file);
        let s = assert_agrees(&r, &SliceSpec::z(z), 1000);
        // Continuous with its neighbours 1e-4 m away.
        for dz in [-1e-4, 1e-4] {
            let n = assert_agrees(&r, &SliceSpec::z(z + dz), 300);
            assert!(
                (n.workspace.area - s.workspace.area).abs() < 0.02 * s.workspace.area,
                "{file}: {} at {z} vs {} at {}",
                s.workspace.area,
                n.workspace.area,
                z + dz
            );
        }
    }
}

/// Guards for the merge-chain fix: three degenerate designs (cases 16, 1194 and 5475 of
/// `DEGENERATE_CASES=2500`: nearly shared anchors, one planar in metres off the origin) that a
/// first version of it (re-placing a cluster's vertex by its members' positions) refused. They
/// slice and agree with the LP.
#[test]
fn regression_merge_chain_guards() {
    let cases: [(&str, SliceSpec); 3] = [
        (
            "merge-guard-16.toml",
            SliceSpec {
                orientation_deg: [-9.515758043031584, -7.901157551108719, -18.80478350703394],
                ..SliceSpec::z(0.370000001)
            },
        ),
        (
            "merge-guard-1194.toml",
            SliceSpec {
                orientation_deg: [-5.833709705313696, 0.0, 0.0],
                ..SliceSpec::z(3700.00001)
            },
        ),
        (
            "merge-guard-5475.toml",
            SliceSpec {
                tolerance: Some(1.4142135623730952e-7),
                ..planar(6.200202034675428)
            },
        ),
    ];
    for (file, spec) in cases {
        let r = data(file);
        let s = assert_agrees(&r, &spec, 500);
        assert!(s.workspace.area > 0.0, "{file}: empty");
    }
}

/// Regression (degenerate long run, 2 of 10 000 cases, exit 0): a minor only a few times its
/// rounding bound everywhere on the slice (four cables through one anchor, one of them 1e-8 m
/// off it; the plane through that anchor) lay below the rounding on every box side, so a side
/// was divided out of it as a factor although it is none, and the quotient's curve was traced
/// instead of the minor's (0.13 m off the minor by exact rational determinants). On the second
/// robot the wrong curves made a phantom region of 2.2e-4 m² that the LP and the sign test
/// reject (`pose` at its centroid: not closed). A side is now a factor only where the minor is
/// also small on it against its own coefficients.
#[test]
fn regression_a_faint_minor_keeps_its_curve() {
    let faint = data("faint-minor-off-box-side.toml");
    let spec = SliceSpec {
        orientation_deg: [-29.453962558751552, -21.7080593024569, -24.435526507724813],
        ..SliceSpec::z(0.5)
    };
    assert_agrees(&faint, &spec, 1000);
    let phantom = data("faint-minor-phantom-region.toml");
    let spec = SliceSpec {
        fixed: Some((cdpr_boundary::Axis::Y, 0.0)),
        orientation_deg: [-2.570085171827241, 0.0, 9.467144389085483],
        ..SliceSpec::z(0.0)
    };
    let s = assert_agrees(&phantom, &spec, 1000);
    assert!(
        s.workspace.area < 1e-6,
        "phantom region: {} m²",
        s.workspace.area
    );
}

/// Regression (degenerate long run, 4 of 10 000 cases): a minor with a repeated linear factor
/// (a rotation-symmetric frame with coplanar platform points; a box frame with a shared anchor)
/// is split by rounding into two curves about 3e-8 apart (normalized) on which |∇F| is about
/// 3e-8; the tracer followed one until the two met in the noise and stopped short there. Such a
/// run bounds no sign change wider than the rounding and is now dropped, not left with a free
/// end.
#[test]
fn regression_runs_on_a_repeated_factor_do_not_stop_short() {
    let r = data("repeated-factor-split-by-rounding.toml");
    let spec = SliceSpec {
        fixed: Some((cdpr_boundary::Axis::X, 0.28769643699779046)),
        tolerance: Some(0.00019649169876537255),
        ..SliceSpec::z(0.0)
    };
    assert_agrees(&r, &spec, 1000);
    let mm = data("repeated-factor-split-by-rounding-mm.toml");
    let spec = SliceSpec {
        fixed: Some((cdpr_boundary::Axis::X, -3.53006107496226e-5)),
        orientation_deg: [0.0, 0.0, -19.763511160038597],
        tolerance: Some(9.899494936611666e-6),
        ..SliceSpec::z(0.0)
    };
    assert_agrees(&mm, &spec, 1000);
}

/// Regression (degenerate long run, 4 of 10 000 cases refused; once a known limit): a planar
/// robot with two anchors 1e-7 m apart, one of them on the box side. The three minors through
/// both cables nearly share a line (where the two cables are parallel) and their curves run
/// within 1e-7 of each other along it; the sliver between the three had no consistent side and
/// the union's boundary did not close ("the workspace area 0 m² is smaller than sub-robot
/// [1, 2, 3, 4]'s"). It is answered by a retrace (0.148032 m², `--method grid` at 400² points:
/// 0.148069 m²). Reading such a minor's sign as its representative's within the alias reach
/// turned design 1573 of the long run into a wrong answer, so that did not land.
#[test]
fn regression_three_minors_along_one_line_are_answered() {
    let r = data("planar-nearly-shared-anchor-on-box.toml");
    let s = assert_agrees(&r, &planar(-2.9448411909073187), 2000);
    let a = s.workspace.area;
    assert!((a - 0.148069).abs() < 2e-3 * 0.148069, "area {a}");
    // Design 1573 (variant 1: millimetres of metres), anchors 1e-9 apart: refused ("1 hole(s)
    // lie in no region", later "the workspace area … is smaller than sub-robot
    // [1, 2, 3, 4, 6, 7, 8]'s") until arcs were cut at the crossings of the curves along them
    // (see `regression_nearly_coincident_curves_share_their_vertices`, the same design in metres).
    let r = data("nearly-shared-anchor-hole-mm.toml");
    let spec = SliceSpec {
        orientation_deg: [0.0, -17.385223858843787, 4.9629596556324245],
        tolerance: Some(1.4388586699901025e-6),
        ..SliceSpec::z(0.0005)
    };
    let s = assert_agrees(&r, &spec, 2000);
    // The metres design's 0.0032296 m² at z = 0.5, in millimetres of metres.
    let a = s.workspace.area;
    assert!((a - 0.0032296e-6).abs() < 1e-3 * a, "area {a}");
}

/// Regression (found by the mesh's long run, `random14`: a cut slice of its check): a random
/// 7-cable robot at z = -0.3875 with a tolerance of 1.73e-5 m was refused with "1 hole(s) lie in
/// no region". Four minors nearly meet there, closer than the tolerance: the chords of two of
/// them crossed where their curves (on which the signs are read) need not, and made a triangle
/// 3e-5 wide and 4e-7 high whose sides read as a hole with no region around it. Such a hole,
/// narrower than the tolerance, is left out and counted; a wider one is still refused.
#[test]
fn regression_a_sliver_hole_in_no_region_is_left_out() {
    let r = data("slice-sliver-hole-in-no-region.toml");
    let z = -0.38748535730354916;
    let fine = assert_agrees(&r, &SliceSpec::z(z), 1000).workspace.area;
    let s = assert_agrees(&r, &SliceSpec::z(z).tolerance(1.7320508075688774e-5), 1000);
    assert_eq!(s.stats.sliver_holes, 1);
    assert!(
        (s.workspace.area - fine).abs() < 1e-4 * fine,
        "{} vs {fine}",
        s.workspace.area
    );
}

/// Regression (found by the mesh's long run, `degenerate9-1`: a slice of its volume integral):
/// a degenerate 9-cable robot at z = -0.0332 was refused with "reported area 0.0020513 m² but
/// the emitted loops enclose 0.0020630 m²" (the true area is 0.0020609 m²). Newton's method on
/// a pair of minors that nearly touch leapt 0.0069 m (250 tolerances) to where 40 minors meet,
/// on another branch of minor 72, and the crossing split the branch it was not on: the
/// boundary got a spike there. A crossing must now lie on both branches that found it, else it
/// is sought by bisection along the pair's own chord.
#[test]
fn regression_a_crossing_is_placed_only_on_the_branches_it_lies_on() {
    let r = data("slice-crossing-on-another-branch.toml");
    let z = -0.03322767783441194;
    let a = assert_agrees(&r, &SliceSpec::z(z), 1000).workspace.area;
    let fine = assert_agrees(&r, &SliceSpec::z(z).tolerance(1e-7), 300)
        .workspace
        .area;
    assert!((a - fine).abs() < 1e-5 * fine, "{a} vs {fine}");
}

/// Regression (the degenerate long run, design 1573): cables 2 and 4 share a frame anchor and
/// cable 8 is anchored 1e-9 m beside it, so the ten minors through all three nearly share a
/// linear factor. Their curves crossed each other at random points along that line and their
/// arcs overlapped without sharing ends; the union's boundary did not close, and the slice was
/// refused at every tolerance ("the workspace area 0 m² is smaller than sub-robot
/// [1, 2, 3, 4, 6, 7, 8]'s 0.000334 m²"). An arc is now cut at the vertices of another curve
/// that runs along it, so the overlapping pieces join the same vertices.
#[test]
fn regression_nearly_coincident_curves_share_their_vertices() {
    let r = data("slice-nearly-coincident-curves.toml");
    let spec = SliceSpec::z(0.5).orientation([0.0, -17.385223858843787, 4.9629596556324245]);
    let fine = assert_agrees(&r, &spec.clone().tolerance(1e-5), 1000);
    assert_eq!(fine.stats.retraced_after, None);
    // CASPR's ray method (exact closure intervals along 20 000 rays) gives 0.0032295 m² here.
    let a = fine.workspace.area;
    assert!((a - 0.0032295).abs() < 1e-4 * a, "{a}");
    // At the long run's tolerance (1.4e-3 m) it is answered too, after a retrace.
    let coarse = assert_agrees(&r, &spec.tolerance(0.0014388586699901026), 1000);
    assert!((coarse.workspace.area - a).abs() < 1e-4 * a);
}

/// Regression (the mesh long run, design degenerate46-1): anchors 1e-8 m apart make the curves
/// of minors that nearly share a factor run within 1e-8 of the box of each other. At a requested
/// tolerance of 1.7e-5 m or coarser the slice contradicted itself at every retrace down to a
/// thousandth of it (2e-8 m still merges the curves), and the mesh refused the design with
/// exit 3. The last retrace is now at the floor (1e-8 of the box), where they come apart.
#[test]
fn regression_curves_apart_only_at_the_floor_are_retraced_there() {
    let r = data("slice-curves-at-the-floor.toml");
    let mut first = None;
    for tol in [1.7320508e-5, 2e-5, 1e-4] {
        let s = assert_agrees(&r, &SliceSpec::z(0.4375).tolerance(tol), 1000);
        assert!(s.stats.retraced_after.is_some(), "tolerance {tol}");
        let a = s.workspace.area;
        let a0 = *first.get_or_insert(a);
        assert!((a - a0).abs() < 1e-6 * a0, "tolerance {tol}: {a} vs {a0}");
        assert!((a - 0.0440537).abs() < 1e-6, "tolerance {tol}: {a}");
    }
    // The region closed only by sub-robot [1, 2, 3, 5, 7, 8, 9] needs cable 2's tension at 1e-8
    // of the others (its minor without cable 2 is that faint): inside in exact arithmetic, but
    // the LP's margin there is below its resolution. `verify` reports such points as ones the
    // LP cannot decide (the exact sign test agrees with the slice) and passes.
    let s = compute_slice(&r, &SliceSpec::z(0.4375)).unwrap();
    let rep = cdpr_boundary::verify(&r, &s, 40_000, 1).unwrap();
    assert!(rep.passed(), "{:?}", rep.disagreements);
    let blind: Vec<_> = rep.disagreements.iter().filter(|d| d.lp_blind).collect();
    assert_eq!(blind.len(), 1, "{:?}", rep.disagreements);
    assert!(blind[0].distance > 2.0 * s.tolerance && blind[0].traced && !blind[0].lp);
}

/// Regression (the degenerate long run, designs 126 and 692): a planar robot with anchors 1e-6
/// apart (and another pair 1e-9 apart), and a point mass in the plane scaled by 1e4 with two
/// anchors 0.01 m apart on the box's edge, were refused: "the workspace area 0 m² is smaller
/// than sub-robot [1, 2, 3, 4]'s 0.0222 m²". Curves a hair apart were traced as one at the
/// requested tolerance; traced 10 (1 000) times finer they come apart. A slice that contradicts
/// itself is now traced again finer, and the first retrace that passes every check is the
/// answer, with the first trace's contradiction in its stats.
#[test]
fn regression_a_self_contradicting_slice_is_traced_again_finer() {
    for (file, spec, fine_tol) in [
        (
            "retrace-nearly-shared-planar.toml",
            planar(-6.41031896894653),
            1e-8,
        ),
        (
            "retrace-nearly-shared-point-planar.toml",
            SliceSpec::planar(),
            1e-5,
        ),
    ] {
        let r = data(file);
        let s = assert_agrees(&r, &spec, 1000);
        let first = s.stats.retraced_after.as_ref();
        assert!(
            matches!(first, Some(Inconsistency::UnionSmallerThanPart { .. })),
            "{file}: {first:?}"
        );
        let requested = s.tolerance;
        assert!(s.stats.trace_tolerance < 0.2 * requested, "{file}");
        let fine = assert_agrees(&r, &spec.clone().tolerance(fine_tol), 300);
        assert_eq!(fine.stats.retraced_after, None, "{file}");
        let (a, b) = (s.workspace.area, fine.workspace.area);
        assert!((a - b).abs() < 1e-6 * b, "{file}: {a} vs {b}");
    }
}
