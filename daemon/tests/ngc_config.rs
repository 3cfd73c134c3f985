//! NGC configuration: the example file parses and validates; bad values name key and range.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use scomber_daemon::ngc::{ConfigError, Core, NgcConfig};

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    ngc: NgcConfig,
}

const EXAMPLE: &str = include_str!("../../configs/ngc.toml");

fn parse(text: &str) -> Result<NgcConfig, ConfigError> {
    let f: File = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
    f.ngc.validate()?;
    Ok(f.ngc)
}

#[test]
fn example_config_is_valid() {
    let cfg = parse(EXAMPLE).expect("example config valid");
    assert_eq!(cfg.encoders.fin.counts_per_rev, 64, "paper §3.3");
    assert_eq!((cfg.fin_drive.min_hz, cfg.fin_drive.max_hz), (0.5, 3.0));
    assert!(cfg.rates.control_hz >= 100.0);
    assert!(Core::new(&cfg).is_ok());
    assert_eq!(NgcConfig::from_daemon_toml_str(EXAMPLE), Ok(cfg));
    // Other tables of the daemon config are left to their owners.
    let whole = format!("[link]\ndevice = \"/dev/ttyUSB0\"\n{EXAMPLE}");
    assert!(NgcConfig::from_daemon_toml_str(&whole).is_ok());
}

fn replace(from: &str, to: &str) -> String {
    assert!(EXAMPLE.contains(from), "example lacks {from:?}");
    EXAMPLE.replacen(from, to, 1)
}

#[test]
fn out_of_range_values_name_key_value_and_range() {
    let cases = [
        ("min_hz = 0.5 ", "min_hz = 0.0 ", "fin_drive.min_hz"),
        ("max_hz = 3.0 ", "max_hz = 0.2 ", "fin_drive.max_hz"),
        (
            "control_hz = 100.0",
            "control_hz = 50.0",
            "rates.control_hz",
        ),
        (
            "release_deg = 1.0",
            "release_deg = 4.0",
            "heading_control.release_deg",
        ),
        (
            "gear_ratio = 30.0",
            "gear_ratio = -1.0",
            "encoders.fin.gear_ratio",
        ),
        (
            "imu_stale_s = 0.25",
            "imu_stale_s = nan",
            "navigation.imu_stale_s",
        ),
        (
            "tail_hz   = [0.0, 0.1898, 0.3797, 0.7594, 1.1391, 1.5187, 2.2781, 3.0375, 3.7968]\nspeed_m_s",
            "tail_hz   = [0.0, 0.1898, 0.1, 0.7594, 1.1391, 1.5187, 2.2781, 3.0375, 3.7968]\nspeed_m_s",
            "navigation.cruise_map.tail_hz[2]",
        ),
        (
            "motor_hz  = [0.5, 1.0, 1.5, 2.0, 3.0]",
            "motor_hz  = [0.5, 1.0, 1.5, 2.0, 2.5]",
            "heading_control.manoeuvring_map.motor_hz",
        ),
        (
            "  [0.0259, 0.0515, 0.0861, 0.1294, 0.2439],",
            "  [0.0259, 0.0515, 0.0861, 0.1294],",
            "heading_control.manoeuvring_map.turn_rate_rad_s[3]",
        ),
        (
            "counter_modulus = 4294967296  #",
            "counter_modulus = 100  #",
            "encoders.fin.counter_modulus",
        ),
    ];
    for (from, to, key) in cases {
        let text = replace(from, to);
        match parse(&text) {
            Err(ConfigError::OutOfRange {
                key: k,
                value,
                allowed,
            }) => {
                assert_eq!(k, key);
                assert!(!value.is_empty() && !allowed.is_empty());
                let msg = ConfigError::OutOfRange {
                    key: k,
                    value,
                    allowed,
                }
                .to_string();
                assert!(msg.contains(key), "{msg}");
            }
            other => panic!("{key}: expected OutOfRange, got {other:?}"),
        }
        // Core::new validates too.
        if let Ok(f) = toml::from_str::<File>(&text) {
            assert!(Core::new(&f.ngc).is_err());
        }
    }
}

#[test]
fn unknown_and_missing_keys_are_parse_errors() {
    let text = replace("[ngc.tail]\n", "[ngc.tail]\nmax_speed = 3.0\n");
    match parse(&text) {
        Err(ConfigError::Parse(msg)) => assert!(msg.contains("max_speed"), "{msg}"),
        other => panic!("expected a parse error, got {other:?}"),
    }
    let text = replace("lookahead_m = 2.4", "");
    match parse(&text) {
        Err(ConfigError::Parse(msg)) => assert!(msg.contains("lookahead_m"), "{msg}"),
        other => panic!("expected a parse error, got {other:?}"),
    }
    let text = replace("end_of_mission = \"idle\"", "end_of_mission = \"spin\"");
    assert!(matches!(parse(&text), Err(ConfigError::Parse(_))));
}
