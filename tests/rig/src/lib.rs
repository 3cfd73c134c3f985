//! The one test rig of the suites (`tests/*.rs`) and the benchmark (`tests/bench`):
//!
//! - this module: builds `scomberd` and `scomber-plant` once ([`bin_dir`]), writes a per-test
//!   sim config (unique bus prefix, pty and counter paths, so tests run in parallel: [`Rig`]),
//!   runs both as real processes, and watches the daemon's `VehicleState` and the plant's truth;
//! - [`hardware`]: the ideal-motor player (emulated driver behind a pty, counter files, IMU) for
//!   a real `scomberd` without the physics;
//! - [`procs`]: process guards, busy-loop load, temp dirs, `/proc` readings;
//! - [`alloc`]: the counting allocator;
//! - [`sensor_setup`]: the directory and config a sensor driver's test runs on.
//!
//! Binaries: the root package cannot use `CARGO_BIN_EXE_*` for other packages' binaries, so
//! the first test runs `cargo build -p scomber-daemon -p scomber-plant --bins` once (same
//! cargo, same profile, same target directory as this test executable, found from its path)
//! and runs them from there. Always fresh, whatever `cargo test` invocation started us.
//!
//! Everything a test starts, it stops: [`Proc`] kills (SIGKILL) and reaps its child on drop
//! (a [`procs::ChildGuard`]), also while unwinding from a failed assertion (then it prints the
//! child's log tail), and [`Rig`] removes its directory.

pub mod alloc;
pub mod hardware;
pub mod procs;
pub mod sensor_setup;

pub use sensor_setup::SensorSetup;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use scomber_daemon::bus::messages::link_state_from_u32;
use scomber_daemon::bus::{
    BusError, CommandReply, CommandRequest, Event, Ipc, MonitorBus, VehicleState,
};
use scomber_daemon::time::monotonic_ns;
use scomber_daemon::vocabulary::LinkState;
use scomber_plant::hil::{PlantTruth, TruthSubscriber};

use crate::procs::ChildGuard;

/// Poll period of every wait, ms.
const POLL: Duration = Duration::from_millis(10);

/// Directory of the built binaries (`target/<profile>`), building them on first use.
pub fn bin_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        // <target>/<profile>/deps/<this test>
        let exe = std::env::current_exe().expect("test executable path");
        let profile_dir = exe
            .parent()
            .and_then(Path::parent)
            .expect("test executable lives in <target>/<profile>/deps")
            .to_path_buf();
        let target_dir = profile_dir.parent().expect("target dir").to_path_buf();
        let profile = profile_dir
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("debug")
            .to_string();
        let mut cmd = Command::new(env!("CARGO"));
        cmd.current_dir(env!("CARGO_MANIFEST_DIR"))
            .args([
                "build",
                "--quiet",
                "-p",
                "scomber-daemon",
                "-p",
                "scomber-plant",
                "--bins",
            ])
            .arg("--target-dir")
            .arg(&target_dir);
        match profile.as_str() {
            "debug" => {}
            "release" => {
                cmd.arg("--release");
            }
            other => {
                cmd.args(["--profile", other]);
            }
        }
        let status = cmd.status().expect("run cargo build for the HIL binaries");
        assert!(
            status.success(),
            "cargo build of scomberd/scomber-plant failed: {status}"
        );
        profile_dir
    })
}

/// A fresh, empty directory `name` for a test's files (its config, ptys, counter files, logs):
/// on tmpfs when there is one (counter-file renames on a disk can block: ext4 + discard), else
/// in the system temp dir. Whatever a previous run left there is removed first.
pub fn fresh_dir(name: &str) -> PathBuf {
    let base = if Path::new("/dev/shm").is_dir() {
        PathBuf::from("/dev/shm")
    } else {
        std::env::temp_dir()
    };
    let dir = base.join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create test dir");
    dir
}

/// The workspace's configs/ directory (absolute).
pub fn configs_dir() -> PathBuf {
    repo().join("configs")
}

/// The repository root (this crate lives in `tests/rig`).
pub fn repo() -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .canonicalize()
        .unwrap_or_else(|_| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")))
}

/// A child process with its log, killed and reaped when dropped (its [`ChildGuard`]); its log
/// tail is printed when the test fails.
pub struct Proc {
    pub name: String,
    child: ChildGuard,
    log: PathBuf,
}

