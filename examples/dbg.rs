use cdpr_boundary::*;
fn main() {
    let r = Robot::from_file(std::path::Path::new("/tmp/loop.toml")).unwrap();
    let s = compute_slice(&r, &SliceSpec::planar()).unwrap();
    for (k, m) in s.minors.iter().enumerate() {
        let mut worst: f64 = 0.0; let mut wp = [0.0,0.0];
        for j in 0..400 {
            let y = -1.0 + 2.0 * (j as f64 + 0.5) / 400.0;
            let mut prev = None;
            for i in 0..=4000 {
                let x = -1.0 + 2.0 * i as f64 / 4000.0;
                let q = s.map.normalized([x, y]);
                let v = s.polys[k].eval(q[0], q[1]);
                if let Some((px, pv)) = prev { if (v > 0.0) != (pv > 0.0) {
                    let cx: f64 = (px + x) / 2.0;
                    let d = m.branches.iter().flat_map(|b| b.points.windows(2)).map(|w| {
                        let (a, b) = (w[0], w[1]); let dx=[b[0]-a[0], b[1]-a[1]]; let l2 = dx[0]*dx[0]+dx[1]*dx[1];
                        let t = (((cx-a[0])*dx[0]+(y-a[1])*dx[1])/l2).clamp(0.0,1.0);
                        ((a[0]+t*dx[0]-cx).powi(2)+(a[1]+t*dx[1]-y).powi(2)).sqrt() }).fold(f64::INFINITY, f64::min);
                    if d > worst { worst = d; wp = [cx, y]; }
                }}
                prev = Some((x, v));
            }
        }
        println!("minor {k}: worst crossing distance from polyline {worst:.3e} at {wp:?}");
    }
}
