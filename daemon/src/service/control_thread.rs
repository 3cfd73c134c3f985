//! The real-time control thread: every `1 / ngc.rates.control_hz` seconds, on an absolute
//! `CLOCK_MONOTONIC` deadline, it reads the encoders and the newest IMU sample, answers pending
//! operator commands, steps the [`Core`], hands the duties to the serial link and, at the state
//! rate, publishes the vehicle state and any events.
//!
//! The IMU subscriber and the command server live on this thread (iceoryx2 ports are not
//! `Send`); states and events go to the [publisher thread](crate::service::publisher_thread),
//! because iceoryx2 0.10 allocates for every sample it publishes (`daemon/tests/bus_alloc.rs`).
//! So the steady-state tick allocates nothing: the link status is copied field by field, events
//! go through a fixed buffer, the encoder reader reuses its buffer, the duty and bus hand-overs
//! are bounded channels (only a mission upload allocates, in the core). Reclaiming the ports of
//! dead monitors (which allocates a lot) is the shell's housekeeping task, not this thread's.
//! On the way out, always: duties zero, one final state published.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use iceoryx2::service::Service;
use tokio::sync::watch;

use crate::bus::daemon_side::DaemonInputs;
use crate::bus::messages::CommandRequest;
use crate::ngc::{Command, Core, CoreInput, EncoderReading, ImuMeasurement, Telemetry};
use crate::sabertooth::link::{DutySender, LinkStatus, MotorDuties};
use crate::time::{monotonic_ns, sleep_until_ns};
use crate::service::config::DaemonConfig;
use crate::service::encoder_file::EncoderFile;
use crate::service::loop_stats::LoopStats;
use crate::service::publisher_thread::{Outgoing, PublisherThread};
use crate::service::state::{self, LinkSnapshot};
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
pub fn run<S: Service + 'static>(
    cfg: &DaemonConfig,
    duties: DutySender,
    link_status: watch::Receiver<LinkStatus>,
    shared: Arc<Shared>,
    ready: impl FnOnce(),
) -> Result<(), ControlError> {
    cfg.realtime.apply_to_current_thread();
    let mut control = ControlLoop::<S>::open(cfg, duties, link_status)?;
    ready();
    let period_ns = control.period_ns;
    let mut deadline_ns = monotonic_ns();
    while !shared.shutdown.load(Ordering::Acquire) {
        deadline_ns += period_ns;
        sleep_until_ns(deadline_ns);
        let woke_ns = monotonic_ns();
        control
            .stats
            .record(woke_ns.saturating_sub(deadline_ns), period_ns);
        if woke_ns > deadline_ns + 10 * period_ns {
            // Far behind (suspended, debugger): skip missed ticks instead of bursting.
            deadline_ns = woke_ns;
        }
        control.tick(woke_ns);
        shared.last_tick_ns.store(monotonic_ns(), Ordering::Release);
    }
    control.finish(monotonic_ns());
    Ok(())
}

/// One daemon's control loop state (the imperative part around the core).
pub struct ControlLoop<S: Service> {
    cfg: DaemonConfig,
    bus: DaemonInputs<S>,
    publisher: PublisherThread,
    core: Core,
    duties: DutySender,
    link_status: watch::Receiver<LinkStatus>,
    fin_encoder: EncoderFile,
    tail_encoder: EncoderFile,
    period_ns: u64,
    state_every_ticks: u64,
    ticks: u64,
    stats: LoopStats,
    last_imu: Option<ImuMeasurement>,
    last_tick_s: Option<f64>,
    previous: Telemetry,
    previous_link: LinkState,
    fin_read_ok: bool,
    tail_read_ok: bool,
}