impl Proc {
    pub fn spawn(name: &str, exe: &Path, args: &[&str], log: PathBuf) -> Proc {
        let out = std::fs::File::create(&log).expect("create child log");
        let err = out.try_clone().expect("clone child log");
        let child = Command::new(exe)
            .args(args)
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err)
            .spawn()
            .unwrap_or_else(|e| panic!("spawn {}: {e}", exe.display()));
        Proc {
            name: name.to_string(),
            child: ChildGuard::new(child, name),
            log,
        }
    }

    pub fn pid(&self) -> i32 {
        self.child.pid() as i32
    }

    /// Sends `signal` (libc::SIGTERM, SIGKILL, ...).
    pub fn signal(&self, signal: i32) {
        self.child.signal(signal);
    }

    /// Waits up to `timeout` for the child to exit; `None` if it did not.
    pub fn wait_exit(&mut self, timeout: Duration) -> Option<ExitStatus> {
        self.child.wait_exit(timeout, POLL)
    }

    /// The last `n` lines of the child's log.
    pub fn log_tail(&self, n: usize) -> String {
        let text = std::fs::read_to_string(&self.log).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(n)..].join("\n")
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("---- {} log (tail) ----\n{}", self.name, self.log_tail(25));
        }
    }
}

/// One test's plant + daemon + observers on a private prefix and private paths.
pub struct Rig {
    pub tag: String,
    pub dir: PathBuf,
    pub config: PathBuf,
    pub prefix: String,
    pub device: PathBuf,
    pub fin_count: PathBuf,
    pub tail_count: PathBuf,
    pub serial_timeout: Duration,
    pub truth_period: Duration,
    pub plant_step: Duration,
    // Processes before the bus handles: dropped (killed) first.
    pub daemon: Option<Proc>,
    pub ahrs: Option<Proc>,
    pub gnss: Option<Proc>,
    pub plant: Option<Proc>,
    starts: u32,
    monitor: Option<MonitorBus<Ipc>>,
    truth: Option<TruthSubscriber<Ipc>>,
    /// The newest state / truth seen by the waits.
    pub last_state: Option<VehicleState>,
    pub last_truth: Option<PlantTruth>,
}

impl Rig {
    /// Writes the config; starts nothing yet.
    pub fn new(tag: &str) -> Rig {
        Rig::with_imu_output(tag, "bus")
    }

    /// As [`Rig::new`], the plant sending its IMU as `imu_output` (`plant.imu_output`: `bus`,
    /// or a serial AHRS, `vectornav` or `nmea`, on a pty in the rig's directory for
    /// [`Rig::start_ahrs`]).
    pub fn with_imu_output(tag: &str, imu_output: &str) -> Rig {
        Rig::with_config(tag, imu_output, "")
    }

    /// As [`Rig::with_imu_output`], with `extra` TOML appended to the rig's config (e.g. a
    /// `[plant.position_fix]` table).
    pub fn with_config(tag: &str, imu_output: &str, extra: &str) -> Rig {
        Rig::with_bus_and_config(tag, imu_output, "", extra)
    }

    /// As [`Rig::with_config`], with `bus_extra` TOML lines added to the rig's `[bus]` table
    /// (e.g. `state_rate_hz = 100.0`).
    pub fn with_bus_and_config(tag: &str, imu_output: &str, bus_extra: &str, extra: &str) -> Rig {
        // The test's own log: warnings and errors; RUST_LOG still overrides.
        scomber_daemon::service::logging::init("warn");
        let unique = format!("{}-{tag}", std::process::id());
        let dir = fresh_dir(&format!("scomber-hil-{unique}"));
        let prefix = format!("hiltest-{unique}");
        let device = dir.join("ttySABER");
        let fin_count = dir.join("counter/counter0/count0/count");
        let tail_count = dir.join("counter/counter0/count1/count");
        let config = dir.join("sim.toml");
        let text = format!(
            "include = [{sim:?}]\n\n[bus]\nprefix = {prefix:?}\n{bus_extra}\n\n[link]\ndevice_path = {device:?}\n\n\
             [encoder_files]\nfin_count_path = {fin:?}\ntail_count_path = {tail:?}\n\n\
             [ahrs]\ndevice_path = {ahrs:?}\n\n[gnss]\ndevice_path = {gnss:?}\n\n[plant]\nimu_output = {imu_output:?}\n{extra}",
            sim = configs_dir().join("sim.toml").display().to_string(),
            device = device.display().to_string(),
            fin = fin_count.display().to_string(),
            tail = tail_count.display().to_string(),
            ahrs = dir.join("ttyAHRS").display().to_string(),
            gnss = dir.join("ttyGNSS").display().to_string(),
        );
        std::fs::write(&config, text).expect("write test config");
        // The timeouts the bounds below derive from, read back as the processes will.
        let cfg = scomber_plant::hil::SimConfig::load(&config).expect("test config is valid");
        Rig {
            tag: tag.to_string(),
            serial_timeout: Duration::from_millis(u64::from(cfg.daemon.link.serial_timeout_ms)),
            truth_period: Duration::from_secs_f64(1.0 / cfg.plant.truth_rate_hz),
            plant_step: Duration::from_secs_f64(cfg.plant.step_s),
            dir,
            config,
            prefix,
            device,
            fin_count,
            tail_count,
            daemon: None,
            ahrs: None,
            gnss: None,
            plant: None,
            starts: 0,
            monitor: None,
            truth: None,
            last_state: None,
            last_truth: None,
        }
    }

