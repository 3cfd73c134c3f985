//! Two real vehicles on loopback: `scomber-plant hil` + `scomberd` pairs on their own bus
//! prefixes (`scomber_rig::Rig`), a `scomber-gateway` each with a different vehicle id, Zenoh
//! over mutual TLS with access control (the worked example `daemon/gateway/zenoh/*.json5`,
//! its certificate paths pointed at certificates made here with the openssl CLI), and
//! `scomber-shore` as a process: it sees both vehicles in `fleet`, stops one (the daemon
//! accepts, its state goes idle, the other keeps swimming), is refused a command outside the
//! allow-list by the gateway and any command under an observer's certificate by Zenoh's access
//! control, and records one vehicle remotely. Killing a gateway leaves its daemon's loop running
//! (loop count advancing, no overrun, no fault): no timing is asserted; the benchmark compares
//! the timing.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

use scomber_daemon::bus::CommandRequest;
use scomber_daemon::ctl::record::{EVENTS_TOPIC, STATE_TOPIC, read_topic};
use scomber_daemon::ctl::schema;
use scomber_daemon::vocabulary::Mode;
use scomber_rig::{Proc, Rig, repo};
use serde_json::Value;

/// Runs openssl with `args` in `dir`; panics with its stderr.
fn openssl(dir: &Path, args: &[&str]) {
    let out = Command::new("openssl")
        .current_dir(dir)
        .args(args)
        .output()
        .expect("the openssl CLI (Debian package openssl)");
    assert!(
        out.status.success(),
        "openssl {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A CA and certificates signed by it for `names` (common name = file stem), valid for
/// 127.0.0.1 and localhost, each as `<name>.pem` + `<name>.key` in `dir`; the CA is `ca.pem`.
fn make_certificates(dir: &Path, names: &[&str]) {
    let ec = [
        "-newkey",
        "ec",
        "-pkeyopt",
        "ec_paramgen_curve:prime256v1",
        "-nodes",
    ];
    openssl(
        dir,
        &[
            &["req", "-x509"],
            &ec[..],
            &["-keyout", "ca.key", "-out", "ca.pem", "-days", "1"],
            &["-subj", "/CN=scomber-test-ca"],
        ]
        .concat(),
    );
    std::fs::write(
        dir.join("leaf.ext"),
        "subjectAltName=IP:127.0.0.1,DNS:localhost\nbasicConstraints=critical,CA:FALSE\n\
         keyUsage=critical,digitalSignature\nextendedKeyUsage=serverAuth,clientAuth\n",
    )
    .unwrap();
    for name in names {
        let (key, csr, pem) = (
            format!("{name}.key"),
            format!("{name}.csr"),
            format!("{name}.pem"),
        );
        let subject = format!("/CN={name}");
        openssl(
            dir,
            &[
                &["req"],
                &ec[..],
                &["-keyout", &key, "-out", &csr, "-subj", &subject],
            ]
            .concat(),
        );
        openssl(
            dir,
            &[
                "x509",
                "-req",
                "-in",
                &csr,
                "-CA",
                "ca.pem",
                "-CAkey",
                "ca.key",
                "-CAcreateserial",
                "-days",
                "1",
                "-out",
                &pem,
                "-extfile",
                "leaf.ext",
            ],
        );
    }
}

/// The worked example `daemon/gateway/zenoh/<name>`, its certificates in `dir` as `<as>.pem`.
fn example_config(name: &str, dir: &Path, cert: &str) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("daemon/gateway/zenoh").join(name)).unwrap();
    let tls = format!("{}/", dir.display());
    let text = text
        .replace("/etc/scomber/tls/", &tls)
        .replace(&format!("{tls}vehicle."), &format!("{tls}{cert}."))
        .replace(&format!("{tls}shore."), &format!("{tls}{cert}."));
    let path = dir.join(format!("{cert}-{name}"));
    std::fs::write(&path, text).unwrap();
    path
}

fn free_port() -> u16 {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    listener.local_addr().unwrap().port()
}

/// `scomber-gateway` for `rig` as `vehicle` on TLS port `port`.
fn start_gateway(rig: &Rig, vehicle: &str, port: u16, certs: &Path) -> Proc {
    let config = example_config("vehicle.json5", certs, vehicle);
    let (config, listen) = (
        config.display().to_string(),
        format!("tls/127.0.0.1:{port}"),
    );
    let mut args = vec!["--prefix", &rig.prefix, "--vehicle-id", vehicle];
    args.extend(["--zenoh-config", &config, "--listen", &listen]);
    for kind in ["stop", "set-heading", "set-speed"] {
        args.extend(["--allow-command", kind]);
    }
    Proc::spawn(
        &format!("gateway {vehicle}"),
        Path::new(env!("CARGO_BIN_EXE_scomber-gateway")),
        &args,
        rig.dir.join(format!("gateway-{vehicle}.log")),
    )
}

struct Shore {
    config: PathBuf,
    ports: Vec<u16>,
}

impl Shore {
    fn run(&self, args: &[&str]) -> Output {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_scomber-shore"));
        cmd.arg("--zenoh-config").arg(&self.config);
        for port in &self.ports {
            cmd.args(["--connect", &format!("tls/127.0.0.1:{port}")]);
        }
        cmd.args(args).output().unwrap()
    }
}

