//! Sideslip of the dead reckoning: the sway velocity a turn gives the body, which moves the
//! fish off its heading (outwards in a turn, and for some metres after it).
//!
//! Paper Eq. 12's sway row couples surge and yaw (`(m - X_u') u r` against the sway damping):
//! turning, the forebody slips outwards, and after the turn the slip decays over a distance
//! swum. Modelled as a first-order lag towards `-gain(u) u r`, from the estimated speed `u` and
//! yaw rate `r`, with the time constant `lag_m / u`; the dead reckoning adds the sway along the
//! body's sway axis, `(-sin psi, cos psi) v`. Without it the square mission's dead reckoning
//! drifted ~0.5 m outwards at each 90 deg corner on the simulated plant. `gain_s` per speed is
//! the plant's lateral drift per radian of a heading step (`scomber-plant calibrate` prints it),
//! `lag_m` its sway decay after a steady turn; on the vehicle, from turning trials with a
//! position reference.

use super::config::SideslipConfig;
use super::table::interp;

/// Slowest speed the lag is computed at, m/s (stopped, the sway is held, not divided by 0).
const MIN_LAG_SPEED_M_S: f64 = 0.01;

/// Sway velocity estimate, m/s (body frame, positive to port).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sideslip {
    sway_m_s: f64,
}

impl Sideslip {
    pub fn sway_m_s(&self) -> f64 {
        self.sway_m_s
    }

    /// Advances the sway by `dt_s` at speed `speed_m_s` and yaw rate `yaw_rate_rad_s` and
    /// returns the world-frame displacement it adds at heading `heading_rad`, m. Non-finite
    /// inputs leave the estimate unchanged and add nothing.
    pub fn step(
        &mut self,
        cfg: &SideslipConfig,
        heading_rad: f64,
        speed_m_s: f64,
        yaw_rate_rad_s: f64,
        dt_s: f64,
    ) -> (f64, f64) {
        if !(heading_rad.is_finite()
            && speed_m_s.is_finite()
            && yaw_rate_rad_s.is_finite()
            && dt_s.is_finite()
            && dt_s > 0.0)
        {
            return (0.0, 0.0);
        }
        let u = speed_m_s.max(0.0);
        let gain_s = interp(&cfg.speed_m_s, &cfg.gain_s, u);
        let steady = -gain_s * u * yaw_rate_rad_s;
        // Exact discretisation of the first-order lag (stable for any dt); the lag is a
        // distance, so the time constant grows as the fish slows.
        let lag_s = cfg.lag_m / u.max(MIN_LAG_SPEED_M_S);
        let alpha = if lag_s > 0.0 {
            1.0 - (-dt_s / lag_s).exp()
        } else {
            1.0
        };
        self.sway_m_s += alpha * (steady - self.sway_m_s);
        let (s, c) = heading_rad.sin_cos();
        (-s * self.sway_m_s * dt_s, c * self.sway_m_s * dt_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> SideslipConfig {
        SideslipConfig {
            speed_m_s: vec![0.1, 0.4],
            gain_s: vec![2.0, 1.0],
            lag_m: 0.6,
        }
    }

    #[test]
    fn a_port_turn_slips_to_starboard_towards_the_steady_slip_and_decays_over_the_lag() {
        let cfg = cfg();
        let mut s = Sideslip::default();
        // 30 s of a 0.2 rad/s port turn at 0.2 m/s (gain 5/3 s between the rows, lag 3 s):
        // steady slip -5/3 * 0.2 * 0.2 m/s.
        let steady = -5.0 / 3.0 * 0.2 * 0.2;
        for _ in 0..3000 {
            s.step(&cfg, 0.0, 0.2, 0.2, 0.01);
        }
        assert!((s.sway_m_s() - steady).abs() < 1e-5, "{}", s.sway_m_s());
        // One lag (0.6 m at 0.2 m/s: 3 s) after the turn ends, e^-1 of it is left.
        for _ in 0..300 {
            s.step(&cfg, 0.0, 0.2, 0.0, 0.01);
        }
        let left = steady * (-1.0f64).exp();
        assert!((s.sway_m_s() - left).abs() < 1e-4, "{}", s.sway_m_s());
    }

    #[test]
    fn the_slip_moves_the_position_along_the_sway_axis() {
        let cfg = cfg();
        let mut s = Sideslip::default();
        let (mut x, mut y) = (0.0, 0.0);
        // Heading +y (pi/2), turning to port: the slip is to starboard, i.e. +x.
        for _ in 0..1000 {
            let (dx, dy) = s.step(&cfg, std::f64::consts::FRAC_PI_2, 0.2, 0.2, 0.01);
            x += dx;
            y += dy;
        }
        assert!(x > 0.2 && y.abs() < 1e-9, "{x} {y}");
    }

    #[test]
    fn stopped_or_bad_inputs_add_nothing_and_keep_the_estimate() {
        let cfg = cfg();
        let mut s = Sideslip::default();
        s.step(&cfg, 0.0, 0.2, 0.2, 1.0);
        let before = s;
        assert_eq!(s.step(&cfg, f64::NAN, 0.2, 0.2, 0.01), (0.0, 0.0));
        assert_eq!(s.step(&cfg, 0.0, 0.2, f64::INFINITY, 0.01), (0.0, 0.0));
        assert_eq!(s.step(&cfg, 0.0, 0.2, 0.2, -1.0), (0.0, 0.0));
        assert_eq!(s, before);
        // Stopped: no new slip, and the old one decays only over a distance (60 s at 1 cm/s).
        let (dx, dy) = s.step(&cfg, 0.0, 0.0, 0.2, 0.01);
        assert!(s.sway_m_s() < 0.0 && s.sway_m_s() > before.sway_m_s());
        assert!(dx.abs() < 1e-3 && dy.abs() < 1e-3);
    }
}
