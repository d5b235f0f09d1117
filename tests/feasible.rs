//! The wrench-feasible workspace: slices against the tension LP (clarabel, one problem per vertex
//! of the required set: never the margin under test), the capacity margin against the LP along
//! its binding direction and in random directions, the controllable slice as the limit of huge
//! tension ranges, and the command line.

mod common;

use cdpr_boundary::{
    analyze_feasible_pose, builtin, compare_slices, compute_feasible_slice, compute_slice,
    structure_matrix, tension_distribution, verify, write_feasible_json, write_slice_json,
    FeasibleSpec, JsonOptions, Pose, Required, Robot, SliceFile, SliceSpec,
};
use common::degenerate::degenerate_case;
use common::{random_crane, random_planar, random_spatial, Rng};
use proptest::prelude::*;
use std::process::Command;

/// A robot file kept in `tests/data/`.
fn data_robot(file: &str) -> Robot {
    Robot::load(&format!("{}/tests/data/{file}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn caspr(name: &str) -> Robot {
    data_robot(&format!("caspr/{name}_cables.xml"))
}

/// The cases of the acceptance: a planar robot with a box of wrenches, kntu8 with a payload,
/// CoGiRo with its own limits and a payload, IPAnema 1 with a box of forces.
fn cases() -> Vec<(&'static str, Robot, SliceSpec, FeasibleSpec)> {
    vec![
        (
            "kntu-planar, wrench box",
            builtin("kntu-planar").unwrap(),
            SliceSpec::planar(),
            FeasibleSpec {
                force_min: Some(1.0),
                force_max: Some(100.0),
                wrench_box: Some(vec![[-5.0, 5.0], [-5.0, 5.0], [-0.5, 0.5]]),
                ..FeasibleSpec::default()
            },
        ),
        (
            "kntu8, 10 kg",
            builtin("kntu8").unwrap(),
            SliceSpec::z(-0.05),
            FeasibleSpec {
                force_min: Some(10.0),
                force_max: Some(500.0),
                payload: Some(10.0),
                ..FeasibleSpec::default()
            },
        ),
        (
            "CoGiRo, 50 kg",
            caspr("CoGiRo"),
            SliceSpec::z(2.0),
            FeasibleSpec {
                payload: Some(50.0),
                com: Some([0.1, 0.0, -0.2]),
                ..FeasibleSpec::default()
            },
        ),
        (
            "ipanema1, force box",
            builtin("ipanema1").unwrap(),
            SliceSpec::z(1.0),
            FeasibleSpec {
                force_min: Some(10.0),
                force_max: Some(720.0),
                wrench_box: Some(vec![
                    [-20.0, 20.0],
                    [-20.0, 20.0],
                    [0.0, 0.0],
                    [0.0, 0.0],
                    [0.0, 0.0],
                    [0.0, 0.0],
                ]),
                ..FeasibleSpec::default()
            },
        ),
    ]
}

#[test]
fn feasible_slices_agree_with_the_tension_lp_at_2000_points() {
    for (name, robot, spec, fs) in cases() {
        let s = compute_feasible_slice(&robot, &spec.clone().feasible(fs.clone())).unwrap();
        assert!(s.workspace.area > 0.0, "{name}: empty");
        let rep = verify(&robot, &s, 2000, 7).unwrap();
        assert!(
            rep.passed(),
            "{name}: {} disagreements, worst {:?}",
            rep.disagreements.len(),
            rep.disagreements.first()
        );
        // Every vertex on the boundary (a sign change of the margin within 1e-9 of the box).
        assert!(s.stats.max_vertex_distance <= 1e-9 * s.diagonal() * 1.5);
        println!(
            "{name}: area {:.6} m², {} vertices, {} facets, {} LP agreements of 2000",
            s.workspace.area,
            s.stats.vertices,
            s.facets.len(),
            rep.agree
        );
    }
}

/// With f_min > 0, f_max huge and the zero wrench, the feasible set is the controllable one.
#[test]
fn with_huge_limits_at_rest_the_feasible_slice_is_the_controllable_one() {
    let huge = FeasibleSpec {
        force_min: Some(1.0),
        force_max: Some(1e12),
        ..FeasibleSpec::default()
    };
    for (robot, spec) in [
        (builtin("kntu8").unwrap(), SliceSpec::z(-0.05)),
        (builtin("ipanema1").unwrap(), SliceSpec::z(1.0)),
        (
            builtin("kntu-planar").unwrap(),
            SliceSpec::planar().phi(10.0),
        ),
    ] {
        let f = compute_feasible_slice(&robot, &spec.clone().feasible(huge.clone())).unwrap();
        let c = compute_slice(&robot, &spec).unwrap();
        let mut a = Vec::new();
        write_feasible_json(&f, None, &mut a, JsonOptions::default()).unwrap();
        let mut b = Vec::new();
        write_slice_json(&c, &mut b, JsonOptions::default()).unwrap();
        let fa = SliceFile::from_json_str(std::str::from_utf8(&a).unwrap(), "f.json").unwrap();
        let fb = SliceFile::from_json_str(std::str::from_utf8(&b).unwrap(), "c.json").unwrap();
        assert!(fa.feasible.is_some() && fb.feasible.is_none());
        let cmp = compare_slices(&fa, &fb, None);
        assert!(
            cmp.matches,
            "{}: feasible {} vs controllable {} m², hausdorff {:?}",
            robot.name, f.workspace.area, c.workspace.area, cmp.hausdorff
        );
    }
}

/// The margin m with its direction d and worst wrench w*: pushing w* by (m + ε) along −d leaves
/// the available set (the LP finds no tensions), by (m − ε) along −d or along random directions
/// it stays inside (every vertex of the required set balanced).
#[test]
fn capacity_margins_equal_the_lps_at_500_poses() {
    let robot = builtin("kntu8").unwrap();
    let fs = FeasibleSpec {
        force_min: Some(10.0),
        force_max: Some(500.0),
        payload: Some(10.0),
        wrench_box: Some(vec![
            [-5.0, 5.0],
            [0.0, 0.0],
            [-2.0, 2.0],
            [0.0, 0.0],
            [-0.5, 0.5],
            [0.0, 0.0],
        ]),
        ..FeasibleSpec::default()
    };
    let mut rng = Rng(20261218);
    let (mut feasible, mut checked) = (0, 0);
    for _ in 0..500 {
        let p = [
            rng.range(-0.4, 0.4),
            rng.range(-0.4, 0.4),
            rng.range(-0.4, 0.4),
        ];
        let o = [
            rng.range(-5.0, 5.0),
            rng.range(-5.0, 5.0),
            rng.range(-10.0, 10.0),
        ];
        let pose = Pose {
            position: p,
            orientation_deg: o,
        };
        let rep = analyze_feasible_pose(&robot, &pose, &fs).unwrap();
        let a = structure_matrix(&robot, &pose).unwrap();
        let req = Required::new(&robot, o, &fs).unwrap();
        let lims = req.lp_limits();
        let m = rep.margin;
        let eps = 1e-6 * m.abs() + 1e-7 * 500.0;
        let shifted = |t: f64, dir: &[f64]| -> Vec<f64> {
            rep.worst_wrench
                .iter()
                .zip(dir)
                .map(|(w, d)| w - t * d)
                .collect()
        };
        let lp = |w: &[f64]| tension_distribution(&a, w, &lims).unwrap().feasible;
        assert!(
            !lp(&shifted(m + eps, &rep.direction)),
            "pose {p:?} {o:?}: margin {m} is too small"
        );
        assert_eq!(
            rep.feasible, rep.lp_feasible,
            "pose {p:?} {o:?}: margin {m}"
        );
        if m > eps {
            feasible += 1;
            assert!(
                lp(&shifted(m - eps, &rep.direction)),
                "pose {p:?} {o:?}: margin {m} is too large along its direction"
            );
            for _ in 0..4 {
                let mut u: Vec<f64> = (0..6).map(|_| rng.range(-1.0, 1.0)).collect();
                let len = u.iter().map(|x| x * x).sum::<f64>().sqrt();
                u.iter_mut().for_each(|x| *x /= len);
                for w in req.vertices() {
                    let moved: Vec<f64> =
                        w.iter().zip(&u).map(|(a, b)| a - (m - eps) * b).collect();
                    assert!(lp(&moved), "pose {p:?}: margin {m} too large along {u:?}");
                }
            }
        }
        checked += 1;
    }
    assert_eq!(checked, 500);
    assert!(feasible > 50, "only {feasible} feasible poses: a weak test");
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cdpr-boundary"))
}

/// A crane of n cables on the command line: the controllable slice is empty and says why (one
/// note naming `--feasible --payload`), exit 0; the wrench-feasible slice is the analytic
/// triangle; a pose reports its capacity margin.
#[test]
fn the_command_line_answers_a_crane_and_says_why_it_is_never_closed() {
    let dir = std::env::temp_dir().join(format!("cdpr-crane-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = format!(
        "{}/tests/data/feasible-point-crane.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let run = |args: &[&str]| {
        let out = bin().current_dir(&dir).args(args).output().unwrap();
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        (out.status.code(), text)
    };
    let (code, text) = run(&["slice", "--robot", &file, "--z", "0", "-o", "c.svg"]);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("workspace: empty"), "{text}");
    assert!(
        text.contains("note: 3 cables cannot wrench-close 3 DOF (that takes at least 4)")
            && text.contains("--feasible with --payload"),
        "{text}"
    );
    let feasible = [
        "--feasible",
        "--payload",
        "10",
        "--force-min",
        "0",
        "--force-max",
        "1e9",
    ];
    let mut args = vec!["slice", "--robot", &file, "--z", "0", "-o", "f.svg"];
    args.extend(feasible);
    let (code, text) = run(&args);
    assert_eq!(code, Some(0), "{text}");
    assert!(
        text.contains("wrench-feasible workspace area 1.500000000 m^2 in 1 region(s)"),
        "{text}"
    );
    let mut args = vec!["pose", "--robot", &file, "--at", "0.5,0.5,0"];
    args.extend(feasible);
    let (code, text) = run(&args);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("FEASIBLE"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_command_line_slices_verifies_and_reports_poses() {
    let dir = std::env::temp_dir().join(format!("cdpr-feasible-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // The planar robot with a box of wrenches, written to `out`.
    let planar = |out: &str| {
        bin()
            .current_dir(&dir)
            .args([
                "slice",
                "--robot",
                "kntu-planar",
                "--feasible",
                "--force-min",
                "1",
                "--force-max",
                "100",
                "--wrench-box=-5:5,-5:5,-0.5:0.5",
                "-o",
                out,
            ])
            .output()
            .unwrap()
    };
    let out = planar("kp.svg");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("wrench-feasible workspace area"), "{text}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("kp.json")).unwrap()).unwrap();
    assert_eq!(json["method"], "feasible");
    assert_eq!(json["feasible"]["required_vertices"], 8);
    // What was proved, said on the command line and kept in the file.
    let stats = &json["stats"];
    assert!(stats["certified_cells"].as_u64().unwrap() > 0, "{stats}");
    assert_eq!(stats["missed"], false);
    if stats["unresolved_cells"] == 0 {
        assert!(
            text.contains("(1.5 grid-cell diagonals) from the boundary"),
            "{text}"
        );
    } else {
        assert!(text.contains("could not be proved uniform"), "{text}");
    }
    assert!(stats["unproved_area"].as_f64().unwrap() > 0.0, "{stats}");
    assert!(json["facets"].as_array().unwrap().len() >= 2);
    let svg = std::fs::read_to_string(dir.join("kp.svg")).unwrap();
    assert!(svg.contains("wrench-feasible workspace") && svg.contains("facet {"));
    // verify reads the request back from the file and checks it with the tension LP.
    let v = bin()
        .current_dir(&dir)
        .args(["verify", "--slice", "kp.json", "--samples", "500"])
        .output()
        .unwrap();
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stdout));
    assert!(String::from_utf8_lossy(&v.stdout).contains("PASS"));
    // The same request twice writes the same bytes.
    let again = planar("kp2.svg");
    assert!(again.status.success());
    assert_eq!(
        std::fs::read(dir.join("kp.json")).unwrap(),
        std::fs::read(dir.join("kp2.json")).unwrap()
    );
    // pose --feasible: the margin, the binding facet, the tensions.
    let p = bin()
        .args([
            "pose",
            "--at",
            "0,0,0",
            "--feasible",
            "--force-min",
            "10",
            "--force-max",
            "500",
            "--payload",
            "10",
        ])
        .output()
        .unwrap();
    let t = String::from_utf8_lossy(&p.stdout);
    assert!(p.status.success(), "{t}");
    assert!(t.contains("capacity margin") && t.contains("FEASIBLE") && t.contains("binding facet"));
    let pj = bin()
        .args([
            "pose",
            "--at",
            "0,0,0",
            "--feasible",
            "--force-max",
            "500",
            "--json",
        ])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&pj.stdout).unwrap();
    assert_eq!(v["feasible"], true);
    assert!(v["margin"].as_f64().unwrap() > 0.0);
}

#[test]
fn bad_feasibility_requests_are_one_line_and_exit_2() {
    for (args, needle) in [
        (
            vec!["pose", "--at", "0,0,0", "--feasible"],
            "cable 1 has no force_max",
        ),
        (
            vec![
                "slice",
                "--z",
                "0",
                "--feasible",
                "--force-max",
                "100",
                "--wrench-box=1:0,0:0,0:0,0:0,0:0,0:0",
            ],
            "needs finite lo <= hi",
        ),
        (
            vec![
                "slice",
                "--z",
                "0",
                "--feasible",
                "--force-max",
                "100",
                "--wrench-box=0:1",
            ],
            "expected 6 ranges",
        ),
        (
            vec![
                "pose",
                "--at",
                "0,0,0",
                "--feasible",
                "--force-min",
                "5",
                "--force-max",
                "1",
            ],
            "is not below --force-max",
        ),
        (
            vec![
                "pose",
                "--at",
                "0,0,0",
                "--wrench",
                "0,0,0,0,0,0",
                "--wrench",
                "1,0,0,0,0,0",
            ],
            "needs --feasible",
        ),
        (
            vec![
                "slice",
                "--z",
                "0",
                "--feasible",
                "--force-max",
                "100",
                "--payload=-1",
            ],
            "expected a finite mass",
        ),
        (
            vec![
                "slice",
                "--z",
                "0",
                "--feasible",
                "--force-max",
                "100",
                "--resolution",
                "2",
            ],
            "--resolution 2",
        ),
    ] {
        let out = bin().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
    }
}

/// Random robots (spatial and planar, generic and degenerate: shared anchors, anchors on the box,
/// symmetric frames, other units; and suspended cranes of exactly n cables, which are never
/// wrench-closed), random limits, payloads and wrench boxes: the slice agrees with
/// the tension LP at 300 points (within 2x tolerance of the boundary excepted), or it refuses
/// itself as bad input; never a wrong region, never a self-check failure.
fn random_feasible_case(seed: u64, kind: usize) -> (Robot, SliceSpec, FeasibleSpec) {
    let mut rng = Rng(seed);
    let (robot, spec) = match kind {
        0 => (
            random_spatial(&mut rng, 8),
            SliceSpec::z(rng.range(-0.3, 0.3)),
        ),
        1 => (
            random_planar(&mut rng, 4 + (seed % 3) as usize),
            SliceSpec::planar().phi(rng.range(-20.0, 20.0)),
        ),
        2 => {
            let c = degenerate_case(seed, (seed % 2) as usize, 0);
            (c.robot(), c.spec.clone())
        }
        _ => {
            let robot = random_crane(&mut rng, (seed % 3) as usize);
            let spec = if robot.kind.dim() == 2 {
                SliceSpec::planar().phi(rng.range(-20.0, 20.0))
            } else {
                SliceSpec::z(rng.range(-0.4, 0.3))
            };
            (robot, spec)
        }
    };
    let n = robot.dof();
    let hi = rng.range(50.0, 1000.0);
    // A crane (m = n) holds its payload against gravity: without one its only feasible poses
    // are those where the limits allow zero tension, so it always gets one, of a useful weight.
    let crane = !robot.can_be_wrench_closed();
    // Drawn in the order the other kinds always drew them (their cases stay as they were).
    let force_min = Some(rng.range(0.0, 0.2) * hi);
    let weight = if crane {
        Some(rng.range(0.05, 0.5) * hi)
    } else {
        (rng.next() < 0.7).then(|| rng.range(0.0, 0.05) * hi)
    };
    let fs = FeasibleSpec {
        force_min,
        force_max: Some(hi),
        payload: weight.map(|w| w / 9.80665),
        wrench_box: (rng.next() < 0.5).then(|| {
            (0..n)
                .map(|k| {
                    let r = if k < 2 {
                        rng.range(0.0, 0.05) * hi
                    } else {
                        0.0
                    };
                    [-r, r]
                })
                .collect()
        }),
        ..FeasibleSpec::default()
    };
    (robot, spec, fs)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(6),
        rng_seed: proptest::test_runner::RngSeed::Fixed(
            std::env::var("PROPTEST_RNG_SEED").ok().and_then(|v| v.parse().ok()).unwrap_or(0xFEA5_1B1E),
        ),
        ..ProptestConfig::default()
    })]
    #[test]
    fn random_feasible_slices_agree_with_the_lp(seed in 0u64..1_000_000, kind in 0usize..3) {
        check_random_feasible_case(seed, kind)?;
    }

    /// Cranes (m = n, never wrench-closed, always a payload): a stream of their own, so that
    /// adding them left the other kinds' cases as they were.
    #[test]
    fn random_crane_feasible_slices_agree_with_the_lp(seed in 0u64..1_000_000) {
        check_random_feasible_case(seed, 3)?;
    }
}

