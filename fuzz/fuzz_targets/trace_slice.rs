//! Tracing a slice of a random small robot built from the input bytes: no panic, no hang (run with
//! `-timeout=1`). The bytes choose the kind, the cables, the slice height and the orientation.
#![no_main]
use cdpr_boundary::{compute_slice, Robot, SliceSpec};
use libfuzzer_sys::fuzz_target;

fn unit(b: &[u8]) -> f64 {
    let mut x = [0u8; 2];
    x[..b.len().min(2)].copy_from_slice(&b[..b.len().min(2)]);
    u16::from_le_bytes(x) as f64 / u16::MAX as f64 * 2.0 - 1.0
}

fuzz_target!(|data: &[u8]| {
    if data.len() < 4 {
        return;
    }
    let planar = data[0] & 1 == 0;
    let (kind, dim, m) = if planar { ("planar", 2, 4 + (data[1] % 2) as usize) } else { ("spatial", 3, 7 + (data[1] % 2) as usize) };
    let mut vals = data[2..].chunks(2).map(unit).chain(std::iter::repeat(0.37));
    let mut text = format!("name = \"fuzz\"\nkind = \"{kind}\"\n");
    for _ in 0..m {
        let base: Vec<String> = (0..dim).map(|_| format!("{:?}", vals.next().unwrap_or(0.0))).collect();
        let plat: Vec<String> = (0..dim).map(|_| format!("{:?}", 0.2 * vals.next().unwrap_or(0.0))).collect();
        text.push_str(&format!("[[cables]]\nbase = [{}]\nplatform = [{}]\n", base.join(", "), plat.join(", ")));
    }
    let Ok(robot) = Robot::from_toml_str(&text, "fuzz") else { return };
    let mut spec = if planar { SliceSpec::planar() } else { SliceSpec::z(0.8 * vals.next().unwrap_or(0.0)) };
    let a = 30.0 * vals.next().unwrap_or(0.0);
    spec.orientation_deg = if planar { [0.0, 0.0, a] } else { [a, -a / 2.0, a / 3.0] };
    spec.bounds = Some([-1.0, 1.0, -1.0, 1.0]);
    let _ = compute_slice(&robot, &spec);
});
