//! The control loop, generic over its [world](crate::service::world::ControlWorld), and
//! scomberd's real-time thread that drives it.
//!
//! [`ControlLoop::tick`] is one control period at a given `now`: read the encoders and the
//! newest IMU sample, answer pending operator commands, step the [`Core`], hand the duties to
//! the serial link and, at the state rate, publish the vehicle state and any events. It reads no
//! clock: [`run`] hands it `CLOCK_MONOTONIC` when the IMU sample's wake-up or a deadline
//! starts the tick (`loop.wake`, [`crate::service::wake`]; scomberd, against the vehicle or
//! `scomber-plant hil`); the plant's lockstep hands it simulated time on its fixed steps. The tick
//! allocates nothing in steady state (only a mission upload does, in the core); what the world
//! must guarantee for that is in [`crate::service::bus_world`]. On the way out, always: duties
//! zero, one final state published.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use std::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::FileDescriptorBased;
use iceoryx2::service::Service;
use tokio::sync::watch;

use crate::bus::messages::CommandRequest;
use crate::ngc::config::Reaction;
use crate::ngc::{Command, Core, CoreInput, ImuMeasurement, Telemetry};
use crate::sabertooth::link::{DutySender, LinkStatus, MotorDuties};
use crate::service::bus_world::BusWorld;
use crate::service::command_log::{Admit, RepeatLimiter};
use crate::service::config::DaemonConfig;
use crate::service::loop_stats::LoopStats;
use crate::service::state::{self, LinkSnapshot};
use crate::service::wake::{EventSchedule, Next, Wake};
use crate::service::world::ControlWorld;
use crate::time::{monotonic_ns, sleep_until_ns};
use crate::vocabulary::LinkState;

/// What the control thread and the service's async side share.
#[derive(Debug, Default)]
pub struct Shared {
    /// Set by the shell on SIGTERM/SIGINT; the loop ends at its next tick.
    pub shutdown: AtomicBool,
    /// `CLOCK_MONOTONIC` ns of the last completed tick (0 before the first): the watchdog pings
    /// systemd only while this is fresh.
    pub last_tick_ns: AtomicU64,
}

/// Why the control thread could not start or had to stop.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    #[error("vehicle bus: {0}")]
    Bus(#[from] crate::bus::error::BusError),
    #[error("control core: {0}")]
    Core(#[from] crate::ngc::ConfigError),
}

/// The thread's body. `ready` is called once the bus is open and the loop is about to run.
/// `loop.wake` decides what starts each tick ([`crate::service::wake`]).
pub fn run<S: Service + 'static>(
    cfg: &DaemonConfig,
    duties: DutySender,
    link_status: watch::Receiver<LinkStatus>,
    shared: Arc<Shared>,
    ready: impl FnOnce(),
) -> Result<(), ControlError>
where
    Listener<S>: FileDescriptorBased,
{
    cfg.realtime.apply_to_current_thread();
    let mut control = ControlLoop::<BusWorld<S>>::open(cfg, duties, link_status)?;
    let wake = cfg.control_loop.wake;
    if wake == Wake::ImuEvent {
        control.world_mut().attach_imu_listener()?;
    }
    tracing::info!(
        wake = wake.name(),
        "control ticks start on {}; loop lateness is measured against {}",
        match wake {
            Wake::ImuEvent => "the IMU sample's wake-up (deadline fallback)",
            Wake::Grid => "the fixed grid",
        },
        wake.lateness_reference()
    );
    ready();
    match wake {
        Wake::Grid => run_on_grid(&mut control, &shared),
        Wake::ImuEvent => run_on_imu_events(&mut control, &shared),
    }
    control.finish(monotonic_ns());
    Ok(())
}

/// Ticks on absolute deadlines one period apart.
fn run_on_grid<S: Service>(control: &mut ControlLoop<BusWorld<S>>, shared: &Shared) {
    let period_ns = control.period_ns;
    let mut deadline_ns = monotonic_ns();
    while !shared.shutdown.load(Ordering::Acquire) {
        deadline_ns += period_ns;
        sleep_until_ns(deadline_ns);
        let woke_ns = monotonic_ns();
        control.record_lateness(woke_ns.saturating_sub(deadline_ns));
        if woke_ns > deadline_ns + 10 * period_ns {
            // Far behind (suspended, debugger): skip missed ticks instead of bursting.
            deadline_ns = woke_ns;
        }
        control.tick(woke_ns);
        shared.last_tick_ns.store(monotonic_ns(), Ordering::Release);
    }
}