/// The property test's check of one random case (see `random_feasible_case`).
fn check_random_feasible_case(seed: u64, kind: usize) -> Result<(), TestCaseError> {
    let (robot, spec, fs) = random_feasible_case(seed, kind);
    match compute_feasible_slice(&robot, &spec.clone().feasible(fs.clone())) {
        Ok(s) => {
            let rep = verify(&robot, &s, 300, seed).unwrap();
            prop_assert!(
                rep.passed(),
                "seed {} kind {}: {} disagreements, first {:?}",
                seed,
                kind,
                rep.disagreements.len(),
                rep.disagreements.first()
            );
            // The box-wide points rarely land in a region far smaller than the box (a horn
            // missed beside one did): the LP around the regions too, unless the slice says
            // that the largest grid still saw features finer than its cells.
            let flagged = s.stats.missed || s.stats.unrefined > 0;
            if !s.workspace.regions.is_empty() && !flagged {
                let (wrong, _) = lp_around_regions(&robot, &spec, &fs, &s, 200);
                prop_assert!(
                    wrong.is_empty(),
                    "seed {} kind {}: the LP disagrees around the regions at {:?}",
                    seed,
                    kind,
                    wrong.first()
                );
            }
        }
        Err(e) => {
            let class = cdpr_boundary::error_class(&e);
            prop_assert_eq!(
                class,
                Some(cdpr_boundary::ErrorClass::BadInput),
                "seed {} kind {}: {}",
                seed,
                kind,
                e
            );
        }
    }
    Ok(())
}

