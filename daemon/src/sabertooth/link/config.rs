//! Configuration of the host's link to the Sabertooth 2x32: TOML via serde, validated once.
//!
//! Every key has a default except `device_path`. Durations are in milliseconds (`_ms`).
//! A bad value is an error naming the key, the value and the allowed range.

use std::path::PathBuf;
use std::time::Duration;

use serde::Deserialize;
use thiserror::Error;

use crate::sabertooth::types::{Address, Framing};

/// Which protocol the link speaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Protocol {
    /// Legacy 4-byte packetized serial: 8-bit motor resolution, no read-back, no keep-alive
    /// command (the motor command is re-sent instead).
    Legacy,
    /// 2x32 packet serial Set/Get with checksum framing.
    #[default]
    Packet,
    /// 2x32 packet serial Set/Get with CRC framing.
    PacketCrc,
}

impl Protocol {
    /// Framing of packet frames; `None` for legacy.
    pub fn framing(self) -> Option<Framing> {
        match self {
            Protocol::Legacy => None,
            Protocol::Packet => Some(Framing::Checksum),
            Protocol::PacketCrc => Some(Framing::Crc),
        }
    }
}

/// A configuration value outside its allowed range.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("link config: {key} = {value} is not allowed (allowed: {allowed})")]
pub struct ConfigError {
    pub key: &'static str,
    pub value: String,
    pub allowed: String,
}

/// Configuration of [`super::LinkHandle`].
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LinkConfig {
    /// Serial device, e.g. `/dev/ttyUSB0` or a stable `/dev/serial/by-id/..` symlink. Required.
    pub device_path: PathBuf,
    /// Line rate in bit/s, 8N1: one of 2400, 9600, 19200, 38400, 115200 (driver default 9600).
    pub baud: u32,
    /// `"legacy"`, `"packet"` or `"packet-crc"`.
    pub protocol: Protocol,
    /// Driver address, 128..=135 (DIP switches).
    pub address: u8,
    /// Driver serial timeout set on every connect, ms, 100..=12700 (legacy sends it in 100 ms
    /// units, rounded up). Motors stop if the daemon goes silent this long.
    pub serial_timeout_ms: u32,
    /// Legacy protocol only: ramping setting 1..=80, sent as legacy command 16 on every connect.
    /// 1..=10 fast, 11..=20 slow, 21..=80 intermediate; 1 = 0.256 s from full forward to full
    /// reverse (`shared/hardware/sabertooth-2x32.md` section 1, after the Sabertooth 2x12 user
    /// guide, "16: Ramping"). The packet protocols do not use this scale: see `packet_ramp`.
    pub ramp: u8,
    /// Packet protocols only: the ramping value sent as Set Value 'R' on every connect, on the
    /// packet scale -16383 (fast) ..= 2047 (slow) (Dimension Engineering, Arduino library for USB
    /// Sabertooth Packet Serial, `USBSabertooth.h`, `setRamping`: "The ramping value, between
    /// -16383 (fast) and 2047 (slow)"). The vendor gives no ramp time per value and no relation
    /// to the legacy 1..=80 scale, so nothing is converted: unset (the default), no 'R' is sent
    /// and the driver keeps the ramp configured in it (DEScribe).
    pub packet_ramp: Option<i16>,
    /// A keep-alive (packet) or a re-send of the motor command (legacy) when nothing was sent
    /// for this long, ms, 10..=60000 and below `serial_timeout_ms`.
    pub keepalive_interval_ms: u32,
    /// Battery/current/temperature poll period, ms, 20..=60000 (packet protocols only; the
    /// legacy protocol has no read-back).
    pub telemetry_interval_ms: u32,
    /// A Get not answered within this is a lost line, ms, 10..=10000.
    pub reply_timeout_ms: u32,
    /// A motor command older than this is never sent: stop is sent instead, ms, 10..=60000.
    pub command_staleness_ms: u32,
    /// First reconnect delay, ms, 10..=60000; doubles up to `reconnect_backoff_max_ms`.
    pub reconnect_backoff_min_ms: u32,
    /// Longest reconnect delay, ms, `reconnect_backoff_min_ms`..=600000.
    pub reconnect_backoff_max_ms: u32,
    /// Amperes per unit of a Get-current reply (sources disagree: 0.1 or 1), (0, 10].
    pub current_scale_a_per_unit: f64,
}

impl Default for LinkConfig {
    fn default() -> Self {
        LinkConfig {
            device_path: PathBuf::new(),
            baud: 9600,
            protocol: Protocol::Packet,
            address: 128,
            serial_timeout_ms: 500,
            ramp: 1,
            packet_ramp: None,
            keepalive_interval_ms: 100,
            telemetry_interval_ms: 500,
            reply_timeout_ms: 200,
            command_staleness_ms: 250,
            reconnect_backoff_min_ms: 100,
            reconnect_backoff_max_ms: 5000,
            current_scale_a_per_unit: 0.1,
        }
    }
}