/// Ticks on each new IMU sample's wake-up, as [`EventSchedule`] says.
fn run_on_imu_events<S: Service>(control: &mut ControlLoop<BusWorld<S>>, shared: &Shared) {
    let mut schedule = EventSchedule::new(control.period_ns, monotonic_ns());
    // Right after a tick nothing is held (the tick took the newest sample; one published since
    // has its wake-up pending), so the wait needs no poll first.
    let mut just_ticked = false;
    while !shared.shutdown.load(Ordering::Acquire) {
        // Polled before `now` is read, so a held sample is never stamped after `now`.
        let held = if just_ticked {
            None
        } else {
            control.world_mut().poll_imu_stamp()
        };
        let now_ns = monotonic_ns();
        just_ticked = false;
        match schedule.next(now_ns, held) {
            Next::Tick {
                cause,
                reference_ns,
            } => {
                control.record_lateness(now_ns.saturating_sub(reference_ns));
                control.tick(now_ns);
                schedule.ticked(now_ns, cause);
                shared.last_tick_ns.store(monotonic_ns(), Ordering::Release);
                just_ticked = true;
            }
            Next::Sleep { until_ns } => sleep_until_ns(until_ns),
            Next::Wait { until_ns } => control
                .world_mut()
                .wait_imu(Duration::from_nanos(until_ns.saturating_sub(now_ns))),
        }
    }
}

/// One daemon's control loop: the core plus command serving, encoder reading and state
/// translation, over the world `W`.
pub struct ControlLoop<W: ControlWorld> {
    cfg: DaemonConfig,
    world: W,
    core: Core,
    period_ns: u64,
    state_every_ticks: u64,
    ticks: u64,
    stats: LoopStats,
    last_imu: Option<ImuMeasurement>,
    last_tick_ns: Option<u64>,
    previous: Telemetry,
    previous_link: LinkState,
    command_log: RepeatLimiter,
}

impl<S: Service + 'static> ControlLoop<BusWorld<S>> {
    /// scomberd's loop: the bus, the counter files and the serial link's thread.
    pub fn open(
        cfg: &DaemonConfig,
        duties: DutySender,
        link_status: watch::Receiver<LinkStatus>,
    ) -> Result<ControlLoop<BusWorld<S>>, ControlError> {
        let world = BusWorld::<S>::open(cfg, duties, link_status)?;
        Ok(ControlLoop::new(cfg, world)?)
    }
}

impl<W: ControlWorld> ControlLoop<W> {
    /// A loop for a validated configuration over `world`.
    pub fn new(cfg: &DaemonConfig, world: W) -> Result<ControlLoop<W>, crate::ngc::ConfigError> {
        let core = Core::new(&cfg.ngc)?;
        let control_hz = cfg.ngc.rates.control_hz;
        let period_ns = (1e9 / control_hz).round() as u64;
        let state_every_ticks = (control_hz / cfg.bus.state_rate_hz).round().max(1.0) as u64;
        let previous = core.last_output().telemetry;
        Ok(ControlLoop {
            cfg: cfg.clone(),
            world,
            core,
            period_ns,
            state_every_ticks,
            ticks: 0,
            stats: LoopStats::default(),
            last_imu: None,
            last_tick_ns: None,
            previous,
            previous_link: LinkState::Connecting,
            command_log: RepeatLimiter::default(),
        })
    }

    /// Loop statistics so far.
    pub fn stats(&self) -> &LoopStats {
        &self.stats
    }

    /// Records how late a tick woke after its deadline, ns.
    pub fn record_lateness(&mut self, late_ns: u64) {
        self.stats.record(late_ns, self.period_ns);
    }

    /// The control period, ns.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// The core (read-only: commands go through [`ControlLoop::serve_commands`]).
    pub fn core(&self) -> &Core {
        &self.core
    }

