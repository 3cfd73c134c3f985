//! The manoeuvring-map sweep (paper §3.2, Table 3): for each fin-motor frequency and swimming
//! speed, trim the tail to straight cruise at that speed, then hold that tail frequency while the
//! fin crank runs at the constant frequency, wait for a steady turn, and measure the turnabout
//! radius (BL) from the centre-of-mass path.
//!
//! Procedure (§3.2): "the tail undulation frequency was suitably set in order to obtain a steady
//! cruising condition with forward speed V", then "the angular velocity of the motor driving the
//! pectoral fin mechanism was varied". So V is the straight-cruise speed of the trimmed tail, and
//! the tail frequency is held in the turn; each cell reports the turn's own speed over V. The
//! speed-holding re-trim (the tail corrected window by window until the turn's mean CoM speed is
//! V) is an option, [`SweepSettings::hold_speed`], off by default.
//!
//! Measurement: every signal (heading, CoM x, y) is box-averaged over one tail period and then
//! one fin period, which removes both periodic wiggles exactly for any frequency ratio. The turn
//! is steady when, for `steady_windows` consecutive windows of `hold_window_s`, the mean CoM
//! speed and the mean yaw rate are each within `steady_tolerance` of the previous window's (and,
//! with `hold_speed`, the speed within `speed_tolerance` of V). The radius is then a
//! least-squares (Kåsa) circle fit to the smoothed CoM path over the fit window, reported with
//! the arc it covered and checked against the kinematic radius (mean path speed / mean yaw rate):
//! they must agree within `radius_agreement`, or the cell says why not. The fin and tail phases
//! drift relative to each other, which modulates the turn slowly; the fit window is therefore a
//! whole number of the slowest drift periods `1/|n f_fin − m f_tail|` (n, m ≤ 3) of at least
//! `fit_window_s`, capped at `max_fit_window_s`.
//!
//! A cell never aborts the sweep: a turn that does not settle within `max_time_s`, a path that
//! is not a circle, or a trim that fails is reported in that cell (radius absent, with the
//! reason).
//!
//! Note: with quadratic (Eq. 12) damping, quadratic fin forces and the tail trimmed so f ∝ U,
//! the equations are invariant under scaling time by the fin frequency and velocities with it,
//! so the radius depends (almost) only on V / f_fin: e.g. (1 Hz, 0.25 BL/s) ≈ (2 Hz, 0.5 BL/s).

use std::f64::consts::TAU;

use crate::physics::params::VehicleParams;
use crate::physics::vehicle::{FinDriveMode, PlantError, PlantInput, TailDriveMode, Vehicle};

/// The paper's grid (§3.2, Table 3): fin-motor frequencies (Hz).
pub const PAPER_MOTOR_HZ: [f64; 5] = [0.5, 1.0, 1.5, 2.0, 3.0];
/// The paper's grid: swimming speeds (BL/s).
pub const PAPER_SPEED_BL_S: [f64; 4] = [0.125, 0.25, 0.5, 1.0];