/// A thin region between the grid's nodes (found by the property test, when cells whose margins
/// were small for their slope were probed): found now because no cell is settled unless a bound
/// proves it, or by pieces reaching beyond their cells.
#[test]
fn regression_a_thin_feasible_region_between_grid_nodes_is_found() {
    let robot = data_robot("feasible-thin-region.toml");
    let spec = SliceSpec::planar().phi(-15.159257393275972);
    let fs = FeasibleSpec {
        force_min: Some(17.112114646971097),
        force_max: Some(341.92624617262607),
        payload: Some(1.04330997165857),
        ..FeasibleSpec::default()
    };
    let s = compute_feasible_slice(&robot, &spec.clone().feasible(fs.clone())).unwrap();
    // The point the property test found: 0.22 m from the 64-cell grid's boundary, margin 0.22 N.
    assert!(s.contains([0.4052154596152846, 0.8201657529353716]));
    let rep = verify(&robot, &s, 2000, 3).unwrap();
    assert!(rep.passed(), "{:?}", rep.disagreements.first());
}

/// KNOWN FAILURE: two horns of this workspace taper to cusps thinner than the finest grid, which
/// cuts them into pieces (35 regions); the LP finds feasible points 0.6 mm from the traced
/// boundary (`cargo test --release --test feasible -- --ignored`). The boundary follower gets
/// round both cusps (one tip cut off below the tolerance), but another loop runs along a ridge
/// where the margin's maximum is about 1e-13 N (a sliver of no measurable width, along
/// (0.98, 0.20) through (−0.45, −0.86)) and it gives up there, so the grid's loops stand.
#[test]
#[ignore]
fn regression_cusps_thinner_than_the_grid_are_traced_to_their_tips() {
    let robot = data_robot("feasible-thin-cusp.toml");
    let fs = FeasibleSpec {
        force_min: Some(49.21857592923725),
        force_max: Some(865.2629283187015),
        ..FeasibleSpec::default()
    };
    let spec = SliceSpec::planar().phi(5.448273637248807).feasible(fs);
    let s = compute_feasible_slice(&robot, &spec).unwrap();
    assert!(s.contains([0.9447955583005521, 0.7898927866553587]));
    let rep = verify(&robot, &s, 20_000, 419682).unwrap();
    assert!(rep.passed(), "{:?}", rep.disagreements.first());
}