/// Fastest packet ramping value ('R'), per `USBSabertooth.h` `setRamping`.
pub const PACKET_RAMP_FAST: i16 = -16383;
/// Slowest packet ramping value ('R'), per `USBSabertooth.h` `setRamping`.
pub const PACKET_RAMP_SLOW: i16 = 2047;

use crate::params::{Allowed, Bound, Get, Param};

const fn n(v: f64) -> Bound {
    Bound::Num(v)
}

/// Every key of `[link]`: unit, allowed values, meaning. [`LinkConfig::validate`] checks these
/// and the README's reference is generated from them.
pub const PARAMS: &[Param<LinkConfig>] = &[
    Param {
        key: "device_path",
        unit: "",
        allowed: &[Allowed::Rule("a serial device path (required)")],
        meaning: "serial device of the Sabertooth (sim: the plant's pty symlink)",
        get: Get::Other,
    },
    Param {
        key: "baud",
        unit: "bit/s",
        allowed: &[Allowed::OneOf(&[
            2400.0, 9600.0, 19200.0, 38400.0, 115200.0,
        ])],
        meaning: "line rate, 8N1 (driver default 9600)",
        get: Get::Num(|c| f64::from(c.baud)),
    },
    Param {
        key: "protocol",
        unit: "",
        allowed: &[Allowed::Rule("`legacy`, `packet` or `packet-crc`")],
        meaning: "legacy 4-byte packetized serial, or 2x32 packet serial with checksum or CRC framing",
        get: Get::Other,
    },
    Param {
        key: "address",
        unit: "",
        allowed: &[Allowed::Int(n(128.0), n(135.0))],
        meaning: "driver address (DIP switches)",
        get: Get::Num(|c| f64::from(c.address)),
    },
    Param {
        key: "serial_timeout_ms",
        unit: "ms",
        allowed: &[Allowed::Int(n(100.0), n(12_700.0))],
        meaning: "driver serial timeout set on every connect (legacy: 100 ms units, rounded up)",
        get: Get::Num(|c| f64::from(c.serial_timeout_ms)),
    },
    Param {
        key: "ramp",
        unit: "",
        allowed: &[Allowed::Int(n(1.0), n(80.0))],
        meaning: "Sabertooth ramping setting (legacy command 16 scale; 1 = 0.256 s full forward to full reverse)",
        get: Get::Num(|c| f64::from(c.ramp)),
    },
    Param {
        key: "packet_ramp",
        unit: "",
        allowed: &[Allowed::Int(
            n(PACKET_RAMP_FAST as f64),
            n(PACKET_RAMP_SLOW as f64),
        )],
        meaning: "packet protocols: Set Value 'R' on every connect, -16383 fast to 2047 slow (USBSabertooth.h setRamping); no ramp time per value is given, so unset (optional) sends no 'R' and the driver keeps its own",
        get: Get::OptNum(|c| c.packet_ramp.map(f64::from)),
    },
    Param {
        key: "keepalive_interval_ms",
        unit: "ms",
        allowed: &[
            Allowed::Int(n(10.0), n(60_000.0)),
            Allowed::Below(Bound::Key("serial_timeout_ms")),
        ],
        meaning: "keep-alive (legacy: the motor command again) when nothing else was sent",
        get: Get::Num(|c| f64::from(c.keepalive_interval_ms)),
    },
    Param {
        key: "telemetry_interval_ms",
        unit: "ms",
        allowed: &[Allowed::Int(n(20.0), n(60_000.0))],
        meaning: "battery/current/temperature poll period (packet protocols)",
        get: Get::Num(|c| f64::from(c.telemetry_interval_ms)),
    },
    Param {
        key: "reply_timeout_ms",
        unit: "ms",
        allowed: &[Allowed::Int(n(10.0), n(10_000.0))],
        meaning: "an unanswered Get within this means the line is lost",
        get: Get::Num(|c| f64::from(c.reply_timeout_ms)),
    },
    Param {
        key: "command_staleness_ms",
        unit: "ms",
        allowed: &[Allowed::Int(n(10.0), n(60_000.0))],
        meaning: "a motor command older than this is never sent; stop is sent",
        get: Get::Num(|c| f64::from(c.command_staleness_ms)),
    },
    Param {
        key: "reconnect_backoff_min_ms",
        unit: "ms",
        allowed: &[Allowed::Int(n(10.0), n(60_000.0))],
        meaning: "first reconnect delay (doubles)",
        get: Get::Num(|c| f64::from(c.reconnect_backoff_min_ms)),
    },
    Param {
        key: "reconnect_backoff_max_ms",
        unit: "ms",
        allowed: &[Allowed::Int(
            Bound::Key("reconnect_backoff_min_ms"),
            n(600_000.0),
        )],
        meaning: "longest reconnect delay",
        get: Get::Num(|c| f64::from(c.reconnect_backoff_max_ms)),
    },
    Param {
        key: "current_scale_a_per_unit",
        unit: "A",
        allowed: &[Allowed::AboveUpTo(n(0.0), n(10.0))],
        meaning: "A per unit of a Get-current reply (sources disagree: 0.1 or 1)",
        get: Get::Num(|c| c.current_scale_a_per_unit),
    },
];

