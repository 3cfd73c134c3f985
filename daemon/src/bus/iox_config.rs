//! The iceoryx2 configuration every Scomber process uses.
//!
//! Processes meet on the bus only if they agree on iceoryx2's global settings (root path, file
//! prefixes), so every Scomber node is built with iceoryx2's built-in defaults, passed
//! explicitly, instead of a configuration looked up in `iceoryx2.toml` files (a lookup that
//! differs per user and working directory, and that prints "No config file was loaded, a config
//! with default values will be used." on every start when, as intended, there is none).
//! Third-party tools pass the same: in Python `iox2.NodeBuilder.new().config(iox2.config.default())`.

use std::sync::OnceLock;

use iceoryx2::prelude::Config;

/// iceoryx2's default configuration, made once per process.
pub fn bus_config() -> &'static Config {
    static CONFIG: OnceLock<Config> = OnceLock::new();
    CONFIG.get_or_init(Config::default)
}
