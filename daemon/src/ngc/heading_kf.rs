//! Heading Kalman filter with a tail-beat ripple oscillator.
//!
//! State `x = [psi, r, p, q]`: mean heading (rad), mean yaw rate (rad/s), and the body's
//! tail-beat yaw ripple as a harmonic oscillator at the tail-beat frequency `w = 2 pi f_tail`
//! (paper eq. 13: the caudal fin's lateral force and moment go as `sin(2 pi f t + phi)`):
//! ripple angle `p`, with `p' = w q`, `q' = -w p`. The IMU measures `psi + p` (heading) and
//! `r + w q` (gyro). The mean yaw rate is a random walk driven by the fin and tail moments
//! (white angular acceleration, spectral density `accel_psd`), the ripple amplitude a slow
//! random walk. Because the ripple is modelled at exactly the tail frequency, the filter acts
//! as a notch there while passing the fin's steering with little lag (the gyro feeds the
//! rate directly). With the tail stopped (`w` ~ 0) the ripple states are held at zero.

use super::table::wrap_pi;

type M4 = [[f64; 4]; 4];

/// Tuning of the filter (all assumed; see the config docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KfTuning {
    /// Heading measurement noise, rad (1 sigma).
    pub heading_noise_rad: f64,
    /// Gyro measurement noise, rad/s (1 sigma).
    pub gyro_noise_rad_s: f64,
    /// Angular-acceleration process noise spectral density, (rad/s^2)^2 s.
    pub accel_psd: f64,
    /// Ripple-amplitude process noise spectral density, rad^2/s.
    pub ripple_psd: f64,
}

/// The filter state and covariance.
#[derive(Debug, Clone)]
pub struct HeadingKf {
    x: [f64; 4],
    p: M4,
    tuning: KfTuning,
    initialised: bool,
}

fn mul(a: &M4, b: &M4) -> M4 {
    let mut c = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            c[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn transpose(a: &M4) -> M4 {
    let mut t = [[0.0; 4]; 4];
    for (i, row) in a.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            t[j][i] = *v;
        }
    }
    t
}

impl HeadingKf {
    pub fn new(tuning: KfTuning) -> HeadingKf {
        HeadingKf {
            x: [0.0; 4],
            p: [[0.0; 4]; 4],
            tuning,
            initialised: false,
        }
    }

    pub fn initialised(&self) -> bool {
        self.initialised
    }

    pub fn reset(&mut self) {
        self.initialised = false;
    }

    /// Mean heading, rad in (-pi, pi].
    pub fn heading_rad(&self) -> f64 {
        wrap_pi(self.x[0])
    }

    /// Mean yaw rate, rad/s.
    pub fn yaw_rate_rad_s(&self) -> f64 {
        self.x[1]
    }

    /// Ripple amplitude, rad.
    pub fn ripple_amplitude_rad(&self) -> f64 {
        self.x[2].hypot(self.x[3])
    }

    fn init(&mut self, heading_rad: f64, gyro_rad_s: f64) {
        let t = self.tuning;
        self.x = [wrap_pi(heading_rad), gyro_rad_s, 0.0, 0.0];
        let big_ripple = 0.1_f64; // rad: up to ~6 deg of ripple expected
        self.p = [
            [
                t.heading_noise_rad.powi(2) + big_ripple.powi(2),
                0.0,
                0.0,
                0.0,
            ],
            [0.0, 0.1, 0.0, 0.0],
            [0.0, 0.0, big_ripple.powi(2), 0.0],
            [0.0, 0.0, 0.0, big_ripple.powi(2)],
        ];
        self.initialised = true;
    }

