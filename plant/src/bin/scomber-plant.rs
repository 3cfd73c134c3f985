//! `scomber-plant`: the simulated vehicle's command-line front end.
//!
//! Subcommands: `sweep` (the manoeuvring map of paper Table 3), `sim` (a mission with the
//! daemon's core in lockstep), `step` (a heading step judged against the plant's own limit),
//! `calibrate` (the controller's plant-derived maps, written into configs/ngc.toml), `campaign`
//! (a study over many seeds and perturbed vehicles, on all cores or in shards; `campaign merge`).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};

use scomber_daemon::mission_file::Mission;
use scomber_plant::lockstep::LockstepSetup;
use scomber_plant::physics::model::Profile;
use scomber_plant::physics::params::VehicleParams;
use scomber_plant::sim_config::SimConfig;
use scomber_plant::studies::campaign_run::{self, Shard};
use scomber_plant::studies::campaign_spec::Campaign;
use scomber_plant::studies::campaign_summary;
use scomber_plant::studies::mission_plot::draw_mission;
use scomber_plant::studies::mission_run::{MissionReport, run_mission};
use scomber_plant::studies::ngc_maps;
use scomber_plant::studies::progress::{self, Progress};
use scomber_plant::studies::step_response;
use scomber_plant::studies::sweep::{self, CellResult, SweepSettings};
use scomber_plant::studies::sweep_plot;
use scomber_plant::studies::sweep_report;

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
    /// Run a mission: the daemon's core in lockstep with the plant, as fast as the CPU allows.
    Sim(SimArgs),
    /// A heading step at a steady cruise, with the plant's own minimum turn time.
    Step(StepArgs),
    /// Measure the controller's plant-derived maps (cruise, tail, manoeuvring) on the plant.
    Calibrate(CalibrateArgs),
    /// A campaign (configs/campaigns/*.toml): its study over many seeds and perturbed vehicles
    /// and controllers, on all cores; `campaign merge` summarises shard outputs.
    Campaign(CampaignArgs),
}

#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
struct CampaignArgs {
    #[command(subcommand)]
    merge: Option<CampaignCommand>,
    /// Campaign file (configs/campaigns/*.toml).
    #[arg(value_name = "CAMPAIGN.toml", required = true)]
    file: Option<PathBuf>,
    /// Run only the slice K/N of the runs (0 <= K < N): contiguous, deterministic.
    #[arg(long, value_name = "K/N", default_value = "0/1")]
    shard: Shard,
    /// Worker threads (default: one per core).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    threads: Option<u16>,
    /// Write the runs, one JSON line each in run order, to this file.
    #[arg(long, value_name = "FILE.jsonl")]
    out: Option<PathBuf>,
    /// Write the summary as JSON to this file.
    #[arg(long, value_name = "FILE.json")]
    summary: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
enum CampaignCommand {
    /// Summarise the JSON lines of a campaign's shards (every run once): the same summary as
    /// one run of the whole campaign.
    Merge {
        /// The campaign file the shards ran.
        #[arg(value_name = "CAMPAIGN.toml")]
        file: PathBuf,
        /// The shards' --out files.
        #[arg(value_name = "SHARD.jsonl", required = true)]
        shards: Vec<PathBuf>,
        /// Write the summary as JSON to this file.
        #[arg(long, value_name = "FILE.json")]
        summary: Option<PathBuf>,
    },
}

/// `--perturb FILE --index K`: the vehicle and controller of run K of a campaign.
#[derive(Debug, clap::Args)]
struct PerturbArgs {
    /// Campaign file whose perturbation to apply (its simulation config is used).
    #[arg(
        long,
        value_name = "CAMPAIGN.toml",
        requires = "index",
        conflicts_with = "config"
    )]
    perturb: Option<PathBuf>,
    /// Perturbation index (a campaign's run index).
    #[arg(long, requires = "perturb")]
    index: Option<u32>,
}

