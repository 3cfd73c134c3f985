//! scomberd's control tick woken by the IMU sample (`loop.wake = "imu_event"`), with the daemon
//! as a real process and the test playing the hardware ([`scomber_rig::hardware::Hardware`]:
//! emulated Sabertooth on a pty, ideal-motor counter files, IMU samples published with
//! `ImuPublisherBus`, which notifies `<prefix>/imu`'s event service after each).
//!
//! The daemon publishes a state every tick (`bus.state_rate_hz = 100`); each names the IMU
//! sample its tick used (`imu_sequence_used`) and the tick's number (`loop_count`). Over states
//! one tick apart, the bookkeeping says how each tick was started: by a new sample (the used
//! sequence advances by exactly one), by a deadline without one (it repeats), or late, or
//! capped, with samples coalesced (it advances by more). No timing is asserted: only how many
//! ticks used how many samples.
//!
//! - the IMU at a period a little longer than the control period (10.6 ms): woken by the
//!   samples, the loop ticks once per sample; on the fixed grid the same IMU leaves about one
//!   tick in 19 without a new sample — the contrast this bookkeeping can tell apart;
//! - the IMU stopped: the loop keeps ticking on its deadline, IMU stale, failsafe, motors
//!   stopped on the wire; back: the ticks follow the samples again;
//! - the IMU at 2.86 times the control rate (3.5 ms; the core's own feed check refuses more than
//!   1.5 × `rates.imu_max_hz` = 300 Hz, rightly): at most one tick per half period, so 1.43
//!   samples per tick on average and none reused (a tick per sample would be 1.0);
//! - throughout, the core is handed the measured `dt` (the AHRS's period and jitter, 3.5–10.6 ms
//!   apart here, 5 ms at the cap): the tail's speed loop tracks its setpoint and no loop overrun
//!   is raised.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use std::time::Duration;

use scomber_daemon::bus::{CommandRequest, VehicleState};
use scomber_daemon::service::config::DaemonConfig;
use scomber_daemon::time::monotonic_ns;
use scomber_daemon::vocabulary::{Fault, Mode};
use scomber_rig::Rig;
use scomber_rig::hardware::Hardware;

/// Every bus round-trip and state wait.
const TIMEOUT: Duration = Duration::from_secs(30);
/// Scheduling allowance on the configured IMU staleness (a loaded 2-core machine).
const SLACK: Duration = Duration::from_millis(1500);
/// States collected per phase (~3 s at 100 Hz).
const STATES: usize = 300;

struct Fixture {
    rig: Rig,
    hw: Hardware,
    cfg: DaemonConfig,
}

impl Fixture {
    /// A daemon with `loop.wake = wake`, publishing a state per tick, against the hardware
    /// player with its IMU at `imu_period_ns`; in heading hold with both motors running.
    fn start(tag: &str, wake: &str, imu_period_ns: u64) -> Fixture {
        let rig = Rig::with_bus_and_config(
            tag,
            "bus",
            "state_rate_hz = 100.0",
            &format!("\n[loop]\nwake = {wake:?}\n"),
        );
        let cfg = scomber_plant::hil::SimConfig::load(&rig.config)
            .expect("rig config is valid")
            .daemon;
        assert_eq!(cfg.bus.state_rate_hz, cfg.ngc.rates.control_hz);
        let hw = Hardware::start(&rig);
        hw.set(|c| c.imu_period_ns = imu_period_ns);
        let mut f = Fixture { rig, hw, cfg };
        f.rig.start_daemon();
        f.rig
            .command(CommandRequest::set_speed(0.25), Duration::from_secs(5));
        f.rig
            .command(CommandRequest::set_heading(0.5), Duration::from_secs(5));
        let t = monotonic_ns();
        f.rig
            .wait_state(TIMEOUT, "heading hold, tail beating", |s| {
                s.stamp_ns > t && s.mode() == Some(Mode::HeadingHold) && s.tail_hz_measured > 0.5
            });
        f
    }

    /// The next `n` states stamped after `since_ns`.
    fn states(&mut self, n: usize, since_ns: u64) -> Vec<VehicleState> {
        let mut out = Vec::with_capacity(n);
        self.rig.wait_state(TIMEOUT, &format!("{n} states"), |s| {
            if s.stamp_ns > since_ns {
                out.push(*s);
            }
            out.len() >= n
        });
        out
    }
}

/// How the ticks between states one tick apart used the IMU samples.
#[derive(Debug, Default, Clone, Copy)]
struct Bookkeeping {
    /// State pairs one tick apart (no state lost in between).
    ticks: usize,
    /// Ticks that used no new sample.
    reused: usize,
    /// Ticks that used exactly the next sample.
    one: usize,
    /// Ticks whose newest sample was more than one ahead (samples coalesced or skipped).
    coalesced: usize,
    /// Samples the ticks advanced over.
    samples: u64,
}

fn bookkeeping(states: &[VehicleState]) -> Bookkeeping {
    let mut b = Bookkeeping::default();
    for w in states.windows(2) {
        let (a, c) = (&w[0], &w[1]);
        if c.sequence != a.sequence + 1 || c.loop_count != a.loop_count + 1 {
            continue;
        }
        b.ticks += 1;
        let advanced = c.imu_sequence_used.saturating_sub(a.imu_sequence_used);
        b.samples += advanced;
        match advanced {
            0 => b.reused += 1,
            1 => b.one += 1,
            _ => b.coalesced += 1,
        }
    }
    b
}

