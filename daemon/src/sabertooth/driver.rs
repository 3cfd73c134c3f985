//! The Sabertooth 2x32 itself, emulated for the simulated plant: a sans-IO state machine
//! stepped with `now_s` (seconds of plant time), fed the bytes the host wrote, returning the
//! bytes the driver answers.
//!
//! Behaviour modelled (`shared/hardware/sabertooth-2x32.md`): frames with bad checksums or
//! another address are silently ignored; motor values apply per channel (legacy commands
//! 0/1/4/5/6/7 and packet Set Value 'M'); the serial timeout (legacy command 14 in 100 ms
//! units, packet Set Timeout in ms) stops both motors when no valid command arrived within it,
//! and the next valid motor command restarts them; ramping limits the duty's rate of change
//! to 2 / ramp time per second (ramp time from full forward to full reverse, see
//! [`scaling::ramp_time_s`]); Set Shutdown hard-stops a channel until released; Get requests
//! are answered (in the request's framing) from the telemetry the plant sets.
//!
//! Simplifications (documented, not verified on hardware): a serial timeout drops the duty
//! to 0 at once (no ramp down); packet Set Value 'R' (scale -16383 fast ..= 2047 slow, per
//! Dimension Engineering's `USBSabertooth.h`) is recorded but does not change the ramp rate,
//! because the vendor gives no ramp time for its values; unscaled
//! (+2) Gets answer in the same units as scaled ones; every valid frame addressed to the
//! driver (including Gets and keep-alives) resets the serial timeout.

use super::decoder::{Decoder, DecoderStats};
use super::frame::Frame;
use super::legacy::LegacyCommand;
use super::packet::{GetKind, GetRequest, Reply, SetCommand, SetKind};
use super::scaling;
use super::types::{Address, Channel, Framing, Target};

/// Configuration of the emulated driver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverConfig {
    /// Address set by the DIP switches, 128..=135.
    pub address: Address,
    /// Ramping setting at power-up, 1..=80 (manufacturer default 1 = 0.256 s).
    pub ramp: u8,
    /// Amperes per unit of a Get-current reply (must match the host's
    /// `current_scale_a_per_unit`).
    pub current_scale_a_per_unit: f64,
}

impl Default for DriverConfig {
    fn default() -> Self {
        DriverConfig {
            address: Address::default(),
            ramp: 1,
            current_scale_a_per_unit: 0.1,
        }
    }
}

/// Counters of what the driver saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DriverStats {
    /// Valid frames addressed to this driver.
    pub accepted: u64,
    /// Valid frames for another address.
    pub other_address: u64,
    /// Serial timeouts that stopped the motors.
    pub serial_timeouts: u64,
    /// Replies sent.
    pub replies: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct ChannelState {
    /// Commanded duty in [-1, 1].
    target: f64,
    /// Output duty at `since_s`.
    duty_at: f64,
    since_s: f64,
    shutdown: bool,
}

impl ChannelState {
    fn duty(&self, now_s: f64, rate_per_s: f64) -> f64 {
        let target = if self.shutdown { 0.0 } else { self.target };
        let dt = (now_s - self.since_s).max(0.0);
        let max_step = rate_per_s * dt;
        let diff = target - self.duty_at;
        if diff.abs() <= max_step {
            target
        } else {
            self.duty_at + max_step.copysign(diff)
        }
    }
}

/// The emulated 2x32.
#[derive(Debug, Clone)]
pub struct EmulatedDriver {
    cfg: DriverConfig,
    decoder: Decoder,
    channels: [ChannelState; 2],
    ramp: u8,
    /// The last packet 'R' value received (its ramp time is undocumented: not modelled).
    packet_ramp: Option<i16>,
    serial_timeout_s: Option<f64>,
    last_valid_s: Option<f64>,
    timed_out: bool,
    battery_v: f64,
    current_a: [f64; 2],
    temperature_c: [f64; 2],
    deadband: u8,
    min_voltage_data: Option<u8>,
    max_voltage_data: Option<u8>,
    baud: Option<u32>,
    stats: DriverStats,
}

fn finite_or(v: f64, fallback: f64) -> f64 {
    if v.is_finite() { v } else { fallback }
}