impl PerturbArgs {
    /// The set-up: the campaign's perturbation `index`, or `config`'s as it is.
    fn setup(&self, config: &std::path::Path) -> Result<LockstepSetup, String> {
        match (&self.perturb, self.index) {
            (Some(file), Some(index)) => {
                let campaign = Campaign::load(file).map_err(|e| e.to_string())?;
                let (setup, drawn) = campaign.setup(index).map_err(|e| e.to_string())?;
                for d in &drawn {
                    eprintln!(
                        "scomber-plant: {} run {index}: {} x {}{}",
                        campaign.name,
                        d.key,
                        d.factor.map_or("-".to_string(), |f| format!("{f:.4}")),
                        d.value.map_or(String::new(), |v| format!(" = {v}"))
                    );
                }
                Ok(setup)
            }
            _ => Ok(SimConfig::load(config)
                .map_err(|e| e.to_string())?
                .lockstep_setup()),
        }
    }
}

#[derive(Debug, clap::Args)]
struct CalibrateArgs {
    /// Vehicle parameter file (default: the built-in configs/vehicle.toml).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Model profile (overrides `[model] profile` of the config).
    #[arg(long, value_enum)]
    profile: Option<ProfileArg>,
    /// Rewrite the maps in this ngc file (configs/ngc.toml) in place, keeping everything else;
    /// without it the patched file is printed on stdout.
    #[arg(long, value_name = "FILE")]
    write: Option<PathBuf>,
    /// ngc file to patch when printing (default configs/ngc.toml).
    #[arg(long, value_name = "FILE", default_value = "configs/ngc.toml")]
    ngc: PathBuf,
    /// Simulation config whose control core, link and emulated driver swim the lockstep figures
    /// printed (the cruise, the sideslip); its `[plant].vehicle` is replaced by `--config` / the
    /// built-in one.
    #[arg(long, value_name = "FILE", default_value = "configs/sim.toml")]
    sim: PathBuf,
    /// Worker threads for the turns.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=256))]
    threads: u16,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Report {
    Json,
}

#[derive(Debug, clap::Args)]
struct SimArgs {
    /// Mission file (configs/missions/*.toml).
    #[arg(long, value_name = "FILE")]
    mission: PathBuf,
    /// Simulation config: the daemon's config with a [plant] table.
    #[arg(long, value_name = "FILE", default_value = "configs/sim.toml")]
    config: PathBuf,
    /// Seed of the IMU noise (overrides [plant.imu] seed).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print the report as JSON on stdout (otherwise a summary).
    #[arg(long, value_enum)]
    report: Option<Report>,
    /// Draw the path, heading and fin activity to this PNG file.
    #[arg(long, value_name = "FILE.png")]
    plot: Option<PathBuf>,
    /// Write every byte the link sent to the driver to this file: JSON Lines, one object per
    /// write, `{"t_s": <simulated seconds>, "hex": "<lowercase hex>"}`, in order.
    #[arg(long, value_name = "FILE")]
    wire_log: Option<PathBuf>,
    #[command(flatten)]
    perturb: PerturbArgs,
}

#[derive(Debug, clap::Args)]
struct StepArgs {
    /// Heading step, degrees (counter-clockwise positive), from a cruise at heading 0.
    #[arg(long, allow_negative_numbers = true)]
    heading_deg: f64,
    /// Cruise speed, body lengths per second.
    #[arg(long)]
    speed_bl_s: f64,
    /// Simulation config: the daemon's config with a [plant] table.
    #[arg(long, value_name = "FILE", default_value = "configs/sim.toml")]
    config: PathBuf,
    /// Seconds simulated after the step.
    #[arg(long, default_value_t = 60.0)]
    run_s: f64,
    /// Seed of the IMU noise (default: [plant.imu] seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Print the report as JSON on stdout (otherwise a summary).
    #[arg(long, value_enum)]
    report: Option<Report>,
    /// Draw the path, heading, fin activity and crank parking after the step to this PNG file.
    #[arg(long, value_name = "FILE.png")]
    plot: Option<PathBuf>,
    #[command(flatten)]
    perturb: PerturbArgs,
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
    /// Model profile (overrides `[model] profile` of the config).
    #[arg(long, value_enum)]
    profile: Option<ProfileArg>,
    /// Re-trim the tail in the turn to hold the speed at V (off: the paper's procedure, the
    /// tail held at its straight-cruise trim).
    #[arg(long)]
    hold_speed: bool,
    /// Also report the calibration cell under every alternative reading of the print, and the
    /// calibrated scalar's sensitivity (stderr).
    #[arg(long)]
    readings: bool,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum ProfileArg {
    Paper,
    Corrected,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Sweep(args) => run_sweep(&args),
        Command::Hil { config } => scomber_plant::hil::run_hil(&config).map_err(|e| e.to_string()),
        Command::Sim(args) => run_sim(&args),
        Command::Step(args) => run_step(&args),
        Command::Calibrate(args) => run_calibrate(&args),
        Command::Campaign(args) => run_campaign(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("scomber-plant: error: {msg}");
            ExitCode::from(2)
        }
    }
}

/// The vehicle file (or the built-in one) with the profile override applied.
fn vehicle_params(
    config: &Option<PathBuf>,
    profile: Option<ProfileArg>,
) -> Result<VehicleParams, String> {
    let mut params = match config {
        Some(path) => VehicleParams::load(path),
        None => VehicleParams::default_vehicle(),
    }
    .map_err(|e| e.to_string())?;
    if let Some(profile) = profile {
        params.model.profile = match profile {
            ProfileArg::Paper => Profile::Paper,
            ProfileArg::Corrected => Profile::Corrected,
        };
    }
    Ok(params)
}

fn run_calibrate(args: &CalibrateArgs) -> Result<(), String> {
    let params = vehicle_params(&args.config, args.profile)?;
    let target = args.write.as_ref().unwrap_or(&args.ngc);
    let text = std::fs::read_to_string(target)
        .map_err(|e| format!("cannot read {}: {e}", target.display()))?;
    let mut setup = SimConfig::load(&args.sim)
        .map_err(|e| e.to_string())?
        .lockstep_setup();
    setup.vehicle = params.clone();
    let t0 = Instant::now();
    let maps = ngc_maps::measure(&params, usize::from(args.threads)).map_err(|e| e.to_string())?;
    let patched = maps
        .write_into(&text)
        .map_err(|e| format!("{}: {e}", target.display()))?;
    match &args.write {
        Some(path) => {
            std::fs::write(path, patched)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            eprintln!(
                "scomber-plant: {:?} profile maps written to {} in {:.2} s",
                params.model.profile,
                path.display(),
                t0.elapsed().as_secs_f64()
            );
        }
        None => print!("{patched}"),
    }
    eprint!("{}", ngc_maps::tuning_figures(&setup)?);
    Ok(())
}

fn run_sweep(args: &SweepArgs) -> Result<(), String> {
    let params = vehicle_params(&args.config, args.profile)?;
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
        hold_speed: args.hold_speed,
        ..SweepSettings::default()
    };
    let t0 = Instant::now();
    let progress = Progress::new(
        (args.motor_hz.len() * args.speed_bl_s.len()) as u64,
        "sweep",
        "cells",
        progress::wanted(matches!(args.format, Format::Json)),
    );
    let cells = sweep::run_sweep_observed(
        &params,
        &args.motor_hz,
        &args.speed_bl_s,
        &settings,
        usize::from(args.threads),
        &|| progress.inc(),
    )
    .map_err(|e| e.to_string())?;
    progress.finish();
    let wall_s = t0.elapsed().as_secs_f64();
    print!("{}", render(&cells, args.format));
    let simulated_s: f64 = cells.iter().map(|c| c.simulated_s).sum();
    eprintln!(
        "scomber-plant: {:?} profile, {} cells ({} with a radius), {simulated_s:.0} s simulated in {wall_s:.3} s wall ({:.0} sim-s per wall-s)",
        params.model.profile,
        cells.len(),
        cells.iter().filter(|c| c.radius_bl.is_some()).count(),
        simulated_s / wall_s.max(1e-9)
    );
    for c in cells.iter().filter(|c| !c.note.is_empty()) {
        eprintln!(
            "scomber-plant: {} Hz, {} BL/s: {}",
            c.motor_hz, c.speed_bl_s, c.note
        );
    }
    if args.readings {
        let report = sweep_report::readings_report(&params, &settings);
        eprint!("{report}");
    }
    if let Some(path) = &args.plot {
        sweep_plot::draw_sweep(path, &cells, params.body.body_length_m)
            .map_err(|e| e.to_string())?;
        eprintln!("scomber-plant: plot written to {}", path.display());
    }
    Ok(())
}

