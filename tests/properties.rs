//! Property tests over random robots, checked against the closure LP (independent of minors).

mod common;

use cdpr_boundary::{
    builtin, compute_slice, compute_slice_jobs, fundamental_analysis, lp_closed, rank, sign_test,
    structure_matrix, verify, MinorSet, Pose, Robot, SliceSpec, BUILTIN_NAMES,
};
use common::{assert_residuals, assert_sub_robots_agree, random_planar, random_spatial, Rng};
use proptest::prelude::*;

/// Minors within this (relative) of zero may make the sign test and the LP disagree: the pose is
/// on (or within rounding of) a boundary candidate.
const NEAR_ZERO: f64 = 1e-9;

fn random_pose(robot: &Robot, rng: &mut Rng) -> Pose {
    let b = robot.bounds.expect("test robots have bounds");
    let mut p = [rng.range(b.x[0], b.x[1]), rng.range(b.y[0], b.y[1]), 0.0];
    if let Some(z) = b.z {
        p[2] = rng.range(z[0], z[1]);
    }
    let o = if robot.kind.rigid() {
        [
            rng.range(-20.0, 20.0),
            rng.range(-20.0, 20.0),
            rng.range(-30.0, 30.0),
        ]
    } else {
        [0.0; 3]
    };
    Pose {
        position: p,
        orientation_deg: o,
    }
}

/// Returns (poses compared, poses skipped near a minor zero set).
fn sign_vs_lp(robot: &Robot, poses: usize, rng: &mut Rng) -> (usize, usize) {
    let set = MinorSet::new(robot.cable_count(), robot.dof()).unwrap();
    let (mut compared, mut skipped) = (0, 0);
    for _ in 0..poses {
        let pose = random_pose(robot, rng);
        let Ok(a) = structure_matrix(robot, &pose) else {
            continue;
        };
        let st = sign_test(&a, &set);
        if st.min_relative_minor < NEAR_ZERO {
            skipped += 1;
            continue;
        }
        let lp = lp_closed(&a).unwrap();
        assert_eq!(
            st.closed, lp,
            "{}: sign test {} vs LP {lp} at {pose:?}",
            robot.name, st.closed
        );
        compared += 1;
    }
    (compared, skipped)
}

#[test]
fn sign_test_agrees_with_lp_on_10000_poses() {
    let mut rng = Rng(2024);
    let mut compared = 0;
    for name in BUILTIN_NAMES {
        let r = builtin(name).unwrap();
        compared += sign_vs_lp(&r, 700, &mut rng).0;
    }
    for i in 0..20 {
        let r = if i % 2 == 0 {
            random_spatial(&mut rng, 7 + i % 3)
        } else {
            random_planar(&mut rng, 4 + i % 2)
        };
        compared += sign_vs_lp(&r, 300, &mut rng).0;
    }
    assert!(compared >= 10_000, "only {compared} poses compared");
}

/// A fixed seed for reproducible CI runs; `PROPTEST_CASES` and `PROPTEST_RNG_SEED` override the
/// case count and the seed for a longer hunt (2000 random slices passed before this was committed).
fn config(cases: u32) -> ProptestConfig {
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
    ProptestConfig {
        cases: env("PROPTEST_CASES").map_or(cases, |c| c as u32),
        rng_seed: proptest::test_runner::RngSeed::Fixed(
            env("PROPTEST_RNG_SEED").unwrap_or(0x5EED_CAB1E),
        ),
        ..ProptestConfig::default()
    }
}

fn random_slice_case(seed: u64, config: usize) -> (Robot, SliceSpec) {
    let mut rng = Rng(seed);
    let (r, mut spec) = match config {
        0..=2 => (
            random_spatial(&mut rng, 7 + config),
            SliceSpec::z(rng.range(-0.3, 0.3)),
        ),
        _ => (random_planar(&mut rng, config + 1), SliceSpec::planar()),
    };
    spec.orientation_deg = if r.kind.dim() == 3 {
        [
            rng.range(-10.0, 10.0),
            rng.range(-10.0, 10.0),
            rng.range(-20.0, 20.0),
        ]
    } else {
        [0.0, 0.0, rng.range(-30.0, 30.0)]
    };
    (r, spec)
}

