//! The PLANT-A sections of the real `configs/vehicle.toml`: they parse, validate, build, and
//! the derived motor figures match what the file's comments claim; bad values are reported.

use serde::de::DeserializeOwned;

use crate::physics::fin::FinParams;
use crate::physics::fin_drive::FinDrive;
use crate::physics::mechanism::MechanismParams;
use crate::physics::motor::{Gearmotor, GearmotorParams};
use crate::physics::params::WaterParams;

fn vehicle_toml() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/vehicle.toml");
    std::fs::read_to_string(path).expect("configs/vehicle.toml is readable")
}

fn section<T: DeserializeOwned>(text: &str, name: &str) -> Result<T, String> {
    let table: toml::Table = toml::from_str(text).map_err(|e| e.to_string())?;
    let value = table
        .get(name)
        .cloned()
        .ok_or_else(|| format!("missing [{name}]"))?;
    value
        .try_into()
        .map_err(|e: toml::de::Error| format!("[{name}]: {e}"))
}

fn build(text: &str) -> Result<(FinDrive, Gearmotor), String> {
    let water: WaterParams = section(text, "water")?;
    let mech: MechanismParams = section(text, "mechanism")?;
    let fin: FinParams = section(text, "fin")?;
    let fin_motor: GearmotorParams = section(text, "fin_motor")?;
    let tail_motor: GearmotorParams = section(text, "tail_motor")?;
    let drive = FinDrive::new(&mech, &fin, &fin_motor, &water).map_err(|e| e.to_string())?;
    let tail = Gearmotor::new(&tail_motor, "tail_motor").map_err(|e| e.to_string())?;
    Ok((drive, tail))
}

#[test]
fn vehicle_toml_sections_build_and_motor_figures_match_the_comments() {
    let (drive, tail) = build(&vehicle_toml()).expect("vehicle.toml builds");
    let close = |got: f64, want: f64| (got - want).abs() < 0.01 * want;
    let fm = &drive.motor;
    assert!(
        close(fm.stall_torque_nm(), 1.37),
        "fin stall {}",
        fm.stall_torque_nm()
    );
    assert!(
        close(fm.no_load_speed_rad_s(), 34.2),
        "fin no-load {}",
        fm.no_load_speed_rad_s()
    );
    assert!(
        close(tail.stall_torque_nm(), 0.93),
        "tail stall {}",
        tail.stall_torque_nm()
    );
    assert!(
        close(tail.no_load_speed_rad_s(), 53.6),
        "tail no-load {}",
        tail.no_load_speed_rad_s()
    );
    assert_eq!(fm.counts_per_output_rev(), 64.0 * 30.0);
}

#[test]
fn a_bad_value_names_key_value_and_allowed_range() {
    let text = vehicle_toml().replace("span_m = 0.090", "span_m = -0.09");
    let e = build(&text).unwrap_err();
    assert!(
        e.contains("fin.span_m = -0.09") && e.contains("(0, 0.5] m"),
        "{e}"
    );
    let text = vehicle_toml().replace("density_kg_m3 = 998.0", "density_kg_m3 = 1.0");
    let e = build(&text).unwrap_err();
    assert!(
        e.contains("water.density_kg_m3 = 1") && e.contains("[950, 1050]"),
        "{e}"
    );
    let text = vehicle_toml().replacen("gear_ratio = 30.0", "gear_ratio = 0.5", 1);
    let e = build(&text).unwrap_err();
    assert!(
        e.contains("fin_motor.gear_ratio = 0.5") && e.contains("[1, 10000]"),
        "{e}"
    );
}

#[test]
fn unknown_keys_and_wrong_types_are_rejected() {
    let text = vehicle_toml().replace("[fin]\n", "[fin]\nspam_m = 1.0\n");
    let e = build(&text).unwrap_err();
    assert!(e.contains("spam_m"), "{e}");
    let text = vehicle_toml().replace("geneva_slots = 4", "geneva_slots = \"four\"");
    let e = build(&text).unwrap_err();
    assert!(e.contains("[mechanism]"), "{e}");
}
