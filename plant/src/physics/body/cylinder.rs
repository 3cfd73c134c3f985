//! One rigid cylinder of the body chain with its Table 2 added-mass and damping coefficients,
//! and the per-body terms of Eq. 12 evaluated from the body's OWN local velocity.
//!
//! Body frame: origin at the cylinder's centre (= its centre of mass, uniform density), x along
//! the axis (forward), y to port. Velocity ν = (u, v, r) in that frame, relative to still water.
//!
//! Mass matrix (rigid + added, Table 2): diag(m + X_u̇, m + Y_v̇, I_z + N_ṙ) with
//! X_u̇ = 0.1 m, Y_v̇ = ρπR²L, N_ṙ = ρπR²L³/12.
//! Quadratic damping (Table 2): X_u|u| = ρ A_f c_D,f / 2 (A_f = πR²), Y_v|v| = ρ A_l c_D,l / 2,
//! N_r|r| = ρ A_l c_D,l L³ / 16 (A_l = 2RL), used exactly as the table prints them.
//!
//! Coupling terms ([`Coupling`], `[model] coupling`):
//! - `printed` (paper profile): Eq. 12 as printed, `m(u̇ − vr) = −X_u̇ u̇ − Y_v̇ v r …`,
//!   `m(v̇ + ur) = −Y_v̇ v̇ + X_u̇ u r …`, `I_z ṙ = −N_ṙ ṙ …`: the added-mass coupling terms with
//!   the printed signs and no Munk moment. (With neutral buoyancy Y_v̇ = m, so the surge coupling
//!   vanishes and the sway coupling is 0.9 m u r.) These terms do work (they are not the
//!   Kirchhoff ones), which is what the print says.
//! - `kirchhoff` (corrected profile): the Kirchhoff equations of a body in ideal fluid (Fossen
//!   2011, §6.4), `(m+X_u̇) u̇ − (m+Y_v̇) v r`, `(m+Y_v̇) v̇ + (m+X_u̇) u r` and the Munk moment
//!   `(Y_v̇ − X_u̇) u v`, which conserve kinetic energy; the Munk moment is scaled by
//!   `k_M ∈ [0, 1]` (`[body] munk_moment_factor`), 1 = ideal flow; real slender bodies lie in
//!   between, because the separated cross-flow carries part of the ideal-flow pressure field
//!   away.

use crate::physics::model::Coupling;

/// Hydrodynamic and inertial properties of one cylinder of the chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Length L (m).
    pub length_m: f64,
    /// Radius R (m).
    pub radius_m: f64,
    /// Rigid mass (kg): neutral buoyancy, ρπR²L.
    pub mass_kg: f64,
    /// Rigid yaw inertia about the centre (kg m²), solid cylinder m(3R² + L²)/12.
    pub inertia_kg_m2: f64,
    /// X_u̇ (kg), Table 2.
    pub added_mass_x_kg: f64,
    /// Y_v̇ (kg), Table 2.
    pub added_mass_y_kg: f64,
    /// N_ṙ (kg m²), Table 2.
    pub added_inertia_kg_m2: f64,
    /// X_u|u| (kg/m), Table 2.
    pub damping_x_kg_m: f64,
    /// Y_v|v| (kg/m), Table 2.
    pub damping_y_kg_m: f64,
    /// N_r|r| (kg m²), Table 2.
    pub damping_r_kg_m2: f64,
    /// Munk-moment factor k_M ∈ [0, 1] (Kirchhoff coupling only, see the module doc).
    pub munk_moment_factor: f64,
    /// Which added-mass coupling terms (see the module doc).
    pub coupling: Coupling,
}

impl Cylinder {
    /// Build from geometry and coefficients. Inputs are validated by the config loader.
    ///
    /// `axial_added_mass_ratio` is Table 2's 0.1 (X_u̇ = 0.1 m).
    pub fn new(
        length_m: f64,
        radius_m: f64,
        water_density_kg_m3: f64,
        drag_coefficient_axial: f64,
        drag_coefficient_lateral: f64,
        axial_added_mass_ratio: f64,
    ) -> Self {
        let rho = water_density_kg_m3;
        let (l, r) = (length_m, radius_m);
        let volume_m3 = std::f64::consts::PI * r * r * l;
        let mass_kg = rho * volume_m3;
        let frontal_area_m2 = std::f64::consts::PI * r * r;
        let lateral_area_m2 = 2.0 * r * l;
        Cylinder {
            length_m: l,
            radius_m: r,
            mass_kg,
            inertia_kg_m2: mass_kg * (3.0 * r * r + l * l) / 12.0,
            added_mass_x_kg: axial_added_mass_ratio * mass_kg,
            added_mass_y_kg: rho * volume_m3,
            added_inertia_kg_m2: rho * volume_m3 * l * l / 12.0,
            damping_x_kg_m: 0.5 * rho * frontal_area_m2 * drag_coefficient_axial,
            damping_y_kg_m: 0.5 * rho * lateral_area_m2 * drag_coefficient_lateral,
            damping_r_kg_m2: rho * lateral_area_m2 * drag_coefficient_lateral * l.powi(3) / 16.0,
            munk_moment_factor: 1.0,
            coupling: Coupling::Kirchhoff,
        }
    }

