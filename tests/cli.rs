//! The real binary: default slice, pose JSON, robot listing, and every bad input (one clear line,
//! exit code 2, nothing written).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cdpr-boundary"))
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cdpr-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(dir: &Path, args: &[&str]) -> Output {
    bin().current_dir(dir).args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).to_string()
}

#[test]
fn default_slice_writes_svg_and_json_for_kntu8() {
    let d = tmpdir("default");
    let o = run(&d, &["slice", "--z", "-0.05"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("wrote out/kntu8-z-0.05.svg"), "{out}");
    assert!(out.contains("wrote out/kntu8-z-0.05.json"), "{out}");
    let svg = std::fs::read_to_string(d.join("out/kntu8-z-0.05.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("kntu8") && svg.trim_end().ends_with("</svg>"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/kntu8-z-0.05.json")).unwrap())
            .unwrap();
    assert_eq!(json["schema"], "cdpr-boundary/slice/1");
    assert_eq!(json["robot"], "kntu8");
    assert_eq!(json["plane"]["fixed"]["z"], -0.05);
    assert_eq!(json["minors"].as_array().unwrap().len(), 28);
    assert_eq!(json["sub_robots"].as_array().unwrap().len(), 8);
    let area = json["workspace"]["area"].as_f64().unwrap();
    assert!(area > 0.3 && area < 0.4, "{area}");
    for key in [
        "curves",
        "branches",
        "intersections",
        "active_intersections",
        "vertices",
        "elapsed_ms",
    ] {
        assert!(json["stats"].get(key).is_some(), "stats.{key}");
    }
    // Every loop's arcs chain: each arc starts where the last ended.
    for r in json["workspace"]["regions"].as_array().unwrap() {
        let arcs = r["outer"].as_array().unwrap();
        for w in 0..arcs.len() {
            let a = arcs[w]["points"].as_array().unwrap();
            let b = arcs[(w + 1) % arcs.len()]["points"].as_array().unwrap();
            assert_eq!(a.last(), b.first());
        }
    }
}

#[test]
fn output_is_deterministic() {
    let d = tmpdir("det");
    for o in ["a", "b"] {
        let r = run(
            &d,
            &[
                "slice",
                "--robot",
                "ipanema1",
                "--z",
                "1",
                "-o",
                &format!("{o}.svg"),
            ],
        );
        assert!(r.status.success(), "{}", stderr(&r));
    }
    for ext in ["svg", "json"] {
        let a = std::fs::read(d.join(format!("a.{ext}"))).unwrap();
        let b = std::fs::read(d.join(format!("b.{ext}"))).unwrap();
        assert!(a == b, "{ext} differs between runs");
    }
}

