//! CASPR model import, on the real files of the CASPR model library (copied under
//! `tests/data/caspr/` with their BSD-3 licence).

use cdpr_boundary::{
    builtin, compute_slice, structure_matrix, LoadOptions, Pose, Robot, RobotError, SliceSpec,
};
use std::process::Command;

mod common;

fn path(name: &str) -> String {
    format!("{}/tests/data/caspr/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// Runs the real binary in `dir`.
fn run(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cdpr-boundary"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

fn load(name: &str) -> Result<Robot, RobotError> {
    Robot::load(&path(name))
}

/// Same structure matrix at the same poses (positions in the box, orientations up to 30°).
fn assert_same_robot(a: &Robot, b: &Robot) {
    assert_eq!(a.kind, b.kind);
    assert_eq!(a.cable_count(), b.cable_count());
    let mut s = 0.37f64;
    let mut next = || {
        s = (s * 7919.0 + 0.1234).fract();
        s - 0.5
    };
    for _ in 0..50 {
        let pose = Pose {
            position: [next(), next(), 1.0 + next()],
            orientation_deg: if a.kind.rigid() {
                [30.0 * next(), 30.0 * next(), 60.0 * next()]
            } else {
                [0.0; 3]
            },
        };
        let (ma, mb) = (
            structure_matrix(a, &pose).unwrap(),
            structure_matrix(b, &pose).unwrap(),
        );
        assert!((ma - mb).abs().max() < 1e-12, "{} vs {}", a.name, b.name);
    }
}

#[test]
fn ipanema_1_equals_the_built_in() {
    let r = load("IPAnema_1_cables.xml").unwrap();
    assert_same_robot(&r, &builtin("ipanema1").unwrap());
    assert_eq!(r.cables[0].force_max, Some(720.0));
    // CASPR's joint limits become the default box.
    let b = r.bounds.unwrap();
    assert_eq!(
        (b.x, b.y, b.z),
        ([-4.5, 4.5], [-3.5, 3.5], Some([0.0, 3.5]))
    );
}

#[test]
fn kntu_planar_equals_the_built_in() {
    let r = load("KNTU_planar_cables.xml").unwrap();
    assert_same_robot(&r, &builtin("kntu-planar").unwrap());
}

#[test]
fn another_cable_set_is_chosen_by_id() {
    let opts = LoadOptions {
        cable_set: Some("IROS_CASPR_2016".into()),
        ..LoadOptions::default()
    };
    let r = Robot::load_with(&path("IPAnema_1_cables.xml"), &opts).unwrap();
    assert_eq!(r.cable_count(), 8);
    assert_ne!(r.cables, load("IPAnema_1_cables.xml").unwrap().cables);
    let opts = LoadOptions {
        cable_set: Some("nope".into()),
        ..LoadOptions::default()
    };
    let e = Robot::load_with(&path("IPAnema_1_cables.xml"), &opts).unwrap_err();
    assert!(e.to_string().contains("original, IROS_CASPR_2016"), "{e}");
}

/// A suspended robot: its wrench-closure workspace is a slab about 0.1 m thick just below the
/// anchors (z ≈ 4.9 m), empty below it.
#[test]
fn cogiro_imports_and_its_workspace_is_a_thin_slab() {
    let r = load("CoGiRo_cables.xml").unwrap();
    assert_eq!(r.cable_count(), 8);
    for z in [0.5, 2.0, 4.0] {
        let s = compute_slice(&r, &SliceSpec::z(z)).unwrap();
        assert_eq!(s.workspace.area, 0.0, "z = {z}");
        assert!(s.workspace.regions.is_empty());
    }
    let s = compute_slice(&r, &SliceSpec::z(4.9)).unwrap();
    assert!(s.workspace.area > 100.0, "{}", s.workspace.area);
}

/// NIST RoboCrane has as many cables as DOF: it loads (a crane), and no pose of it is
/// wrench-closed; its wrench-feasible workspace is tested in `tests/feasible.rs`.
#[test]
fn robocrane_loads_as_a_crane_that_is_never_wrench_closed() {
    let r = load("NIST_RoboCrane_cables.xml").unwrap();
    assert_eq!((r.cable_count(), r.dof()), (6, 6));
    assert!(!r.can_be_wrench_closed());
    for z in [0.0, 1.5, 2.9] {
        let s = compute_slice(&r, &SliceSpec::z(z)).unwrap();
        assert!(s.workspace.regions.is_empty(), "z = {z}");
    }
}

#[test]
fn spring_cables_are_refused_by_name() {
    let e = load("Passive_springs_planar_cables.xml").unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("cable_passive_linear_spring"), "{msg}");
    assert!(msg.contains("only <cable_ideal>"), "{msg}");
}

/// CAROCA's `with_rotating_pulleys` cable set: refused by the pulley's own field, in one line,
/// exit 2 (it said "`…/attachments` = : a cable needs one attachment on link 0 and one on link
/// 1", naming no pulley); the model's other cable sets still load.
#[test]
fn rotating_pulleys_are_refused_by_name() {
    let d = common::temp_dir("caspr-pulleys");
    let file = path("CAROCA_cables.xml");
    let o = run(
        &d,
        &[
            "slice",
            "--robot",
            &file,
            "--cable-set",
            "with_rotating_pulleys",
            "--z",
            "3",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains(
            "cable_set[with_rotating_pulleys]/cable_ideal[1]/attachments/base_rotating_pulley"
        ),
        "{err}"
    );
    assert!(
        err.contains("pulleys") && err.contains("--cable-set"),
        "{err}"
    );
    assert!(!d.join("out").exists());
    for set in ["original", "gazebo_sim"] {
        let opts = LoadOptions {
            cable_set: Some(set.into()),
            ..LoadOptions::default()
        };
        Robot::load_with(&file, &opts).unwrap();
    }
}

#[test]
fn xml_that_is_not_caspr_says_so() {
    let d = common::temp_dir("caspr");
    let f = d.join("drawing.xml");
    std::fs::write(&f, "<?xml version=\"1.0\"?>\n<svg></svg>\n").unwrap();
    let e = Robot::load(f.to_str().unwrap()).unwrap_err();
    assert!(e.to_string().contains("not a CASPR cables file"), "{e}");
    std::fs::write(&f, "<cables><oops></cables>").unwrap();
    let e = Robot::load(f.to_str().unwrap()).unwrap_err();
    assert!(e.to_string().contains("not well-formed XML"), "{e}");
}

/// The command line takes a CASPR file everywhere a robot is taken.
#[test]
fn pose_and_slice_run_on_an_imported_file() {
    let d = common::temp_dir("caspr-cli");
    let robot = path("IPAnema_1_cables.xml");
    let o = run(&d, &["pose", "--robot", &robot, "--at", "0,0,1"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("wrench closure: YES"));
    let o = run(&d, &["slice", "--robot", &robot, "--z", "1"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(d.join("out/IPAnema_1-z1.svg").exists());
    let o = run(
        &d,
        &["slice", "--robot", &path("CoGiRo_cables.xml"), "--z", "2"],
    );
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("empty"));
}

/// `robots --export` writes an imported robot as this project's TOML, which loads back to the
/// same robot.
#[test]
fn export_round_trips() {
    let d = common::temp_dir("caspr-export");
    for (file, name) in [
        ("IPAnema_1_cables.xml", "ipanema.toml"),
        ("KNTU_planar_cables.xml", "kntu.toml"),
    ] {
        let o = run(&d, &["robots", "--export", &path(file), "-o", name]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let back = Robot::load(d.join(name).to_str().unwrap()).unwrap();
        let orig = load(file).unwrap();
        assert_eq!(back.cables, orig.cables, "{file}");
        assert_eq!(back.bounds, orig.bounds, "{file}");
        assert_eq!((back.kind, &back.name), (orig.kind, &orig.name), "{file}");
    }
}

/// CASPR's SPATIAL_EULER_XYZ coordinates (radians, R = Rx(α)·Ry(β)·Rz(γ)) give, through
/// `orientation_from_caspr_xyz` and `--caspr-orientation`, the structure matrix built directly
/// with CASPR's rotation.
#[test]
fn caspr_orientations_give_casprs_structure_matrix() {
    use cdpr_boundary::orientation_from_caspr_xyz;
    use nalgebra::{Matrix3, Vector3};
    let r = load("IPAnema_1_cables.xml").unwrap();
    for (q, p) in [
        ([0.1, -0.2, 0.3], [0.1, 0.2, 1.0]),
        ([0.4, 0.25, -0.6], [-0.3, 0.1, 0.8]),
    ] {
        let (sa, ca) = f64::sin_cos(q[0]);
        let (sb, cb) = f64::sin_cos(q[1]);
        let (sg, cg) = f64::sin_cos(q[2]);
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, ca, -sa, 0.0, sa, ca);
        let ry = Matrix3::new(cb, 0.0, sb, 0.0, 1.0, 0.0, -sb, 0.0, cb);
        let rz = Matrix3::new(cg, -sg, 0.0, sg, cg, 0.0, 0.0, 0.0, 1.0);
        let rot = rx * ry * rz;
        let a = structure_matrix(
            &r,
            &Pose {
                position: p,
                orientation_deg: orientation_from_caspr_xyz(q),
            },
        )
        .unwrap();
        for (i, c) in r.cables.iter().enumerate() {
            let rb = rot * Vector3::from(c.platform);
            let l = Vector3::from(c.base) - Vector3::from(p) - rb;
            let u = l / l.norm();
            let m = rb.cross(&u);
            for k in 0..3 {
                assert!((a[(k, i)] - u[k]).abs() < 1e-12);
                assert!((a[(3 + k, i)] - m[k]).abs() < 1e-12);
            }
        }
    }
    // The command line takes the same coordinates.
    let d = common::temp_dir("caspr-q");
    let file = path("IPAnema_1_cables.xml");
    let o = run(
        &d,
        &[
            "pose",
            "--robot",
            &file,
            "--at",
            "0.1,0.2,1",
            "--caspr-orientation",
            "0.1,-0.2,0.3",
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let o = orientation_from_caspr_xyz([0.1, -0.2, 0.3]);
    for k in 0..3 {
        assert!((v["pose"]["orientation_deg"][k].as_f64().unwrap() - o[k]).abs() < 1e-12);
    }
}

/// Every model of `tests/data/caspr/` that imports, with each of its cable sets, sliced at ten
/// heights (every anchor plane inside its box among them) at zero orientation and tilted, agrees
/// with the closure LP at 2 000 points a slice: anchor planes are where minors vanish
/// identically (CAROCA's `gazebo_sim` at z = 3.5 came back empty before).
#[test]
fn every_caspr_model_slices_at_its_anchor_planes_in_agreement_with_the_lp() {
    let mut sliced = 0;
    let mut models = Vec::new();
    for (set, robot) in common::caspr_models() {
        models.push(format!("{}:{set}", robot.name));
        let orientations = [[0.0, 0.0, 0.0], [5.0, 0.0, 30.0]];
        let specs: Vec<SliceSpec> = if robot.kind.dim() == 2 {
            orientations
                .iter()
                .map(|o| SliceSpec {
                    orientation_deg: *o,
                    ..SliceSpec::planar()
                })
                .collect()
        } else {
            let b = robot
                .bounds
                .as_ref()
                .and_then(|b| b.z)
                .unwrap_or([0.0, 1.0]);
            let mut heights: Vec<f64> = robot
                .cables
                .iter()
                .map(|c| c.base[2])
                .filter(|&z| z >= b[0] && z <= b[1])
                .collect();
            heights.sort_by(f64::total_cmp);
            heights.dedup();
            let extra = 10usize.saturating_sub(heights.len());
            heights
                .extend((1..=extra).map(|i| b[0] + (b[1] - b[0]) * i as f64 / (extra + 1) as f64));
            heights
                .iter()
                .flat_map(|&z| {
                    orientations.iter().map(move |o| SliceSpec {
                        orientation_deg: *o,
                        ..SliceSpec::z(z)
                    })
                })
                .collect()
        };
        for spec in specs {
            let s = compute_slice(&robot, &spec).unwrap_or_else(|e| {
                panic!(
                    "{} set {set} {:?} {:?}: {e}",
                    robot.name, spec.fixed, spec.orientation_deg
                )
            });
            if let Some((p, lp, d)) = common::degenerate::lp_disagreement(&robot, &s, 2000, 7) {
                panic!(
                    "{} set {set} {:?} {:?}: LP says {} at {p:?}, {d:e} m from the boundary",
                    robot.name,
                    spec.fixed,
                    spec.orientation_deg,
                    if lp { "inside" } else { "outside" }
                );
            }
            sliced += 1;
        }
    }
    eprintln!(
        "{sliced} slices of {} model cable sets agree with the LP: {}",
        models.len(),
        models.join(", ")
    );
    for m in [
        "CAROCA:gazebo_sim",
        "CAROCA:original",
        "CoGiRo:original",
        "IPAnema_1:original",
        "KNTU_planar:original",
    ] {
        assert!(
            models.iter().any(|x| x == m),
            "{m} did not import: {models:?}"
        );
    }
}