/// A feasible region 4 cm long and 1 cm wide in a 1 m box, thinner than the default grid's cells:
/// the 64-cell grid saw two pieces of it, four pieces could not be refined, and the slice had
/// 60 % of its area with exit 0. Unrefined pieces now double the grid. Checked against the LP on
/// a lattice over the feature (the box-wide `verify` puts few points in so small a region).
#[test]
fn regression_a_region_thinner_than_its_cells_doubles_the_grid() {
    let robot = data_robot("feasible-thin-sliver.toml");
    let fs = FeasibleSpec {
        force_min: Some(24.534386114472685),
        force_max: Some(490.6574206636549),
        ..FeasibleSpec::default()
    };
    let z = 0.24408103191505898;
    let s = compute_feasible_slice(&robot, &SliceSpec::z(z).feasible(fs.clone())).unwrap();
    assert!(s.contains([-0.3611172801574377, 0.4450023319505786]));
    let req = Required::new(&robot, [0.0; 3], &fs).unwrap();
    let (mut inside, mut compared) = (0, 0);
    for i in 0..=60 {
        for j in 0..=40 {
            let q = [
                -0.45 + 0.15 * i as f64 / 60.0,
                0.38 + 0.09 * j as f64 / 40.0,
            ];
            if s.workspace.boundary_distance(q) <= 2.0 * s.tolerance {
                continue;
            }
            let pose = Pose {
                position: [q[0], q[1], z],
                orientation_deg: [0.0; 3],
            };
            let a = structure_matrix(&robot, &pose).unwrap();
            let lp = cdpr_boundary::lp_feasible(&a, &req).unwrap();
            assert_eq!(lp, s.contains(q), "at {q:?}");
            compared += 1;
            inside += usize::from(lp);
        }
    }
    assert!(compared > 2000 && inside > 20, "{compared} {inside}");
}

