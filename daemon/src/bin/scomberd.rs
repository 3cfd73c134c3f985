//! scomberd: the Scomber onboard control daemon. See the README and `scomberd --help`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use scomber_daemon::service::config::DaemonConfig;
use scomber_daemon::service::rt_alloc::RtAlloc;
use scomber_daemon::service::{logging, run};

/// Small allocations of the control thread from a fixed pool (iceoryx2's per-sample state when
/// it publishes), everything else from the system: `service::rt_alloc`.
#[global_allocator]
static ALLOC: RtAlloc = RtAlloc;

/// Navigation, guidance and control of the Scomber robotic mackerel: reads the IMU from the
/// vehicle bus and the encoders from the counter interface, drives the fin mechanism and the
/// tail through the Sabertooth 2x32, publishes the vehicle state on the bus.
#[derive(Debug, Parser)]
#[command(version)]
struct Args {
    /// Configuration file (configs/onboard.toml on the vehicle, configs/sim.toml for the plant).
    #[arg(long, value_name = "FILE")]
    config: PathBuf,
    /// Validate the configuration and exit.
    #[arg(long)]
    check: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    logging::init("info");
    let cfg = match DaemonConfig::load(&args.config) {
        Ok(cfg) => cfg,
        Err(e) => {
            eprintln!("scomberd: {e}");
            return ExitCode::from(2);
        }
    };
    if args.check {
        println!("scomberd: {} is valid", args.config.display());
        // What the control thread would be granted here (tried on a short-lived thread).
        let granted = cfg.realtime.probe();
        println!("scomberd: real-time: {}", granted.describe(&cfg.realtime));
        let wake = cfg.control_loop.wake;
        println!(
            "scomberd: control tick: loop.wake = {}; loop lateness measured against {}",
            wake.name(),
            wake.lateness_reference()
        );
        return ExitCode::SUCCESS;
    }
    let runtime = match tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .thread_name("scomber-io")
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("scomberd: cannot start the async runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    match runtime.block_on(run::run(cfg)) {
        run::Exit::Stopped => ExitCode::SUCCESS,
        run::Exit::Failed(_) => ExitCode::FAILURE,
    }
}
