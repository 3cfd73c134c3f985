//! The daemon's configuration file (`configs/onboard.toml` on the vehicle, `configs/sim.toml`
//! against the simulated plant): TOML read with serde into typed structs and validated once at
//! start-up. A bad file is one message naming the key, the value and the allowed range, and
//! scomberd exits non-zero before touching any hardware.
//!
//! | table | what | struct |
//! |---|---|---|
//! | `[bus]` | iceoryx2 service prefix, node name, state publish rate | [`BusConfig`] |
//! | `[motors]` | which Sabertooth channel drives the fin mechanism and which the tail | [`MotorsConfig`] |
//! | `[encoder_files]` | Linux counter `count` files of the two encoders | [`EncoderFilesConfig`] |
//! | `[realtime]` | control-thread priority, CPU, memory locking | [`RealtimeConfig`] |
//! | `[loop]` | what starts a control tick: the IMU sample's wake-up or the fixed grid | [`LoopConfig`] |
//! | `[link]` | the Sabertooth serial link | [`LinkConfig`] |
//! | `[ngc.*]` | navigation, guidance, control, speed loops, encoders, failsafes | [`NgcConfig`] |
//! | `[ahrs]` | the serial AHRS driver `scomber-ahrs` (validated here; ignored by the daemon) | [`AhrsConfig`] |
//! | `[gnss]` | the GNSS fix source `scomber-gnss` (validated here; ignored by the daemon) | [`GnssConfig`] |
//! | `[plant]` | read by `scomber-plant hil` only (sim.toml); ignored by the daemon | — |
//!
//! A top-level `include = ["ngc.toml"]` reads other files first (paths relative to the including
//! file) and merges them table by table, the including file's values winning; the controller's
//! tuning is kept once and shared by `onboard.toml` and `sim.toml`.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::ahrs::AhrsConfig;
use crate::bus::ServiceNames;
use crate::gnss::GnssConfig;
use crate::ngc::config::NgcConfig;
use crate::params::{Allowed, Bound, Get, Param, check};
use crate::sabertooth::Channel;
use crate::sabertooth::link::LinkConfig;
use crate::service::realtime::RealtimeConfig;
use crate::service::wake::LoopConfig;

/// Why the configuration cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum DaemonConfigError {
    #[error("cannot read config file {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("config file {path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("config file {path}: {message}")]
    Invalid { path: PathBuf, message: String },
}

/// `[bus]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BusConfig {
    /// Service-name prefix: services are `<prefix>/imu`, `<prefix>/state`, ... .
    pub prefix: String,
    /// iceoryx2 node name of the daemon.
    pub node_name: String,
    /// Vehicle-state publish rate, Hz, 1..=control rate (default 50).
    pub state_rate_hz: f64,
}

/// `[motors]`: Sabertooth channel (`1` or `2` in the file) of each motor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorsConfig {
    pub fin_channel: Channel,
    pub tail_channel: Channel,
}

/// `[encoder_files]`: paths of the counter interface's `count` files.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncoderFilesConfig {
    /// e.g. `/sys/bus/counter/devices/counter0/count0/count`.
    pub fin_count_path: PathBuf,
    pub tail_count_path: PathBuf,
}

/// Longest accepted node name, bytes (the node's own name; iceoryx2's limit is higher).
pub const MAX_NODE_NAME_LEN: usize = 64;

/// An iceoryx2 node name: 1..=[`MAX_NODE_NAME_LEN`] characters of `A-Z a-z 0-9 _ - .`;
/// the error names `key`.
pub fn check_node_name(key: &str, name: &str) -> Result<(), String> {
    if name.is_empty()
        || name.len() > MAX_NODE_NAME_LEN
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
    {
        return Err(format!(
            "{key} = {name:?} is not allowed: 1..=64 characters of A-Z a-z 0-9 _ - ."
        ));
    }
    Ok(())
}

