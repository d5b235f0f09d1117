use cdpr_boundary::robot::builtin;
use cdpr_boundary::slice::{compute_slice, SliceSpec};
fn main() {
    for (name, spec) in [("point-triangle", SliceSpec::planar()), ("point-square", SliceSpec::planar()), ("point-tetra", SliceSpec::z(0.25)), ("point-cube", SliceSpec::z(0.0)), ("kntu-planar", SliceSpec::planar()), ("kntu8", SliceSpec::z(-0.05)), ("ipanema1", SliceSpec::z(1.0))] {
        let r = builtin(name).unwrap();
        let t = std::time::Instant::now();
        let s = compute_slice(&r, &spec).unwrap();
        println!("{name}: area {:.15} regions {} holes {} curves {} branches {} inter {} active {} verts {} {:.3} ms", s.workspace.area, s.workspace.regions.len(), s.workspace.regions.iter().map(|r| r.holes.len()).sum::<usize>(), s.stats.curves, s.stats.branches, s.stats.intersections, s.stats.active_intersections, s.stats.vertices, t.elapsed().as_secs_f64()*1e3);
        for r in &s.workspace.regions { for a in &r.outer { print!(" {}({})", cdpr_boundary::slice::label_text(&a.label), a.points.len()); } println!(); }
    }
}
