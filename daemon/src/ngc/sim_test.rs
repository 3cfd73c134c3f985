//! A deliberately simple plant for closed-loop tests of the core (not the physics plant).
//!
//! - Yaw: `I r' = M_fin - d r|r| - c V r` (paper eq. 12 yaw row: quadratic damping `N_r|r|`,
//!   plus a speed-proportional term standing in for the body's lift in a turn, which makes the
//!   turnabout radius grow with speed). `psi' = r`.
//! - Fin moment: `k f|f|` (moment ~ motor frequency squared, sign = direction), applied only
//!   during the power stroke (the first quarter of each crank revolution, paper §2.2) at 4x the
//!   mean, when `pulsed`; otherwise its mean continuously.
//! - Motors: first order, `tau w' = K duty - w` (w = crank frequency, Hz); encoders count
//!   `counts_per_rev * gear_ratio` per crank revolution, wrapping at the counter modulus.
//! - Tail: cruise speed `V -> v_per_hz * f_tail` through a first-order surge lag; the body
//!   yaw-oscillates at the tail-beat frequency with amplitude `ripple_deg` (seen by the IMU in
//!   heading and yaw rate; zero-mean, so the "mean" heading is the state `psi`).
//!
//! Defaults are set near the paper's calibration cell (turnabout radius 3.15 BL at 1 Hz and
//! 0.25 BL/s) with a plausible inertia (Table 2 cylinder, R = 0.05 m, L = 0.8 m) and are
//! deliberately *not* equal to the controller's manoeuvring map.

use super::core::CoreInput;
use super::encoder::EncoderReading;
use super::navigation::ImuMeasurement;
use super::table::wrap_pi;
use std::f64::consts::TAU;

/// Parameters of the test plant.
#[derive(Debug, Clone, PartialEq)]
pub struct SimPlantParams {
    /// Yaw inertia including added inertia, kg m^2.
    pub inertia_kg_m2: f64,
    /// Mean fin moment per Hz^2, N m / Hz^2.
    pub fin_moment_n_m_per_hz2: f64,
    /// Quadratic yaw damping, N m s^2.
    pub yaw_damping_n_m_s2: f64,
    /// Speed-proportional yaw damping, N m s / (m/s * rad/s)... i.e. N s.
    pub yaw_speed_damping_n_s: f64,
    /// Fin moment only during the power stroke.
    pub pulsed: bool,
    pub fin_motor_tau_s: f64,
    /// Crank Hz at duty 1.
    pub fin_motor_hz_per_duty: f64,
    pub tail_motor_tau_s: f64,
    pub tail_motor_hz_per_duty: f64,
    pub fin_counts_per_crank: f64,
    pub tail_counts_per_crank: f64,
    /// Counter modulus (0: none).
    pub counter_modulus: i64,
    /// Cruise speed per tail Hz, m/s/Hz.
    pub v_per_hz: f64,
    pub surge_tau_s: f64,
    /// Body yaw ripple amplitude at the tail-beat frequency, deg.
    pub ripple_deg: f64,
    /// Constant yaw disturbance moment, N m.
    pub disturbance_n_m: f64,
    /// IMU heading noise, deg (1 sigma, Gaussian, seeded).
    pub heading_noise_deg: f64,
    /// IMU gyro noise, deg/s (1 sigma).
    pub gyro_noise_deg_s: f64,
    /// IMU gyro bias, deg/s.
    pub gyro_bias_deg_s: f64,
    /// Noise seed.
    pub seed: u64,
}

