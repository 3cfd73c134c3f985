//! The host side of the link as a sans-IO state machine (after quinn-proto): the caller
//! hands it `now`, received bytes and new motor duties, and asks what to transmit and when
//! its next deadline is. No clock, no port: time is a [`Mono`] the caller reads from
//! `CLOCK_MONOTONIC` (scomberd) or from a simulation (the lockstep).
//!
//! Behaviour: on every connect it sets the driver's serial timeout and ramp and
//! sends the current motor command; a new motor command is sent as soon as it is handed over
//! (latest wins), but per channel only when its value changed (or has not been sent for
//! [`MOTOR_REFRESH`], so a frame lost on the line is corrected): a control loop handing the same
//! duties over every period does not fill the line; when nothing was sent for `keepalive_interval` a keep-alive goes out (legacy
//! has none: the motor command is re-sent); battery, current and temperature are polled every
//! `telemetry_interval` (packet protocols only); a Get unanswered for `reply_timeout` raises
//! [`LinkEvent::ReplyTimeout`] (line lost); a command older than `command_staleness` is
//! never sent, stop is sent instead (also the moment it goes stale); shutdown queues stop for
//! both channels.
//!
//! Timers are a small table indexed by [`Timer`]; the next deadline is their minimum.

use std::collections::VecDeque;
use std::time::Duration;

use thiserror::Error;

use super::config::{LinkConfig, Protocol};
use crate::sabertooth::decoder::Decoder;
use crate::sabertooth::frame::{DecodeError, Frame};
use crate::sabertooth::legacy::LegacyCommand;
use crate::sabertooth::packet::{GetKind, GetRequest, Reply, SetCommand, SetKind};
use crate::sabertooth::scaling;
use crate::sabertooth::types::{Address, Channel, Framing, Target};
use crate::time::Mono;

/// An unchanged motor value is re-sent after this long, so a Set frame lost or garbled on the
/// line (the driver does not acknowledge Sets) is corrected within it.
pub const MOTOR_REFRESH: Duration = Duration::from_secs(1);

/// Motor duties for the two driver channels, each in [-1, 1] (sign = direction).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorDuties {
    pub channel_1: f64,
    pub channel_2: f64,
}

impl MotorDuties {
    pub const STOP: MotorDuties = MotorDuties {
        channel_1: 0.0,
        channel_2: 0.0,
    };
}

/// A rejected or corrected duty. The link still acts safely: NaN/infinite stops both
/// channels, out-of-range is clamped.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum DutyError {
    #[error("duty of channel {channel} is {value}: not finite, both channels stopped")]
    NotFinite { channel: u8, value: f64 },
    #[error("duty of channel {channel} is {value}: outside [-1, 1], clamped")]
    OutOfRange { channel: u8, value: f64 },
}

/// Check duties: the value to use and, if it was changed, why.
pub fn sanitize(duties: MotorDuties) -> (MotorDuties, Option<DutyError>) {
    let pairs = [(1u8, duties.channel_1), (2u8, duties.channel_2)];
    if let Some((channel, value)) = pairs.iter().copied().find(|(_, v)| !v.is_finite()) {
        return (
            MotorDuties::STOP,
            Some(DutyError::NotFinite { channel, value }),
        );
    }
    let err = pairs
        .iter()
        .copied()
        .find(|(_, v)| v.abs() > 1.0)
        .map(|(channel, value)| DutyError::OutOfRange { channel, value });
    let clamped = MotorDuties {
        channel_1: duties.channel_1.clamp(-1.0, 1.0),
        channel_2: duties.channel_2.clamp(-1.0, 1.0),
    };
    (clamped, err)
}

/// The motor values the frames for `duties` carry under `protocol`, per channel (packet: the
/// ±2047 value; legacy: the speed, negative and offset by one backwards, so forward 0 and
/// backward 0 differ as their frames do); `None` if [`sanitize`] would change or refuse the
/// duties. Equal values mean equal motor frames: the shell hands duties to the link thread at
/// once only when these change ([`super::shell::DutySender`]).
pub fn motor_values(protocol: Protocol, duties: MotorDuties) -> Option<[i16; 2]> {
    if sanitize(duties).1.is_some() {
        return None;
    }
    let value = |duty: f64| match protocol.framing() {
        Some(_) => scaling::duty_to_motor_value(duty),
        None => match scaling::duty_to_legacy(duty) {
            (true, speed) => i16::from(speed),
            (false, speed) => -1 - i16::from(speed),
        },
    };
    Some([value(duties.channel_1), value(duties.channel_2)])
}

