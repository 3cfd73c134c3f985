//! What starts scomberd's control tick (`[loop]`): the fixed grid of absolute deadlines, or the
//! IMU sample's arrival (the publisher's iceoryx2 wake-up, [`crate::bus::ImuPublisherBus`]).
//!
//! [`EventSchedule`] is the event mode's decision, a plain struct the control thread asks with
//! the time and whether a new sample is held; the thread only sleeps or waits as it is told:
//!
//! - a new sample → tick at once, but never sooner than [`MIN_GAP_PERIODS`] of a control period
//!   after the previous tick (a flood of samples or wake-ups coalesces into one tick; the tick
//!   uses the newest sample);
//! - no sample → tick at a deadline: [`GRACE_PERIODS`] after a sample tick (one period plus
//!   grace, so an AHRS a little slower than the loop, or late, does not race its own timeout),
//!   then on a grid of one control period from that deadline while no sample wakes the loop
//!   before the next deadline. A silent or dead AHRS therefore leaves the loop ticking at the
//!   control rate, and the core's IMU staleness check and failsafe run exactly as on the grid;
//!   a publisher that does not notify has its samples used by the deadline ticks.
//!
//! The lateness a tick records ([`Next::Tick::reference_ns`]): against the sample's
//! publication stamp (or the earliest moment the gap allowed, if later) for a sample tick,
//! against the deadline for a deadline tick. `dt` handed to the core is, in both modes, the
//! measured time since the previous tick.

use crate::params::{Allowed, Get, Param};

/// `loop.wake`: what starts a control tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Wake {
    /// On the IMU publisher's wake-up, with the deadline as a fallback (see the module).
    #[default]
    ImuEvent,
    /// On absolute deadlines `ngc.rates.control_hz` apart, whatever the IMU does.
    Grid,
}

impl Wake {
    /// The word in the config file.
    pub fn name(self) -> &'static str {
        match self {
            Wake::ImuEvent => "imu_event",
            Wake::Grid => "grid",
        }
    }

    /// What the published loop lateness is measured against, for the log.
    pub fn lateness_reference(self) -> &'static str {
        match self {
            Wake::ImuEvent => {
                "the IMU sample's publication (deadline ticks: their deadline, one control \
                 period apart while no sample comes)"
            }
            Wake::Grid => "the fixed grid's absolute deadlines",
        }
    }
}

/// `[loop]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopConfig {
    #[serde(default)]
    pub wake: Wake,
}

/// Every key of `[loop]` (validation and the README's reference).
pub const PARAMS: &[Param<LoopConfig>] = &[Param {
    key: "wake",
    unit: "",
    allowed: &[Allowed::Rule("`imu_event` or `grid`")],
    meaning: "what starts a control tick: `imu_event` = the IMU publisher's iceoryx2 wake-up on \
              `<prefix>/imu` (at most one tick per half control period; without a sample, a \
              deadline 1.5 periods after the last sample tick, then one period apart), `grid` = \
              absolute deadlines 1/control_hz apart. Chosen by measurement (README, \
              \"Waking the tick on the IMU sample\"): the daemon's sample → tick p50 / p99 \
              0.15 / 0.92 ms woken, 4.8 / 9.9 ms on the grid",
    get: Get::Other,
}];

impl LoopConfig {
    /// Checks every value against [`PARAMS`] (the words themselves are serde's).
    pub fn validate(&self) -> Result<(), String> {
        crate::params::check(PARAMS, self).map_err(|v| v.message("loop."))
    }
}

/// Shortest time between two ticks started by samples, in control periods.
pub const MIN_GAP_PERIODS: f64 = 0.5;
/// Deadline after a sample tick when no next sample comes, in control periods.
pub const GRACE_PERIODS: f64 = 1.5;

/// Why a tick runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cause {
    /// A new IMU sample is held.
    Sample,
    /// No sample came by the deadline.
    Deadline,
}

/// What the control thread does next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Next {
    /// Tick now; its lateness is measured from `reference_ns`.
    Tick { cause: Cause, reference_ns: u64 },
    /// A sample is held but the gap since the last tick is too short: sleep until `until_ns`.
    Sleep { until_ns: u64 },
    /// Wait for a wake-up, at most until `until_ns` (the deadline).
    Wait { until_ns: u64 },
}

