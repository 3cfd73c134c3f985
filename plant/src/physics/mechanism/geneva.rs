//! External Geneva drive with 2 pins and 4 slots driving fin pitch φ (paper §2.2, Fig. 5b).
//!
//! Standard Geneva law: with `n` slots, `λ = R/C = sin(π/n)` (pin radius over centre
//! distance) and the driver angle `u` measured from the line of centres, a pin is engaged for
//! `|u| ≤ a = π/2 − π/n` (45° for n = 4) and the wheel angle is
//! `β(u) = atan2(λ sin u, 1 − λ cos u)`, running from −π/n to +π/n (a 90° index) with zero
//! speed at both ends (`dβ/du = λ (cos u − λ)/(1 − 2λ cos u + λ²)`).
//!
//! Two pins 180° apart give two 90° indexes per crank turn (phases 2 and 4 of Table 1) and two
//! 90° dwells (phases 1 and 3) where the wheel is locked.
//!
//! Pitch output: the wheel always advances the same way, and the bevel/gear train to fin shaft
//! D is 1:1, so the fin shaft turns 90° per index, 180° per beat. The fin is modelled as a flat
//! plate, which is the same plate after a half-turn, so its *pitch* (angle of the plate to the
//! horizontal plane) is the shaft angle folded into [0°, 90°]: index 1 takes it 90° → 0°
//! (feathering), index 2 takes it 0° → 90° (unfeathering), as Table 1 states.

use std::f64::consts::PI;

/// Geneva wheel of `slots` slots (pins are fixed at two, 180° apart).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geneva {
    slots: u32,
}

impl Geneva {
    /// A Geneva wheel with `slots` slots (caller validates `slots >= 3`).
    pub fn new(slots: u32) -> Self {
        Geneva { slots }
    }

    /// Half of the driver angle during which a pin is engaged: `π/2 − π/n` (rad).
    pub fn engagement_half_angle_rad(&self) -> f64 {
        0.5 * PI - PI / f64::from(self.slots)
    }

    /// Wheel index per engagement: `2π/n` (rad).
    pub fn index_rad(&self) -> f64 {
        2.0 * PI / f64::from(self.slots)
    }

    fn lambda(&self) -> f64 {
        (PI / f64::from(self.slots)).sin()
    }

    /// Wheel angle β (rad, in [−π/n, π/n]) and dβ/du for driver angle `u` within
    /// `[−a, a]` (clamped there).
    pub fn wheel_angle_and_ratio(&self, u_rad: f64) -> (f64, f64) {
        let a = self.engagement_half_angle_rad();
        let u = u_rad.clamp(-a, a);
        let l = self.lambda();
        let beta = (l * u.sin()).atan2(1.0 - l * u.cos());
        let ratio = l * (u.cos() - l) / (1.0 - 2.0 * l * u.cos() + l * l);
        (beta, ratio)
    }
}
