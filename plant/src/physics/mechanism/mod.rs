//! Pectoral-fin transmission kinematics: oscillating glyph for yaw γ (Eq. 9) and a 2-pin /
//! 4-slot Geneva drive for pitch φ (paper §2.2, §3.1, Table 1, Fig. 9).
//!
//! One crank revolution is one fin beat of four equal quarter-turns (Table 1), in the Eq. 9
//! crank frame θ (see [`glyph`]):
//!
//! | phase | θ (Eq. 9 frame) | yaw γ | pitch φ |
//! |---|---|---|---|
//! | 1 power (fast) | 225° → 315° | 45° → 135° | locked at 90° |
//! | 2 feathering | 315° → 45° | 135° → 108.4° | Geneva index 90° → 0° |
//! | 3 main recovery | 45° → 135° | 108.4° → 71.6° | locked at 0° |
//! | 4 unfeathering | 135° → 225° | 71.6° → 45° | Geneva index 0° → 90° |
//!
//! The Geneva pins sit at θ = 0 and θ = π (the middle of phases 2 and 4); the paper's
//! 108.5° / 71.5° are `atan(3)`-based values 108.43° / 71.57°, i.e. Table 1 rounded.
//!
//! The crank angle handed in is the encoder-side crank angle; `θ = crank + crank_offset`.
//! Kinematics are a pure function of θ, so a negative crank rate (motor reversed) runs the
//! same beat backwards: phases 4, 3, 2, 1, with the fast stroke sweeping γ 135° → 45° — the
//! mirrored stroke.
//!
//! Pitch φ = 90° means the fin plate is perpendicular to the horizontal plane (power), 0 means
//! feathered flat.

pub mod geneva;
pub mod glyph;

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use serde::Deserialize;
use thiserror::Error;

use crate::physics::params::{ParamError, check_closed, check_open_closed};
pub use geneva::Geneva;
pub use glyph::GlyphGeometry;

/// `[mechanism]` section of `configs/vehicle.toml`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MechanismParams {
    /// Full yaw oscillation of the glyph (deg). Paper §2.2: 90°.
    pub yaw_sweep_deg: f64,
    /// Slow-stroke over fast-stroke crank angle. Paper §2.2: 3.
    pub quick_return_ratio: f64,
    /// Glyph pivot distance `h` (m); `b = h sin(sweep/2)`. Assumed (the kinematics depend
    /// only on b/h).
    pub glyph_pivot_distance_m: f64,
    /// Geneva wheel slots. Paper §2.2: 4 (the only value consistent with Table 1).
    pub geneva_slots: u32,
    /// Geneva driver pins. Paper §2.2: 2.
    pub geneva_pins: u32,
    /// Eq. 9 crank angle at which the encoder-side crank angle reads zero (deg).
    pub crank_offset_deg: f64,
    /// Inertia of crank, glyph, Geneva wheels and gears about the crank axis (kg m²),
    /// excluding the fins (those are reflected through dγ/dθ).
    pub crank_inertia_kg_m2: f64,
}

