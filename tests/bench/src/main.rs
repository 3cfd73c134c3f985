//! scomber-bench: the real-time evidence benchmark. Prints the machine and one table;
//! every figure is measured next to its baseline in the same run. See tests/bench/README.md.
//!
//! Needs `scomberd` from the same cargo profile next to this executable (exit 2 with the build
//! command otherwise). `--quick` runs tiny sample counts (a smoke run, figures meaningless).

use std::process::ExitCode;

use clap::Parser;
use scomber_bench::monitor_child::{self, Transport};
use scomber_bench::table::{self, Row, Value};
use scomber_bench::{
    Sizes, alloc_check, bus_latency, daemon, footprint, imu_wake, loop_timing, machine,
    plant_speed, sensor_actuator, zenoh_path,
};
use scomber_plant::studies::progress::{self, Progress};
use scomber_rig::alloc::CountingAlloc;

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

#[derive(Debug, Parser)]
#[command(
    version,
    about = "Scomber real-time benchmark: one table of figures against same-run baselines"
)]
struct Args {
    /// Tiny sample counts (smoke run; the figures mean nothing).
    #[arg(long)]
    quick: bool,
    /// Heading setpoint steps in the sensor-to-actuator scenario (default 20; 2 with --quick).
    #[arg(long)]
    flips: Option<usize>,
    /// Run only these parts (comma-separated; default: all), e.g. `--only plant,footprint`
    /// while working on one figure. The documented run is the whole table.
    #[arg(long, value_enum, value_delimiter = ',')]
    only: Vec<Part>,
    /// Internal: run as a bus-latency monitor process.
    #[arg(long, hide = true, value_enum)]
    monitor_child: Option<Transport>,
    #[arg(long, hide = true, default_value = "")]
    prefix: String,
    #[arg(long, hide = true, default_value = "bench-monitor")]
    monitor_name: String,
    /// Internal: run as the footprint baseline (a 100 Hz ticker).
    #[arg(long, hide = true)]
    ticker_child: bool,
}

/// The benchmark's parts, in the order it runs them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Part {
    /// Control-loop timing and the loop's allocations (rows 1–5).
    Loop,
    /// Bus latency (rows 6–9).
    Bus,
    /// Sensor to actuator in both wake-up modes, line traffic, IMU wake-up (rows 10–16).
    Pipeline,
    /// Plant speed and the sweep (rows 17–19).
    Plant,
    /// scomberd's CPU share (both wake-up modes) and memory (rows 20–22).
    Footprint,
    /// The Zenoh gateway (rows 23–27).
    Zenoh,
}

fn failed(figure: &str, e: &str) -> Row {
    eprintln!("scomber-bench: {figure}: {e}");
    Row {
        figure: figure.into(),
        value: Value::Missing,
        baseline_name: "-".into(),
        baseline: Value::Missing,
        unit: "",
        note: format!("FAILED: {}", e.lines().next().unwrap_or("")),
    }
}

fn main() -> ExitCode {
    let args = Args::parse();
    if let Some(t) = args.monitor_child {
        return match monitor_child::run(t, &args.prefix, &args.monitor_name) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("scomber-bench monitor: {e}");
                ExitCode::FAILURE
            }
        };
    }
    if args.ticker_child {
        footprint::ticker_child();
        return ExitCode::SUCCESS;
    }
    let scomberd = match daemon::scomberd_path() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("scomber-bench: {e}");
            return ExitCode::from(2);
        }
    };
    let mut sizes = if args.quick {
        Sizes::QUICK
    } else {
        Sizes::FULL
    };
    if let Some(f) = args.flips {
        sizes.flips = f;
    }
    let started = std::time::Instant::now();
    println!("machine: {}", machine::describe());
    println!("scomberd: {}", scomberd.display());
    let mut rows: Vec<Row> = Vec::new();
    let mut step = |name: &str, r: Result<Vec<Row>, String>| match r {
        Ok(v) => rows.extend(v),
        Err(e) => rows.push(failed(name, &e)),
    };
    let progress = Progress::new(6, "scomber-bench", "parts", progress::wanted(false));
    let stage = |done: u64, name: &str| {
        // The stage line stays on stderr for logs; the bar is for a terminal.
        if progress.is_shown() {
            progress.set(done);
            progress.say(name);
        } else {
            eprintln!("scomber-bench: {}/6 {name}", done + 1);
        }
    };
    let runs = |part: Part| args.only.is_empty() || args.only.contains(&part);
    if runs(Part::Loop) {
        stage(0, "control-loop timing");
        step("control-loop timing", loop_timing::run(&scomberd, &sizes));
        step("loop allocations", alloc_check::run(sizes.alloc_ticks));
    }
    if runs(Part::Bus) {
        stage(1, "bus latency");
        step(
            "bus latency",
            bus_latency::run(&scomberd, sizes.bus_messages),
        );
    }
    if runs(Part::Pipeline) {
        stage(2, "sensor to actuator, line traffic, IMU wake-up");
        step(
            "sensor to actuator",
            sensor_actuator::run(&scomberd, &sizes),
        );
        step("IMU wake-up", imu_wake::run(sizes.pipeline_s));
    }
    if runs(Part::Plant) {
        stage(3, "plant speed");
        step("plant speed", plant_speed::run(&sizes));
    }
    if runs(Part::Footprint) {
        stage(4, "footprint");
        step("footprint", sensor_actuator::footprint(&scomberd, &sizes));
    }
    if runs(Part::Zenoh) {
        stage(5, "zenoh gateway");
        step("zenoh gateway", zenoh_path::run(&scomberd, &sizes));
    }
    progress.finish();
    println!();
    print!("{}", table::render(&rows));
    println!(
        "\n{} rows in {:.0} s{}",
        rows.len(),
        started.elapsed().as_secs_f64(),
        if args.quick {
            " (quick: tiny samples)"
        } else {
            ""
        }
    );
    if rows.iter().any(|r| r.note.starts_with("FAILED")) {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