impl LinkConfig {
    /// Parse and validate a `[link]`-style TOML table.
    pub fn from_toml_str(text: &str) -> Result<LinkConfig, super::LinkError> {
        let cfg: LinkConfig =
            toml::from_str(text).map_err(|e| super::LinkError::Toml(e.to_string()))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Check every value against [`PARAMS`]; the first bad one is named.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.device_path.as_os_str().is_empty() {
            return Err(ConfigError {
                key: "device_path",
                value: "\"\"".into(),
                allowed: "a serial device path".into(),
            });
        }
        crate::params::check(PARAMS, self).map_err(|v| ConfigError {
            key: v.param,
            value: v.value,
            allowed: v.allowed,
        })
    }

    /// The validated address (falls back to 128 if `validate` was skipped).
    pub fn driver_address(&self) -> Address {
        Address::new(self.address).unwrap_or_default()
    }

    pub fn serial_timeout(&self) -> Duration {
        ms(self.serial_timeout_ms)
    }
    pub fn keepalive_interval(&self) -> Duration {
        ms(self.keepalive_interval_ms)
    }
    pub fn telemetry_interval(&self) -> Duration {
        ms(self.telemetry_interval_ms)
    }
    pub fn reply_timeout(&self) -> Duration {
        ms(self.reply_timeout_ms)
    }
    pub fn command_staleness(&self) -> Duration {
        ms(self.command_staleness_ms)
    }
    pub fn reconnect_backoff_min(&self) -> Duration {
        ms(self.reconnect_backoff_min_ms)
    }
    pub fn reconnect_backoff_max(&self) -> Duration {
        ms(self.reconnect_backoff_max_ms)
    }
}

fn ms(v: u32) -> Duration {
    Duration::from_millis(v.into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_with_defaults_parses() {
        let cfg = LinkConfig::from_toml_str(
            "device_path = \"/dev/ttyUSB0\"\nprotocol = \"packet-crc\"\n",
        );
        let cfg = match cfg {
            Ok(c) => c,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(cfg.protocol, Protocol::PacketCrc);
        assert_eq!(cfg.baud, 9600);
    }

    #[test]
    fn the_baud_rates_allowed_are_the_drivers() {
        let Some(Allowed::OneOf(bauds)) = PARAMS
            .iter()
            .find(|p| p.key == "baud")
            .and_then(|p| p.allowed.first())
        else {
            panic!("baud is not a list of rates");
        };
        let driver: Vec<f64> = crate::sabertooth::legacy::BaudRate::ALL
            .iter()
            .map(|b| f64::from(b.bits_per_s()))
            .collect();
        assert_eq!(bauds.to_vec(), driver);
    }

    #[test]
    fn unknown_keys_are_refused() {
        let e = LinkConfig::from_toml_str("device_path = \"/dev/x\"\nbaudrate = 9600\n");
        assert!(matches!(e, Err(crate::sabertooth::LinkError::Toml(m)) if m.contains("baudrate")));
    }

    #[test]
    fn bad_values_name_key_value_and_range() {
        let base = LinkConfig {
            device_path: "/dev/x".into(),
            ..LinkConfig::default()
        };
        assert_eq!(base.validate(), Ok(()));
        let cases: Vec<(LinkConfig, &str, &str)> = vec![
            (
                LinkConfig {
                    address: 136,
                    ..base.clone()
                },
                "address",
                "128..=135",
            ),
            (
                LinkConfig {
                    baud: 9601,
                    ..base.clone()
                },
                "baud",
                "9600",
            ),
            (
                LinkConfig {
                    ramp: 0,
                    ..base.clone()
                },
                "ramp",
                "1..=80",
            ),
            (
                LinkConfig {
                    packet_ramp: Some(2048),
                    ..base.clone()
                },
                "packet_ramp",
                "-16383..=2047",
            ),
            (
                LinkConfig {
                    keepalive_interval_ms: 500,
                    ..base.clone()
                },
                "keepalive_interval_ms",
                "below",
            ),
            (
                LinkConfig {
                    current_scale_a_per_unit: f64::NAN,
                    ..base.clone()
                },
                "current_scale_a_per_unit",
                "(0, 10]",
            ),
            (
                LinkConfig {
                    reconnect_backoff_max_ms: 50,
                    ..base.clone()
                },
                "reconnect_backoff_max_ms",
                "100..=600000",
            ),
            (
                LinkConfig {
                    device_path: PathBuf::new(),
                    ..base.clone()
                },
                "device_path",
                "path",
            ),
        ];
        for (cfg, key, allowed) in cases {
            match cfg.validate() {
                Err(e) => {
                    assert_eq!(e.key, key);
                    assert!(e.allowed.contains(allowed), "{e}");
                    assert!(e.to_string().contains(&e.value));
                }
                Ok(()) => panic!("{key} accepted"),
            }
        }
    }
}
