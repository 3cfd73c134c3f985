//! The forebody + three-tail-link chain with prescribed internal motion: kinematics of every
//! body from the tail crank angle, and the assembled equations of motion (derivation in the
//! [`crate::physics::body`] module doc).

use super::cylinder::Cylinder;
use crate::physics::tail::{CaudalLoads, TailShape};

/// Pose of every body relative to the forebody frame, with derivatives w.r.t. the tail crank
/// angle φ. Index 0 is the forebody (fixed at the origin), 1..=3 the tail links.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChainPose {
    /// Body centre ρ_i in the forebody frame (m).
    pub centre_m: [[f64; 2]; 4],
    /// dρ_i/dφ (m/rad).
    pub dcentre_dphi: [[f64; 2]; 4],
    /// d²ρ_i/dφ² (m/rad²).
    pub d2centre_dphi2: [[f64; 2]; 4],
    /// Body angle β_i to the forebody axis (rad).
    pub angle_rad: [f64; 4],
    /// sin β_i.
    pub sin_angle: [f64; 4],
    /// cos β_i.
    pub cos_angle: [f64; 4],
    /// dβ_i/dφ.
    pub dangle_dphi: [f64; 4],
    /// d²β_i/dφ².
    pub d2angle_dphi2: [f64; 4],
    /// Caudal joint (end of link 3) in the forebody frame (m).
    pub caudal_joint_m: [f64; 2],
    /// d(caudal joint)/dφ (m/rad).
    pub dcaudal_dphi: [f64; 2],
}

/// How the tail crank DOF is treated in the solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TailDof {
    /// Crank acceleration imposed (constant-frequency sweep): the torque it needs is reported.
    Prescribed { accel_rad_s2: f64 },
    /// Crank driven by a gearmotor with reflected inertia (kg m²) and output torque (N m).
    Driven { inertia_kg_m2: f64, torque_nm: f64 },
}

/// Loads other than the chain's own hydrodynamics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ExternalLoads {
    /// Force x, y (N) and moment (N m) on the forebody, forebody frame, about its centre
    /// (the pectoral fins: surge force and M_PF of Eq. 7).
    pub forebody: [f64; 3],
    /// Caudal-fin loads of Eq. 13 (forces at the caudal joint in the forebody frame, moment on
    /// link 3).
    pub caudal: CaudalLoads,
}

/// Result of one evaluation of the equations of motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainAccel {
    /// [u̇ (m/s²), v̇ (m/s²), ṙ (rad/s²)] of the forebody frame.
    pub body_accel: [f64; 3],
    /// Tail crank acceleration φ̈ (rad/s²).
    pub tail_accel_rad_s2: f64,
    /// Torque (N m) the crank shaft delivers to the tail (cams, links, caudal fin): the load
    /// seen by the tail motor, rotor inertia excluded.
    pub tail_shaft_torque_nm: f64,
}

/// The four-body chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Forebody then tail links 1..=3.
    pub bodies: [Cylinder; 4],
}

impl ChainPose {
    /// Whether body 0 (the forebody) sits at the origin of the forebody frame, unrotated and
    /// not moving with the crank, as [`Chain::pose`] always puts it.
    pub fn forebody_is_the_reference(&self) -> bool {
        self.centre_m[0] == [0.0; 2]
            && self.dcentre_dphi[0] == [0.0; 2]
            && self.d2centre_dphi2[0] == [0.0; 2]
            && self.sin_angle[0] == 0.0
            && self.cos_angle[0] == 1.0
            && self.dangle_dphi[0] == 0.0
            && self.d2angle_dphi2[0] == 0.0
    }
}

