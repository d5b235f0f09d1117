use cdpr_boundary::robot::builtin;
use cdpr_boundary::slice::{compute_slice, SliceSpec};
use cdpr_boundary::verify::verify;
fn main() {
    for (name, spec) in [("point-triangle", SliceSpec::planar()), ("point-square", SliceSpec::planar()), ("point-tetra", SliceSpec::z(0.25)), ("point-cube", SliceSpec::z(0.0)), ("kntu-planar", SliceSpec::planar()), ("kntu8", SliceSpec::z(-0.05)), ("ipanema1", SliceSpec::z(1.0))] {
        let r = builtin(name).unwrap();
        let s = compute_slice(&r, &spec).unwrap();
        let t = std::time::Instant::now();
        let rep = verify(&r, spec.orientation_deg, &s, 3000, 1).unwrap();
        println!("{name}: area {:.12} est {:.4}±{:.4} agree {}/{} dis {} passed {} maxd {:?} {:.1}ms", s.workspace.area, rep.estimate, rep.std_error, rep.agree, rep.samples, rep.disagreements.len(), rep.passed(), rep.disagreements.iter().map(|d| d.distance).fold(0.0f64, f64::max), t.elapsed().as_secs_f64()*1e3);
    }
}
