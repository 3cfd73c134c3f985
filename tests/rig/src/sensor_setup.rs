//! The files a sensor driver's test (`scomber-ahrs`, `scomber-gnss` as processes) runs on: a
//! fresh directory with the device path the driver opens and an `onboard.toml` that includes the
//! shipped one, with its own bus prefix and the driver's table; removed on drop.

use std::path::{Path, PathBuf};

use crate::{configs_dir, fresh_dir};

pub struct SensorSetup {
    pub dir: PathBuf,
    /// The test's `onboard.toml`.
    pub config: PathBuf,
    /// Where the driver opens its serial port (the test makes the pty there).
    pub device: PathBuf,
    /// The test's own bus prefix.
    pub prefix: String,
}

impl SensorSetup {
    /// `driver` names the directory (`scomber-<driver>-<pid>-<tag>`) and the bus prefix
    /// (`<driver>test-<pid>-<tag>`); `device` is the device file's name in the directory;
    /// `table` writes the driver's TOML table (header and keys) for that device path.
    pub fn new(
        driver: &str,
        tag: &str,
        device: &str,
        table: impl FnOnce(&Path) -> String,
    ) -> SensorSetup {
        let unique = format!("{}-{tag}", std::process::id());
        let dir = fresh_dir(&format!("scomber-{driver}-{unique}"));
        let device = dir.join(device);
        let prefix = format!("{driver}test-{unique}");
        let config = dir.join("onboard.toml");
        let text = format!(
            "include = [{:?}]\n[bus]\nprefix = {prefix:?}\n{}",
            configs_dir().join("onboard.toml").display().to_string(),
            table(&device)
        );
        std::fs::write(&config, text).expect("write the test's onboard.toml");
        SensorSetup {
            dir,
            config,
            device,
            prefix,
        }
    }
}

impl Drop for SensorSetup {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}
