//! The `scomber-plant` binary: output formats and bad arguments.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_scomber-plant"))
}

#[test]
fn csv_and_json_output_of_a_small_grid() {
    let out = bin()
        .args(["sweep", "--motor-hz", "2,3", "--speed-bl-s", "0.5"])
        .output()
        .expect("run");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("motor_hz,speed_bl_s,radius_bl,turn_speed_ratio"));
    assert_eq!(lines.len(), 3);
    assert!(lines[1].starts_with("2,0.5,"));
    let out = bin()
        .args([
            "sweep",
            "--format",
            "json",
            "--motor-hz",
            "3",
            "--speed-bl-s",
            "0.5",
        ])
        .output()
        .expect("run");
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let rows = v.as_array().expect("array");
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0]["motor_hz"], 3.0);
    assert!(rows[0]["radius_bl"].as_f64().expect("radius") > 0.0);
}

#[test]
fn bad_arguments_exit_non_zero_with_a_message() {
    let cases: [&[&str]; 6] = [
        &["sweep", "--format", "xml"],
        &["sweep", "--motor-hz", "abc"],
        &["sweep", "--motor-hz", "-1"],
        &["sweep", "--speed-bl-s", "0"],
        &["sweep", "--config", "/nonexistent/vehicle.toml"],
        &[
            "sweep",
            "--plot",
            "map.jpg",
            "--motor-hz",
            "3",
            "--speed-bl-s",
            "0.5",
        ],
    ];
    for args in cases {
        let out = bin().args(args).output().expect("run");
        assert!(!out.status.success(), "{args:?} should fail");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.trim().is_empty(), "{args:?}: no message");
        assert!(out.stdout.is_empty(), "{args:?}: printed {:?}", out.stdout);
    }
    let out = bin().output().expect("run");
    assert!(!out.status.success());
}

#[test]
fn plot_is_written_as_png() {
    let dir = std::env::temp_dir().join(format!("scomber-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    let path = dir.join("map.png");
    let out = bin()
        .args([
            "sweep",
            "--motor-hz",
            "2,3",
            "--speed-bl-s",
            "0.5,1",
            "--plot",
        ])
        .arg(&path)
        .output()
        .expect("run");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&path).expect("png written");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let _ = std::fs::remove_dir_all(&dir);
}