    /// Diagonal of the total (rigid + added) mass matrix: [m11 (kg), m22 (kg), m33 (kg m²)].
    pub fn mass_diagonal(&self) -> [f64; 3] {
        [
            self.mass_kg + self.added_mass_x_kg,
            self.mass_kg + self.added_mass_y_kg,
            self.inertia_kg_m2 + self.added_inertia_kg_m2,
        ]
    }

    /// Eq. 12 quadratic damping loads [X (N), Y (N), N (N m)] in the body frame for the body's
    /// own velocity ν = [u (m/s), v (m/s), r (rad/s)].
    pub fn damping_loads(&self, nu: [f64; 3]) -> [f64; 3] {
        [
            -self.damping_x_kg_m * nu[0] * nu[0].abs(),
            -self.damping_y_kg_m * nu[1] * nu[1].abs(),
            -self.damping_r_kg_m2 * nu[2] * nu[2].abs(),
        ]
    }

    /// Coriolis–centripetal vector C(ν)ν of rigid body plus added mass (see the module doc):
    /// the equations of motion are `M ν̇ + C(ν)ν = τ`. Kirchhoff with k_M = 1 does no work.
    pub fn coriolis(&self, nu: [f64; 3]) -> [f64; 3] {
        let [u, v, r] = nu;
        match self.coupling {
            Coupling::Kirchhoff => {
                let [m11, m22, _] = self.mass_diagonal();
                [
                    -m22 * v * r,
                    m11 * u * r,
                    self.munk_moment_factor * (m22 - m11) * u * v,
                ]
            }
            Coupling::Printed => [
                -(self.mass_kg - self.added_mass_y_kg) * v * r,
                (self.mass_kg - self.added_mass_x_kg) * u * r,
                0.0,
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table2_coefficients_for_a_known_cylinder() {
        let c = Cylinder::new(0.5, 0.06, 1000.0, 0.5, 1.0, 0.1);
        let vol = std::f64::consts::PI * 0.06 * 0.06 * 0.5;
        assert!((c.mass_kg - 1000.0 * vol).abs() < 1e-12);
        assert!((c.added_mass_x_kg - 0.1 * c.mass_kg).abs() < 1e-12);
        assert!((c.added_mass_y_kg - 1000.0 * vol).abs() < 1e-12);
        assert!((c.added_inertia_kg_m2 - 1000.0 * vol * 0.25 / 12.0).abs() < 1e-12);
        assert!((c.damping_y_kg_m - 0.5 * 1000.0 * 0.06).abs() < 1e-12);
        assert!((c.damping_r_kg_m2 - 1000.0 * 0.06 * 0.125 / 16.0).abs() < 1e-12);
    }

    #[test]
    fn coriolis_does_no_work() {
        // Kirchhoff form conserves kinetic energy: ν · C(ν)ν = 0.
        let c = Cylinder::new(0.5, 0.06, 1000.0, 0.5, 1.0, 0.1);
        for nu in [[0.3, -0.1, 0.7], [-1.0, 0.4, -0.2], [0.0, 2.0, 1.0]] {
            let cv = c.coriolis(nu);
            let power = nu[0] * cv[0] + nu[1] * cv[1] + nu[2] * cv[2];
            assert!(power.abs() < 1e-12, "power {power}");
        }
    }

    #[test]
    fn printed_coupling_has_the_printed_signs_and_no_munk_moment() {
        let c = Cylinder {
            coupling: Coupling::Printed,
            ..Cylinder::new(0.5, 0.06, 1000.0, 0.5, 1.0, 0.1)
        };
        let (u, v, r) = (0.3, -0.1, 0.7);
        let cv = c.coriolis([u, v, r]);
        // m(u̇ − vr) = −X_u̇ u̇ − Y_v̇ v r ⇒ C_x = −m v r + Y_v̇ v r.
        assert!((cv[0] - (-c.mass_kg * v * r + c.added_mass_y_kg * v * r)).abs() < 1e-12);
        // m(v̇ + ur) = −Y_v̇ v̇ + X_u̇ u r ⇒ C_y = m u r − X_u̇ u r.
        assert!((cv[1] - (c.mass_kg * u * r - c.added_mass_x_kg * u * r)).abs() < 1e-12);
        assert_eq!(cv[2], 0.0);
        // Unlike Kirchhoff, it does work.
        let power = u * cv[0] + v * cv[1] + r * cv[2];
        assert!(power.abs() > 1e-4, "power {power}");
    }

    #[test]
    fn damping_opposes_motion() {
        let c = Cylinder::new(0.1, 0.03, 1000.0, 0.5, 1.0, 0.1);
        let d = c.damping_loads([0.5, -0.2, 1.5]);
        assert!(d[0] < 0.0 && d[1] > 0.0 && d[2] < 0.0);
    }
}