/// The event mode's schedule (times: `CLOCK_MONOTONIC` ns).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EventSchedule {
    period_ns: u64,
    min_gap_ns: u64,
    grace_ns: u64,
    last_tick_ns: u64,
    deadline_ns: u64,
}

impl EventSchedule {
    /// A schedule for a loop of `period_ns`, started at `start_ns` (as if a sample tick ran then).
    pub fn new(period_ns: u64, start_ns: u64) -> EventSchedule {
        let of = |periods: f64| (period_ns as f64 * periods).round() as u64;
        let grace_ns = of(GRACE_PERIODS);
        EventSchedule {
            period_ns,
            min_gap_ns: of(MIN_GAP_PERIODS),
            grace_ns,
            last_tick_ns: start_ns,
            deadline_ns: start_ns + grace_ns,
        }
    }

    /// The deadline of the next tick if no sample comes, ns.
    pub fn deadline_ns(&self) -> u64 {
        self.deadline_ns
    }

    /// What to do at `now_ns`, `held_stamp_ns` being the publication stamp of a new sample
    /// received since the last tick (`None`: none).
    pub fn next(&self, now_ns: u64, held_stamp_ns: Option<u64>) -> Next {
        let earliest_ns = self.last_tick_ns + self.min_gap_ns;
        match held_stamp_ns {
            // The deadline first: a sample found only at the deadline (its publisher does not
            // notify, or notified late) keeps the loop on the grid.
            _ if now_ns >= self.deadline_ns => Next::Tick {
                cause: Cause::Deadline,
                reference_ns: self.deadline_ns,
            },
            Some(stamp_ns) if now_ns >= earliest_ns => Next::Tick {
                cause: Cause::Sample,
                reference_ns: stamp_ns.max(earliest_ns),
            },
            Some(_) => Next::Sleep {
                until_ns: earliest_ns,
            },
            None => Next::Wait {
                until_ns: self.deadline_ns,
            },
        }
    }

