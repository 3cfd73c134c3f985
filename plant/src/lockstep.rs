//! The daemon's core stepped in lockstep with the plant, as fast as the CPU allows.
//!
//! One control period (1 / `ngc.rates.control_hz`): the simulated IMU samples the true heading
//! and yaw rate, the encoders give their counts, the [`Core`] steps, its duties are encoded as
//! Sabertooth 2x32 packet-serial frames and decoded by the [`EmulatedDriver`] (so quantisation,
//! ramping and the serial timeout act as on the vehicle), and the plant integrates the period
//! in its own fixed sub-steps with the driver's (ramping) duty re-read at each sub-step.
//! Everything is a plain value stepped by a simulated clock: a run is deterministic, bit for
//! bit, for a given configuration and seed.

use scomber_daemon::ngc::{
    Command, Core, CoreInput, CoreOutput, EncoderReading, ImuMeasurement, NgcConfig, Rejection,
};
use scomber_daemon::sabertooth::packet::{SetCommand, SetKind};
use scomber_daemon::sabertooth::scaling::duty_to_motor_value;
use scomber_daemon::sabertooth::types::{Address, Channel, Framing, Target};
use scomber_daemon::sabertooth::{DriverConfig, EmulatedDriver, Frame};

use crate::physics::imu::{Imu, ImuModel};
use crate::physics::params::VehicleParams;
use crate::physics::vehicle::{PlantError, PlantInput, PlantState, Vehicle};

/// Why a lockstep simulation could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum LockstepError {
    #[error("plant: {0}")]
    Plant(#[from] PlantError),
    #[error("control core: {0}")]
    Core(#[from] scomber_daemon::ngc::ConfigError),
    #[error("imu: {0}")]
    Imu(String),
}

/// What the lockstep needs: the plant's parameters, the core's configuration, the IMU's error
/// model and the driver's channel assignment.
#[derive(Debug, Clone)]
pub struct LockstepSetup {
    pub vehicle: VehicleParams,
    pub ngc: NgcConfig,
    pub imu: ImuModel,
    /// Sabertooth channel (1 or 2) of the fin motor; the tail is on the other.
    pub fin_channel: Channel,
    pub driver: DriverConfig,
}

/// The coupled core + driver + plant.
pub struct Lockstep {
    vehicle: Vehicle,
    core: Core,
    imu: Imu,
    driver: EmulatedDriver,
    fin_channel: Channel,
    tail_channel: Channel,
    address: Address,
    frame_bytes: Vec<u8>,
    replies: Vec<u8>,
    control_dt_s: f64,
    substeps: usize,
    time_s: f64,
    last_imu: Option<ImuMeasurement>,
    last_output: CoreOutput,
}

impl Lockstep {
    pub fn new(setup: &LockstepSetup) -> Result<Lockstep, LockstepError> {
        setup.imu.validate().map_err(LockstepError::Imu)?;
        let vehicle = Vehicle::new(&setup.vehicle)?;
        let core = Core::new(&setup.ngc)?;
        let control_dt_s = 1.0 / setup.ngc.rates.control_hz;
        let substeps = (control_dt_s / vehicle.step_size_s()).ceil().max(1.0) as usize;
        let (fin_channel, tail_channel) = if setup.fin_channel == Channel::Two {
            (Channel::Two, Channel::One)
        } else {
            (Channel::One, Channel::Two)
        };
        let mut driver = EmulatedDriver::new(setup.driver);
        // The daemon's link sets the serial timeout on connect; do the same once here.
        let mut bytes = Vec::new();
        let timeout = Frame::Set {
            address: setup.driver.address,
            framing: Framing::Checksum,
            command: SetCommand {
                kind: SetKind::Timeout,
                value: 500,
                target: Target::Motor,
                channel: Channel::All,
            },
        };
        if timeout.encode(&mut bytes).is_ok() {
            driver.receive(&bytes, 0.0);
        }
        Ok(Lockstep {
            vehicle,
            core,
            imu: Imu::new(setup.imu),
            driver,
            fin_channel,
            tail_channel,
            address: setup.driver.address,
            frame_bytes: Vec::with_capacity(32),
            replies: Vec::with_capacity(32),
            control_dt_s,
            substeps,
            time_s: 0.0,
            last_imu: None,
            last_output: CoreOutput::default(),
        })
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

    pub fn core(&self) -> &Core {
        &self.core
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    pub fn control_dt_s(&self) -> f64 {
        self.control_dt_s
    }

    /// The output of the last control step.
    pub fn output(&self) -> &CoreOutput {
        &self.last_output
    }

    /// Hands an operator command to the core, as the daemon's command server would.
    pub fn command(&mut self, command: Command) -> Result<(), Rejection> {
        self.core.command(command)
    }

    /// One control period.
    pub fn step(&mut self) -> &CoreOutput {
        let now_s = self.time_s;
        let plant = *self.vehicle.state();
        if let Some(reading) = self
            .imu
            .sample(now_s, plant.heading_rad, plant.yaw_rate_rad_s)
        {
            self.last_imu = Some(ImuMeasurement {
                stamp_s: now_s,
                heading_rad: reading.heading_rad,
                yaw_rate_rad_s: reading.yaw_rate_rad_s,
                valid: true,
            });
        }
        let input = CoreInput {
            now_s,
            imu: self.last_imu,
            fin_encoder: EncoderReading::Count(plant.fin_encoder_count),
            tail_encoder: EncoderReading::Count(plant.tail_encoder_count),
            link_up: true,
            battery_v: Some(plant.battery_v),
        };
        self.last_output = self.core.step(&input, self.control_dt_s);
        self.send_duties(now_s);

        let sub_dt = self.control_dt_s / self.substeps as f64;
        for k in 0..self.substeps {
            let t = now_s + k as f64 * sub_dt;
            self.driver.tick(t);
            let input = PlantInput {
                fin_duty: self.driver.duty(self.fin_channel, t),
                tail_duty: self.driver.duty(self.tail_channel, t),
            };
            self.vehicle.step(&input, sub_dt);
        }
        self.time_s = now_s + self.control_dt_s;
        let p = self.vehicle.state();
        self.driver.set_telemetry(
            p.battery_v,
            [p.fin_motor_current_a, p.tail_motor_current_a],
            [25.0, 25.0],
        );
        &self.last_output
    }

    fn send_duties(&mut self, now_s: f64) {
        self.frame_bytes.clear();
        for (channel, duty) in [
            (self.fin_channel, self.last_output.fin_duty),
            (self.tail_channel, self.last_output.tail_duty),
        ] {
            let frame = Frame::Set {
                address: self.address,
                framing: Framing::Checksum,
                command: SetCommand {
                    kind: SetKind::Value,
                    value: duty_to_motor_value(duty),
                    target: Target::Motor,
                    channel,
                },
            };
            // Values from duty_to_motor_value are always in range: encoding cannot fail.
            let _ = frame.encode(&mut self.frame_bytes);
        }
        self.replies.clear();
        self.driver
            .receive_into(&self.frame_bytes, now_s, &mut self.replies);
    }
}
