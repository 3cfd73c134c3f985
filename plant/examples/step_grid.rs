//! Heading steps of ±30°, ±90°, ±170° at 0.125-1 BL/s against the plant's own limit:
//! `cargo run -p scomber-plant --example step_grid [configs/sim.toml]`. Prints settling time,
//! `min_time_s`, their ratio, overshoot, fin engagements and reversals per cell (the README's
//! step table), then the worst ratio and overshoot of the grid.

use scomber_plant::sim_config::SimConfig;
use scomber_plant::studies::progress::{self, Progress};
use scomber_plant::studies::step_response::run_step;

fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "configs/sim.toml".to_string());
    let cfg = match SimConfig::load(std::path::Path::new(&path)) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("{path}: {e}");
            std::process::exit(2);
        }
    };
    let setup = cfg.lockstep_setup();
    let headings: Vec<f64> = std::env::var("GRID_HEADINGS")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![30.0, -30.0, 90.0, -90.0, 170.0, -170.0]);
    let speeds: Vec<f64> = std::env::var("GRID_SPEEDS")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![0.125, 0.25, 0.5, 1.0]);
    // Rows are printed once the grid is done, so the progress bar (stderr, terminals only)
    // and the table (stdout) never interleave.
    let progress = Progress::new(
        (speeds.len() * headings.len()) as u64,
        "step grid",
        "steps",
        progress::wanted(false),
    );
    let mut rows = Vec::new();
    let (mut worst_ratio, mut worst_overshoot) = (0.0f64, 0.0f64);
    for &v in &speeds {
        for &h in &headings {
            progress.say(&format!("{h} deg at {v} BL/s"));
            rows.push(match run_step(&setup, h, v, 60.0) {
                Ok(r) => {
                    worst_ratio = worst_ratio.max(r.ratio_to_min.unwrap_or(f64::INFINITY));
                    worst_overshoot = worst_overshoot.max(r.overshoot_deg);
                    format!(
                        "| {h} | {v} | {} | {} | {} | {:.2} | {} | {} |",
                        r.settling_time_s
                            .map_or("never".into(), |x| format!("{x:.2}")),
                        r.min_time_s.map_or("none".into(), |x| format!("{x:.2}")),
                        r.ratio_to_min.map_or("-".into(), |x| format!("{x:.2}")),
                        r.overshoot_deg,
                        r.fin_engagements,
                        r.fin_reversals
                    )
                }
                Err(e) => format!("| {h} | {v} | error: {e} |"),
            });
            progress.inc();
        }
    }
    progress.finish();
    println!(
        "| heading deg | speed BL/s | settle s | min s | ratio | overshoot deg | engagements | reversals |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for row in rows {
        println!("{row}");
    }
    println!();
    println!("worst ratio {worst_ratio:.2}, largest overshoot {worst_overshoot:.2} deg");
}
