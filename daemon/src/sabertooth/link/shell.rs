//! The imperative shell of the link: owns the serial port, drives [`LinkCore`] with the real
//! clock, publishes [`LinkStatus`], reconnects with backoff.
//!
//! Why a dedicated thread and not `tokio-serial`: the port is used through `serialport`'s
//! blocking API (already a dependency, `default-features = false`), whose `flush` is a real
//! `tcdrain`, so "stop written and flushed" at shutdown means the bytes left the UART, and
//! blocking in it cannot stall the daemon's runtime; the link's timing does not depend on how
//! busy the runtime is; `set_duties` from the control loop's own std thread is a mutex slot
//! plus, when needed, an unpark of the link thread, no runtime needed; and it adds no crates
//! (tokio-serial pulls in mio-serial). The cost: two OS threads per link (the core thread,
//! which writes, and a reader thread that blocks in `read` with a timeout (`READ_POLL`) and
//! forwards bytes).
//!
//! The hand-over ([`DutySender::set_duties`]) always stores the duties and their timestamp in
//! the slot, but wakes the link thread only when the motor frames they encode differ from the
//! ones it was last woken for ([`motor_values`]; duties the link would clamp or refuse always
//! wake it): a control loop handing the same duties over every period costs no wake-up of the
//! link thread per tick. The link thread takes the slot whenever it wakes for any other reason
//! — its own timers: the keep-alive (`keepalive_interval_ms`), the telemetry poll, the
//! command's staleness deadline — so while the control thread hands duties over, the command
//! the link holds is refreshed at the latest at its staleness deadline, and the staleness
//! check (`command_staleness_ms`) still sees a silent control thread: nothing refreshes the
//! slot, the command goes stale, stop is sent (and the driver's serial timeout stops the
//! motors if even the link thread is silent).
//!
//! Loss of the line is detected three ways: the reader's `read` fails (port vanished: the
//! kernel reports hang-up), a write fails, or the core reports a reply timeout (packet
//! protocols only: the legacy protocol has no read-back, so a driver that silently stops
//! answering cannot be seen there). Each ends the session; the port is reopened by path after
//! a backoff that doubles from `reconnect_backoff_min_ms` to `reconnect_backoff_max_ms` and
//! starts again from the minimum only after a healthy session; "up" waits for the driver's
//! first reply ([`super::supervisor`]).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError, TryRecvError};
use std::sync::{Arc, Mutex};
use std::thread::{JoinHandle, Thread};
use std::time::Duration;

use serialport::SerialPort;
use tokio::sync::{oneshot, watch};

use super::config::Protocol;
use super::core::{LinkCore, LinkEvent, MotorDuties, motor_values};
use super::pacing::LineClock;
use super::supervisor::{HEALTHY_PERIOD, Supervisor};
use super::{LinkConfig, LinkError, LinkStatus};
use crate::time::Mono;
use crate::vocabulary::LinkState;

/// Read timeout of the reader thread: it wakes this often on an idle line only to look at its
/// stop flag, so this bounds how long ending a session waits for it (after the stop frames are
/// written). 100 ms: 10 idle wake-ups a second (at 20 ms, 50 a second, the reader thread took
/// 11 % of scomberd's CPU at 100 Hz control), and shutdown's stop, drain (at most
/// [`STOP_DRAIN_LIMIT`]) and this wait stay within the 400 ms the service gives the link.
const READ_POLL: Duration = Duration::from_millis(100);
/// Write timeout: a port that cannot take a frame within this is a lost line.
const WRITE_TIMEOUT: Duration = Duration::from_millis(500);
/// Longest wait without a deadline (the core always has one while connected).
const IDLE_WAIT: Duration = Duration::from_millis(200);
/// Longest wait at shutdown for the stop frames to leave the port's output buffer (two 10-byte
/// frames take 21 ms at 9600 baud).
const STOP_DRAIN_LIMIT: Duration = Duration::from_millis(200);

type ShutdownReply = oneshot::Sender<Result<(), LinkError>>;

/// Messages the link thread may have queued (reads, shutdown).
const CHANNEL_CAPACITY: usize = 64;

enum Msg {
    Bytes { session: u64, bytes: Vec<u8> },
    ReadFailed { session: u64, error: String },
    Shutdown(Option<ShutdownReply>),
}

