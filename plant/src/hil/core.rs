//! The HIL functional core: the one emulated hardware ([`Emulator`]: vehicle, Sabertooth 2x32,
//! IMU, read-back) stepped with the plant clock `now_s` (seconds since the plant started), plus
//! what the real-time shell emits when. No clocks and no I/O: the shell ([`super::run`]) reads
//! the pty, calls [`HilCore::receive`] and [`HilCore::tick`], and writes what they return to the
//! pty, the counter files and the bus.
//!
//! Time: the physics follows `now_s`. A tick integrates the interval since the previous tick
//! with the driver's output duty at `now_s`, held over the interval ([`Emulator::advance`]).
//! An interval longer than [`MAX_CATCH_UP_S`] (the process was
//! stopped or starved) is not integrated in one burst: the surplus is dropped — the vehicle
//! freezes for that long — and reported in [`TickOutput::dropped_s`] so the shell logs it.

use scomber_daemon::sabertooth::EmulatedDriver;

use super::truth::PlantTruth;
use crate::emulator::{Emulator, EmulatorError};
use crate::physics::fix_source::EmulatedFix;
use crate::physics::imu::{ImuReading, wrap_pi};
use crate::physics::vehicle::{PlantInput, Vehicle};
use crate::sim_config::SimConfig;

/// Longest interval one tick integrates, s; beyond it the surplus time is dropped.
pub const MAX_CATCH_UP_S: f64 = 0.05;

/// A periodic schedule on the plant clock (no bursts after a stall).
#[derive(Debug, Clone, Copy)]
struct Every {
    period_s: f64,
    next_s: f64,
}

impl Every {
    fn new(rate_hz: f64) -> Every {
        Every {
            period_s: 1.0 / rate_hz,
            next_s: 0.0,
        }
    }

    fn due(&mut self, now_s: f64) -> bool {
        if now_s + 1e-12 < self.next_s {
            return false;
        }
        self.next_s += self.period_s;
        if self.next_s <= now_s {
            self.next_s = now_s + self.period_s;
        }
        true
    }
}

/// What one tick produced for the shell to emit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TickOutput {
    /// An IMU reading due now (heading wrapped to (-π, π]).
    pub imu: Option<ImuReading>,
    /// A position fix delivered now (`[plant.position_fix]`, when enabled).
    pub position_fix: Option<EmulatedFix>,
    /// Encoder counts (fin, tail) to write to the counter files now.
    pub counters: Option<(i64, i64)>,
    /// Ground truth to publish now (stamp and sequence left for the shell).
    pub truth: Option<PlantTruth>,
    /// Plant time dropped in this tick because it was too far behind, s (0 normally).
    pub dropped_s: f64,
    /// Duties the driver applied over this tick.
    pub input: PlantInput,
}

/// The plant behind its emulated hardware, with the shell's schedules.
pub struct HilCore {
    emulator: Emulator,
    counters: Every,
    truth: Every,
    last_now_s: f64,
    dropped_total_s: f64,
}

impl HilCore {
    /// Builds the plant at rest at the origin, heading 0, fins parked, driver powered up.
    pub fn new(cfg: &SimConfig) -> Result<HilCore, EmulatorError> {
        let step_s = cfg.plant.step_s.min(cfg.vehicle.sim.step_s);
        Ok(HilCore {
            emulator: Emulator::new(&cfg.vehicle, Some(step_s), cfg.hardware())?,
            counters: Every::new(cfg.plant.counter_write_hz),
            truth: Every::new(cfg.plant.truth_rate_hz),
            last_now_s: 0.0,
            dropped_total_s: 0.0,
        })
    }

    /// Bytes the daemon wrote, arriving at `now_s`; the driver's answers are appended to
    /// `replies`.
    pub fn receive(&mut self, bytes: &[u8], now_s: f64, replies: &mut Vec<u8>) {
        self.emulator.receive(bytes, now_s, replies);
    }

    /// Advances the driver and the physics to `now_s` (a non-increasing or non-finite
    /// `now_s` advances nothing) and says what is due.
    pub fn tick(&mut self, now_s: f64) -> TickOutput {
        let mut out = TickOutput::default();
        if !now_s.is_finite() || now_s <= self.last_now_s {
            return out;
        }
        let mut dt_s = now_s - self.last_now_s;
        if dt_s > MAX_CATCH_UP_S {
            out.dropped_s = dt_s - MAX_CATCH_UP_S;
            self.dropped_total_s += out.dropped_s;
            dt_s = MAX_CATCH_UP_S;
        }
        self.last_now_s = now_s;
        let input = self.emulator.advance(now_s, dt_s);
        out.input = input;

        out.imu = self.emulator.sample_imu(now_s);
        out.position_fix = self.emulator.sample_position_fix(now_s);
        if self.counters.due(now_s) {
            out.counters = Some(self.emulator.encoder_counts());
        }
        if self.truth.due(now_s) {
            out.truth = Some(self.truth_now(now_s, &input));
        }
        out
    }

    fn truth_now(&self, now_s: f64, input: &PlantInput) -> PlantTruth {
        let s = self.emulator.plant();
        let driver = self.emulator.driver();
        let stats = driver.stats();
        PlantTruth {
            driver_frames_accepted: stats.accepted,
            driver_serial_timeouts: stats.serial_timeouts,
            sim_time_s: s.time_s,
            x_m: s.x_m,
            y_m: s.y_m,
            heading_rad: wrap_pi(s.heading_rad),
            heading_unwrapped_rad: s.heading_rad,
            yaw_rate_rad_s: s.yaw_rate_rad_s,
            surge_m_s: s.surge_m_s,
            fin_duty: input.fin_duty,
            tail_duty: input.tail_duty,
            fin_crank_rate_rad_s: s.fin_crank_rate_rad_s,
            tail_crank_rate_rad_s: s.tail_crank_rate_rad_s,
            since_last_frame_s: self.emulator.last_frame_s().map_or(f64::NAN, |t| now_s - t),
            driver_timed_out: u32::from(driver.is_timed_out()),
            ..PlantTruth::default()
        }
    }

    /// The vehicle (state, parameters).
    pub fn vehicle(&self) -> &Vehicle {
        self.emulator.vehicle()
    }

    /// The emulated driver (statistics, timeout state).
    pub fn driver(&self) -> &EmulatedDriver {
        self.emulator.driver()
    }

    /// Plant time dropped so far because the loop fell behind, s.
    pub fn dropped_total_s(&self) -> f64 {
        self.dropped_total_s
    }
}

#[cfg(test)]
#[path = "core_tests.rs"]
mod tests;