impl EmulatedDriver {
    pub fn new(cfg: DriverConfig) -> EmulatedDriver {
        let ramp = if scaling::ramp_time_s(cfg.ramp).is_some() {
            cfg.ramp
        } else {
            1
        };
        EmulatedDriver {
            cfg,
            decoder: Decoder::new(),
            channels: [ChannelState::default(); 2],
            ramp,
            packet_ramp: None,
            serial_timeout_s: None,
            last_valid_s: None,
            timed_out: false,
            battery_v: 0.0,
            current_a: [0.0; 2],
            temperature_c: [0.0; 2],
            deadband: 3,
            min_voltage_data: None,
            max_voltage_data: None,
            baud: None,
            stats: DriverStats::default(),
        }
    }

    /// Duty rate limit, 1/s: full forward to full reverse (a change of 2) in one ramp time.
    fn rate_per_s(&self) -> f64 {
        scaling::ramp_time_s(self.ramp).map_or(f64::INFINITY, |t| 2.0 / t)
    }

    /// Freeze every channel's ramp at `now_s` (before changing target or rate).
    fn settle(&mut self, now_s: f64) {
        let rate = self.rate_per_s();
        for ch in &mut self.channels {
            ch.duty_at = ch.duty(now_s, rate);
            ch.since_s = now_s;
        }
    }

    /// Telemetry the driver reports on Get: battery in V, current per channel in A,
    /// temperature per channel in degrees C. Non-finite values read back as 0.
    pub fn set_telemetry(&mut self, battery_v: f64, current_a: [f64; 2], temperature_c: [f64; 2]) {
        self.battery_v = finite_or(battery_v, 0.0);
        self.current_a = current_a.map(|v| finite_or(v, 0.0));
        self.temperature_c = temperature_c.map(|v| finite_or(v, 0.0));
    }

    /// Advance to `now_s`: applies the serial timeout.
    pub fn tick(&mut self, now_s: f64) {
        if self.timed_out {
            return;
        }
        if let (Some(timeout), Some(last)) = (self.serial_timeout_s, self.last_valid_s)
            && now_s - last > timeout
        {
            self.timed_out = true;
            self.stats.serial_timeouts += 1;
            for ch in &mut self.channels {
                *ch = ChannelState {
                    since_s: now_s,
                    shutdown: ch.shutdown,
                    ..ChannelState::default()
                };
            }
        }
    }

    /// Bytes from the host at `now_s`; returns the driver's answer bytes (possibly none).
    pub fn receive(&mut self, bytes: &[u8], now_s: f64) -> Vec<u8> {
        let mut out = Vec::new();
        self.receive_into(bytes, now_s, &mut out);
        out
    }

    /// As [`EmulatedDriver::receive`], appending the answer to `out`.
    pub fn receive_into(&mut self, bytes: &[u8], now_s: f64, out: &mut Vec<u8>) {
        self.tick(now_s);
        self.decoder.push(bytes);
        while let Some(item) = self.decoder.next() {
            // Bad checksums and malformed frames are silently ignored, as the real driver does.
            let Ok(frame) = item else { continue };
            if frame.address() != self.cfg.address {
                self.stats.other_address += 1;
                continue;
            }
            self.stats.accepted += 1;
            self.last_valid_s = Some(now_s);
            match frame {
                Frame::Legacy { command, .. } => self.apply_legacy(command, now_s),
                Frame::Set { command, .. } => self.apply_set(command, now_s),
                Frame::Get {
                    framing, request, ..
                } => self.answer(framing, request, out),
                Frame::Reply { .. } => {}
            }
        }
    }

    fn set_motor(&mut self, channel: Channel, duty: f64, now_s: f64) {
        self.settle(now_s);
        self.timed_out = false;
        let duty = duty.clamp(-1.0, 1.0);
        match channel.index() {
            Some(i) => self.channels[i].target = duty,
            None => self.channels.iter_mut().for_each(|c| c.target = duty),
        }
    }

