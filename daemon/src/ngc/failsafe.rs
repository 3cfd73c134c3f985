//! Failsafe evaluation: which faults are active this step and what they make the core do.
//!
//! Each fault is a [`Fault`] bit; its reaction comes from `[failsafe]` in config:
//! - IMU stale or invalid: in the heading modes (HeadingHold, Mission) the configured
//!   reaction (`failsafe`: enter mode Failsafe, fins parked, tail stopped).
//! - Encoder frozen while driven, or unreadable: that motor is stopped (duty 0), and with
//!   `failsafe` the mode goes to Failsafe too. Frozen is latched until a mode command.
//! - Serial link down: flagged (the shell retries); speed loops are reset so they do not wind
//!   up against a motor that is not being driven; `failsafe` enters mode Failsafe.
//! - Battery below `battery_low_v` (clears above it plus the hysteresis): the configured action.
//! - Loop overrun (a step longer than `rates.max_step_s`; held for `loop_overrun_hold_s`): the
//!   core restarts its speed loops from the measured speeds; `failsafe` enters mode Failsafe.
//! - Driver over temperature (hottest channel above `driver_temperature_max_c`, clears below it
//!   minus the hysteresis): the configured action.

use super::config::{EncoderReaction, FailsafeConfig, Reaction};
use crate::vocabulary::{Fault, FaultSet};

/// Conditions observed this step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Observations {
    pub imu_stale: bool,
    pub imu_invalid: bool,
    pub link_down: bool,
    pub fin_frozen: bool,
    pub tail_frozen: bool,
    pub fin_read_error: bool,
    pub tail_read_error: bool,
    pub battery_v: Option<f64>,
    /// A step overran (or the fault is still held).
    pub loop_overrun: bool,
    /// Hottest driver channel read back, degrees C.
    pub driver_temperature_c: Option<f64>,
}

/// What the active faults require.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Reactions {
    /// Enter mode Failsafe (if in a moving mode).
    pub enter_failsafe: bool,
    /// Enter Failsafe only from the heading modes (IMU faults).
    pub enter_failsafe_heading_modes: bool,
    pub stop_fin: bool,
    pub stop_tail: bool,
}

/// Battery-low state with hysteresis.
#[derive(Debug, Clone, Copy, Default)]
pub struct BatteryMonitor {
    low: bool,
}

impl BatteryMonitor {
    /// Update with a reading; a missing or non-finite reading keeps the previous state.
    pub fn update(&mut self, cfg: &FailsafeConfig, battery_v: Option<f64>) -> bool {
        if let Some(v) = battery_v.filter(|v| v.is_finite()) {
            if v < cfg.battery_low_v {
                self.low = true;
            } else if v > cfg.battery_low_v + cfg.battery_hysteresis_v {
                self.low = false;
            }
        }
        self.low
    }
}

/// Driver over-temperature state with hysteresis.
#[derive(Debug, Clone, Copy, Default)]
pub struct TemperatureMonitor {
    hot: bool,
}

impl TemperatureMonitor {
    /// Update with a reading; a missing or non-finite reading keeps the previous state.
    pub fn update(&mut self, cfg: &FailsafeConfig, temperature_c: Option<f64>) -> bool {
        if let Some(t) = temperature_c.filter(|t| t.is_finite()) {
            if t > cfg.driver_temperature_max_c {
                self.hot = true;
            } else if t < cfg.driver_temperature_max_c - cfg.driver_temperature_hysteresis_c {
                self.hot = false;
            }
        }
        self.hot
    }
}

/// The monitors with state (hysteresis).
#[derive(Debug, Clone, Copy, Default)]
pub struct Monitors {
    pub battery: BatteryMonitor,
    pub temperature: TemperatureMonitor,
}

