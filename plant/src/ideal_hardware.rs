//! The ideal-motor hardware player's core, for harnesses that play the vehicle for a real
//! scomberd without the physics (the benchmark, the daemon's failsafe suite): the emulated
//! Sabertooth 2x32 answering what the daemon wrote, and two ideal motors (crank Hz = duty x
//! `hz_per_duty` from the daemon's own config, so its encoders agree with its speed loops)
//! whose counts integrate the driver's duties. No clock and no I/O: the caller owns the pty,
//! the counter files, the IMU publisher and the time.

use scomber_daemon::sabertooth::{Channel, Decoder, DriverConfig, EmulatedDriver, Frame};
use scomber_daemon::service::config::DaemonConfig;

/// The ideal motors' constants, from the daemon's own loaded config: crank Hz per unit duty and
/// counts per crank revolution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdealMotors {
    pub fin_hz_per_duty: f64,
    pub fin_counts_per_rev: f64,
    pub tail_hz_per_duty: f64,
    pub tail_counts_per_rev: f64,
}

impl IdealMotors {
    pub fn from_config(cfg: &DaemonConfig) -> IdealMotors {
        let (l, e) = (&cfg.ngc.speed_loops, &cfg.ngc.encoders);
        IdealMotors {
            fin_hz_per_duty: l.fin.hz_per_duty,
            fin_counts_per_rev: f64::from(e.fin.counts_per_rev) * e.fin.gear_ratio,
            tail_hz_per_duty: l.tail.hz_per_duty,
            tail_counts_per_rev: f64::from(e.tail.counts_per_rev) * e.tail.gear_ratio,
        }
    }

    /// Counts per second at duty 1, (fin, tail) = (channel 1, channel 2).
    fn counts_per_duty_s(&self) -> [f64; 2] {
        [
            self.fin_hz_per_duty * self.fin_counts_per_rev,
            self.tail_hz_per_duty * self.tail_counts_per_rev,
        ]
    }
}

/// The driver and the ideal motors (fin on channel 1, tail on channel 2, as in
/// `configs/sim.toml`).
pub struct IdealHardware {
    driver: EmulatedDriver,
    counts_per_duty_s: [f64; 2],
    counts: [f64; 2],
    decoder: Decoder,
}

impl IdealHardware {
    pub fn new(motors: IdealMotors, driver: DriverConfig) -> IdealHardware {
        IdealHardware {
            driver: EmulatedDriver::new(driver),
            counts_per_duty_s: motors.counts_per_duty_s(),
            counts: [0.0; 2],
            decoder: Decoder::new(),
        }
    }

    /// What the driver reports: battery V, motor current A and temperature °C per channel.
    pub fn set_telemetry(&mut self, battery_v: f64, current_a: [f64; 2], temperature_c: [f64; 2]) {
        self.driver
            .set_telemetry(battery_v, current_a, temperature_c);
    }

    /// Bytes the daemon wrote, read at `now_s`: the driver's answers are appended to `replies`,
    /// and every frame decoded from the bytes is handed to `on_frame` (a harness records what
    /// was commanded on the wire).
    pub fn receive(
        &mut self,
        bytes: &[u8],
        now_s: f64,
        replies: &mut Vec<u8>,
        mut on_frame: impl FnMut(&Frame),
    ) {
        self.driver.receive_into(bytes, now_s, replies);
        self.decoder.push(bytes);
        while let Some(item) = self.decoder.next() {
            if let Ok(frame) = item {
                on_frame(&frame);
            }
        }
    }

    /// The line was unplugged: a partial frame is forgotten.
    pub fn line_reset(&mut self) {
        self.decoder.reset();
    }

    /// Advances the driver (ramp, serial timeout) to `now_s` and integrates the motors' counts
    /// over the `dt_s` that ended then; a frozen channel keeps its count.
    pub fn advance(&mut self, now_s: f64, dt_s: f64, frozen: [bool; 2]) {
        self.driver.tick(now_s);
        for (i, ch) in [Channel::One, Channel::Two].into_iter().enumerate() {
            if !frozen[i] {
                self.counts[i] += self.driver.duty(ch, now_s) * self.counts_per_duty_s[i] * dt_s;
            }
        }
    }

    /// The counts (fin, tail), rounded as a counter reports them.
    pub fn counts(&self) -> [i64; 2] {
        [self.counts[0].round() as i64, self.counts[1].round() as i64]
    }

    pub fn driver(&self) -> &EmulatedDriver {
        &self.driver
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scomber_daemon::sabertooth::{Address, Framing, SetCommand, SetKind, Target};

    fn motors() -> IdealMotors {
        IdealMotors {
            fin_hz_per_duty: 4.0,
            fin_counts_per_rev: 640.0,
            tail_hz_per_duty: 5.0,
            tail_counts_per_rev: 1216.0,
        }
    }

    fn set(channel: Channel, value: i16) -> Vec<u8> {
        let mut bytes = Vec::new();
        Frame::Set {
            address: Address::default(),
            framing: Framing::Checksum,
            command: SetCommand {
                kind: SetKind::Value,
                value,
                target: Target::Motor,
                channel,
            },
        }
        .encode(&mut bytes)
        .unwrap();
        bytes
    }

    #[test]
    fn counts_follow_the_drivers_duty_and_frames_are_reported() {
        let mut hw = IdealHardware::new(motors(), DriverConfig::default());
        let mut replies = Vec::new();
        let mut seen = Vec::new();
        let mut bytes = set(Channel::One, 2047);
        bytes.extend(set(Channel::Two, -2047));
        hw.receive(&bytes, 0.0, &mut replies, |f| seen.push(*f));
        assert_eq!(seen.len(), 2);
        // 1 s at full duty, in 1 ms steps (the ramp, if any, is over by then).
        for k in 1..=1000 {
            hw.advance(k as f64 * 1e-3, 1e-3, [false, false]);
        }
        let [fin, tail] = hw.counts();
        assert!(fin > 0 && tail < 0, "fin {fin}, tail {tail}");
        assert!(
            (fin as f64 - 4.0 * 640.0).abs() < 0.3 * 4.0 * 640.0,
            "fin {fin}"
        );
        let frozen_at = hw.counts();
        hw.advance(1.1, 0.1, [true, false]);
        assert_eq!(hw.counts()[0], frozen_at[0]);
        assert_ne!(hw.counts()[1], frozen_at[1]);
    }
}
