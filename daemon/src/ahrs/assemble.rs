//! From readings to bus samples: a `$VNYMR` carries heading and rate and becomes a sample at
//! once; an NMEA unit sends heading (`HDT`/`HDG`) and rate (`ROT`) in separate sentences, so a
//! heading becomes a sample with the newest rate of turn if that is recent enough, and an
//! invalid sample (valid = 0: the daemon holds its estimate) otherwise.

use crate::bus::ImuSample;

use super::reading::Reading;

#[derive(Debug, Clone)]
pub struct SampleAssembler {
    rate_max_age_ns: u64,
    /// Newest ROT: yaw rate (rad/s), valid, stamp (ns).
    last_rate: Option<(f64, bool, u64)>,
}

impl SampleAssembler {
    /// `rate_max_age_ns`: how old a `ROT` may be and still complete a heading.
    pub fn new(rate_max_age_ns: u64) -> SampleAssembler {
        SampleAssembler {
            rate_max_age_ns,
            last_rate: None,
        }
    }

    /// The sample `reading` (received at `now_ns`) completes, if any.
    pub fn on_reading(&mut self, reading: Reading, now_ns: u64) -> Option<ImuSample> {
        match reading {
            Reading::Attitude {
                heading_rad,
                yaw_rate_rad_s,
                valid,
            } => Some(ImuSample::new(now_ns, heading_rad, yaw_rate_rad_s, valid)),
            Reading::TurnRate {
                yaw_rate_rad_s,
                valid,
            } => {
                self.last_rate = Some((yaw_rate_rad_s, valid, now_ns));
                None
            }
            Reading::Heading { heading_rad, valid } => {
                let (rate, rate_valid) = match self.last_rate {
                    Some((r, v, t)) if now_ns.saturating_sub(t) <= self.rate_max_age_ns => (r, v),
                    _ => (f64::NAN, false),
                };
                Some(ImuSample::new(
                    now_ns,
                    heading_rad,
                    rate,
                    valid && rate_valid,
                ))
            }
        }
    }

    /// Forgets the last rate (the port was reopened).
    pub fn reset(&mut self) {
        self.last_rate = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn attitude_is_a_sample_at_once() {
        let mut a = SampleAssembler::new(200 * MS);
        let s = a
            .on_reading(
                Reading::Attitude {
                    heading_rad: 1.0,
                    yaw_rate_rad_s: -0.5,
                    valid: true,
                },
                7,
            )
            .unwrap();
        assert_eq!(
            (s.stamp_ns, s.heading_rad, s.yaw_rate_rad_s),
            (7, 1.0, -0.5)
        );
        assert!(s.is_usable());
    }

    #[test]
    fn a_heading_takes_the_recent_rate_and_is_invalid_without_one() {
        let mut a = SampleAssembler::new(200 * MS);
        let heading = Reading::Heading {
            heading_rad: 0.3,
            valid: true,
        };
        assert!(
            !a.on_reading(heading, 0).unwrap().is_usable(),
            "no rate yet"
        );
        let rot = Reading::TurnRate {
            yaw_rate_rad_s: 0.1,
            valid: true,
        };
        assert!(a.on_reading(rot, 100 * MS).is_none());
        let s = a.on_reading(heading, 250 * MS).unwrap();
        assert!(s.is_usable());
        assert_eq!(s.yaw_rate_rad_s, 0.1);
        let stale = a.on_reading(heading, 301 * MS).unwrap();
        assert!(!stale.is_usable(), "the rate is 201 ms old");
        a.on_reading(
            Reading::TurnRate {
                yaw_rate_rad_s: 0.1,
                valid: false,
            },
            400 * MS,
        );
        assert!(!a.on_reading(heading, 410 * MS).unwrap().is_usable());
        a.reset();
        assert!(!a.on_reading(heading, 411 * MS).unwrap().is_usable());
    }
}
