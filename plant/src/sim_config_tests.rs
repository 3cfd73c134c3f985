//! `[plant]` parsing, validation messages and the vehicle path's anchoring through includes.

use std::path::{Path, PathBuf};

use super::*;

fn configs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .canonicalize()
        .expect("configs/ exists")
}

struct TempDir(PathBuf);
impl TempDir {
    fn new(tag: &str) -> TempDir {
        let d = std::env::temp_dir().join(format!("scomber-hilcfg-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        TempDir(d)
    }
}
impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn shipped_sim_toml_loads_with_the_vehicle_next_to_it() {
    let cfg = SimConfig::load(&configs_dir().join("sim.toml")).unwrap();
    assert_eq!(cfg.vehicle_path, configs_dir().join("vehicle.toml"));
    assert_eq!(cfg.plant.step_s, 0.001);
    assert_eq!(cfg.driver_config().address.get(), cfg.daemon.link.address);
    assert_ne!(cfg.fin_channel(), cfg.tail_channel());
}

#[test]
fn a_relative_vehicle_path_is_anchored_at_the_file_that_set_it() {
    let dir = TempDir::new("anchor");
    let sim = configs_dir().join("sim.toml");
    // Inherited from configs/sim.toml: resolved next to configs/sim.toml, not next to us.
    let top = dir.0.join("test.toml");
    std::fs::write(
        &top,
        format!("include = [{:?}]\n[bus]\nprefix = \"x-1\"\n", sim.display()),
    )
    .unwrap();
    let cfg = SimConfig::load(&top).unwrap();
    assert_eq!(cfg.vehicle_path, configs_dir().join("vehicle.toml"));
    assert_eq!(cfg.daemon.bus.prefix, "x-1");

    // Set in our own file: resolved next to it (and a missing file is named in the error).
    std::fs::write(
        &top,
        format!(
            "include = [{:?}]\n[plant]\nvehicle = \"my-vehicle.toml\"\n",
            sim.display()
        ),
    )
    .unwrap();
    let err = SimConfig::load(&top).unwrap_err().to_string();
    assert!(err.contains("my-vehicle.toml"), "{err}");
    assert!(err.contains(&dir.0.display().to_string()), "{err}");
    std::fs::copy(
        configs_dir().join("vehicle.toml"),
        dir.0.join("my-vehicle.toml"),
    )
    .unwrap();
    let cfg = SimConfig::load(&top).unwrap();
    assert_eq!(cfg.vehicle_path, dir.0.join("my-vehicle.toml"));

    // An absolute path is taken as is.
    let abs = configs_dir().join("vehicle.toml");
    std::fs::write(
        &top,
        format!(
            "include = [{:?}]\n[plant]\nvehicle = {:?}\n",
            sim.display(),
            abs.display()
        ),
    )
    .unwrap();
    assert_eq!(SimConfig::load(&top).unwrap().vehicle_path, abs);
}

#[test]
fn bad_plant_values_name_key_value_and_range() {
    let dir = TempDir::new("bad");
    let sim = configs_dir().join("sim.toml");
    let top = dir.0.join("test.toml");
    let cases = [
        (
            "step_s = 0.5",
            "plant.step_s = 0.5 is out of range: allowed [0.0001, 0.01]",
        ),
        ("step_s = nan", "plant.step_s = NaN"),
        ("counter_write_hz = 5000.0", "plant.counter_write_hz = 5000"),
        (
            "battery_v = -1.0",
            "plant.battery_v = -1 is out of range: allowed [6, 30] V",
        ),
        (
            "driver_temperature_c = 500.0",
            "plant.driver_temperature_c = 500",
        ),
        ("truth_rate_hz = 0.0", "plant.truth_rate_hz = 0"),
        ("bogus = 1", "unknown field `bogus`"),
        ("step_s = \"fast\"", "invalid type"),
        ("[plant.imu]\nrate_hz = 0.5", "plant.imu.rate_hz = 0.5"),
        (
            "[plant.imu]\nheading_noise_deg = -1.0",
            "plant.imu.heading_noise_deg = -1",
        ),
        ("imu_output = \"serial\"", "unknown variant `serial`"),
        (
            "[plant.position_fix]\nsigma_m = 0.0",
            "plant.position_fix.sigma_m = 0",
        ),
        (
            "[plant.position_fix]\nlatency_s = 20.0",
            "plant.position_fix.latency_s = 20",
        ),
        (
            "[plant.position_fix]\nrate_hz = 1.0",
            "unknown field `rate_hz`",
        ),
        (
            "imu_output = \"nmea\"\n[ahrs]\ndevice_path = \"/tmp/scomber-sim/ttySABER\"",
            "ahrs.device_path = \"/tmp/scomber-sim/ttySABER\" is not allowed with plant.imu_output = \"nmea\"",
        ),
        ("fix_output = \"serial\"", "unknown variant `serial`"),
        (
            "fix_output = \"nmea\"\n[gnss]\ndevice_path = \"/tmp/scomber-sim/ttyAHRS\"",
            "gnss.device_path = \"/tmp/scomber-sim/ttyAHRS\" is not allowed with plant.fix_output = \"nmea\": it is ahrs.device_path",
        ),
        (
            // sigma 0.1 m at uere 0.7 m: HDOP 0.20, which no receiver reports.
            "fix_output = \"nmea\"\n[plant.position_fix]\nsigma_m = 0.1",
            "plant.position_fix.sigma_m = 0.1 is out of range with plant.fix_output = \"nmea\": its HDOP at gnss.uere_m = 0.7 would be 0.20",
        ),
    ];
    for (line, needle) in cases {
        std::fs::write(
            &top,
            format!("include = [{:?}]\n[plant]\n{line}\n", sim.display()),
        )
        .unwrap();
        let err = SimConfig::load(&top).unwrap_err().to_string();
        assert!(
            err.contains(needle),
            "{line:?}: {err:?} should contain {needle:?}"
        );
        assert!(err.contains("test.toml"), "{err:?} names the file");
    }
    // A daemon config without [plant] is refused with a pointer to sim.toml.
    std::fs::write(
        &top,
        format!(
            "include = [{:?}]\n",
            configs_dir().join("onboard.toml").display()
        ),
    )
    .unwrap();
    let err = SimConfig::load(&top).unwrap_err().to_string();
    assert!(err.contains("no [plant] table"), "{err}");
}

#[test]
fn defining_file_follows_include_precedence() {
    let dir = TempDir::new("prec");
    std::fs::write(dir.0.join("a.toml"), "[plant]\nvehicle = \"a\"\n").unwrap();
    std::fs::write(dir.0.join("b.toml"), "[plant]\nvehicle = \"b\"\n").unwrap();
    std::fs::write(dir.0.join("c.toml"), "[bus]\nprefix = \"c\"\n").unwrap();
    std::fs::write(
        dir.0.join("top.toml"),
        "include = [\"a.toml\", \"b.toml\", \"c.toml\"]\n",
    )
    .unwrap();
    let key = ["plant", "vehicle"];
    assert_eq!(
        defining_file(&dir.0.join("top.toml"), &key, 0).unwrap(),
        Some(dir.0.join("b.toml")),
        "the later include wins, as in the daemon's merge"
    );
    assert_eq!(defining_file(&dir.0.join("c.toml"), &key, 0).unwrap(), None);
    std::fs::write(dir.0.join("loop.toml"), "include = [\"loop.toml\"]\n").unwrap();
    let err = defining_file(&dir.0.join("loop.toml"), &key, 0).unwrap_err();
    assert!(err.contains("deeper"), "{err}");
}

#[test]
fn the_daemon_and_the_vehicle_agree_on_encoders_gears_and_body_length() {
    let vehicle = VehicleParams::load(configs_dir().join("vehicle.toml")).unwrap();
    for name in ["sim.toml", "onboard.toml"] {
        let daemon = DaemonConfig::load(&configs_dir().join(name)).unwrap();
        let mismatches = cross_file_mismatches(&daemon.ngc, &vehicle);
        assert!(mismatches.is_empty(), "{name}: {mismatches:?}");
    }
}

#[test]
fn a_disagreement_names_both_keys_and_values() {
    let mut vehicle = VehicleParams::load(configs_dir().join("vehicle.toml")).unwrap();
    let daemon = DaemonConfig::load(&configs_dir().join("sim.toml")).unwrap();
    vehicle.tail_motor.gear_ratio += 1.0;
    vehicle.fin_motor.counts_per_rev *= 2;
    vehicle.body.body_length_m = 1.0;
    let mismatches = cross_file_mismatches(&daemon.ngc, &vehicle);
    assert_eq!(mismatches.len(), 3, "{mismatches:?}");
    let all = mismatches.join("\n");
    for needle in [
        "ngc.encoders.tail.gear_ratio = 19 but tail_motor.gear_ratio = 20",
        "ngc.encoders.fin.counts_per_rev = 64 but fin_motor.counts_per_rev = 128",
        "BODY_LENGTH_M = 0.8 m but body.body_length_m = 1 m",
    ] {
        assert!(all.contains(needle), "{all}");
    }
}