    /// Puts the core's dead reckoning at a known position, m (see [`Core::set_position`]).
    pub fn set_position(&mut self, x_m: f64, y_m: f64) -> Result<(), crate::ngc::Rejection> {
        self.core.set_position(x_m, y_m)
    }

    pub fn world(&self) -> &W {
        &self.world
    }

    pub fn world_mut(&mut self) -> &mut W {
        &mut self.world
    }

    /// Answers the world's pending operator requests at `now_ns` (each tick does this; a
    /// harness may call it between ticks to get its replies at once).
    pub fn serve_commands(&mut self, now_ns: u64) {
        let core = &mut self.core;
        let log = &mut self.command_log;
        self.world.serve_commands(&mut |request: &CommandRequest| {
            let outcome = state::core_command(request).and_then(|command| core.command(command));
            let key = (request.kind, outcome.as_ref().map_or_else(|r| r.reason as u32, |()| 0));
            if let Admit::Log { suppressed_before } = log.admit(key, now_ns) {
                if suppressed_before > 0 {
                    tracing::info!(suppressed = suppressed_before, "identical command outcomes not logged");
                }
                match &outcome {
                    Ok(()) => tracing::info!(kind = ?request.kind(), "command accepted"),
                    Err(r) => tracing::warn!(kind = ?request.kind(), reason = r.reason.name(), "command rejected: {}", r.message),
                }
            }
            state::reply(now_ns, outcome, request)
        });
        if let Some(((kind, reason), suppressed)) = self.command_log.expired(now_ns) {
            tracing::info!(
                kind = ?crate::bus::messages::CommandKind::from_u32(kind),
                reason,
                suppressed,
                "repeats of the last logged command outcome not logged"
            );
        }
    }

    /// One control period at `now_ns` (monotonic, the clock of the IMU stamps).
    pub fn tick(&mut self, now_ns: u64) {
        let now_s = now_ns as f64 * 1e-9;
        let dt_s = self
            .last_tick_ns
            .map_or(1.0 / self.cfg.ngc.rates.control_hz, |t| {
                now_ns.saturating_sub(t) as f64 * 1e-9
            });
        self.last_tick_ns = Some(now_ns);

        if let Some(sample) = self.world.latest_imu() {
            self.last_imu = Some(sample);
        }
        let (fin, tail) = self.world.read_encoders();
        let link = self.world.link();
        self.serve_commands(now_ns);

        if let Some((publishers, received)) = self.world.imu_feed() {
            self.core.observe_imu_feed(now_s, publishers, received);
        }
        let input = CoreInput {
            now_s,
            imu: self.last_imu,
            position_fix: self.world.latest_position_fix(),
            fin_encoder: fin,
            tail_encoder: tail,
            link_up: link.state.is_up(),
            battery_v: link.battery_v,
            driver_temperature_c: link.hottest_temperature_c(),
        };
        let out = self.core.step(&input, dt_s);
        if out.telemetry.loop_overrun_s > 0.0 {
            self.log_overrun(&out.telemetry);
        }
        self.world
            .set_duties(self.cfg.channel_duties(out.fin_duty, out.tail_duty));
        self.ticks += 1;
        self.publish(now_ns, &out.telemetry, &link);
    }

    /// The core's decision after a stall, said once, at warn.
    fn log_overrun(&self, tel: &Telemetry) {
        let stall_ms = tel.loop_overrun_s * 1e3;
        let limit_ms = self.cfg.ngc.rates.max_step_s * 1e3;
        match self.cfg.ngc.failsafe.loop_overrun {
            Reaction::Warn => tracing::warn!(
                stall_ms,
                limit_ms,
                fin_hz = tel.fin_hz_measured,
                tail_hz = tel.tail_hz_measured,
                "loop overrun: speed loops restarted from the measured speeds"
            ),
            Reaction::Failsafe => tracing::warn!(
                stall_ms,
                limit_ms,
                "loop overrun: entering failsafe (an operator command restarts the vehicle)"
            ),
        }
    }

