//! Profiling harness: repeats one slice (`cargo run --release --example prof -- ROBOT N Z`).
use cdpr_boundary::{builtin, compute_slice, Robot, SliceSpec};
fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "kntu8".into());
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(100);
    let z: f64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(-0.05);
    let robot = builtin(&name)
        .map(Ok)
        .unwrap_or_else(|| Robot::from_file(std::path::Path::new(&name)))
        .expect("robot");
    let spec = if robot.kind.dim() == 2 {
        SliceSpec::planar()
    } else {
        SliceSpec::z(z)
    };
    let t = std::time::Instant::now();
    for _ in 0..n {
        compute_slice(&robot, &spec).expect("slice");
    }
    println!(
        "{:.3} ms per slice",
        t.elapsed().as_secs_f64() * 1e3 / n as f64
    );
}
