//! Motor speed loop: crank-frequency setpoint and encoder speed -> motor duty.
//!
//! Feed-forward from the motor constant (steady crank Hz at duty 1; a brushed DC motor's
//! no-load speed is about proportional to voltage), plus PI on the speed error. The setpoint
//! is slew-limited (so a fin reversal is a controlled ramp through zero). Anti-windup by
//! conditional integration: the integral only grows when the output is not saturated, or
//! when the error drives the output back out of saturation; it is also clamped.

use super::config::SpeedLoopConfig;

/// State of one speed loop.
#[derive(Debug, Clone, Default)]
pub struct SpeedLoop {
    setpoint_hz: f64,
    integral_duty: f64,
}

impl SpeedLoop {
    pub fn new() -> SpeedLoop {
        SpeedLoop::default()
    }

    /// The slew-limited setpoint the loop is tracking, Hz.
    pub fn setpoint_hz(&self) -> f64 {
        self.setpoint_hz
    }

    /// The integral term, duty.
    pub fn integral_duty(&self) -> f64 {
        self.integral_duty
    }

    /// Forget the integral and jump the slewed setpoint to `measured_hz` (after a stop, a
    /// read error or a link loss: start again from where the motor is).
    pub fn reset(&mut self, measured_hz: f64) {
        self.integral_duty = 0.0;
        self.setpoint_hz = if measured_hz.is_finite() {
            measured_hz
        } else {
            0.0
        };
    }

    /// One step: target setpoint, measured crank frequency (Hz), `dt_s > 0`. Returns duty
    /// in [-1, 1].
    pub fn step(
        &mut self,
        cfg: &SpeedLoopConfig,
        target_hz: f64,
        measured_hz: f64,
        dt_s: f64,
    ) -> f64 {
        let target = if target_hz.is_finite() {
            target_hz
        } else {
            0.0
        };
        let max_step = cfg.setpoint_rate_hz_s * dt_s;
        self.setpoint_hz += (target - self.setpoint_hz).clamp(-max_step, max_step);
        let sp = self.setpoint_hz;
        let meas = if measured_hz.is_finite() {
            measured_hz
        } else {
            sp
        };
        let err = sp - meas;
        let ff = sp / cfg.hz_per_duty;
        let unsat = ff + cfg.kp_duty_per_hz * err + self.integral_duty;
        let duty = unsat.clamp(-1.0, 1.0);
        let saturated = unsat != duty;
        if !saturated || err.signum() != unsat.signum() {
            self.integral_duty = (self.integral_duty + cfg.ki_duty_per_hz_s * err * dt_s)
                .clamp(-cfg.integral_limit_duty, cfg.integral_limit_duty);
        }
        duty
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> SpeedLoopConfig {
        SpeedLoopConfig {
            hz_per_duty: 4.0,
            kp_duty_per_hz: 0.2,
            ki_duty_per_hz_s: 2.0,
            integral_limit_duty: 0.5,
            setpoint_rate_hz_s: 1000.0,
        }
    }

    /// First-order motor: tau dw/dt = K duty - w - load.
    fn run(l: &mut SpeedLoop, cfg: &SpeedLoopConfig, target: f64, load_hz: f64, secs: f64) -> f64 {
        let (tau, k, dt) = (0.1, 4.0, 0.01);
        let mut w = 0.0;
        for _ in 0..(secs / dt) as usize {
            let d = l.step(cfg, target, w, dt);
            w += dt / tau * (k * d - w - load_hz);
        }
        w
    }

    #[test]
    fn tracks_setpoint_under_load_with_integral() {
        let c = cfg();
        let mut l = SpeedLoop::new();
        let w = run(&mut l, &c, 2.0, 0.8, 5.0);
        assert!((w - 2.0).abs() < 0.02, "w = {w}");
        assert!(l.integral_duty() > 0.15);
    }

    #[test]
    fn anti_windup_keeps_integral_bounded_when_saturated() {
        let mut c = cfg();
        c.setpoint_rate_hz_s = 1e4;
        let mut l = SpeedLoop::new();
        // Unreachable setpoint: output saturates; the integral must not wind up.
        for _ in 0..1000 {
            let d = l.step(&c, 100.0, 0.0, 0.01);
            assert!(d <= 1.0);
        }
        assert!(l.integral_duty() <= 1e-9, "integral {}", l.integral_duty());
        // Coming back to a reachable setpoint the output leaves saturation at once.
        let d = l.step(&c, 1.0, 1.0, 0.01);
        assert!((d - 0.25).abs() < 1e-6, "duty {d}");
    }

    #[test]
    fn integral_clamped_to_limit() {
        let mut c = cfg();
        c.hz_per_duty = 1000.0; // almost no feed-forward, output not saturated
        c.kp_duty_per_hz = 0.0;
        let mut l = SpeedLoop::new();
        for _ in 0..10_000 {
            l.step(&c, 1.0, 0.0, 0.01);
        }
        assert!((l.integral_duty() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn setpoint_slews_and_nan_target_is_zero() {
        let mut c = cfg();
        c.setpoint_rate_hz_s = 10.0;
        let mut l = SpeedLoop::new();
        l.step(&c, 3.0, 0.0, 0.01);
        assert!((l.setpoint_hz() - 0.1).abs() < 1e-12);
        l.step(&c, f64::NAN, 0.0, 0.01);
        assert!(l.setpoint_hz().abs() < 1e-12);
    }
}
