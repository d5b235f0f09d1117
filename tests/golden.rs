//! Golden slices: the JSON of each reference slice is stored under `tests/golden/` and compared
//! structurally (counts, arc labels in loop order, areas to 1e-9). `CDPR_BLESS=1 cargo test
//! --release --test golden` rewrites the files after a deliberate change.

use cdpr_boundary::{builtin, compute_slice, write_slice_json, JsonOptions, SliceSpec};
use serde_json::Value;

fn cases() -> Vec<(&'static str, SliceSpec)> {
    let mut cube = SliceSpec::z(0.0);
    cube.fixed = Some((cdpr_boundary::Axis::Z, 0.0));
    vec![
        ("point-triangle", SliceSpec::planar()),
        ("point-square", SliceSpec::planar()),
        ("point-tetra", SliceSpec::z(0.25)),
        ("point-cube", cube),
        ("kntu-planar", SliceSpec::planar()),
        ("kntu8", SliceSpec::z(-0.05)),
        ("ipanema1", SliceSpec::z(1.0)),
    ]
}

/// Loop labels as a cyclic sequence, rotated to start at its smallest label.
fn labels(lp: &Value) -> Vec<String> {
    let v: Vec<String> = lp
        .as_array()
        .unwrap()
        .iter()
        .map(|a| match (a.get("minor"), a.get("box")) {
            (Some(m), _) => format!("m{m}"),
            (_, Some(b)) => format!("box {b}"),
            _ => "?".into(),
        })
        .collect();
    let k = (0..v.len())
        .min_by_key(|&i| v[i..].iter().chain(&v[..i]).cloned().collect::<Vec<_>>())
        .unwrap_or(0);
    v[k..].iter().chain(&v[..k]).cloned().collect()
}

fn summary(v: &Value) -> Value {
    let regions = |r: &Value| -> Value {
        r.as_array()
            .unwrap()
            .iter()
            .map(|g| {
                serde_json::json!({
                    "outer": labels(&g["outer"]),
                    "holes": g["holes"].as_array().unwrap().iter().map(labels).collect::<Vec<_>>(),
                })
            })
            .collect()
    };
    serde_json::json!({
        "branches": v["minors"].as_array().unwrap().iter().map(|m| m["branches"].as_array().unwrap().len()).collect::<Vec<_>>(),
        "active": v["intersections"].as_array().unwrap().iter().filter(|i| i["active"] == true).count(),
        "workspace": regions(&v["workspace"]["regions"]),
        "sub_robots": v["sub_robots"].as_array().unwrap().iter().map(|s| regions(&s["regions"])).collect::<Vec<_>>(),
    })
}

fn areas(v: &Value) -> Vec<f64> {
    let mut a = vec![v["workspace"]["area"].as_f64().unwrap()];
    a.extend(
        v["sub_robots"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["area"].as_f64().unwrap()),
    );
    a
}

#[test]
fn golden_slices_match() {
    let bless = std::env::var("CDPR_BLESS").is_ok();
    for (name, spec) in cases() {
        let r = builtin(name).unwrap();
        let s = compute_slice(&r, &spec).unwrap();
        let mut buf = Vec::new();
        write_slice_json(
            &s,
            &mut buf,
            JsonOptions {
                robot: Some(&r),
                ..JsonOptions::default()
            },
        )
        .unwrap();
        let path = format!("{}/tests/golden/{name}.json", env!("CARGO_MANIFEST_DIR"));
        if bless {
            std::fs::write(&path, &buf).unwrap();
            continue;
        }
        let now: Value = serde_json::from_slice(&buf).unwrap();
        let gold: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(
            summary(&now),
            summary(&gold),
            "{name}: structure differs from {path}"
        );
        for (a, b) in areas(&now).iter().zip(areas(&gold)) {
            assert!((a - b).abs() <= 1e-9, "{name}: area {a} vs golden {b}");
        }
    }
}
