//! Shared set-up of the root package's closed-loop suites.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use scomber_daemon::ngc::CoreInput;
use scomber_plant::lockstep::{LockstepSetup, Sensed};
use scomber_plant::sim_config::SimConfig;

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The simulation configuration the README's commands use.
pub fn sim_config() -> SimConfig {
    SimConfig::load(&repo().join("configs/sim.toml")).unwrap_or_else(|e| panic!("{e}"))
}

pub fn setup() -> LockstepSetup {
    sim_config().lockstep_setup()
}

pub fn mission_path(name: &str) -> PathBuf {
    repo().join("configs/missions").join(name)
}

pub fn missions() -> Vec<PathBuf> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(repo().join("configs/missions"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    paths
}

pub fn name(p: &Path) -> String {
    p.file_name().unwrap().to_string_lossy().into_owned()
}

/// The inputs the lockstep's loop built on a step, rebuilt from what its sources handed it
/// (`Lockstep::step_with`) at `now_s`; the link's read-back is the configured battery and
/// temperature, the emulated driver's.
pub fn core_input(setup: &LockstepSetup, sensed: &Sensed, now_s: f64) -> CoreInput {
    CoreInput {
        now_s,
        imu: sensed.imu,
        position_fix: sensed.position_fix,
        fin_encoder: sensed.fin_encoder,
        tail_encoder: sensed.tail_encoder,
        link_up: true,
        battery_v: Some(setup.hardware.battery_v),
        driver_temperature_c: Some(setup.hardware.driver_temperature_c),
    }
}
