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

/// What secures a session that may take commands (see [`command_transport`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CommandTransport {
    /// `transport/link/tls/enable_mtls`: shore must present a certificate of the CA.
    pub mtls: bool,
    /// `access_control/enabled`: Zenoh's access control filters messages by subject.
    pub access_control: bool,
}

fn strings(value: &serde_json::Value, out: &mut Vec<String>) {
    match value {
        serde_json::Value::String(s) => out.push(s.clone()),
        serde_json::Value::Array(a) => a.iter().for_each(|v| strings(v, out)),
        // A mode-dependent value: `{"router": [...], "peer": [...]}`.
        serde_json::Value::Object(m) => m.values().for_each(|v| strings(v, out)),
        _ => {}
    }
}

/// Whether `config` lets a gateway take commands: Zenoh may open and accept TLS links only
/// (`transport/link/protocols` is `["tls"]`) and every listen and connect endpoint is
/// `tls/...`. The error says what is missing. (The certificates themselves are Zenoh's to
/// check: a TLS endpoint without them does not open.)
pub fn command_transport(config: &zenoh::Config) -> Result<CommandTransport, String> {
    let get = |key: &str| {
        config
            .get_json(key)
            .ok()
            .and_then(|text| serde_json::from_str::<serde_json::Value>(&text).ok())
            .unwrap_or(serde_json::Value::Null)
    };
    let protocols = get("transport/link/protocols");
    if protocols != serde_json::json!(["tls"]) {
        return Err(format!(
            "commands need TLS-only links: set transport/link/protocols to [\"tls\"] in the \
             Zenoh config (it is {protocols})"
        ));
    }
    let mut endpoints = Vec::new();
    strings(&get("listen/endpoints"), &mut endpoints);
    strings(&get("connect/endpoints"), &mut endpoints);
    if let Some(plain) = endpoints.iter().find(|e| !e.starts_with("tls/")) {
        return Err(format!(
            "commands need TLS on every endpoint: {plain} is not tls/..."
        ));
    }
    Ok(CommandTransport {
        mtls: get("transport/link/tls/enable_mtls") == serde_json::Value::Bool(true),
        access_control: get("access_control/enabled") == serde_json::Value::Bool(true),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(pairs: &[(&str, &str)]) -> zenoh::Config {
        let mut c = zenoh::Config::default();
        for (key, value) in pairs {
            c.insert_json5(key, value).unwrap();
        }
        c
    }

    #[test]
    fn commands_need_tls_only_links_on_every_endpoint() {
        let err = command_transport(&config(&[])).unwrap_err();
        assert!(err.contains("transport/link/protocols"), "{err}");
        let tls = ("transport/link/protocols", r#"["tls"]"#);
        let err = command_transport(&config(&[
            ("transport/link/protocols", r#"["tls", "tcp"]"#),
            ("listen/endpoints", r#"["tls/127.0.0.1:7447"]"#),
        ]))
        .unwrap_err();
        assert!(err.contains("TLS-only"), "{err}");
        let err = command_transport(&config(&[
            tls,
            (
                "listen/endpoints",
                r#"["tls/127.0.0.1:7447", "tcp/0.0.0.0:7448"]"#,
            ),
        ]))
        .unwrap_err();
        assert!(err.contains("tcp/0.0.0.0:7448 is not tls"), "{err}");
        let err = command_transport(&config(&[
            tls,
            ("listen/endpoints", "[]"),
            ("connect/endpoints", r#"{"peer": ["tcp/10.0.0.1:7447"]}"#),
        ]))
        .unwrap_err();
        assert!(err.contains("tcp/10.0.0.1:7447"), "{err}");
        // Zenoh's default listen endpoint (a peer's `tcp/[::]:0`) counts too.
        let err = command_transport(&config(&[tls])).unwrap_err();
        assert!(err.contains("tcp/[::]:0 is not tls"), "{err}");
        assert_eq!(
            command_transport(&config(&[
                tls,
                ("listen/endpoints", r#"["tls/0.0.0.0:7447"]"#)
            ])),
            Ok(CommandTransport {
                mtls: false,
                access_control: false
            })
        );
        assert_eq!(
            command_transport(&config(&[
                tls,
                ("listen/endpoints", r#"["tls/0.0.0.0:7447"]"#),
                ("transport/link/tls/enable_mtls", "true"),
                ("access_control/enabled", "true"),
            ])),
            Ok(CommandTransport {
                mtls: true,
                access_control: true
            })
        );
    }
}