impl MechanismParams {
    /// Checks every value's range; the error names `section.key`, the value and the range.
    pub fn validate(&self, section: &str) -> Result<(), ParamError> {
        check_open_closed(
            section,
            "yaw_sweep_deg",
            self.yaw_sweep_deg,
            0.0,
            170.0,
            "deg",
        )?;
        check_closed(
            section,
            "quick_return_ratio",
            self.quick_return_ratio,
            1.0,
            100.0,
            "",
        )?;
        check_open_closed(
            section,
            "glyph_pivot_distance_m",
            self.glyph_pivot_distance_m,
            0.0,
            0.2,
            "m",
        )?;
        if self.geneva_slots != 4 {
            return Err(ParamError::out_of_range(
                section,
                "geneva_slots",
                self.geneva_slots,
                "[4, 4] (Table 1's four equal phases need 4 slots)",
            ));
        }
        if self.geneva_pins != 2 {
            return Err(ParamError::out_of_range(
                section,
                "geneva_pins",
                self.geneva_pins,
                "[2, 2] (the fin trims twice per beat, §2.2)",
            ));
        }
        check_closed(
            section,
            "crank_offset_deg",
            self.crank_offset_deg,
            -360.0,
            360.0,
            "deg",
        )?;
        check_closed(
            section,
            "crank_inertia_kg_m2",
            self.crank_inertia_kg_m2,
            0.0,
            0.1,
            "kg m^2",
        )?;
        let expected = (180.0 + self.yaw_sweep_deg) / (180.0 - self.yaw_sweep_deg);
        if (self.quick_return_ratio - expected).abs() > 0.01 * expected {
            return Err(ParamError::inconsistent(
                section,
                "quick_return_ratio",
                self.quick_return_ratio,
                format!(
                    "a glyph sweeping {} deg has ratio (180 + sweep)/(180 - sweep) = {expected:.4}",
                    self.yaw_sweep_deg
                ),
            ));
        }
        Ok(())
    }
}

/// A mechanism that cannot be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MechanismError {
    #[error("glyph sweep {sweep_deg} deg must be in (0, 180) deg")]
    InvalidSweep { sweep_deg: f64 },
    #[error("glyph scale {scale_m} m must be positive and finite")]
    InvalidScale { scale_m: f64 },
    #[error(
        "quick-return ratio {ratio} does not match a {sweep_deg} deg glyph sweep (expected {expected:.4})"
    )]
    InconsistentQuickReturn {
        sweep_deg: f64,
        ratio: f64,
        expected: f64,
    },
    #[error(
        "a {sweep_deg} deg glyph sweep leaves a {power_deg:.2} deg power stroke, but a {slots}-slot Geneva dwells {dwell_deg:.2} deg"
    )]
    GenevaMismatch {
        sweep_deg: f64,
        power_deg: f64,
        slots: u32,
        dwell_deg: f64,
    },
    #[error(transparent)]
    Param(#[from] ParamError),
}

/// Phase of the fin beat (Table 1, Fig. 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BeatPhase {
    /// Phase 1: fast yaw stroke, pitch locked perpendicular.
    Power,
    /// Phase 2: slow yaw, pitch driven 90° → 0°.
    Feathering,
    /// Phase 3: slow yaw, pitch locked flat.
    Recovery,
    /// Phase 4: slow yaw, pitch driven 0° → 90°.
    Unfeathering,
}

/// Fin state from the crank state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FinKinematics {
    /// Fin yaw γ (rad), 45° → 135° on the power stroke (Table 1, Eq. 9).
    pub yaw_rad: f64,
    /// γ̇ (rad/s).
    pub yaw_rate_rad_s: f64,
    /// γ̈ (rad/s²).
    pub yaw_accel_rad_s2: f64,
    /// Pitch φ (rad): π/2 = perpendicular to the horizontal plane (power), 0 = feathered.
    pub pitch_rad: f64,
    /// φ̇ (rad/s).
    pub pitch_rate_rad_s: f64,
    /// dγ/dθ (dimensionless), the yaw-to-crank transmission ratio.
    pub dyaw_dtheta: f64,
    /// d²γ/dθ² (1/rad).
    pub d2yaw_dtheta2: f64,
    /// Beat phase at this crank angle.
    pub phase: BeatPhase,
    /// Glyph length over pivot distance, s/h: the factor between Eq. 9's γ̇ read with c = h
    /// and the exact γ̇ (c = s).
    pub glyph_length_over_pivot: f64,
}

/// γ̈ = g' θ̈ + g'' θ̇² (rad/s²): the one place it is computed, so a fin state re-evaluated at
/// another crank acceleration ([`FinKinematics::at_crank_accel`]) gives the same bits as
/// [`Mechanism::kinematics`].
fn yaw_accel(g1: f64, g2: f64, crank_rate_rad_s: f64, crank_accel_rad_s2: f64) -> f64 {
    g1 * crank_accel_rad_s2 + g2 * crank_rate_rad_s * crank_rate_rad_s
}