/// Every key of `[bus]` (validation and the README's reference).
pub const BUS_PARAMS: &[Param<BusConfig>] = &[
    Param {
        key: "prefix",
        unit: "",
        allowed: &[Allowed::Rule(
            "1..=200 characters of `A-Z a-z 0-9 _ - . /`, not starting or ending with `/`, no `//`",
        )],
        meaning: "iceoryx2 service prefix: services `<prefix>/imu`, `/state`, `/events`, `/command`",
        get: Get::Other,
    },
    Param {
        key: "node_name",
        unit: "",
        allowed: &[Allowed::Rule("1..=64 characters of `A-Z a-z 0-9 _ - .`")],
        meaning: "iceoryx2 node name of the daemon",
        get: Get::Other,
    },
    Param {
        key: "state_rate_hz",
        unit: "Hz",
        allowed: &[
            Allowed::Closed(Bound::Num(1.0), Bound::Num(10_000.0)),
            Allowed::Rule("at most `ngc.rates.control_hz`"),
        ],
        meaning: "vehicle-state publish rate",
        get: Get::Num(|c| c.state_rate_hz),
    },
];

/// Every key of `[motors]`: channel numbers, `Channel::All` (no motor's channel) refused.
pub const MOTORS_PARAMS: &[Param<MotorsConfig>] = &[
    Param {
        key: "fin_channel",
        unit: "",
        allowed: &[Allowed::Int(Bound::Num(1.0), Bound::Num(2.0))],
        meaning: "Sabertooth channel of the fin-mechanism gearmotor",
        get: Get::Num(|c| channel_number(c.fin_channel)),
    },
    Param {
        key: "tail_channel",
        unit: "",
        allowed: &[
            Allowed::Int(Bound::Num(1.0), Bound::Num(2.0)),
            Allowed::Rule("not `motors.fin_channel`"),
        ],
        meaning: "Sabertooth channel of the tail gearmotor (the other one)",
        get: Get::Num(|c| channel_number(c.tail_channel)),
    },
];

/// 1 or 2; NaN for `All`, which no range holds.
fn channel_number(channel: Channel) -> f64 {
    channel.index().map_or(f64::NAN, |i| (i + 1) as f64)
}

/// Every key of `[encoder_files]`.
pub const ENCODER_FILES_PARAMS: &[Param<EncoderFilesConfig>] = &[
    Param {
        key: "fin_count_path",
        unit: "",
        allowed: &[Allowed::Rule("an absolute path")],
        meaning: "Linux counter `count` file of the fin encoder",
        get: Get::Other,
    },
    Param {
        key: "tail_count_path",
        unit: "",
        allowed: &[Allowed::Rule("an absolute path")],
        meaning: "Linux counter `count` file of the tail encoder",
        get: Get::Other,
    },
];

/// The whole file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DaemonConfig {
    pub bus: BusConfig,
    pub motors: MotorsConfig,
    pub encoder_files: EncoderFilesConfig,
    pub realtime: RealtimeConfig,
    /// `[loop]` (absent: its defaults).
    #[serde(rename = "loop", default)]
    pub control_loop: LoopConfig,
    pub link: LinkConfig,
    pub ngc: NgcConfig,
    /// The serial AHRS driver's table (`scomber-ahrs`); not read by the daemon.
    #[serde(default)]
    pub ahrs: Option<AhrsConfig>,
    /// The GNSS fix source's table (`scomber-gnss`); not read by the daemon.
    #[serde(default)]
    pub gnss: Option<GnssConfig>,
    /// The simulated plant's table (sim.toml only); not read by the daemon.
    #[serde(default)]
    pub plant: Option<toml::Table>,
}

impl DaemonConfig {
    pub fn load(path: &Path) -> Result<DaemonConfig, DaemonConfigError> {
        let text = read_config_file(path)?;
        DaemonConfig::parse(&text, path)
    }

