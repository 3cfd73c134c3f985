//! The line budget: whether the configured baud rate can carry the link's worst-case traffic.
//!
//! A line that cannot carry it builds a backlog in the port's buffers: commands reach the driver
//! seconds late (stop included), and the link drops on reply timeouts. So `scomberd --check`
//! and the start refuse such a configuration, with the figures.
//!
//! Worst case, host to driver, per second (the control loop hands duties over every control
//! period; a channel is sent only when its value changed, but a speed loop in motion changes it
//! every period):
//! - motor Sets: 2 channels × `control_hz`, plus the refresh of unchanged values
//!   ([`super::core::MOTOR_REFRESH`]);
//! - a keep-alive (legacy: both motor commands) per `keepalive_interval_ms`;
//! - 5 Gets per `telemetry_interval_ms` (battery, current × 2, temperature × 2; packet only).
//!
//! Driver to host: 5 replies per `telemetry_interval_ms`. Each byte is 10 bits on the wire
//! (8N1: start, 8 data, stop). The line may be loaded to at most [`MAX_UTILISATION`]: the rest
//! is margin for the bursts at connect and for replies delayed by the driver.

use super::config::{ConfigError, LinkConfig};
use crate::sabertooth::frame::Frame;
use crate::sabertooth::legacy::LegacyCommand;
use crate::sabertooth::packet::{GetKind, GetRequest, Reply, SetCommand, SetKind};
use crate::sabertooth::types::{Channel, Framing, Target};

/// Bits on the wire per byte, 8N1.
pub const BITS_PER_BYTE: f64 = 10.0;

/// Largest fraction of the line's capacity the worst-case traffic may use.
pub const MAX_UTILISATION: f64 = 0.6;

/// Telemetry requests per poll (battery, current and temperature of both channels).
const GETS_PER_POLL: f64 = 5.0;

/// The link's worst-case traffic against the line's capacity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineBudget {
    /// Host to driver, bit/s.
    pub host_to_driver_bit_s: f64,
    /// Driver to host, bit/s.
    pub driver_to_host_bit_s: f64,
    /// The line's capacity in each direction, bit/s (the baud rate).
    pub capacity_bit_s: f64,
}

impl LineBudget {
    /// The budget of `cfg` with duties handed over at `control_hz`.
    pub fn compute(cfg: &LinkConfig, control_hz: f64) -> LineBudget {
        let per_s = |ms: u32| 1000.0 / f64::from(ms.max(1));
        let refresh_hz = 1.0 / super::core::MOTOR_REFRESH.as_secs_f64();
        let motor_hz = 2.0 * (control_hz.max(0.0) + refresh_hz);
        let keepalive_hz = per_s(cfg.keepalive_interval_ms);
        let poll_hz = per_s(cfg.telemetry_interval_ms);
        let (host_bytes_s, driver_bytes_s) = match cfg.protocol.framing() {
            Some(framing) => {
                let set = set_len(framing);
                let host = motor_hz * set
                    + keepalive_hz * set
                    + poll_hz * GETS_PER_POLL * get_len(framing);
                let driver = poll_hz * GETS_PER_POLL * reply_len(framing);
                (host, driver)
            }
            None => {
                let frame = legacy_len();
                (motor_hz * frame + keepalive_hz * 2.0 * frame, 0.0)
            }
        };
        LineBudget {
            host_to_driver_bit_s: host_bytes_s * BITS_PER_BYTE,
            driver_to_host_bit_s: driver_bytes_s * BITS_PER_BYTE,
            capacity_bit_s: f64::from(cfg.baud),
        }
    }

    /// The busier direction's share of the capacity.
    pub fn utilisation(&self) -> f64 {
        self.host_to_driver_bit_s.max(self.driver_to_host_bit_s) / self.capacity_bit_s.max(1.0)
    }