impl FinKinematics {
    /// The same fin state at crank rate `crank_rate_rad_s` (the one it was computed at) and
    /// crank acceleration `crank_accel_rad_s2`: only γ̈ depends on the acceleration.
    pub fn at_crank_accel(self, crank_rate_rad_s: f64, crank_accel_rad_s2: f64) -> FinKinematics {
        FinKinematics {
            yaw_accel_rad_s2: yaw_accel(
                self.dyaw_dtheta,
                self.d2yaw_dtheta2,
                crank_rate_rad_s,
                crank_accel_rad_s2,
            ),
            ..self
        }
    }
}

/// Glyph + Geneva, with the encoder-to-Eq. 9 crank offset.
#[derive(Debug, Clone, PartialEq)]
pub struct Mechanism {
    glyph: GlyphGeometry,
    geneva: Geneva,
    crank_offset_rad: f64,
    crank_inertia_kg_m2: f64,
    /// `glyph.fast_stroke_crank_rad()`, kept: [`Mechanism::kinematics`] needs it every call.
    fast_stroke_crank_rad: (f64, f64),
}

/// Wraps an angle into [0, 2π).
///
/// The same bits as `rem_euclid(TAU)` (the remainder is exact), without its `fmod` for angles
/// within one turn of the range: x itself on [0, 2π), x − 2π on [2π, 4π) (exact: Sterbenz),
/// and on (−2π, 0) the x + 2π that `rem_euclid` computes there.
pub fn wrap_tau(angle_rad: f64) -> f64 {
    let x = angle_rad;
    if (0.0..TAU).contains(&x) {
        return x;
    }
    if (TAU..2.0 * TAU).contains(&x) {
        let w = x - TAU;
        return if w >= TAU { 0.0 } else { w };
    }
    if x > -TAU && x < 0.0 {
        let w = x + TAU;
        return if w >= TAU { 0.0 } else { w };
    }
    let w = x.rem_euclid(TAU);
    if w >= TAU { 0.0 } else { w }
}

/// Wraps an angle into [−π, π).
fn wrap_pi(angle_rad: f64) -> f64 {
    wrap_tau(angle_rad + PI) - PI
}

impl Mechanism {
    /// Builds the mechanism from validated params (validates again, section `mechanism`).
    pub fn new(p: &MechanismParams) -> Result<Self, MechanismError> {
        p.validate("mechanism")?;
        let glyph = GlyphGeometry::from_sweep_and_ratio(
            p.yaw_sweep_deg.to_radians(),
            p.quick_return_ratio,
            p.glyph_pivot_distance_m,
        )?;
        let geneva = Geneva::new(p.geneva_slots);
        let power = PI - glyph.sweep_rad();
        let dwell = PI - 2.0 * geneva.engagement_half_angle_rad();
        if (power - dwell).abs() > 0.5_f64.to_radians() {
            return Err(MechanismError::GenevaMismatch {
                sweep_deg: p.yaw_sweep_deg,
                power_deg: power.to_degrees(),
                slots: p.geneva_slots,
                dwell_deg: dwell.to_degrees(),
            });
        }
        Ok(Mechanism {
            glyph,
            geneva,
            crank_offset_rad: p.crank_offset_deg.to_radians(),
            crank_inertia_kg_m2: p.crank_inertia_kg_m2,
            fast_stroke_crank_rad: glyph.fast_stroke_crank_rad(),
        })
    }

    /// The glyph geometry.
    pub fn glyph(&self) -> &GlyphGeometry {
        &self.glyph
    }

    /// Inertia of the mechanism (without fins) about the crank axis (kg m²).
    pub fn crank_inertia_kg_m2(&self) -> f64 {
        self.crank_inertia_kg_m2
    }

    /// Eq. 9 crank angle θ in [0, 2π) for an encoder-side crank angle.
    pub fn eq9_theta_rad(&self, crank_rad: f64) -> f64 {
        wrap_tau(crank_rad + self.crank_offset_rad)
    }