fn render(cells: &[CellResult], format: Format) -> String {
    let opt = |x: Option<f64>| x.map_or(String::new(), |r| format!("{r:.4}"));
    match format {
        Format::Csv => {
            let mut s = String::from(
                "motor_hz,speed_bl_s,radius_bl,turn_speed_ratio,kinematic_radius_bl,arc_deg,note\n",
            );
            for c in cells {
                s.push_str(&format!(
                    "{},{},{},{:.4},{},{:.1},\"{}\"\n",
                    c.motor_hz,
                    c.speed_bl_s,
                    opt(c.radius_bl),
                    c.turn_speed_ratio,
                    opt(c.kinematic_radius_bl),
                    c.arc_rad.to_degrees(),
                    c.note.replace('"', "'")
                ));
            }
            s
        }
        Format::Json => {
            let round = |x: f64| (x * 1e4).round() / 1e4;
            let rows: Vec<serde_json::Value> = cells
                .iter()
                .map(|c| {
                    serde_json::json!({
                        "motor_hz": c.motor_hz,
                        "speed_bl_s": c.speed_bl_s,
                        "radius_bl": c.radius_bl.map(round),
                        "turn_speed_ratio": round(c.turn_speed_ratio),
                        "kinematic_radius_bl": c.kinematic_radius_bl.map(round),
                        "arc_deg": round(c.arc_rad.to_degrees()),
                        "tail_hz": round(c.tail_hz),
                        "note": c.note,
                    })
                })
                .collect();
            let mut s = serde_json::Value::Array(rows).to_string();
            s.push('\n');
            s
        }
    }
}

