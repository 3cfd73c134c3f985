//! The Zenoh side's options, shared by the gateway and the shore tool, and the Zenoh
//! configuration they make (Zenoh's own: a `--zenoh-config` JSON5 file for TLS, access control
//! and the rest, overridden by the few options most runs need).

use std::path::PathBuf;

/// Zenoh options of a command line.
#[derive(Debug, Clone, clap::Args)]
pub struct ZenohArgs {
    /// Zenoh endpoints to listen on, e.g. `tcp/0.0.0.0:7447` (repeatable).
    #[arg(long)]
    pub listen: Vec<String>,
    /// Zenoh endpoints to connect to, e.g. `tcp/10.0.0.7:7447` (repeatable).
    #[arg(long)]
    pub connect: Vec<String>,
    /// Zenoh mode: `peer` (default) or `client` (through a router).
    #[arg(long, default_value = "peer", value_parser = ["peer", "client"])]
    pub mode: String,
    /// Zenoh's multicast scouting (discovery on the LAN); off: only the endpoints given.
    #[arg(long)]
    pub multicast_scouting: bool,
    /// A Zenoh configuration file (JSON5) applied first; the options above override it.
    #[arg(long)]
    pub zenoh_config: Option<PathBuf>,
}

impl ZenohArgs {
    /// The Zenoh configuration of these options; the error names the option.
    pub fn config(&self) -> Result<zenoh::Config, String> {
        let mut config = match &self.zenoh_config {
            Some(path) => zenoh::Config::from_file(path)
                .map_err(|e| format!("zenoh config {}: {e}", path.display()))?,
            None => zenoh::Config::default(),
        };
        let mut set = |key: &str, value: String| {
            config
                .insert_json5(key, &value)
                .map_err(|e| format!("zenoh config {key} = {value}: {e}"))
        };
        let list = |v: &[String]| serde_json::Value::from(v.to_vec()).to_string();
        set(
            "mode",
            serde_json::Value::from(self.mode.as_str()).to_string(),
        )?;
        if !self.listen.is_empty() {
            set("listen/endpoints", list(&self.listen))?;
        }
        if !self.connect.is_empty() {
            set("connect/endpoints", list(&self.connect))?;
        }
        set(
            "scouting/multicast/enabled",
            self.multicast_scouting.to_string(),
        )?;
        Ok(config)
    }
}