/// The core's timers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timer {
    KeepAlive = 0,
    Telemetry = 1,
    Reply = 2,
    Staleness = 3,
}

const TIMERS: [Timer; 4] = [
    Timer::KeepAlive,
    Timer::Telemetry,
    Timer::Reply,
    Timer::Staleness,
];

/// What a queued frame is, so that a newer motor command can replace an unsent older one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TxKind {
    Config,
    Motor,
    KeepAlive,
    Get,
}

/// One frame to write.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Transmit {
    pub kind: TxKind,
    pub bytes: Vec<u8>,
}

/// Something the shell should know about.
#[derive(Debug, Clone, PartialEq)]
pub enum LinkEvent {
    /// A Get went unanswered for `reply_timeout`: consider the line lost.
    ReplyTimeout,
    /// Bytes from the driver failed their checks.
    Decode(DecodeError),
    /// A reply updated the telemetry.
    Telemetry,
}

/// Read-back from the driver (`None` until a reply arrived on this connection).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Telemetry {
    pub battery_v: Option<f64>,
    pub current_a: [Option<f64>; 2],
    pub temperature_c: [Option<f64>; 2],
}

#[derive(Debug, Clone, Copy)]
struct TimedDuties {
    duties: MotorDuties,
    at: Mono,
}

/// The sans-IO link state machine.
#[derive(Debug)]
pub struct LinkCore {
    protocol: Protocol,
    address: Address,
    serial_timeout: Duration,
    /// Legacy command 16 setting, 1..=80.
    ramp: u8,
    /// Packet 'R' value, -16383..=2047; `None`: the driver's own setting stays.
    packet_ramp: Option<i16>,
    keepalive_interval: Duration,
    telemetry_interval: Duration,
    reply_timeout: Duration,
    command_staleness: Duration,
    current_scale_a_per_unit: f64,

    connected: bool,
    shut_down: bool,
    decoder: Decoder,
    queue: VecDeque<Transmit>,
    events: VecDeque<LinkEvent>,
    command: Option<TimedDuties>,
    /// `true` once stop was queued for a stale command (so it is not re-queued each tick).
    stale_stop_sent: bool,
    timers: [Option<Mono>; 4],
    /// The motor frame last queued per channel on this connection and when.
    last_motor: [Option<(Vec<u8>, Mono)>; 2],
    outstanding: VecDeque<(GetRequest, Mono)>,
    telemetry: Telemetry,
    unexpected_frames: u64,
}

impl LinkCore {
    /// A core for a validated configuration.
    pub fn new(cfg: &LinkConfig) -> LinkCore {
        LinkCore {
            protocol: cfg.protocol,
            address: cfg.driver_address(),
            serial_timeout: cfg.serial_timeout(),
            ramp: cfg.ramp,
            packet_ramp: cfg.packet_ramp,
            keepalive_interval: cfg.keepalive_interval(),
            telemetry_interval: cfg.telemetry_interval(),
            reply_timeout: cfg.reply_timeout(),
            command_staleness: cfg.command_staleness(),
            current_scale_a_per_unit: cfg.current_scale_a_per_unit,
            connected: false,
            shut_down: false,
            decoder: Decoder::new(),
            queue: VecDeque::new(),
            events: VecDeque::new(),
            command: None,
            stale_stop_sent: false,
            timers: [None; 4],
            last_motor: [None, None],
            outstanding: VecDeque::new(),
            telemetry: Telemetry::default(),
            unexpected_frames: 0,
        }
    }

    fn timer(&self, t: Timer) -> Option<Mono> {
        self.timers[t as usize]
    }
    fn set_timer(&mut self, t: Timer, at: Option<Mono>) {
        self.timers[t as usize] = at;
    }

    fn framing(&self) -> Option<Framing> {
        self.protocol.framing()
    }

    fn push_frame(&mut self, kind: TxKind, frame: Frame) {
        // Every frame built here has in-range values; a failure would be a bug, never input.
        match frame.to_bytes() {
            Ok(bytes) => self.queue.push_back(Transmit { kind, bytes }),
            Err(e) => tracing::error!("sabertooth link: frame {frame:?} not encodable: {e}"),
        }
    }

