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
            "motor_hz  = [0.5, 1.0, 1.5, 2.0, 3.0]",
            "motor_hz  = [0.5, 1.0, 1.5, 2.0, 2.5]",
            "heading_control.manoeuvring_map.motor_hz",
        ),
        (
            "counter_modulus = 4294967296  #",
            "counter_modulus = 100  #",
            "encoders.fin.counter_modulus",
        ),
    ];
    // The cruise map is written by `scomber-plant calibrate`: break its order wherever it is.
    let cruise_from = EXAMPLE
        .lines()
        .find(|l| l.starts_with("tail_hz   = ["))
        .expect("the cruise map's tail_hz line")
        .to_string();
    let mut values: Vec<String> = cruise_from["tail_hz   = [".len()..cruise_from.len() - 1]
        .split(',')
        .map(|v| v.trim().to_string())
        .collect();
    values[2] = "0.0001".into();
    let cruise_to = format!("tail_hz   = [{}]", values.join(", "));
    // And drop a value from the manoeuvring map's fourth row, whatever the plant made it.
    let lines: Vec<&str> = EXAMPLE.lines().collect();
    let start = lines
        .iter()
        .position(|l| l.starts_with("turn_rate_rad_s = ["))
        .expect("the manoeuvring map's turn_rate_rad_s");
    let row_from = format!("{}\n", lines[start + 4]);
    let cut = row_from
        .rfind(',')
        .and_then(|end| row_from[..end].rfind(','));
    let row_to = match cut {
        Some(i) => format!("{}],\n", &row_from[..i]),
        None => panic!("row {row_from:?} has fewer than two values"),
    };
    let cases: Vec<(&str, &str, &str)> = cases
        .into_iter()
        .chain([
            (
                cruise_from.as_str(),
                cruise_to.as_str(),
                "navigation.cruise_map.tail_hz[2]",
            ),
            (
                row_from.as_str(),
                row_to.as_str(),
                "heading_control.manoeuvring_map.turn_rate_rad_s[3]",
            ),
        ])
        .collect();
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
