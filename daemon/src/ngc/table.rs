//! Piecewise-linear lookup tables and angle helpers shared by the NGC core.
//!
//! Tables are validated at configuration time (strictly increasing breakpoints), so the
//! lookups here never fail; outside the table they clamp to the end values.

use std::f64::consts::{PI, TAU};

/// Wrap an angle to (-pi, pi], rad. Non-finite input gives 0.
pub fn wrap_pi(a_rad: f64) -> f64 {
    if !a_rad.is_finite() {
        return 0.0;
    }
    let w = (a_rad + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// Wrap an angle to [0, 2 pi), rad. Non-finite input gives 0.
pub fn wrap_2pi(a_rad: f64) -> f64 {
    if !a_rad.is_finite() {
        return 0.0;
    }
    let w = a_rad.rem_euclid(TAU);
    if w >= TAU { 0.0 } else { w }
}

/// Linear interpolation of `ys` over strictly increasing `xs` at `x`, clamped at the ends.
/// Empty tables give 0; NaN `x` gives `ys[0]`.
pub fn interp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len().min(ys.len());
    if n == 0 {
        return 0.0;
    }
    if x.is_nan() || x <= xs[0] {
        return ys[0];
    }
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    // Tables are short (a handful of breakpoints): a linear scan is fastest.
    let mut i = 1;
    while i < n - 1 && xs[i] < x {
        i += 1;
    }
    let (x0, x1, y0, y1) = (xs[i - 1], xs[i], ys[i - 1], ys[i]);
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_pi_maps_into_half_open_interval() {
        for k in -5..=5 {
            let a = 0.3 + f64::from(k) * TAU;
            assert!((wrap_pi(a) - 0.3).abs() < 1e-9, "{a}");
        }
        assert!((wrap_pi(PI) - PI).abs() < 1e-12);
        assert!((wrap_pi(-PI) - PI).abs() < 1e-12);
        assert_eq!(wrap_pi(f64::NAN), 0.0);
        assert!((wrap_2pi(-0.5) - (TAU - 0.5)).abs() < 1e-12);
    }

    #[test]
    fn interp_is_linear_inside_and_clamped_outside() {
        let xs = [0.0, 1.0, 3.0];
        let ys = [0.0, 10.0, 30.0];
        assert_eq!(interp(&xs, &ys, -1.0), 0.0);
        assert!((interp(&xs, &ys, 0.5) - 5.0).abs() < 1e-12);
        assert!((interp(&xs, &ys, 2.0) - 20.0).abs() < 1e-12);
        assert_eq!(interp(&xs, &ys, 9.0), 30.0);
        assert_eq!(interp(&xs, &ys, f64::NAN), 0.0);
        assert_eq!(interp(&[], &[], 1.0), 0.0);
    }
}
