//! Fixed-step classical fourth-order Runge–Kutta on a fixed-size state vector.
//!
//! The step size of the plant is `[sim] step_s` in `configs/vehicle.toml`; its choice is justified
//! by the convergence test in `plant/tests/convergence.rs` (error falling as h⁴).

/// One RK4 step of `ds/dt = f(t, s)` from `(t_s, s)` over `h_s` seconds.
pub fn rk4_step<const N: usize>(
    f: &mut impl FnMut(f64, &[f64; N]) -> [f64; N],
    t_s: f64,
    s: &[f64; N],
    h_s: f64,
) -> [f64; N] {
    let k1 = f(t_s, s);
    let k2 = f(t_s + 0.5 * h_s, &axpy(s, 0.5 * h_s, &k1));
    let k3 = f(t_s + 0.5 * h_s, &axpy(s, 0.5 * h_s, &k2));
    let k4 = f(t_s + h_s, &axpy(s, h_s, &k3));
    let mut out = *s;
    for i in 0..N {
        out[i] += h_s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

fn axpy<const N: usize>(s: &[f64; N], a: f64, k: &[f64; N]) -> [f64; N] {
    let mut out = *s;
    for i in 0..N {
        out[i] += a * k[i];
    }
    out
}

/// Split an interval `dt_s` into fixed sub-steps of `step_s` plus one shorter remainder step
/// (skipped when below 1e-9 of a step): returns (number of full steps, remainder in seconds).
/// Non-finite or non-positive inputs give (0, 0): nothing to do.
pub fn split_interval(dt_s: f64, step_s: f64) -> (u64, f64) {
    if !dt_s.is_finite() || !step_s.is_finite() || dt_s <= 0.0 || step_s <= 0.0 {
        return (0, 0.0);
    }
    let n = (dt_s / step_s).floor();
    let mut rem = dt_s - n * step_s;
    let mut n = n as u64;
    if rem > step_s * (1.0 - 1e-9) {
        n += 1;
        rem = 0.0;
    }
    if rem < step_s * 1e-9 {
        rem = 0.0;
    }
    (n, rem)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_error_falls_at_fourth_order_on_an_oscillator() {
        // x'' = −x from (1, 0) to t = 2π: exact (1, 0).
        let mut f = |_t: f64, s: &[f64; 2]| [s[1], -s[0]];
        let err = |n: usize, f: &mut dyn FnMut(f64, &[f64; 2]) -> [f64; 2]| {
            let h = 2.0 * std::f64::consts::PI / n as f64;
            let mut s = [1.0, 0.0];
            let mut g = |t: f64, s: &[f64; 2]| f(t, s);
            for i in 0..n {
                s = rk4_step(&mut g, i as f64 * h, &s, h);
            }
            ((s[0] - 1.0).powi(2) + s[1].powi(2)).sqrt()
        };
        let e1 = err(50, &mut f);
        let e2 = err(100, &mut f);
        let order = (e1 / e2).log2();
        assert!((order - 4.0).abs() < 0.2, "observed order {order}");
    }

    #[test]
    fn split_handles_non_multiples() {
        assert_eq!(split_interval(0.01, 0.002), (5, 0.0));
        let (n, r) = split_interval(0.0105, 0.002);
        assert_eq!(n, 5);
        assert!((r - 0.0005).abs() < 1e-12);
        assert_eq!(split_interval(-1.0, 0.002), (0, 0.0));
        assert_eq!(split_interval(f64::NAN, 0.002), (0, 0.0));
        assert_eq!(split_interval(f64::INFINITY, 0.002), (0, 0.0));
    }
}