/// A crane's horn towards an anchor beyond the box corner, narrower than the finest grid's
/// cells (the crane stream of the property test): the grid flagged it and the LP found feasible
/// points 4 mm from its boundary; followed by continuation now, and the LP agrees box-wide and
/// around the region.
#[test]
fn regression_a_cranes_horn_towards_an_anchor_is_followed() {
    let robot = data_robot("feasible-crane-horn.toml");
    assert!(!robot.can_be_wrench_closed());
    let fs = FeasibleSpec {
        force_min: Some(107.62654284108301),
        force_max: Some(683.3875174368652),
        payload: Some(23.02261547124601),
        wrench_box: Some(vec![
            [-31.4581786730396, 31.4581786730396],
            [-8.253929499203062, 8.253929499203062],
            [0.0, 0.0],
        ]),
        ..FeasibleSpec::default()
    };
    let spec = SliceSpec::planar().phi(-19.329509767140735);
    let s = compute_feasible_slice(&robot, &spec.clone().feasible(fs.clone())).unwrap();
    assert!(s.stats.followed_loops > 0, "{:?}", s.stats);
    assert!(!s.stats.missed && s.stats.unrefined == 0, "{:?}", s.stats);
    assert!(s.contains([0.4608662497408039, 0.4913034580009127]));
    let rep = verify(&robot, &s, 2000, 115138).unwrap();
    assert!(rep.passed(), "{:?}", rep.disagreements.first());
    let (wrong, _) = lp_around_regions(&robot, &spec, &fs, &s, 400);
    assert!(wrong.is_empty(), "{:?}", wrong.first());
}

/// Like `feasible-thin-cusp.toml`: a horn runs into the box corner at (−0.86, 0.86) and tapers
/// to a tip thinner than the finest grid (512 cells); the LP found a feasible point 5.9 mm from
/// the grid's boundary. Followed by continuation now, to its tip.
#[test]
fn regression_a_horn_into_a_corner_is_traced_to_its_tip() {
    let robot = data_robot("feasible-corner-horn.toml");
    let fs = FeasibleSpec {
        force_min: Some(100.41538595439263),
        force_max: Some(729.3587309957148),
        payload: Some(0.5042302063164549),
        ..FeasibleSpec::default()
    };
    let spec = SliceSpec::planar().phi(-5.19121556387427).feasible(fs);
    let s = compute_feasible_slice(&robot, &spec).unwrap();
    assert!(s.stats.followed_loops > 0, "{:?}", s.stats);
    assert!(s.contains([-0.8624916159350926, 0.8554887198023151]));
    let rep = verify(&robot, &s, 4000, 7).unwrap();
    assert!(rep.passed(), "{:?}", rep.disagreements.first());
}

/// A straight sliver narrower than the finest grid's cells (found by the property test once its
/// stream changed): the grid cut it into fragments, flagged it (`missed`, 20 unrefined pieces),
/// and the LP found feasible points 0.7 mm from the traced boundary. The boundary is now
/// followed by continuation from the grid's vertices, to the sliver's tip.
#[test]
fn regression_a_sliver_narrower_than_the_finest_grid_is_followed_whole() {
    let robot = data_robot("feasible-diagonal-sliver.toml");
    let fs = FeasibleSpec {
        force_min: Some(113.1964301675718),
        force_max: Some(878.4656436404778),
        ..FeasibleSpec::default()
    };
    let spec = SliceSpec::planar().phi(12.434022192922221);
    let s = compute_feasible_slice(&robot, &spec.clone().feasible(fs.clone())).unwrap();
    assert!(s.stats.followed_loops > 0, "{:?}", s.stats);
    assert!(!s.stats.missed && s.stats.unrefined == 0, "{:?}", s.stats);
    assert!(s.contains([-0.061253408711648305, 0.9343447716198032]));
    let rep = verify(&robot, &s, 2000, 735425).unwrap();
    assert!(rep.passed(), "{:?}", rep.disagreements.first());
    let (wrong, _) = lp_around_regions(&robot, &spec, &fs, &s, 400);
    assert!(wrong.is_empty(), "{:?}", wrong.first());
}

/// IPAnema 1 at z = 1 with a box of ±20 N in x, y, z and ±1 N m: along the region's top-right bend
/// two facets (subsets 5, sign −, and 26, sign +) nearly coincide, and the
/// crease between them, ill-conditioned, fell beyond its chord's end: the boundary folded back
/// (0.6 mm), the next refinement of the folded piece marched 3.5 m through the region, and only a
/// probe and a doubled grid (0.38–0.44 s instead of 0.33) saved the answer; with the march
/// guarded alone the slice was refused (the boundary crossed itself). Creases now lie between
/// their chord's ends, and a piece with the boundary behind it is bracketed from that side.
#[test]
fn regression_a_crease_of_nearly_coincident_facets_does_not_fold_the_boundary() {
    let robot = builtin("ipanema1").unwrap();
    let mut range = vec![[-20.0, 20.0]; 3];
    range.extend([[-1.0, 1.0]; 3]);
    let fs = FeasibleSpec {
        force_min: Some(1.0),
        force_max: Some(3000.0),
        wrench_box: Some(range),
        ..FeasibleSpec::default()
    };
    let s = compute_feasible_slice(&robot, &SliceSpec::z(1.0).feasible(fs)).unwrap();
    // Traced on the first grid: nothing was missed, nothing crossed.
    assert_eq!(s.stats.cells, [64, 48]);
    assert_eq!(s.stats.unrefined, 0);
    let rep = verify(&robot, &s, 2000, 3).unwrap();
    assert!(rep.passed(), "{:?}", rep.disagreements.first());
}

/// The horns of point-square's feasible region run into its top anchors, narrower than a cell:
/// the pieces that closed them inside their cells missed 0.8 mm of horn (the LP found the point
/// below inside); they now reach beyond their cells to the tips.
#[test]
fn regression_horns_into_the_anchors_are_traced_beyond_their_cells() {
    let robot = builtin("point-square").unwrap();
    let fs = FeasibleSpec {
        force_max: Some(10.0),
        payload: Some(0.5),
        ..FeasibleSpec::default()
    };
    let s = compute_feasible_slice(&robot, &SliceSpec::planar().feasible(fs)).unwrap();
    assert!(s.contains([-0.986089259, 0.991415238]));
    assert_eq!(s.stats.unrefined, 0);
    let rep = verify(&robot, &s, 20_000, 1).unwrap();
    assert!(rep.passed(), "{:?}", rep.disagreements.first());
}