impl Default for SimPlantParams {
    fn default() -> Self {
        SimPlantParams {
            inertia_kg_m2: 0.5,
            fin_moment_n_m_per_hz2: 0.024,
            yaw_damping_n_m_s2: 2.56,
            yaw_speed_damping_n_s: 0.5,
            pulsed: true,
            fin_motor_tau_s: 0.08,
            fin_motor_hz_per_duty: 4.2,
            tail_motor_tau_s: 0.15,
            tail_motor_hz_per_duty: 5.3,
            fin_counts_per_crank: 64.0 * 30.0,
            tail_counts_per_crank: 64.0 * 20.0,
            counter_modulus: 1 << 32,
            v_per_hz: 0.21,
            surge_tau_s: 2.0,
            ripple_deg: 3.0,
            disturbance_n_m: 0.0,
            heading_noise_deg: 0.0,
            gyro_noise_deg_s: 0.0,
            gyro_bias_deg_s: 0.0,
            seed: 1,
        }
    }
}

/// State of the test plant.
#[derive(Debug, Clone)]
pub struct SimPlant {
    pub p: SimPlantParams,
    pub t_s: f64,
    /// Mean (ripple-free) heading, rad, unwrapped.
    pub psi_rad: f64,
    pub r_rad_s: f64,
    pub fin_hz: f64,
    /// Fin crank position, revolutions (unwrapped).
    pub fin_rev: f64,
    pub tail_hz: f64,
    pub tail_rev: f64,
    pub speed_m_s: f64,
    pub x_m: f64,
    pub y_m: f64,
    /// Fault injection: the fin encoder count stops changing.
    pub fin_encoder_frozen: bool,
    /// Fault injection: no new IMU samples (the last one keeps its old stamp).
    pub imu_dropout: bool,
    frozen_fin_count: i64,
    last_imu: Option<ImuMeasurement>,
    /// Fin crank starting phase, revolutions.
    pub fin_start_rev: f64,
    rng: u64,
}

impl SimPlant {
    pub fn new(p: SimPlantParams, heading_rad: f64) -> SimPlant {
        SimPlant {
            p,
            t_s: 0.0,
            psi_rad: heading_rad,
            r_rad_s: 0.0,
            fin_hz: 0.0,
            fin_rev: 0.0,
            tail_hz: 0.0,
            tail_rev: 0.0,
            speed_m_s: 0.0,
            x_m: 0.0,
            y_m: 0.0,
            fin_encoder_frozen: false,
            imu_dropout: false,
            frozen_fin_count: 0,
            last_imu: None,
            fin_start_rev: 0.0,
            rng: p_seed(0),
        }
        .seeded()
    }

    fn seeded(mut self) -> SimPlant {
        self.rng = p_seed(self.p.seed);
        self
    }