    fn spawn(&mut self, name: &str, exe: &str, args: &[&str]) -> Proc {
        self.starts += 1;
        let log = self.dir.join(format!("{name}-{}.log", self.starts));
        let config = self.config.display().to_string();
        let mut all: Vec<&str> = args.to_vec();
        all.extend(["--config", config.as_str()]);
        Proc::spawn(
            &format!("{name} [{}]", self.tag),
            &bin_dir().join(exe),
            &all,
            log,
        )
    }

    /// Starts `scomber-plant hil` and waits until its pty, counters and truth are there.
    pub fn start_plant(&mut self) {
        assert!(self.plant.is_none(), "plant already running");
        let p = self.spawn("plant", "scomber-plant", &["hil"]);
        self.plant = Some(p);
        if self.truth.is_none() {
            self.truth = Some(
                TruthSubscriber::<Ipc>::open(&self.prefix, "hil-test-truth")
                    .expect("open the truth topic"),
            );
        }
        let started_ns = monotonic_ns();
        self.wait_truth(
            Duration::from_secs(15),
            "the plant publishing its truth",
            |t| t.stamp_ns > started_ns,
        );
        assert!(
            std::fs::read_link(&self.device).is_ok(),
            "pty symlink at {}",
            self.device.display()
        );
        assert!(self.fin_count.is_file() && self.tail_count.is_file());
    }

    /// Runs a second `scomber-plant hil` on the same config and returns its exit status and log
    /// (it is expected to refuse to start).
    pub fn run_second_plant(&mut self, timeout: Duration) -> (Option<ExitStatus>, String) {
        let mut p = self.spawn("plant-2", "scomber-plant", &["hil"]);
        let status = p.wait_exit(timeout);
        let log = p.log_tail(10);
        (status, log)
    }

    /// Starts `scomber-ahrs` (reading the plant's emulated AHRS when `plant.imu_output` is a
    /// serial protocol).
    pub fn start_ahrs(&mut self) {
        assert!(self.ahrs.is_none(), "scomber-ahrs already running");
        let a = self.spawn("scomber-ahrs", "scomber-ahrs", &[]);
        self.ahrs = Some(a);
    }

    /// Starts `scomber-gnss` (reading the plant's emulated receiver when `plant.fix_output` is
    /// `nmea`).
    pub fn start_gnss(&mut self) {
        assert!(self.gnss.is_none(), "scomber-gnss already running");
        let g = self.spawn("scomber-gnss", "scomber-gnss", &[]);
        self.gnss = Some(g);
    }

    /// Starts `scomberd` and waits until it publishes a state with the link up.
    pub fn start_daemon(&mut self) {
        assert!(self.daemon.is_none(), "daemon already running");
        let d = self.spawn("scomberd", "scomberd", &[]);
        self.daemon = Some(d);
        if self.monitor.is_none() {
            self.monitor = Some(
                MonitorBus::<Ipc>::open(&self.prefix, "hil-test-monitor")
                    .expect("open the monitor bus"),
            );
        }
        let started_ns = monotonic_ns();
        self.wait_state(
            Duration::from_secs(20),
            "scomberd up with the link up",
            |s| s.stamp_ns > started_ns && link_state_from_u32(s.link_state) == Some(LinkState::Up),
        );
    }

