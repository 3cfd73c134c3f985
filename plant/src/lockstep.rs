//! scomberd's own control loop and serial link against the emulated hardware, in simulated
//! time, as fast as the CPU allows.
//!
//! The program under test is the daemon's: [`ControlLoop`] (core, command serving, encoder
//! reading, state and event translation) and [`LinkCore`] (timeout and ramp at connect, motor
//! commands, keep-alive, staleness, telemetry polls) — only their world is swapped
//! ([`SimWorld`]): simulated time instead of `CLOCK_MONOTONIC`, the [`Emulator`]'s IMU and
//! encoders instead of the bus and the counter files, and an in-memory [`Wire`] instead of the
//! serial port. The link's bytes reach the [`EmulatedDriver`](scomber_daemon::sabertooth::EmulatedDriver)
//! after their wire time (10 bits per byte at the configured baud rate, 8N1) and its replies
//! come back the same way. Operator commands are bus requests ([`CommandRequest`]) answered
//! through the same path the daemon's command server uses.
//!
//! One control period (1 / `ngc.rates.control_hz`): the IMU samples the true state, the loop
//! ticks, then the link and the emulator run the period in the physics' fixed sub-steps (link
//! timers, wire deliveries and driver replies at sub-step resolution). Everything is a plain
//! value stepped by an integer nanosecond clock: a run is deterministic, bit for bit, for a
//! given configuration and seed.

use std::collections::VecDeque;

use scomber_daemon::bus::messages::{CommandReply, CommandRequest, Event, VehicleState};
use scomber_daemon::ngc::{
    Command, Core, CoreOutput, EncoderReading, ImuMeasurement, NgcConfig, Rejection,
};
use scomber_daemon::sabertooth::Channel;
use scomber_daemon::sabertooth::link::supervisor::{HEALTHY_PERIOD, Supervisor};
use scomber_daemon::sabertooth::link::{LinkCore, LinkEvent, MotorDuties};
use scomber_daemon::service::config::DaemonConfig;
use scomber_daemon::service::control_thread::ControlLoop;
use scomber_daemon::service::state::LinkSnapshot;
use scomber_daemon::service::world::ControlWorld;
use scomber_daemon::time::Mono;
use scomber_daemon::vocabulary::{LinkState, RejectReason};

use crate::emulator::{Emulator, EmulatorError, HardwareConfig};
use crate::physics::params::VehicleParams;
use crate::physics::vehicle::{PlantError, PlantState, Vehicle};

