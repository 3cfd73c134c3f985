//! `[model]` section of `configs/vehicle.toml`: which equations the plant integrates.
//!
//! Two profiles:
//! - `paper` (default): Costa et al. (2022) as printed wherever the print is explicit — Eq. 8
//!   and Eq. 14 for the fins (force ½ρv²A·Cn, v² the sum of the squares of Eq. 8's components,
//!   Cn = 1.1 on the power stroke and 0 otherwise, both fins' moments adding), the fins as a pure
//!   steering couple M_PF (§3.2: "the steering torque ... was added to the system"), Eq. 12 with
//!   its printed coupling terms and no Munk moment, Table 2's expressions, Eq. 13's tail forces.
//! - `corrected`: the physically more complete model — signed drag from the relative flow, the
//!   Cn(α) ramp of §2.1 below 40°, the fin's pitch projecting its area, the body's yaw rate in the
//!   fin's relative velocity, the fins' net surge/sway force on the body, Kirchhoff added-mass
//!   coupling with a Munk moment scaled by `[body] munk_moment_factor`.
//!
//! Where the print is ambiguous, each reading is a named key (optional: absent = the profile's
//! default). [`ModelParams::alternatives`] lists, for each key, the readings other than the
//! one in force, so the sweep can report what each does to the calibration cell.

use serde::Deserialize;

use super::params::ParamError;

/// Which model the plant integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Profile {
    /// The printed equations, each ambiguity a named reading.
    Paper,
    /// The physically more complete model (documented departures from the paper).
    Corrected,
}

/// Magnitude and sign of a blade element's normal force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FinForce {
    /// Eq. 14: |F| = ½ρv²A·Cn, v² = v_n² + v_s² of Eq. 8; the moment r·F opposes the fin's yaw
    /// stroke on both fins (§2.2: "the torques ... have the same sign, summed up").
    StrokeMagnitude,
    /// Drag on the normal velocity: F = ½ρv²A·Cn(α) opposing v_n (a fin the flow overtakes is
    /// pushed, not braked).
    SignedNormal,
}

/// Normal-force coefficient.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FinCn {
    /// §3.2: "C_n was set constant at 1.1 during the power strokes", whatever α.
    ConstantOnStroke,
    /// §2.1: 1.1 on 40°–140°, a sin² ramp to zero below 40° (the cited fit is not printed).
    AlphaRamp,
}

/// When a blade element produces force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FinGate {
    /// Phase 1 only (Table 1's power stroke), zero in phases 2–4 (§3.2: zero "during the
    /// recovery strokes", which are phases 2, 3 and 4 in §2.2).
    PowerStroke,
    /// Area projected by the pitch, sin φ (full in phase 1, partial while (un)feathering).
    PitchProjection,
}

/// The fins' added-mass moment (Eq. 5–7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FinAddedMass {
    /// Eq. 6–7, with the same gate as the normal force (a feathered plate moving in its own
    /// plane carries no added mass). Zero-mean over a beat.
    Gated,
    /// Left out (§3.2 describes only the normal forces in the multibody model).
    None,
}

/// What `c` is in Eq. 9's `γ̇ = ω (b/c) cos(θ + γ)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Eq9Rate {
    /// c = s, the glyph length: Eq. 9 is then the exact derivative of its own γ(θ).
    GlyphLength,
    /// c = h, the pivot distance (a constant): γ̇ is then not dγ/dt; used for the fin's flow
    /// velocity only (the kinematics stay exact).
    PivotDistance,
}

/// Fin chord layout (§3.1: "the outermost blade element is twice as broad as the innermost,
/// measuring 100 mm at its tip").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ChordLayout {
    /// A trapezoid, linear chord, 100 mm at the fin tip: element chords 44.4 / 66.7 / 88.9 mm.
    TrapezoidTip,
    /// Element chords 50 / 75 / 100 mm: the outermost element measures 100 mm.
    ElementChords,
}

