//! Normal-force coefficient Cn(α) of a fin blade element (paper §2.1, §3.1, after Blake's
//! angelfish measurements, ref. \[6\]).
//!
//! Cn = 1.1 for incidence between 40° and 140°. Below 40° the paper says Cn "progressively
//! decreases to zero following a nonlinear function" and cites an equation that our copy of the
//! paper lacks. We use the documented fit `Cn = 1.1 sin²((π/2) α/40°)`: zero at α = 0, rising
//! nonlinearly, and joining 1.1 at 40° with zero slope (continuous value and slope). The
//! coefficient is symmetric: about 90° (a plate met from the other edge) and in the sign of α
//! (flow from the other face); i.e. it depends on `x = min(|α|, 180° − |α|)` only.

use std::f64::consts::{FRAC_PI_2, PI};

/// Cn on the plateau (paper §2.1).
pub const CN_PLATEAU: f64 = 1.1;
/// Incidence (rad) from which Cn is on the plateau (40°, paper §2.1).
pub const CN_PLATEAU_FROM_RAD: f64 = 40.0 * PI / 180.0;

/// Cn(α) for any real α (rad); NaN gives 0.
pub fn normal_force_coefficient(alpha_rad: f64) -> f64 {
    if !alpha_rad.is_finite() {
        return 0.0;
    }
    let a = alpha_rad.rem_euclid(2.0 * PI);
    let a = if a > PI { 2.0 * PI - a } else { a };
    let x = a.min(PI - a);
    if x >= CN_PLATEAU_FROM_RAD {
        CN_PLATEAU
    } else {
        let s = (FRAC_PI_2 * x / CN_PLATEAU_FROM_RAD).sin();
        CN_PLATEAU * s * s
    }
}