/// Settings of the turn measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepSettings {
    /// Re-trim the tail window by window to hold the turn's speed at V (off: the paper's
    /// procedure, the tail held at its straight-cruise trim).
    pub hold_speed: bool,
    /// Length of each settling window (s, rounded up to whole fin beats).
    pub hold_window_s: f64,
    /// Every window spans at least this many fin beats (the fit window twice as many).
    pub min_window_beats: u32,
    /// With `hold_speed`: steady only when the window's mean CoM speed is within this fraction
    /// of the cell's speed …
    pub speed_tolerance: f64,
    /// … and the mean speed and yaw rate within this fraction of the previous window's …
    pub steady_tolerance: f64,
    /// (a yaw-rate change below this, rad/s, also counts as steady: nearly straight turns are
    /// modulated by more than any fraction of their tiny rate) …
    pub steady_rate_abs_rad_s: f64,
    /// … for this many consecutive windows.
    pub steady_windows: u32,
    /// Give up after this much simulated time (s) without a steady turn.
    pub max_time_s: f64,
    /// After this long (s) unsettled, settling windows span whole fin/tail phase-drift periods …
    pub drift_windows_after_s: f64,
    /// … when one is at most this long (s).
    pub max_drift_window_s: f64,
    /// Minimum length of the circle-fit window (s); rounded up to whole phase-drift periods
    /// (see [`phase_drift_period_s`]) and whole fin beats.
    pub fit_window_s: f64,
    /// Longest fit window (s).
    pub max_fit_window_s: f64,
    /// Samples per beat of the faster of fin and tail.
    pub samples_per_beat: u32,
    /// The circle fit and the kinematic radius must agree within this fraction.
    pub radius_agreement: f64,
    /// Keep the CoM path for plotting.
    pub record_path: bool,
}

impl Default for SweepSettings {
    fn default() -> Self {
        SweepSettings {
            hold_speed: false,
            hold_window_s: 6.0,
            min_window_beats: 8,
            speed_tolerance: 0.02,
            steady_tolerance: 0.02,
            steady_rate_abs_rad_s: 5e-4,
            steady_windows: 2,
            max_time_s: 600.0,
            drift_windows_after_s: 120.0,
            max_drift_window_s: 40.0,
            fit_window_s: 30.0,
            max_fit_window_s: 100.0,
            samples_per_beat: 16,
            radius_agreement: 0.02,
            record_path: false,
        }
    }
}

/// One cell of the map.
#[derive(Debug, Clone, PartialEq)]
pub struct CellResult {
    /// Fin-motor (crank) frequency (Hz).
    pub motor_hz: f64,
    /// Trimmed straight-cruise speed V (BL/s).
    pub speed_bl_s: f64,
    /// Turnabout radius of the CoM path from the circle fit (BL); `None` when the cell did
    /// not settle or the path is not a circle (`note` says why).
    pub radius_bl: Option<f64>,
    /// Mean path speed over mean yaw rate in the fit window (BL), when the turn settled.
    pub kinematic_radius_bl: Option<f64>,
    /// Arc of the circle the fit window covered (rad).
    pub arc_rad: f64,
    /// Tail-beat frequency in the turn (Hz): the straight-cruise trim, or the speed hold's.
    pub tail_hz: f64,
    /// Mean yaw rate in the steady turn (rad/s).
    pub yaw_rate_rad_s: f64,
    /// Mean CoM speed along the turn (m/s).
    pub turn_speed_m_s: f64,
    /// Turn speed over V.
    pub turn_speed_ratio: f64,
    /// Simulated time of the cell (s).
    pub simulated_s: f64,
    /// Why the radius is absent, or why the fit and kinematic radii disagree; empty if fine.
    pub note: String,
    /// CoM path (world, m) if recorded: from the start of the turn to the end of the fit.
    pub path_m: Vec<[f64; 2]>,
}

impl CellResult {
    fn failed(motor_hz: f64, speed_bl_s: f64, note: String) -> Self {
        CellResult {
            motor_hz,
            speed_bl_s,
            radius_bl: None,
            kinematic_radius_bl: None,
            arc_rad: 0.0,
            tail_hz: f64::NAN,
            yaw_rate_rad_s: f64::NAN,
            turn_speed_m_s: f64::NAN,
            turn_speed_ratio: f64::NAN,
            simulated_s: 0.0,
            note,
            path_m: Vec::new(),
        }
    }
}

/// Why a sweep failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    #[error(transparent)]
    Plant(#[from] PlantError),
    #[error("invalid grid value {value} for {what}: allowed {allowed}")]
    BadGrid {
        what: &'static str,
        value: f64,
        allowed: &'static str,
    },
}