    fn publish(&mut self, now_ns: u64, tel: &Telemetry, link: &LinkSnapshot) {
        let events =
            state::events_between(now_ns, &self.previous, tel, self.previous_link, link.state);
        for event in events.as_slice() {
            log_event(event);
            self.world.publish_event(event);
        }
        self.previous = *tel;
        self.previous_link = link.state;
        if self.ticks.is_multiple_of(self.state_every_ticks) {
            let vehicle = state::vehicle_state(now_ns, tel, link, &self.stats);
            self.world.publish_state(&vehicle);
        }
    }

    /// The way out: stop commanded, motors zero, a final state published.
    pub fn finish(&mut self, now_ns: u64) {
        let _ = self.core.command(Command::Stop);
        self.world.set_duties(MotorDuties::STOP);
        let link = self.world.link();
        let tel = stopped(self.core.last_output().telemetry, self.core.mode());
        self.ticks = 0; // force the state out
        self.publish(now_ns, &tel, &link);
        // Publish everything queued before the daemon exits.
        self.world.flush();
        tracing::info!(
            ticks = self.stats.ticks,
            overruns = self.stats.overruns,
            "control loop stopped"
        );
    }
}

/// `tel` with every commanded quantity saying stopped (the final state on the way out): duties
/// and commanded frequencies zero, the fin drive disengaged. Measured quantities stay as they were.
fn stopped(mut tel: Telemetry, mode: crate::vocabulary::Mode) -> Telemetry {
    tel.mode = mode;
    tel.fin_duty = 0.0;
    tel.tail_duty = 0.0;
    tel.fin_hz_commanded = 0.0;
    tel.tail_hz_commanded = 0.0;
    tel.fin_engaged = false;
    tel.fin_direction = crate::vocabulary::FinDirection::Parked;
    tel
}

fn log_event(event: &crate::bus::messages::Event) {
    use crate::bus::messages::EventKind;
    use crate::vocabulary::{Fault, Mode};
    let fault_name = || {
        Fault::ALL
            .into_iter()
            .find(|f| *f as u32 == event.fault_bit)
            .map_or("unknown", |f| f.name())
    };
    let mode_name = |v: i64| {
        u32::try_from(v)
            .ok()
            .and_then(Mode::from_u32)
            .map_or("unknown", |m| m.name())
    };
    match event.kind() {
        Some(EventKind::FaultRaised) => tracing::warn!(fault = fault_name(), "fault raised"),
        Some(EventKind::FaultCleared) => tracing::info!(fault = fault_name(), "fault cleared"),
        Some(EventKind::ModeChanged) => {
            tracing::info!(
                from = mode_name(event.old_value),
                to = mode_name(event.new_value),
                "mode changed"
            )
        }
        Some(kind) => tracing::info!(
            event = kind.name(),
            old = event.old_value,
            new = event.new_value,
            "event"
        ),
        None => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vocabulary::{FinDirection, Mode};

    #[test]
    fn the_final_state_says_stopped_in_every_commanded_field() {
        let driving = Telemetry {
            mode: Mode::HeadingHold,
            fin_hz_commanded: -3.0,
            fin_hz_measured: 2.9,
            tail_hz_commanded: 1.5,
            tail_hz_measured: 1.4,
            fin_duty: -0.6,
            tail_duty: 0.4,
            fin_engaged: true,
            fin_direction: FinDirection::Starboard,
            ..Telemetry::default()
        };
        let s = state::vehicle_state(
            1,
            &stopped(driving, Mode::Idle),
            &LinkSnapshot::default(),
            &LoopStats::default(),
        );
        assert_eq!(s.mode(), Some(Mode::Idle));
        assert_eq!(
            (s.fin_motor_hz_commanded, s.tail_hz_commanded),
            (0.0, 0.0),
            "{s:?}"
        );
        assert_eq!((s.fin_duty, s.tail_duty), (0.0, 0.0), "{s:?}");
        assert_eq!((s.fin_engaged, s.fin_direction), (0, 0), "{s:?}");
        assert!(s.heading_setpoint_rad.is_nan() && s.speed_setpoint_bl_s.is_nan());
        // What was measured is still reported.
        assert_eq!((s.fin_motor_hz_measured, s.tail_hz_measured), (2.9, 1.4));
    }
}
