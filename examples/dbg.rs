use cdpr_boundary::*;
use cdpr_boundary::minors::*;
use cdpr_boundary::trace::*;
fn main() {
    let r = builtin("kntu8").unwrap();
    let spec = SliceSpec::z(-0.05);
    let t = std::time::Instant::now();
    for _ in 0..20 { compute_slice(&r, &spec).unwrap(); }
    println!("full {:.3} ms", t.elapsed().as_secs_f64()*1e3/20.0);
    let s = compute_slice(&r, &spec).unwrap();
    let frame = Frame::new(&r, [0.0;3]);
    let set = MinorSet::new(8,6).unwrap();
    let t = std::time::Instant::now();
    let mut sp = None;
    for _ in 0..20 { sp = Some(SlicePolys::new(&frame, &set, &s.map, 3)); }
    println!("polys {:.3} ms", t.elapsed().as_secs_f64()*1e3/20.0);
    let sp = sp.unwrap();
    let rect = Rect { lo: [-1.0,-1.0], hi: [1.0,1.0] };
    let opts = TraceOptions { tolerance: s.tolerance / s.map.scale, max_points: 1000000 };
    let t = std::time::Instant::now();
    let mut npts = 0;
    for _ in 0..20 { npts = 0; for p in &sp.polys { let b = trace_curve(p, &rect, &opts).unwrap(); npts += b.iter().map(|b| b.points.len()).sum::<usize>(); } }
    println!("trace {:.3} ms, {} points", t.elapsed().as_secs_f64()*1e3/20.0, npts);
}
