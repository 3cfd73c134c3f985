//! The one emulated hardware behind every harness: the Sabertooth 2x32
//! ([`EmulatedDriver`]), both gearmotors with their encoders (in the physics [`Vehicle`]) and
//! the IMU ([`Imu`]) and the position-fix source ([`FixSource`]), with the driver's read-back taken from the configuration. `scomber-plant
//! hil` ([`crate::hil::core`]) runs it in real time behind a pty, counter files and the bus;
//! the lockstep ([`crate::lockstep`]) runs it in simulated time behind an in-memory wire. No
//! clock and no I/O: both hand it their time.
//!
//! Stepping ([`Emulator::advance`]): the driver's ramp and serial timeout advance to `now_s`,
//! its output duties at `now_s` are held over the next `dt_s` (zero-order hold, as a motor sees
//! a PWM duty), the physics integrates that interval, and the read-back is refreshed.
//!
//! Read-back, one convention: the battery voltage and the driver temperature are the
//! configured `[plant]` values (`battery_v`, `driver_temperature_c`); the motor currents are
//! the simulated ones as magnitudes (the 2x32 reports the magnitude of the motor current).

use scomber_daemon::sabertooth::{Channel, DriverConfig, EmulatedDriver};

use crate::physics::fix_source::{EmulatedFix, FixModel, FixSource};
use crate::physics::imu::{Imu, ImuModel, ImuReading};
use crate::physics::params::VehicleParams;
use crate::physics::vehicle::{PlantError, PlantInput, PlantState, Vehicle};

/// The emulated hardware's wiring and read-back (from `[link]`, `[motors]` and `[plant]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HardwareConfig {
    /// The driver's DIP switches and power-up ramp.
    pub driver: DriverConfig,
    /// Driver channel of the fin motor.
    pub fin_channel: Channel,
    /// Driver channel of the tail motor.
    pub tail_channel: Channel,
    /// Pack voltage the driver reports, V.
    pub battery_v: f64,
    /// Temperature the driver reports on both channels, degrees C.
    pub driver_temperature_c: f64,
    /// The IMU's error model and rate.
    pub imu: ImuModel,
    /// The position-fix source's error model and schedule (disabled: no fixes).
    pub position_fix: FixModel,
}

/// Why the emulated hardware could not be built.
#[derive(Debug, thiserror::Error)]
pub enum EmulatorError {
    #[error("plant: {0}")]
    Plant(#[from] PlantError),
    #[error("imu: {0}")]
    Imu(String),
    #[error("position fixes: {0}")]
    PositionFix(String),
}

/// The vehicle behind its emulated hardware.
pub struct Emulator {
    vehicle: Vehicle,
    driver: EmulatedDriver,
    imu: Imu,
    fixes: FixSource,
    hw: HardwareConfig,
    accepted_seen: u64,
    last_frame_s: Option<f64>,
}

impl Emulator {
    /// The vehicle at rest at the origin, heading 0, fins parked, driver powered up.
    /// `step_s` overrides the physics' own integration step when given.
    pub fn new(
        vehicle: &VehicleParams,
        step_s: Option<f64>,
        hw: HardwareConfig,
    ) -> Result<Emulator, EmulatorError> {
        hw.imu.validate().map_err(EmulatorError::Imu)?;
        hw.position_fix
            .validate()
            .map_err(EmulatorError::PositionFix)?;
        let mut vehicle = Vehicle::new(vehicle)?;
        if let Some(step_s) = step_s {
            vehicle.set_step_size_s(step_s);
        }
        let mut emulator = Emulator {
            vehicle,
            driver: EmulatedDriver::new(hw.driver),
            imu: Imu::new(hw.imu),
            fixes: FixSource::new(hw.position_fix),
            hw,
            accepted_seen: 0,
            last_frame_s: None,
        };
        emulator.update_read_back();
        Ok(emulator)
    }

    /// Bytes the host wrote, arriving at the driver at `now_s`; its answers are appended to
    /// `replies`.
    pub fn receive(&mut self, bytes: &[u8], now_s: f64, replies: &mut Vec<u8>) {
        self.driver.receive_into(bytes, now_s, replies);
        let accepted = self.driver.stats().accepted;
        if accepted != self.accepted_seen {
            self.accepted_seen = accepted;
            self.last_frame_s = Some(now_s);
        }
    }

    /// Advances the driver to `now_s` and the physics by `dt_s` with the driver's duties at
    /// `now_s`; returns those duties.
    pub fn advance(&mut self, now_s: f64, dt_s: f64) -> PlantInput {
        self.driver.tick(now_s);
        let input = PlantInput {
            fin_duty: self.driver.duty(self.hw.fin_channel, now_s),
            tail_duty: self.driver.duty(self.hw.tail_channel, now_s),
        };
        self.vehicle.step(&input, dt_s);
        self.update_read_back();
        input
    }

    /// An IMU reading if one is due at `now_s`, from the true heading and yaw rate.
    pub fn sample_imu(&mut self, now_s: f64) -> Option<ImuReading> {
        let s = self.vehicle.state();
        self.imu.sample(now_s, s.heading_rad, s.yaw_rate_rad_s)
    }

    /// The position fix delivered at `now_s`, if any, measuring the true centre of mass.
    pub fn sample_position_fix(&mut self, now_s: f64) -> Option<EmulatedFix> {
        let s = self.vehicle.state();
        self.fixes.poll(now_s, s.com_x_m, s.com_y_m)
    }

    /// The encoder counters (fin, tail) now.
    pub fn encoder_counts(&self) -> (i64, i64) {
        let s = self.vehicle.state();
        (s.fin_encoder_count, s.tail_encoder_count)
    }

    fn update_read_back(&mut self) {
        let s = self.vehicle.state();
        let mut current_a = [0.0; 2];
        for (channel, amps) in [
            (self.hw.fin_channel, s.fin_motor_current_a),
            (self.hw.tail_channel, s.tail_motor_current_a),
        ] {
            if let Some(i) = channel.index() {
                current_a[i] = amps.abs();
            }
        }
        let t = self.hw.driver_temperature_c;
        self.driver
            .set_telemetry(self.hw.battery_v, current_a, [t, t]);
    }

    /// Changes the read-back temperature (a hot driver, for fault tests), degrees C.
    pub fn set_driver_temperature_c(&mut self, temperature_c: f64) {
        self.hw.driver_temperature_c = temperature_c;
        self.update_read_back();
    }

    /// Changes the read-back pack voltage (a flat battery, for fault tests), V.
    pub fn set_battery_v(&mut self, battery_v: f64) {
        self.hw.battery_v = battery_v;
        self.update_read_back();
    }

    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    pub fn vehicle_mut(&mut self) -> &mut Vehicle {
        &mut self.vehicle
    }

    pub fn plant(&self) -> &PlantState {
        self.vehicle.state()
    }

    pub fn driver(&self) -> &EmulatedDriver {
        &self.driver
    }

    pub fn hardware(&self) -> &HardwareConfig {
        &self.hw
    }

    /// When the driver last accepted a frame, s (`None` before the first).
    pub fn last_frame_s(&self) -> Option<f64> {
        self.last_frame_s
    }
}
