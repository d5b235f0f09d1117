//! Robot files, TOML and JSON: any bytes give a robot or an error, never a panic.
#![no_main]
use cdpr_boundary::Robot;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(r) = Robot::from_toml_str(&text, "fuzz.toml") {
        // A valid robot round-trips through its own TOML.
        let back = Robot::from_toml_str(&r.to_toml(), "back").expect("round trip");
        assert_eq!(back.cables.len(), r.cables.len());
    }
    let _ = Robot::from_json_str(&text, "fuzz.json");
});
