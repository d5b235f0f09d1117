//! Temporary: components of a mesh and the closure LP at points inside them.
use cdpr_boundary::{builtin, compute_mesh, lp_closed, structure_matrix, MeshSpec, Pose};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let robot = builtin(&args[1]).unwrap();
    let mut spec = MeshSpec::default();
    spec.orientation_deg = [2, 3, 4].map(|i| args[i].parse().unwrap());
    let m = compute_mesh(&robot, &spec).unwrap();
    // union-find components
    let n = m.vertices.len();
    let mut p: Vec<usize> = (0..n).collect();
    fn f(p: &mut Vec<usize>, mut i: usize) -> usize { while p[i] != i { p[i] = p[p[i]]; i = p[i]; } i }
    for t in &m.triangles { let a = f(&mut p, t[0] as usize); for &v in &t[1..] { let b = f(&mut p, v as usize); if a != b { p[b] = a; } } }
    let mut comps: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (i, t) in m.triangles.iter().enumerate() { let r = f(&mut p, t[0] as usize); comps.entry(r).or_default().push(i); }
    for (_, tris) in comps.iter().filter(|(_, t)| t.len() < 1000) {
        let mut c = [0.0; 3]; let mut k = 0.0;
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for &t in tris { for &v in &m.triangles[t] { let q = m.vertices[v as usize]; for j in 0..3 { c[j] += q[j]; lo[j] = lo[j].min(q[j]); hi[j] = hi[j].max(q[j]); } k += 1.0; } }
        let c = c.map(|x| x / k);
        let labels: std::collections::BTreeSet<String> = tris.iter().map(|&t| format!("{:?}", m.labels[t])).collect();
        println!("component {} tris, centre {:?}, box {:?}..{:?}, labels {:?}", tris.len(), c, lo, hi, labels);
        // sample a few points in the box
        let mut closed = 0; let mut total = 0;
        for i in 0..=4 { for j in 0..=4 { for l in 0..=4 {
            let q = [lo[0] + (hi[0]-lo[0]) * i as f64 / 4.0, lo[1] + (hi[1]-lo[1]) * j as f64 / 4.0, lo[2] + (hi[2]-lo[2]) * l as f64 / 4.0];
            let a = structure_matrix(&robot, &Pose { position: q, orientation_deg: spec.orientation_deg }).unwrap();
            total += 1; if lp_closed(&a).unwrap() { closed += 1; }
        }}}
        println!("   closed at {closed} of {total} box points");
    }
}
