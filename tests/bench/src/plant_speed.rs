//! Scenario 4: how fast the physics runs. Simulated seconds per wall second of the full
//! vehicle model (`Vehicle::step` in motor mode, both gearmotors driven, at the model's own
//! step size), against real time; the same for a whole lockstep mission (configs/missions/
//! square.toml with configs/sim.toml: scomberd's `ControlLoop` and `LinkCore` with the plant,
//! what `scomber-plant sim` runs), with this thread's CPU time beside the wall time (a loaded
//! machine stretches the wall, not the CPU); and the Table 3 sweep's wall time single-threaded
//! against the same sweep on every core (`sweep::run_sweep`).

use std::path::Path;
use std::time::Instant;

use super::Sizes;
use super::table::{Row, Value};
use scomber_daemon::mission_file::Mission;
use scomber_plant::physics::params::VehicleParams;
use scomber_plant::physics::vehicle::{FinDriveMode, PlantInput, TailDriveMode, Vehicle};
use scomber_plant::sim_config::SimConfig;
use scomber_plant::studies::mission_run::run_mission;
use scomber_plant::studies::sweep::{self, SweepSettings};

/// The configs directory of this checkout.
const CONFIGS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs");

/// CPU time of the calling thread, s.
fn thread_cpu_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec for the duration of the call.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc == 0 {
        ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
    } else {
        f64::NAN
    }
}

/// Runs of the square mission; the row reports the fastest (the least disturbed by the
/// machine's other work: the runs are identical, bit for bit).
const SQUARE_RUNS: usize = 3;

/// One run of a mission: simulated, wall and this thread's CPU seconds.
#[derive(Debug, Clone, Copy)]
struct MissionRun {
    sim_s: f64,
    wall_s: f64,
    cpu_s: f64,
}

/// One run of the square mission in lockstep.
fn square_mission() -> Result<MissionRun, String> {
    let cfg = SimConfig::load(&Path::new(CONFIGS).join("sim.toml")).map_err(|e| e.to_string())?;
    let setup = cfg.lockstep_setup();
    let mission = Mission::load(&Path::new(CONFIGS).join("missions/square.toml"))
        .map_err(|e| e.to_string())?;
    let (t0, c0) = (Instant::now(), thread_cpu_s());
    let (report, _) = run_mission(&setup, &mission, 1, |_| {}).map_err(|e| e.to_string())?;
    let (wall, cpu) = (t0.elapsed().as_secs_f64(), thread_cpu_s() - c0);
    if !report.mission_complete {
        return Err("the square mission did not complete".into());
    }
    Ok(MissionRun {
        sim_s: report.sim_time_s,
        wall_s: wall,
        cpu_s: cpu,
    })
}

/// [`SQUARE_RUNS`] runs: the fastest, and every run's wall seconds.
fn fastest_square_mission() -> Result<(MissionRun, Vec<f64>), String> {
    let runs = (0..SQUARE_RUNS)
        .map(|_| square_mission())
        .collect::<Result<Vec<_>, _>>()?;
    let walls = runs.iter().map(|r| r.wall_s).collect();
    runs.into_iter()
        .min_by(|a, b| a.wall_s.total_cmp(&b.wall_s))
        .map(|best| (best, walls))
        .ok_or_else(|| "no run".to_string())
}

/// Simulated seconds per wall second over `sim_s` simulated seconds.
pub fn real_time_factor(params: &VehicleParams, sim_s: f64) -> Result<f64, String> {
    let mut v = Vehicle::new(params).map_err(|e| e.to_string())?;
    v.set_fin_mode(FinDriveMode::Motor);
    v.set_tail_mode(TailDriveMode::Motor);
    let dt = v.step_size_s();
    let steps = (sim_s / dt).ceil().max(1.0) as usize;
    let input = PlantInput {
        fin_duty: 0.75,
        tail_duty: 0.5,
    };
    let t0 = Instant::now();
    for _ in 0..steps {
        v.step(&input, dt);
    }
    let wall = t0.elapsed().as_secs_f64();
    Ok(steps as f64 * dt / wall.max(1e-9))
}

pub fn run(sizes: &Sizes) -> Result<Vec<Row>, String> {
    let params = VehicleParams::default_vehicle().map_err(|e| e.to_string())?;
    let rtf = real_time_factor(&params, sizes.plant_sim_s)?;
    let mut rows = vec![Row {
        figure: "vehicle model (Vehicle::step, motor mode) speed".into(),
        value: Value::Scalar(rtf),
        baseline_name: "real time".into(),
        baseline: Value::Scalar(1.0),
        unit: "sim-s per wall-s",
        note: format!("{} s simulated at the model's step", sizes.plant_sim_s),
    }];
    let (
        MissionRun {
            sim_s,
            wall_s,
            cpu_s,
        },
        walls,
    ) = fastest_square_mission()?;
    let walls: Vec<String> = walls.iter().map(|w| format!("{w:.3}")).collect();
    rows.push(Row {
        figure: "lockstep mission speed (square.toml: scomberd's control loop and link with the plant, one thread)".into(),
        value: Value::Scalar(sim_s / wall_s.max(1e-9)),
        baseline_name: "real time".into(),
        baseline: Value::Scalar(1.0),
        unit: "sim-s per wall-s",
        note: format!(
            "fastest of {SQUARE_RUNS} runs (wall {} s): {sim_s:.1} s simulated in {wall_s:.3} s wall, {cpu_s:.3} s of this thread's CPU ({:.0} sim-s per CPU-s); target (issue 15) 2000 on one core",
            walls.join(" / "),
            sim_s / cpu_s.max(1e-9)
        ),
    });
    let motor: &[f64] = if sizes.full_sweep {
        &sweep::PAPER_MOTOR_HZ
    } else {
        &sweep::PAPER_MOTOR_HZ[..1]
    };
    let speeds: &[f64] = if sizes.full_sweep {
        &sweep::PAPER_SPEED_BL_S
    } else {
        &sweep::PAPER_SPEED_BL_S[..2]
    };
    let settings = SweepSettings::default();
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    let time = |threads: usize| -> Result<f64, String> {
        let t0 = Instant::now();
        sweep::run_sweep(&params, motor, speeds, &settings, threads).map_err(|e| e.to_string())?;
        Ok(t0.elapsed().as_secs_f64())
    };
    let parallel = time(cores)?;
    let single = time(1)?;
    rows.push(Row {
        figure: format!(
            "Table 3 sweep ({} cells) wall time, {cores} threads",
            motor.len() * speeds.len()
        ),
        value: Value::Scalar(parallel),
        baseline_name: "the same sweep, 1 thread".into(),
        baseline: Value::Scalar(single),
        unit: "s",
        note: "ratio < 1 = parallel speed-up; target (issue 15) for the 20-cell sweep: under 0.5 s on one core".into(),
    });
    Ok(rows)
}
