//! The README's configuration reference is generated from the parameter tables (the same
//! tables validation checks against), and the tables list exactly the keys the shipped
//! configuration files set.
//!
//! After changing a table, write the README's reference with
//! `SCOMBER_WRITE_README=1 cargo test --test config_reference`.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

mod common;

use std::collections::BTreeSet;

use scomber_daemon::ahrs::config::PARAMS as AHRS;
use scomber_daemon::gnss::config::PARAMS as GNSS;
use scomber_daemon::ngc::config_validate::PARAMS as NGC;
use scomber_daemon::params::{MARKDOWN_HEADER, Param, markdown_rows};
use scomber_daemon::sabertooth::link::config::PARAMS as LINK;
use scomber_daemon::service::config::{BUS_PARAMS, ENCODER_FILES_PARAMS, MOTORS_PARAMS};
use scomber_daemon::service::realtime::PARAMS as REALTIME;
use scomber_daemon::service::wake::PARAMS as LOOP;
use scomber_plant::physics::fix_source::FIX_PARAMS as PLANT_FIX;
use scomber_plant::physics::imu::IMU_PARAMS as PLANT_IMU;
use scomber_plant::sim_config::PARAMS as PLANT;

const START: &str = "<!-- config-reference:start -->";
const END: &str = "<!-- config-reference:end -->";

/// Keys the schema accepts that the shipped files leave at their default.
const OPTIONAL: &[&str] = &["plant.truth_rate_hz"];

/// The reference, between the markers: one table per file group.
fn reference() -> String {
    let daemon = [
        markdown_rows("bus.", BUS_PARAMS),
        markdown_rows("motors.", MOTORS_PARAMS),
        markdown_rows("encoder_files.", ENCODER_FILES_PARAMS),
        markdown_rows("realtime.", REALTIME),
        markdown_rows("loop.", LOOP),
        markdown_rows("link.", LINK),
    ]
    .concat();
    format!(
        "\n\n`configs/onboard.toml`, `configs/sim.toml` (scomberd)\n\n{MARKDOWN_HEADER}{daemon}\n\
         `[ahrs]` of `configs/onboard.toml`, `configs/sim.toml` (scomber-ahrs, the serial AHRS driver; validated by \
         `scomberd --check` too, otherwise ignored by scomberd)\n\n{MARKDOWN_HEADER}{}\n\
         `[gnss]` of `configs/onboard.toml` (scomber-gnss, the GNSS position-fix source; validated by \
         `scomberd --check` too, otherwise ignored by scomberd)\n\n{MARKDOWN_HEADER}{}\n\
         `[plant]` of `configs/sim.toml` (scomber-plant `hil`, `sim`, `step`; ignored by scomberd)\n\n\
         {MARKDOWN_HEADER}{}{}{}\n\
         `configs/ngc.toml` (the controller, `[ngc.*]`, included by both)\n\n{MARKDOWN_HEADER}{}",
        markdown_rows("ahrs.", AHRS),
        markdown_rows("gnss.", GNSS),
        markdown_rows("plant.", PLANT),
        markdown_rows("plant.imu.", PLANT_IMU),
        markdown_rows("plant.position_fix.", PLANT_FIX),
        markdown_rows("ngc.", NGC),
    )
}

fn keys<C>(prefix: &str, params: &[Param<C>], out: &mut BTreeSet<String>) {
    out.extend(params.iter().map(|p| format!("{prefix}{}", p.key)));
}

fn table_keys() -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    keys("bus.", BUS_PARAMS, &mut out);
    keys("motors.", MOTORS_PARAMS, &mut out);
    keys("encoder_files.", ENCODER_FILES_PARAMS, &mut out);
    keys("realtime.", REALTIME, &mut out);
    keys("loop.", LOOP, &mut out);
    keys("link.", LINK, &mut out);
    keys("ahrs.", AHRS, &mut out);
    keys("gnss.", GNSS, &mut out);
    keys("plant.", PLANT, &mut out);
    keys("plant.imu.", PLANT_IMU, &mut out);
    keys("plant.position_fix.", PLANT_FIX, &mut out);
    keys("ngc.", NGC, &mut out);
    out
}

fn leaf_keys(table: &toml::Table, prefix: &str, out: &mut BTreeSet<String>) {
    for (key, value) in table {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            toml::Value::Table(t) => leaf_keys(t, &path, out),
            _ if path == "include" => {}
            _ => {
                out.insert(path);
            }
        }
    }
}

#[test]
fn readme_reference_is_generated_from_the_parameter_tables() {
    let path = common::repo().join("README.md");
    let readme = std::fs::read_to_string(&path).unwrap();
    let start = readme.find(START).expect("reference start marker") + START.len();
    let end = readme.find(END).expect("reference end marker");
    let generated = reference();
    if readme[start..end] == generated {
        return;
    }
    if std::env::var_os("SCOMBER_WRITE_README").is_some() {
        let updated = format!("{}{generated}{}", &readme[..start], &readme[end..]);
        std::fs::write(&path, updated).unwrap();
        return;
    }
    panic!(
        "README.md's configuration reference differs from the parameter tables; write it with \
         `SCOMBER_WRITE_README=1 cargo test --test config_reference`. Generated:\n{generated}"
    );
}

#[test]
fn the_tables_list_exactly_the_keys_of_the_shipped_configs() {
    let mut shipped = BTreeSet::new();
    for file in ["ngc.toml", "sim.toml", "onboard.toml"] {
        let text = std::fs::read_to_string(common::repo().join("configs").join(file)).unwrap();
        leaf_keys(&toml::from_str(&text).unwrap(), "", &mut shipped);
    }
    let documented = table_keys();
    let undocumented: Vec<_> = shipped.difference(&documented).collect();
    assert!(
        undocumented.is_empty(),
        "keys in configs/ missing from the parameter tables: {undocumented:?}"
    );
    let unknown: Vec<_> = documented
        .iter()
        .filter(|k| !shipped.contains(*k) && !OPTIONAL.contains(&k.as_str()))
        .collect();
    assert!(
        unknown.is_empty(),
        "parameter tables list keys no config has: {unknown:?}"
    );
}

#[test]
fn optional_keys_are_accepted_by_the_schema() {
    let dir = std::env::temp_dir().join(format!("scomber-optional-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("sim.toml");
    let sim = common::repo().join("configs/sim.toml");
    std::fs::write(
        &path,
        format!(
            "include = [{:?}]\n[plant]\ntruth_rate_hz = 50.0\n",
            sim.display().to_string()
        ),
    )
    .unwrap();
    let cfg = scomber_plant::sim_config::SimConfig::load(&path);
    std::fs::remove_dir_all(&dir).unwrap();
    let cfg = cfg.unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(cfg.plant.truth_rate_hz, 50.0);
}
