//! Tail drive: speed setpoint -> tail-beat frequency.
//!
//! Carangiform cruising speed grows with tail-beat frequency (the caudal-fin thrust of paper
//! eq. 13 goes as `f^2`, balanced by the quadratic surge drag `X_u|u|` of eq. 12, so steady
//! speed is about proportional to `f`). The map in config holds that relation (configs/ngc.toml:
//! measured on the simulated plant; on the vehicle, from trials); the navigation cruise map is
//! its inverse.

use super::config::TailConfig;
use super::table::interp;

/// Tail frequency for a speed setpoint, Hz in `[0, max_hz]`. Zero speed gives 0 Hz.
pub fn tail_hz_for_speed(cfg: &TailConfig, speed_m_s: f64) -> f64 {
    if !speed_m_s.is_finite() || speed_m_s <= 0.0 {
        return 0.0;
    }
    interp(&cfg.speed_m_s, &cfg.tail_hz, speed_m_s).clamp(0.0, cfg.max_hz)
}

/// Fastest speed the tail map reaches, m/s.
pub fn max_speed_m_s(cfg: &TailConfig) -> f64 {
    cfg.speed_m_s.last().copied().unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_maps_to_tail_frequency() {
        let c = TailConfig {
            speed_m_s: vec![0.0, 0.2, 0.8],
            tail_hz: vec![0.0, 1.0, 4.0],
            max_hz: 3.5,
        };
        assert_eq!(tail_hz_for_speed(&c, 0.0), 0.0);
        assert!((tail_hz_for_speed(&c, 0.1) - 0.5).abs() < 1e-12);
        assert!((tail_hz_for_speed(&c, 0.5) - 2.5).abs() < 1e-12);
        assert_eq!(tail_hz_for_speed(&c, 0.8), 3.5, "clamped to max_hz");
        assert_eq!(tail_hz_for_speed(&c, f64::NAN), 0.0);
        assert_eq!(max_speed_m_s(&c), 0.8);
    }
}
