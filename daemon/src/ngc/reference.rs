//! Heading reference shaping: the heading the controller is asked to follow, moved toward the
//! commanded heading no faster than the vehicle can turn.
//!
//! A guidance heading jumps at a leg switch (90° at a square's corner); asked to follow the
//! jump, the controller turns as fast as it can and the heading error measures the jump, not
//! the tracking. The reference instead is a double integrator with the vehicle's limits: its
//! rate is at most `rate_max_rad_s` (a fraction of the manoeuvring map's top turn rate at the
//! speed, paper Table 3: the steady turn the fin drive sustains) and changes at most
//! `accel_rad_s2` per second (the planned braking deceleration of the heading controller), and
//! it arrives on the target without overshoot: its rate is capped to about `sqrt(2 a |e|)`, the
//! rate from which braking at `a` stops exactly on the target (the time-optimal profile of a
//! double integrator, in its discrete form), and to `|e| / dt` (no step past the target). The controller gets the
//! reference's heading as setpoint and its rate as feed-forward.

use super::table::wrap_pi;

/// The shaped heading reference (state of the double integrator).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HeadingReference {
    heading_rad: f64,
    rate_rad_s: f64,
}

impl HeadingReference {
    /// A reference at `heading_rad`, turning at `rate_rad_s`.
    pub fn at(heading_rad: f64, rate_rad_s: f64) -> HeadingReference {
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        HeadingReference {
            heading_rad: wrap_pi(finite(heading_rad)),
            rate_rad_s: finite(rate_rad_s),
        }
    }

    /// Reference heading, rad in (-pi, pi].
    pub fn heading_rad(&self) -> f64 {
        self.heading_rad
    }

    /// Reference yaw rate, rad/s.
    pub fn rate_rad_s(&self) -> f64 {
        self.rate_rad_s
    }

    /// Moves the reference `dt_s` toward `target_rad` within the limits. A target or limit
    /// that is not finite, or a `dt_s` that is not positive, changes nothing.
    pub fn step(&mut self, target_rad: f64, rate_max_rad_s: f64, accel_rad_s2: f64, dt_s: f64) {
        if !(target_rad.is_finite()
            && rate_max_rad_s.is_finite()
            && rate_max_rad_s > 0.0
            && accel_rad_s2.is_finite()
            && accel_rad_s2 > 0.0
            && dt_s.is_finite()
            && dt_s > 0.0)
        {
            return;
        }
        let err = wrap_pi(target_rad - self.heading_rad);
        let a_dt = accel_rad_s2 * dt_s;
        if err.abs() <= 0.5 * a_dt * dt_s && self.rate_rad_s.abs() <= a_dt {
            // Arrived: one step of the limits would cross it.
            self.heading_rad = wrap_pi(target_rad);
            self.rate_rad_s = 0.0;
            return;
        }
        // The braking profile of the discrete integrator: braking by `a dt` a step from rate
        // `r` covers `r^2 / (2a) + r dt / 2`; solved for `r` at the remaining error.
        let half = 0.5 * a_dt;
        let braking = (half * half + 2.0 * accel_rad_s2 * err.abs()).sqrt() - half;
        let wanted = err.signum() * rate_max_rad_s.min(braking).min(err.abs() / dt_s);
        self.rate_rad_s += (wanted - self.rate_rad_s).clamp(-a_dt, a_dt);
        self.heading_rad = wrap_pi(self.heading_rad + self.rate_rad_s * dt_s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    /// Runs a reference from 0 to `target` and returns (time to arrive, peak rate, overshoot).
    fn run(target: f64, r_max: f64, a: f64, dt: f64) -> (f64, f64, f64) {
        let mut r = HeadingReference::at(0.0, 0.0);
        let (mut peak, mut over) = (0.0f64, 0.0f64);
        let mut prev = 0.0;
        for k in 1..100_000 {
            r.step(target, r_max, a, dt);
            let rate = r.rate_rad_s();
            assert!(
                (rate - prev).abs() <= a * dt * (1.0 + 1e-9),
                "step {k}: rate jumped {prev} -> {rate}"
            );
            prev = rate;
            peak = peak.max(rate.abs());
            over = over.max(target.signum() * (r.heading_rad() - target));
            if r.heading_rad() == wrap_pi(target) && rate == 0.0 {
                return (k as f64 * dt, peak, over);
            }
        }
        panic!("never arrived at {target}");
    }

    #[test]
    fn turns_at_the_rate_limit_and_arrives_without_overshoot_both_ways() {
        let (r_max, a, dt) = (0.3, 0.45, 0.01);
        for target in [FRAC_PI_2, -FRAC_PI_2] {
            let (t, peak, over) = run(target, r_max, a, dt);
            // Trapezoid: ramp up and down r/a each, cruise the rest at r_max.
            let ideal = FRAC_PI_2 / r_max + r_max / a;
            assert!(
                (t - ideal).abs() < 0.1 * ideal,
                "{target}: {t} s vs {ideal} s"
            );
            assert!((peak - r_max).abs() < 1e-9, "{target}: peak {peak}");
            // At most a discretisation residual (a fraction of `a dt^2`).
            assert!(over <= 1e-5, "{target}: overshoot {over}");
        }
        // A short turn never reaches the rate limit: a triangle, peak sqrt(a e).
        let (_, peak, over) = run(0.05, r_max, a, dt);
        assert!(peak < (a * 0.05f64).sqrt() * 1.1 && peak < r_max, "{peak}");
        assert!(over <= 1e-5, "{over}");
    }

    #[test]
    fn takes_the_short_way_across_pi_and_ignores_bad_input() {
        let mut r = HeadingReference::at(3.0, 0.0);
        r.step(-3.0, 0.3, 0.45, 0.01);
        assert!(r.rate_rad_s() > 0.0, "{r:?}");
        let before = r;
        r.step(f64::NAN, 0.3, 0.45, 0.01);
        r.step(0.0, 0.0, 0.45, 0.01);
        r.step(0.0, 0.3, f64::INFINITY, 0.01);
        r.step(0.0, 0.3, 0.45, -1.0);
        assert_eq!(r, before);
        assert_eq!(
            HeadingReference::at(f64::NAN, f64::NAN),
            HeadingReference::at(0.0, 0.0)
        );
    }
}