impl Chain {
    /// Total rigid mass (kg).
    pub fn mass_kg(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass_kg).sum()
    }

    /// Poses from the tail shape (link angles at the crank angle).
    pub fn pose(&self, tail: &TailShape) -> ChainPose {
        let mut p = ChainPose {
            cos_angle: [1.0; 4],
            ..ChainPose::default()
        };
        let mut joint = [-0.5 * self.bodies[0].length_m, 0.0];
        let mut djoint = [0.0; 2];
        let mut d2joint = [0.0; 2];
        for j in 0..3 {
            let i = j + 1;
            let (b, b1, b2) = (
                tail.angle_rad[j],
                tail.dangle_dphi[j],
                tail.d2angle_dphi2[j],
            );
            let (s, c) = b.sin_cos();
            let e = [c, s];
            let de = [-s * b1, c * b1];
            let d2e = [-c * b1 * b1 - s * b2, -s * b1 * b1 + c * b2];
            let l = self.bodies[i].length_m;
            for k in 0..2 {
                p.centre_m[i][k] = joint[k] - 0.5 * l * e[k];
                p.dcentre_dphi[i][k] = djoint[k] - 0.5 * l * de[k];
                p.d2centre_dphi2[i][k] = d2joint[k] - 0.5 * l * d2e[k];
                joint[k] -= l * e[k];
                djoint[k] -= l * de[k];
                d2joint[k] -= l * d2e[k];
            }
            p.angle_rad[i] = b;
            p.sin_angle[i] = s;
            p.cos_angle[i] = c;
            p.dangle_dphi[i] = b1;
            p.d2angle_dphi2[i] = b2;
        }
        p.caudal_joint_m = joint;
        p.dcaudal_dphi = djoint;
        p
    }

    /// Centre of mass of the whole chain in the forebody frame (m).
    pub fn centre_of_mass_m(&self, pose: &ChainPose) -> [f64; 2] {
        let m = self.mass_kg();
        let mut c = [0.0; 2];
        for (i, b) in self.bodies.iter().enumerate() {
            c[0] += b.mass_kg * pose.centre_m[i][0] / m;
            c[1] += b.mass_kg * pose.centre_m[i][1] / m;
        }
        c
    }

    /// Body-frame velocity ν_i = (u_i, v_i, r_i) of body `i` for forebody velocity `xi` and tail
    /// crank rate `phi_rate` (the kinematic map ν_i = A_i ξ + B_i φ̇).
    pub fn body_velocity(
        &self,
        pose: &ChainPose,
        i: usize,
        xi: [f64; 3],
        phi_rate: f64,
    ) -> [f64; 3] {
        let (rho, drho) = (pose.centre_m[i], pose.dcentre_dphi[i]);
        let w = [
            xi[0] - xi[2] * rho[1] + drho[0] * phi_rate,
            xi[1] + xi[2] * rho[0] + drho[1] * phi_rate,
        ];
        let (s, c) = (pose.sin_angle[i], pose.cos_angle[i]);
        [
            c * w[0] + s * w[1],
            -s * w[0] + c * w[1],
            xi[2] + pose.dangle_dphi[i] * phi_rate,
        ]
    }

    /// Equations of motion (virtual power over the chain, see [`crate::physics::body`]):
    /// forebody-frame accelerations and the tail crank's acceleration / shaft torque.
    /// Returns `None` only if the mass matrix is not positive definite (non-finite state).
    pub fn accelerations(
        &self,
        pose: &ChainPose,
        xi: [f64; 3],
        phi_rate: f64,
        ext: &ExternalLoads,
        tail: TailDof,
    ) -> Option<ChainAccel> {
        let shortcut = pose.forebody_is_the_reference();
        self.accelerations_with(pose, xi, phi_rate, ext, tail, shortcut)
    }

    /// [`Chain::accelerations`], with the forebody's share taken as its mass diagonal and
    /// loads (`forebody_shortcut`, for a pose where it is the reference) or by the general step.
    #[allow(clippy::needless_range_loop)] // index form mirrors the matrix algebra
    fn accelerations_with(
        &self,
        pose: &ChainPose,
        xi: [f64; 3],
        phi_rate: f64,
        ext: &ExternalLoads,
        tail: TailDof,
        forebody_shortcut: bool,
    ) -> Option<ChainAccel> {
        let mut mass = [[0.0f64; 4]; 4];
        let mut rhs = [0.0f64; 4];
        let mut first = 0;
        if forebody_shortcut {
            // The forebody's frame is the reference: G₀ = [I | 0], ν₀ = ξ and no
            // velocity-product term, so its share is its mass diagonal and its own loads —
            // what the general step below computes for it, without the products by 0 and 1
            // (`forebody_shortcut_gives_the_bits_of_the_general_step`).
            let body = &self.bodies[0];
            let md = body.mass_diagonal();
            let damp = body.damping_loads(xi);
            let cor = body.coriolis(xi);
            for k in 0..3 {
                mass[k][k] = md[k];
                rhs[k] = damp[k] - cor[k] - md[k] * 0.0;
            }
            first = 1;
        }
        for (i, body) in self.bodies.iter().enumerate().skip(first) {
            let rho = pose.centre_m[i];
            let drho = pose.dcentre_dphi[i];
            let d2rho = pose.d2centre_dphi2[i];
            let (s, c) = (pose.sin_angle[i], pose.cos_angle[i]);
            let beta_rate = pose.dangle_dphi[i] * phi_rate;
            let rho_rate = [drho[0] * phi_rate, drho[1] * phi_rate];
            let w = [
                xi[0] - xi[2] * rho[1] + rho_rate[0],
                xi[1] + xi[2] * rho[0] + rho_rate[1],
            ];
            let nu = [c * w[0] + s * w[1], -s * w[0] + c * w[1], xi[2] + beta_rate];
            // Jacobian G_i = [A_i | B_i] (3 × 4).
            let g = [
                [c, s, -c * rho[1] + s * rho[0], c * drho[0] + s * drho[1]],
                [-s, c, s * rho[1] + c * rho[0], -s * drho[0] + c * drho[1]],
                [0.0, 0.0, 1.0, pose.dangle_dphi[i]],
            ];
            // Velocity-product part of ν̇_i (everything but G_i [ξ̇; φ̈]).
            let phi2 = phi_rate * phi_rate;
            let gx = -xi[2] * rho_rate[1] + d2rho[0] * phi2 + beta_rate * w[1];
            let gy = xi[2] * rho_rate[0] + d2rho[1] * phi2 - beta_rate * w[0];
            let cvec = [
                c * gx + s * gy,
                -s * gx + c * gy,
                pose.d2angle_dphi2[i] * phi2,
            ];
            let md = body.mass_diagonal();
            let damp = body.damping_loads(nu);
            let cor = body.coriolis(nu);
            let e = [
                damp[0] - cor[0] - md[0] * cvec[0],
                damp[1] - cor[1] - md[1] * cvec[1],
                damp[2] - cor[2] - md[2] * cvec[2],
            ];
            for a in 0..4 {
                for k in 0..3 {
                    rhs[a] += g[k][a] * e[k];
                }
                for b in a..4 {
                    let mut sum = 0.0;
                    for k in 0..3 {
                        sum += g[k][a] * md[k] * g[k][b];
                    }
                    mass[a][b] += sum;
                }
            }
        }
        for a in 0..4 {
            for b in 0..a {
                mass[a][b] = mass[b][a];
            }
        }
        // External loads.
        rhs[0] += ext.forebody[0];
        rhs[1] += ext.forebody[1];
        rhs[2] += ext.forebody[2];
        let p = pose.caudal_joint_m;
        let dp = pose.dcaudal_dphi;
        let (fx, fy) = (ext.caudal.thrust_n, ext.caudal.lateral_n);
        rhs[0] += fx;
        rhs[1] += fy;
        rhs[2] += p[0] * fy - p[1] * fx + ext.caudal.moment_nm;
        rhs[3] += dp[0] * fx + dp[1] * fy + pose.dangle_dphi[3] * ext.caudal.moment_nm;

        match tail {
            TailDof::Prescribed { accel_rad_s2 } => {
                let m3 = [
                    [mass[0][0], mass[0][1], mass[0][2]],
                    [mass[1][0], mass[1][1], mass[1][2]],
                    [mass[2][0], mass[2][1], mass[2][2]],
                ];
                let coupling = [mass[0][3], mass[1][3], mass[2][3]];
                let r3 = [
                    rhs[0] - coupling[0] * accel_rad_s2,
                    rhs[1] - coupling[1] * accel_rad_s2,
                    rhs[2] - coupling[2] * accel_rad_s2,
                ];
                let acc = cholesky_solve(m3, r3)?;
                let shaft = coupling[0] * acc[0]
                    + coupling[1] * acc[1]
                    + coupling[2] * acc[2]
                    + mass[3][3] * accel_rad_s2
                    - rhs[3];
                Some(ChainAccel {
                    body_accel: [acc[0], acc[1], acc[2]],
                    tail_accel_rad_s2: accel_rad_s2,
                    tail_shaft_torque_nm: shaft,
                })
            }
            TailDof::Driven {
                inertia_kg_m2,
                torque_nm,
            } => {
                let mut m4 = mass;
                m4[3][3] += inertia_kg_m2;
                let mut r4 = rhs;
                r4[3] += torque_nm;
                let acc = cholesky_solve4(&m4, &r4)?;
                Some(ChainAccel {
                    body_accel: [acc[0], acc[1], acc[2]],
                    tail_accel_rad_s2: acc[3],
                    tail_shaft_torque_nm: torque_nm - inertia_kg_m2 * acc[3],
                })
            }
        }
    }
}