    /// Drains the truth topic; returns the first sample (oldest first) satisfying `pred`.
    pub fn wait_truth(
        &mut self,
        timeout: Duration,
        what: &str,
        mut pred: impl FnMut(&PlantTruth) -> bool,
    ) -> PlantTruth {
        let end = Instant::now() + timeout;
        loop {
            let samples = self
                .truth
                .as_mut()
                .expect("truth subscriber")
                .samples()
                .expect("read truth");
            for t in samples {
                self.last_truth = Some(t);
                if pred(&t) {
                    return t;
                }
            }
            self.check_alive();
            assert!(
                Instant::now() < end,
                "[{}] timed out after {timeout:?} waiting for {what}; last truth {:?}; last state {:?}",
                self.tag,
                self.last_truth,
                self.last_state
            );
            std::thread::sleep(POLL);
        }
    }

    /// Drains the state topic; returns the first state satisfying `pred`.
    pub fn wait_state(
        &mut self,
        timeout: Duration,
        what: &str,
        mut pred: impl FnMut(&VehicleState) -> bool,
    ) -> VehicleState {
        let end = Instant::now() + timeout;
        loop {
            let states = self
                .monitor
                .as_mut()
                .expect("monitor")
                .states()
                .expect("read states");
            for s in states {
                self.last_state = Some(s);
                if pred(&s) {
                    return s;
                }
            }
            // Keep the truth queue drained too, so last_truth is current in messages.
            if let Some(t) = self.truth.as_mut()
                && let Ok(ts) = t.samples()
                && let Some(last) = ts.last()
            {
                self.last_truth = Some(*last);
            }
            self.check_alive();
            assert!(
                Instant::now() < end,
                "[{}] timed out after {timeout:?} waiting for {what}; last state {:?}; last truth {:?}",
                self.tag,
                self.last_state,
                self.last_truth
            );
            std::thread::sleep(POLL);
        }
    }

    /// Sends `request` until the daemon accepts it (a restarted daemon or a recovering fault
    /// may refuse for a moment), at most `timeout`.
    pub fn command(&mut self, request: CommandRequest, timeout: Duration) -> CommandReply {
        let end = Instant::now() + timeout;
        loop {
            let reply = self
                .monitor
                .as_mut()
                .expect("monitor")
                .send_command(&request, Duration::from_millis(500));
            let detail = match reply {
                Ok(r) if r.is_accepted() => return r,
                Ok(r) => format!("rejected: {:?} {}", r.reason(), r.message()),
                Err(e) => format!("bus: {e}"),
            };
            self.check_alive();
            assert!(
                Instant::now() < end,
                "[{}] command {:?} not accepted within {timeout:?}: {detail}",
                self.tag,
                request.kind()
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// Sends `request` once and returns the daemon's reply (accepted or not), waiting up to
    /// `timeout`.
    pub fn try_command(
        &mut self,
        request: CommandRequest,
        timeout: Duration,
    ) -> Result<CommandReply, BusError> {
        self.monitor
            .as_mut()
            .expect("monitor (start the daemon first)")
            .send_command(&request, timeout)
    }

    /// Every event received since the last call (the first call also returns the history).
    pub fn events(&mut self) -> Vec<Event> {
        self.monitor
            .as_mut()
            .expect("monitor (start the daemon first)")
            .events()
            .expect("read events")
    }

    /// Panics (with the log) if a process we expect to run has exited.
    fn check_alive(&mut self) {
        for p in [
            self.plant.as_mut(),
            self.ahrs.as_mut(),
            self.gnss.as_mut(),
            self.daemon.as_mut(),
        ]
        .into_iter()
        .flatten()
        {
            if let Some(status) = p.child.wait_exit(Duration::ZERO, POLL) {
                let tail = p.log_tail(25);
                panic!("{} exited unexpectedly ({status}):\n{tail}", p.name);
            }
        }
    }
}

impl Drop for Rig {
    fn drop(&mut self) {
        // Children first (Proc::drop kills and reaps), then our bus ports, then the files.
        self.daemon.take();
        self.ahrs.take();
        self.gnss.take();
        self.plant.take();
        self.monitor.take();
        self.truth.take();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Polls `cond` until it holds; panics after `timeout` naming `what`.
pub fn wait_until(timeout: Duration, what: &str, mut cond: impl FnMut() -> bool) {
    let end = Instant::now() + timeout;
    while !cond() {
        assert!(
            Instant::now() < end,
            "timed out after {timeout:?} waiting for {what}"
        );
        std::thread::sleep(POLL);
    }
}

/// `a - b` wrapped to (-π, π].
pub fn angle_diff(a_rad: f64, b_rad: f64) -> f64 {
    scomber_plant::physics::imu::wrap_pi(a_rad - b_rad)
}