/// Check a grid list: finite, positive, bounded.
pub fn validate_grid(motor_hz: &[f64], speed_bl_s: &[f64]) -> Result<(), SweepError> {
    for &m in motor_hz {
        if !(m.is_finite() && m > 0.0 && m <= 10.0) {
            return Err(SweepError::BadGrid {
                what: "motor frequency (Hz)",
                value: m,
                allowed: "(0, 10]",
            });
        }
    }
    for &s in speed_bl_s {
        if !(s.is_finite() && s > 0.0 && s <= 3.0) {
            return Err(SweepError::BadGrid {
                what: "speed (BL/s)",
                value: s,
                allowed: "(0, 3]",
            });
        }
    }
    Ok(())
}

/// Simulate one cell: straight trim, fins on, settle, circle fit. Only a bad grid value is
/// an error; a failed trim or an unsettled turn is reported in the cell.
pub fn run_cell(
    params: &VehicleParams,
    motor_hz: f64,
    speed_bl_s: f64,
    settings: &SweepSettings,
) -> Result<CellResult, SweepError> {
    validate_grid(&[motor_hz], &[speed_bl_s])?;
    Ok(match trimmed_vehicle(params, speed_bl_s) {
        Ok((v, tail_hz)) => run_trimmed_cell(v, tail_hz, motor_hz, speed_bl_s, settings),
        Err(e) => CellResult::failed(motor_hz, speed_bl_s, format!("trim failed: {e}")),
    })
}

/// A vehicle in steady straight cruise at `speed_bl_s` (tail at constant frequency, fins
/// parked), and its trimmed tail frequency (Hz). Shared by all cells of one speed.
pub fn trimmed_vehicle(
    params: &VehicleParams,
    speed_bl_s: f64,
) -> Result<(Vehicle, f64), SweepError> {
    let mut v = Vehicle::new(params)?;
    v.set_fin_mode(FinDriveMode::ConstantCrankRate {
        crank_rate_rad_s: 0.0,
    });
    v.set_tail_mode(TailDriveMode::ConstantFrequency { tail_hz: 1.0 });
    let tail_hz = v.trim_cruise(speed_bl_s * v.body_length_m())?;
    Ok((v, tail_hz))
}