/// A diagonal element of the Cholesky factor: `√sum`, or `None` where [`cholesky_solve`]
/// rejects the matrix.
fn pivot(sum: f64) -> Option<f64> {
    if sum > 0.0 && sum.is_finite() {
        Some(sum.sqrt())
    } else {
        None
    }
}

/// [`cholesky_solve`] for 4 × 4, written out: the same operations in the same order, so the
/// same bits (`cholesky_solve4_gives_the_bits_of_the_generic_solve`), without the loops the
/// compiler leaves in the generic one (the chain's solve is a tenth of a lockstep run).
/// Reads the lower triangle, as the generic one does.
pub fn cholesky_solve4(m: &[[f64; 4]; 4], b: &[f64; 4]) -> Option<[f64; 4]> {
    let l00 = pivot(m[0][0])?;
    let l10 = m[1][0] / l00;
    let l11 = pivot(m[1][1] - l10 * l10)?;
    let l20 = m[2][0] / l00;
    let l21 = (m[2][1] - l20 * l10) / l11;
    let l22 = pivot(m[2][2] - l20 * l20 - l21 * l21)?;
    let l30 = m[3][0] / l00;
    let l31 = (m[3][1] - l30 * l10) / l11;
    let l32 = (m[3][2] - l30 * l20 - l31 * l21) / l22;
    let l33 = pivot(m[3][3] - l30 * l30 - l31 * l31 - l32 * l32)?;
    let y0 = b[0] / l00;
    let y1 = (b[1] - l10 * y0) / l11;
    let y2 = (b[2] - l20 * y0 - l21 * y1) / l22;
    let y3 = (b[3] - l30 * y0 - l31 * y1 - l32 * y2) / l33;
    let x3 = y3 / l33;
    let x2 = (y2 - l32 * x3) / l22;
    let x1 = (y1 - l21 * x2 - l31 * x3) / l11;
    let x0 = (y0 - l10 * x1 - l20 * x2 - l30 * x3) / l00;
    Some([x0, x1, x2, x3])
}