    /// Predict by `dt_s` with ripple frequency `ripple_hz`, then update with one IMU sample.
    pub fn update(&mut self, heading_rad: f64, gyro_rad_s: f64, ripple_hz: f64, dt_s: f64) {
        if !self.initialised {
            self.init(heading_rad, gyro_rad_s);
            return;
        }
        let t = self.tuning;
        let dt = dt_s.max(0.0);
        let w = std::f64::consts::TAU
            * if ripple_hz.is_finite() {
                ripple_hz.abs()
            } else {
                0.0
            };
        let ripple = w > 0.3; // below ~0.05 Hz there is no tail beat to model
        let (s, c) = (w * dt).sin_cos();
        let f: M4 = if ripple {
            [
                [1.0, dt, 0.0, 0.0],
                [0.0, 1.0, 0.0, 0.0],
                [0.0, 0.0, c, s],
                [0.0, 0.0, -s, c],
            ]
        } else {
            [
                [1.0, dt, 0.0, 0.0],
                [0.0, 1.0, 0.0, 0.0],
                [0.0; 4],
                [0.0; 4],
            ]
        };
        // Predict.
        let x = self.x;
        self.x = [
            x[0] + dt * x[1],
            x[1],
            f[2][2] * x[2] + f[2][3] * x[3],
            f[3][2] * x[2] + f[3][3] * x[3],
        ];
        let mut p = mul(&mul(&f, &self.p), &transpose(&f));
        let qa = t.accel_psd;
        p[0][0] += qa * dt.powi(3) / 3.0;
        p[0][1] += qa * dt.powi(2) / 2.0;
        p[1][0] += qa * dt.powi(2) / 2.0;
        p[1][1] += qa * dt;
        if ripple {
            p[2][2] += t.ripple_psd * dt;
            p[3][3] += t.ripple_psd * dt;
        }
        // Update with z = [heading, gyro], H = [[1,0,1,0],[0,1,0,w]].
        let wq = if ripple { w } else { 0.0 };
        let h = [[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, wq]];
        let pred = [self.x[0] + self.x[2], self.x[1] + wq * self.x[3]];
        let innov = [wrap_pi(heading_rad - pred[0]), gyro_rad_s - pred[1]];
        // P H^T (4x2) and S = H P H^T + R (2x2).
        let mut pht = [[0.0; 2]; 4];
        for (i, row) in pht.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = (0..4).map(|k| p[i][k] * h[j][k]).sum();
            }
        }
        let mut sm = [[0.0; 2]; 2];
        for (i, row) in sm.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = (0..4).map(|k| h[i][k] * pht[k][j]).sum();
            }
        }
        sm[0][0] += t.heading_noise_rad.powi(2);
        sm[1][1] += t.gyro_noise_rad_s.powi(2);
        let det = sm[0][0] * sm[1][1] - sm[0][1] * sm[1][0];
        if !det.is_finite() || det.abs() < 1e-30 {
            self.p = p;
            return;
        }
        let si = [
            [sm[1][1] / det, -sm[0][1] / det],
            [-sm[1][0] / det, sm[0][0] / det],
        ];
        // K = P H^T S^-1 (4x2).
        let mut k = [[0.0; 2]; 4];
        for i in 0..4 {
            for j in 0..2 {
                k[i][j] = pht[i][0] * si[0][j] + pht[i][1] * si[1][j];
            }
        }
        for (i, ki) in k.iter().enumerate() {
            self.x[i] += ki[0] * innov[0] + ki[1] * innov[1];
        }
        // P = (I - K H) P.
        let mut ikh = [[0.0; 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                let id = if i == j { 1.0 } else { 0.0 };
                ikh[i][j] = id - (k[i][0] * h[0][j] + k[i][1] * h[1][j]);
            }
        }
        self.p = mul(&ikh, &p);
        if !self.x.iter().all(|v| v.is_finite()) {
            self.initialised = false;
        }
        // Keep the heading state bounded (it is an angle).
        self.x[0] = wrap_pi(self.x[0]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    fn tuning() -> KfTuning {
        KfTuning {
            heading_noise_rad: 0.5_f64.to_radians(),
            gyro_noise_rad_s: 0.5_f64.to_radians(),
            accel_psd: 0.1,
            ripple_psd: 1e-3,
        }
    }

    /// Worst heading (deg) and rate (rad/s) errors after 5 s, for a mean motion `truth(t)`
    /// -> (heading, rate) under a 3 deg ripple at `f_hz`.
    fn run(f_hz: f64, truth: impl Fn(f64) -> (f64, f64)) -> (f64, f64) {
        let amp = 3.0_f64.to_radians();
        let w = TAU * f_hz;
        let mut kf = HeadingKf::new(tuning());
        let (mut wh, mut wr): (f64, f64) = (0.0, 0.0);
        for k in 0..3000 {
            let t = f64::from(k) * 0.01;
            let (h0, r0) = truth(t);
            kf.update(
                h0 + amp * (w * t).sin(),
                r0 + amp * w * (w * t).cos(),
                f_hz,
                0.01,
            );
            if t > 5.0 {
                wh = wh.max(wrap_pi(kf.heading_rad() - h0).abs());
                wr = wr.max((kf.yaw_rate_rad_s() - r0).abs());
            }
        }
        (wh.to_degrees(), wr)
    }

    #[test]
    fn rejects_ripple_when_holding() {
        for f in [0.5, 1.0, 4.0] {
            let (h, r) = run(f, |_| (1.0, 0.0));
            assert!(h < 0.1 && r < 0.005, "f {f}: {h} deg, {r} rad/s");
        }
    }

    #[test]
    fn tracks_a_steady_turn_and_an_accelerating_one() {
        for f in [0.5, 1.0, 4.0] {
            let (h, r) = run(f, |t| (0.2 * t, 0.2));
            assert!(h < 0.1 && r < 0.005, "steady f {f}: {h} deg, {r} rad/s");
            // 0.05 rad/s^2 for 5 s then decaying: the lag stays small.
            let (h, r) = run(f, |t| {
                if t < 10.0 {
                    (0.025 * t * t, 0.05 * t)
                } else {
                    let tc = t - 10.0;
                    (
                        2.5 + 0.5 * 8.0 * (1.0 - (-tc / 8.0).exp()),
                        0.5 * (-tc / 8.0).exp(),
                    )
                }
            });
            assert!(
                h < 0.5 && r < 0.02,
                "accelerating f {f}: {h} deg, {r} rad/s"
            );
        }
    }

    #[test]
    fn no_ripple_model_with_tail_stopped_and_wraps() {
        let mut kf = HeadingKf::new(tuning());
        for k in 0..1000 {
            let t = f64::from(k) * 0.01;
            kf.update(wrap_pi(3.0 + 0.5 * t), 0.5, 0.0, 0.01);
        }
        assert!(wrap_pi(kf.heading_rad() - (3.0 + 0.5 * 9.99)).abs() < 1e-3);
        assert!((kf.yaw_rate_rad_s() - 0.5).abs() < 1e-3);
        assert_eq!(kf.ripple_amplitude_rad(), 0.0);
    }
}
