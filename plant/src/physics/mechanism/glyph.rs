//! Oscillating glyph (slotted-lever quick return), paper §2.2, §3.1 and Eq. 9.
//!
//! Geometry (Fig. 8): the crank of radius `b` turns about O2; the glyph pivots about O1 at
//! distance `h > b` from O2 and slides through the crank pin P. With O1 at the origin and the
//! crank angle θ measured as in Eq. 9, P − O1 = (b cos θ, h + b sin θ), the glyph length is
//! `s² = b² + h² + 2bh sin θ` and Eq. 9's `tan γ = −(h + b sin θ)/(b cos θ)`. We take the
//! branch `γ = atan2(h + b sin θ, −b cos θ)`, i.e. γ is the supplement of the glyph's angle to
//! the O2-side x axis. That branch needs no further offset: it lies in `(0, π)` and sweeps
//! exactly the paper's 45° → 135° (Table 1) for a 90° sweep.
//!
//! Derivatives (exact, used by the dynamics):
//! `dγ/dθ = −b (b + h sin θ)/s²`, `d²γ/dθ² = −b h (h² − b²) cos θ / s⁴`, so
//! `γ̇ = ω dγ/dθ` and `γ̈ = θ̈ dγ/dθ + ω² d²γ/dθ²`. Eq. 9 prints `γ̇ = ω (b/c) cos(θ + γ)`;
//! since `cos(θ + γ) = −(b + h sin θ)/s` on our branch, that equals our `γ̇` exactly when
//! `c = s` (the glyph length), which the tests confirm against a numerical derivative.
//!
//! Sweep and quick return: the extreme glyph positions are tangent to the crank circle, so the
//! half-sweep β satisfies `sin β = b/h`. Tangency happens at `sin θ = −b/h`; the crank turns
//! `π − 2β` between the two tangencies on the O1 side (the fast stroke) and `π + 2β` on the far
//! side (the slow stroke). Quick-return ratio = `(π + 2β)/(π − 2β)`; a 90° sweep (β = 45°)
//! gives `b/h = sin 45° ≈ 0.7071` and a ratio of 270°/90° = 3 — the two design facts of §2.2
//! are one and the same constraint, which [`GlyphGeometry::from_sweep_and_ratio`] checks.

use std::f64::consts::PI;

use super::MechanismError;

/// Crank radius `b` and pivot distance `h` of the oscillating glyph (Eq. 9, Fig. 8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlyphGeometry {
    /// Crank radius `b` (m).
    pub crank_radius_b_m: f64,
    /// Distance `h` between the crank centre and the glyph pivot (m), `h > b`.
    pub pivot_distance_h_m: f64,
}

impl GlyphGeometry {
    /// b/h derived from the glyph sweep (full oscillation angle, rad) and the quick-return
    /// ratio: `b/h = sin(sweep/2)`, with `h = scale_m`. The ratio is not free: it must equal
    /// `(π + sweep)/(π − sweep)` within 1 %, or this returns
    /// [`MechanismError::InconsistentQuickReturn`].
    pub fn from_sweep_and_ratio(
        sweep_rad: f64,
        quick_return_ratio: f64,
        scale_m: f64,
    ) -> Result<Self, MechanismError> {
        if !(sweep_rad.is_finite() && sweep_rad > 0.0 && sweep_rad < PI) {
            return Err(MechanismError::InvalidSweep {
                sweep_deg: sweep_rad.to_degrees(),
            });
        }
        if !(scale_m.is_finite() && scale_m > 0.0) {
            return Err(MechanismError::InvalidScale { scale_m });
        }
        let expected = (PI + sweep_rad) / (PI - sweep_rad);
        if !(quick_return_ratio.is_finite()
            && (quick_return_ratio - expected).abs() <= 0.01 * expected)
        {
            return Err(MechanismError::InconsistentQuickReturn {
                sweep_deg: sweep_rad.to_degrees(),
                ratio: quick_return_ratio,
                expected,
            });
        }
        Ok(GlyphGeometry {
            crank_radius_b_m: scale_m * (0.5 * sweep_rad).sin(),
            pivot_distance_h_m: scale_m,
        })
    }

    fn ratio_b_h(&self) -> f64 {
        self.crank_radius_b_m / self.pivot_distance_h_m
    }

    /// Full yaw sweep of the glyph (rad): `2 asin(b/h)`.
    pub fn sweep_rad(&self) -> f64 {
        2.0 * self.ratio_b_h().asin()
    }

    /// Crank angle spent on the slow stroke over that on the fast stroke.
    pub fn quick_return_ratio(&self) -> f64 {
        let s = self.sweep_rad();
        (PI + s) / (PI - s)
    }

    /// Crank angles (Eq. 9 frame, rad in [0, 2π)) at the start and end of the fast stroke
    /// (γ = 45° and γ = 135° for the paper's geometry): `(π + β, 2π − β)`, `β = asin(b/h)`.
    pub fn fast_stroke_crank_rad(&self) -> (f64, f64) {
        let beta = self.ratio_b_h().asin();
        (PI + beta, 2.0 * PI - beta)
    }

    /// Glyph length `s` (m) from the pivot to the crank pin, Eq. 9.
    pub fn glyph_length_m(&self, theta_rad: f64) -> f64 {
        let (b, h) = (self.crank_radius_b_m, self.pivot_distance_h_m);
        (b * b + h * h + 2.0 * b * h * theta_rad.sin()).sqrt()
    }

    /// Fin yaw γ (rad, in (0, π)) at Eq. 9 crank angle θ.
    pub fn yaw_rad(&self, theta_rad: f64) -> f64 {
        let (b, h) = (self.crank_radius_b_m, self.pivot_distance_h_m);
        (h + b * theta_rad.sin()).atan2(-b * theta_rad.cos())
    }

    /// dγ/dθ (dimensionless) = `−b (b + h sin θ)/s²`.
    pub fn dyaw_dtheta(&self, theta_rad: f64) -> f64 {
        let (b, h) = (self.crank_radius_b_m, self.pivot_distance_h_m);
        let s2 = b * b + h * h + 2.0 * b * h * theta_rad.sin();
        -b * (b + h * theta_rad.sin()) / s2
    }

    /// d²γ/dθ² (1/rad) = `−b h (h² − b²) cos θ / s⁴`.
    pub fn d2yaw_dtheta2(&self, theta_rad: f64) -> f64 {
        let (b, h) = (self.crank_radius_b_m, self.pivot_distance_h_m);
        let s2 = b * b + h * h + 2.0 * b * h * theta_rad.sin();
        -b * h * (h * h - b * b) * theta_rad.cos() / (s2 * s2)
    }

    /// γ̇ exactly as Eq. 9 prints it, `ω (b/c) cos(θ + γ)`, with `c` taken as the glyph
    /// length `s` (kept to test that reading against the exact derivative).
    pub fn eq9_yaw_rate_rad_s(&self, theta_rad: f64, crank_rate_rad_s: f64) -> f64 {
        let gamma = self.yaw_rad(theta_rad);
        crank_rate_rad_s * self.crank_radius_b_m / self.glyph_length_m(theta_rad)
            * (theta_rad + gamma).cos()
    }
}
