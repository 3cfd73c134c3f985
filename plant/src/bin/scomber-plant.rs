//! `scomber-plant`: the simulated vehicle's command-line front end.
//!
//! Subcommands: `sweep` (the manoeuvring map of paper Table 3). `hil`, `sim` and `step` are
//! added by the lead on the same `Command` enum.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};

use scomber_plant::params::VehicleParams;
use scomber_plant::plot;
use scomber_plant::sweep::{self, CellResult, SweepSettings};

#[derive(Debug, Parser)]
#[command(name = "scomber-plant", version, about = "Simulated Scomber vehicle")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Sweep the turnabout radius over fin-motor frequency x swimming speed (paper Table 3).
    Sweep(SweepArgs),
    /// Run the plant in real time as emulated hardware for scomberd (pty, counters, IMU on the bus).
    Hil {
        /// The daemon's config file with a [plant] table (configs/sim.toml).
        #[arg(long, value_name = "FILE")]
        config: PathBuf,
    },
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Format {
    Csv,
    Json,
}

#[derive(Debug, clap::Args)]
struct SweepArgs {
    /// Vehicle parameter file (default: the built-in configs/vehicle.toml).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Output format on stdout.
    #[arg(long, value_enum, default_value = "csv")]
    format: Format,
    /// Draw the turning paths and the radius map to this PNG file.
    #[arg(long, value_name = "FILE.png")]
    plot: Option<PathBuf>,
    /// Fin-motor frequencies (Hz), comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "LIST", default_values_t = sweep::PAPER_MOTOR_HZ)]
    motor_hz: Vec<f64>,
    /// Swimming speeds (BL/s), comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "LIST", default_values_t = sweep::PAPER_SPEED_BL_S)]
    speed_bl_s: Vec<f64>,
    /// Worker threads (1 = single core).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=256))]
    threads: u16,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Sweep(args) => run_sweep(&args),
        Command::Hil { config } => scomber_plant::hil::run_hil(&config).map_err(|e| e.to_string()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("scomber-plant: error: {msg}");
            ExitCode::from(2)
        }
    }
}

fn run_sweep(args: &SweepArgs) -> Result<(), String> {
    let params = match &args.config {
        Some(path) => VehicleParams::load(path),
        None => VehicleParams::default_vehicle(),
    }
    .map_err(|e| e.to_string())?;
    if let Some(p) = &args.plot
        && p.extension().and_then(|e| e.to_str()) != Some("png")
    {
        return Err(format!(
            "--plot {}: the file name must end in .png",
            p.display()
        ));
    }
    sweep::validate_grid(&args.motor_hz, &args.speed_bl_s).map_err(|e| e.to_string())?;
    let settings = SweepSettings {
        record_path: args.plot.is_some(),
        ..SweepSettings::default()
    };
    let t0 = Instant::now();
    let cells = sweep::run_sweep(
        &params,
        &args.motor_hz,
        &args.speed_bl_s,
        &settings,
        usize::from(args.threads),
    )
    .map_err(|e| e.to_string())?;
    let wall_s = t0.elapsed().as_secs_f64();
    print!("{}", render(&cells, args.format));
    let simulated_s: f64 = cells.iter().map(|c| c.simulated_s).sum();
    eprintln!(
        "scomber-plant: {} cells, {simulated_s:.0} s simulated in {wall_s:.3} s wall ({:.0} sim-s per wall-s)",
        cells.len(),
        simulated_s / wall_s.max(1e-9)
    );
    if let Some(path) = &args.plot {
        plot::draw_sweep(path, &cells, params.body.body_length_m).map_err(|e| e.to_string())?;
        eprintln!("scomber-plant: plot written to {}", path.display());
    }
    Ok(())
}

fn render(cells: &[CellResult], format: Format) -> String {
    match format {
        Format::Csv => {
            let mut s = String::from("motor_hz,speed_bl_s,radius_bl\n");
            for c in cells {
                s.push_str(&format!(
                    "{},{},{:.4}\n",
                    c.motor_hz, c.speed_bl_s, c.radius_bl
                ));
            }
            s
        }
        Format::Json => {
            let rows: Vec<serde_json::Value> = cells
                .iter()
                .map(|c| {
                    serde_json::json!({
                        "motor_hz": c.motor_hz,
                        "speed_bl_s": c.speed_bl_s,
                        "radius_bl": (c.radius_bl * 1e4).round() / 1e4,
                    })
                })
                .collect();
            let mut s = serde_json::Value::Array(rows).to_string();
            s.push('\n');
            s
        }
    }
}