/// Why a lockstep simulation could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum LockstepError {
    #[error("plant: {0}")]
    Plant(#[from] PlantError),
    #[error("emulated hardware: {0}")]
    Emulator(#[from] EmulatorError),
    #[error("control core: {0}")]
    Core(#[from] scomber_daemon::ngc::ConfigError),
    #[error("link: {0}")]
    Link(#[from] scomber_daemon::sabertooth::link::ConfigError),
}

/// What the lockstep needs: the plant's parameters, the daemon's configuration, and the
/// emulated hardware.
#[derive(Debug, Clone)]
pub struct LockstepSetup {
    pub vehicle: VehicleParams,
    /// The control core's configuration (takes the place of `daemon.ngc`: studies tune it).
    pub ngc: NgcConfig,
    /// The daemon's configuration: link, motor channels, state rate.
    pub daemon: DaemonConfig,
    pub hardware: HardwareConfig,
    /// Keep every write of the link (see [`Lockstep::wire_log`]).
    pub record_wire: bool,
}

/// One write of the link to the driver.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WireWrite {
    /// When the link wrote it, ns of simulated time.
    pub at_ns: u64,
    pub bytes: Vec<u8>,
}

impl WireWrite {
    /// `{"t_s": <simulated seconds>, "hex": "<lowercase hex>"}`.
    pub fn to_json_line(&self) -> String {
        use std::fmt::Write;
        let mut hex = String::with_capacity(2 * self.bytes.len());
        for b in &self.bytes {
            let _ = write!(hex, "{b:02x}");
        }
        format!(
            "{{\"t_s\":{},\"hex\":\"{hex}\"}}",
            serde_json::to_string(&(self.at_ns as f64 * 1e-9)).unwrap_or_else(|_| "0".into())
        )
    }
}

/// What the control loop's sources hand it in one period, as a test may edit it before the
/// tick (fault injection: a missing, invalid or implausible IMU sample, a frozen or unreadable
/// encoder; see [`Lockstep::step_with`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensed {
    /// The IMU sample that arrived this period (`None`: none did).
    pub imu: Option<ImuMeasurement>,
    pub fin_encoder: EncoderReading,
    pub tail_encoder: EncoderReading,
}

/// One direction of an 8N1 serial line: a byte takes 10 bits / baud; frames queue behind
/// each other.
#[derive(Debug)]
pub struct Wire {
    byte_ns: f64,
    free_at_ns: f64,
    in_flight: VecDeque<(u64, Vec<u8>)>,
}

impl Wire {
    pub fn new(baud: u32) -> Wire {
        Wire {
            byte_ns: 10.0e9 / f64::from(baud.max(1)),
            free_at_ns: 0.0,
            in_flight: VecDeque::new(),
        }
    }

    /// Writes `bytes` at `now_ns`; they arrive once their last bit is on the line.
    pub fn send(&mut self, now_ns: u64, bytes: Vec<u8>) {
        let start = self.free_at_ns.max(now_ns as f64);
        self.free_at_ns = start + self.byte_ns * bytes.len() as f64;
        self.in_flight
            .push_back((self.free_at_ns.ceil() as u64, bytes));
    }

    /// The next write that has fully arrived by `now_ns`.
    pub fn receive(&mut self, now_ns: u64) -> Option<(u64, Vec<u8>)> {
        match self.in_flight.front() {
            Some((at, _)) if *at <= now_ns => self.in_flight.pop_front(),
            _ => None,
        }
    }

    /// Bytes written and not yet arrived.
    pub fn backlog_bytes(&self) -> usize {
        self.in_flight.iter().map(|(_, b)| b.len()).sum()
    }
}

/// The link as scomberd's link thread runs it, on the in-memory wire: connect at start, a
/// reply timeout ends the session and the link reconnects after the supervisor's backoff. The
/// reported state follows scomberd's supervisor: "up" only once the driver answered on this
/// connection (legacy: "up-unverified" with the port open).
struct SimLink {
    core: LinkCore,
    supervisor: Supervisor,
    /// A session is open (the port is, in scomberd).
    connected: bool,
    reconnect_at: Option<Mono>,
    to_driver: Wire,
    to_host: Wire,
    record: bool,
    log: Vec<WireWrite>,
    frames_sent: u64,
    reply_timeouts: u64,
}

impl SimLink {
    fn connect(&mut self, now: Mono) {
        self.core.on_connect(now);
        self.supervisor.on_open(now);
        self.connected = true;
    }

    fn state(&self) -> LinkState {
        self.supervisor.state()
    }

    fn poll(&mut self, now: Mono) {
        if let Some(at) = self.reconnect_at
            && at <= now
        {
            self.reconnect_at = None;
            self.connect(now);
        }
        if !self.connected {
            return;
        }
        self.core.handle_timeout(now);
        while let Some(ev) = self.core.poll_event() {
            match ev {
                LinkEvent::ReplyTimeout => {
                    self.reply_timeouts += 1;
                    self.core.on_disconnect();
                    self.connected = false;
                    let _ = self.supervisor.on_session_end(now);
                    self.reconnect_at = Some(now + self.supervisor.next_backoff());
                    return;
                }
                LinkEvent::Telemetry => {
                    self.supervisor.on_answer(now);
                }
                LinkEvent::Decode(_) => {}
            }
        }
        while let Some(t) = self.core.poll_transmit() {
            if self.record {
                self.log.push(WireWrite {
                    at_ns: now.as_ns(),
                    bytes: t.bytes.clone(),
                });
            }
            self.frames_sent += 1;
            self.to_driver.send(now.as_ns(), t.bytes);
        }
    }
}

/// The control loop's world in the lockstep.
pub struct SimWorld {
    now: Mono,
    imu: Option<ImuMeasurement>,
    encoders: (EncoderReading, EncoderReading),
    link: SimLink,
    fin_channel: Channel,
    tail_channel: Channel,
    requests: VecDeque<CommandRequest>,
    replies: VecDeque<CommandReply>,
    last_state: Option<VehicleState>,
    events: Vec<Event>,
    imu_feed: Option<(usize, u64)>,
}

impl ControlWorld for SimWorld {
    fn latest_imu(&mut self) -> Option<ImuMeasurement> {
        self.imu.take()
    }

    fn imu_feed(&self) -> Option<(usize, u64)> {
        self.imu_feed
    }

    fn read_encoders(&mut self) -> (EncoderReading, EncoderReading) {
        self.encoders
    }

    fn link(&self) -> LinkSnapshot {
        let t = self.link.core.telemetry();
        let status = scomber_daemon::sabertooth::link::LinkStatus {
            state: self.link.state(),
            battery_v: t.battery_v,
            current_a: t.current_a,
            temperature_c: t.temperature_c,
            ..Default::default()
        };
        LinkSnapshot::from_status(&status, self.fin_channel, self.tail_channel)
    }

    fn serve_commands(&mut self, serve: &mut dyn FnMut(&CommandRequest) -> CommandReply) {
        while let Some(request) = self.requests.pop_front() {
            self.replies.push_back(serve(&request));
        }
    }

    fn set_duties(&mut self, duties: MotorDuties) {
        // A bad duty is made safe by the link (and counted by scomberd's link thread).
        let _ = self.link.core.set_duties(duties, self.now, self.now);
    }

    fn publish_state(&mut self, state: &VehicleState) {
        self.last_state = Some(*state);
    }

    fn publish_event(&mut self, event: &Event) {
        self.events.push(*event);
    }
}

/// The coupled control loop + link + emulated hardware.
pub struct Lockstep {
    control: ControlLoop<SimWorld>,
    emulator: Emulator,
    period_ns: u64,
    substeps: u64,
    now_ns: u64,
    replies: Vec<u8>,
    line_cut: bool,
}

impl Lockstep {
    pub fn new(setup: &LockstepSetup) -> Result<Lockstep, LockstepError> {
        let emulator = Emulator::new(&setup.vehicle, None, setup.hardware)?;
        let mut daemon = setup.daemon.clone();
        daemon.ngc = setup.ngc.clone();
        daemon.link.validate()?;
        let link_cfg = &daemon.link;
        let mut link = SimLink {
            core: LinkCore::new(link_cfg),
            supervisor: Supervisor::new(
                link_cfg.protocol.framing().is_some(),
                link_cfg.address,
                link_cfg.reconnect_backoff_min(),
                link_cfg.reconnect_backoff_max(),
                HEALTHY_PERIOD,
            ),
            connected: false,
            reconnect_at: None,
            to_driver: Wire::new(link_cfg.baud),
            to_host: Wire::new(link_cfg.baud),
            record: setup.record_wire,
            log: Vec::new(),
            frames_sent: 0,
            reply_timeouts: 0,
        };
        link.connect(Mono::ZERO);
        let world = SimWorld {
            now: Mono::ZERO,
            imu: None,
            encoders: (EncoderReading::ReadError, EncoderReading::ReadError),
            link,
            fin_channel: daemon.motors.fin_channel,
            tail_channel: daemon.motors.tail_channel,
            requests: VecDeque::new(),
            replies: VecDeque::new(),
            last_state: None,
            events: Vec::new(),
            imu_feed: None,
        };
        let control = ControlLoop::new(&daemon, world)?;
        let period_ns = control.period_ns();
        let step_ns = (emulator.vehicle().step_size_s() * 1e9).round().max(1.0) as u64;
        let substeps = period_ns.div_ceil(step_ns).max(1);
        let mut sim = Lockstep {
            control,
            emulator,
            period_ns,
            substeps,
            now_ns: 0,
            replies: Vec::with_capacity(64),
            line_cut: false,
        };
        // The connect frames go out at once.
        sim.run_link_and_hardware(0, 1, 0);
        Ok(sim)
    }

    pub fn vehicle(&self) -> &Vehicle {
        self.emulator.vehicle()
    }

    pub fn vehicle_mut(&mut self) -> &mut Vehicle {
        self.emulator.vehicle_mut()
    }

    pub fn plant(&self) -> &PlantState {
        self.emulator.plant()
    }

    pub fn emulator(&self) -> &Emulator {
        &self.emulator
    }

    pub fn emulator_mut(&mut self) -> &mut Emulator {
        &mut self.emulator
    }

    pub fn core(&self) -> &Core {
        self.control.core()
    }

    pub fn time_s(&self) -> f64 {
        self.now_ns as f64 * 1e-9
    }

    pub fn time_ns(&self) -> u64 {
        self.now_ns
    }

    pub fn control_dt_s(&self) -> f64 {
        self.period_ns as f64 * 1e-9
    }

    /// Puts the core's dead reckoning at `(x_m, y_m)` (the start pose the plant was given).
    pub fn set_core_position(&mut self, x_m: f64, y_m: f64) -> Result<(), Rejection> {
        self.control.set_position(x_m, y_m)
    }

    /// The output of the last control step.
    pub fn output(&self) -> CoreOutput {
        self.control.core().last_output()
    }

    /// The last vehicle state the loop published.
    pub fn last_state(&self) -> Option<&VehicleState> {
        self.control.world().last_state.as_ref()
    }

    /// Every event the loop published so far.
    pub fn events(&self) -> &[Event] {
        &self.control.world().events
    }

    /// The link's state.
    pub fn link_state(&self) -> LinkState {
        self.control.world().link.state()
    }

    /// Frames the link wrote, and Gets that went unanswered.
    pub fn link_counters(&self) -> (u64, u64) {
        let l = &self.control.world().link;
        (l.frames_sent, l.reply_timeouts)
    }

    /// Every write of the link so far (empty unless `record_wire` was set).
    pub fn wire_log(&self) -> &[WireWrite] {
        &self.control.world().link.log
    }

    /// Sends an operator request as a bus client would and returns the loop's reply (served at
    /// once, at the current simulated time).
    pub fn request(&mut self, request: CommandRequest) -> CommandReply {
        let world = self.control.world_mut();
        world.now = Mono::from_ns(self.now_ns);
        world.requests.push_back(request);
        self.control.serve_commands(self.now_ns);
        self.control
            .world_mut()
            .replies
            .pop_front()
            .unwrap_or_else(|| CommandReply::rejected(RejectReason::Malformed, "no reply"))
    }

    /// An operator command, sent as its bus request.
    pub fn command(&mut self, command: Command) -> Result<(), Rejection> {
        let request = match command {
            Command::SetMode(m) => CommandRequest::set_mode(m),
            Command::SetHeading { heading_rad } => CommandRequest::set_heading(heading_rad),
            Command::SetSpeed { speed_bl_s } => CommandRequest::set_speed(speed_bl_s),
            Command::UploadMission { waypoints } => {
                let list: Vec<[f64; 2]> = waypoints.iter().map(|w| [w.x_m, w.y_m]).collect();
                CommandRequest::upload_mission(&list).map_err(|reason| Rejection {
                    reason,
                    message: format!("a mission of {} waypoints", list.len()),
                })?
            }
            Command::Manual {
                fin_hz_signed,
                tail_hz,
            } => CommandRequest::manual(fin_hz_signed, tail_hz),
            Command::Stop => CommandRequest::stop(),
        };
        let reply = self.request(request);
        if reply.is_accepted() {
            Ok(())
        } else {
            Err(Rejection {
                reason: reply.reason().unwrap_or(RejectReason::Malformed),
                message: reply.message(),
            })
        }
    }

    /// One control period.
    pub fn step(&mut self) -> CoreOutput {
        self.step_with(|_| {})
    }

    /// One control period, `edit` changing what the loop's sources hand it first (the plant
    /// and the emulated hardware are not touched).
    pub fn step_with(&mut self, edit: impl FnOnce(&mut Sensed)) -> CoreOutput {
        let now_ns = self.now_ns;
        let now_s = now_ns as f64 * 1e-9;
        let (fin, tail) = self.emulator.encoder_counts();
        let mut sensed = Sensed {
            imu: self.emulator.sample_imu(now_s).map(|r| ImuMeasurement {
                stamp_s: now_s,
                heading_rad: r.heading_rad,
                yaw_rate_rad_s: r.yaw_rate_rad_s,
                valid: true,
                sequence: 0,
            }),
            fin_encoder: EncoderReading::Count(fin),
            tail_encoder: EncoderReading::Count(tail),
        };
        edit(&mut sensed);
        let world = self.control.world_mut();
        world.now = Mono::from_ns(now_ns);
        world.imu = sensed.imu;
        world.encoders = (sensed.fin_encoder, sensed.tail_encoder);
        self.control.tick(now_ns);
        self.run_link_and_hardware(now_ns, self.substeps, self.period_ns);
        self.now_ns = now_ns + self.period_ns;
        self.output()
    }

    /// The IMU feed the loop sees from now on: `Some((publishers, samples received))` as the
    /// bus would report it (a second publisher, a sample-rate excess), `None` (the default):
    /// one simulated IMU, no bus.
    pub fn set_imu_feed(&mut self, feed: Option<(usize, u64)>) {
        self.control.world_mut().imu_feed = feed;
    }

    /// Cuts the serial line to the driver (`true`: nothing the link writes arrives, so the
    /// driver neither obeys nor answers) or mends it.
    pub fn set_line_cut(&mut self, cut: bool) {
        self.line_cut = cut;
    }

    /// The whole daemon stops for `duration_ns` (SIGSTOP: neither the loop nor the link runs)
    /// while the hardware runs on; with `link_runs` only the control loop stalls.
    pub fn stall(&mut self, duration_ns: u64, link_runs: bool) {
        let periods = duration_ns / self.period_ns;
        for _ in 0..periods {
            if link_runs {
                self.run_link_and_hardware(self.now_ns, self.substeps, self.period_ns);
            } else {
                self.run_hardware(self.now_ns, self.substeps, self.period_ns);
            }
            self.now_ns += self.period_ns;
        }
    }

    fn run_hardware(&mut self, from_ns: u64, substeps: u64, span_ns: u64) {
        let sub_ns = span_ns / substeps;
        let sub_dt = sub_ns as f64 * 1e-9;
        for k in 0..substeps {
            let t_ns = from_ns + k * sub_ns;
            self.deliver_to_driver(t_ns);
            self.emulator.advance(t_ns as f64 * 1e-9, sub_dt);
        }
    }

    /// The link's timers and the wire at each sub-step, the hardware between them.
    fn run_link_and_hardware(&mut self, from_ns: u64, substeps: u64, span_ns: u64) {
        let sub_ns = span_ns / substeps;
        let sub_dt = sub_ns as f64 * 1e-9;
        for k in 0..substeps {
            let t_ns = from_ns + k * sub_ns;
            let t = Mono::from_ns(t_ns);
            let link = &mut self.control.world_mut().link;
            while let Some((_, bytes)) = link.to_host.receive(t_ns) {
                link.core.handle_input(&bytes, t);
            }
            link.poll(t);
            self.deliver_to_driver(t_ns);
            if sub_ns > 0 {
                self.emulator.advance(t_ns as f64 * 1e-9, sub_dt);
            }
        }
    }

    /// Hands the driver, at the sub-step `t_ns`, every write whose last byte arrives nearest
    /// this sub-step (wire time at sub-step resolution, rounded to the nearest sub-step rather
    /// than always up: at 115200 baud two Set frames take 1.6 ms, a fraction of a sub-step);
    /// its replies go on the wire.
    fn deliver_to_driver(&mut self, t_ns: u64) {
        let half_sub_ns = self.period_ns / self.substeps / 2;
        loop {
            let link = &mut self.control.world_mut().link;
            let Some((_, bytes)) = link.to_driver.receive(t_ns + half_sub_ns) else {
                break;
            };
            if self.line_cut {
                continue;
            }
            self.replies.clear();
            self.emulator
                .receive(&bytes, t_ns as f64 * 1e-9, &mut self.replies);
            if !self.replies.is_empty() {
                let link = &mut self.control.world_mut().link;
                link.to_host.send(t_ns, std::mem::take(&mut self.replies));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_byte_takes_ten_bits_of_wire_time_and_writes_queue_behind_each_other() {
        // 9600 8N1: 960 bytes/s, 1.0417 ms a byte; a 9-byte frame 9.375 ms.
        let mut w = Wire::new(9600);
        w.send(0, vec![0; 9]);
        w.send(1_000_000, vec![0; 9]);
        assert_eq!(w.backlog_bytes(), 18);
        assert!(w.receive(9_374_999).is_none());
        let (at, bytes) = w.receive(9_375_000).unwrap();
        assert_eq!((at, bytes.len()), (9_375_000, 9));
        // The second write waited for the line: it ends 2 x 9.375 ms after the first began.
        assert!(w.receive(18_749_999).is_none());
        assert_eq!(w.receive(18_750_000).map(|(at, _)| at), Some(18_750_000));
        assert_eq!(w.backlog_bytes(), 0);
        // An idle line starts a write at once.
        w.send(100_000_000, vec![1]);
        assert_eq!(w.receive(u64::MAX).map(|(at, _)| at), Some(101_041_667));
    }

    #[test]
    fn wire_writes_are_json_lines_of_time_and_lowercase_hex() {
        let w = WireWrite {
            at_ns: 1_250_000_000,
            bytes: vec![0x80, 0x28, 0x0a, 0xff],
        };
        assert_eq!(w.to_json_line(), r#"{"t_s":1.25,"hex":"80280aff"}"#);
    }
}