/// Regression: the tracer jumped across the gap between the two branches of a hyperbola near a
/// saddle point of a minor (a near-node), so two branches overlapped and a piece of the curve was
/// never traced; the union then lost a region (found by `random_slices_agree_with_lp`).
#[test]
fn regression_saddle_gap_near_a_multiple_point() {
    let (r, spec) = random_slice_case(6236776816893873584, 0);
    let s = compute_slice(&r, &spec).unwrap();
    let rep = verify(&r, &s, 2000, 9).unwrap();
    assert!(rep.passed(), "{:?}", rep.disagreements);
    assert!(s.workspace.regions.len() >= 2);
}

/// Regression: a branch leaving the box near a corner through the side its last chord did not
/// cross was clamped onto the corner, a vertex off the curve (found by `random_slices_agree_with_lp`).
#[test]
fn regression_exit_near_a_box_corner() {
    let (r, spec) = random_slice_case(369433394908464319, 2);
    let s = compute_slice(&r, &spec).unwrap();
    assert_residuals(&r, &s);
    assert!(verify(&r, &s, 1000, 4).unwrap().passed());
}

/// Regression: an edge seed whose first step left the box through the adjacent side (a branch
/// cutting a box corner) took its own start as the exit, so the branch was lost and the union's
/// boundary left open there: the workspace came out empty (1 in about 3 300 random slices,
/// found with `PROPTEST_RNG_SEED=987654321`).
#[test]
fn regression_edge_seed_exiting_through_the_adjacent_side() {
    let (r, spec) = random_slice_case(10185770572086303400, 2);
    let s = compute_slice(&r, &spec).unwrap();
    let rep = verify(&r, &s, 300, 10185770572086303400).unwrap();
    assert!(rep.passed(), "{} disagreements", rep.disagreements.len());
}

/// Regression: pairwise intersections at a multiple point of curves crossing at small angles
/// scattered by 1.2e-9 along the common tangent, just beyond the vertex merge distance, so the
/// union's boundary did not close and most of the workspace was lost (found with
/// `PROPTEST_RNG_SEED=31415`).
#[test]
fn regression_scattered_intersections_at_a_multiple_point() {
    let (r, spec) = random_slice_case(5179825972293006448, 2);
    let s = compute_slice(&r, &spec).unwrap();
    let rep = verify(&r, &s, 1000, 3).unwrap();
    assert!(rep.passed(), "{} disagreements", rep.disagreements.len());
    assert_residuals(&r, &s);
}

proptest! {
    #![proptest_config(config(48))]

    /// For m > n+1 the union of the sub-robots' sign tests equals the full robot's LP verdict
    /// away from minor zero sets (Carathéodory).
    #[test]
    fn union_of_sub_robots_is_the_full_workspace(seed in any::<u64>(), m in 8usize..=10, planar in any::<bool>()) {
        let mut rng = Rng(seed);
        let r = if planar { random_planar(&mut rng, m - 3) } else { random_spatial(&mut rng, m) };
        sign_vs_lp(&r, 40, &mut rng);
    }

    /// Lemma I (τ_ii = 0 at the optimum) and the theorem (every fundamental wrench balanced iff
    /// wrench-closed), against the LP.
    #[test]
    fn fundamental_wrenches_decide_closure(seed in any::<u64>(), which in 0usize..4) {
        let mut rng = Rng(seed);
        let r = match which {
            0 => builtin("kntu8").unwrap(),
            1 => builtin("ipanema1").unwrap(),
            2 => random_spatial(&mut rng, 8),
            _ => random_planar(&mut rng, 4),
        };
        let set = MinorSet::new(r.cable_count(), r.dof()).unwrap();
        let pose = random_pose(&r, &mut rng);
        let Ok(a) = structure_matrix(&r, &pose) else { return Ok(()) };
        if sign_test(&a, &set).min_relative_minor < 1e-6 {
            return Ok(()); // too close to the boundary for the solvers' tolerances
        }
        let cols = fundamental_analysis(&a).unwrap();
        for (i, c) in cols.iter().enumerate() {
            if let Some(tau) = c {
                prop_assert!(tau[i].abs() < 1e-5, "tau_{}{} = {}", i, i, tau[i]);
            }
        }
        let theorem = rank(&a) == a.nrows() && cols.iter().all(|c| c.is_some());
        prop_assert_eq!(theorem, lp_closed(&a).unwrap());
    }

    /// Random spatial (7, 8, 9 cables) and planar (4, 5 cables) robots: the traced slice agrees
    /// with the LP (disagreements only within 2× tolerance of the boundary) and every vertex lies
    /// on its curve.
    #[test]
    fn random_slices_agree_with_lp(seed in any::<u64>(), config in 0usize..5) {
        let (r, spec) = random_slice_case(seed, config);
        let s = compute_slice(&r, &spec).unwrap();
        // Threads change nothing (the same regions to the last bit).
        let threaded = compute_slice_jobs(&r, &spec, 2).unwrap();
        prop_assert!(threaded.workspace == s.workspace, "--jobs 2 differs (seed {})", seed);
        let rep = verify(&r, &s, 300, seed).unwrap();
        prop_assert!(rep.passed(), "{} disagreements; worst {:e} m (seed {})",
            rep.disagreements.len(),
            rep.disagreements.iter().map(|d| d.distance).fold(0.0, f64::max), seed);
        assert_residuals(&r, &s);
        assert_sub_robots_agree(&r, &s, spec.orientation_deg, 20, seed);
        // Nothing dropped silently on generic robots.
        prop_assert_eq!(s.stats.stuck_ends, 0, "stuck continuation ends (seed {})", seed);
        prop_assert_eq!(s.stats.joined_ends, 0, "joined branch ends (seed {})", seed);
        prop_assert_eq!(s.stats.open_chains, 0, "open boundary chains (seed {})", seed);
    }
}