/// Solve `m x = b` for a symmetric positive-definite `m` (Cholesky, `m = L Lᵀ`).
/// `None` if `m` is not positive definite (or not finite).
#[allow(clippy::needless_range_loop)] // index form mirrors the matrix algebra
pub fn cholesky_solve<const N: usize>(m: [[f64; N]; N], b: [f64; N]) -> Option<[f64; N]> {
    let mut l = [[0.0f64; N]; N];
    for i in 0..N {
        for j in 0..=i {
            let mut sum = m[i][j];
            for k in 0..j {
                sum -= l[i][k] * l[j][k];
            }
            if i == j {
                if !(sum > 0.0 && sum.is_finite()) {
                    return None;
                }
                l[i][i] = sum.sqrt();
            } else {
                l[i][j] = sum / l[j][j];
            }
        }
    }
    let mut y = [0.0f64; N];
    for i in 0..N {
        let mut sum = b[i];
        for k in 0..i {
            sum -= l[i][k] * y[k];
        }
        y[i] = sum / l[i][i];
    }
    let mut x = [0.0f64; N];
    for i in (0..N).rev() {
        let mut sum = y[i];
        for k in i + 1..N {
            sum -= l[k][i] * x[k];
        }
        x[i] = sum / l[i][i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::integrator::rk4_step;
    use crate::physics::tail::TailWave;

    use crate::physics::model::Coupling;
    use crate::physics::params::VehicleParams;
    use crate::physics::vehicle::Vehicle;

    /// The shipped vehicle's tail wave (configs/vehicle.toml).
    fn shipped_wave(p: &VehicleParams) -> TailWave {
        TailWave::from_wave(
            p.body.tail_link_lengths_m,
            p.tail.tip_amplitude_m,
            p.tail.wavelength_m,
            p.tail.envelope_exponent,
        )
        .expect("wave")
    }

    /// The shipped vehicle's chain (configs/vehicle.toml: geometry, masses, added masses) with
    /// the damping removed and the given added-mass coupling (Munk factor 1 for Kirchhoff: the
    /// ideal fluid).
    fn shipped_undamped_chain(coupling: Coupling) -> (Chain, TailWave) {
        let p = VehicleParams::default_vehicle().expect("shipped vehicle");
        let mut chain = Vehicle::new(&p).expect("vehicle").chain().clone();
        for c in &mut chain.bodies {
            c.damping_x_kg_m = 0.0;
            c.damping_y_kg_m = 0.0;
            c.damping_r_kg_m2 = 0.0;
            c.coupling = coupling;
            c.munk_moment_factor = 1.0;
        }
        (chain, shipped_wave(&p))
    }

    fn undamped_chain() -> Chain {
        shipped_undamped_chain(Coupling::Kirchhoff).0
    }

    /// World-frame linear momentum and angular momentum about the world origin (rigid + added).
    fn momentum(chain: &Chain, pose: &ChainPose, s: &[f64; 7], phi_rate: f64) -> [f64; 3] {
        let (x, y, psi) = (s[0], s[1], s[2]);
        let mut out = [0.0; 3];
        for i in 0..4 {
            let nu = chain.body_velocity(pose, i, [s[3], s[4], s[5]], phi_rate);
            let md = chain.bodies[i].mass_diagonal();
            let pb = [md[0] * nu[0], md[1] * nu[1]];
            let (si, ci) = (psi + pose.angle_rad[i]).sin_cos();
            let pw = [ci * pb[0] - si * pb[1], si * pb[0] + ci * pb[1]];
            let (sp, cp) = psi.sin_cos();
            let rho = pose.centre_m[i];
            let xi = [x + cp * rho[0] - sp * rho[1], y + sp * rho[0] + cp * rho[1]];
            out[0] += pw[0];
            out[1] += pw[1];
            out[2] += xi[0] * pw[1] - xi[1] * pw[0] + md[2] * nu[2];
        }
        out
    }

    /// Momentum (world x, y, angular about the origin) before and after 2 s of an undamped,
    /// unforced chain whose tail beats at 2 Hz, from a moving, turning start.
    fn momentum_drift(coupling: Coupling) -> ([f64; 3], [f64; 3], f64) {
        let (chain, wave) = shipped_undamped_chain(coupling);
        let phi_rate = 2.0 * std::f64::consts::PI * 2.0;
        let ext = ExternalLoads::default();
        let mut f = |_t: f64, s: &[f64; 7]| {
            let pose = chain.pose(&wave.shape(s[6]));
            let a = chain
                .accelerations(
                    &pose,
                    [s[3], s[4], s[5]],
                    phi_rate,
                    &ext,
                    TailDof::Prescribed { accel_rad_s2: 0.0 },
                )
                .expect("spd");
            let (sp, cp) = s[2].sin_cos();
            [
                s[3] * cp - s[4] * sp,
                s[3] * sp + s[4] * cp,
                s[5],
                a.body_accel[0],
                a.body_accel[1],
                a.body_accel[2],
                phi_rate,
            ]
        };
        let mut s = [0.1, -0.2, 0.3, 0.3, 0.05, 0.2, 0.0];
        let p0 = momentum(&chain, &chain.pose(&wave.shape(0.0)), &s, phi_rate);
        let h = 1e-3;
        let mut yaw_min: f64 = f64::MAX;
        let mut yaw_max: f64 = f64::MIN;
        for k in 0..2000 {
            s = rk4_step(&mut f, k as f64 * h, &s, h);
            yaw_min = yaw_min.min(s[5]);
            yaw_max = yaw_max.max(s[5]);
        }
        let p1 = momentum(&chain, &chain.pose(&wave.shape(s[6])), &s, phi_rate);
        (p0, p1, yaw_max - yaw_min)
    }

    #[test]
    fn undamped_beating_chain_conserves_momentum_at_the_shipped_parameters() {
        // The corrected profile's Kirchhoff coupling (ideal fluid) conserves it exactly.
        let (p0, p1, swing) = momentum_drift(Coupling::Kirchhoff);
        for k in 0..3 {
            assert!(
                (p1[k] - p0[k]).abs() < 1e-7,
                "component {k}: {} -> {}",
                p0[k],
                p1[k]
            );
        }
        // The beating tail makes the forebody yaw-oscillate (recoil).
        assert!(swing > 0.02, "yaw-rate swing {swing}");
        // Eq. 12's printed coupling terms (the paper profile) are not the ideal-fluid ones, and
        // the check sees it: the chain's momentum drifts.
        let (q0, q1, _) = momentum_drift(Coupling::Printed);
        let drift = (0..3).map(|k| (q1[k] - q0[k]).abs()).fold(0.0, f64::max);
        assert!(drift > 1e-4, "printed coupling drift {drift}");
    }

    #[test]
    fn cholesky_solves_a_known_system_and_rejects_indefinite() {
        let m = [[4.0, 2.0, 0.6], [2.0, 5.0, 1.0], [0.6, 1.0, 3.0]];
        let x_true = [1.0, -2.0, 0.5];
        let b: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| m[i][j] * x_true[j]).sum())
            .collect();
        let x = cholesky_solve(m, [b[0], b[1], b[2]]).expect("spd");
        for i in 0..3 {
            assert!((x[i] - x_true[i]).abs() < 1e-12);
        }
        assert!(cholesky_solve([[1.0, 2.0], [2.0, 1.0]], [1.0, 1.0]).is_none());
        assert!(cholesky_solve([[f64::NAN]], [1.0]).is_none());
    }

    #[test]
    fn forebody_shortcut_gives_the_bits_of_the_general_step() {
        // The lockstep's and the sweep's results depend on it, for both couplings and both
        // tail modes, at moving states (an exact 0 may differ in sign only, which no sum of
        // the solve keeps).
        let p = VehicleParams::default_vehicle().expect("shipped vehicle");
        let v = Vehicle::new(&p).expect("vehicle");
        let wave = shipped_wave(&p);
        let mut rng = crate::rng::SplitMix64::new(11);
        let mut u = || rng.uniform() * 2.0 - 1.0;
        for coupling in [Coupling::Printed, Coupling::Kirchhoff] {
            let mut chain = v.chain().clone();
            for c in &mut chain.bodies {
                c.coupling = coupling;
            }
            for k in 0..500 {
                let pose = chain.pose(&wave.shape(u() * 40.0));
                assert!(pose.forebody_is_the_reference());
                let xi = [u() * 1.5, u() * 0.3, u() * 2.0];
                let phi_rate = u() * 30.0;
                let ext = ExternalLoads {
                    forebody: [u(), u(), u() * 0.1],
                    caudal: crate::physics::tail::CaudalLoads {
                        thrust_n: u(),
                        lateral_n: u(),
                        moment_nm: u() * 0.05,
                    },
                };
                let tail = if k % 2 == 0 {
                    TailDof::Driven {
                        inertia_kg_m2: 1e-3 * (1.0 + u().abs()),
                        torque_nm: u(),
                    }
                } else {
                    TailDof::Prescribed {
                        accel_rad_s2: u() * 50.0,
                    }
                };
                let bits = |a: ChainAccel| {
                    [
                        a.body_accel[0],
                        a.body_accel[1],
                        a.body_accel[2],
                        a.tail_accel_rad_s2,
                        a.tail_shaft_torque_nm,
                    ]
                    .map(f64::to_bits)
                };
                let fast = chain.accelerations_with(&pose, xi, phi_rate, &ext, tail, true);
                let general = chain.accelerations_with(&pose, xi, phi_rate, &ext, tail, false);
                assert_eq!(
                    fast.map(bits),
                    general.map(bits),
                    "{coupling:?} ξ {xi:?} φ̇ {phi_rate}"
                );
            }
        }
    }

    #[test]
    fn cholesky_solve4_gives_the_bits_of_the_generic_solve() {
        // Random SPD matrices A Aᵀ + d I over many scales, a few indefinite and non-finite ones.
        let mut rng = crate::rng::SplitMix64::new(7);
        let mut u = || rng.uniform() * 2.0 - 1.0;
        let (mut solved, mut rejected) = (0, 0);
        for k in 0..2000 {
            let a: [[f64; 4]; 4] = std::array::from_fn(|_| std::array::from_fn(|_| u()));
            let scale = 10f64.powi(k % 9 - 4);
            let shift = if k % 50 == 0 {
                -3.0
            } else {
                1e-3 * f64::from(k % 7)
            };
            let mut m = [[0.0; 4]; 4];
            for i in 0..4 {
                for j in 0..4 {
                    m[i][j] = scale * (0..4).map(|q| a[i][q] * a[j][q]).sum::<f64>();
                }
                m[i][i] += scale * shift;
            }
            if k % 333 == 0 {
                m[(k % 4) as usize][(k % 4) as usize] = f64::NAN;
            }
            let b: [f64; 4] = std::array::from_fn(|_| u() * scale);
            let (fast, generic) = (cholesky_solve4(&m, &b), cholesky_solve(m, b));
            assert_eq!(
                fast.map(|x| x.map(f64::to_bits)),
                generic.map(|x| x.map(f64::to_bits)),
                "{m:?} {b:?}"
            );
            if fast.is_some() {
                solved += 1;
            } else {
                rejected += 1;
            }
        }
        assert!(
            solved > 1000 && rejected > 10,
            "{solved} solved, {rejected} rejected"
        );
    }

    #[test]
    fn kinematic_map_matches_numerical_derivative_of_positions() {
        let chain = undamped_chain();
        let wave = TailWave::from_wave([0.08; 3], 0.064, 0.8, 2.0).expect("wave");
        let (phi, d) = (1.1, 1e-6);
        let (a, b, c) = (
            chain.pose(&wave.shape(phi - d)),
            chain.pose(&wave.shape(phi)),
            chain.pose(&wave.shape(phi + d)),
        );
        for i in 0..4 {
            for k in 0..2 {
                let num = (c.centre_m[i][k] - a.centre_m[i][k]) / (2.0 * d);
                assert!((num - b.dcentre_dphi[i][k]).abs() < 1e-8);
                let num2 = (c.dcentre_dphi[i][k] - a.dcentre_dphi[i][k]) / (2.0 * d);
                assert!((num2 - b.d2centre_dphi2[i][k]).abs() < 1e-6);
            }
        }
    }
}
