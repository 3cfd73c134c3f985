//! Time series of one heading step on the full plant, every 0.25 s:
//! `STEP_DEG=90 STEP_BL_S=0.25 cargo run -p scomber-plant --example try_step_trace`.
mod common;

use scomber_daemon::ngc::Command;
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let env = common::env_f64;
    let (deg, bl_s) = (env("STEP_DEG", 90.0)?, env("STEP_BL_S", 0.25)?);
    let setup = common::shipped_setup()?;
    let mut sim = scomber_plant::studies::mission_run::start_cruise(&setup, 0.0, 0.0, 0.0, bl_s)?;
    sim.command(Command::SetHeading {
        heading_rad: deg.to_radians(),
    })
    .map_err(|r| format!("set-heading rejected: {r:?}"))?;
    for k in 0..3000 {
        let o = sim.step();
        let p = *sim.plant();
        if k % 25 == 0 {
            let t = o.telemetry;
            println!(
                "t={:.2} true={:.1} est={:.1} r={:.3} est_r={:.3} eng={} dir={:?} fcmd={:.2} fmeas={:.2} fduty={:.2} crank_hz={:.2} u={:.3} tail={:.2}",
                k as f64 * 0.01,
                p.heading_rad.to_degrees(),
                t.heading_est_rad.to_degrees(),
                p.yaw_rate_rad_s,
                t.yaw_rate_est_rad_s,
                t.fin_engaged,
                t.fin_direction,
                t.fin_hz_commanded,
                t.fin_hz_measured,
                t.fin_duty,
                p.fin_crank_rate_rad_s / std::f64::consts::TAU,
                p.surge_m_s,
                t.tail_hz_measured
            );
        }
    }
    Ok(())
}
