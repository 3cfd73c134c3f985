//! Vehicle-config errors name the key, the value and the allowed range; a missing file and a
//! value of the wrong type are clear errors too.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use scomber_plant::physics::params::{ConfigError, DEFAULT_VEHICLE_TOML, VehicleParams};

fn with_line(key: &str, replacement: &str) -> String {
    let mut found = false;
    let text: Vec<String> = DEFAULT_VEHICLE_TOML
        .lines()
        .map(|l| {
            if !found && l.starts_with(&format!("{key} =")) {
                found = true;
                replacement.to_owned()
            } else {
                l.to_owned()
            }
        })
        .collect();
    assert!(found, "key {key} not in the default file");
    text.join("\n")
}

#[test]
fn default_file_loads_from_disk() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/vehicle.toml");
    let p = VehicleParams::load(path).expect("default vehicle.toml loads");
    assert_eq!(p.body.body_length_m, 0.8);
}

#[test]
fn out_of_range_lateral_drag_names_key_value_and_range() {
    let text = with_line("drag_coefficient_lateral", "drag_coefficient_lateral = 1.5");
    let err = VehicleParams::from_toml_str(&text, "test.toml").unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ConfigError::Param { .. }), "{msg}");
    assert!(msg.contains("body.drag_coefficient_lateral"), "{msg}");
    assert!(msg.contains("1.5"), "{msg}");
    assert!(msg.contains("[0.8, 1.2]"), "{msg}");
}

#[test]
fn out_of_range_step_and_munk_factor_are_rejected() {
    let text = with_line("step_s", "step_s = 0.5");
    let msg = VehicleParams::from_toml_str(&text, "t")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("sim.step_s") && msg.contains("0.5"), "{msg}");
    let text = with_line("munk_moment_factor", "munk_moment_factor = -0.1");
    let msg = VehicleParams::from_toml_str(&text, "t")
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("body.munk_moment_factor") && msg.contains("[0, 1]"),
        "{msg}"
    );
}

#[test]
fn inconsistent_lengths_are_rejected() {
    let text = with_line("chord_m", "chord_m = 0.2");
    let msg = VehicleParams::from_toml_str(&text, "t")
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("caudal_fin.chord_m") && msg.contains("0.2"),
        "{msg}"
    );
}

#[test]
fn wrong_type_is_a_parse_error_naming_the_key() {
    let text = with_line("wavelength_m", "wavelength_m = \"long\"");
    let err = VehicleParams::from_toml_str(&text, "t").unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ConfigError::Parse { .. }), "{msg}");
    assert!(msg.contains("wavelength_m"), "{msg}");
}

#[test]
fn unknown_and_missing_keys_are_errors() {
    let text = format!("{DEFAULT_VEHICLE_TOML}\n[extra]\nfoo = 1\n");
    assert!(VehicleParams::from_toml_str(&text, "t").is_err());
    let text = with_line("envelope_exponent", "");
    let msg = VehicleParams::from_toml_str(&text, "t")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("envelope_exponent"), "{msg}");
}

#[test]
fn missing_file_names_the_path() {
    let err = VehicleParams::load("/nonexistent/dir/vehicle.toml").unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ConfigError::Io { .. }), "{msg}");
    assert!(msg.contains("/nonexistent/dir/vehicle.toml"), "{msg}");
}