/// The tail's speed loop tracks its setpoint with the measured `dt`, and no overrun was raised.
fn assert_speed_loop_tracks(states: &[VehicleState], what: &str) {
    let n = states.len() as f64;
    let commanded = states.iter().map(|s| s.tail_hz_commanded).sum::<f64>() / n;
    let measured = states.iter().map(|s| s.tail_hz_measured).sum::<f64>() / n;
    eprintln!("{what}: tail commanded {commanded:.3} Hz, measured {measured:.3} Hz (mean)");
    assert!(commanded > 0.5, "{what}: the tail is driven: {commanded}");
    assert!(
        (measured - commanded).abs() < 0.05 * commanded,
        "{what}: tail measured {measured:.3} Hz against commanded {commanded:.3} Hz"
    );
    for s in states {
        assert!(!s.faults().contains(Fault::LoopOverrun), "{what}: {s:?}");
    }
}

#[test]
fn woken_by_the_samples_the_loop_ticks_once_per_sample_where_the_grid_cannot() {
    // 10.6 ms: the player's 1 ms loop quantises each interval, ±1 ms.
    const IMU_NS: u64 = 10_600_000;
    let mut woken = Fixture::start("wake-follow", "imu_event", IMU_NS);
    let states = woken.states(STATES, monotonic_ns());
    let b = bookkeeping(&states);
    eprintln!("woken by the samples: {b:?}");
    assert!(b.ticks >= STATES * 9 / 10, "states one tick apart: {b:?}");
    // Structurally every tick; the allowance is for a loaded machine (a player or daemon
    // thread held off the CPU for more than half a period).
    assert!(
        b.one * 100 >= b.ticks * 93,
        "at least 93 % of the ticks use exactly the next sample: {b:?}"
    );
    assert!(
        b.reused * 100 <= b.ticks * 2,
        "at most 2 % of the ticks without a new sample: {b:?}"
    );
    assert_speed_loop_tracks(&states, "woken, IMU at 10.6 ms");
    drop(woken);

    // The same IMU on the fixed grid: 10 ms ticks, 10.6 ms samples, so ~5.7 % of the ticks
    // have no new sample whatever the phase.
    let mut grid = Fixture::start("wake-grid", "grid", IMU_NS);
    let states = grid.states(STATES, monotonic_ns());
    let g = bookkeeping(&states);
    eprintln!("on the grid: {g:?}");
    assert!(g.ticks >= STATES * 9 / 10, "states one tick apart: {g:?}");
    assert!(
        g.reused * 100 >= g.ticks * 3,
        "the grid ticks without a new sample (expected ~5.7 %): {g:?}"
    );
}

#[test]
fn a_silent_imu_leaves_the_loop_ticking_on_its_deadline_into_the_failsafe() {
    let mut f = Fixture::start("wake-silent", "imu_event", 10_000_000);
    let stopped_ns = monotonic_ns();
    f.hw.set(|c| c.imu_on = false);
    let stale = Duration::from_secs_f64(f.cfg.ngc.navigation.imu_stale_s);
    let s = f.rig.wait_state(stale + SLACK, "IMU stale, failsafe", |s| {
        s.stamp_ns > stopped_ns
            && s.faults().contains(Fault::ImuStale)
            && s.mode() == Some(Mode::Failsafe)
    });
    assert_eq!(s.tail_duty, 0.0, "tail stopped: {s:?}");
    // The loop keeps ticking without samples: every tick a deadline tick, none using one.
    let states = f.states(100, s.stamp_ns);
    let b = bookkeeping(&states);
    eprintln!("IMU silent: {b:?}");
    assert!(b.ticks >= 90, "states one tick apart: {b:?}");
    assert_eq!(
        (b.reused, b.samples),
        (b.ticks, 0),
        "no tick used a sample: {b:?}"
    );
    let last = states.last().copied().unwrap();
    assert!(last.loop_count >= s.loop_count + 99, "{last:?}");
    assert!(last.faults().contains(Fault::ImuStale), "{last:?}");
    f.hw.wire_since(stopped_ns)
        .iter()
        .rev()
        .find(|w| w.channel == 2)
        .map(|w| assert_eq!(w.duty, 0.0, "the tail's last frame stops it: {w:?}"))
        .expect("a tail frame after the IMU stopped");
    // Back: the ticks follow the samples again.
    let back_ns = monotonic_ns();
    f.hw.set(|c| c.imu_on = true);
    let s = f.rig.wait_state(stale + SLACK, "IMU stale cleared", |s| {
        s.stamp_ns > back_ns && !s.faults().contains(Fault::ImuStale)
    });
    let b = bookkeeping(&f.states(STATES / 2, s.stamp_ns));
    eprintln!("IMU back: {b:?}");
    assert!(
        b.one * 100 >= b.ticks * 90,
        "at least 90 % of the ticks use exactly the next sample again: {b:?}"
    );
}

#[test]
fn an_imu_faster_than_the_loop_is_capped_at_one_tick_per_half_period() {
    let mut f = Fixture::start("wake-flood", "imu_event", 3_500_000);
    let states = f.states(STATES, monotonic_ns());
    let b = bookkeeping(&states);
    eprintln!("IMU at 3.5 ms: {b:?}");
    assert!(b.ticks >= STATES * 9 / 10, "states one tick apart: {b:?}");
    assert!(
        b.reused * 100 <= b.ticks * 2,
        "at most 2 % of the ticks without a new sample: {b:?}"
    );
    // 286 samples a second, at most 200 ticks: 1.43 samples per tick.
    assert!(
        b.samples as f64 >= 1.3 * b.ticks as f64,
        "ticks capped at one per half period: {} samples over {} ticks",
        b.samples,
        b.ticks
    );
    assert_speed_loop_tracks(&states, "woken, IMU at 3.5 ms");
}
