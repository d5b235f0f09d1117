//! Compares the traced slice with the peers' methods (grid + marching squares, CASPR's rays):
//! time (median of runs, one thread), boundary error (Hausdorff distance to the traced boundary,
//! away from the box sides) and area error (against a trace at 1e-9 × the box diagonal).
//!
//! `cargo run --release --example compare` prints a Markdown table. Grids beyond the largest
//! measured resolution are not run; their time is extrapolated from the measured cost per point.

use cdpr_boundary::{boundary_error, builtin, compute_slice, grid_slice, ray_slice, SliceSpec};
use std::time::Instant;

fn median_ms(runs: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn main() {
    println!("| robot | method | resolution | time (ms) | boundary error (m) | area error (m²) |");
    println!("| --- | --- | --- | --- | --- | --- |");
    for (name, z, grids, rays) in [
        (
            "kntu8",
            -0.05,
            vec![50usize, 100, 200],
            vec![100usize, 1_000, 10_000, 100_000],
        ),
        (
            "ipanema1",
            1.0,
            vec![50, 100, 200],
            vec![100, 1_000, 10_000, 100_000],
        ),
    ] {
        let robot = builtin(name).expect("built-in");
        let spec = SliceSpec::z(z);
        let traced = compute_slice(&robot, &spec).expect("slice");
        let mut fine_spec = spec.clone();
        fine_spec.tolerance = Some(1e-9 * traced.diagonal());
        let fine = compute_slice(&robot, &fine_spec).expect("fine slice");
        let t_trace = median_ms(5, || {
            compute_slice(&robot, &spec).expect("slice");
        });
        println!(
            "| {name} z={z} | trace | tol {:.1e} | {t_trace:.2} | ≤ {:.1e} (tolerance) | {:.1e} |",
            traced.tolerance,
            traced.tolerance,
            (traced.workspace.area - fine.workspace.area).abs()
        );
        let mut per_point = 0.0;
        for &n in &grids {
            let runs = if n <= 100 { 3 } else { 1 };
            let mut last = None;
            let t = median_ms(runs, || {
                last = Some(grid_slice(&robot, &spec, n).expect("grid"))
            });
            let g = last.expect("ran");
            per_point = t / (n * n) as f64;
            println!(
                "| {name} z={z} | grid (LP) | {n}×{n} | {t:.0} | {:.1e} | {:.1e} |",
                boundary_error(&g, &fine),
                (g.area - fine.workspace.area).abs()
            );
        }
        // Marching squares between cell centres: error about half a cell; 1e-3 m needs cells of
        // 2e-3 m.
        let span = (traced.bounds[0][1] - traced.bounds[0][0])
            .max(traced.bounds[1][1] - traced.bounds[1][0]);
        let n_1mm = (span / 2e-3).ceil() as usize;
        println!(
            "| {name} z={z} | grid (LP), extrapolated | {n_1mm}×{n_1mm} | {:.0} (est.) | ≈ 1e-3 | |",
            per_point * (n_1mm * n_1mm) as f64
        );
        for &r in &rays {
            let runs = if r <= 10_000 { 5 } else { 3 };
            let mut last = None;
            let t = median_ms(runs, || {
                last = Some(ray_slice(&robot, &spec, r).expect("rays"))
            });
            let s = last.expect("ran");
            println!(
                "| {name} z={z} | rays | {r} | {t:.2} | {:.1e} | {:.1e} |",
                boundary_error(&s, &fine),
                (s.area - fine.workspace.area).abs()
            );
        }
    }
}