    /// Parses and validates `text`; `path` names the file in errors and anchors includes.
    pub fn parse(text: &str, path: &Path) -> Result<DaemonConfig, DaemonConfigError> {
        let table = read_with_includes(text, path, 0)?;
        let cfg: DaemonConfig =
            table
                .try_into()
                .map_err(|e: toml::de::Error| DaemonConfigError::Parse {
                    path: path.to_path_buf(),
                    message: e.to_string(),
                })?;
        cfg.validate()
            .map_err(|message| DaemonConfigError::Invalid {
                path: path.to_path_buf(),
                message,
            })?;
        Ok(cfg)
    }

    /// Checks every section against its parameter table, then the rules a range cannot say;
    /// the message names the key, the value and the allowed range. Opens nothing, and refuses
    /// everything the start would refuse: `--check` is exactly as strict as the start.
    pub fn validate(&self) -> Result<(), String> {
        // The controller first: the bus and link rules below are stated against its rates, so a
        // bad `ngc.rates.control_hz` must be reported as itself, not as a rate derived from it.
        self.ngc.validate().map_err(|e| e.to_string())?;
        let control_hz = self.ngc.rates.control_hz;
        // The bus's own rule, so a prefix passes here exactly when the daemon can open it.
        if let Err(e) = ServiceNames::new(&self.bus.prefix) {
            let reason = match e {
                crate::bus::BusError::InvalidName { reason, .. } => reason,
                other => other.to_string(),
            };
            return Err(format!(
                "bus.prefix = {:?} is not allowed: {reason}",
                self.bus.prefix
            ));
        }
        check_node_name("bus.node_name", &self.bus.node_name)?;
        check(BUS_PARAMS, &self.bus).map_err(|v| v.message("bus."))?;
        let rate = self.bus.state_rate_hz;
        if rate > control_hz {
            return Err(format!(
                "bus.state_rate_hz = {rate} is out of range: allowed [1, ngc.rates.control_hz = {control_hz}]"
            ));
        }
        check(MOTORS_PARAMS, &self.motors).map_err(|v| v.message("motors."))?;
        if self.motors.fin_channel == self.motors.tail_channel {
            return Err(format!(
                "motors.tail_channel = {} is not allowed: must differ from motors.fin_channel",
                self.motors.tail_channel
            ));
        }
        for (key, path) in [
            (
                "encoder_files.fin_count_path",
                &self.encoder_files.fin_count_path,
            ),
            (
                "encoder_files.tail_count_path",
                &self.encoder_files.tail_count_path,
            ),
        ] {
            if !path.is_absolute() {
                return Err(format!(
                    "{key} = {:?} is not allowed: must be an absolute path",
                    path.display()
                ));
            }
        }
        self.realtime.validate()?;
        self.control_loop.validate()?;
        self.link.validate().map_err(|e| e.to_string())?;
        crate::sabertooth::link::budget::LineBudget::check(&self.link, control_hz)
            .map_err(|e| e.to_string())?;
        if let Some(ahrs) = &self.ahrs {
            ahrs.validate()?;
        }
        if let Some(gnss) = &self.gnss {
            gnss.validate()?;
        }
        Ok(())
    }

    /// Splits core duties into the driver's channel order.
    pub fn channel_duties(
        &self,
        fin_duty: f64,
        tail_duty: f64,
    ) -> crate::sabertooth::link::MotorDuties {
        if self.motors.fin_channel == Channel::One {
            crate::sabertooth::link::MotorDuties {
                channel_1: fin_duty,
                channel_2: tail_duty,
            }
        } else {
            crate::sabertooth::link::MotorDuties {
                channel_1: tail_duty,
                channel_2: fin_duty,
            }
        }
    }
}

/// Largest configuration file read, bytes (the shipped ones are a few kB).
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;