/// Threads do not change the answer: a 10-cable robot (210 minors, 120 sub-robots) sliced on one,
/// two and three threads, with the count map too, writes the same SVG and JSON bytes.
#[test]
fn any_number_of_threads_writes_the_same_bytes() {
    let d = tmpdir("jobs");
    let robot = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/data/random10.toml");
    for jobs in ["1", "2", "3"] {
        for count in [false, true] {
            let out = format!("{}{jobs}.svg", if count { "jc" } else { "j" });
            let mut args = vec![
                "slice", "--robot", robot, "--z", "0", "--jobs", jobs, "-o", &out,
            ];
            if count {
                args.push("--count");
            }
            let r = run(&d, &args);
            assert!(r.status.success(), "{}", stderr(&r));
        }
    }
    for stem in ["j", "jc"] {
        for ext in ["svg", "json"] {
            let one = std::fs::read(d.join(format!("{stem}1.{ext}"))).unwrap();
            for jobs in ["2", "3"] {
                let other = std::fs::read(d.join(format!("{stem}{jobs}.{ext}"))).unwrap();
                assert!(
                    one == other,
                    "{stem} {ext}: --jobs {jobs} differs from --jobs 1"
                );
            }
        }
    }
    let o = run(&d, &["slice", "--z", "0", "--jobs", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn count_mode_and_output_path() {
    let d = tmpdir("count");
    let o = run(
        &d,
        &[
            "slice",
            "--robot",
            "kntu-planar",
            "--orientation",
            "10",
            "--count",
            "-o",
            "figs/kp.svg",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("figs/kp.svg").exists() && d.join("figs/kp.json").exists());
    let svg = std::fs::read_to_string(d.join("figs/kp.svg")).unwrap();
    assert!(svg.contains("faces by number of sub-robots"));
}

#[test]
fn pose_json_has_the_documented_fields() {
    let d = tmpdir("pose");
    let o = run(
        &d,
        &["pose", "--robot", "kntu8", "--at", "0,0,-0.05", "--json"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["robot"], "kntu8");
    assert_eq!(v["kind"], "spatial");
    assert_eq!(v["pose"]["position"], serde_json::json!([0.0, 0.0, -0.05]));
    assert_eq!(
        v["pose"]["orientation_deg"],
        serde_json::json!([0.0, 0.0, 0.0])
    );
    assert_eq!(v["rank"], 6);
    assert_eq!(v["wrench_closure"], true);
    assert!(v["closure_margin"].as_f64().unwrap() > 0.0);
    let t = v["fundamental"]["T_star"].as_array().unwrap();
    assert_eq!(t.len(), 8);
    assert!(t.iter().all(|r| r.as_array().unwrap().len() == 8));
    assert_eq!(v["fundamental"]["unbalanced"], serde_json::json!([]));
    assert!(v.get("tension").is_none());
    let o = run(
        &d,
        &[
            "pose",
            "--robot",
            "ipanema1",
            "--at",
            "0,0,1",
            "--wrench",
            "0,0,-98.1,0,0,0",
            "--json",
        ],
    );
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["tension"]["feasible"], true);
    // A table by default.
    let o = run(&d, &["pose", "--at", "0.05,0.02,-0.05"]);
    assert!(stdout(&o).contains("wrench closure: YES"), "{}", stdout(&o));
    // Outside: the fundamental analysis names the unbalanced cables.
    let o = run(
        &d,
        &[
            "pose",
            "--robot",
            "point-triangle",
            "--at",
            "0.8,0.8",
            "--json",
        ],
    );
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["wrench_closure"], false);
    assert!(!v["fundamental"]["unbalanced"]
        .as_array()
        .unwrap()
        .is_empty());
}

#[test]
fn robot_accepts_a_file_path_and_robots_lists_builtins() {
    let d = tmpdir("robots");
    let o = run(&d, &["robots"]);
    let out = stdout(&o);
    for n in [
        "kntu8",
        "ipanema1",
        "kntu-planar",
        "point-triangle",
        "point-square",
        "point-tetra",
        "point-cube",
    ] {
        assert!(out.contains(n), "{n} missing");
    }
    let o = run(&d, &["robots", "--show", "kntu8"]);
    assert!(o.status.success());
    std::fs::write(d.join("k.toml"), stdout(&o)).unwrap();
    let o = run(
        &d,
        &[
            "pose",
            "--robot",
            "k.toml",
            "--at",
            "0.05,0.02,-0.05",
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["wrench_closure"], true);
    // JSON robot files with the same fields.
    let json = r#"{"name": "tri", "kind": "point-planar", "cables": [{"base": [0, 0]}, {"base": [1, 0]}, {"base": [0, 1]}]}"#;
    std::fs::write(d.join("tri.json"), json).unwrap();
    let o = run(&d, &["slice", "--robot", "tri.json", "-o", "tri-slice.svg"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("workspace area 0.5"), "{}", stdout(&o));
    // Regression: `-o tri.svg` puts the slice's JSON at tri.json, the robot file itself, which
    // was silently replaced; it is refused now and the robot file is intact.
    let o = run(&d, &["slice", "--robot", "tri.json", "-o", "tri.svg"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("tri.json: exists and is not a cdpr-boundary file"));
    assert_eq!(std::fs::read_to_string(d.join("tri.json")).unwrap(), json);
}

/// Runs a failing command; checks exit code 2, a single line naming what is wrong, and that no
/// output file appeared.
fn bad(name: &str, file: Option<(&str, &str)>, args: &[&str], needles: &[&str]) {
    let d = tmpdir(name);
    if let Some((f, text)) = file {
        std::fs::write(d.join(f), text).unwrap();
    }
    let o = run(&d, args);
    let err = stderr(&o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{name}: exit {:?}, stderr {err}",
        o.status.code()
    );
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{name}: not one line: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "{name}: {err:?} lacks {n:?}");
    }
    assert!(!d.join("out").exists(), "{name}: output written");
}

const GOOD_CABLES: &str =
    "[[cables]]\nbase = [0.0, 0.0]\n[[cables]]\nbase = [1.0, 0.0]\n[[cables]]\nbase = [0.0, 1.0]\n";

#[test]
fn bad_robot_files() {
    bad(
        "toml",
        Some(("r.toml", "name = \n")),
        &["slice", "--robot", "r.toml"],
        &["r.toml"],
    );
    bad(
        "json",
        Some(("r.json", "{\"name\": \"a\", ")),
        &["slice", "--robot", "r.json"],
        &["r.json"],
    );
    let unknown_kind = format!("name = \"a\"\nkind = \"hexapod\"\n{GOOD_CABLES}");
    bad(
        "kind",
        Some(("r.toml", &unknown_kind)),
        &["slice", "--robot", "r.toml"],
        &["r.toml", "kind", "hexapod"],
    );
    let coords = "name = \"a\"\nkind = \"point-planar\"\n[[cables]]\nbase = [0.0, 0.0]\n[[cables]]\nbase = [1.0, 0.0]\n[[cables]]\nbase = [0.0, 1.0, 2.0]\n";
    bad(
        "coords",
        Some(("r.toml", coords)),
        &["slice", "--robot", "r.toml"],
        &["r.toml", "cables[3].base", "[0, 1, 2]", "expected 2"],
    );
    let nan = "name = \"a\"\nkind = \"point-planar\"\n[[cables]]\nbase = [nan, 0.0]\n[[cables]]\nbase = [1.0, 0.0]\n[[cables]]\nbase = [0.0, 1.0]\n";
    bad(
        "nan",
        Some(("r.toml", nan)),
        &["slice", "--robot", "r.toml"],
        &["r.toml", "cables[1].base", "NaN", "finite"],
    );
    let inf = "name = \"a\"\nkind = \"point-planar\"\n[[cables]]\nbase = [inf, 0.0]\n[[cables]]\nbase = [1.0, 0.0]\n[[cables]]\nbase = [0.0, 1.0]\n";
    bad(
        "inf",
        Some(("r.toml", inf)),
        &["pose", "--robot", "r.toml", "--at", "0,0"],
        &["cables[1].base", "inf"],
    );
    // One cable for two DOF (two load, as a crane that only a payload makes useful).
    let few = "name = \"a\"\nkind = \"point-planar\"\n[[cables]]\nbase = [0.0, 0.0]\n";
    bad(
        "few",
        Some(("r.toml", few)),
        &["slice", "--robot", "r.toml"],
        &["r.toml", "cables", "1 cables", "at least 2 cables"],
    );
    let same = "name = \"a\"\nkind = \"point-planar\"\n[[cables]]\nbase = [0.0, 0.0]\n[[cables]]\nbase = [1.0, 0.0]\n[[cables]]\nbase = [1.0, 0.0]\n";
    bad(
        "same",
        Some(("r.toml", same)),
        &["slice", "--robot", "r.toml"],
        &["r.toml", "cables[3]", "identical to cable 2"],
    );
    let noplat = "name = \"a\"\nkind = \"planar\"\n[[cables]]\nbase = [0.0, 0.0]\n[[cables]]\nbase = [1.0, 0.0]\n[[cables]]\nbase = [0.0, 1.0]\n[[cables]]\nbase = [1.0, 1.0]\n";
    bad(
        "noplat",
        Some(("r.toml", noplat)),
        &["slice", "--robot", "r.toml"],
        &["cables[1].platform", "missing"],
    );
    bad(
        "missing",
        None,
        &["slice", "--robot", "nosuch.toml"],
        &["nosuch.toml"],
    );
}

#[test]
fn bad_arguments() {
    bad(
        "at-count",
        None,
        &["pose", "--at", "1,2"],
        &["--at", "expected 3 numbers, got 2"],
    );
    bad(
        "at-text",
        None,
        &["pose", "--at", "a,b,c"],
        &["--at", "numbers"],
    );
    bad(
        "at-nan",
        None,
        &["pose", "--at", "NaN,0,0"],
        &["--at", "finite"],
    );
    bad(
        "orient",
        None,
        &["pose", "--at", "0,0,0", "--orientation", "1,2"],
        &["--orientation", "expected 3"],
    );
    bad(
        "wrench",
        None,
        &["pose", "--at", "0,0,0", "--wrench", "1,2"],
        &["--wrench", "expected 6"],
    );
    bad(
        "zero-length",
        None,
        &["pose", "--robot", "point-triangle", "--at", "1,0"],
        &["cable 2", "zero length"],
    );
    bad(
        "box",
        None,
        &["slice", "--z", "0", "--bounds", "0,0,0,1"],
        &["bounds", "zero size"],
    );
    bad(
        "tol",
        None,
        &["slice", "--z", "0", "--tolerance", "-1"],
        &["tolerance"],
    );
    bad(
        "tol-small",
        None,
        &["slice", "--z", "0", "--tolerance", "1e-20"],
        &["tolerance"],
    );
    bad(
        "planar-z",
        None,
        &["slice", "--robot", "kntu-planar", "--z", "0"],
        &["kntu-planar", "no slice axis"],
    );
    bad(
        "spatial-none",
        None,
        &["slice"],
        &["fixed axis", "--x, --y or --z"],
    );
    bad(
        "point-orient",
        None,
        &["slice", "--robot", "point-square", "--orientation", "5"],
        &["no orientation"],
    );
}

#[test]
fn absurd_requests_are_refused() {
    bad(
        "grid-huge",
        None,
        &[
            "slice",
            "--z",
            "0",
            "--method",
            "grid",
            "--resolution",
            "20000",
        ],
        &["resolution", "between 2 and 1000"],
    );
    bad(
        "rays-zero",
        None,
        &["slice", "--z", "0", "--method", "rays", "--rays", "0"],
        &["ray count 0"],
    );
    bad(
        "vertices",
        None,
        &["slice", "--z", "0", "--tolerance", "2e-12"],
        &["vertices", "larger tolerance"],
    );
    // A coarse tolerance is refused with the largest accepted, never a collapsed workspace.
    for (name, t) in [("tol-coarse", "0.3"), ("tol-absurd", "1e300")] {
        bad(
            name,
            None,
            &["slice", "--z", "0", "--tolerance", t],
            &["largest accepted", "1.414"],
        );
    }
    bad(
        "samples-huge",
        None,
        &["verify", "--z", "0", "--samples", "100000000"],
        &["--samples", "between 1 and 1000000"],
    );
}

/// Regression: a robot named `../../escaped/x` wrote its figure outside `out/`. Default names
/// now come from the file's stem (sanitised too: `r 1.toml` writes `out/r_1.svg`), never from
/// the `name` field.
#[test]
fn robot_names_make_safe_file_names() {
    let d = tmpdir("escape");
    let text = format!("name = \"../../escaped/x\"\nkind = \"point-planar\"\n{GOOD_CABLES}");
    std::fs::write(d.join("r 1.toml"), text).unwrap();
    let o = run(&d, &["slice", "--robot", "r 1.toml"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(d.join("out/r_1.svg").exists(), "{}", stdout(&o));
    assert!(d.join("out/r_1.json").exists());
    assert!(!d.join("../escaped").exists() && !d.join("escaped").exists());
}

/// Regression: a JSON robot file with a wrong type named no field.
#[test]
fn json_type_errors_name_the_field() {
    bad(
        "json-type",
        Some((
            "r.json",
            r#"{"name": "j", "kind": "point-planar", "cables": [{"base": "a"}]}"#,
        )),
        &["pose", "--robot", "r.json", "--at", "0,0"],
        &["r.json", "cables[0].base", "\"a\"", "list of numbers"],
    );
}

/// Regression: a 50 MB robot file took 640 MB of memory before it was refused.
#[test]
fn oversized_robot_files_are_refused_before_parsing() {
    let d = tmpdir("huge-file");
    let mut text = String::from("name = \"huge\"\nkind = \"point-planar\"\n");
    while text.len() <= 5 << 20 {
        text.push_str("[[cables]]\nbase = [0.25, 0.5]\n");
    }
    std::fs::write(d.join("r.toml"), &text).unwrap();
    let o = run(&d, &["pose", "--robot", "r.toml", "--at", "0,0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("above the limit"), "{}", stderr(&o));
}

/// Regression: a wrench of 98 100 N was "not balanced, least residual 0.000000": feasibility
/// must be judged relative to the wrench.
#[test]
fn large_wrenches_are_judged_relative_to_their_size() {
    let d = tmpdir("big-wrench");
    let o = run(
        &d,
        &[
            "pose",
            "--at",
            "0,0,0",
            "--wrench",
            "0,0,-98100,0,0,0",
            "--json",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["tension"]["feasible"],
        serde_json::Value::Bool(true),
        "{v}"
    );
}

/// Regression: when the JSON beside an SVG could not be written, the SVG was left behind.
#[test]
fn figure_and_json_are_written_together_or_not_at_all() {
    let d = tmpdir("pair");
    // A folder where the JSON should go: the JSON cannot be written.
    std::fs::create_dir_all(d.join("fig.json")).unwrap();
    std::fs::write(d.join("fig.json/keep"), "x").unwrap();
    let o = run(&d, &["slice", "--z", "-0.05", "-o", "fig.svg"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("fig.json"), "{}", stderr(&o));
    assert!(!d.join("fig.svg").exists(), "the SVG was left behind");
}

/// A slice the tool catches contradicting itself (and no finer retrace mends) exits 3 with a
/// message that says so and asks for the robot file; nothing is written. The input is a
/// spatial design of the degenerate long run in millimetres (two cables share a platform
/// point, the platform points coplanar) that no retrace resolves yet.
#[test]
fn self_contradiction_exits_3() {
    let d = tmpdir("caught");
    let robot = format!(
        "{}/tests/data/caught-shared-platform-point-mm.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let args: Vec<String> = std::fs::read_to_string(format!(
        "{}/tests/data/caught-shared-platform-point-mm.args",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .split_whitespace()
    .map(String::from)
    .collect();
    let mut all = vec!["slice".to_string(), "--robot".into(), robot];
    all.extend(args);
    let refs: Vec<&str> = all.iter().map(String::as_str).collect();
    let o = run(&d, &refs);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("internal inconsistency") && err.contains("robot file"),
        "{err}"
    );
    assert!(!d.join("out").exists());
}

#[test]
fn peers_methods_write_the_same_files() {
    let d = tmpdir("peers");
    for (m, flag, n) in [("grid", "--resolution", "40"), ("rays", "--rays", "200")] {
        let o = run(&d, &["slice", "--z", "-0.05", "--method", m, flag, n]);
        assert!(o.status.success(), "{}", stderr(&o));
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(d.join(format!("out/kntu8-z-0.05-{m}{n}.json"))).unwrap(),
        )
        .unwrap();
        assert_eq!(json["schema"], "cdpr-boundary/slice/1");
        assert_eq!(json["method"], m);
        let area = json["workspace"]["area"].as_f64().unwrap();
        assert!((area - 0.3506).abs() < 0.02, "{m}: {area}");
        assert!(d.join(format!("out/kntu8-z-0.05-{m}{n}.svg")).exists());
    }
}

#[test]
fn verify_passes_on_every_builtin() {
    let d = tmpdir("verify");
    for (name, args) in [
        ("kntu8", vec!["--z", "-0.05"]),
        ("ipanema1", vec!["--z", "1"]),
        ("kntu-planar", vec![]),
        ("point-triangle", vec![]),
        ("point-square", vec![]),
        ("point-tetra", vec!["--z", "0.25"]),
        ("point-cube", vec!["--z", "0.1"]),
    ] {
        let mut a = vec!["verify", "--robot", name, "--samples", "2000"];
        a.extend(args);
        let o = run(&d, &a);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{name}: {}{}",
            stdout(&o),
            stderr(&o)
        );
        assert!(stdout(&o).contains("PASS"));
    }
}

/// Regression: a 100-cable file exited 1 from `pose` but 2 from `slice`, with a message naming
/// the wrong limit. Both are bad input now, and the message names both counts.
#[test]
fn too_many_cables_is_bad_input_everywhere() {
    let mut text = String::from("name = \"many\"\nkind = \"point-spatial\"\n");
    for i in 0..100 {
        let t = i as f64 * 0.0628;
        text.push_str(&format!(
            "[[cables]]\nbase = [{:.4}, {:.4}, {:.4}]\n",
            t.cos(),
            t.sin(),
            if i % 2 == 0 { 0.5 } else { -0.5 }
        ));
    }
    for args in [
        vec!["pose", "--robot", "r.toml", "--at", "0,0,0"],
        vec!["slice", "--robot", "r.toml", "--z", "0"],
    ] {
        bad(
            &format!("many-{}", args[0]),
            Some(("r.toml", &text)),
            &args,
            &["100 cables", "sub-robots"],
        );
    }
}

// ---- Conventions: clap's errors, suggestions, -q, -o DIR/, default names, completions, man ----

#[test]
fn clap_errors_are_shown_in_full() {
    let d = tmpdir("clap-errors");
    let o = run(&d, &["slice", "--z"]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(err.contains("a value is required for '--z <Z>'"), "{err}");
    assert!(err.contains("try '--help'"), "{err}");
    let o = run(&d, &["slcie", "--z", "0"]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.contains("a similar subcommand exists: 'slice'"),
        "{err}"
    );
    assert!(err.contains("Usage:"), "the usage block survives: {err}");
    let o = run(&d, &["slice", "--z", "0", "--tolerence", "1e-5"]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.contains("a similar argument exists: '--tolerance'"),
        "{err}"
    );
    assert!(!d.join("out").exists());
}

#[test]
fn unknown_robot_names_suggest_a_builtin() {
    bad(
        "did-you-mean",
        None,
        &["slice", "--robot", "kntu9", "--z", "0"],
        &["kntu9", "did you mean `kntu8`?", "ipanema1"],
    );
}

#[test]
fn every_subcommand_help_ends_with_examples() {
    let d = tmpdir("help");
    for sub in [
        "pose",
        "slice",
        "verify",
        "compare",
        "mesh",
        "robots",
        "completions",
        "man",
    ] {
        let o = run(&d, &[sub, "--help"]);
        assert!(o.status.success(), "{sub}");
        let out = stdout(&o);
        let tail = &out[out
            .rfind("Examples:")
            .unwrap_or_else(|| panic!("{sub}: {out}"))..];
        assert!(
            tail.matches("cdpr-boundary").count() + tail.matches("man -l").count() >= 2,
            "{sub}: {tail}"
        );
    }
}

#[test]
fn quiet_prints_nothing_and_still_writes() {
    let d = tmpdir("quiet");
    let o = run(&d, &["-q", "slice", "--z", "-0.05"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o), "");
    assert!(d.join("out/kntu8-z-0.05.svg").exists());
    // -q after the subcommand too; a report asked for (--json) still prints.
    let o = run(&d, &["pose", "--at", "0,0,-0.05", "--json", "-q"]);
    assert!(o.status.success());
    assert!(stdout(&o).starts_with('{'));
}

#[test]
fn output_folder_gets_the_default_names() {
    let d = tmpdir("out-dir");
    let o = run(&d, &["slice", "--z", "-0.05", "-o", "figs/"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("figs/kntu8-z-0.05.svg").exists());
    assert!(d.join("figs/kntu8-z-0.05.json").exists());
    assert!(!d.join("figs/.svg").exists());
    // An existing folder without the slash works the same way.
    let o = run(&d, &["slice", "--z", "0", "-o", "figs"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("figs/kntu8-z0.svg").exists());
}

#[test]
fn default_names_carry_everything_that_changes_the_result() {
    let d = tmpdir("names");
    let cases: [(&[&str], &str); 7] = [
        (&["--z", "-0.05"], "kntu8-z-0.05"),
        (
            &["--z", "-0.05", "--orientation", "10,-5,20"],
            "kntu8-z-0.05-rot10_-5_20",
        ),
        (
            &["--z", "-0.05", "--bounds", "-0.2,0.2,-0.3,0.3"],
            "kntu8-z-0.05-box-0.2_0.2_-0.3_0.3",
        ),
        (
            &["--z", "-0.05", "--tolerance", "1e-4"],
            "kntu8-z-0.05-tol1e-4",
        ),
        (&["--z", "-0.05", "--count"], "kntu8-z-0.05-count"),
        (
            &["--z", "-0.05", "--method", "grid", "--resolution", "30"],
            "kntu8-z-0.05-grid30",
        ),
        (
            &["--z", "-0.05", "--method", "rays", "--rays", "50"],
            "kntu8-z-0.05-rays50",
        ),
    ];
    let mut seen = std::collections::HashSet::new();
    for (args, stem) in cases {
        let mut a = vec!["slice"];
        a.extend_from_slice(args);
        let o = run(&d, &a);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        assert!(
            d.join(format!("out/{stem}.svg")).exists(),
            "{args:?}: {}",
            stdout(&o)
        );
        assert!(seen.insert(stem));
    }
}

#[test]
fn pretty_json_is_indented_and_the_default_is_one_line() {
    let d = tmpdir("pretty");
    let o = run(&d, &["slice", "--z", "-0.05", "--pretty", "-o", "p.svg"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o2 = run(&d, &["slice", "--z", "-0.05", "-o", "c.svg"]);
    assert!(o2.status.success());
    let p = std::fs::read_to_string(d.join("p.json")).unwrap();
    let c = std::fs::read_to_string(d.join("c.json")).unwrap();
    assert_eq!(c.trim_end().lines().count(), 1);
    assert!(p.lines().count() > 100 && p.contains("\n  \"schema\""));
    let (mut pv, mut cv): (serde_json::Value, serde_json::Value) = (
        serde_json::from_str(&p).unwrap(),
        serde_json::from_str(&c).unwrap(),
    );
    pv["stats"]["elapsed_ms"] = serde_json::Value::Null;
    cv["stats"]["elapsed_ms"] = serde_json::Value::Null;
    assert_eq!(pv, cv);
    let o = run(&d, &["pose", "--at", "0,0,-0.05", "--json"]);
    assert_eq!(stdout(&o).trim_end().lines().count(), 1);
    let o = run(&d, &["pose", "--at", "0,0,-0.05", "--json", "--pretty"]);
    assert!(stdout(&o).lines().count() > 10);
}

#[test]
fn completions_and_man_pages() {
    let d = tmpdir("completions");
    for shell in ["bash", "zsh", "fish", "powershell", "elvish"] {
        let o = run(&d, &["completions", shell]);
        assert!(o.status.success(), "{shell}: {}", stderr(&o));
        assert!(stdout(&o).contains("cdpr-boundary"), "{shell}");
    }
    let o = run(&d, &["man", "-o", "m"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for page in [
        "cdpr-boundary",
        "cdpr-boundary-slice",
        "cdpr-boundary-compare",
    ] {
        let text = std::fs::read_to_string(d.join(format!("m/{page}.1"))).unwrap();
        assert!(text.starts_with(".ie") || text.contains(".TH"), "{page}");
    }
}

// ---- compare and verify --slice: exit 0 when they agree, 1 when not ----

/// Writes the kntu8 slice at `z` as `name.json` in `d` and returns its text.
fn slice_json(d: &Path, z: &str, name: &str) -> String {
    let o = run(d, &["slice", "--z", z, "-o", &format!("{name}.svg"), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::read_to_string(d.join(format!("{name}.json"))).unwrap()
}

#[test]
fn compare_identical_slices_is_a_match() {
    let d = tmpdir("compare-same");
    slice_json(&d, "-0.05", "a");
    slice_json(&d, "-0.05", "b");
    let o = run(&d, &["compare", "a.json", "b.json"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("MATCH"));
    let o = run(&d, &["compare", "a.json", "b.json", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["schema"], "cdpr-boundary/compare/1");
    assert_eq!(v["matches"], true);
    assert!(v["hausdorff"].as_f64().unwrap() < 1e-12);
}

#[test]
fn compare_a_nearby_height_differs_and_reports_the_distance() {
    let d = tmpdir("compare-near");
    slice_json(&d, "-0.05", "a");
    slice_json(&d, "-0.052", "b");
    let o = run(&d, &["compare", "a.json", "b.json"]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("DIFFER") && out.contains("Hausdorff"), "{out}");
    let o = run(&d, &["compare", "a.json", "b.json", "--json"]);
    assert_eq!(o.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let h = v["hausdorff"].as_f64().unwrap();
    // The boundaries move by about the height change times the slope of the walls.
    assert!(h > 1e-4 && h < 0.05, "{h}");
    assert_eq!(v["same_plane"], false);
    // Within a generous tolerance the same two slices match in shape but not in plane.
    let o = run(
        &d,
        &[
            "compare",
            "a.json",
            "b.json",
            "--tolerance",
            "0.05",
            "--json",
        ],
    );
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["same_topology"], true);
}

#[test]
fn compare_a_reordered_but_equal_json_is_a_match() {
    let d = tmpdir("compare-reordered");
    let text = slice_json(&d, "-0.05", "a");
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    // Keys in another order (serde_json's map sorts them), every loop starting at another arc,
    // regions in reverse order, and indented.
    for r in v["workspace"]["regions"].as_array_mut().unwrap() {
        let outer = r["outer"].as_array_mut().unwrap();
        let k = outer.len() / 2;
        outer.rotate_left(k);
    }
    v["workspace"]["regions"].as_array_mut().unwrap().reverse();
    std::fs::write(d.join("b.json"), serde_json::to_string_pretty(&v).unwrap()).unwrap();
    assert_ne!(std::fs::read_to_string(d.join("b.json")).unwrap(), text);
    let o = run(&d, &["compare", "a.json", "b.json"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
}

#[test]
fn compare_refuses_what_is_not_a_traced_slice() {
    let d = tmpdir("compare-bad");
    slice_json(&d, "-0.05", "a");
    std::fs::write(
        d.join("x.json"),
        "{\"schema\": \"other/1\", \"method\": \"trace\"}",
    )
    .unwrap();
    let o = run(&d, &["compare", "a.json", "x.json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("x.json: schema `other/1`"),
        "{}",
        stderr(&o)
    );
    let o = run(
        &d,
        &[
            "slice",
            "--z",
            "-0.05",
            "--method",
            "grid",
            "--resolution",
            "20",
            "-o",
            "g.svg",
            "-q",
        ],
    );
    assert!(o.status.success());
    let o = run(&d, &["compare", "a.json", "g.json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("sampled slice"), "{}", stderr(&o));
    let o = run(&d, &["compare", "a.json", "missing.json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("missing.json: cannot read"),
        "{}",
        stderr(&o)
    );
}

/// Exit code 1: `verify --slice` on a slice file whose workspace was tampered with (moved by
/// 5 cm) fails against the LP.
#[test]
fn verify_of_a_tampered_slice_file_fails_with_exit_1() {
    let d = tmpdir("verify-tampered");
    let text = slice_json(&d, "-0.05", "a");
    let o = run(&d, &["verify", "--slice", "a.json", "--samples", "3000"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("PASS"));
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for r in v["workspace"]["regions"].as_array_mut().unwrap() {
        for a in r["outer"].as_array_mut().unwrap() {
            for p in a["points"].as_array_mut().unwrap() {
                let x = p[0].as_f64().unwrap();
                p[0] = serde_json::json!(x + 0.05);
            }
        }
    }
    std::fs::write(d.join("moved.json"), v.to_string()).unwrap();
    let o = run(
        &d,
        &["verify", "--slice", "moved.json", "--samples", "3000"],
    );
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("FAIL"));
    // The slice's own plane comes from the file: a plane flag beside --slice is a usage error.
    let o = run(&d, &["verify", "--slice", "a.json", "--z", "0"]);
    assert_eq!(o.status.code(), Some(2));
}

/// Regression (issue reproduction): two copies of `kntu8.toml` edited into different robots but
/// both keeping `name = "kntu8"` wrote the same `out/kntu8-z0.svg`, the second silently replacing
/// the first. Default names now come from the file's stem.
#[test]
fn copies_of_a_robot_file_with_one_name_write_their_own_files() {
    let d = tmpdir("stems");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/robots/kntu8.toml"
    ))
    .unwrap();
    // seven.toml: kntu8 without its last cable, still named "kntu8".
    let last = text.rfind("[[cables]]").unwrap();
    std::fs::write(d.join("seven.toml"), &text[..last]).unwrap();
    std::fs::write(d.join("eight.toml"), &text).unwrap();
    for f in ["seven.toml", "eight.toml"] {
        let r = run(&d, &["slice", "--robot", f, "--z", "0"]);
        assert!(r.status.success(), "{}", stderr(&r));
    }
    assert!(d.join("out/seven-z0.svg").exists());
    assert!(d.join("out/eight-z0.svg").exists());
    assert!(!d.join("out/kntu8-z0.svg").exists());
    // The README's pinning recipe with a copied file.
    let r = run(
        &d,
        &[
            "slice",
            "--robot",
            "seven.toml",
            "--z",
            "0.3",
            "-o",
            "pinned/my_robot-z0.3.svg",
        ],
    );
    assert!(r.status.success(), "{}", stderr(&r));
    let r = run(
        &d,
        &[
            "slice",
            "--robot",
            "seven.toml",
            "--z",
            "0.3",
            "-o",
            "new/my_robot-z0.3.svg",
            "-q",
        ],
    );
    assert!(r.status.success(), "{}", stderr(&r));
    let r = run(
        &d,
        &[
            "compare",
            "pinned/my_robot-z0.3.json",
            "new/my_robot-z0.3.json",
        ],
    );
    assert_eq!(r.status.code(), Some(0), "{}", stderr(&r));
}

/// Regression (issue reproduction): `verify --slice` of a slice of an edited copy of kntu8.toml
/// (still named "kntu8") checked it against the built-in kntu8 and failed at every point. Slice,
/// mesh and pose files now carry their robot and its fingerprint; `verify` uses it, a `--robot`
/// with another fingerprint is refused naming both, and `compare` says when the robots differ.
#[test]
fn slice_files_carry_their_robot() {
    let d = tmpdir("embedded");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/robots/kntu8.toml"
    ))
    .unwrap();
    let last = text.rfind("[[cables]]").unwrap();
    std::fs::write(d.join("seven.toml"), &text[..last]).unwrap();
    let r = run(
        &d,
        &[
            "slice",
            "--robot",
            "seven.toml",
            "--z",
            "0",
            "-o",
            "v/seven.svg",
        ],
    );
    assert!(r.status.success(), "{}", stderr(&r));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("v/seven.json")).unwrap()).unwrap();
    assert_eq!(json["robot_file"]["cables"].as_array().unwrap().len(), 7);
    assert_eq!(json["fingerprint"].as_str().unwrap().len(), 16);
    let r = run(
        &d,
        &["verify", "--slice", "v/seven.json", "--samples", "2000"],
    );
    assert_eq!(r.status.code(), Some(0), "{}{}", stdout(&r), stderr(&r));
    assert!(stdout(&r).contains("PASS"), "{}", stdout(&r));
    // The file's own robot given again is fine; another robot is refused with both fingerprints.
    let r = run(
        &d,
        &[
            "verify",
            "--slice",
            "v/seven.json",
            "--robot",
            "seven.toml",
            "--samples",
            "100",
        ],
    );
    assert_eq!(r.status.code(), Some(0), "{}", stderr(&r));
    let r = run(
        &d,
        &["verify", "--slice", "v/seven.json", "--robot", "kntu8"],
    );
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    let e = stderr(&r);
    assert!(
        e.contains("fingerprint") && e.contains(json["fingerprint"].as_str().unwrap()),
        "{e}"
    );
    // compare says when the two slices are of different robots.
    let r = run(&d, &["slice", "--z", "0", "-o", "v/kntu8.svg"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let r = run(&d, &["compare", "v/seven.json", "v/kntu8.json"]);
    assert!(stdout(&r).contains("different robots"), "{}", stdout(&r));
    let r = run(&d, &["compare", "v/seven.json", "v/seven.json"]);
    assert_eq!(r.status.code(), Some(0));
    assert!(stdout(&r).contains("the same robot"), "{}", stdout(&r));
    // A pose report carries its robot too.
    let r = run(
        &d,
        &["pose", "--robot", "seven.toml", "--at", "0,0,0", "--json"],
    );
    let pose: serde_json::Value = serde_json::from_str(&stdout(&r)).unwrap();
    assert_eq!(pose["fingerprint"], json["fingerprint"]);
}

/// Regressions (issue reproductions, the newcomer's rough edges): a tolerance of 1e-300 was
/// echoed as 300 digits; "expected 1 numbers"; `-o /dev/full` wrote `/dev/full.svg`; point
/// robots printed "orientation [] deg"; `verify` printed every disagreement.
#[test]
fn messages_are_short_and_outputs_checked_before_computing() {
    bad(
        "tol-tiny",
        None,
        &["slice", "--z", "0", "--tolerance", "1e-300"],
        &["tolerance 1e-300 m"],
    );
    bad(
        "phi-count",
        None,
        &["slice", "--robot", "kntu-planar", "--orientation", "1,2"],
        &["expected 1 number, got 2"],
    );
    if std::path::Path::new("/dev/full").exists() {
        bad(
            "dev-full",
            None,
            &["slice", "--z", "0", "-o", "/dev/full"],
            &["/dev/full", "not a regular file"],
        );
        bad(
            "dev-full-mesh",
            None,
            &["mesh", "--tolerance", "1e-2", "-o", "/dev/full"],
            &["/dev/full", "not a regular file"],
        );
    }
    let d = tmpdir("point-pose");
    let o = run(
        &d,
        &["pose", "--robot", "point-tetra", "--at", "0.25,0.25,0.25"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stdout(&o).contains("orientation"), "{}", stdout(&o));
    // verify: at most 20 disagreements in the text, all of them in --json.
    let o = run(
        &d,
        &["verify", "--z", "-0.05", "--samples", "3000", "--json"],
    );
    let rep: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(rep["samples"], 3000);
    assert!(rep["disagreements"].is_array());
}

/// A figure that answers another request is not replaced: two robot files with the same stem in
/// different folders, sliced to one path, or one robot at another height to the same `-o`; the
/// same request again is fine, and `--force` replaces.
#[test]
fn writing_over_another_requests_files_is_refused_unless_forced() {
    let d = tmpdir("force");
    std::fs::create_dir_all(d.join("a")).unwrap();
    std::fs::create_dir_all(d.join("b")).unwrap();
    let kntu8 = stdout(&run(&d, &["robots", "--show", "kntu8"]));
    std::fs::write(d.join("a/robot.toml"), &kntu8).unwrap();
    std::fs::write(
        d.join("b/robot.toml"),
        kntu8.replacen("base = [0.5, 0.5, 0.5]", "base = [0.5, 0.5, 0.45]", 1),
    )
    .unwrap();
    let first = run(
        &d,
        &["slice", "--robot", "a/robot.toml", "--z", "0", "-o", "f/"],
    );
    assert!(first.status.success(), "{}", stderr(&first));
    let before = std::fs::read(d.join("f/robot-z0.json")).unwrap();
    let again = run(
        &d,
        &["slice", "--robot", "a/robot.toml", "--z", "0", "-o", "f/"],
    );
    assert!(again.status.success(), "{}", stderr(&again));
    let other = run(
        &d,
        &["slice", "--robot", "b/robot.toml", "--z", "0", "-o", "f/"],
    );
    assert_eq!(other.status.code(), Some(2));
    let err = stderr(&other);
    assert!(
        err.contains("answers a different request") && err.contains("another robot (fingerprint"),
        "{err}"
    );
    assert_eq!(std::fs::read(d.join("f/robot-z0.json")).unwrap(), before);
    let height = run(
        &d,
        &[
            "slice",
            "--robot",
            "a/robot.toml",
            "--z",
            "0.1",
            "-o",
            "f/robot-z0.svg",
        ],
    );
    assert_eq!(height.status.code(), Some(2), "{}", stderr(&height));
    assert!(stderr(&height).contains("plane"), "{}", stderr(&height));
    let forced = run(
        &d,
        &[
            "slice",
            "--robot",
            "b/robot.toml",
            "--z",
            "0",
            "-o",
            "f/",
            "--force",
        ],
    );
    assert!(forced.status.success(), "{}", stderr(&forced));
    assert_ne!(std::fs::read(d.join("f/robot-z0.json")).unwrap(), before);
    // Not a file of ours: refused too.
    std::fs::write(d.join("mine.json"), "{\"notes\": 1}").unwrap();
    let foreign = run(&d, &["slice", "--z", "0", "-o", "mine.svg"]);
    assert_eq!(foreign.status.code(), Some(2));
    assert!(stderr(&foreign).contains("is not a cdpr-boundary file"));
    // Meshes likewise.
    let m1 = run(
        &d,
        &[
            "mesh",
            "--robot",
            "point-tetra",
            "-o",
            "m.stl",
            "--no-preview",
        ],
    );
    assert!(m1.status.success(), "{}", stderr(&m1));
    let m2 = run(
        &d,
        &[
            "mesh",
            "--robot",
            "point-tetra",
            "-o",
            "m.stl",
            "--no-preview",
            "--tolerance",
            "0.01",
        ],
    );
    assert_eq!(m2.status.code(), Some(2), "{}", stderr(&m2));
}