/// Fault set and reactions for these observations.
pub fn evaluate(
    cfg: &FailsafeConfig,
    monitors: &mut Monitors,
    obs: &Observations,
) -> (FaultSet, Reactions) {
    let mut f = FaultSet::EMPTY;
    f.set(Fault::ImuStale, obs.imu_stale);
    f.set(Fault::ImuInvalid, obs.imu_invalid);
    f.set(Fault::LinkDown, obs.link_down);
    f.set(Fault::FinEncoderFrozen, obs.fin_frozen);
    f.set(Fault::TailEncoderFrozen, obs.tail_frozen);
    f.set(Fault::FinEncoderRead, obs.fin_read_error);
    f.set(Fault::TailEncoderRead, obs.tail_read_error);
    let battery_low = monitors.battery.update(cfg, obs.battery_v);
    f.set(Fault::BatteryLow, battery_low);
    f.set(Fault::LoopOverrun, obs.loop_overrun);
    let hot = monitors.temperature.update(cfg, obs.driver_temperature_c);
    f.set(Fault::DriverOverTemperature, hot);

    let fin_bad = obs.fin_frozen || obs.fin_read_error;
    let tail_bad = obs.tail_frozen || obs.tail_read_error;
    let mut r = Reactions {
        stop_fin: fin_bad,
        stop_tail: tail_bad,
        ..Reactions::default()
    };
    if cfg.imu == Reaction::Failsafe && (obs.imu_stale || obs.imu_invalid) {
        r.enter_failsafe_heading_modes = true;
    }
    if cfg.encoder == EncoderReaction::Failsafe && (fin_bad || tail_bad) {
        r.enter_failsafe = true;
    }
    if cfg.link_down == Reaction::Failsafe && obs.link_down {
        r.enter_failsafe = true;
    }
    if cfg.battery_low == Reaction::Failsafe && battery_low {
        r.enter_failsafe = true;
    }
    if cfg.loop_overrun == Reaction::Failsafe && obs.loop_overrun {
        r.enter_failsafe = true;
    }
    if cfg.driver_over_temperature == Reaction::Failsafe && hot {
        r.enter_failsafe = true;
    }
    (f, r)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> FailsafeConfig {
        FailsafeConfig {
            imu: Reaction::Failsafe,
            encoder: EncoderReaction::StopMotor,
            link_down: Reaction::Warn,
            battery_low_v: 10.5,
            battery_hysteresis_v: 0.3,
            battery_low: Reaction::Failsafe,
            loop_overrun: Reaction::Warn,
            loop_overrun_hold_s: 1.0,
            driver_temperature_max_c: 85.0,
            driver_temperature_hysteresis_c: 5.0,
            driver_over_temperature: Reaction::Failsafe,
        }
    }

    #[test]
    fn faults_map_to_reactions() {
        let c = cfg();
        let mut b = Monitors::default();
        let (f, r) = evaluate(
            &c,
            &mut b,
            &Observations {
                imu_stale: true,
                ..Default::default()
            },
        );
        assert!(f.contains(Fault::ImuStale));
        assert!(r.enter_failsafe_heading_modes && !r.enter_failsafe);
        let (f, r) = evaluate(
            &c,
            &mut b,
            &Observations {
                fin_frozen: true,
                ..Default::default()
            },
        );
        assert!(f.contains(Fault::FinEncoderFrozen));
        assert!(r.stop_fin && !r.stop_tail && !r.enter_failsafe);
        let (f, r) = evaluate(
            &c,
            &mut b,
            &Observations {
                link_down: true,
                ..Default::default()
            },
        );
        assert!(f.contains(Fault::LinkDown) && !r.enter_failsafe);
    }

    #[test]
    fn battery_low_with_hysteresis() {
        let c = cfg();
        let mut b = Monitors::default();
        let obs = |v| Observations {
            battery_v: Some(v),
            ..Default::default()
        };
        assert!(
            !evaluate(&c, &mut b, &obs(11.0))
                .0
                .contains(Fault::BatteryLow)
        );
        let (f, r) = evaluate(&c, &mut b, &obs(10.4));
        assert!(f.contains(Fault::BatteryLow) && r.enter_failsafe);
        assert!(
            evaluate(&c, &mut b, &obs(10.7))
                .0
                .contains(Fault::BatteryLow)
        );
        assert!(
            evaluate(&c, &mut b, &Observations::default())
                .0
                .contains(Fault::BatteryLow)
        );
        assert!(
            !evaluate(&c, &mut b, &obs(10.9))
                .0
                .contains(Fault::BatteryLow)
        );
    }
}

#[cfg(test)]
mod new_fault_tests {
    use super::*;
    use crate::ngc::config::EncoderReaction;

    fn cfg(overrun: Reaction) -> FailsafeConfig {
        FailsafeConfig {
            imu: Reaction::Failsafe,
            encoder: EncoderReaction::StopMotor,
            link_down: Reaction::Warn,
            battery_low_v: 10.5,
            battery_hysteresis_v: 0.3,
            battery_low: Reaction::Failsafe,
            loop_overrun: overrun,
            loop_overrun_hold_s: 1.0,
            driver_temperature_max_c: 85.0,
            driver_temperature_hysteresis_c: 5.0,
            driver_over_temperature: Reaction::Failsafe,
        }
    }

    #[test]
    fn loop_overrun_is_a_fault_with_its_configured_reaction() {
        let mut m = Monitors::default();
        let obs = Observations {
            loop_overrun: true,
            ..Default::default()
        };
        let (f, r) = evaluate(&cfg(Reaction::Warn), &mut m, &obs);
        assert!(f.contains(Fault::LoopOverrun) && !r.enter_failsafe);
        let (f, r) = evaluate(&cfg(Reaction::Failsafe), &mut m, &obs);
        assert!(f.contains(Fault::LoopOverrun) && r.enter_failsafe);
        let (f, _) = evaluate(&cfg(Reaction::Failsafe), &mut m, &Observations::default());
        assert!(!f.contains(Fault::LoopOverrun));
    }

    #[test]
    fn driver_over_temperature_with_hysteresis() {
        let c = cfg(Reaction::Warn);
        let mut m = Monitors::default();
        let obs = |t| Observations {
            driver_temperature_c: Some(t),
            ..Default::default()
        };
        let hot = |m: &mut Monitors, t| {
            evaluate(&c, m, &obs(t))
                .0
                .contains(Fault::DriverOverTemperature)
        };
        assert!(!hot(&mut m, 30.0));
        let (f, r) = evaluate(&c, &mut m, &obs(124.0));
        assert!(f.contains(Fault::DriverOverTemperature) && r.enter_failsafe);
        assert!(hot(&mut m, 82.0), "clears only below max - hysteresis");
        assert!(
            evaluate(&c, &mut m, &Observations::default())
                .0
                .contains(Fault::DriverOverTemperature),
            "no reading keeps the state"
        );
        assert!(!hot(&mut m, 79.0));
    }
}