    fn push_set(&mut self, kind: TxKind, framing: Framing, command: SetCommand) {
        let frame = Frame::Set {
            address: self.address,
            framing,
            command,
        };
        self.push_frame(kind, frame);
    }

    fn push_legacy(&mut self, kind: TxKind, command: LegacyCommand) {
        let frame = Frame::Legacy {
            address: self.address,
            command,
        };
        self.push_frame(kind, frame);
    }

    /// Queue motor frames for `duties` (replacing any unsent motor frames: latest wins); a
    /// channel whose value is the one last sent (within [`MOTOR_REFRESH`]) is skipped unless
    /// `force`.
    fn queue_motor(&mut self, duties: MotorDuties, now: Mono, force: bool) {
        let unsent: Vec<Vec<u8>> = self
            .queue
            .iter()
            .filter(|t| t.kind == TxKind::Motor)
            .map(|t| t.bytes.clone())
            .collect();
        self.queue.retain(|t| t.kind != TxKind::Motor);
        // A replaced frame never left: do not count it as sent.
        for last in &mut self.last_motor {
            if last.as_ref().is_some_and(|(b, _)| unsent.contains(b)) {
                *last = None;
            }
        }
        let before = self.queue.len();
        for (i, (channel, duty)) in [
            (Channel::One, duties.channel_1),
            (Channel::Two, duties.channel_2),
        ]
        .into_iter()
        .enumerate()
        {
            let at = self.queue.len();
            match self.framing() {
                Some(framing) => self.push_set(
                    TxKind::Motor,
                    framing,
                    SetCommand {
                        kind: SetKind::Value,
                        value: scaling::duty_to_motor_value(duty),
                        target: Target::Motor,
                        channel,
                    },
                ),
                None => {
                    let (forward, speed) = scaling::duty_to_legacy(duty);
                    let command = if forward {
                        LegacyCommand::MotorForward {
                            motor: channel,
                            speed,
                        }
                    } else {
                        LegacyCommand::MotorBackward {
                            motor: channel,
                            speed,
                        }
                    };
                    self.push_legacy(TxKind::Motor, command);
                }
            }
            let Some(frame) = self.queue.get(at).map(|t| t.bytes.clone()) else {
                continue;
            };
            let same = self.last_motor[i].as_ref().is_some_and(|(bytes, sent)| {
                *bytes == frame && now.saturating_duration_since(*sent) < MOTOR_REFRESH
            });
            if same && !force {
                self.queue.truncate(at);
            } else {
                self.last_motor[i] = Some((frame, now));
            }
        }
        if self.queue.len() > before {
            self.set_timer(Timer::KeepAlive, Some(now + self.keepalive_interval));
        }
    }

    fn is_stale(&self, cmd: &TimedDuties, now: Mono) -> bool {
        now.saturating_duration_since(cmd.at) > self.command_staleness
    }

    /// The duties that may be sent now: the latest command, or stop if none or stale.
    fn duties_to_send(&mut self, now: Mono) -> MotorDuties {
        match self.command {
            Some(cmd) if !self.is_stale(&cmd, now) => cmd.duties,
            _ => {
                self.stale_stop_sent = true;
                MotorDuties::STOP
            }
        }
    }

    /// The port was opened: configure the driver and send the current (or stop) command.
    pub fn on_connect(&mut self, now: Mono) {
        self.connected = true;
        self.decoder.reset();
        self.queue.clear();
        self.last_motor = [None, None];
        self.outstanding.clear();
        self.telemetry = Telemetry::default();
        self.timers = [None; 4];
        match self.framing() {
            Some(framing) => {
                let timeout_ms = self.serial_timeout.as_millis().min(16_383) as i16;
                self.push_set(
                    TxKind::Config,
                    framing,
                    SetCommand {
                        kind: SetKind::Timeout,
                        value: timeout_ms,
                        target: Target::Motor,
                        channel: Channel::All,
                    },
                );
                // The packet 'R' scale (-16383 fast ..= 2047 slow, `USBSabertooth.h`
                // `setRamping`) is not the legacy 1..=80 one: only a configured packet value is
                // sent, never a converted legacy setting.
                if let Some(value) = self.packet_ramp {
                    self.push_set(
                        TxKind::Config,
                        framing,
                        SetCommand {
                            kind: SetKind::Value,
                            value,
                            target: Target::Ramp,
                            channel: Channel::All,
                        },
                    );
                }
                self.set_timer(Timer::Telemetry, Some(now));
            }
            None => {
                let units = self.serial_timeout.as_millis().div_ceil(100).min(127) as u8;
                self.push_legacy(
                    TxKind::Config,
                    LegacyCommand::SerialTimeout { units_100ms: units },
                );
                // Legacy command 16, 1..=80 (fact sheet section 1).
                self.push_legacy(
                    TxKind::Config,
                    LegacyCommand::Ramping { setting: self.ramp },
                );
            }
        }
        let duties = self.duties_to_send(now);
        self.queue_motor(duties, now, true);
        self.arm_staleness();
    }

