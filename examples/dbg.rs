use cdpr_boundary::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let robot = Robot::load(&args[1]).unwrap();
    let phi: f64 = args[2].parse().unwrap();
    let frame = Frame::new(&robot, [0.0, 0.0, phi]);
    let b = robot.bounds.unwrap();
    let work = cdpr_boundary::slice::analysis_bounds(&frame, [0, 1], [b.x, b.y], 0.0).unwrap();
    let c = [
        (work[0][0] + work[0][1]) / 2.0,
        (work[1][0] + work[1][1]) / 2.0,
    ];
    let s = ((work[0][1] - work[0][0]) / 2.0).max((work[1][1] - work[1][0]) / 2.0);
    println!("work {work:?} center {c:?} scale {s}");
    let set = MinorSet::new(robot.cable_count(), robot.dof()).unwrap();
    let u0: f64 = args[3].parse().unwrap();
    let v0: f64 = args[4].parse().unwrap();
    let h: f64 = args[5].parse().unwrap();
    for j in (-5..=5).rev() {
        let mut line = String::new();
        for i in -5..=5 {
            let (u, v) = (u0 + i as f64 * h, v0 + j as f64 * h);
            let p = [c[0] + s * u, c[1] + s * v, 0.0];
            let a = frame.structure_matrix(&p).unwrap();
            let st = sign_test(&a, &set);
            let mut vals = Vec::new();
            set.evaluate(a.as_slice(), &mut vals);
            let sg: String = vals
                .iter()
                .map(|x| if *x > 0.0 { '+' } else { '-' })
                .collect();
            line.push_str(&format!("{}{} ", if st.closed { "#" } else { "." }, sg));
        }
        println!("{line}");
    }
}