/// Where on a blade element its velocity is evaluated and its force acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ElementRadius {
    /// The element's centre of mass (§3.2: "the relative velocity v ... was calculated in their
    /// respective centers of mass", the torque "multiplied by the distance of the blade-element
    /// center of mass from the fin yaw rotation axis"): a trapezoid element's centroid lies
    /// outward of its midpoint.
    Centroid,
    /// The element's midpoint (Eq. 1: "r is the distance from the base of the fin to the midpoint
    /// of a blade-element").
    Midpoint,
}

/// Added-mass coupling terms of Eq. 12.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coupling {
    /// As printed: `−Y_v̇ v r` (surge), `+X_u̇ u r` (sway), no Munk moment.
    Printed,
    /// Kirchhoff: `+Y_v̇ v r`, `−X_u̇ u r` and the Munk moment `(Y_v̇ − X_u̇) u v` scaled by
    /// `[body] munk_moment_factor`.
    Kirchhoff,
}

/// Which L Table 2 means in N_r|r| = ρ A_l c_D,l L³/16 (A_l = 2RL).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DampingLength {
    /// Each body its own length (§3.2: the loads of Eq. 12 are applied "to the individual
    /// bodies of the assembly").
    PerBody,
    /// The forebody with the whole robot's length (the single-hull cylinder of Fig. 11a); the
    /// tail links keep their own.
    BodyLength,
}

/// Eq. 13's thrust waveform (printed: a zero-mean sinusoid, which cannot propel the fish).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CaudalThrust {
    /// `K_T X cos²(φ − ϕ_tip)`: Eq. 13's amplitude, two peaks per beat, mean K_T X / 2.
    CosSquared,
    /// `K_T X |cos(φ − ϕ_tip)|`: the same peaks, mean 2 K_T X / π.
    AbsCos,
}

/// `[model]` as written in the file: the profile, and the paper profile's readings
/// (`[model.paper]`, every key explicit).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelParams {
    pub profile: Profile,
    pub paper: Readings,
}

/// The readings of the print used by the paper profile (`[model.paper]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Readings {
    pub fin_force: FinForce,
    pub fin_cn: FinCn,
    pub fin_gate: FinGate,
    pub fin_added_mass: FinAddedMass,
    /// Body yaw rate in the fin's relative velocity (`γ̇ − r` instead of Eq. 8's `γ̇`).
    pub fin_body_yaw_rate: bool,
    /// The fins' net surge and sway force applied to the body (false: a pure couple).
    pub fin_net_force: bool,
    pub eq9_rate: Eq9Rate,
    pub chord_layout: ChordLayout,
    pub element_radius: ElementRadius,
    pub coupling: Coupling,
    pub damping_length: DampingLength,
    pub caudal_thrust: CaudalThrust,
}

impl ModelParams {
    /// A profile with the paper profile's default readings.
    pub fn profile(profile: Profile) -> Self {
        ModelParams {
            profile,
            paper: ModelOptions::defaults(Profile::Paper).readings,
        }
    }

    /// Nothing to range-check (every key is an enum or a bool); kept for the section pattern.
    pub fn validate(&self, _section: &str) -> Result<(), ParamError> {
        Ok(())
    }

    /// The readings in force: `[model.paper]` for the paper profile, the corrected profile's
    /// fixed choices otherwise.
    pub fn resolve(&self) -> ModelOptions {
        match self.profile {
            Profile::Corrected => ModelOptions::defaults(Profile::Corrected),
            Profile::Paper => ModelOptions {
                profile: Profile::Paper,
                readings: self.paper,
            },
        }
    }
}

/// The readings in force (every key resolved).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModelOptions {
    pub profile: Profile,
    pub readings: Readings,
}

/// One alternative reading: the key, its value as written in the file, and the options with it.
#[derive(Debug, Clone, PartialEq)]
pub struct Alternative {
    pub key: &'static str,
    pub value: &'static str,
    pub params: ModelParams,
}

