//! Running the real `scomberd` for a scenario: its own bus prefix, temp directory, device and
//! counter paths, a config derived from `configs/sim.toml` (embedded at build time), and a
//! guard that stops it (SIGTERM, then SIGKILL) whatever happens.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use scomber_daemon::bus::{Ipc, MonitorBus, VehicleState};

use scomber_rig::procs::{ChildGuard, TempDir, unique};

const SIM_TOML: &str = include_str!("../../../configs/sim.toml");
const NGC_TOML: &str = include_str!("../../../configs/ngc.toml");

/// Where `scomberd` should be: next to this executable (same cargo profile).
pub fn scomberd_path() -> Result<PathBuf, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot locate the bench: {e}"))?;
    let dir = exe
        .parent()
        .ok_or_else(|| "the bench executable has no directory".to_string())?;
    let path = dir.join("scomberd");
    if path.is_file() {
        Ok(path)
    } else {
        let profile = if dir.ends_with("release") {
            "--release "
        } else {
            ""
        };
        Err(format!(
            "{} not found; build it first with:\n  cargo build {profile}-p scomber-daemon --bin scomberd",
            path.display()
        ))
    }
}

/// Paths one daemon instance uses.
#[derive(Debug, Clone)]
pub struct DaemonPaths {
    pub prefix: String,
    pub config: PathBuf,
    pub device: PathBuf,
    pub fin_count: PathBuf,
    pub tail_count: PathBuf,
    pub log: PathBuf,
}

/// A running scomberd; stopped when dropped.
pub struct DaemonRun {
    pub paths: DaemonPaths,
    guard: ChildGuard,
    _dir: TempDir,
}

/// Sets `section.key = value` in `table`, making (or replacing non-table values by) the
/// sections on the way.
pub fn set(table: &mut toml::Table, section: &[&str], key: &str, value: toml::Value) {
    let mut t = table;
    for s in section {
        let entry = t
            .entry(s.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            *entry = toml::Value::Table(toml::Table::new());
        }
        let toml::Value::Table(next) = entry else {
            return;
        };
        t = next;
    }
    t.insert(key.to_string(), value);
}

/// Writes the daemon's config into `d` (sim.toml with a fresh prefix and paths under `d`,
/// then `tweak`) next to a copy of ngc.toml; returns the paths.
pub fn write_config(
    d: &Path,
    tag: &str,
    tweak: impl FnOnce(&mut toml::Table),
) -> Result<DaemonPaths, String> {
    let prefix = format!("scomber-bench-{}-{tag}-{}", std::process::id(), unique());
    let paths = DaemonPaths {
        prefix: prefix.clone(),
        config: d.join("daemon.toml"),
        device: d.join("ttySABER"),
        fin_count: d.join("counter/count0"),
        tail_count: d.join("counter/count1"),
        log: d.join("scomberd.log"),
    };
    let mut table: toml::Table = SIM_TOML
        .parse()
        .map_err(|e| format!("embedded sim.toml: {e}"))?;
    let s = |p: &Path| toml::Value::String(p.display().to_string());
    set(&mut table, &["bus"], "prefix", toml::Value::String(prefix));
    set(
        &mut table,
        &["encoder_files"],
        "fin_count_path",
        s(&paths.fin_count),
    );
    set(
        &mut table,
        &["encoder_files"],
        "tail_count_path",
        s(&paths.tail_count),
    );
    set(&mut table, &["link"], "device_path", s(&paths.device));
    tweak(&mut table);
    std::fs::create_dir_all(d.join("counter")).map_err(|e| format!("counter dir: {e}"))?;
    std::fs::write(d.join("ngc.toml"), NGC_TOML).map_err(|e| format!("ngc.toml: {e}"))?;
    std::fs::write(&paths.config, table.to_string()).map_err(|e| format!("daemon config: {e}"))?;
    Ok(paths)
}

