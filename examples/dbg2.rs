use cdpr_boundary::minors::det_columns;
use cdpr_boundary::*;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let robot = Robot::load(&a[1]).unwrap();
    let phi: f64 = a[2].parse().unwrap();
    let k: usize = a[3].parse().unwrap();
    let p = [a[4].parse::<f64>().unwrap(), a[5].parse::<f64>().unwrap()];
    let spec = SliceSpec {
        orientation_deg: [0.0, 0.0, phi],
        ..SliceSpec::planar()
    };
    std::env::set_var("CDPR_NO_CHECK", "1");
    let s = compute_slice(&robot, &spec).unwrap();
    let q = s.map.normalized(p);
    let poly = s.polys[k];
    let (f, fu, fv) = poly.grad(q[0], q[1]);
    println!(
        "poly f {f:e} grad {fu:e} {fv:e} dist {:e}",
        f.abs() / (fu * fu + fv * fv).sqrt() * s.map.scale
    );
    let frame = Frame::new(&robot, [0.0, 0.0, phi]);
    let n = robot.dof();
    let mut m = vec![0.0; n * robot.cable_count()];
    let cols = &s.minor_set.minors[k];
    let d = |x: [f64; 2], m: &mut Vec<f64>| {
        frame.scaled_matrix_into(&s.position(x), m);
        det_columns(m, n, cols)
    };
    let h = 1e-6;
    let v = d(p, &mut m);
    let gx = (d([p[0] + h, p[1]], &mut m) - d([p[0] - h, p[1]], &mut m)) / (2.0 * h);
    let gy = (d([p[0], p[1] + h], &mut m) - d([p[0], p[1] - h], &mut m)) / (2.0 * h);
    println!(
        "direct {v:e} grad {gx:e} {gy:e} dist {:e}",
        v.abs() / (gx * gx + gy * gy).sqrt()
    );
    for it in &s.intersections {
        if (it.point[0] - p[0]).abs() < 1e-6 && (it.point[1] - p[1]).abs() < 1e-6 {
            println!("intersection {:?} {:?}", it.minors, it.point);
        }
    }
}