fn check_png(path: &Option<PathBuf>) -> Result<(), String> {
    match path {
        Some(p) if p.extension().and_then(|e| e.to_str()) != Some("png") => Err(format!(
            "--plot {}: the file name must end in .png",
            p.display()
        )),
        _ => Ok(()),
    }
}

fn run_sim(args: &SimArgs) -> Result<(), String> {
    check_png(&args.plot)?;
    let mut setup = args.perturb.setup(&args.config)?;
    let mission = Mission::load(&args.mission).map_err(|e| e.to_string())?;
    // Opened before the run, so a bad path fails at once.
    let mut wire_log = match &args.wire_log {
        Some(path) => Some(std::io::BufWriter::new(
            std::fs::File::create(path)
                .map_err(|e| format!("cannot create the wire log {}: {e}", path.display()))?,
        )),
        None => None,
    };
    setup.record_wire = wire_log.is_some();
    let wall = Instant::now();
    let progress = Progress::new(
        100,
        &format!("mission {}", mission.name),
        "% of the time limit",
        progress::wanted(matches!(args.report, Some(Report::Json))),
    );
    let (mut report, trace) = run_mission(&setup, &mission, args.seed, |fraction| {
        progress.set((fraction * 100.0) as u64);
    })
    .map_err(|e| e.to_string())?;
    progress.finish();
    report.wall_time_s = wall.elapsed().as_secs_f64();
    match args.report {
        Some(Report::Json) => println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?
        ),
        None => print_mission_summary(&report),
    }
    if let (Some(out), Some(path)) = (wire_log.as_mut(), &args.wire_log) {
        use std::io::Write;
        let write = |out: &mut std::io::BufWriter<std::fs::File>| -> std::io::Result<()> {
            for w in &trace.wire {
                writeln!(out, "{}", w.to_json_line())?;
            }
            out.flush()
        };
        write(out).map_err(|e| format!("cannot write the wire log {}: {e}", path.display()))?;
        eprintln!(
            "scomber-plant: wire log ({} writes) written to {}",
            trace.wire.len(),
            path.display()
        );
    }
    if let Some(path) = &args.plot {
        let title = format!("mission {} (seed {})", report.mission, report.seed);
        draw_mission(path, &trace, &title).map_err(|e| e.to_string())?;
        eprintln!("scomber-plant: plot written to {}", path.display());
    }
    if report.mission_complete {
        Ok(())
    } else {
        Err(format!(
            "mission {} did not complete within {} s",
            report.mission, mission.time_limit_s
        ))
    }
}