    /// Standard normal sample (xorshift64* + Box-Muller), deterministic per seed.
    fn gauss(&mut self) -> f64 {
        let mut next = || {
            self.rng ^= self.rng >> 12;
            self.rng ^= self.rng << 25;
            self.rng ^= self.rng >> 27;
            let v = self.rng.wrapping_mul(0x2545_f491_4f6c_dd1d);
            ((v >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (u1, u2) = (next(), next());
        (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
    }

    /// Fin moment at the current crank state, N m.
    pub fn fin_moment_n_m(&self) -> f64 {
        let f = self.fin_hz;
        let mean = self.p.fin_moment_n_m_per_hz2 * f * f.abs();
        if !self.p.pulsed {
            return mean;
        }
        let phase = self.fin_rev.rem_euclid(1.0);
        if phase < 0.25 { 4.0 * mean } else { 0.0 }
    }

    /// Advance by `dt_s` with these duties (clamped to [-1, 1]).
    pub fn step(&mut self, fin_duty: f64, tail_duty: f64, dt_s: f64) {
        let p = &self.p;
        let fd = fin_duty.clamp(-1.0, 1.0);
        let td = tail_duty.clamp(-1.0, 1.0);
        self.fin_hz += dt_s / p.fin_motor_tau_s * (p.fin_motor_hz_per_duty * fd - self.fin_hz);
        self.tail_hz += dt_s / p.tail_motor_tau_s * (p.tail_motor_hz_per_duty * td - self.tail_hz);
        self.fin_rev += self.fin_hz * dt_s;
        self.tail_rev += self.tail_hz * dt_s;
        let v_target = p.v_per_hz * self.tail_hz.abs();
        self.speed_m_s += dt_s / p.surge_tau_s * (v_target - self.speed_m_s);
        let m = self.fin_moment_n_m() + self.p.disturbance_n_m;
        let p = &self.p;
        let r = self.r_rad_s;
        let rdot =
            (m - p.yaw_damping_n_m_s2 * r * r.abs() - p.yaw_speed_damping_n_s * self.speed_m_s * r)
                / p.inertia_kg_m2;
        self.r_rad_s += rdot * dt_s;
        self.psi_rad += self.r_rad_s * dt_s;
        self.x_m += self.speed_m_s * self.psi_rad.cos() * dt_s;
        self.y_m += self.speed_m_s * self.psi_rad.sin() * dt_s;
        self.t_s += dt_s;
    }

    fn counts(&self, rev: f64, per_crank: f64) -> i64 {
        let c = (rev * per_crank).floor() as i64;
        if self.p.counter_modulus > 0 {
            c.rem_euclid(self.p.counter_modulus)
        } else {
            c
        }
    }

    /// Measurements as the core sees them now.
    pub fn input(&mut self) -> CoreInput {
        let amp = self.p.ripple_deg.to_radians() * (self.tail_hz.abs() / 0.5).min(1.0);
        let ph = TAU * self.tail_rev;
        let nh = self.p.heading_noise_deg.to_radians() * self.gauss();
        let ng = self.p.gyro_noise_deg_s.to_radians() * self.gauss()
            + self.p.gyro_bias_deg_s.to_radians();
        let fresh = ImuMeasurement {
            stamp_s: self.t_s,
            heading_rad: wrap_pi(self.psi_rad + amp * ph.sin() + nh),
            yaw_rate_rad_s: self.r_rad_s + amp * TAU * self.tail_hz * ph.cos() + ng,
            valid: true,
        };
        if !self.imu_dropout || self.last_imu.is_none() {
            self.last_imu = Some(fresh);
        }
        let fin_count = if self.fin_encoder_frozen {
            self.frozen_fin_count
        } else {
            let c = self.counts(
                self.fin_rev + self.fin_start_rev,
                self.p.fin_counts_per_crank,
            );
            self.frozen_fin_count = c;
            c
        };
        CoreInput {
            now_s: self.t_s,
            imu: self.last_imu,
            fin_encoder: EncoderReading::Count(fin_count),
            tail_encoder: EncoderReading::Count(
                self.counts(self.tail_rev, self.p.tail_counts_per_crank),
            ),
            link_up: true,
            battery_v: Some(12.0),
            driver_temperature_c: Some(30.0),
        }
    }

    /// Fastest time to turn by `delta_rad` from rest (at speed set by a steady `tail_duty`):
    /// full frequency `max_hz` toward the target, then full reverse at the best switching
    /// time, found by bisection so the yaw rate reaches zero on the target. The motor lag
    /// is included; the crank runs at the ideal duty `max_hz / K`.
    pub fn min_turn_time_s(&self, delta_rad: f64, max_hz: f64, dt_s: f64) -> f64 {
        let sgn = delta_rad.signum();
        let target = delta_rad.abs();
        let duty = (max_hz / self.p.fin_motor_hz_per_duty).min(1.0);
        // Returns (angle turned when the rate returns to zero, time).
        let sim = |t_switch: f64| -> (f64, f64) {
            let mut pl = self.clone();
            let psi0 = pl.psi_rad;
            let tail_duty = pl.tail_hz / pl.p.tail_motor_hz_per_duty;
            let mut t = 0.0;
            let mut turned_pos = false;
            while t < 600.0 {
                let d = if t < t_switch { duty } else { -duty };
                pl.step(sgn * d, tail_duty, dt_s);
                t += dt_s;
                let r = sgn * pl.r_rad_s;
                if r > 1e-4 {
                    turned_pos = true;
                }
                if t >= t_switch && turned_pos && r <= 0.0 {
                    break;
                }
            }
            (sgn * (pl.psi_rad - psi0), t)
        };
        let (mut lo, mut hi) = (0.0, 600.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if sim(mid).0 < target {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo < dt_s {
                break;
            }
        }
        sim(hi).1
    }
}

fn p_seed(seed: u64) -> u64 {
    // SplitMix64 of the seed: never zero for xorshift.
    let mut z = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    (z ^ (z >> 31)) | 1
}

/// The core and the test plant stepped in lockstep at a fixed `dt`.
#[derive(Debug, Clone)]
pub struct Harness {
    pub core: super::core::Core,
    pub plant: SimPlant,
    pub dt_s: f64,
    pub last: super::core::CoreOutput,
}

impl Harness {
    pub fn new(core: super::core::Core, plant: SimPlant, dt_s: f64) -> Harness {
        Harness {
            core,
            plant,
            dt_s,
            last: super::core::CoreOutput::default(),
        }
    }

    /// One lockstep step: measure, step the core, apply its duties to the plant.
    pub fn step(&mut self) -> super::core::CoreOutput {
        let input = self.plant.input();
        self.last = self.core.step(&input, self.dt_s);
        self.plant
            .step(self.last.fin_duty, self.last.tail_duty, self.dt_s);
        self.last
    }

    /// Step for `secs` of simulated time, calling `f` after each step.
    pub fn run_for(&mut self, secs: f64, mut f: impl FnMut(&SimPlant, &super::core::CoreOutput)) {
        let n = (secs / self.dt_s).round() as usize;
        for _ in 0..n {
            let out = self.step();
            f(&self.plant, &out);
        }
    }
}

/// The controller configuration for this test plant: `base` (e.g. configs/ngc.toml, whose maps
/// and tuning are calibrated on the full physics plant) with the maps and tuning the core's
/// closed-loop tests were tuned with against [`SimPlantParams::default`] (turn rate ~0.24 rad/s
/// at 3 Hz, 0.2 m/s per tail Hz, a 20:1 tail gearbox). The manoeuvring map stays deliberately
/// a little off this plant (the map is an estimate on the vehicle too).
pub fn test_plant_config(base: &super::config::NgcConfig) -> super::config::NgcConfig {
    let mut c = base.clone();
    c.navigation.cruise_map.tail_hz = vec![0.0, 0.5, 1.0, 2.0, 3.0, 4.0];
    c.navigation.cruise_map.speed_m_s = vec![0.0, 0.1, 0.2, 0.4, 0.6, 0.8];
    c.tail.speed_m_s = c.navigation.cruise_map.speed_m_s.clone();
    c.tail.tail_hz = c.navigation.cruise_map.tail_hz.clone();
    c.tail.max_hz = 4.5;
    let hc = &mut c.heading_control;
    hc.min_dwell_s = 1.5;
    hc.rate_gain_hz_per_rad_s = 20.0;
    hc.yaw_accel_max_rad_s2 = 0.3;
    hc.approach_time_s = 1.5;
    hc.manoeuvring_map.motor_hz = vec![0.5, 1.0, 1.5, 2.0, 3.0];
    hc.manoeuvring_map.speed_m_s = vec![0.1, 0.2, 0.4, 0.8];
    hc.manoeuvring_map.turn_rate_rad_s = vec![
        vec![0.0417, 0.0834, 0.1251, 0.1667, 0.2501],
        vec![0.0397, 0.0794, 0.1191, 0.1588, 0.2382],
        vec![0.0337, 0.0675, 0.1012, 0.1350, 0.2025],
        vec![0.0238, 0.0476, 0.0715, 0.0953, 0.1429],
    ];
    // The simple plant's surge does not feel the fins' drag.
    hc.manoeuvring_map.turn_speed_factor = vec![vec![1.0; 5]; 4];
    c.speed_loops.fin.hz_per_duty = 4.0;
    c.speed_loops.tail.hz_per_duty = 5.0;
    c.encoders.tail.gear_ratio = 20.0;
    c
}