impl<S: Service + 'static> ControlLoop<S> {
    pub fn open(
        cfg: &DaemonConfig,
        duties: DutySender,
        link_status: watch::Receiver<LinkStatus>,
    ) -> Result<ControlLoop<S>, ControlError> {
        match crate::bus::node::cleanup_stale_resources::<S>() {
            Ok(report) if report.cleaned > 0 || report.failed > 0 => {
                tracing::info!(?report, "cleaned shared memory left by dead processes")
            }
            Ok(_) => {}
            Err(e) => tracing::warn!("stale shared-memory cleanup failed: {e}"),
        }
        let bus = DaemonInputs::<S>::open(&cfg.bus.prefix, &cfg.bus.node_name)?;
        let publisher = PublisherThread::start::<S>(&cfg.bus.prefix, &cfg.bus.node_name)?;
        let core = Core::new(&cfg.ngc)?;
        let control_hz = cfg.ngc.rates.control_hz;
        let period_ns = (1e9 / control_hz).round() as u64;
        let state_every_ticks = (control_hz / cfg.bus.state_rate_hz).round().max(1.0) as u64;
        let previous = core.last_output().telemetry;
        Ok(ControlLoop {
            fin_encoder: EncoderFile::new(&cfg.encoder_files.fin_count_path),
            tail_encoder: EncoderFile::new(&cfg.encoder_files.tail_count_path),
            cfg: cfg.clone(),
            bus,
            publisher,
            core,
            duties,
            link_status,
            period_ns,
            state_every_ticks,
            ticks: 0,
            stats: LoopStats::default(),
            last_imu: None,
            last_tick_s: None,
            previous,
            previous_link: LinkState::Connecting,
            fin_read_ok: true,
            tail_read_ok: true,
        })
    }

    /// Loop statistics so far.
    pub fn stats(&self) -> &LoopStats {
        &self.stats
    }

    /// The link's state and read-backs, copied out without allocating.
    fn link_snapshot(&self) -> LinkSnapshot {
        let status = self.link_status.borrow();
        LinkSnapshot::from_status(
            &status,
            self.cfg.motors.fin_channel,
            self.cfg.motors.tail_channel,
        )
    }

    /// One control period at `now_ns`.
    pub fn tick(&mut self, now_ns: u64) {
        let now_s = now_ns as f64 * 1e-9;
        let dt_s = self
            .last_tick_s
            .map_or(1.0 / self.cfg.ngc.rates.control_hz, |t| now_s - t);
        self.last_tick_s = Some(now_s);

        match self.bus.latest_imu() {
            Ok(Some(sample)) => {
                self.last_imu = Some(ImuMeasurement {
                    stamp_s: sample.stamp_ns as f64 * 1e-9,
                    heading_rad: sample.heading_rad,
                    yaw_rate_rad_s: sample.yaw_rate_rad_s,
                    valid: sample.is_usable(),
                })
            }
            Ok(None) => {}
            // The core sees no new sample and raises IMU stale after its timeout.
            Err(e) => tracing::warn!("IMU receive failed: {e}"),
        }
        let fin = read_encoder(&mut self.fin_encoder, &mut self.fin_read_ok);
        let tail = read_encoder(&mut self.tail_encoder, &mut self.tail_read_ok);
        let link = self.link_snapshot();

        let core = &mut self.core;
        if let Err(e) = self.bus.serve_commands(|request: &CommandRequest| {
            let outcome = state::core_command(request).and_then(|command| core.command(command));
            match &outcome {
                Ok(()) => tracing::info!(kind = ?request.kind(), "command accepted"),
                Err(r) => tracing::warn!(kind = ?request.kind(), reason = r.reason.name(), "command rejected: {}", r.message),
            }
            state::reply(now_ns, outcome, request)
        }) {
            tracing::warn!("command service failed: {e}");
        }

        let input = CoreInput {
            now_s,
            imu: self.last_imu,
            fin_encoder: fin,
            tail_encoder: tail,
            link_up: link.state == LinkState::Up,
            battery_v: link.battery_v,
            driver_temperature_c: link.hottest_temperature_c(),
        };
        let out = self.core.step(&input, dt_s);
        self.duties
            .set_duties(self.cfg.channel_duties(out.fin_duty, out.tail_duty));
        self.ticks += 1;
        self.publish(now_ns, &out.telemetry, &link);
    }

    fn publish(&mut self, now_ns: u64, tel: &Telemetry, link: &LinkSnapshot) {
        let events =
            state::events_between(now_ns, &self.previous, tel, self.previous_link, link.state);
        for event in events.as_slice() {
            log_event(event);
            self.publisher.send(Outgoing::Event(*event));
        }
        self.previous = *tel;
        self.previous_link = link.state;
        if self.ticks.is_multiple_of(self.state_every_ticks) {
            let vehicle = state::vehicle_state(now_ns, tel, link, &self.stats, self.period_ns);
            self.publisher.send(Outgoing::State(vehicle));
        }
    }

    /// The way out: stop commanded, motors zero, a final state published.
    pub fn finish(&mut self, now_ns: u64) {
        let _ = self.core.command(Command::Stop);
        self.duties.set_duties(MotorDuties::STOP);
        let link = self.link_snapshot();
        let mut tel = self.core.last_output().telemetry;
        tel.mode = self.core.mode();
        tel.fin_duty = 0.0;
        tel.tail_duty = 0.0;
        self.ticks = 0; // force the state out
        self.publish(now_ns, &tel, &link);
        // Publish everything queued before the daemon exits.
        self.publisher.finish();
        tracing::info!(
            ticks = self.stats.ticks,
            overruns = self.stats.overruns,
            "control loop stopped"
        );
    }
}

fn read_encoder(file: &mut EncoderFile, was_ok: &mut bool) -> EncoderReading {
    match file.read_count() {
        Ok(count) => {
            if !*was_ok {
                tracing::info!(path = %file.path().display(), "encoder readable again");
            }
            *was_ok = true;
            EncoderReading::Count(count)
        }
        Err(e) => {
            if *was_ok {
                tracing::error!("{e}");
            }
            *was_ok = false;
            EncoderReading::ReadError
        }
    }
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
