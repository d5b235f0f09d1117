//! The benchmark matrix of two builds side by side, so that a change is always measured against
//! its parent in one run on one machine:
//!
//! ```text
//! cargo run --release --example benchmatrix -- OLD_BINARY NEW_BINARY [RUNS] [TIMEOUT_S]
//! ```
//!
//! Each case runs `RUNS` times (default 3) through each binary, the two alternating so that drift
//! of a noisy machine falls on both; the table gives the medians of the wall time of the process
//! and of the computation alone (`stats.elapsed_ms` of the JSON, asked for with `--timing`; a
//! binary that predates the flag always wrote it). Run from the repository root (the robots are
//! read from `benches/data/`). A run longer than `TIMEOUT_S` seconds (default 120) is stopped and
//! shows `> TIMEOUT_S s` (and that binary skips the case's other runs); one that fails, `failed`.
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// One row: a name and the arguments after the binary.
struct Case {
    name: &'static str,
    args: &'static [&'static str],
}

const CASES: &[Case] = &[
    Case {
        name: "kntu8 slice z=-0.05",
        args: &["slice", "--robot", "kntu8", "--z", "-0.05"],
    },
    Case {
        name: "ipanema1 slice z=1",
        args: &["slice", "--robot", "ipanema1", "--z", "1"],
    },
    Case {
        name: "kntu8 slice z=-0.05 at (10, -5, 20) deg",
        args: &[
            "slice",
            "--robot",
            "kntu8",
            "--z",
            "-0.05",
            "--orientation",
            "10,-5,20",
        ],
    },
    Case {
        name: "random8 slice z=0",
        args: &["slice", "--robot", "benches/data/random8.toml", "--z", "0"],
    },
    Case {
        name: "random10 slice z=0",
        args: &["slice", "--robot", "benches/data/random10.toml", "--z", "0"],
    },
    Case {
        name: "random12 slice z=0",
        args: &["slice", "--robot", "benches/data/random12.toml", "--z", "0"],
    },
    Case {
        name: "random14 slice z=0",
        args: &["slice", "--robot", "benches/data/random14.toml", "--z", "0"],
    },
    Case {
        name: "kntu8 mesh",
        args: &["mesh", "--robot", "kntu8", "--no-preview"],
    },
    Case {
        // Ten cables at the coarse end of the tolerances: about 20 s on the project's machine.
        name: "random10 mesh tolerance 0.02 m",
        args: &[
            "mesh",
            "--robot",
            "benches/data/random10.toml",
            "--tolerance",
            "0.02",
            "--no-preview",
        ],
    },
];

/// How a run ended.
enum Outcome {
    /// Wall and computation time, seconds.
    Done(f64, Option<f64>),
    Failed,
    TimedOut,
}

/// One run of `case` through `binary`.
fn run(binary: &Path, case: &Case, timing: bool, out: &Path, timeout: f64) -> Outcome {
    let target = if case.args[0] == "mesh" {
        out.join("m.stl")
    } else {
        out.join("s.svg")
    };
    // A fresh target each run: no run reads what another wrote.
    let _ = std::fs::remove_file(&target);
    let _ = std::fs::remove_file(target.with_extension("json"));
    let mut cmd = Command::new(binary);
    cmd.args(case.args).arg("-q").arg("-o").arg(&target);
    if timing {
        cmd.arg("--timing");
    }
    cmd.stdout(Stdio::null()).stderr(Stdio::null());
    let t = Instant::now();
    let Ok(mut child) = cmd.spawn() else {
        return Outcome::Failed;
    };
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break s,
            Ok(None) if t.elapsed().as_secs_f64() > timeout => {
                let _ = child.kill();
                let _ = child.wait();
                return Outcome::TimedOut;
            }
            Ok(None) => std::thread::sleep(std::time::Duration::from_millis(2)),
            Err(_) => return Outcome::Failed,
        }
    };
    let wall = t.elapsed().as_secs_f64();
    if !status.success() {
        return Outcome::Failed;
    }
    let read = || -> Option<f64> {
        let json = std::fs::read_to_string(target.with_extension("json")).ok()?;
        let v: serde_json::Value = serde_json::from_str(&json).ok()?;
        v["stats"]["elapsed_ms"].as_f64().map(|ms| ms / 1e3)
    };
    Outcome::Done(wall, read())
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

fn show(s: Option<f64>, ended: &Option<String>) -> String {
    match (s, ended) {
        (_, Some(why)) => why.clone(),
        (Some(s), None) if s < 1.0 => format!("{:.2} ms", s * 1e3),
        (Some(s), None) => format!("{s:.2} s"),
        (None, None) => "-".into(),
    }
}

fn ratio(old: Option<f64>, new: Option<f64>) -> String {
    match (old, new) {
        (Some(o), Some(n)) if n > 0.0 => format!("{:.2}x", o / n),
        _ => "-".into(),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        eprintln!("usage: benchmatrix OLD_BINARY NEW_BINARY [RUNS] [TIMEOUT_S]");
        std::process::exit(2);
    }
    let bins = [PathBuf::from(&args[0]), PathBuf::from(&args[1])];
    let runs: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(3);
    let timeout: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(120.0);
    let out = std::env::temp_dir().join(format!("benchmatrix-{}", std::process::id()));
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!("benchmatrix: cannot create {}: {e}", out.display());
        std::process::exit(2);
    }
    // A binary that predates `--timing` wrote the time unasked.
    let timing = bins.each_ref().map(|b| {
        Command::new(b)
            .args(["slice", "--help"])
            .output()
            .map(|o| String::from_utf8_lossy(&o.stdout).contains("--timing"))
            .unwrap_or(false)
    });
    println!(
        "old: {}\nnew: {}\nmedians of {runs} runs\n",
        args[0], args[1]
    );
    println!("| case | old wall | new wall | old compute | new compute | old/new (compute) |");
    println!("| --- | --- | --- | --- | --- | --- |");
    for case in CASES {
        let mut wall = [Vec::new(), Vec::new()];
        let mut compute = [Vec::new(), Vec::new()];
        let mut ended: [Option<String>; 2] = [None, None];
        for _ in 0..runs {
            for k in 0..2 {
                if ended[k].is_some() {
                    continue;
                }
                match run(&bins[k], case, timing[k], &out, timeout) {
                    Outcome::Done(w, c) => {
                        wall[k].push(w);
                        compute[k].extend(c);
                    }
                    Outcome::Failed => ended[k] = Some("failed".into()),
                    Outcome::TimedOut => ended[k] = Some(format!("> {timeout} s")),
                }
            }
        }
        let w = wall.map(median);
        let c = compute.map(median);
        println!(
            "| {} | {} | {} | {} | {} | {} |",
            case.name,
            show(w[0], &ended[0]),
            show(w[1], &ended[1]),
            show(c[0], &ended[0]),
            show(c[1], &ended[1]),
            ratio(c[0], c[1])
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}
