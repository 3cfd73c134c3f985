//! Blade-element hydrodynamics of the two pectoral fins (paper §2.1, §3.1–3.2, Eq. 1–8, 14).
//!
//! Geometry (§3.1, Fig. 8): each fin has span `L` = 90 mm — we read Fig. 8's "L = 90 mm" as the
//! fin span, three 30 mm blade elements — with a linear chord (constant taper, a trapezoid),
//! 100 mm at the tip, such that the outermost element's mean chord is twice the innermost's.
//! With the chord linear in r, the element mean chords are 44.4, 66.7 and 88.9 mm (root chord
//! 33.3 mm). `r` is measured from the fin base, which lies on the yaw axis (`root_offset_m`
//! shifts it); loads act at element midpoints (Eq. 1, §3.2).
//!
//! Frames: body x forward, y to port, z up. Following Eq. 8 and §3.2, the right (starboard)
//! fin B lies at body angle −γ and the left (port) fin F at π − γ; both are on shaft D and
//! turn together. On the power stroke of a forward-running motor (γ̇ > 0) B rows backward and F
//! forward, and both reactions yaw the body counter-clockwise: a positive moment, matching
//! `FinDirection::Port` = motor forward = positive yaw moment.
//!
//! Per element (subscripts B/F as Eq. 8, `ω_rel = γ̇ − r_body` includes the body's yaw rate):
//! `v_n = ω_rel r ∓ V sin γ`, `v_s = ±V cos γ`, `α = atan2(v_n, v_s)`, `v² = v_n² + v_s²`;
//! normal force (Eq. 4/14) `F_n = ½ ρ v² A Cn(α) sin φ` opposing `v_n` — the `sin φ` is the
//! element's projected area normal to its yaw motion, so a feathered fin (φ = 0) produces no
//! normal force and a perpendicular fin (φ = 90°, phase 1) the full Eq. 14 force, as §3.2
//! switches Cn between 1.1 and 0; added-mass force (Eq. 5–6)
//! `F_a = ρ π (c/2)² dl · r γ̈ · sin²φ` (the potential-flow added mass of a plate tilted by φ,
//! again zero when feathered). The body yaw moment (Eq. 7) is `Σ r (F_n sgn v_n + F_a)` over
//! both fins; the body's own yaw acceleration in the added-mass term is neglected
//! (|ṙ| ≪ |γ̈|).
//!
//! Forces along body x/y do *not* cancel in general: at V = 0 they do (B and F mirror each
//! other), but with V ≠ 0 the forward-moving fin meets faster water than the backward-moving
//! one (Eq. 8), so a net drag/sway remains; both are returned.

pub mod coefficient;

use serde::Deserialize;
use thiserror::Error;

use crate::physics::mechanism::FinKinematics;
use crate::physics::params::{ParamError, check_closed, check_open_closed};

/// Number of blade elements per fin (§3.1).
pub const ELEMENTS: usize = 3;

/// `[fin]` section of `configs/vehicle.toml`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FinParams {
    /// Fin span L (m), split in three equal blade elements. §3.1/Fig. 8: 0.090.
    pub span_m: f64,
    /// Chord at the fin tip (m). §3.1: 0.100.
    pub tip_chord_m: f64,
    /// Outermost over innermost element mean chord. §3.1: 2.
    pub outer_to_inner_chord_ratio: f64,
    /// Distance from the yaw axis to the fin base (m). §2.1 measures r from the fin base: 0.
    pub root_offset_m: f64,
    /// Yaw inertia of both fins, shaft D and the glyph output about the yaw axis (kg m²).
    pub structural_yaw_inertia_kg_m2: f64,
}

impl FinParams {
    /// Checks every value's range; the error names `section.key`, the value and the range.
    pub fn validate(&self, section: &str) -> Result<(), ParamError> {
        check_open_closed(section, "span_m", self.span_m, 0.0, 0.5, "m")?;
        check_open_closed(section, "tip_chord_m", self.tip_chord_m, 0.0, 0.5, "m")?;
        check_closed(
            section,
            "outer_to_inner_chord_ratio",
            self.outer_to_inner_chord_ratio,
            1.0,
            4.0,
            "",
        )?;
        check_closed(section, "root_offset_m", self.root_offset_m, 0.0, 0.3, "m")?;
        check_closed(
            section,
            "structural_yaw_inertia_kg_m2",
            self.structural_yaw_inertia_kg_m2,
            0.0,
            0.1,
            "kg m^2",
        )
    }
}

/// Fins that cannot be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FinError {
    #[error(transparent)]
    Param(#[from] ParamError),
}

/// One blade element (same on both fins).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BladeElement {
    /// Distance of the element midpoint from the yaw axis (m).
    pub radius_m: f64,
    /// Mean chord (m), the chord at the midpoint.
    pub chord_m: f64,
    /// Wetted (planform) area (m²).
    pub area_m2: f64,
    /// Added mass ρ π (c/2)² dl (kg), Eq. 5.
    pub added_mass_kg: f64,
}

/// Hydrodynamic loads of both fins on the body.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FinLoads {
    /// M_PF on the body (N m, + counter-clockwise), Eq. 7: normal + added-mass moments of
    /// both fins.
    pub yaw_moment_nm: f64,
    /// Net fin force along body x (N), both fins; zero at V = 0, not in general.
    pub surge_force_n: f64,
    /// Net fin force along body y (N, + to port), both fins.
    pub sway_force_n: f64,
    /// Hydrodynamic torque the crank must supply (N m, + resists a forward-running crank):
    /// `yaw_moment_nm × dγ/dθ`.
    pub crank_load_torque_nm: f64,
    /// Moment of element i (innermost first), both fins, normal + added mass (N m).
    pub per_element_moment_nm: [f64; ELEMENTS],
    /// Reaction on the body of the fins' own (structural) yaw inertia, `I_s γ̈` (N m). Not
    /// part of Eq. 7; zero-mean over a beat. Add it if the body model treats the fins as part
    /// of a rigid forebody.
    pub fin_inertia_reaction_nm: f64,
}

