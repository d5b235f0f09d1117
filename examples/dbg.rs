#[path = "../tests/common/mod.rs"]
mod common;
use cdpr_boundary::*;
use common::*;
fn main() {
    let seed: u64 = std::env::args().nth(1).unwrap().parse().unwrap();
    let config: usize = std::env::args().nth(2).unwrap().parse().unwrap();
    let mut rng = Rng(seed);
    let (r, mut spec) = match config {
        0..=2 => (random_spatial(&mut rng, 7 + config), SliceSpec::z(rng.range(-0.3, 0.3))),
        _ => (random_planar(&mut rng, config + 1), SliceSpec::planar()),
    };
    spec.orientation_deg = if r.kind.dim() == 3 {
        [rng.range(-10.0, 10.0), rng.range(-10.0, 10.0), rng.range(-20.0, 20.0)]
    } else { [0.0, 0.0, rng.range(-30.0, 30.0)] };
    let s = compute_slice(&r, &spec).unwrap();
    let rep = verify(&r, spec.orientation_deg, &s, 300, seed).unwrap();
    println!("{:?} {:?}", spec, rep.disagreements);
    std::fs::write("/tmp/fail.toml", r.to_toml()).unwrap();
    write_atomic(std::path::Path::new("/tmp/fail.svg"), |w| write_slice_svg(&s, w, SvgOptions::default())).unwrap();
    println!("area {} regions {}", s.workspace.area, s.workspace.regions.len()); ends(&s); overlaps(&s); selfhits(&s); show_minor(&s, 5, [-0.667, -0.3125], 0.03);
    for d in &rep.disagreements { probe(&r, &s, &spec, [d.point[0], d.point[1]]); scan(&r, &s, &spec, [d.point[0], d.point[1]], 5); }
    for m in &s.minors { if m.branches.iter().any(|b| b.points.iter().any(|p| (p[0]+0.3417).abs() < 0.03 && (p[1]+0.2064).abs() < 0.03)) { println!("minor {} {:?} nbr {}", m.id, m.cables, m.branches.len()); } }
}
#[allow(dead_code)]
fn probe(r: &Robot, s: &SliceResult, spec: &SliceSpec, p: [f64; 2]) {
    let set = MinorSet::new(r.cable_count(), r.dof()).unwrap();
    let a = structure_matrix(r, &Pose { position: s.position(p), orientation_deg: spec.orientation_deg }).unwrap();
    let st = sign_test(&a, &set);
    let q = s.map.normalized(p);
    let near: Vec<(usize, f64)> = (0..s.polys.len()).map(|k| (k, trace::curve_distance(&s.polys[k], q) * s.map.scale)).filter(|x| x.1 < 0.05).collect();
    println!("p {p:?} lp {} sign {} (sub {:?}) minrel {:.2e} traced {} near {:?}", lp_closed(&a).unwrap(), st.closed, st.sub_robot, st.min_relative_minor, s.contains(p), near);
}
#[allow(dead_code)]
pub fn scan(r: &Robot, s: &SliceResult, spec: &SliceSpec, p: [f64; 2], k: usize) {
    let set = MinorSet::new(r.cable_count(), r.dof()).unwrap();
    let q = s.map.normalized(p);
    let (_, fu, fv) = s.polys[k].grad(q[0], q[1]);
    let g = (fu*fu+fv*fv).sqrt();
    for i in -10..=10 {
        let t = i as f64 * 2e-5;
        let pp = [p[0] + t * fu / g, p[1] + t * fv / g];
        let a = structure_matrix(r, &Pose { position: s.position(pp), orientation_deg: spec.orientation_deg }).unwrap();
        let qq = s.map.normalized(pp);
        let signs: String = (0..s.polys.len()).map(|j| if s.polys[j].eval(qq[0], qq[1]) > 0.0 { '+' } else { '-' }).collect();
        println!("t {t:+.1e} lp {} sign {} traced {} {signs}", lp_closed(&a).unwrap(), sign_test(&a, &set).closed, s.contains(pp));
    }
}
#[allow(dead_code)]
pub fn ends(s: &SliceResult) {
    let b = s.bounds;
    for m in &s.minors { for (bi, br) in m.branches.iter().enumerate() {
        for p in [br.points[0], br.points[br.points.len()-1]] {
            let on = (p[0]-b[0][0]).abs() < 1e-12 || (p[0]-b[0][1]).abs() < 1e-12 || (p[1]-b[1][0]).abs() < 1e-12 || (p[1]-b[1][1]).abs() < 1e-12;
            if !on && !br.closed { println!("interior end: minor {} branch {bi} at {:?} (n={})", m.id, p, br.points.len()); }
        }
    }}
}
#[allow(dead_code)]
pub fn cluster(s: &SliceResult) {
    let v = &s.intersections;
    for i in 0..v.len() { for j in i+1..v.len() {
        let d = ((v[i].point[0]-v[j].point[0]).powi(2) + (v[i].point[1]-v[j].point[1]).powi(2)).sqrt();
        if d > 1e-10 && d < 1e-4 { println!("close intersections {:?} {:?} {:?} {:?} d={d:.2e}", v[i].minors, v[i].point, v[j].minors, v[j].point); }
    }}
}
#[allow(dead_code)]
pub fn near(s: &SliceResult, c: [f64; 2], r: f64) {
    let cw = s.map.world2(c);
    for it in &s.intersections { if ((it.point[0]-cw[0]).powi(2)+(it.point[1]-cw[1]).powi(2)).sqrt() < r { println!("hit {:?} at {:?}", it.minors, s.map.normalized(it.point)); } }
    for m in &s.minors { for b in &m.branches { for w in b.points.windows(2) {
        let a = s.map.normalized(w[0]); let bb = s.map.normalized(w[1]);
        let mid = [(a[0]+bb[0])/2.0, (a[1]+bb[1])/2.0];
        if ((mid[0]-c[0]).powi(2)+(mid[1]-c[1]).powi(2)).sqrt() < r/s.map.scale { println!("minor {} seg {:?} -> {:?}", m.id, a, bb); }
    }}}
}
#[allow(dead_code)]
pub fn overlaps(s: &SliceResult) {
    for m in &s.minors { for i in 0..m.branches.len() { for j in 0..m.branches.len() { if i == j { continue; }
        let a = &m.branches[i].points; let b = &m.branches[j].points;
        let cnt = b.iter().filter(|p| a.windows(2).any(|w| { let d=[w[1][0]-w[0][0], w[1][1]-w[0][1]]; let l2=d[0]*d[0]+d[1]*d[1]; let t=(((p[0]-w[0][0])*d[0]+(p[1]-w[0][1])*d[1])/l2).clamp(0.0,1.0); ((w[0][0]+t*d[0]-p[0]).powi(2)+(w[0][1]+t*d[1]-p[1]).powi(2)).sqrt() < 1e-6 })).count();
        if cnt > 2 { println!("overlap: minor {} branch {j} has {cnt}/{} vertices on branch {i}", m.id, b.len()); }
    }}}
}
#[allow(dead_code)]
pub fn show_minor(s: &SliceResult, k: usize, c: [f64; 2], r: f64) {
    for (bi, b) in s.minors[k].branches.iter().enumerate() {
        let pts: Vec<[f64; 2]> = b.points.iter().map(|p| s.map.normalized(*p)).collect();
        for (i, p) in pts.iter().enumerate() {
            if ((p[0]-c[0]).powi(2)+(p[1]-c[1]).powi(2)).sqrt() < r { println!("minor {k} branch {bi} #{i}/{} {:?}", pts.len(), p); }
        }
    }
}
#[allow(dead_code)]
pub fn ascii(s: &SliceResult, k: usize, lo: [f64; 2], hi: [f64; 2]) {
    for j in (0..40).rev() {
        let v = lo[1] + (hi[1]-lo[1]) * (j as f64 + 0.5) / 40.0;
        let line: String = (0..100).map(|i| { let u = lo[0] + (hi[0]-lo[0]) * (i as f64 + 0.5) / 100.0; if s.polys[k].eval(u, v) > 0.0 { '#' } else { '.' } }).collect();
        println!("{line}");
    }
}
#[allow(dead_code)]
pub fn circle(s: &SliceResult, c: [f64; 2], r: f64) {
    let set = &s.minor_set;
    let mut prev: Option<(bool, String)> = None;
    for i in 0..7200 {
        let a = i as f64 / 7200.0 * std::f64::consts::TAU;
        let q = [c[0] + r * a.cos(), c[1] + r * a.sin()];
        let signs: Vec<f64> = s.polys.iter().map(|p| p.eval(q[0], q[1])).collect();
        let closed = set.closing_sub_robot(&signs).is_some();
        let st: String = signs.iter().map(|v| if *v > 0.0 { '+' } else { '-' }).collect();
        if prev.as_ref().map(|p| p.1 != st).unwrap_or(true) { println!("angle {:.2} deg: {st} closed {closed}", a.to_degrees()); }
        prev = Some((closed, st));
    }
}
#[allow(dead_code)]
pub fn selfhits(s: &SliceResult) {
    for it in &s.intersections { if it.minors[0] == it.minors[1] { println!("self hit {:?} at {:?}", it.minors, s.map.normalized(it.point)); } }
}
