use cdpr_boundary::{builtin, compute_slice, SliceSpec};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let r = builtin(&args[1]).unwrap();
    let (z0, z1): (f64, f64) = (args[2].parse().unwrap(), args[3].parse().unwrap());
    let n = 128; // even
    let h = (z1 - z0) / n as f64;
    let mut s = 0.0;
    for i in 0..=n {
        let z = z0 + i as f64 * h;
        let mut spec = SliceSpec::z(z);
        if args.len() > 6 {
            spec.orientation_deg = [
                args[4].parse().unwrap(),
                args[5].parse().unwrap(),
                args[6].parse().unwrap(),
            ];
        }
        let a = compute_slice(&r, &spec)
            .map(|x| x.workspace.area)
            .unwrap_or(0.0);
        let w = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        s += w * a;
    }
    println!("simpson volume {:.9}", s * h / 3.0);
}
