//! `[gnss]`: the GNSS fix source `scomber-gnss`, in the daemon's own file (`onboard.toml`),
//! whose `[bus].prefix` it publishes under. Validated with the rest of the file (so
//! `scomberd --check` checks it too); scomberd itself does not read it.

use std::path::PathBuf;
use std::time::Duration;

use serde::Deserialize;

use super::local_frame::LocalFrame;
use crate::params::{Allowed, Bound, Get, Param, check};

/// `[gnss]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GnssConfig {
    /// The receiver's serial port.
    pub device_path: PathBuf,
    /// bit/s, 8N1.
    pub baud: u32,
    /// iceoryx2 node name of the fix source.
    pub node_name: String,
    /// Latitude of world (0, 0), deg north.
    pub origin_lat_deg: f64,
    /// Longitude of world (0, 0), deg east.
    pub origin_lon_deg: f64,
    /// User-equivalent range error of the receiver, 1σ, m: a fix's horizontal σ per axis is
    /// `uere_m * HDOP / sqrt(2)`.
    pub uere_m: f64,
    /// Fixes with a larger HDOP are not published (counted).
    pub max_hdop: f64,
    /// Fixes farther than this from the origin are not published (counted and warned), m.
    pub max_range_m: f64,
    /// ms without a published fix after which the driver warns and reopens the port.
    pub stale_timeout_ms: u32,
    /// ms between attempts to open the port.
    pub reconnect_ms: u32,
}

/// Every key of `[gnss]`.
pub const PARAMS: &[Param<GnssConfig>] = &[
    Param {
        key: "device_path",
        unit: "",
        allowed: &[Allowed::Rule("a serial device path")],
        meaning: "the GNSS receiver's serial port (a USB adapter or UART)",
        get: Get::Other,
    },
    Param {
        key: "baud",
        unit: "bit/s",
        allowed: &[Allowed::OneOf(crate::ahrs::config::BAUD_RATES)],
        meaning: "line rate, 8N1: the receiver's setting (NMEA 0183: 4800; most modules: 9600 or 38400)",
        get: Get::Num(|c| f64::from(c.baud)),
    },
    Param {
        key: "node_name",
        unit: "",
        allowed: &[Allowed::Rule("1..=64 characters of `A-Z a-z 0-9 _ - .`")],
        meaning: "iceoryx2 node name of scomber-gnss",
        get: Get::Other,
    },
    Param {
        key: "origin_lat_deg",
        unit: "deg",
        allowed: &[Allowed::Closed(Bound::Num(-89.0), Bound::Num(89.0))],
        meaning: "latitude (north +) of world (0, 0), the local frame's origin",
        get: Get::Num(|c| c.origin_lat_deg),
    },
    Param {
        key: "origin_lon_deg",
        unit: "deg",
        allowed: &[Allowed::Closed(Bound::Num(-180.0), Bound::Num(180.0))],
        meaning: "longitude (east +) of world (0, 0)",
        get: Get::Num(|c| c.origin_lon_deg),
    },
    Param {
        key: "uere_m",
        unit: "m",
        allowed: &[Allowed::Closed(Bound::Num(0.01), Bound::Num(100.0))],
        meaning: "receiver range error 1σ: a fix's σ per axis is `uere_m` × HDOP / √2",
        get: Get::Num(|c| c.uere_m),
    },
    Param {
        key: "max_hdop",
        unit: "",
        allowed: &[Allowed::Closed(Bound::Num(0.5), Bound::Num(100.0))],
        meaning: "fixes with a larger HDOP are not published (counted)",
        get: Get::Num(|c| c.max_hdop),
    },
    Param {
        key: "max_range_m",
        unit: "m",
        allowed: &[Allowed::Closed(Bound::Num(100.0), Bound::Num(50_000.0))],
        meaning: "fixes farther from the origin are not published (counted, warned): a wrong origin, or beyond the local plane's accuracy",
        get: Get::Num(|c| c.max_range_m),
    },
    Param {
        key: "stale_timeout_ms",
        unit: "ms",
        allowed: &[Allowed::Int(Bound::Num(100.0), Bound::Num(600_000.0))],
        meaning: "no sentence for this long: warning, port reopened (no fix under water is not stale)",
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

impl GnssConfig {
    /// Checks against [`PARAMS`]; the message names the key (`gnss.<key>`), value and range.
    pub fn validate(&self) -> Result<(), String> {
        if self.device_path.as_os_str().is_empty() {
            return Err("gnss.device_path = \"\" is not allowed: a serial device path".into());
        }
        crate::service::config::check_node_name("gnss.node_name", &self.node_name)?;
        check(PARAMS, self).map_err(|v| v.message("gnss."))
    }

    /// The local frame at the configured origin (validated: always `Some`).
    pub fn frame(&self) -> Option<LocalFrame> {
        LocalFrame::new(self.origin_lat_deg, self.origin_lon_deg)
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

    pub(crate) fn cfg() -> GnssConfig {
        toml::from_str(
            "device_path = \"/dev/ttyUSB1\"\nbaud = 9600\nnode_name = \"scomber-gnss\"\n\
             origin_lat_deg = 48.1173\norigin_lon_deg = 11.5167\nuere_m = 0.7\nmax_hdop = 5.0\nmax_range_m = 5000.0\n\
             stale_timeout_ms = 5000\nreconnect_ms = 500\n",
        )
        .unwrap()
    }

    #[test]
    fn a_good_section_validates_and_bad_values_are_named() {
        assert_eq!(cfg().validate(), Ok(()));
        assert!(cfg().frame().is_some());
        for (edit, key) in [
            (
                (|c: &mut GnssConfig| c.origin_lat_deg = 89.5) as fn(&mut GnssConfig),
                "gnss.origin_lat_deg",
            ),
            (|c| c.origin_lon_deg = f64::NAN, "gnss.origin_lon_deg"),
            (|c| c.uere_m = 0.0, "gnss.uere_m"),
            (|c| c.max_range_m = f64::INFINITY, "gnss.max_range_m"),
            (|c| c.baud = 1234, "gnss.baud"),
            (|c| c.node_name = "bad name".into(), "gnss.node_name"),
            (|c| c.device_path = PathBuf::new(), "gnss.device_path"),
        ] {
            let mut c = cfg();
            edit(&mut c);
            let e = c.validate().unwrap_err();
            assert!(e.contains(key), "{e}");
        }
    }

    #[test]
    fn unknown_keys_are_refused() {
        let text = "device_path = \"/dev/x\"\nbaud = 9600\nnode_name = \"a\"\norigin_lat_deg = 0.0\n\
                    origin_lon_deg = 0.0\nuere_m = 1.0\nmax_hdop = 5.0\nmax_range_m = 5000.0\nstale_timeout_ms = 1000\n\
                    reconnect_ms = 10\nhdop = 1\n";
        assert!(
            toml::from_str::<GnssConfig>(text)
                .unwrap_err()
                .to_string()
                .contains("hdop")
        );
    }
}