impl ModelOptions {
    /// The default readings of a profile.
    pub fn defaults(profile: Profile) -> Self {
        match profile {
            Profile::Paper => ModelOptions {
                profile,
                readings: Readings {
                    fin_force: FinForce::StrokeMagnitude,
                    fin_cn: FinCn::ConstantOnStroke,
                    fin_gate: FinGate::PowerStroke,
                    fin_added_mass: FinAddedMass::Gated,
                    fin_body_yaw_rate: false,
                    fin_net_force: false,
                    eq9_rate: Eq9Rate::GlyphLength,
                    chord_layout: ChordLayout::TrapezoidTip,
                    element_radius: ElementRadius::Centroid,
                    coupling: Coupling::Printed,
                    damping_length: DampingLength::PerBody,
                    caudal_thrust: CaudalThrust::CosSquared,
                },
            },
            Profile::Corrected => ModelOptions {
                profile,
                readings: Readings {
                    fin_force: FinForce::SignedNormal,
                    fin_cn: FinCn::AlphaRamp,
                    fin_gate: FinGate::PitchProjection,
                    fin_added_mass: FinAddedMass::Gated,
                    fin_body_yaw_rate: true,
                    fin_net_force: true,
                    eq9_rate: Eq9Rate::GlyphLength,
                    chord_layout: ChordLayout::TrapezoidTip,
                    element_radius: ElementRadius::Midpoint,
                    coupling: Coupling::Kirchhoff,
                    damping_length: DampingLength::PerBody,
                    caudal_thrust: CaudalThrust::CosSquared,
                },
            },
        }
    }
}