fn print_mission_summary(r: &MissionReport) {
    println!(
        "mission {}: {}",
        r.mission,
        if r.mission_complete {
            "complete"
        } else {
            "NOT complete"
        }
    );
    println!(
        "  simulated {:.1} s in {:.3} s wall ({:.0}x real time)",
        r.sim_time_s,
        r.wall_time_s,
        r.sim_time_s / r.wall_time_s.max(1e-9)
    );
    if r.waypoints_total > 0 {
        println!(
            "  waypoints {}/{} (believed by the core), {}/{} (truth); cross-track RMS {:.2} m, max {:.2} m",
            r.waypoints_reached,
            r.waypoints_total,
            r.waypoints_reached_true,
            r.waypoints_total,
            r.cross_track_rmse_m,
            r.max_cross_track_m
        );
    }
    if let Some(e) = r.final_position_error_m {
        println!(
            "  final position error {:.2} m ({:.1} % of {:.1} m swum); dead reckoning off by {:.2} m",
            e,
            100.0 * e / r.distance_swum_m.max(1e-9),
            r.distance_swum_m,
            r.position_estimate_error_m
        );
    }
    if r.position_fixes_accepted + r.position_fixes_rejected > 0 {
        println!(
            "  position fixes: {} accepted, {} rejected; estimate 1 sigma {:.2} m",
            r.position_fixes_accepted, r.position_fixes_rejected, r.position_sigma_m
        );
    }
    println!(
        "  heading error RMS {:.2} deg (tail-beat averaged; {:.2} deg raw)",
        r.heading_rmse_deg, r.heading_rmse_raw_deg
    );
    println!(
        "  fin drive: {} engagements, {} reversals, engaged {:.0} % of the time; energy {:.0} J",
        r.fin_engagements,
        r.fin_reversals,
        100.0 * r.fin_duty,
        r.energy_j
    );
    println!(
        "  faults: {}",
        if r.faults.is_empty() {
            "none".to_string()
        } else {
            r.faults.join(", ")
        }
    );
}