/// Found by `with_huge_limits_at_rest_the_feasible_slice_is_the_controllable_one` when roots
/// were first found on one facet function at a time: with f_max = 1e12 N and f_min = 1 N a
/// facet function's slopes on the two sides of its kink differ by twelve orders of magnitude,
/// Illinois steps crawled (2 % a step) and the iteration cap left a bracket wider than the root
/// width, so a vertex at (-0.234375, 0.33045) sat 1.6e-9 m inside the boundary and the self-check
/// refused the slice. Stalled steps now bisect.
#[test]
fn regression_roots_at_a_kink_with_slopes_1e12_apart_reach_the_last_bits() {
    let robot = data_robot("feasible-kinked-root.toml");
    let fs = FeasibleSpec {
        force_min: Some(1.0),
        force_max: Some(1e12),
        ..FeasibleSpec::default()
    };
    let s = compute_feasible_slice(&robot, &SliceSpec::z(-0.05).feasible(fs)).unwrap();
    assert!(s.stats.max_vertex_distance <= 1e-9 * s.diagonal() * 1.5);
    // The LP cannot decide next to the boundary at this force scale; the controllable slice can.
    let c = compute_slice(&robot, &SliceSpec::z(-0.05)).unwrap();
    let diff = (s.workspace.area - c.workspace.area).abs();
    assert!(diff < 1e-4, "{} vs {}", s.workspace.area, c.workspace.area);
}

