//! What the plant's examples share: their numeric settings from the environment, and the
//! shipped simulation's lockstep set-up (`configs/sim.toml`, run from the repository root).

use scomber_plant::lockstep::LockstepSetup;
use scomber_plant::sim_config::SimConfig;

/// The number in environment variable `key`, or `default` when it is unset; an unreadable
/// value is an error naming the variable (not the default).
pub fn env_f64(key: &str, default: f64) -> Result<f64, String> {
    match std::env::var(key) {
        Err(std::env::VarError::NotPresent) => Ok(default),
        Err(e) => Err(format!("{key}: {e}")),
        Ok(v) => v
            .trim()
            .parse()
            .map_err(|e| format!("{key} = {v:?} is not a number: {e}")),
    }
}

/// The lockstep set-up of the shipped `configs/sim.toml`.
pub fn shipped_setup() -> Result<LockstepSetup, Box<dyn std::error::Error>> {
    Ok(SimConfig::load(std::path::Path::new("configs/sim.toml"))?.lockstep_setup())
}