/// The link thread's mailbox, sender side: a message goes into the bounded channel, then the
/// thread is unparked. The link thread waits with `park_timeout` and takes messages with
/// `try_recv` ([`Runner::wait`]), never blocking in the channel's own `recv_timeout`: the
/// channel wakes a blocked receiver while holding its waker's lock, so a woken link thread that
/// preempted the control thread (both on one core) went to sleep again on that lock and was
/// woken a second time when the control thread released it — two wake-ups and four context
/// switches per hand-over instead of one and two (`perf record -e sched:sched_switch`).
/// `Thread::unpark` takes no lock; its token is kept, so a wake-up before the wait is not lost.
#[derive(Clone)]
struct Post {
    tx: mpsc::SyncSender<Msg>,
    link: Thread,
}

impl Post {
    /// Queues `msg` (blocking while the channel is full) and wakes the link thread; `Err` if
    /// the link thread is gone.
    fn send(&self, msg: Msg) -> Result<(), ()> {
        self.tx.send(msg).map_err(|_| ())?;
        self.link.unpark();
        Ok(())
    }
}

/// What the senders and the link thread share of the duties.
#[derive(Default)]
struct Handover {
    /// The newest duties and when they were handed over; the link thread takes them.
    latest: Option<(MotorDuties, Mono)>,
    /// The motor values of the duties the link thread was last woken for (`None`: duties it
    /// would change or refuse, or none yet).
    woken_for: Option<[i16; 2]>,
    /// A wake-up was sent and the link thread has not taken the slot since.
    wake_pending: bool,
}

impl Handover {
    /// Stores `duties` handed over `at`; whether the link thread must be woken for them.
    fn store(&mut self, protocol: Protocol, duties: MotorDuties, at: Mono) -> bool {
        self.latest = Some((duties, at));
        let values = motor_values(protocol, duties);
        let changed = values.is_none() || values != self.woken_for;
        self.woken_for = values;
        let wake = changed && !self.wake_pending;
        self.wake_pending |= wake;
        wake
    }

    /// The link thread's side: the newest duties, if any came since the last take.
    fn take(&mut self) -> Option<(MotorDuties, Mono)> {
        self.wake_pending = false;
        self.latest.take()
    }
}

#[derive(Default)]
struct Slot {
    handover: Mutex<Handover>,
}

impl Slot {
    fn lock(&self) -> std::sync::MutexGuard<'_, Handover> {
        self.handover.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// Hands motor duties to the link from any thread (clone it into the control loop).
#[derive(Clone)]
pub struct DutySender {
    slot: Arc<Slot>,
    post: Post,
    protocol: Protocol,
}

impl DutySender {
    /// Non-blocking; the latest duties win; timestamped here. Wakes the link thread only if
    /// the motor frames would change (see the module).
    pub fn set_duties(&self, duties: MotorDuties) {
        let at = Mono::now();
        if self.slot.lock().store(self.protocol, duties, at) {
            // The link thread takes the slot whenever it wakes (`unpark` takes no lock and
            // allocates nothing); a gone thread means the link is shut down.
            self.post.link.unpark();
        }
    }
}

/// The running link. Dropping it without [`LinkHandle::shutdown`] still makes the link thread
/// send stop and close the port.
pub struct LinkHandle {
    duties: DutySender,
    status: watch::Receiver<LinkStatus>,
    thread: Option<JoinHandle<()>>,
    shut: bool,
}

impl LinkHandle {
    /// Validate `cfg` and start the link. Uses its own threads; works with or without a tokio
    /// runtime (only [`LinkHandle::shutdown`] is async).
    pub fn spawn(cfg: LinkConfig) -> Result<LinkHandle, LinkError> {
        cfg.validate()?;
        // Bounded: a reader that outruns the link thread waits instead of queueing without
        // limit. The control thread never sends here (duties go through the slot).
        let (tx, rx) = mpsc::sync_channel(CHANNEL_CAPACITY);
        let slot = Arc::new(Slot::default());
        let (status_tx, status_rx) = watch::channel(LinkStatus::default());
        let protocol = cfg.protocol;
        let runner_slot = slot.clone();
        let runner_tx = tx.clone();
        let thread = std::thread::Builder::new()
            .name("sabertooth-link".into())
            .spawn(move || {
                let mut runner = Runner {
                    core: LinkCore::new(&cfg),
                    supervisor: Supervisor::new(
                        cfg.protocol.framing().is_some(),
                        cfg.address,
                        cfg.reconnect_backoff_min(),
                        cfg.reconnect_backoff_max(),
                        HEALTHY_PERIOD,
                    ),
                    last_open_error: None,
                    line: LineClock::new(cfg.baud),
                    cfg,
                    rx,
                    post: Post {
                        tx: runner_tx,
                        link: std::thread::current(),
                    },
                    slot: runner_slot,
                    status_tx,
                    status: LinkStatus::default(),
                    session: 0,
                };
                runner.run();
            })
            .map_err(LinkError::Thread)?;
        let duties = DutySender {
            slot,
            post: Post {
                tx,
                link: thread.thread().clone(),
            },
            protocol,
        };
        Ok(LinkHandle {
            duties,
            status: status_rx,
            thread: Some(thread),
            shut: false,
        })
    }

