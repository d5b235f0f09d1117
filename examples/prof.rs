use cdpr_boundary::*;
fn main() {
    let r = builtin(&std::env::args().nth(1).unwrap_or("kntu8".into())).unwrap();
    let spec = SliceSpec::z(-0.05);
    for _ in 0..300 { compute_slice(&r, &spec).unwrap(); }
}