    /// Refuses a line that cannot carry the traffic, naming `link.baud`, the figures and the
    /// smallest baud rate that can.
    pub fn check(cfg: &LinkConfig, control_hz: f64) -> Result<LineBudget, ConfigError> {
        let budget = LineBudget::compute(cfg, control_hz);
        if budget.utilisation() <= MAX_UTILISATION {
            return Ok(budget);
        }
        let needed = crate::sabertooth::legacy::BaudRate::ALL
            .into_iter()
            .map(|b| b.bits_per_s())
            .find(|&baud| {
                LineBudget::compute(
                    &LinkConfig {
                        baud,
                        ..cfg.clone()
                    },
                    control_hz,
                )
                .utilisation()
                    <= MAX_UTILISATION
            });
        Err(ConfigError {
            key: "baud",
            value: cfg.baud.to_string(),
            allowed: format!(
                "a line that carries the link's traffic: {:.0} bit/s to the driver at \
                 control_hz = {control_hz} is {:.0} % of {} bit/s, at most {:.0} % allowed; {}",
                budget.host_to_driver_bit_s,
                budget.utilisation() * 100.0,
                cfg.baud,
                MAX_UTILISATION * 100.0,
                match needed {
                    Some(b) => format!("use {b} or more (set the driver to the same rate)"),
                    None => "lower ngc.rates.control_hz or the telemetry rate".to_string(),
                }
            ),
        })
    }
}

fn len(frame: Frame) -> f64 {
    // Every frame built here is in range; 0 would only understate a budget that then fails
    // its own tests.
    frame.to_bytes().map_or(0.0, |b| b.len() as f64)
}

fn set_len(framing: Framing) -> f64 {
    len(Frame::Set {
        address: Default::default(),
        framing,
        command: SetCommand {
            kind: SetKind::Value,
            value: 2047,
            target: Target::Motor,
            channel: Channel::One,
        },
    })
}

fn request() -> GetRequest {
    GetRequest {
        kind: GetKind::Battery,
        raw: false,
        target: Target::Motor,
        channel: Channel::One,
    }
}

fn get_len(framing: Framing) -> f64 {
    len(Frame::Get {
        address: Default::default(),
        framing,
        request: request(),
    })
}

fn reply_len(framing: Framing) -> f64 {
    len(Frame::Reply {
        address: Default::default(),
        framing,
        reply: Reply {
            kind: GetKind::Battery,
            raw: false,
            value: 240,
            target: Target::Motor,
            channel: Channel::One,
        },
    })
}

fn legacy_len() -> f64 {
    len(Frame::Legacy {
        address: Default::default(),
        command: LegacyCommand::MotorForward {
            motor: Channel::One,
            speed: 127,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sabertooth::link::config::Protocol;

    fn cfg(baud: u32, protocol: Protocol) -> LinkConfig {
        LinkConfig {
            device_path: "/dev/ttyUSB0".into(),
            baud,
            protocol,
            ..LinkConfig::default()
        }
    }

    #[test]
    fn frame_lengths_are_those_of_the_fact_sheet() {
        assert_eq!(set_len(Framing::Checksum), 9.0);
        assert_eq!(set_len(Framing::Crc), 10.0);
        assert_eq!(get_len(Framing::Checksum), 7.0);
        assert_eq!(reply_len(Framing::Checksum), 9.0);
        assert_eq!(legacy_len(), 4.0);
    }

    #[test]
    fn default_rates_need_more_than_9600() {
        // Two 9-byte Sets per 10 ms alone are 18 kbit/s.
        let b = LineBudget::compute(&cfg(9600, Protocol::Packet), 100.0);
        assert!(b.host_to_driver_bit_s > 18_000.0, "{b:?}");
        assert!(b.utilisation() > 1.9, "{b:?}");
        let e = match LineBudget::check(&cfg(9600, Protocol::Packet), 100.0) {
            Err(e) => e,
            Ok(b) => panic!("9600 accepted: {b:?}"),
        };
        assert_eq!(e.key, "baud");
        assert_eq!(e.value, "9600");
        assert!(e.allowed.contains("use 38400 or more"), "{e}");
        assert!(LineBudget::check(&cfg(19200, Protocol::Packet), 100.0).is_err());
        assert!(LineBudget::check(&cfg(38400, Protocol::Packet), 100.0).is_ok());
        assert!(LineBudget::check(&cfg(115_200, Protocol::PacketCrc), 100.0).is_ok());
    }

    #[test]
    fn a_slow_loop_fits_a_slow_line() {
        assert!(LineBudget::check(&cfg(9600, Protocol::Legacy), 20.0).is_ok());
        assert!(LineBudget::check(&cfg(2400, Protocol::Packet), 100.0).is_err());
    }
}