/// Run one cell from a vehicle trimmed by [`trimmed_vehicle`] at `speed_bl_s`.
pub fn run_trimmed_cell(
    mut v: Vehicle,
    trimmed_tail_hz: f64,
    motor_hz: f64,
    speed_bl_s: f64,
    settings: &SweepSettings,
) -> CellResult {
    let bl = v.body_length_m();
    let speed_m_s = speed_bl_s * bl;
    let mut tail_hz = trimmed_tail_hz;
    v.set_fin_mode(FinDriveMode::ConstantCrankRate {
        crank_rate_rad_s: TAU * motor_hz,
    });
    let t_start = v.state().time_s;
    let mut path = Vec::new();
    let hold_beats = (settings.hold_window_s * motor_hz)
        .ceil()
        .max(f64::from(settings.min_window_beats)) as u32;
    let mut prev: Option<(f64, f64)> = None;
    let mut calm = 0;
    loop {
        // A turn that has not settled after `drift_windows_after_s` is usually modulated by the
        // fin/tail phase drift: from then on each window spans whole drift periods (if they
        // are short enough), over which the modulation averages out.
        let beats = if v.state().time_s - t_start > settings.drift_windows_after_s {
            let drift_s = phase_drift_period_s(motor_hz, tail_hz);
            if drift_s <= settings.max_drift_window_s {
                ((settings.hold_window_s / drift_s).ceil().max(1.0) * drift_s * motor_hz).ceil()
                    as u32
            } else {
                hold_beats
            }
            .max(hold_beats)
        } else {
            hold_beats
        };
        let w = measure_window(&mut v, motor_hz, tail_hz, beats, settings, &mut path);
        let last = (w.yaw_rate_rad_s, w.speed_m_s);
        let speed_err = w.speed_m_s / speed_m_s - 1.0;
        let close = |a: f64, b: f64| (a - b).abs() <= settings.steady_tolerance * b.abs();
        let rate_close =
            |a: f64, b: f64| close(a, b) || (a - b).abs() <= settings.steady_rate_abs_rad_s;
        let steady =
            prev.is_some_and(|(r, u)| rate_close(w.yaw_rate_rad_s, r) && close(w.speed_m_s, u));
        let on_speed = !settings.hold_speed || speed_err.abs() < settings.speed_tolerance;
        prev = Some((w.yaw_rate_rad_s, w.speed_m_s));
        calm = if steady && on_speed { calm + 1 } else { 0 };
        if calm >= settings.steady_windows {
            break;
        }
        if settings.hold_speed
            && speed_err.abs() > 0.2 * settings.speed_tolerance
            && w.speed_m_s > 0.0
        {
            // Thrust ∝ f², drag ∝ U²: f ∝ U at the balance; half-gain against the slow
            // fin/tail phase modulation.
            tail_hz *= (speed_m_s / w.speed_m_s).clamp(0.5, 2.0).sqrt();
            v.set_tail_mode(TailDriveMode::ConstantFrequency { tail_hz });
        }
        if !(w.speed_m_s.is_finite() && w.yaw_rate_rad_s.is_finite()) {
            return CellResult {
                tail_hz,
                simulated_s: v.state().time_s - t_start,
                path_m: path,
                ..CellResult::failed(motor_hz, speed_bl_s, "non-finite state".to_string())
            };
        }
        if v.state().time_s - t_start > settings.max_time_s {
            return CellResult {
                tail_hz,
                yaw_rate_rad_s: last.0,
                turn_speed_m_s: last.1,
                turn_speed_ratio: last.1 / speed_m_s,
                simulated_s: v.state().time_s - t_start,
                path_m: path,
                ..CellResult::failed(
                    motor_hz,
                    speed_bl_s,
                    format!(
                        "no steady turn within {} s (last window: yaw rate {:.4} rad/s, speed {:.4} m/s)",
                        settings.max_time_s, last.0, last.1
                    ),
                )
            };
        }
    }
    let fit_s = fit_window_s(motor_hz, tail_hz, settings);
    let fit_beats = (fit_s * motor_hz)
        .ceil()
        .max(2.0 * f64::from(settings.min_window_beats)) as u32;
    let w = measure_window(&mut v, motor_hz, tail_hz, fit_beats, settings, &mut path);
    let kinematic_bl = w.speed_m_s / w.yaw_rate_rad_s.abs() / bl;
    let arc_rad = w.heading_change_rad.abs();
    let base = CellResult {
        motor_hz,
        speed_bl_s,
        radius_bl: None,
        kinematic_radius_bl: Some(kinematic_bl),
        arc_rad,
        tail_hz,
        yaw_rate_rad_s: w.yaw_rate_rad_s,
        turn_speed_m_s: w.speed_m_s,
        turn_speed_ratio: w.speed_m_s / speed_m_s,
        simulated_s: v.state().time_s - t_start,
        note: String::new(),
        path_m: path,
    };
    match circle_fit(&w.smoothed_com_m) {
        None => CellResult {
            note: "the CoM path is not a circle (no turn)".to_string(),
            ..base
        },
        Some((_, _, r_m)) => {
            let fit_bl = r_m / bl;
            let disagreement = fit_bl / kinematic_bl - 1.0;
            let note = if disagreement.abs() <= settings.radius_agreement {
                String::new()
            } else {
                format!(
                    "circle fit {fit_bl:.3} BL and kinematic radius {kinematic_bl:.3} BL differ by {:.1}% over a {:.0} deg arc: the path is not a steady circle there",
                    100.0 * disagreement,
                    arc_rad.to_degrees()
                )
            };
            CellResult {
                radius_bl: Some(fit_bl),
                note,
                ..base
            }
        }
    }
}