/// Reads a configuration file: only a regular file (a FIFO, a device such as `/dev/zero` or a
/// directory is refused before reading: they would block or never end), at most
/// [`MAX_CONFIG_BYTES`], UTF-8. Opened non-blocking so that even opening a FIFO returns.
pub fn read_config_file(path: &Path) -> Result<String, DaemonConfigError> {
    use std::io::Read;
    use std::os::unix::fs::OpenOptionsExt;
    let invalid = |message: String| DaemonConfigError::Invalid {
        path: path.to_path_buf(),
        message,
    };
    let read_error = |source| DaemonConfigError::Read {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(read_error)?;
    let meta = file.metadata().map_err(read_error)?;
    if !meta.is_file() {
        return Err(invalid(format!(
            "is not a regular file ({}): only regular files are read as configuration",
            file_kind(&meta.file_type())
        )));
    }
    if meta.len() > MAX_CONFIG_BYTES {
        return Err(invalid(format!(
            "is {} bytes: larger than the {MAX_CONFIG_BYTES} bytes a configuration may be",
            meta.len()
        )));
    }
    let mut bytes = Vec::new();
    file.take(MAX_CONFIG_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(read_error)?;
    if bytes.len() as u64 > MAX_CONFIG_BYTES {
        return Err(invalid(format!(
            "grew beyond the {MAX_CONFIG_BYTES} bytes a configuration may be while read"
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        invalid(format!(
            "is not UTF-8 text (byte {}): not a configuration file",
            e.utf8_error().valid_up_to()
        ))
    })
}

fn file_kind(t: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// A TOML error for the log. A file named `*.toml` is shown with the offending line (it is a
/// configuration with a typo); any other file is not quoted, only the position: it may be
/// something else entirely (an include naming `/etc/shadow` must not print its first line).
fn toml_error_text(e: &toml::de::Error, text: &str, path: &Path) -> String {
    if path.extension().is_some_and(|x| x == "toml") {
        return e.to_string();
    }
    let at = e.span().map(|s| s.start.min(text.len())).unwrap_or(0);
    let line = text.as_bytes()[..at]
        .iter()
        .filter(|b| **b == b'\n')
        .count()
        + 1;
    format!("not valid TOML at line {line} (content not shown: the file is not named *.toml)")
}

/// Includes nest at most this deep (a cycle is an error, not a hang).
const MAX_INCLUDE_DEPTH: usize = 4;

fn read_with_includes(
    text: &str,
    path: &Path,
    depth: usize,
) -> Result<toml::Table, DaemonConfigError> {
    let parse_error = |message: String| DaemonConfigError::Parse {
        path: path.to_path_buf(),
        message,
    };
    let mut table: toml::Table =
        toml::from_str(text).map_err(|e| parse_error(toml_error_text(&e, text, path)))?;
    let Some(includes) = table.remove("include") else {
        return Ok(table);
    };
    if depth >= MAX_INCLUDE_DEPTH {
        return Err(parse_error(format!(
            "include nests deeper than {MAX_INCLUDE_DEPTH} files (a cycle?)"
        )));
    }
    let list = includes.as_array().ok_or_else(|| {
        parse_error(format!(
            "include = {includes} is not allowed: a list of file names"
        ))
    })?;
    let mut merged = toml::Table::new();
    for entry in list {
        let name = entry.as_str().ok_or_else(|| {
            parse_error(format!(
                "include entry {entry} is not allowed: a file name string"
            ))
        })?;
        let included = path.parent().unwrap_or(Path::new(".")).join(name);
        let text = read_config_file(&included)?;
        merge(
            &mut merged,
            read_with_includes(&text, &included, depth + 1)?,
        );
    }
    merge(&mut merged, table);
    Ok(merged)
}

/// Merges `over` into `base`: tables recursively, any other value replaced.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped(name: &str) -> (String, PathBuf) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../configs")
            .join(name);
        (std::fs::read_to_string(&path).unwrap(), path)
    }

    #[test]
    fn shipped_configs_are_valid() {
        for name in ["onboard.toml", "sim.toml"] {
            let (text, path) = shipped(name);
            DaemonConfig::parse(&text, &path).unwrap_or_else(|e| panic!("{e}"));
        }
    }

    #[test]
    fn bad_values_name_key_value_and_range() {
        let (text, path) = shipped("sim.toml");
        let cases = [
            (
                "state_rate_hz = 50.0",
                "state_rate_hz = 500.0",
                "bus.state_rate_hz = 500",
            ),
            (
                "tail_channel = 2",
                "tail_channel = 1",
                "motors.tail_channel = 1",
            ),
            (
                "fin_channel = 1",
                "fin_channel = 3",
                "motor channel 3 is out of range: allowed 1 or 2\nin `motors.fin_channel`",
            ),
            (
                "fin_channel = 1",
                "fin_channel = \"1\"",
                "in `motors.fin_channel`",
            ),
            ("[bus]", "[bus]\nbogus = 1", "unknown field `bogus`"),
            ("baud = 115200", "baud = 9600", "link config: baud = 9600"),
        ];
        for (from, to, needle) in cases {
            assert!(text.contains(from), "sim.toml lacks {from:?}");
            let bad = text.replacen(from, to, 1);
            let err = DaemonConfig::parse(&bad, &path).unwrap_err().to_string();
            assert!(err.contains(needle), "{err:?} should contain {needle:?}");
            assert!(err.contains("sim.toml"), "{err:?} should name the file");
        }
        let err = DaemonConfig::load(Path::new("/nonexistent/scomber.toml")).unwrap_err();
        assert!(err.to_string().contains("/nonexistent/scomber.toml"));
    }

    /// A bad control rate is reported under its own key, not as the state rate it bounds.
    #[test]
    fn a_bad_control_rate_is_named_as_itself() {
        let (text, path) = shipped("sim.toml");
        for hz in ["0.0", "-5.0", "20.0"] {
            let bad = format!("{text}\n[ngc.rates]\ncontrol_hz = {hz}\n");
            let err = DaemonConfig::parse(&bad, &path).unwrap_err().to_string();
            assert!(
                err.contains(&format!(
                    "`rates.control_hz` = {}",
                    hz.trim_end_matches(".0")
                )),
                "{err:?}"
            );
            assert!(!err.contains("state_rate_hz"), "{err:?}");
        }
    }

    /// What the start would refuse or abort on, `--check` (which is `DaemonConfig::parse`)
    /// refuses too, naming the key.
    #[test]
    fn check_refuses_what_the_start_cannot_use() {
        let (text, path) = shipped("sim.toml");
        let long = format!("prefix = \"{}\"", "p".repeat(201));
        let cases = [
            // CPU_SET aborts past CPU_SETSIZE.
            (
                "lock_memory = false",
                "lock_memory = false\ncpu = 1024",
                "realtime.cpu = 1024",
            ),
            (
                "prefix = \"scomber-sim\"",
                "prefix = \"/x\"",
                "bus.prefix = \"/x\"",
            ),
            (
                "prefix = \"scomber-sim\"",
                "prefix = \"x/\"",
                "bus.prefix = \"x/\"",
            ),
            (
                "prefix = \"scomber-sim\"",
                "prefix = \"a//b\"",
                "bus.prefix",
            ),
            (
                "prefix = \"scomber-sim\"",
                long.as_str(),
                "1..=200 characters",
            ),
            (
                "node_name = \"scomberd\"",
                "node_name = \"scomber d\"",
                "bus.node_name",
            ),
            (
                "node_name = \"scomberd\"",
                "node_name = \"a/b\"",
                "bus.node_name",
            ),
            (
                "node_name = \"scomberd\"",
                "node_name = \"\"",
                "bus.node_name",
            ),
        ];
        for (from, to, needle) in cases {
            assert!(text.contains(from), "sim.toml lacks {from:?}");
            let bad = text.replacen(from, to, 1);
            let err = DaemonConfig::parse(&bad, &path).unwrap_err().to_string();
            assert!(err.contains(needle), "{err:?} should contain {needle:?}");
        }
        let fine = text.replacen("lock_memory = false", "lock_memory = false\ncpu = 1023", 1);
        assert!(DaemonConfig::parse(&fine, &path).is_ok());
    }

    #[test]
    fn includes_merge_and_cycles_are_errors() {
        let dir = std::env::temp_dir().join(format!("scomber-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("a.toml"),
            "include = ['b.toml']\n[x]\nk = 1\nj = 2\n",
        )
        .unwrap();
        std::fs::write(dir.join("b.toml"), "[x]\nk = 5\nm = 3\n").unwrap();
        let t = read_with_includes(
            "include = ['a.toml']\n[x]\nj = 9\n",
            &dir.join("main.toml"),
            0,
        )
        .unwrap();
        let x = t["x"].as_table().unwrap();
        assert_eq!(
            (
                x["k"].as_integer(),
                x["j"].as_integer(),
                x["m"].as_integer()
            ),
            (Some(1), Some(9), Some(3))
        );
        std::fs::write(dir.join("c.toml"), "include = ['c.toml']\n").unwrap();
        let err =
            read_with_includes("include = ['c.toml']", &dir.join("main.toml"), 0).unwrap_err();
        assert!(err.to_string().contains("deeper"), "{err}");
        let err = read_with_includes("include = ['missing.toml']", &dir.join("main.toml"), 0)
            .unwrap_err();
        assert!(err.to_string().contains("missing.toml"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Runs `f` on a thread and fails (instead of hanging the suite) if it blocks.
    fn without_blocking<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(f());
        });
        rx.recv_timeout(std::time::Duration::from_secs(20))
            .expect("reading the include blocked")
    }

    #[test]
    fn only_small_regular_files_are_read_and_other_files_are_not_quoted() {
        let dir = std::env::temp_dir().join(format!("scomber-cfg-in-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("fifo.toml");
        let _ = std::fs::remove_file(&fifo);
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: mkfifo(3) on a NUL-terminated path we own.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let main = dir.join("main.toml");
        for (include, needle) in [
            (fifo.display().to_string(), "a FIFO"),
            ("/dev/zero".to_string(), "a character device"),
            (dir.display().to_string(), "a directory"),
        ] {
            let m = main.clone();
            let err = without_blocking(move || {
                read_with_includes(&format!("include = [{include:?}]"), &m, 0)
                    .unwrap_err()
                    .to_string()
            });
            assert!(err.contains(needle), "{err}");
        }
        let big = dir.join("big.toml");
        std::fs::write(&big, vec![b'#'; (MAX_CONFIG_BYTES + 1) as usize]).unwrap();
        let err = read_with_includes("include = ['big.toml']", &main, 0).unwrap_err();
        assert!(err.to_string().contains("larger than"), "{err}");
        let secret = dir.join("shadow");
        std::fs::write(&secret, "root:$6$s3cr3t-hash:19000:0:99999:7:::\n").unwrap();
        let err = read_with_includes("include = ['shadow']", &main, 0)
            .unwrap_err()
            .to_string();
        assert!(!err.contains("s3cr3t"), "{err}");
        assert!(err.contains("line 1"), "{err}");
        // A typo in a real config file is still shown with its line.
        std::fs::write(dir.join("typo.toml"), "[x\n").unwrap();
        let err = read_with_includes("include = ['typo.toml']", &main, 0)
            .unwrap_err()
            .to_string();
        assert!(err.contains("[x"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn channel_mapping_follows_the_config() {
        let (text, path) = shipped("sim.toml");
        let mut cfg = DaemonConfig::parse(&text, &path).unwrap();
        cfg.motors = MotorsConfig {
            fin_channel: Channel::Two,
            tail_channel: Channel::One,
        };
        let d = cfg.channel_duties(0.5, -0.25);
        assert_eq!((d.channel_1, d.channel_2), (-0.25, 0.5));
    }
}
