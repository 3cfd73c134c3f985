//! The shipped heading hold, traced: the true heading and the core's estimate, both averaged
//! over one tail beat, against the setpoint; plus the estimate's lag behind the truth and the
//! tail ripple left in the yaw-rate estimate (against the beat-averaged true rate, while the
//! fins are parked).
//! `HOLD_BL_S=0.25 HOLD_SEED=1 HOLD_PRINT_S=0.5 cargo run -p scomber-plant --example hold_trace`
//! (`HOLD_PRINT_S=0`: the summary only).
//!
//! The lag is the time shift `d` that best lines the estimate up with the truth
//! (`est(t) ~ true(t - d)`, least squares over shifts 0-3 s in control periods), both
//! beat-averaged with the same centred window so the average itself shifts neither.
mod common;

use scomber_daemon::mission_file::Mission;
use scomber_daemon::ngc::table::wrap_pi;
use scomber_plant::studies::mission_run::run_mission;
use scomber_plant::studies::trace::{beat_average, beat_window};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let env = common::env_f64;
    let (bl_s, seed, every_s) = (
        env("HOLD_BL_S", 0.25)?,
        env("HOLD_SEED", 1.0)? as u64,
        env("HOLD_PRINT_S", 0.5)?,
    );
    let setup = common::shipped_setup()?;
    let text = std::fs::read_to_string("configs/missions/hold.toml")?;
    let text = text.replace("speed_bl_s = 0.25", &format!("speed_bl_s = {bl_s}"));
    let mission = Mission::parse(&text, "hold")?;
    let (report, trace) = run_mission(&setup, &mission, seed, |_| {})?;
    let s = &trace.samples;
    let est: Vec<f64> = s.iter().map(|x| x.heading_estimate_rad).collect();
    let dt = s.get(1).map_or(0.01, |b| b.time_s - s[0].time_s);
    let tail_hz = s.iter().map(|x| x.true_tail_hz).sum::<f64>() / s.len().max(1) as f64;
    let w = beat_window(tail_hz, dt);
    let unwrap = |v: &[f64]| {
        let mut out = Vec::with_capacity(v.len());
        let mut prev = v.first().copied().unwrap_or(0.0);
        let mut acc = prev;
        for &x in v {
            acc += wrap_pi(x - prev);
            prev = x;
            out.push(acc);
        }
        out
    };
    let truth = beat_average(
        &unwrap(&s.iter().map(|x| x.heading_rad).collect::<Vec<_>>()),
        w,
    );
    let estimate = beat_average(&unwrap(&est), w);
    if every_s > 0.0 {
        let step = ((every_s / dt).round() as usize).max(1);
        for (k, x) in s.iter().enumerate().step_by(step) {
            println!(
                "t={:6.2} true={:6.2} est={:6.2} sp={:6.2} eng={} fin_hz={:5.2}",
                x.time_s,
                truth[k].to_degrees(),
                estimate[k].to_degrees(),
                x.heading_setpoint_rad.to_degrees(),
                u8::from(x.fin_engaged),
                x.fin_hz
            );
        }
    }
    let n = truth.len().min(estimate.len());
    let err = |d: usize| {
        let m = n.saturating_sub(d).max(1);
        let sq: f64 = (d..n).map(|k| (estimate[k] - truth[k - d]).powi(2)).sum();
        (sq / m as f64).sqrt().to_degrees()
    };
    // The yaw-rate estimate against the beat-averaged true rate, fins parked (a stroke's own
    // rate change is not a ripple remnant), in deg/s.
    let true_rate = beat_average(&s.iter().map(|x| x.yaw_rate_rad_s).collect::<Vec<_>>(), w);
    let (mut rate_sq, mut rate_n) = (0.0, 0usize);
    for (k, x) in s
        .iter()
        .enumerate()
        .skip(w)
        .take(s.len().saturating_sub(2 * w))
    {
        let parked_around = s[k.saturating_sub(w)..(k + w).min(s.len())]
            .iter()
            .all(|y| !y.fin_engaged && y.fin_hz.abs() < 0.05);
        if parked_around {
            rate_sq += (x.yaw_rate_estimate_rad_s - true_rate[k]).powi(2);
            rate_n += 1;
        }
    }
    let rate_rms = (rate_sq / rate_n.max(1) as f64).sqrt().to_degrees();
    let max_shift = (3.0 / dt) as usize;
    let (lag, lag_err) = (0..=max_shift)
        .map(|d| (d, err(d)))
        .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
    println!(
        "{bl_s} BL/s seed {seed}: heading RMS {:.2} deg, fins engaged {:.1} %, {} engagements; \
         estimate - truth (beat averaged) RMS {:.2} deg, best lag {:.2} s (RMS {:.2} deg there); \
         yaw-rate estimate - beat-averaged truth, fins parked: RMS {rate_rms:.2} deg/s over {:.0} s",
        report.heading_rmse_deg,
        100.0 * report.fin_duty,
        report.fin_engagements,
        err(0),
        lag as f64 * dt,
        lag_err,
        rate_n as f64 * dt
    );
    Ok(())
}