    /// Records that a tick for `cause` started at `now_ns`.
    pub fn ticked(&mut self, now_ns: u64, cause: Cause) {
        self.deadline_ns = match cause {
            Cause::Sample => now_ns + self.grace_ns,
            // The grid from the missed deadline; after a stall, no burst of catch-up ticks.
            Cause::Deadline => (self.deadline_ns + self.period_ns).max(now_ns + self.min_gap_ns),
        };
        self.last_tick_ns = now_ns;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: u64 = 10_000_000;

    /// Runs the schedule against samples published at `stamps` (arriving at once, with a
    /// wake-up), for `until_ns`, the thread waking exactly when told; returns (tick time, cause,
    /// sample used).
    fn simulate(stamps: &[u64], until_ns: u64) -> Vec<(u64, Cause, Option<u64>)> {
        simulate_with(stamps, until_ns, true)
    }

    /// As [`simulate`]; `notifies` false: the publisher sends no wake-up (a wait lasts until
    /// its deadline).
    fn simulate_with(
        stamps: &[u64],
        until_ns: u64,
        notifies: bool,
    ) -> Vec<(u64, Cause, Option<u64>)> {
        let mut s = EventSchedule::new(P, 0);
        let (mut now, mut next_sample, mut held) = (0u64, 0usize, None::<u64>);
        let mut ticks = Vec::new();
        while now < until_ns {
            while next_sample < stamps.len() && stamps[next_sample] <= now {
                held = Some(stamps[next_sample]);
                next_sample += 1;
            }
            match s.next(now, held) {
                Next::Tick { cause, .. } => {
                    ticks.push((now, cause, held.take()));
                    s.ticked(now, cause);
                }
                Next::Sleep { until_ns } => now = until_ns,
                Next::Wait { until_ns } if notifies => {
                    now = stamps
                        .get(next_sample)
                        .map_or(until_ns, |&t| t.min(until_ns))
                }
                Next::Wait { until_ns } => now = until_ns,
            }
        }
        ticks
    }

    #[test]
    fn every_sample_starts_one_tick_on_its_arrival() {
        // An AHRS at 10.037 ms, a little slower than the loop: no deadline tick in between.
        let stamps: Vec<u64> = (1..=200).map(|k| k * 10_037_000).collect();
        let ticks = simulate(&stamps, 200 * 10_037_000 + 1);
        assert_eq!(ticks.len(), 200);
        for (k, (at, cause, used)) in ticks.iter().enumerate() {
            assert_eq!(
                (*cause, *used, *at),
                (Cause::Sample, Some(stamps[k]), stamps[k])
            );
        }
    }

    #[test]
    fn a_silent_imu_leaves_the_loop_on_a_grid_one_period_apart() {
        let stamps = [P, 2 * P];
        let ticks = simulate(&stamps, 202 * P);
        let deadline: Vec<u64> = ticks
            .iter()
            .filter(|t| t.1 == Cause::Deadline)
            .map(|t| t.0)
            .collect();
        // 1.5 periods after the last sample tick, then every period, no drift.
        assert_eq!(deadline[0], 2 * P + P * 3 / 2);
        for (k, at) in deadline.iter().enumerate() {
            assert_eq!(*at, deadline[0] + k as u64 * P);
        }
        assert_eq!(deadline.len(), 199);
        // The IMU's return: its first sample starts a tick (at least half a period after the
        // last deadline tick, before the next deadline).
        let mut s = EventSchedule::new(P, 0);
        s.ticked(3 * P / 2, Cause::Deadline);
        assert_eq!(s.deadline_ns(), 5 * P / 2);
        let back = 3 * P / 2 + 3 * P / 10;
        assert_eq!(s.next(back, Some(back)), Next::Sleep { until_ns: 2 * P });
        assert_eq!(
            s.next(2 * P, Some(back)),
            Next::Tick {
                cause: Cause::Sample,
                reference_ns: 2 * P
            }
        );
    }

    #[test]
    fn samples_without_wake_ups_are_used_on_the_grid_one_period_apart() {
        let stamps: Vec<u64> = (1..=300).map(|k| k * 10_037_000).collect();
        let ticks = simulate_with(&stamps, 300 * P, false);
        assert!(ticks.iter().all(|t| t.1 == Cause::Deadline), "{ticks:?}");
        assert!(ticks.windows(2).all(|w| w[1].0 - w[0].0 == P), "{ticks:?}");
        assert!(ticks.len() >= 298, "{} ticks", ticks.len());
    }

    #[test]
    fn a_flood_of_samples_is_capped_at_one_tick_per_half_period() {
        // Four times the loop's rate.
        let stamps: Vec<u64> = (1..=400).map(|k| k * P / 4).collect();
        let ticks = simulate(&stamps, 100 * P);
        assert!(
            ticks.windows(2).all(|w| w[1].0 - w[0].0 >= P / 2),
            "{ticks:?}"
        );
        assert!(ticks.len() <= 201, "{} ticks", ticks.len());
        assert!(ticks.iter().all(|t| t.1 == Cause::Sample && t.2.is_some()));
    }

    #[test]
    fn a_stall_does_not_burst_deadline_ticks() {
        let mut s = EventSchedule::new(P, 0);
        s.ticked(P * 3 / 2, Cause::Deadline);
        // Woken 30 periods late.
        let now = 32 * P;
        assert_eq!(
            s.next(now, None),
            Next::Tick {
                cause: Cause::Deadline,
                reference_ns: P * 5 / 2
            }
        );
        s.ticked(now, Cause::Deadline);
        assert_eq!(s.deadline_ns(), now + P / 2);
    }

    #[test]
    fn the_lateness_of_a_sample_tick_is_from_its_stamp_or_the_earliest_allowed_tick() {
        let s = EventSchedule::new(P, 0);
        let late = |n: Next| match n {
            Next::Tick { reference_ns, .. } => reference_ns,
            other => panic!("{other:?}"),
        };
        assert_eq!(late(s.next(8 * P / 10, Some(7 * P / 10))), 7 * P / 10);
        // Published before the gap had passed: measured from the end of the gap.
        assert_eq!(late(s.next(8 * P / 10, Some(P / 10))), P / 2);
    }

    #[test]
    fn the_words_parse_and_the_default_is_the_event() {
        let t: LoopConfig = toml::from_str("wake = \"grid\"").unwrap();
        assert_eq!(t.wake, Wake::Grid);
        let t: LoopConfig = toml::from_str("").unwrap();
        assert_eq!(t.wake, Wake::ImuEvent);
        assert!(toml::from_str::<LoopConfig>("wake = \"timer\"").is_err());
        assert_eq!(Wake::ImuEvent.name(), "imu_event");
        assert!(t.validate().is_ok());
    }
}
