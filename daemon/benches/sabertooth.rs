//! Sabertooth codec and link benchmarks (`cargo bench -p scomber-daemon --bench sabertooth`).
//!
//! - encode and decode throughput (bytes/s) of a mixed stream of frames;
//! - link latency: time from `set_duties` to the last byte of the resulting motor frames read
//!   on the pty peer (which runs the emulated driver, so Gets are answered), compared with
//!   the wire time of those frames at 9600 and 115200 baud (10 bits per byte, 8N1) and with a
//!   baseline measured in the same process: the same bytes written straight into a pty and
//!   read back. A pty has no baud rate, so the measured time is the software's share; the
//!   ratio to wire time says how much the link adds to what the real line costs anyway.

use std::hint::black_box;
use std::io::{Read, Write};
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use scomber_daemon::sabertooth::packet::{GetKind, SetKind};
use scomber_daemon::sabertooth::{
    Address, Channel, Decoder, DriverConfig, EmulatedDriver, Frame, Framing, GetRequest,
    LegacyCommand, LinkConfig, LinkHandle, MotorDuties, Protocol, Reply, SetCommand, Target,
};
use serialport::{SerialPort, TTYPort};

fn sample_frames() -> Vec<Frame> {
    let address = Address::default();
    let mut frames = Vec::new();
    for i in 0..64i16 {
        let framing = if i % 2 == 0 {
            Framing::Checksum
        } else {
            Framing::Crc
        };
        frames.push(Frame::Set {
            address,
            framing,
            command: SetCommand {
                kind: SetKind::Value,
                value: i * 61 - 2000,
                target: Target::Motor,
                channel: Channel::One,
            },
        });
        frames.push(Frame::Get {
            address,
            framing,
            request: GetRequest {
                kind: GetKind::Current,
                raw: false,
                target: Target::Motor,
                channel: Channel::Two,
            },
        });
        frames.push(Frame::Reply {
            address,
            framing,
            reply: Reply {
                kind: GetKind::Battery,
                raw: false,
                value: 240 + i,
                target: Target::Motor,
                channel: Channel::One,
            },
        });
        frames.push(Frame::Legacy {
            address,
            command: LegacyCommand::MotorBackward {
                motor: Channel::Two,
                speed: (i as u8) * 2,
            },
        });
    }
    frames
}

fn codec(c: &mut Criterion) {
    let frames = sample_frames();
    let mut stream = Vec::new();
    for f in &frames {
        f.encode(&mut stream).ok();
    }
    let mut g = c.benchmark_group("sabertooth_codec");
    g.throughput(Throughput::Bytes(stream.len() as u64));
    g.bench_function("encode", |b| {
        let mut out = Vec::with_capacity(stream.len());
        b.iter(|| {
            out.clear();
            for f in &frames {
                f.encode(&mut out).ok();
            }
            black_box(out.len())
        })
    });
    g.bench_function("decode", |b| {
        b.iter(|| {
            let mut d = Decoder::new();
            d.push(black_box(&stream));
            let mut n = 0;
            while let Some(item) = d.next() {
                n += usize::from(item.is_ok());
            }
            assert_eq!(n, frames.len());
            n
        })
    });
    g.finish();
}

/// The driver end of a pty running the emulated driver.
struct Peer {
    master: TTYPort,
    driver: EmulatedDriver,
    decoder: Decoder,
    t0: Instant,
    _slave: TTYPort,
}

impl Peer {
    fn new() -> Option<(Peer, String)> {
        let (mut master, slave) = TTYPort::pair().ok()?;
        master.set_timeout(Duration::from_millis(1)).ok()?;
        let name = slave.name()?;
        let mut driver = EmulatedDriver::new(DriverConfig::default());
        driver.set_telemetry(24.0, [1.0, 1.0], [30.0, 30.0]);
        Some((
            Peer {
                master,
                driver,
                decoder: Decoder::new(),
                t0: Instant::now(),
                _slave: slave,
            },
            name,
        ))
    }