/// Slowest beat period (s) between low harmonics of the fin and tail frequencies,
/// `1 / min |n f_fin − m f_tail|` over n, m ∈ 1..=3 (the relative-phase drift that modulates
/// the turn), or infinity when they are locked.
pub fn phase_drift_period_s(motor_hz: f64, tail_hz: f64) -> f64 {
    let mut slowest = 0.0f64;
    for n in 1..=3 {
        for m in 1..=3 {
            let d = (f64::from(n) * motor_hz - f64::from(m) * tail_hz).abs();
            slowest = slowest.max(if d > 0.0 { 1.0 / d } else { f64::INFINITY });
        }
    }
    slowest
}

/// Fit window (s): a whole number of phase-drift periods of at least `fit_window_s`, when that
/// period is at most `max_fit_window_s`; otherwise `max_fit_window_s` (the phases are then nearly
/// locked over the window and the turn is effectively steady at that phase).
fn fit_window_s(motor_hz: f64, tail_hz: f64, settings: &SweepSettings) -> f64 {
    let drift_s = phase_drift_period_s(motor_hz, tail_hz);
    if drift_s <= settings.max_fit_window_s {
        (settings.fit_window_s / drift_s).ceil().max(1.0) * drift_s
    } else {
        settings.max_fit_window_s
    }
}

/// What one measurement window saw.
struct Window {
    /// Change of the doubly smoothed heading over the window (rad).
    heading_change_rad: f64,
    /// Mean yaw rate (rad/s) from the doubly smoothed heading.
    yaw_rate_rad_s: f64,
    /// Mean CoM speed (m/s) along the doubly smoothed path.
    speed_m_s: f64,
    /// Doubly smoothed CoM path (m), one point per sample after the smoothing lead-in.
    smoothed_com_m: Vec<[f64; 2]>,
}

/// Run `beats` fin beats at constant drive and measure. Samples are uniform and divide the fin
/// beat; every signal is box-averaged over one tail period and then one fin period, which
/// removes both periodic wiggles exactly whatever the frequency ratio. The first
/// (tail + fin period) of the window is the averages' lead-in.
fn measure_window(
    v: &mut Vehicle,
    motor_hz: f64,
    tail_hz: f64,
    beats: u32,
    settings: &SweepSettings,
    path: &mut Vec<[f64; 2]>,
) -> Window {
    let fin_period_s = 1.0 / motor_hz;
    let tail_period_s = 1.0 / tail_hz;
    let lead_s = fin_period_s + tail_period_s;
    let lead_beats = (lead_s * motor_hz).ceil() as u32;
    let samples = f64::from(settings.samples_per_beat.max(4));
    let per_beat = (samples * fin_period_s / fin_period_s.min(tail_period_s)).ceil() as u32;
    let dt_s = fin_period_s / f64::from(per_beat);
    let input = PlantInput::default();
    let st = *v.state();
    let mut heading = Averager::new(dt_s, st.heading_rad);
    let mut com_x = Averager::new(dt_s, st.com_x_m);
    let mut com_y = Averager::new(dt_s, st.com_y_m);
    for _ in 0..(beats + lead_beats) * per_beat {
        v.step(&input, dt_s);
        let st = v.state();
        heading.push(st.heading_rad);
        com_x.push(st.com_x_m);
        com_y.push(st.com_y_m);
        if settings.record_path {
            path.push([st.com_x_m, st.com_y_m]);
        }
    }
    let t1 = heading.elapsed_s();
    let n0 = (lead_beats * per_beat) as usize;
    let n1 = ((beats + lead_beats) * per_beat) as usize;
    let smoothed_com_m: Vec<[f64; 2]> = (n0..=n1)
        .map(|k| {
            let t = k as f64 * dt_s;
            [
                com_x.double_mean(t, tail_period_s, fin_period_s),
                com_y.double_mean(t, tail_period_s, fin_period_s),
            ]
        })
        .collect();
    let t0 = n0 as f64 * dt_s;
    let heading_change_rad = heading.double_mean(t1, tail_period_s, fin_period_s)
        - heading.double_mean(t0, tail_period_s, fin_period_s);
    let yaw_rate_rad_s = heading_change_rad / (t1 - t0);
    let length_m: f64 = smoothed_com_m
        .windows(2)
        .map(|p| (p[1][0] - p[0][0]).hypot(p[1][1] - p[0][1]))
        .sum();
    Window {
        heading_change_rad,
        yaw_rate_rad_s,
        speed_m_s: length_m / (t1 - t0),
        smoothed_com_m,
    }
}