    fn apply_legacy(&mut self, command: LegacyCommand, now_s: f64) {
        match command {
            LegacyCommand::MotorForward { motor, speed } => {
                self.set_motor(motor, scaling::legacy_to_duty(true, speed), now_s)
            }
            LegacyCommand::MotorBackward { motor, speed } => {
                self.set_motor(motor, scaling::legacy_to_duty(false, speed), now_s)
            }
            LegacyCommand::MotorSigned { motor, value } => {
                self.set_motor(motor, scaling::legacy_signed_to_duty(value), now_s)
            }
            LegacyCommand::SerialTimeout { units_100ms } => {
                self.serial_timeout_s = (units_100ms > 0).then(|| f64::from(units_100ms) / 10.0)
            }
            LegacyCommand::Ramping { setting } => {
                self.settle(now_s);
                self.ramp = setting;
            }
            LegacyCommand::Deadband { data } => self.deadband = data,
            LegacyCommand::MinVoltage { data } => self.min_voltage_data = Some(data),
            LegacyCommand::MaxVoltage { data } => self.max_voltage_data = Some(data),
            LegacyCommand::Baud(b) => self.baud = Some(b.bits_per_s()),
            LegacyCommand::Other { .. } => {}
        }
    }

    fn apply_set(&mut self, command: SetCommand, now_s: f64) {
        match (command.kind, command.target) {
            (SetKind::Value, Target::Motor) => self.set_motor(
                command.channel,
                scaling::motor_value_to_duty(command.value),
                now_s,
            ),
            (SetKind::Value, Target::Ramp) => self.packet_ramp = Some(command.value),
            (SetKind::Timeout, _) => {
                self.serial_timeout_s =
                    (command.value > 0).then(|| f64::from(command.value) / 1000.0)
            }
            (SetKind::Shutdown, Target::Motor) => {
                self.settle(now_s);
                let down = command.value != 0;
                match command.channel.index() {
                    Some(i) => self.channels[i].shutdown = down,
                    None => self.channels.iter_mut().for_each(|c| c.shutdown = down),
                }
            }
            _ => {}
        }
    }

    fn answer(&mut self, framing: Framing, request: GetRequest, out: &mut Vec<u8>) {
        let idx = request.channel.index();
        let value = match (request.kind, idx) {
            (GetKind::Battery, _) => scaling::to_wire(self.battery_v, 0.1),
            (GetKind::Current, Some(i)) => {
                scaling::to_wire(self.current_a[i], self.cfg.current_scale_a_per_unit)
            }
            (GetKind::Temperature, Some(i)) => scaling::to_wire(self.temperature_c[i], 1.0),
            (GetKind::Value, Some(i)) if request.target == Target::Motor => {
                let last = self.last_valid_s.unwrap_or(0.0);
                scaling::duty_to_motor_value(self.channels[i].duty(last, self.rate_per_s()))
            }
            _ => 0,
        };
        let reply = Frame::Reply {
            address: self.cfg.address,
            framing,
            reply: Reply {
                kind: request.kind,
                raw: request.raw,
                value,
                target: request.target,
                channel: request.channel,
            },
        };
        if reply.encode(out).is_ok() {
            self.stats.replies += 1;
        }
    }

    /// Output duty of `channel` (One or Two; All gives channel 1) at `now_s`, in [-1, 1].
    /// Call [`EmulatedDriver::tick`] first for the serial timeout to apply.
    pub fn duty(&self, channel: Channel, now_s: f64) -> f64 {
        let i = channel.index().unwrap_or(0);
        if self.timed_out {
            return 0.0;
        }
        let mut d = self.channels[i].duty(now_s, self.rate_per_s());
        // A serial timeout that falls before `now_s` but was not ticked yet still stops.
        if let (Some(timeout), Some(last)) = (self.serial_timeout_s, self.last_valid_s)
            && now_s - last > timeout
        {
            d = 0.0;
        }
        d.clamp(-1.0, 1.0)
    }

    /// Commanded (pre-ramp) duty of a channel.
    pub fn target(&self, channel: Channel) -> f64 {
        self.channels[channel.index().unwrap_or(0)].target
    }

    /// `true` while the motors are stopped by the serial timeout.
    pub fn is_timed_out(&self) -> bool {
        self.timed_out
    }

    /// Serial timeout in force, s (`None` = disabled, the power-up state).
    pub fn serial_timeout_s(&self) -> Option<f64> {
        self.serial_timeout_s
    }

    /// Ramping setting in force, 1..=80.
    pub fn ramp(&self) -> u8 {
        self.ramp
    }

    /// The last packet ramping value ('R') received, -16383..=2047.
    pub fn packet_ramp(&self) -> Option<i16> {
        self.packet_ramp
    }

    pub fn deadband(&self) -> u8 {
        self.deadband
    }

    pub fn stats(&self) -> DriverStats {
        self.stats
    }

    pub fn decoder_stats(&self) -> DecoderStats {
        self.decoder.stats()
    }
}
