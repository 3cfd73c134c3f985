//! Where `scomber-plant hil` sends its IMU readings (`plant.imu_output`): `ImuSample`s on
//! `<prefix>/imu`, or the sentences of an emulated serial AHRS ([`super::ahrs_out`]) on a pty
//! at `ahrs.device_path`, which `scomber-ahrs` opens as it would the sensor's USB adapter.
//! With nobody reading the pty, sentences are dropped (a sensor talking to an unplugged cable).

use scomber_daemon::bus::{BusError, ImuPublisherBus, ImuSample, Ipc};

use super::ahrs_out::{ImuOutput, sentences};
use super::pty::EmulatedPort;
use crate::physics::imu::ImuReading;
use crate::sim_config::{SimConfig, SimConfigError};

pub enum ImuSink {
    /// Boxed: the publisher (with its wake-up notifier) is ten times the serial variant.
    Bus(Box<ImuPublisherBus<Ipc>>),
    Serial {
        port: EmulatedPort,
        output: ImuOutput,
        sent: u64,
    },
}

impl ImuSink {
    /// Opens the bus publisher or creates the AHRS's pty, as `cfg` says.
    pub fn open(cfg: &SimConfig) -> Result<ImuSink, super::HilError> {
        match cfg.plant.imu_output {
            ImuOutput::Bus => Ok(ImuSink::Bus(Box::new(ImuPublisherBus::open(
                &cfg.daemon.bus.prefix,
                "scomber-plant-imu",
            )?))),
            output => {
                // SimConfig::load refuses a serial AHRS without an [ahrs] table; a config made
                // otherwise gets the same refusal here, never its samples on the bus instead.
                let path = cfg
                    .daemon
                    .ahrs
                    .as_ref()
                    .map(|a| a.device_path.as_path())
                    .ok_or_else(|| SimConfigError::Plant {
                        path: cfg.path.clone(),
                        message: format!(
                            "plant.imu_output = {:?} needs an [ahrs] table: the emulated AHRS's \
                             pty goes to ahrs.device_path",
                            output.name()
                        ),
                    })?;
                let port = EmulatedPort::create(path).map_err(|source| super::HilError::Io {
                    what: "create the AHRS pty at",
                    path: path.display().to_string(),
                    source,
                })?;
                Ok(ImuSink::Serial {
                    port,
                    output,
                    sent: 0,
                })
            }
        }
    }

    /// Sends one reading taken at `stamp_ns`.
    pub fn send(&mut self, stamp_ns: u64, r: &ImuReading) -> Result<(), String> {
        match self {
            ImuSink::Bus(bus) => bus
                .publish(&ImuSample::new(
                    stamp_ns,
                    r.heading_rad,
                    r.yaw_rate_rad_s,
                    true,
                ))
                .map(|_| ())
                .map_err(|e: BusError| e.to_string()),
            ImuSink::Serial { port, output, sent } => {
                let Some(text) = sentences(*output, r) else {
                    return Ok(());
                };
                port.write_all(text.as_bytes()).map_err(|e| e.to_string())?;
                *sent += 1;
                Ok(())
            }
        }
    }

    /// Readings sent so far.
    pub fn sent(&self) -> u64 {
        match self {
            ImuSink::Bus(bus) => bus.published(),
            ImuSink::Serial { sent, .. } => *sent,
        }
    }

    /// For the start-up log: `<prefix>/imu`, or the protocol and the pty.
    pub fn describe(&self, prefix: &str) -> String {
        match self {
            ImuSink::Bus(_) => format!("{prefix}/imu"),
            ImuSink::Serial { port, output, .. } => format!(
                "{} AHRS on {} ({})",
                output.name(),
                port.link_path().display(),
                port.slave_path().display()
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_serial_ahrs_without_an_ahrs_table_is_refused_not_sent_on_the_bus() {
        let sim = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/sim.toml");
        let mut cfg = SimConfig::load(&sim).unwrap();
        cfg.plant.imu_output = ImuOutput::Nmea;
        cfg.daemon.ahrs = None;
        let Err(e) = ImuSink::open(&cfg) else {
            panic!("opened without an [ahrs] table")
        };
        assert!(e.to_string().contains("needs an [ahrs] table"), "{e}");
    }
}