/// `verify` (LP against the traced polygons) passes on 20 random robots of every kind.
#[test]
fn verify_passes_on_20_random_robots() {
    let mut rng = Rng(77);
    for i in 0..20 {
        let (r, spec) = match i % 4 {
            0 => (
                random_spatial(&mut rng, 8),
                SliceSpec::z(rng.range(-0.3, 0.3)),
            ),
            1 => (
                random_spatial(&mut rng, 10),
                SliceSpec::z(rng.range(-0.3, 0.3)),
            ),
            2 => (random_planar(&mut rng, 5), SliceSpec::planar()),
            _ => (random_planar(&mut rng, 4), SliceSpec::planar()),
        };
        let s = compute_slice(&r, &spec).unwrap();
        let rep = verify(&r, &s, 500, i).unwrap();
        assert!(rep.passed(), "robot {i}: {:?}", rep.disagreements);
    }
}

/// The analytic point-mass cases: the workspace is the open convex hull of the anchors, known in
/// closed form; both the sign test and the LP say so at random points inside and outside.
#[test]
fn analytic_point_masses_exact_inside_and_outside() {
    type Truth = fn([f64; 3]) -> (bool, f64);
    let cases: [(&str, Truth); 4] = [
        ("point-triangle", |p| {
            let d = p[0].min(p[1]).min(1.0 - p[0] - p[1]);
            (d > 0.0, d.abs())
        }),
        ("point-square", |p| {
            let d = (1.0 - p[0].abs()).min(1.0 - p[1].abs());
            (d > 0.0, d.abs())
        }),
        ("point-tetra", |p| {
            let d = p[0].min(p[1]).min(p[2]).min(1.0 - p[0] - p[1] - p[2]);
            (d > 0.0, d.abs())
        }),
        ("point-cube", |p| {
            let d = (0.5 - p[0].abs())
                .min(0.5 - p[1].abs())
                .min(0.5 - p[2].abs());
            (d > 0.0, d.abs())
        }),
    ];
    let mut rng = Rng(5);
    for (name, truth) in cases {
        let r = builtin(name).unwrap();
        let set = MinorSet::new(r.cable_count(), r.dof()).unwrap();
        let (mut inside, mut outside) = (0, 0);
        for _ in 0..2000 {
            let pose = random_pose(&r, &mut rng);
            let (want, margin) = truth(pose.position);
            if margin < 1e-9 {
                continue;
            }
            let Ok(a) = structure_matrix(&r, &pose) else {
                continue;
            };
            assert_eq!(
                sign_test(&a, &set).closed,
                want,
                "{name} sign test at {:?}",
                pose.position
            );
            assert_eq!(
                lp_closed(&a).unwrap(),
                want,
                "{name} LP at {:?}",
                pose.position
            );
            if want {
                inside += 1;
            } else {
                outside += 1;
            }
        }
        assert!(
            inside > 30 && outside > 30,
            "{name}: {inside} inside, {outside} outside"
        );
    }
}
