//! The fin crank's rate over one revolution under the core's speed loop (lockstep, Manual
//! drive at `CRANK_HZ`, default 3, cruising at `CRANK_BL_S` BL/s, default 0.25): mean rate and
//! duty in 16 bins of crank angle (0 = start of the power stroke, paper §2.2: the moment is
//! made in the first quarter), the highest instantaneous rate, and the power stroke's share of
//! the ideal constant crank's moment (mean of the rate squared over the stroke against
//! `CRANK_HZ` squared, Eq. 14's `v²` with the swimming speed left out):
//! `cargo run -p scomber-plant --example crank_profile`.
mod common;

use scomber_daemon::ngc::Command;
use std::f64::consts::TAU;
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let env = common::env_f64;
    let (hz, bl_s) = (env("CRANK_HZ", 3.0)?, env("CRANK_BL_S", 0.25)?);
    let setup = common::shipped_setup()?;
    let mut sim = scomber_plant::studies::mission_run::start_cruise(&setup, 0.0, 0.0, 0.0, bl_s)?;
    let tail_hz = sim.output().telemetry.tail_hz_commanded;
    sim.command(Command::Manual {
        fin_hz_signed: hz,
        tail_hz,
    })
    .map_err(|r| format!("manual rejected: {r:?}"))?;
    let dt = sim.control_dt_s();
    for _ in 0..(4.0 / dt) as usize {
        sim.step();
    }
    const BINS: usize = 16;
    let (mut rate, mut duty, mut n) = ([0.0; BINS], [0.0; BINS], [0usize; BINS]);
    let (mut max_hz, mut stroke_sq, mut stroke_n, mut sum_hz) = (0.0f64, 0.0, 0usize, 0.0);
    let h0 = sim.plant().heading_rad;
    let span = (6.0 / dt) as usize;
    for _ in 0..span {
        let o = sim.step();
        let p = *sim.plant();
        let f = p.fin_crank_rate_rad_s / TAU;
        let b = ((p.fin_crank_rad.rem_euclid(TAU) / TAU * BINS as f64) as usize).min(BINS - 1);
        rate[b] += f;
        duty[b] += o.fin_duty;
        n[b] += 1;
        max_hz = max_hz.max(f);
        sum_hz += f;
        if b < BINS / 4 {
            stroke_sq += f * f;
            stroke_n += 1;
        }
    }
    println!("crank at {hz} Hz, {bl_s} BL/s (lockstep, 100 Hz samples over 6 s)");
    println!("bin deg | mean Hz | mean duty | samples");
    for b in 0..BINS {
        let k = n[b].max(1) as f64;
        println!(
            "{:>5.1} | {:.2} | {:.2} | {}",
            (b as f64 + 0.5) * 360.0 / BINS as f64,
            rate[b] / k,
            duty[b] / k,
            n[b]
        );
    }
    let stroke_rms = (stroke_sq / stroke_n.max(1) as f64).sqrt();
    println!(
        "mean {:.3} Hz, max {:.3} Hz, power-stroke RMS {:.3} Hz (moment share {:.2}), yaw rate {:.4} rad/s",
        sum_hz / span as f64,
        max_hz,
        stroke_rms,
        (stroke_rms / hz).powi(2),
        (sim.plant().heading_rad - h0) / (span as f64 * dt)
    );
    Ok(())
}