    /// The port was closed or lost: drop everything unsent and the read-back.
    pub fn on_disconnect(&mut self) {
        self.connected = false;
        self.queue.clear();
        self.last_motor = [None, None];
        self.outstanding.clear();
        self.decoder.reset();
        self.telemetry = Telemetry::default();
        self.timers = [None; 4];
    }

    fn arm_staleness(&mut self) {
        let at = match self.command {
            Some(cmd) if self.connected && !self.stale_stop_sent => {
                Some(cmd.at + self.command_staleness)
            }
            _ => None,
        };
        self.set_timer(Timer::Staleness, at);
    }

    /// A new motor command, handed over at `at` (the caller's timestamp), seen at `now`.
    /// Sent at once if connected. Bad values are made safe and reported.
    pub fn set_duties(
        &mut self,
        duties: MotorDuties,
        at: Mono,
        now: Mono,
    ) -> Result<(), DutyError> {
        let (duties, err) = sanitize(duties);
        if self.shut_down {
            return err.map_or(Ok(()), Err);
        }
        self.command = Some(TimedDuties { duties, at });
        self.stale_stop_sent = false;
        if self.connected {
            let send = self.duties_to_send(now);
            // A refused (non-finite) duty is a stop said again, whatever was sent before.
            let force = matches!(err, Some(DutyError::NotFinite { .. }));
            self.queue_motor(send, now, force);
        }
        self.arm_staleness();
        err.map_or(Ok(()), Err)
    }

    /// Bytes received from the driver.
    pub fn handle_input(&mut self, bytes: &[u8], now: Mono) {
        self.decoder.push(bytes);
        while let Some(item) = self.decoder.next() {
            match item {
                Ok(Frame::Reply { address, reply, .. }) if address == self.address => {
                    self.on_reply(reply, now)
                }
                Ok(_) => self.unexpected_frames += 1,
                Err(e) => self.events.push_back(LinkEvent::Decode(e)),
            }
        }
    }

    fn on_reply(&mut self, reply: Reply, _now: Mono) {
        let request = reply.request();
        let Some(pos) = self.outstanding.iter().position(|(r, _)| *r == request) else {
            self.unexpected_frames += 1;
            return;
        };
        self.outstanding.remove(pos);
        let idx = reply.channel.index();
        match (reply.kind, idx) {
            (GetKind::Battery, _) => {
                self.telemetry.battery_v = Some(scaling::battery_v(reply.value))
            }
            (GetKind::Current, Some(i)) => {
                self.telemetry.current_a[i] = Some(scaling::current_a(
                    reply.value,
                    self.current_scale_a_per_unit,
                ))
            }
            (GetKind::Temperature, Some(i)) => {
                self.telemetry.temperature_c[i] = Some(scaling::temperature_c(reply.value))
            }
            _ => {}
        }
        self.events.push_back(LinkEvent::Telemetry);
        self.set_timer(
            Timer::Reply,
            self.outstanding
                .front()
                .map(|(_, t)| *t + self.reply_timeout),
        );
    }

    /// Act on every deadline that has passed by `now`.
    pub fn handle_timeout(&mut self, now: Mono) {
        if !self.connected || self.shut_down {
            return;
        }
        for t in TIMERS {
            if self.timer(t).is_some_and(|at| at <= now) {
                self.set_timer(t, None);
                self.on_timer(t, now);
            }
        }
    }