/// Both pectoral fins.
#[derive(Debug, Clone, PartialEq)]
pub struct Fins {
    elements: [BladeElement; ELEMENTS],
    density_kg_m3: f64,
    structural_yaw_inertia_kg_m2: f64,
}

impl Fins {
    /// Builds the blade elements from validated params (validates again, section `fin`).
    pub fn new(p: &FinParams, water_density_kg_m3: f64) -> Result<Self, FinError> {
        p.validate("fin")?;
        check_closed(
            "water",
            "density_kg_m3",
            water_density_kg_m3,
            950.0,
            1050.0,
            "kg/m^3",
        )?;
        let dl = p.span_m / ELEMENTS as f64;
        let q = p.outer_to_inner_chord_ratio;
        // Linear chord: c(L/6) = x, c(5L/6) = q x, c(L) = tip ⇒ x = tip / (1 + 1.25 (q − 1)).
        let inner = p.tip_chord_m / (1.0 + 1.25 * (q - 1.0));
        let slope_per_m = (q - 1.0) * inner / (2.0 * p.span_m / 3.0);
        let elements = std::array::from_fn(|i| {
            let local = (i as f64 + 0.5) * dl;
            let chord = inner + slope_per_m * (local - dl * 0.5);
            BladeElement {
                radius_m: p.root_offset_m + local,
                chord_m: chord,
                area_m2: chord * dl,
                added_mass_kg: water_density_kg_m3
                    * std::f64::consts::PI
                    * (0.5 * chord)
                    * (0.5 * chord)
                    * dl,
            }
        });
        Ok(Fins {
            elements,
            density_kg_m3: water_density_kg_m3,
            structural_yaw_inertia_kg_m2: p.structural_yaw_inertia_kg_m2,
        })
    }

    /// The blade elements, innermost first.
    pub fn elements(&self) -> &[BladeElement; ELEMENTS] {
        &self.elements
    }

    /// Structural yaw inertia of fins + shaft D (kg m²).
    pub fn structural_yaw_inertia_kg_m2(&self) -> f64 {
        self.structural_yaw_inertia_kg_m2
    }

    /// Added-mass yaw inertia of both fins at pitch φ (kg m²): `2 Σ m_a r² sin²φ`.
    pub fn added_yaw_inertia_kg_m2(&self, pitch_rad: f64) -> f64 {
        let s = pitch_rad.sin();
        2.0 * s
            * s
            * self
                .elements
                .iter()
                .map(|e| e.added_mass_kg * e.radius_m * e.radius_m)
                .sum::<f64>()
    }

    /// Cn(α): 1.1 on 40°–140°, `1.1 sin²((π/2) α/40°)` below 40°, symmetric
    /// (see [`coefficient`]).
    pub fn normal_force_coefficient(alpha_rad: f64) -> f64 {
        coefficient::normal_force_coefficient(alpha_rad)
    }

    /// Loads at this fin state for body surge speed `surge_m_s` and body yaw rate
    /// `yaw_rate_rad_s` (+ counter-clockwise). Non-finite inputs give non-finite outputs.
    pub fn loads(&self, kin: &FinKinematics, surge_m_s: f64, yaw_rate_rad_s: f64) -> FinLoads {
        let (sin_g, cos_g) = kin.yaw_rad.sin_cos();
        let sin_p = kin.pitch_rad.sin().max(0.0);
        let rel_rate = kin.yaw_rate_rad_s - yaw_rate_rad_s;
        let mut out = FinLoads::default();
        for (i, e) in self.elements.iter().enumerate() {
            let mut element_moment = 0.0;
            // side = −1: right fin B (backward-moving); side = +1: left fin F (forward-moving).
            for side in [-1.0_f64, 1.0] {
                let v_n = rel_rate * e.radius_m + side * surge_m_s * sin_g;
                let v_s = -side * surge_m_s * cos_g;
                let alpha = v_n.atan2(v_s);
                let v2 = v_n * v_n + v_s * v_s;
                let f_n = 0.5
                    * self.density_kg_m3
                    * v2
                    * e.area_m2
                    * coefficient::normal_force_coefficient(alpha)
                    * sin_p;
                let f_a = e.added_mass_kg * sin_p * sin_p * e.radius_m * kin.yaw_accel_rad_s2;
                // Force on the fin along its motion direction e_n: opposes v_n and γ̈
                // (f_n = 0 whenever v_n = 0, since then Cn(α = 0 or ±π) = 0).
                let f_along_en = -f_n * v_n.signum() - f_a;
                // e_n = (side·sin γ, side·cos γ) for F (side = +1) and B (side = −1).
                out.surge_force_n += f_along_en * side * sin_g;
                out.sway_force_n += f_along_en * side * cos_g;
                // Moment on the body: r e_s × f e_n = −r f (e_s × e_n = −ẑ on both fins).
                element_moment += -e.radius_m * f_along_en;
            }
            out.per_element_moment_nm[i] = element_moment;
            out.yaw_moment_nm += element_moment;
        }
        out.crank_load_torque_nm = out.yaw_moment_nm * kin.dyaw_dtheta;
        out.fin_inertia_reaction_nm = self.structural_yaw_inertia_kg_m2 * kin.yaw_accel_rad_s2;
        out
    }
}

#[cfg(test)]
pub(crate) mod tests;