    /// Non-blocking, latest wins, timestamped at the call; callable from any thread.
    pub fn set_duties(&self, duties: MotorDuties) {
        self.duties.set_duties(duties);
    }

    /// A clonable sender of duties for another thread.
    pub fn duty_sender(&self) -> DutySender {
        self.duties.clone()
    }

    pub fn status(&self) -> watch::Receiver<LinkStatus> {
        self.status.clone()
    }

    /// Stop both channels (written and flushed), close the port, end the threads.
    pub async fn shutdown(mut self) -> Result<(), LinkError> {
        self.shut = true;
        let (reply_tx, reply_rx) = oneshot::channel();
        if self
            .duties
            .post
            .send(Msg::Shutdown(Some(reply_tx)))
            .is_err()
        {
            return Err(LinkError::ThreadGone);
        }
        let result = reply_rx.await.unwrap_or(Err(LinkError::ThreadGone));
        if let Some(thread) = self.thread.take() {
            // The thread has already sent its result; joining only reaps it.
            let _ = tokio::task::spawn_blocking(move || thread.join()).await;
        }
        result
    }
}

impl Drop for LinkHandle {
    fn drop(&mut self) {
        if !self.shut {
            let _ = self.duties.post.send(Msg::Shutdown(None));
        }
    }
}

enum SessionEnd {
    Lost(String),
    /// Shutdown was asked; the result says whether stop was written and flushed.
    Shutdown(Option<ShutdownReply>, Result<(), LinkError>),
}

struct Runner {
    cfg: LinkConfig,
    core: LinkCore,
    /// State, backoff and diagnosis across sessions.
    supervisor: Supervisor,
    /// The last open error logged (each different one is said once, at warn).
    last_open_error: Option<String>,
    /// What the line still has to send of what was written.
    line: LineClock,
    rx: mpsc::Receiver<Msg>,
    /// The link thread's own sender side (for the reader threads).
    post: Post,
    slot: Arc<Slot>,
    status_tx: watch::Sender<LinkStatus>,
    status: LinkStatus,
    session: u64,
}

fn open(cfg: &LinkConfig) -> Result<Box<dyn SerialPort>, String> {
    let path = cfg.device_path.to_string_lossy();
    serialport::new(path.as_ref(), cfg.baud)
        .data_bits(serialport::DataBits::Eight)
        .parity(serialport::Parity::None)
        .stop_bits(serialport::StopBits::One)
        .flow_control(serialport::FlowControl::None)
        .timeout(WRITE_TIMEOUT)
        .open()
        .map_err(|e| format!("open {path}: {e}"))
}

struct Reader {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Reader {
    fn spawn(mut port: Box<dyn SerialPort>, session: u64, post: Post) -> Result<Reader, String> {
        port.set_timeout(READ_POLL)
            .map_err(|e| format!("set read timeout: {e}"))?;
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let thread = std::thread::Builder::new()
            .name("sabertooth-read".into())
            .spawn(move || {
                let mut buf = [0u8; 256];
                while !flag.load(Ordering::Relaxed) {
                    match port.read(&mut buf) {
                        Ok(0) => std::thread::sleep(READ_POLL),
                        Ok(n) => {
                            let bytes = buf[..n].to_vec();
                            if post.send(Msg::Bytes { session, bytes }).is_err() {
                                break;
                            }
                        }
                        Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                        Err(e) => {
                            let _ = post.send(Msg::ReadFailed {
                                session,
                                error: format!("read: {e}"),
                            });
                            break;
                        }
                    }
                }
            })
            .map_err(|e| format!("start reader thread: {e}"))?;
        Ok(Reader {
            stop,
            thread: Some(thread),
        })
    }