    fn on_timer(&mut self, t: Timer, now: Mono) {
        match t {
            Timer::Staleness => {
                if let Some(cmd) = self.command {
                    if cmd.at + self.command_staleness <= now {
                        self.stale_stop_sent = true;
                        self.queue_motor(MotorDuties::STOP, now, true);
                    } else {
                        self.arm_staleness();
                    }
                }
            }
            Timer::KeepAlive => match self.framing() {
                Some(framing) => {
                    // A stale command has already been replaced by stop (staleness timer);
                    // make sure of it before keeping the driver alive.
                    if self.command.is_some_and(|c| self.is_stale(&c, now)) && !self.stale_stop_sent
                    {
                        self.stale_stop_sent = true;
                        self.queue_motor(MotorDuties::STOP, now, true);
                    }
                    self.push_set(
                        TxKind::KeepAlive,
                        framing,
                        SetCommand {
                            kind: SetKind::KeepAlive,
                            value: 0,
                            target: Target::Motor,
                            channel: Channel::All,
                        },
                    );
                    self.set_timer(Timer::KeepAlive, Some(now + self.keepalive_interval));
                }
                None => {
                    // Legacy has no keep-alive command: the motor command is the keep-alive.
                    let duties = self.duties_to_send(now);
                    self.queue_motor(duties, now, true);
                }
            },
            Timer::Telemetry => {
                if let Some(framing) = self.framing() {
                    self.queue_telemetry(framing, now);
                    self.set_timer(Timer::Telemetry, Some(now + self.telemetry_interval));
                }
            }
            Timer::Reply => {
                if self
                    .outstanding
                    .front()
                    .is_some_and(|(_, sent)| *sent + self.reply_timeout <= now)
                {
                    self.outstanding.clear();
                    self.events.push_back(LinkEvent::ReplyTimeout);
                } else {
                    self.set_timer(
                        Timer::Reply,
                        self.outstanding
                            .front()
                            .map(|(_, t)| *t + self.reply_timeout),
                    );
                }
            }
        }
    }

    fn queue_telemetry(&mut self, framing: Framing, now: Mono) {
        let mut requests = vec![(GetKind::Battery, Channel::One)];
        for ch in [Channel::One, Channel::Two] {
            requests.push((GetKind::Current, ch));
            requests.push((GetKind::Temperature, ch));
        }
        for (kind, channel) in requests {
            let request = GetRequest {
                kind,
                raw: false,
                target: Target::Motor,
                channel,
            };
            // A request still unanswered is not asked twice.
            if self.outstanding.iter().any(|(r, _)| *r == request) {
                continue;
            }
            let frame = Frame::Get {
                address: self.address,
                framing,
                request,
            };
            self.push_frame(TxKind::Get, frame);
            self.outstanding.push_back((request, now));
        }
        if self.timer(Timer::Reply).is_none() {
            self.set_timer(
                Timer::Reply,
                self.outstanding
                    .front()
                    .map(|(_, t)| *t + self.reply_timeout),
            );
        }
    }

    /// Shut down: drop everything unsent and queue stop for both channels.
    pub fn shutdown(&mut self, now: Mono) {
        self.queue.clear();
        self.outstanding.clear();
        self.command = None;
        self.timers = [None; 4];
        self.queue_motor(MotorDuties::STOP, now, true);
        self.timers = [None; 4];
        self.shut_down = true;
    }

    /// The next frame to write.
    pub fn poll_transmit(&mut self) -> Option<Transmit> {
        self.queue.pop_front()
    }

    /// Whether a frame is waiting to be written.
    pub fn has_transmit(&self) -> bool {
        !self.queue.is_empty()
    }

    /// The earliest deadline, if any.
    pub fn poll_timeout(&self) -> Option<Mono> {
        self.timers.iter().flatten().min().copied()
    }

    pub fn poll_event(&mut self) -> Option<LinkEvent> {
        self.events.pop_front()
    }

    pub fn telemetry(&self) -> Telemetry {
        self.telemetry
    }

    pub fn is_connected(&self) -> bool {
        self.connected
    }

    /// Valid frames that were not expected replies (wrong address, unasked, echoes).
    pub fn unexpected_frames(&self) -> u64 {
        self.unexpected_frames
    }

    pub fn protocol(&self) -> Protocol {
        self.protocol
    }
}