/// Uniformly sampled signal with running integrals, for exact moving averages over windows
/// that are not multiples of the sample interval (linear interpolation of the integrals).
struct Averager {
    dt_s: f64,
    last: f64,
    /// I_k = ∫ x dt up to sample k (trapezoid).
    integral: Vec<f64>,
    /// J_k = ∫ I dt up to sample k (trapezoid).
    integral2: Vec<f64>,
}

impl Averager {
    fn new(dt_s: f64, x0: f64) -> Self {
        Averager {
            dt_s,
            last: x0,
            integral: vec![0.0],
            integral2: vec![0.0],
        }
    }

    fn push(&mut self, x: f64) {
        let i_prev = *self.integral.last().unwrap_or(&0.0);
        let i = i_prev + 0.5 * self.dt_s * (self.last + x);
        let j_prev = *self.integral2.last().unwrap_or(&0.0);
        self.integral.push(i);
        self.integral2.push(j_prev + 0.5 * self.dt_s * (i_prev + i));
        self.last = x;
    }

    fn elapsed_s(&self) -> f64 {
        (self.integral.len() - 1) as f64 * self.dt_s
    }

    fn interp(series: &[f64], dt_s: f64, t: f64) -> f64 {
        let x = (t / dt_s).clamp(0.0, (series.len() - 1) as f64);
        let k = (x.floor() as usize).min(series.len().saturating_sub(2));
        let frac = x - k as f64;
        series[k] + frac * (series[k + 1] - series[k])
    }

    /// Mean over [t − w2, t] of the mean over windows of length w1.
    fn double_mean(&self, t: f64, w1: f64, w2: f64) -> f64 {
        let j = |tt: f64| Self::interp(&self.integral2, self.dt_s, tt);
        (j(t) - j(t - w2) - j(t - w1) + j(t - w1 - w2)) / (w1 * w2)
    }
}

/// Run every (motor_hz × speed_bl_s) cell, motor-major order, on `threads` threads (≥ 1).
/// Only a bad grid is an error: every cell is reported, settled or not.
pub fn run_sweep(
    params: &VehicleParams,
    motor_hz: &[f64],
    speed_bl_s: &[f64],
    settings: &SweepSettings,
    threads: usize,
) -> Result<Vec<CellResult>, SweepError> {
    run_sweep_observed(params, motor_hz, speed_bl_s, settings, threads, &|| {})
}