    /// Read until the channel-2 motor frame with `value` has arrived; answer Gets meanwhile.
    fn wait_for_motor_2(&mut self, value: i16) -> bool {
        let until = Instant::now() + Duration::from_secs(2);
        let mut buf = [0u8; 256];
        while Instant::now() < until {
            let n = self.master.read(&mut buf).unwrap_or(0);
            if n == 0 {
                continue;
            }
            let reply = self
                .driver
                .receive(&buf[..n], self.t0.elapsed().as_secs_f64());
            if !reply.is_empty() {
                let _ = self.master.write_all(&reply);
            }
            self.decoder.push(&buf[..n]);
            while let Some(item) = self.decoder.next() {
                if let Ok(Frame::Set { command, .. }) = item
                    && command.kind == SetKind::Value
                    && command.target == Target::Motor
                    && command.channel == Channel::Two
                    && command.value == value
                {
                    return true;
                }
            }
        }
        false
    }
}

fn median_and_p99(mut v: Vec<Duration>) -> (Duration, Duration) {
    v.sort();
    let m = v.get(v.len() / 2).copied().unwrap_or_default();
    let p = v.get(v.len() * 99 / 100).copied().unwrap_or_default();
    (m, p)
}

/// Raw pty baseline: write `bytes` on the slave, read them all on the master.
fn raw_pty_latency(bytes: &[u8], samples: usize) -> Option<Duration> {
    let (mut master, mut slave) = TTYPort::pair().ok()?;
    master.set_timeout(Duration::from_millis(100)).ok()?;
    let mut times = Vec::with_capacity(samples);
    let mut buf = [0u8; 64];
    for _ in 0..samples {
        let t = Instant::now();
        slave.write_all(bytes).ok()?;
        let mut got = 0;
        while got < bytes.len() {
            got += master.read(&mut buf).ok()?;
        }
        times.push(t.elapsed());
    }
    Some(median_and_p99(times).0)
}

fn link_latency(c: &mut Criterion) {
    let mut g = c.benchmark_group("sabertooth_link");
    g.sample_size(30);
    for baud in [9600u32, 115_200] {
        let Some((mut peer, name)) = Peer::new() else {
            eprintln!("no pty available: link latency skipped");
            return;
        };
        let cfg = LinkConfig {
            device_path: name.into(),
            baud,
            protocol: Protocol::Packet,
            telemetry_interval_ms: 100,
            ..LinkConfig::default()
        };
        let link = match LinkHandle::spawn(cfg) {
            Ok(l) => l,
            Err(e) => {
                eprintln!("link did not start: {e}");
                return;
            }
        };
        let mut k = 0i16;
        let mut one = |peer: &mut Peer| -> Option<Duration> {
            k = (k + 1) % 1000;
            let duty = f64::from(k + 1) / 2047.0;
            let value = k + 1;
            let t = Instant::now();
            link.set_duties(MotorDuties {
                channel_1: duty,
                channel_2: duty,
            });
            peer.wait_for_motor_2(value).then(|| t.elapsed())
        };
        // Our own samples for the printed ratios.
        let mut samples = Vec::new();
        for _ in 0..300 {
            if let Some(d) = one(&mut peer) {
                samples.push(d);
            }
        }
        // Two Set frames, 9 bytes each, channel 2 last.
        let frame_bytes = 18.0;
        let wire = Duration::from_secs_f64(frame_bytes * 10.0 / f64::from(baud));
        let baseline = raw_pty_latency(&[128u8; 18], 300).unwrap_or_default();
        let lost = 300 - samples.len();
        let (median, p99) = median_and_p99(samples);
        println!(
            "sabertooth link @ {baud} baud: command -> last byte on pty: median {:.1} us, p99 {:.1} us ({lost} lost); \
             wire time of the 18-byte command {:.1} us; ratio median/wire = {:.3}, p99/wire = {:.3}; \
             raw pty write->read baseline {:.1} us, ratio median/baseline = {:.1}",
            median.as_secs_f64() * 1e6,
            p99.as_secs_f64() * 1e6,
            wire.as_secs_f64() * 1e6,
            median.as_secs_f64() / wire.as_secs_f64(),
            p99.as_secs_f64() / wire.as_secs_f64(),
            baseline.as_secs_f64() * 1e6,
            median.as_secs_f64() / baseline.as_secs_f64().max(1e-9),
        );
        g.bench_function(format!("command_to_last_byte_{baud}"), |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    total += one(&mut peer).unwrap_or(Duration::from_secs(2));
                }
                total
            })
        });
        drop(link);
    }
    g.finish();
}

criterion_group!(benches, codec, link_latency);
criterion_main!(benches);
