use cdpr_boundary::*;
fn main() {
    let r = Robot::from_file(std::path::Path::new("tests/data/oval7.toml")).unwrap();
    for i in 0..40 {
        let z = -0.76 + 0.004 * i as f64;
        let s = compute_slice(&r, &SliceSpec::z(z)).unwrap();
        let mut v = vec![];
        for m in &s.minors { for b in &m.branches { if b.closed {
            let (mut lo, mut hi) = ([9.0f64,9.0f64],[-9.0f64,-9.0f64]);
            for p in &b.points { for k in 0..2 { lo[k]=lo[k].min(p[k]); hi[k]=hi[k].max(p[k]); } }
            v.push((m.id, (hi[0]-lo[0]).max(hi[1]-lo[1]), b.points.len()));
        }}}
        println!("z {z:.3} {:?}", v);
    }
}
