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

/// Fault set and reactions for these observations.
pub fn evaluate(
    cfg: &FailsafeConfig,
    battery: &mut BatteryMonitor,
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
    let battery_low = battery.update(cfg, obs.battery_v);
    f.set(Fault::BatteryLow, battery_low);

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
        }
    }

    #[test]
    fn faults_map_to_reactions() {
        let c = cfg();
        let mut b = BatteryMonitor::default();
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
        let mut b = BatteryMonitor::default();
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