fn text(out: &Output) -> String {
    format!(
        "exit {:?}\nstdout: {}\nstderr: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

#[test]
fn one_shore_sees_two_vehicles_stops_one_and_a_killed_gateway_leaves_its_daemon_running() {
    let mut a = Rig::new("gw-a");
    let mut b = Rig::new("gw-b");
    let certs = a.dir.join("tls");
    std::fs::create_dir_all(&certs).unwrap();
    make_certificates(
        &certs,
        &["fish-a", "fish-b", "shore-operator", "shore-observer"],
    );
    for rig in [&mut a, &mut b] {
        rig.start_plant();
        rig.start_daemon();
        // Swimming: a stop from shore has something to stop.
        let t = Duration::from_secs(5);
        rig.command(CommandRequest::set_speed(0.25), t);
        rig.command(CommandRequest::set_heading(0.5), t);
    }
    let (pa, pb) = (free_port(), free_port());
    let mut gateway_a = start_gateway(&a, "fish-a", pa, &certs);
    let _gateway_b = start_gateway(&b, "fish-b", pb, &certs);
    let operator = Shore {
        config: example_config("shore.json5", &certs, "shore-operator"),
        ports: vec![pa, pb],
    };

    let out = operator.run(&["fleet", "--listen-ms", "3000", "--json"]);
    assert!(out.status.success(), "{}", text(&out));
    let rows: Value = serde_json::from_slice(&out.stdout).unwrap();
    let ids: Vec<&str> = rows
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|r| r["vehicle_id"].as_str())
        .collect();
    assert_eq!(ids, ["fish-a", "fish-b"], "{rows}");
    for r in rows.as_array().unwrap() {
        assert_eq!(r["mode"], "heading-hold", "{r}");
    }

    // Stop fish-a: the daemon accepts, and its state goes idle; fish-b swims on.
    let out = operator.run(&["stop", "--vehicle", "fish-a"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert!(
        String::from_utf8_lossy(&out.stdout).starts_with("accepted"),
        "{}",
        text(&out)
    );
    a.wait_state(Duration::from_secs(5), "fish-a idle after the stop", |s| {
        s.mode() == Some(Mode::Idle) && s.tail_hz_commanded == 0.0
    });
    let b_state = b.wait_state(Duration::from_secs(2), "a state of fish-b", |_| true);
    assert_eq!(b_state.mode(), Some(Mode::HeadingHold), "{b_state:?}");

    // A kind outside the allow-list: refused by the gateway, with the reason; nothing sent.
    let out = operator.run(&["mode", "--vehicle", "fish-b", "manual"]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        said.contains("rejected by the gateway (not-allowed)") && said.contains("set-mode"),
        "{}",
        text(&out)
    );
    // An allowed kind the daemon refuses: its own reason comes back.
    let out = operator.run(&["speed", "--vehicle", "fish-b", "99"]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("rejected by the daemon (out-of-range)"),
        "{}",
        text(&out)
    );

    // An observer's certificate: Zenoh's access control lets it watch, not command.
    let observer = Shore {
        config: example_config("shore.json5", &certs, "shore-observer"),
        ports: vec![pb],
    };
    let out = observer.run(&["status", "--vehicle", "fish-b", "--json"]);
    assert!(out.status.success(), "{}", text(&out));
    let out = observer.run(&["--timeout-ms", "1500", "stop", "--vehicle", "fish-b"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("no reply"),
        "{}",
        text(&out)
    );
    let b_state = b.wait_state(Duration::from_secs(2), "a state of fish-b", |_| true);
    assert_eq!(b_state.mode(), Some(Mode::HeadingHold), "{b_state:?}");

    // A remote recording, in scomberctl's format.
    let file = b.dir.join("remote.mcap");
    let file_arg = file.display().to_string();
    let out = operator.run(&[
        "record",
        "--vehicle",
        "fish-b",
        "--out",
        &file_arg,
        "--max-states",
        "5",
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let states = read_topic(&file, STATE_TOPIC).unwrap();
    assert_eq!(states.len(), 5, "{}", text(&out));
    for s in &states {
        assert!(
            schema::validate(&schema::state_schema(), s).is_empty(),
            "{s}"
        );
        assert_eq!(s["mode"], "heading-hold");
    }
    assert!(read_topic(&file, EVENTS_TOPIC).is_ok());

    // Kill fish-a's gateway: its daemon's loop goes on, without overruns or faults.
    let before = a.wait_state(Duration::from_secs(2), "a state of fish-a", |_| true);
    gateway_a.signal(libc::SIGKILL);
    assert!(gateway_a.wait_exit(Duration::from_secs(5)).is_some());
    // 100 control ticks: 1 s at the configured 100 Hz.
    let after = a.wait_state(Duration::from_secs(5), "fish-a's loop 100 ticks on", |s| {
        s.loop_count >= before.loop_count + 100
    });
    assert_eq!(after.loop_overruns, before.loop_overruns, "{after:?}");
    assert_eq!(after.fault_flags, 0, "{after:?}");
    assert_eq!(after.mode(), Some(Mode::Idle));
}