fn run_step(args: &StepArgs) -> Result<(), String> {
    step_response::check_inputs(args.heading_deg, args.speed_bl_s, args.run_s)
        .map_err(|e| format!("step: {e}"))?;
    check_png(&args.plot)?;
    let mut setup = args.perturb.setup(&args.config)?;
    if let Some(seed) = args.seed {
        setup.hardware.imu.seed = seed;
    }
    let (r, trace) =
        step_response::run_step_traced(&setup, args.heading_deg, args.speed_bl_s, args.run_s)
            .map_err(|e| e.to_string())?;
    if let Some(path) = &args.plot {
        let title = format!(
            "heading step {:+.0} deg at {} BL/s",
            args.heading_deg, args.speed_bl_s
        );
        draw_mission(path, &trace, &title).map_err(|e| e.to_string())?;
        eprintln!("scomber-plant: plot written to {}", path.display());
    }
    match args.report {
        Some(Report::Json) => println!(
            "{}",
            serde_json::to_string_pretty(&r).map_err(|e| e.to_string())?
        ),
        None => {
            let fmt = |v: Option<f64>| v.map_or("never".to_string(), |v| format!("{v:.2} s"));
            println!(
                "heading step {:+.1} deg at {:.3} BL/s:",
                r.heading_deg, r.speed_bl_s
            );
            println!(
                "  settling time (within 5 deg for good) {}",
                fmt(r.settling_time_s)
            );
            println!(
                "  plant's minimum time                 {}",
                fmt(r.min_time_s)
            );
            if let Some(ratio) = r.ratio_to_min {
                println!("  ratio                                {ratio:.2}");
            }
            println!(
                "  overshoot {:.2} deg, fin engagements {}, reversals {}",
                r.overshoot_deg, r.fin_engagements, r.fin_reversals
            );
        }
    }
    Ok(())
}

fn run_campaign(args: &CampaignArgs) -> Result<(), String> {
    if let Some(CampaignCommand::Merge {
        file,
        shards,
        summary,
    }) = &args.merge
    {
        let campaign = Campaign::load(file).map_err(|e| e.to_string())?;
        let mut records = Vec::new();
        for path in shards {
            let text = std::fs::read_to_string(path)
                .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
            records.extend(campaign_run::parse_lines(
                &text,
                &path.display().to_string(),
            )?);
        }
        let s = campaign_summary::merge(&campaign, &records)?;
        return finish_campaign(&s, summary.as_ref());
    }
    let file = args
        .file
        .as_ref()
        .ok_or("campaign: give a campaign file (configs/campaigns/*.toml)")?;
    let campaign = Campaign::load(file).map_err(|e| e.to_string())?;
    // Opened before the runs, so a bad path fails at once.
    let mut out = match &args.out {
        Some(path) => Some(std::io::BufWriter::new(
            std::fs::File::create(path)
                .map_err(|e| format!("cannot create {}: {e}", path.display()))?,
        )),
        None => None,
    };
    let indices = args.shard.range(campaign.runs);
    let threads = args.threads.map_or(0, usize::from);
    let progress = Progress::new(
        indices.len() as u64,
        &format!("campaign {}", campaign.name),
        "runs",
        progress::wanted(false),
    );
    let t0 = Instant::now();
    let records = campaign_run::run_range(&campaign, indices.clone(), threads, &|| progress.inc())?;
    progress.finish();
    let wall_s = t0.elapsed().as_secs_f64();
    if let (Some(w), Some(path)) = (out.as_mut(), &args.out) {
        use std::io::Write;
        let write = |w: &mut std::io::BufWriter<std::fs::File>| -> std::io::Result<()> {
            for r in &records {
                writeln!(w, "{}", r.to_line())?;
            }
            w.flush()
        };
        write(w).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    eprintln!(
        "scomber-plant: campaign {}: runs {}..{} of {} on {} threads in {wall_s:.2} s wall ({:.3} s per run)",
        campaign.name,
        indices.start,
        indices.end,
        campaign.runs,
        if threads == 0 {
            std::thread::available_parallelism().map_or(1, usize::from)
        } else {
            threads
        },
        wall_s / records.len().max(1) as f64
    );
    let s = campaign_summary::summarize(&campaign, &records);
    finish_campaign(&s, args.summary.as_ref())
}

fn finish_campaign(s: &campaign_summary::Summary, json: Option<&PathBuf>) -> Result<(), String> {
    print!("{}", campaign_summary::render(s));
    if let Some(path) = json {
        std::fs::write(path, s.to_json())
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        eprintln!("scomber-plant: summary written to {}", path.display());
    }
    Ok(())
}
