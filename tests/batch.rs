//! The `batch` command through the real binary: a thousand lines with ten bad ones, every line
//! answered in order, the bad ones naming their ids and causes, the rest equal to single runs.

use cdpr_boundary::{builtin, compute_slice, SliceSpec};
use serde_json::Value;
use std::io::Write;
use std::process::{Command, Stdio};

fn batch(args: &[&str], input: &str) -> (i32, Vec<Value>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_cdpr-boundary"))
        .arg("batch")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let text = input.to_string();
    let writer = std::thread::spawn(move || stdin.write_all(text.as_bytes()).unwrap());
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    let answers = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (
        out.status.code().unwrap(),
        answers,
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

/// 990 kntu8 slices at heights across its box, with the ten bad lines of
/// `tests/data/batch-bad-lines.jsonl` spread among them.
fn thousand_lines() -> (String, Vec<Option<f64>>) {
    let bad: Vec<&str> = include_str!("data/batch-bad-lines.jsonl").lines().collect();
    assert_eq!(bad.len(), 10);
    let mut text = String::new();
    let mut heights = Vec::new();
    for i in 0..1000 {
        if i % 100 == 37 {
            text.push_str(bad[i / 100]);
            heights.push(None);
        } else {
            let z = -0.45 + 0.9 * (i as f64) / 1000.0;
            text.push_str(&format!("{{\"id\": {i}, \"slice\": {{\"z\": {z}}}}}"));
            heights.push(Some(z));
        }
        text.push('\n');
    }
    (text, heights)
}

#[test]
fn a_thousand_lines_with_ten_bad_ones_are_all_answered_and_exit_2() {
    let (input, heights) = thousand_lines();
    let (code, answers, err) = batch(&["--jobs", "2"], &input);
    assert_eq!(code, 2, "{err}");
    assert_eq!(answers.len(), 1000);
    assert!(
        err.contains("1000 line(s) answered, 10 bad input, 0 internal"),
        "{err}"
    );
    let robot = builtin("kntu8").unwrap();
    for (i, (a, z)) in answers.iter().zip(&heights).enumerate() {
        assert_eq!(a["line"], i + 1);
        match z {
            None => {
                assert_eq!(a["status"], "error", "{a}");
                assert_eq!(a["error"]["class"], "bad-input", "{a}");
                let message = a["error"]["message"].as_str().unwrap();
                assert!(!message.is_empty());
                // Lines that are JSON objects echo their id.
                if i / 100 >= 2 {
                    assert!(a["id"].is_string(), "{a}");
                }
            }
            Some(z) => {
                assert_eq!(a["status"], "ok", "{a}");
                assert_eq!(a["id"], i);
                // Every 50th answer against the library's own slice, to the bit.
                if i % 50 == 0 {
                    let r = compute_slice(&robot, &SliceSpec::z(*z)).unwrap();
                    assert_eq!(
                        a["result"]["area"].as_f64(),
                        Some(r.workspace.area),
                        "z {z}"
                    );
                    assert_eq!(a["result"]["regions"], r.workspace.regions.len());
                }
            }
        }
    }
}

#[test]
fn answers_are_the_same_bytes_for_any_jobs_and_equal_the_single_commands() {
    let input = "{\"id\": \"a\", \"slice\": {\"z\": -0.05, \"full\": true}}\n\
                 {\"id\": \"b\", \"robot\": \"ipanema1\", \"slice\": {\"z\": 1}}\n\
                 {\"id\": \"c\", \"robot\": \"point-tetra\", \"mesh\": {}}\n\
                 {\"id\": \"d\", \"pose\": {\"at\": [0.05, 0.02, -0.05]}}\n";
    let (c1, one, _) = batch(&[], input);
    let (c2, two, _) = batch(&["--jobs", "3"], input);
    assert_eq!((c1, c2), (0, 0));
    assert_eq!(one, two);
    // The full slice document is the slice command's file.
    let dir = std::env::temp_dir().join(format!("cdpr-batch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_cdpr-boundary"))
        .args(["slice", "-q", "--z", "-0.05", "-o"])
        .arg(dir.join("k.svg"))
        .output()
        .unwrap();
    assert!(o.status.success());
    let file: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("k.json")).unwrap()).unwrap();
    assert_eq!(one[0]["result"]["slice"], file);
    assert_eq!(one[0]["result"]["area"], file["workspace"]["area"]);
    let volume = one[2]["result"]["volume"].as_f64().unwrap();
    assert!((volume - 1.0 / 6.0).abs() < 1e-9, "{volume}");
    assert_eq!(one[3]["result"]["wrench_closure"], true);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_output_file_is_written_whole_and_comments_answer_nothing() {
    let dir = std::env::temp_dir().join(format!("cdpr-batch-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("in.jsonl");
    std::fs::write(
        &input,
        "# designs\n\n{\"id\": 1, \"robot\": \"point-square\", \"slice\": {}}\n",
    )
    .unwrap();
    let out = dir.join("answers.jsonl");
    let o = Command::new(env!("CARGO_BIN_EXE_cdpr-boundary"))
        .arg("batch")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stdout.is_empty());
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.lines().count(), 1);
    let a: Value = serde_json::from_str(text.trim()).unwrap();
    assert_eq!(a["line"], 3);
    assert!((a["result"]["area"].as_f64().unwrap() - 4.0).abs() < 1e-9);
    // A missing input file is bad input, and no output is written.
    let o = Command::new(env!("CARGO_BIN_EXE_cdpr-boundary"))
        .args(["batch", "no-such.jsonl", "-o"])
        .arg(dir.join("none.jsonl"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(!dir.join("none.jsonl").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Wrench-feasible slices and poses through `batch`: the same area as the library's slice for
/// the same request, the full document on request, a bad request field answered as bad input.
#[test]
fn feasible_requests_are_answered_like_single_runs() {
    let input = r#"{"id": "f", "slice": {"z": -0.05, "feasible": {"force_min": 10, "force_max": 500, "payload": 10}}}
{"id": "full", "slice": {"z": -0.05, "full": true, "feasible": {"force_max": 500}}}
{"id": "p", "pose": {"at": [0, 0, 0], "feasible": {"force_min": 10, "force_max": 500, "payload": 10}}}
{"id": "bad", "slice": {"z": -0.05, "feasible": {"force_max": 500, "mass": 3}}}
"#;
    let (code, answers, _) = batch(&[], input);
    assert_eq!(code, 2);
    let spec = SliceSpec::z(-0.05).feasible(cdpr_boundary::FeasibleSpec {
        force_min: Some(10.0),
        force_max: Some(500.0),
        payload: Some(10.0),
        ..Default::default()
    });
    let direct = cdpr_boundary::compute_feasible_slice(&builtin("kntu8").unwrap(), &spec).unwrap();
    assert_eq!(answers[0]["status"], "ok");
    assert_eq!(answers[0]["result"]["feasible"], true);
    assert_eq!(
        answers[0]["result"]["area"].as_f64(),
        Some(direct.workspace.area)
    );
    assert_eq!(answers[1]["result"]["slice"]["method"], "feasible");
    assert!(answers[2]["result"]["margin"].as_f64().unwrap() > 0.0);
    assert_eq!(answers[2]["result"]["feasible"], true);
    assert_eq!(answers[3]["error"]["class"], "bad-input");
    assert!(answers[3]["error"]["message"]
        .as_str()
        .unwrap()
        .contains("slice.feasible"));
}
