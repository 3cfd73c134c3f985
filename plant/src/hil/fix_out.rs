//! Where `scomber-plant hil` sends its emulated position fixes (`[plant.position_fix]`, when
//! enabled; `plant.fix_output` says where):
//!
//! - `bus`: [`PositionFix`]es (source `simulated`) on `<prefix>/position_fix`, the topic a GNSS
//!   receiver's `scomber-gnss` or a pool's tracker publishes on at the vehicle. Each is stamped
//!   with the `CLOCK_MONOTONIC` time its position was measured (the plant clock's origin plus the
//!   fix's plant time), not the time it was sent: the configured latency stays visible to the
//!   daemon, as a real source's would.
//! - `nmea`: an emulated GNSS receiver on a pty at `gnss.device_path`, for `scomber-gnss`: each
//!   fix as a `GGA` sentence at the geodetic position of the fix in `[gnss]`'s local frame, its
//!   σ as the HDOP `σ √2 / gnss.uere_m` (the inverse of the driver's `uere_m × HDOP / √2`; one
//!   decimal, as receivers print it). The sentence is written when the fix is delivered (after
//!   the latency), so the driver's stamp carries the latency, as with a real receiver. With
//!   nobody reading the pty, sentences are dropped (a receiver talking to an unplugged cable).

use scomber_daemon::bus::{BusError, FixPublisherBus, FixSource, Ipc, PositionFix};
use scomber_daemon::gnss::LocalFrame;
use scomber_daemon::gnss::nmea_fix::encode_gga;

use super::pty::EmulatedPort;
use crate::physics::fix_source::EmulatedFix;
use crate::sim_config::{FixOutput, SimConfig, SimConfigError};

pub enum FixOut {
    Bus {
        bus: Box<FixPublisherBus<Ipc>>,
        /// `CLOCK_MONOTONIC` of plant time 0, ns.
        start_ns: u64,
    },
    Nmea {
        port: EmulatedPort,
        frame: LocalFrame,
        uere_m: f64,
        sent: u64,
    },
}

impl FixOut {
    /// The publisher under the config's prefix, or the receiver's pty (`plant.fix_output`);
    /// plant time 0 is `start_ns`.
    pub fn open(cfg: &SimConfig, start_ns: u64) -> Result<FixOut, super::HilError> {
        match cfg.plant.fix_output {
            FixOutput::Bus => Ok(FixOut::Bus {
                bus: Box::new(FixPublisherBus::open(
                    &cfg.daemon.bus.prefix,
                    "scomber-plant-fix",
                )?),
                start_ns,
            }),
            FixOutput::Nmea => {
                // SimConfig::load refuses `nmea` without such a table; a config made otherwise
                // gets the same refusal here, never its fixes on the bus instead.
                let (g, frame) = cfg
                    .daemon
                    .gnss
                    .as_ref()
                    .and_then(|g| Some((g, g.frame()?)))
                    .ok_or_else(|| SimConfigError::Plant {
                        path: cfg.path.clone(),
                        message: "plant.fix_output = \"nmea\" needs a [gnss] table whose \
                                  origin makes a local frame"
                            .into(),
                    })?;
                let path = &g.device_path;
                let port = EmulatedPort::create(path).map_err(|source| super::HilError::Io {
                    what: "create the GNSS receiver's pty at",
                    path: path.display().to_string(),
                    source,
                })?;
                Ok(FixOut::Nmea {
                    port,
                    frame,
                    uere_m: g.uere_m,
                    sent: 0,
                })
            }
        }
    }

    /// Sends `fix`.
    pub fn send(&mut self, fix: &EmulatedFix) -> Result<(), String> {
        match self {
            FixOut::Bus { bus, start_ns } => {
                let stamp_ns = *start_ns + (fix.stamp_s.max(0.0) * 1e9).round() as u64;
                bus.publish(&PositionFix::new(
                    stamp_ns,
                    fix.x_m,
                    fix.y_m,
                    fix.sigma_m,
                    FixSource::Simulated,
                ))
                .map(|_| ())
                .map_err(|e: BusError| e.to_string())
            }
            FixOut::Nmea {
                port,
                frame,
                uere_m,
                sent,
            } => {
                let (lat_deg, lon_deg) = frame.to_geodetic(fix.x_m, fix.y_m);
                let hdop = hdop_for(fix.sigma_m, *uere_m);
                let text = encode_gga(fix.stamp_s.max(0.0), lat_deg, lon_deg, hdop);
                port.write_all(text.as_bytes()).map_err(|e| e.to_string())?;
                *sent += 1;
                Ok(())
            }
        }
    }

    /// Fixes sent so far.
    pub fn sent(&self) -> u64 {
        match self {
            FixOut::Bus { bus, .. } => bus.published(),
            FixOut::Nmea { sent, .. } => *sent,
        }
    }

    /// For the start-up log: `<prefix>/position_fix`, or the receiver's pty.
    pub fn describe(&self, prefix: &str) -> String {
        match self {
            FixOut::Bus { .. } => format!("{prefix}/position_fix"),
            FixOut::Nmea { port, .. } => format!(
                "an NMEA GNSS receiver on {} ({})",
                port.link_path().display(),
                port.slave_path().display()
            ),
        }
    }
}

/// The HDOP a receiver with range error `uere_m` reports for a horizontal σ per axis of
/// `sigma_m` (the inverse of scomber-gnss's σ = `uere_m` × HDOP / √2).
pub fn hdop_for(sigma_m: f64, uere_m: f64) -> f64 {
    sigma_m * std::f64::consts::SQRT_2 / uere_m
}

#[cfg(test)]
mod tests {
    use scomber_daemon::gnss::decoder::{GnssDecoded, GnssDecoder};

    use super::*;

    #[test]
    fn nmea_without_a_gnss_table_is_refused_not_sent_on_the_bus() {
        let sim = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/sim.toml");
        let mut cfg = SimConfig::load(&sim).unwrap();
        cfg.plant.fix_output = FixOutput::Nmea;
        cfg.daemon.gnss = None;
        let Err(e) = FixOut::open(&cfg, 0) else {
            panic!("opened without a [gnss] table")
        };
        assert!(e.to_string().contains("needs a [gnss] table"), "{e}");
    }

    #[test]
    fn a_fix_sent_as_gga_decodes_to_the_same_position_and_sigma() {
        let frame = LocalFrame::new(54.3233, 10.1394).unwrap();
        let (x_m, y_m, sigma_m, uere_m) = (37.5, -12.25, 0.5, 0.7);
        let (lat, lon) = frame.to_geodetic(x_m, y_m);
        let text = encode_gga(12.0, lat, lon, hdop_for(sigma_m, uere_m));
        let mut decoder = GnssDecoder::new(frame, uere_m, 5.0, 5000.0);
        let mut out = Vec::new();
        decoder.push(text.as_bytes(), |d| out.push(d));
        let [GnssDecoded::Fix(f)] = out[..] else {
            panic!("{out:?}")
        };
        // 4 decimals of a minute: 0.19 m of latitude; the HDOP's one decimal: ≤ 0.05 × 0.49 m.
        assert!(
            (f.x_m - x_m).abs() < 0.2 && (f.y_m - y_m).abs() < 0.2,
            "{f:?}"
        );
        assert!((f.sigma_m - sigma_m).abs() < 0.03, "{f:?}");
    }
}