impl ModelParams {
    /// Every single-key alternative to the paper profile's readings (one key changed at a
    /// time); empty for the corrected profile, whose choices are fixed.
    pub fn alternatives(&self) -> Vec<Alternative> {
        if self.profile != Profile::Paper {
            return Vec::new();
        }
        let o = self.resolve();
        let mut out = Vec::new();
        let mut push = |key: &'static str, value: &'static str, f: &dyn Fn(&mut ModelParams)| {
            let mut p = self.clone();
            f(&mut p);
            if p.resolve() != o {
                out.push(Alternative {
                    key,
                    value,
                    params: p,
                });
            }
        };
        push("fin_force", "stroke_magnitude", &|p| {
            p.paper.fin_force = FinForce::StrokeMagnitude
        });
        push("fin_force", "signed_normal", &|p| {
            p.paper.fin_force = FinForce::SignedNormal
        });
        push("fin_cn", "constant_on_stroke", &|p| {
            p.paper.fin_cn = FinCn::ConstantOnStroke
        });
        push("fin_cn", "alpha_ramp", &|p| {
            p.paper.fin_cn = FinCn::AlphaRamp
        });
        push("fin_gate", "power_stroke", &|p| {
            p.paper.fin_gate = FinGate::PowerStroke
        });
        push("fin_gate", "pitch_projection", &|p| {
            p.paper.fin_gate = FinGate::PitchProjection
        });
        push("fin_added_mass", "gated", &|p| {
            p.paper.fin_added_mass = FinAddedMass::Gated
        });
        push("fin_added_mass", "none", &|p| {
            p.paper.fin_added_mass = FinAddedMass::None
        });
        push("fin_body_yaw_rate", "true", &|p| {
            p.paper.fin_body_yaw_rate = true
        });
        push("fin_body_yaw_rate", "false", &|p| {
            p.paper.fin_body_yaw_rate = false
        });
        push("fin_net_force", "true", &|p| p.paper.fin_net_force = true);
        push("fin_net_force", "false", &|p| p.paper.fin_net_force = false);
        push("eq9_rate", "glyph_length", &|p| {
            p.paper.eq9_rate = Eq9Rate::GlyphLength
        });
        push("eq9_rate", "pivot_distance", &|p| {
            p.paper.eq9_rate = Eq9Rate::PivotDistance
        });
        push("chord_layout", "trapezoid_tip", &|p| {
            p.paper.chord_layout = ChordLayout::TrapezoidTip
        });
        push("chord_layout", "element_chords", &|p| {
            p.paper.chord_layout = ChordLayout::ElementChords
        });
        push("element_radius", "centroid", &|p| {
            p.paper.element_radius = ElementRadius::Centroid
        });
        push("element_radius", "midpoint", &|p| {
            p.paper.element_radius = ElementRadius::Midpoint
        });
        push("coupling", "printed", &|p| {
            p.paper.coupling = Coupling::Printed
        });
        push("coupling", "kirchhoff", &|p| {
            p.paper.coupling = Coupling::Kirchhoff
        });
        push("damping_length", "per_body", &|p| {
            p.paper.damping_length = DampingLength::PerBody
        });
        push("damping_length", "body_length", &|p| {
            p.paper.damping_length = DampingLength::BodyLength
        });
        push("caudal_thrust", "cos_squared", &|p| {
            p.paper.caudal_thrust = CaudalThrust::CosSquared
        });
        push("caudal_thrust", "abs_cos", &|p| {
            p.paper.caudal_thrust = CaudalThrust::AbsCos
        });
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_apply_and_alternatives_change_one_key() {
        let mut p = ModelParams::profile(Profile::Paper);
        assert_eq!(p.resolve(), ModelOptions::defaults(Profile::Paper));
        p.paper.fin_cn = FinCn::AlphaRamp;
        assert_eq!(p.resolve().readings.fin_cn, FinCn::AlphaRamp);
        let alts = p.alternatives();
        // Twelve keys, each with exactly one other value.
        assert_eq!(alts.len(), 12);
        for a in &alts {
            let o = a.params.resolve();
            let base = p.resolve();
            let differing = [
                o.readings.fin_force != base.readings.fin_force,
                o.readings.fin_cn != base.readings.fin_cn,
                o.readings.fin_gate != base.readings.fin_gate,
                o.readings.fin_added_mass != base.readings.fin_added_mass,
                o.readings.fin_body_yaw_rate != base.readings.fin_body_yaw_rate,
                o.readings.fin_net_force != base.readings.fin_net_force,
                o.readings.eq9_rate != base.readings.eq9_rate,
                o.readings.chord_layout != base.readings.chord_layout,
                o.readings.element_radius != base.readings.element_radius,
                o.readings.coupling != base.readings.coupling,
                o.readings.damping_length != base.readings.damping_length,
                o.readings.caudal_thrust != base.readings.caudal_thrust,
            ];
            assert_eq!(differing.iter().filter(|d| **d).count(), 1, "{a:?}");
        }
        assert!(
            alts.iter()
                .any(|a| a.key == "fin_cn" && a.value == "constant_on_stroke")
        );
    }

    #[test]
    fn unknown_readings_are_rejected() {
        let good = crate::physics::params::DEFAULT_VEHICLE_TOML;
        let table: toml::Table = toml::from_str(good).expect("toml");
        let model = table["model"].clone();
        let p: ModelParams = model.clone().try_into().expect("shipped [model] parses");
        assert_eq!(p.profile, Profile::Paper);
        let bad = good.replace("fin_cn = \"constant_on_stroke\"", "fin_cn = \"bogus\"");
        let table: toml::Table = toml::from_str(&bad).expect("toml");
        let e = ModelParams::deserialize(table["model"].clone())
            .unwrap_err()
            .to_string();
        assert!(e.contains("bogus"), "{e}");
        let bad = good.replace("profile = \"paper\"", "profile = \"nope\"");
        let table: toml::Table = toml::from_str(&bad).expect("toml");
        assert!(ModelParams::deserialize(table["model"].clone()).is_err());
    }
}