    fn stop(mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Runner {
    /// The next message, waiting at most `timeout` for one (or for duties: an unpark without a
    /// message returns `Timeout`, and the caller takes the slot whatever woke it).
    fn wait(&self, timeout: Duration) -> Result<Msg, RecvTimeoutError> {
        match self.rx.try_recv() {
            Ok(msg) => return Ok(msg),
            Err(TryRecvError::Disconnected) => return Err(RecvTimeoutError::Disconnected),
            Err(TryRecvError::Empty) => {}
        }
        std::thread::park_timeout(timeout);
        self.rx.try_recv().map_err(|e| match e {
            TryRecvError::Empty => RecvTimeoutError::Timeout,
            TryRecvError::Disconnected => RecvTimeoutError::Disconnected,
        })
    }

    fn publish(&mut self) {
        let t = self.core.telemetry();
        self.status.battery_v = t.battery_v;
        self.status.current_a = t.current_a;
        self.status.temperature_c = t.temperature_c;
        let status = self.status.clone();
        self.status_tx.send_if_modified(|s| {
            if *s != status {
                *s = status;
                true
            } else {
                false
            }
        });
    }

    fn set_state(&mut self, state: LinkState) {
        self.status.state = state;
        self.publish();
    }

    fn take_duties(&mut self, now: Mono) {
        let latest = self.slot.lock().take();
        if let Some((duties, at)) = latest
            && let Err(e) = self.core.set_duties(duties, at, now)
        {
            tracing::warn!("sabertooth link: {e}");
            self.status.duty_errors += 1;
            self.status.last_error = Some(e.to_string());
        }
    }

    fn run(&mut self) {
        let mut connected_once = false;
        loop {
            match open(&self.cfg) {
                Ok(port) => {
                    if connected_once {
                        self.status.reconnects += 1;
                    }
                    connected_once = true;
                    self.last_open_error = None;
                    match self.session(port) {
                        SessionEnd::Shutdown(reply, result) => {
                            self.finish(reply, result);
                            return;
                        }
                        SessionEnd::Lost(e) => self.session_lost(e),
                    }
                }
                Err(e) => {
                    if self.last_open_error.as_ref() != Some(&e) {
                        tracing::warn!("sabertooth link: {e} (retrying with backoff)");
                        self.last_open_error = Some(e.clone());
                    }
                    self.status.last_error = Some(e);
                    let state = self.supervisor.on_open_failed();
                    self.set_state(state);
                }
            }
            let backoff = self.supervisor.next_backoff();
            if let Some(reply) = self.wait_backoff(backoff) {
                let result = self.stop_while_down();
                self.finish(reply, result);
                return;
            }
        }
    }

    /// A session ended without shutdown: report it (a silent driver only once, with what is
    /// likely wrong, not once per reconnect).
    fn session_lost(&mut self, error: String) {
        let was_up = self.supervisor.state().is_up();
        let (state, diagnosis) = self.supervisor.on_session_end(Mono::now());
        if let Some(d) = diagnosis {
            tracing::warn!("sabertooth link: {d}");
            self.status.last_error = Some(d);
        } else if state == LinkState::NoReply {
            self.status.last_error = Some(self.supervisor.diagnosis());
        } else {
            if was_up {
                tracing::warn!("sabertooth link lost: {error}");
            } else {
                tracing::debug!("sabertooth link: no answer on this connect: {error}");
            }
            self.status.last_error = Some(error);
        }
        self.set_state(state);
    }

    fn finish(&mut self, reply: Option<ShutdownReply>, result: Result<(), LinkError>) {
        if let Err(e) = &result {
            self.status.last_error = Some(e.to_string());
        }
        self.set_state(LinkState::ShutDown);
        match reply {
            Some(r) => {
                let _ = r.send(result);
            }
            None => {
                if let Err(e) = result {
                    tracing::error!("sabertooth link: {e}");
                }
            }
        }
    }

    /// Wait out a backoff while keeping the latest duties; `Some` if shutdown was asked.
    fn wait_backoff(&mut self, backoff: Duration) -> Option<Option<ShutdownReply>> {
        let until = Mono::now() + backoff;
        loop {
            let left = until.saturating_duration_since(Mono::now());
            if left.is_zero() {
                return None;
            }
            let msg = self.wait(left);
            // Whatever woke us, take the latest duties (a dropped wake-up loses nothing).
            self.take_duties(Mono::now());
            match msg {
                Ok(Msg::Shutdown(reply)) => return Some(reply),
                Ok(Msg::Bytes { .. } | Msg::ReadFailed { .. }) => {}
                Err(RecvTimeoutError::Timeout) => return None,
                Err(RecvTimeoutError::Disconnected) => return Some(None),
            }
        }
    }

    /// Shutdown asked while the line is down: one attempt to open it and write stop.
    fn stop_while_down(&mut self) -> Result<(), LinkError> {
        let mut port = open(&self.cfg).map_err(LinkError::StopNotWritten)?;
        let now = Mono::now();
        self.core.on_connect(now);
        self.core.shutdown(now);
        self.write_stop(port.as_mut())
            .map_err(LinkError::StopNotWritten)
    }

    /// Write the stop the core has queued ahead of anything still buffered: what the port has
    /// not sent yet is dropped (stop must not wait behind a backlog of older commands), stop is
    /// written, then the output drains, bounded by [`STOP_DRAIN_LIMIT`].
    fn write_stop(&mut self, port: &mut dyn SerialPort) -> Result<(), String> {
        if let Err(e) = port.clear(serialport::ClearBuffer::Output) {
            tracing::warn!("sabertooth link: could not drop unsent output before stop: {e}");
        }
        self.line.reset();
        self.write_pending(port)?;
        let until = Mono::now() + STOP_DRAIN_LIMIT;
        loop {
            match port.bytes_to_write() {
                Ok(0) => break,
                Ok(n) if Mono::now() >= until => {
                    return Err(format!(
                        "{n} bytes of stop still unsent after {} ms",
                        STOP_DRAIN_LIMIT.as_millis()
                    ));
                }
                Ok(_) => std::thread::sleep(Duration::from_millis(1)),
                // No output count on this port: the drain below still waits for the bytes.
                Err(_) => break,
            }
        }
        port.flush().map_err(|e| format!("flush: {e}"))
    }

    fn write_pending(&mut self, port: &mut dyn SerialPort) -> Result<(), String> {
        while let Some(t) = self.core.poll_transmit() {
            port.write_all(&t.bytes)
                .map_err(|e| format!("write: {e}"))?;
            self.line.wrote(t.bytes.len(), Mono::now());
            self.status.frames_sent += 1;
        }
        Ok(())
    }

    /// Write queued frames no faster than the line carries them ([`super::pacing`]); the rest
    /// stays queued in the core, where newer motor commands replace older ones.
    fn write_paced(&mut self, port: &mut dyn SerialPort) -> Result<(), String> {
        while self.core.has_transmit() && self.line.may_write(Mono::now()) {
            let Some(t) = self.core.poll_transmit() else {
                break;
            };
            port.write_all(&t.bytes)
                .map_err(|e| format!("write: {e}"))?;
            self.line.wrote(t.bytes.len(), Mono::now());
            self.status.frames_sent += 1;
        }
        Ok(())
    }

    fn session(&mut self, mut port: Box<dyn SerialPort>) -> SessionEnd {
        self.session += 1;
        let session = self.session;
        let reader = match port.try_clone() {
            Ok(clone) => match Reader::spawn(clone, session, self.post.clone()) {
                Ok(r) => r,
                Err(e) => return SessionEnd::Lost(e),
            },
            Err(e) => return SessionEnd::Lost(format!("clone port: {e}")),
        };
        let opened = Mono::now();
        self.line.reset();
        self.core.on_connect(opened);
        let state = self.supervisor.on_open(opened);
        self.set_state(state);
        let end = loop {
            if let Err(e) = self.write_paced(port.as_mut()) {
                break SessionEnd::Lost(e);
            }
            let mut lost = None;
            while let Some(ev) = self.core.poll_event() {
                match ev {
                    LinkEvent::ReplyTimeout => {
                        self.status.reply_timeouts += 1;
                        lost = Some("driver did not answer within reply_timeout_ms".to_string());
                    }
                    LinkEvent::Decode(e) => {
                        self.status.decode_errors += 1;
                        tracing::debug!("sabertooth link: {e}");
                    }
                    LinkEvent::Telemetry => {
                        let state = self.supervisor.on_answer(Mono::now());
                        self.status.state = state;
                    }
                }
            }
            self.publish();
            if let Some(e) = lost {
                break SessionEnd::Lost(e);
            }
            let now = Mono::now();
            let mut wait = self
                .core
                .poll_timeout()
                .map_or(IDLE_WAIT, |t| t.saturating_duration_since(now));
            if self.core.has_transmit() {
                wait = wait.min(self.line.next_write(now).saturating_duration_since(now));
            }
            let msg = self.wait(wait);
            // Whatever woke us, take the latest duties (a dropped wake-up loses nothing).
            self.take_duties(Mono::now());
            match msg {
                Ok(Msg::Bytes { session: s, bytes }) if s == session => {
                    self.core.handle_input(&bytes, Mono::now())
                }
                Ok(Msg::ReadFailed { session: s, error }) if s == session => {
                    break SessionEnd::Lost(error);
                }
                Ok(Msg::Bytes { .. } | Msg::ReadFailed { .. }) => {}
                Ok(Msg::Shutdown(reply)) => {
                    let now = Mono::now();
                    self.core.shutdown(now);
                    let result = self.write_stop(port.as_mut());
                    reader.stop();
                    drop(port);
                    return SessionEnd::Shutdown(reply, result.map_err(LinkError::StopNotWritten));
                }
                Err(RecvTimeoutError::Timeout) => {}
                // Cannot happen (the runner holds a sender); end as a shutdown would.
                Err(RecvTimeoutError::Disconnected) => {
                    self.core.shutdown(Mono::now());
                    let result = self
                        .write_stop(port.as_mut())
                        .map_err(LinkError::StopNotWritten);
                    break SessionEnd::Shutdown(None, result);
                }
            }
            self.core.handle_timeout(Mono::now());
        };
        reader.stop();
        drop(port);
        self.core.on_disconnect();
        end
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn duties(channel_1: f64, channel_2: f64) -> MotorDuties {
        MotorDuties {
            channel_1,
            channel_2,
        }
    }

    #[test]
    fn the_link_thread_is_woken_only_when_the_frames_would_change() {
        let mut h = Handover::default();
        let p = Protocol::Packet;
        let t = |ms: u64| Mono::from_ns(ms * 1_000_000);
        assert!(
            h.store(p, duties(0.5, 0.0), t(0)),
            "the first duties wake it"
        );
        // Not taken yet: a change rides on the pending wake-up.
        assert!(!h.store(p, duties(0.6, 0.0), t(10)));
        assert_eq!(h.take(), Some((duties(0.6, 0.0), t(10))));
        // The same duties, or ones encoding the same motor values: stored, no wake-up.
        assert!(!h.store(p, duties(0.6, 0.0), t(20)));
        assert!(!h.store(p, duties(0.60001, 0.0), t(30)));
        // ... and taken with their timestamp when the link thread wakes on its own timers.
        assert_eq!(h.take(), Some((duties(0.60001, 0.0), t(30))));
        assert_eq!(
            h.take(),
            None,
            "nothing new: a silent sender refreshes nothing"
        );
        // A changed channel wakes it.
        assert!(h.store(p, duties(0.6, -0.1), t(40)));
        h.take();
        // Duties the link clamps or refuses wake it every time (each is reported).
        assert!(h.store(p, duties(f64::NAN, 0.0), t(50)));
        h.take();
        assert!(h.store(p, duties(f64::NAN, 0.0), t(60)));
        h.take();
        assert!(h.store(p, duties(2.0, 0.0), t(70)));
        h.take();
        // Back to valid duties, even the earlier ones: a wake-up.
        assert!(h.store(p, duties(0.6, -0.1), t(80)));
    }
}