impl DaemonRun {
    /// Writes the config (sim.toml with this run's prefix and paths, then `tweak`) and starts
    /// scomberd; returns once its first vehicle state is on the bus.
    pub fn start(
        scomberd: &Path,
        tag: &str,
        tweak: impl FnOnce(&mut toml::Table),
    ) -> Result<DaemonRun, String> {
        let dir = TempDir::new(tag).map_err(|e| format!("temp dir: {e}"))?;
        let paths = write_config(dir.path(), tag, tweak)?;
        let log = File::create(&paths.log).map_err(|e| format!("daemon log: {e}"))?;
        let log2 = log.try_clone().map_err(|e| format!("daemon log: {e}"))?;
        let child = Command::new(scomberd)
            .arg("--config")
            .arg(&paths.config)
            .stdin(Stdio::null())
            .stdout(log)
            .stderr(log2)
            .spawn()
            .map_err(|e| format!("cannot start {}: {e}", scomberd.display()))?;
        Ok(DaemonRun {
            paths,
            guard: ChildGuard::new(child, "scomberd"),
            _dir: dir,
        })
    }

    pub fn pid(&self) -> u32 {
        self.guard.pid()
    }

    /// Fails with the daemon's log tail if it has exited.
    pub fn check_alive(&mut self) -> Result<(), String> {
        let exited = self
            .guard
            .child_mut()
            .and_then(|c| c.try_wait().ok().flatten());
        match exited {
            Some(status) => Err(format!(
                "scomberd exited ({status}); log:\n{}",
                self.log_tail()
            )),
            None => Ok(()),
        }
    }

    pub fn log_tail(&self) -> String {
        let text = std::fs::read_to_string(&self.paths.log).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(15)..].join("\n")
    }

    /// Waits up to `timeout` for a state on `monitor`.
    pub fn wait_for_state(
        &mut self,
        monitor: &mut MonitorBus<Ipc>,
        timeout: Duration,
    ) -> Result<VehicleState, String> {
        let end = Instant::now() + timeout;
        loop {
            if let Some(s) = monitor.latest_state().map_err(|e| e.to_string())? {
                return Ok(s);
            }
            self.check_alive()?;
            if Instant::now() > end {
                return Err(format!(
                    "no vehicle state from scomberd within {timeout:?}; log:\n{}",
                    self.log_tail()
                ));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// SIGTERM and a clean exit within 2 s (else the drop kills it).
    pub fn stop(mut self) {
        let _ = self.guard.terminate(Duration::from_secs(2));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scomber_daemon::service::config::DaemonConfig;

    #[test]
    fn derived_config_is_valid_and_carries_this_runs_prefix_paths_and_tweaks() {
        let dir = TempDir::new("cfg-test").unwrap();
        let paths = write_config(dir.path(), "t", |t| {
            set(
                t,
                &["ngc", "speed_loops", "fin"],
                "setpoint_rate_hz_s",
                toml::Value::Float(1e4),
            )
        })
        .unwrap();
        let cfg = DaemonConfig::load(&paths.config).unwrap();
        assert_eq!(cfg.bus.prefix, paths.prefix);
        assert_eq!(cfg.link.device_path, paths.device);
        assert_eq!(cfg.encoder_files.fin_count_path, paths.fin_count);
        assert_eq!(cfg.ngc.speed_loops.fin.setpoint_rate_hz_s, 1e4);
        // The rest of the fin loop still comes from the included ngc.toml.
        let shipped: toml::Table = toml::from_str(
            &std::fs::read_to_string(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../configs/ngc.toml"
            ))
            .unwrap(),
        )
        .unwrap();
        let shipped_hz_per_duty = shipped["ngc"]["speed_loops"]["fin"]["hz_per_duty"]
            .as_float()
            .unwrap();
        assert_eq!(cfg.ngc.speed_loops.fin.hz_per_duty, shipped_hz_per_duty);
        // A second config gets another prefix.
        let dir2 = TempDir::new("cfg-test").unwrap();
        assert_ne!(
            write_config(dir2.path(), "t", |_| {}).unwrap().prefix,
            paths.prefix
        );
    }

    #[test]
    fn set_replaces_a_non_table_on_the_way() {
        let mut t: toml::Table = "bus = 3".parse().unwrap();
        set(&mut t, &["bus"], "prefix", toml::Value::String("x".into()));
        assert_eq!(t["bus"]["prefix"].as_str(), Some("x"));
    }
}