/// [`run_sweep`], calling `cell_done` (from any worker thread) as each cell finishes.
pub fn run_sweep_observed(
    params: &VehicleParams,
    motor_hz: &[f64],
    speed_bl_s: &[f64],
    settings: &SweepSettings,
    threads: usize,
    cell_done: &(dyn Fn() + Sync),
) -> Result<Vec<CellResult>, SweepError> {
    validate_grid(motor_hz, speed_bl_s)?;
    // One straight-cruise trim per speed, shared by every motor frequency.
    let trims: Vec<Result<(Vehicle, f64), String>> = speed_bl_s
        .iter()
        .map(|&s| trimmed_vehicle(params, s).map_err(|e| e.to_string()))
        .collect();
    let cells: Vec<(f64, usize)> = motor_hz
        .iter()
        .flat_map(|&m| (0..speed_bl_s.len()).map(move |k| (m, k)))
        .collect();
    let run = |&(m, k): &(f64, usize)| {
        let result = match &trims[k] {
            Ok((v, tail_hz)) => run_trimmed_cell(v.clone(), *tail_hz, m, speed_bl_s[k], settings),
            Err(e) => CellResult::failed(m, speed_bl_s[k], format!("trim failed: {e}")),
        };
        cell_done();
        result
    };
    let threads = threads.clamp(1, cells.len().max(1));
    if threads == 1 {
        return Ok(cells.iter().map(run).collect());
    }
    // Dynamic scheduling: cells differ in length by 10x, so workers take the next cell from a
    // shared counter and send (index, result) back.
    let next = std::sync::atomic::AtomicUsize::new(0);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::scope(|scope| {
        for _ in 0..threads {
            let (cells, run, next, tx) = (&cells, &run, &next, tx.clone());
            scope.spawn(move || {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(cell) = cells.get(i) else { break };
                    if tx.send((i, run(cell))).is_err() {
                        break;
                    }
                }
            });
        }
    });
    drop(tx);
    let mut out: Vec<Option<CellResult>> = vec![None; cells.len()];
    for (i, r) in rx {
        out[i] = Some(r);
    }
    Ok(out
        .into_iter()
        .zip(&cells)
        .map(|(r, &(m, k))| {
            r.unwrap_or_else(|| {
                CellResult::failed(m, speed_bl_s[k], "worker thread lost".to_string())
            })
        })
        .collect())
}

/// Least-squares (Kåsa) circle through points: (centre x, centre y, radius), in the points'
/// units. `None` for fewer than 3 points or (nearly) collinear points.
pub fn circle_fit(points: &[[f64; 2]]) -> Option<(f64, f64, f64)> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p[0] / n, a.1 + p[1] / n));
    // Solve for (a, b, c) in x² + y² = a x + b y + c with centred coordinates.
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    let mut rhs = nalgebra::Vector3::<f64>::zeros();
    for p in points {
        let (x, y) = (p[0] - mx, p[1] - my);
        let row = nalgebra::Vector3::new(x, y, 1.0);
        m += row * row.transpose();
        rhs += row * (x * x + y * y);
    }
    let sol = m.lu().solve(&rhs)?;
    let (cx, cy) = (sol[0] / 2.0, sol[1] / 2.0);
    let r2 = sol[2] + cx * cx + cy * cy;
    if !(r2.is_finite() && r2 > 0.0) {
        return None;
    }
    Some((cx + mx, cy + my, r2.sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_fit_recovers_a_noisy_arc() {
        let pts: Vec<[f64; 2]> = (0..200)
            .map(|i| {
                let a = 0.8 * i as f64 / 200.0;
                let wiggle = 0.01 * (37.0 * a).sin();
                [
                    1.0 + (2.5 + wiggle) * a.cos(),
                    -2.0 + (2.5 + wiggle) * a.sin(),
                ]
            })
            .collect();
        let (cx, cy, r) = circle_fit(&pts).expect("fit");
        assert!(
            (cx - 1.0).abs() < 0.02 && (cy + 2.0).abs() < 0.02,
            "{cx} {cy}"
        );
        assert!((r - 2.5).abs() < 0.01, "{r}");
    }

    #[test]
    fn circle_fit_rejects_degenerate_input() {
        assert!(circle_fit(&[[0.0, 0.0], [1.0, 1.0]]).is_none());
    }

    #[test]
    fn bad_grid_values_are_rejected() {
        assert!(validate_grid(&[0.0], &[0.25]).is_err());
        assert!(validate_grid(&[1.0], &[f64::NAN]).is_err());
        assert!(validate_grid(&[1.0], &[0.25]).is_ok());
    }
}
