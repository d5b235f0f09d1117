//! Degenerate designs (shared anchors, anchors on the box, symmetric frames, other units, huge
//! boxes, coarse and fine tolerances) against the closure LP, the tool's own invariants and, for
//! point masses, the exact convex-hull section.
//!
//! `cargo test --release --test degenerate` runs a few hundred cases; `DEGENERATE_CASES=5000`
//! (and `DEGENERATE_SEED`) run a longer hunt. Every failure found is kept as a robot file under
//! `tests/data/` with a test named after the bug.

mod common;

use cdpr_boundary::{compute_slice, Robot, SliceError, SliceSpec};
use common::degenerate::{degenerate_case, lp_disagreement, point_mass_area, Case};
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
/// (exit code 3; all seen so far have anchors nearly, not exactly, shared: 1e-9 to 1e-6 apart).
const CAUGHT_FRACTION: f64 = 0.06;

#[test]
fn degenerate_designs_agree_with_the_lp() {
    let cases = env("DEGENERATE_CASES").unwrap_or(240);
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
    for i in 0..cases {
        let seed = (rng.next() * 2f64.powi(53)) as u64;
        let case = degenerate_case(seed, (i % 4) as usize);
        let describe = |why: &str| {
            format!(
                "case {i} (seed {seed}, kind {}): {why}\n  features: {}\n  request: {}\n{}",
                i % 4,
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

/// The reproductions.
#[test]
fn shared_anchor_pairs_planar() {
    let r = Robot::load("tests/data/shared4.toml").unwrap();
    for (phi, area) in [(0.0, 0.1714), (20.0, 0.2108)] {
        let spec = SliceSpec {
            orientation_deg: [0.0, 0.0, phi],
            ..SliceSpec::planar()
        };
        let s = compute_slice(&r, &spec).unwrap();
        assert!(
            (s.workspace.area - area).abs() < 1e-3,
            "phi {phi}: {}",
            s.workspace.area
        );
        assert!(lp_disagreement(&r, &s, 2000, 1).is_none());
    }
}
