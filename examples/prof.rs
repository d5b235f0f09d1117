use cdpr_boundary::*;
fn main() {
    let name = std::env::args().nth(1).unwrap_or("kntu8".into());
    let r = if name.ends_with(".toml") { Robot::from_file(std::path::Path::new(&name)).unwrap() } else { builtin(&name).unwrap() };
    let n: usize = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(300);
    let spec = SliceSpec::z(-0.05);
    for _ in 0..n { compute_slice(&r, &spec).unwrap(); }
}