    fn encoder_side_rad(&self, theta_rad: f64) -> f64 {
        wrap_tau(theta_rad - self.crank_offset_rad)
    }

    /// Pitch φ (rad), dφ/dθ and the phase at Eq. 9 angle θ.
    fn pitch(&self, theta: f64) -> (f64, f64, BeatPhase) {
        let (p_start, p_end) = self.fast_stroke_crank_rad;
        let a = self.geneva.engagement_half_angle_rad();
        let half_index = 0.5 * self.geneva.index_rad();
        let u_feather = wrap_pi(theta - (p_end + a));
        if u_feather.abs() <= a {
            let (beta, dbeta) = self.geneva.wheel_angle_and_ratio(u_feather);
            return (
                (half_index - beta).clamp(0.0, FRAC_PI_2),
                -dbeta,
                BeatPhase::Feathering,
            );
        }
        let u_unfeather = wrap_pi(theta - (p_start - a));
        if u_unfeather.abs() <= a {
            let (beta, dbeta) = self.geneva.wheel_angle_and_ratio(u_unfeather);
            return (
                (half_index + beta).clamp(0.0, FRAC_PI_2),
                dbeta,
                BeatPhase::Unfeathering,
            );
        }
        if theta > p_start && theta < p_end {
            (FRAC_PI_2, 0.0, BeatPhase::Power)
        } else {
            (0.0, 0.0, BeatPhase::Recovery)
        }
    }

    /// Fin kinematics from crank angle (rad, any real: wraps), rate and acceleration
    /// (sign = motor direction). Non-finite inputs give non-finite outputs; the caller checks.
    pub fn kinematics(
        &self,
        crank_rad: f64,
        crank_rate_rad_s: f64,
        crank_accel_rad_s2: f64,
    ) -> FinKinematics {
        let theta = self.eq9_theta_rad(crank_rad);
        let g1 = self.glyph.dyaw_dtheta(theta);
        let g2 = self.glyph.d2yaw_dtheta2(theta);
        let (pitch, dpitch, phase) = self.pitch(theta);
        FinKinematics {
            yaw_rad: self.glyph.yaw_rad(theta),
            yaw_rate_rad_s: g1 * crank_rate_rad_s,
            yaw_accel_rad_s2: yaw_accel(g1, g2, crank_rate_rad_s, crank_accel_rad_s2),
            pitch_rad: pitch,
            pitch_rate_rad_s: dpitch * crank_rate_rad_s,
            dyaw_dtheta: g1,
            d2yaw_dtheta2: g2,
            phase,
            glyph_length_over_pivot: self.glyph.glyph_length_m(theta)
                / self.glyph.pivot_distance_h_m,
        }
    }

    /// Crank angle (encoder side, rad in [0, 2π)) where the daemon should park: the middle of
    /// phase 3, where the fin is feathered flat, the Geneva wheel is locked (pitch at rest)
    /// and a 45° crank error either way still leaves the fin flat (θ = 90° in the Eq. 9 frame).
    pub fn parking_crank_rad(&self) -> f64 {
        let [_, _, recovery, unfeather] = self.phase_boundaries_crank_rad();
        let mut span = wrap_tau(unfeather - recovery);
        if span == 0.0 {
            span = TAU;
        }
        wrap_tau(recovery + 0.5 * span)
    }

    /// Encoder-side crank angles (rad in [0, 2π)) where phases 1, 2, 3, 4 of Table 1 begin
    /// when the motor runs forward (θ̇ > 0).
    pub fn phase_boundaries_crank_rad(&self) -> [f64; 4] {
        let (p_start, p_end) = self.glyph.fast_stroke_crank_rad();
        let two_a = 2.0 * self.geneva.engagement_half_angle_rad();
        [
            self.encoder_side_rad(p_start),
            self.encoder_side_rad(p_end),
            self.encoder_side_rad(p_end + two_a),
            self.encoder_side_rad(p_start - two_a),
        ]
    }
}

#[cfg(test)]
pub(crate) mod tests;
