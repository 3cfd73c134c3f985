//! `[ahrs]`: the serial AHRS driver `scomber-ahrs`, in the daemon's own file (`onboard.toml`),
//! whose `[bus].prefix` it publishes under. Validated with the rest of the file (so
//! `scomberd --check` checks it too); scomberd itself does not read it.

use std::path::PathBuf;
use std::time::Duration;

use serde::Deserialize;

use crate::params::{Allowed, Bound, Get, Param, check};

/// `[ahrs]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AhrsConfig {
    /// The sensor's serial port.
    pub device_path: PathBuf,
    /// bit/s, 8N1.
    pub baud: u32,
    /// iceoryx2 node name of the driver.
    pub node_name: String,
    /// deg, added to the sensor's heading (clockwise from north) before the conversion to the
    /// bus frame: magnetic declination (east positive) plus the mounting yaw.
    pub heading_offset_deg: f64,
    /// ms: how old an NMEA `ROT` may be and still complete a heading sentence.
    pub rate_max_age_ms: u32,
    /// ms without a usable sample after which the driver warns and reopens the port.
    pub stale_timeout_ms: u32,
    /// ms between attempts to open the port.
    pub reconnect_ms: u32,
}

/// Line rates a VN-100 or an NMEA 0183 unit can be set to, bit/s.
pub const BAUD_RATES: &[f64] = &[
    4800.0, 9600.0, 19200.0, 38400.0, 57600.0, 115200.0, 128000.0, 230400.0, 460800.0, 921600.0,
];

/// Every key of `[ahrs]`.
pub const PARAMS: &[Param<AhrsConfig>] = &[
    Param {
        key: "device_path",
        unit: "",
        allowed: &[Allowed::Rule("a serial device path")],
        meaning: "the AHRS's serial port (a USB adapter or UART; a pty against `scomber-plant hil`)",
        get: Get::Other,
    },
    Param {
        key: "baud",
        unit: "bit/s",
        allowed: &[Allowed::OneOf(BAUD_RATES)],
        meaning: "line rate, 8N1: the sensor's setting (VN-100: 115200 as shipped; NMEA 0183: 4800, HS: 38400)",
        get: Get::Num(|c| f64::from(c.baud)),
    },
    Param {
        key: "node_name",
        unit: "",
        allowed: &[Allowed::Rule("1..=64 characters of `A-Z a-z 0-9 _ - .`")],
        meaning: "iceoryx2 node name of scomber-ahrs",
        get: Get::Other,
    },
    Param {
        key: "heading_offset_deg",
        unit: "deg",
        allowed: &[Allowed::Closed(Bound::Num(-180.0), Bound::Num(180.0))],
        meaning: "added to the sensor's heading (clockwise from north) before the conversion: magnetic declination (east +) plus mounting yaw",
        get: Get::Num(|c| c.heading_offset_deg),
    },
    Param {
        key: "rate_max_age_ms",
        unit: "ms",
        allowed: &[Allowed::Int(Bound::Num(1.0), Bound::Num(10_000.0))],
        meaning: "NMEA: a heading is published with the newest `ROT` no older than this, else as invalid",
        get: Get::Num(|c| f64::from(c.rate_max_age_ms)),
    },
    Param {
        key: "stale_timeout_ms",
        unit: "ms",
        allowed: &[Allowed::Int(Bound::Num(10.0), Bound::Num(60_000.0))],
        meaning: "no usable sample for this long: warning, port reopened (the daemon's own `ngc.navigation.imu_stale_s` fails safe first)",
        get: Get::Num(|c| f64::from(c.stale_timeout_ms)),
    },
    Param {
        key: "reconnect_ms",
        unit: "ms",
        allowed: &[Allowed::Int(Bound::Num(10.0), Bound::Num(60_000.0))],
        meaning: "time between attempts to open the port",
        get: Get::Num(|c| f64::from(c.reconnect_ms)),
    },
];

impl AhrsConfig {
    /// Checks against [`PARAMS`]; the message names the key (`ahrs.<key>`), value and range.
    pub fn validate(&self) -> Result<(), String> {
        if self.device_path.as_os_str().is_empty() {
            return Err("ahrs.device_path = \"\" is not allowed: a serial device path".into());
        }
        crate::service::config::check_node_name("ahrs.node_name", &self.node_name)?;
        check(PARAMS, self).map_err(|v| v.message("ahrs."))
    }

    pub fn rate_max_age(&self) -> Duration {
        Duration::from_millis(u64::from(self.rate_max_age_ms))
    }
    pub fn stale_timeout(&self) -> Duration {
        Duration::from_millis(u64::from(self.stale_timeout_ms))
    }
    pub fn reconnect(&self) -> Duration {
        Duration::from_millis(u64::from(self.reconnect_ms))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> AhrsConfig {
        toml::from_str(
            "device_path = \"/dev/ttyUSB0\"\nbaud = 115200\nnode_name = \"scomber-ahrs\"\n\
             heading_offset_deg = 0.0\nrate_max_age_ms = 200\nstale_timeout_ms = 500\n\
             reconnect_ms = 500\n",
        )
        .unwrap()
    }

    #[test]
    fn a_good_section_validates_and_bad_values_are_named() {
        assert_eq!(cfg().validate(), Ok(()));
        let mut c = cfg();
        c.baud = 115201;
        assert!(c.validate().unwrap_err().starts_with("ahrs.baud = 115201"));
        let mut c = cfg();
        c.heading_offset_deg = f64::NAN;
        assert!(
            c.validate()
                .unwrap_err()
                .contains("ahrs.heading_offset_deg")
        );
        let mut c = cfg();
        c.node_name = "bad name".into();
        assert!(c.validate().unwrap_err().contains("ahrs.node_name"));
        let mut c = cfg();
        c.device_path = PathBuf::new();
        assert!(c.validate().unwrap_err().contains("ahrs.device_path"));
        let mut c = cfg();
        c.stale_timeout_ms = 0;
        assert!(c.validate().unwrap_err().contains("ahrs.stale_timeout_ms"));
    }

    #[test]
    fn unknown_keys_are_refused() {
        let e = toml::from_str::<AhrsConfig>(
            "device_path = \"/dev/x\"\nbaud = 9600\nnode_name = \"a\"\nheading_offset_deg = 0.0\n\
             rate_max_age_ms = 1\nstale_timeout_ms = 10\nreconnect_ms = 10\nbaudrate = 1\n",
        );
        assert!(e.unwrap_err().to_string().contains("baudrate"));
    }
}