/// The tension LP's verdict at `n` random points of the slice's regions' bounding box (grown by a
/// half, within the slice's box), compared with the slice's, points within twice the tolerance of its boundary skipped:
/// the disagreements, and how many points the LP found feasible.
fn lp_around_regions(
    robot: &Robot,
    spec: &SliceSpec,
    fs: &FeasibleSpec,
    s: &cdpr_boundary::FeasibleSlice,
    n: usize,
) -> (Vec<[f64; 2]>, usize) {
    let req = Required::new(robot, spec.orientation_deg, fs).unwrap();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in s
        .workspace
        .regions
        .iter()
        .flat_map(|r| r.outer.iter().flat_map(|a| a.points.iter()))
    {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    // Grown, but not beyond the slice's box.
    for k in 0..2 {
        let grow = (hi[k] - lo[k]) / 4.0;
        lo[k] = (lo[k] - grow).max(s.bounds[k][0]);
        hi[k] = (hi[k] + grow).min(s.bounds[k][1]);
    }
    let axis = |a: cdpr_boundary::Axis| {
        cdpr_boundary::Axis::ALL
            .iter()
            .position(|x| *x == a)
            .unwrap()
    };
    let mut rng = Rng(7);
    let (mut wrong, mut feasible) = (Vec::new(), 0);
    for _ in 0..n {
        let q = [rng.range(lo[0], hi[0]), rng.range(lo[1], hi[1])];
        if s.workspace.boundary_distance(q) < 2.0 * s.tolerance {
            continue;
        }
        let mut position = [0.0; 3];
        position[axis(s.axes[0])] = q[0];
        position[axis(s.axes[1])] = q[1];
        if let Some((ax, v)) = s.fixed {
            position[axis(ax)] = v;
        }
        let pose = Pose {
            position,
            orientation_deg: spec.orientation_deg,
        };
        let lp =
            cdpr_boundary::lp_feasible(&structure_matrix(robot, &pose).unwrap(), &req).unwrap();
        feasible += usize::from(lp);
        if lp != s.contains(q) {
            wrong.push(q);
        }
    }
    (wrong, feasible)
}

/// Wrench-feasible regions far smaller than the grid's coarse cells, which the old rule (a cell
/// is uniform when its corners' margins are large for the slope between them) settled as
/// outside: three slices came out empty with exit 0 (`tests/data/feasible-missed-*.toml`, found
/// when cells were first proved). Now a cell is settled only when a bound proves it uniform.
/// Each region is checked with the tension LP at random points around it.
#[test]
fn regression_feasible_regions_smaller_than_a_coarse_cell_are_found() {
    let cases = [
        (
            "feasible-missed-in-a-large-box.toml",
            SliceSpec::planar(),
            FeasibleSpec {
                force_min: Some(51.68471211202461),
                force_max: Some(905.507105852145),
                payload: Some(4.6059726488481845),
                wrench_box: Some(vec![
                    [-1.908713303557644, 1.908713303557644],
                    [-18.545446484622676, 18.545446484622676],
                    [0.0, 0.0],
                ]),
                ..FeasibleSpec::default()
            },
            [-0.3594844531938214, -0.11182415760704847],
            0.15,
            true,
        ),
        (
            "feasible-missed-in-a-101m-box.toml",
            SliceSpec::planar().phi(24.045549775639522),
            FeasibleSpec {
                force_min: Some(5.5792806767943),
                force_max: Some(99.02910127205516),
                payload: Some(0.022234988736221276),
                ..FeasibleSpec::default()
            },
            [0.042838274264178605, -0.28638899938208434],
            0.04,
            // A valley of margins within 0.1 N of zero (of 99 N) beside the region stays
            // unresolved down to a 256th of a cell.
            false,
        ),
        (
            "feasible-missed-small-island.toml",
            SliceSpec::z(-0.16590875192057097),
            FeasibleSpec {
                force_min: Some(12.39632393311874),
                force_max: Some(729.012369330645),
                payload: Some(3.379888138748568),
                ..FeasibleSpec::default()
            },
            [-0.47605749985020285, -0.4095514751799334],
            1.2e-4,
            true,
        ),
    ];
    for (file, spec, fs, deep, area, proved) in cases {
        let robot = data_robot(file);
        let s = compute_feasible_slice(&robot, &spec.clone().feasible(fs.clone())).unwrap();
        assert!(s.contains(deep), "{file}: area {}", s.workspace.area);
        assert!(s.workspace.area > area, "{file}: area {}", s.workspace.area);
        if proved {
            assert_eq!(s.stats.unresolved_cells, 0, "{file}");
        }
        let (wrong, feasible) = lp_around_regions(&robot, &spec, &fs, &s, 300);
        assert!(feasible > 10, "{file}: {feasible}");
        assert!(
            wrong.is_empty(),
            "{file}: the LP disagrees at {:?}",
            wrong.first()
        );
    }
}

/// An empty feasible slice had area −0 (an empty sum), printed "-0.000000000 m^2" and written
/// `"area":-0.0`; it is 0, and the command line says the box was proved infeasible.
#[test]
fn regression_an_empty_feasible_slice_has_area_zero_and_says_it_was_proved() {
    let fs = FeasibleSpec {
        force_max: Some(10.0),
        payload: Some(100.0),
        ..FeasibleSpec::default()
    };
    let kntu8 = cdpr_boundary::builtin("kntu8").unwrap();
    let s = compute_feasible_slice(&kntu8, &SliceSpec::z(-0.05).feasible(fs)).unwrap();
    assert!(s.workspace.regions.is_empty());
    assert_eq!(s.workspace.area.to_bits(), 0.0f64.to_bits());
    assert_eq!(s.stats.unresolved_cells, 0);
    let dir = std::env::temp_dir().join(format!("cdpr-feasible-empty-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = bin()
        .current_dir(&dir)
        .args([
            "slice",
            "--z",
            "-0.05",
            "--feasible",
            "--force-max",
            "10",
            "--payload",
            "100",
            "-o",
            "e.svg",
        ])
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("area 0.000000000 m^2"), "{text}");
    assert!(
        text.contains("proved: no pose of the box is feasible"),
        "{text}"
    );
    let json = std::fs::read_to_string(dir.join("e.json")).unwrap();
    assert!(json.contains(r#""workspace":{"area":0.0,"#), "{json}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every CASPR model kept in `tests/data/caspr/` (copies of `../shared/caspr-models/`) with a
/// 10 kg payload, its own tension limits (or [1, 1000] N where the file has none), at three
/// heights of its box (or between its anchors; planar models in their plane): a model the tool refuses is
/// refused as bad input with one line; every slice agrees with the tension LP box-wide and
/// around its regions, and says what it proved.
#[test]
fn every_caspr_model_slices_feasibly_and_agrees_with_the_lp() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/caspr");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with("_cables.xml"))
        .collect();
    files.sort();
    assert!(files.len() >= 6, "{files:?}");
    let (mut sliced, mut nonempty) = (0, 0);
    for path in &files {
        let robot = match Robot::load(&path.to_string_lossy()) {
            Ok(r) => r,
            Err(e) => {
                let text = e.to_string();
                assert!(!text.contains('\n'), "{}: {text}", path.display());
                assert_eq!(
                    cdpr_boundary::error_class(&e),
                    Some(cdpr_boundary::ErrorClass::BadInput),
                    "{}: {text}",
                    path.display()
                );
                continue;
            }
        };
        let own = robot.cables.iter().all(|c| c.force_max.is_some());
        let fs = FeasibleSpec {
            force_min: (!own).then_some(1.0),
            force_max: (!own).then_some(1000.0),
            payload: Some(10.0),
            ..FeasibleSpec::default()
        };
        let specs: Vec<SliceSpec> = if robot.kind.dim() == 2 {
            vec![SliceSpec::planar()]
        } else {
            // The file's box, else the anchors' heights.
            let z = robot.cables.iter().map(|c| c.base[2]);
            let anchors = z.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), z| {
                (a.min(z), b.max(z))
            });
            // Anchors all at one height (a crane such as NIST RoboCrane) span no heights: then
            // the heights below them, as far down as the anchors reach sideways.
            let spread = robot
                .cables
                .iter()
                .fold(0.0f64, |d, c| d.max(c.base[0].abs()).max(c.base[1].abs()));
            let anchors = if anchors.1 - anchors.0 > 1e-9 * spread {
                anchors
            } else {
                (anchors.0 - spread, anchors.0)
            };
            let (lo, hi) = robot
                .bounds
                .as_ref()
                .and_then(|b| b.z)
                .map_or(anchors, |z| (z[0], z[1]));
            [0.3, 0.5, 0.7]
                .iter()
                .map(|t| SliceSpec::z(lo + t * (hi - lo)))
                .collect()
        };
        for spec in specs {
            let name = format!("{} {:?}", robot.name, spec.fixed);
            let s = compute_feasible_slice(&robot, &spec.clone().feasible(fs.clone()))
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            sliced += 1;
            let rep = verify(&robot, &s, 400, 11).unwrap();
            assert!(rep.passed(), "{name}: {:?}", rep.disagreements.first());
            assert!(s.stats.certified_cells > 0, "{name}: {:?}", s.stats);
            if !s.workspace.regions.is_empty() {
                nonempty += 1;
                if !(s.stats.missed || s.stats.unrefined > 0) {
                    let (wrong, _) = lp_around_regions(&robot, &spec, &fs, &s, 200);
                    assert!(wrong.is_empty(), "{name}: {:?}", wrong.first());
                }
            }
        }
    }
    assert!(
        sliced >= 13 && nonempty >= 9,
        "sliced {sliced}, nonempty {nonempty}"
    );
}

/// The feasible slice's regions as polygons of their arcs' points (outer boundaries only).
fn outer_points(s: &cdpr_boundary::FeasibleSlice) -> Vec<[f64; 2]> {
    s.workspace
        .regions
        .iter()
        .flat_map(|r| r.outer.iter().flat_map(|a| a.points.iter().copied()))
        .collect()
}

/// Analytic: a point mass hung from three anchors at z = 2 (m = n = 3, never wrench-closed).
/// With a payload the tensions t_i = s_i L_i solve Σ s_i (a_i − p) = (0, 0, m g), so s ≥ 0
/// exactly when p's projection lies in the anchors' triangle, at every height below them: with
/// limits [0, 1e9] N the wrench-feasible slice is the triangle (1.5 m²), every boundary vertex on
/// one of its edges. With limits [1, 1e4] N the region is strictly inside it and agrees with the
/// LP.
#[test]
fn a_point_mass_crane_is_feasible_over_its_anchors_triangle() {
    let robot = data_robot("feasible-point-crane.toml");
    assert!(!robot.can_be_wrench_closed());
    let free = FeasibleSpec {
        force_min: Some(0.0),
        force_max: Some(1e9),
        payload: Some(10.0),
        ..FeasibleSpec::default()
    };
    let tri = [[0.0, 0.0], [2.0, 0.0], [0.0, 1.5]];
    let edge_distance = |p: [f64; 2]| {
        (0..3)
            .map(|k| {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                ((p[0] - a[0]) * dy - (p[1] - a[1]) * dx).abs() / dx.hypot(dy)
            })
            .fold(f64::INFINITY, f64::min)
    };
    for z in [-0.8, 0.0, 1.0, 1.8] {
        let spec = SliceSpec::z(z);
        let ctrl = compute_slice(&robot, &spec).unwrap();
        assert!(ctrl.workspace.regions.is_empty(), "z = {z}");
        let s = compute_feasible_slice(&robot, &spec.clone().feasible(free.clone())).unwrap();
        let b = s.bounds;
        let diag = (b[0][1] - b[0][0]).hypot(b[1][1] - b[1][0]);
        assert_eq!(s.workspace.regions.len(), 1, "z = {z}");
        assert!(
            (s.workspace.area - 1.5).abs() < 1e-9,
            "z = {z}: area {}",
            s.workspace.area
        );
        let worst = outer_points(&s)
            .into_iter()
            .map(edge_distance)
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-9 * diag,
            "z = {z}: a vertex {worst:.3e} m off the triangle"
        );
        // Limits the LP can decide at a newton's resolution (not 1e9 N).
        let tight = FeasibleSpec {
            force_min: Some(1.0),
            force_max: Some(1e4),
            ..free.clone()
        };
        let s = compute_feasible_slice(&robot, &spec.clone().feasible(tight.clone())).unwrap();
        assert!(
            s.workspace.area > 1.0 && s.workspace.area < 1.5,
            "z = {z}: {}",
            s.workspace.area
        );
        let rep = verify(&robot, &s, 500, 5).unwrap();
        assert!(rep.passed(), "z = {z}: {:?}", rep.disagreements.first());
        let (wrong, _) = lp_around_regions(&robot, &spec, &tight, &s, 200);
        assert!(wrong.is_empty(), "z = {z}: {:?}", wrong.first());
    }
}

/// Analytic: a point mass in the plane hung from two anchors at y = 2 (m = n = 2): feasible with
/// limits [0, 1e9] N exactly on the strip 0 ≤ x ≤ 3 below them, 8.7 m² of the file's box.
#[test]
fn a_planar_crane_is_feasible_on_the_strip_between_its_anchors() {
    let robot = data_robot("feasible-planar-crane.toml");
    assert!(!robot.can_be_wrench_closed());
    let fs = FeasibleSpec {
        force_min: Some(0.0),
        force_max: Some(1e9),
        payload: Some(3.0),
        ..FeasibleSpec::default()
    };
    let s = compute_feasible_slice(&robot, &SliceSpec::planar().feasible(fs)).unwrap();
    assert!(
        (s.workspace.area - 8.7).abs() < 1e-9,
        "area {}",
        s.workspace.area
    );
    for p in outer_points(&s) {
        let off = [
            p[0].abs(),
            (p[0] - 3.0).abs(),
            (p[1] + 1.0).abs(),
            (p[1] - 1.9).abs(),
        ];
        assert!(
            off.iter().fold(f64::INFINITY, |a, &b| a.min(b)) < 1e-12,
            "{p:?} is on neither the strip's sides nor the box"
        );
    }
}

/// NIST RoboCrane (CASPR: six cables from three shared anchors at z = 3, six DOF) loads as a
/// crane: its controllable workspace is empty at every height, its wrench-feasible one with a
/// payload is not. Its platform points lie in the plane z = 0 of its frame, so (at rest) the
/// weight's facet functions are the anchors' height above the platform squared times a function
/// of x and y alone: the slice is the same at every height below the anchors while no tension
/// limit binds, to the last digits.
#[test]
fn robocrane_is_a_crane_whose_feasible_slice_does_not_depend_on_height() {
    let robot = caspr("NIST_RoboCrane");
    assert_eq!((robot.cable_count(), robot.dof()), (6, 6));
    assert!(!robot.can_be_wrench_closed());
    let fs = FeasibleSpec {
        payload: Some(10.0),
        ..FeasibleSpec::default()
    };
    let mut areas = Vec::new();
    for z in [-1.0, 0.5, 2.0] {
        let spec = SliceSpec::z(z);
        assert!(compute_slice(&robot, &spec)
            .unwrap()
            .workspace
            .regions
            .is_empty());
        let s = compute_feasible_slice(&robot, &spec.clone().feasible(fs.clone())).unwrap();
        assert!(
            !s.stats.missed && s.stats.unrefined == 0,
            "z = {z}: {:?}",
            s.stats
        );
        let rep = verify(&robot, &s, 500, 3).unwrap();
        assert!(rep.passed(), "z = {z}: {:?}", rep.disagreements.first());
        let (wrong, _) = lp_around_regions(&robot, &spec, &fs, &s, 200);
        assert!(wrong.is_empty(), "z = {z}: {:?}", wrong.first());
        areas.push(s.workspace.area);
    }
    assert!(areas[0] > 5.0, "{areas:?}");
    for a in &areas[1..] {
        assert!((a - areas[0]).abs() < 1e-9 * areas[0], "{areas:?}");
    }
}
