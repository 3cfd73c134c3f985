//! Body dynamics: the rigid forebody hinged to three tail links (Fig. 11b, Fig. 12), each a
//! cylinder loaded by Eq. 12 with the Table 2 coefficients computed from ITS OWN local velocity.
//!
//! # Model
//! Plane motion. Body 0 is the forebody (length 500 mm: the robot is 800 mm long and its tail
//! spans the last 300 mm, §2), bodies 1..=3 the tail links; the caudal fin at the end of link 3 is
//! massless and carries the Eq. 13 loads ([`crate::physics::tail`]). The link angles β_i(φ) are prescribed
//! by the tail crank angle φ (the cam shaft of \[5\]), so the free coordinates are the forebody's
//! planar pose and the crank angle. Generalised velocities: ξ = (u, v, r), the forebody's
//! body-frame surge, sway and yaw rate at its centre, and φ̇.
//!
//! # Derivation (virtual power with prescribed internal motion)
//! Let ρ_i(φ) and β_i(φ) be the centre and angle of body i in the forebody frame. Its velocity
//! in its own frame is
//!
//! `ν_i = R(β_i)ᵀ [u − r ρ_iy + ρ'_ix φ̇ ;  v + r ρ_ix + ρ'_iy φ̇] ,  r_i = r + β'_i φ̇`
//!
//! i.e. `ν_i = G_i [ξ; φ̇]` with the 3×4 Jacobian `G_i = [A_i(φ) | B_i(φ)]`, and
//! `ν̇_i = G_i [ξ̇; φ̈] + c_i(ξ, φ, φ̇)` where c_i collects the velocity-product terms
//! (`c_i = R(β_i)ᵀ(g_i)`, `g_i = (−r ρ̇_iy + ρ''_ix φ̇² + β̇_i w_y , r ρ̇_ix + ρ''_iy φ̇² − β̇_i w_x)`,
//! rotational part `β''_i φ̇²`, with w the bracket above). Each body obeys its own Kirchhoff
//! equations in its own frame, `M_i ν̇_i + C_i(ν_i) ν_i = τ_i + τ_i^joint`, with M_i the rigid plus
//! Table 2 added mass ([`cylinder`]), C_i the rigid-body and added-mass Coriolis terms (the
//! Munk moment scaled by `[body] munk_moment_factor`, the calibrated scalar) and τ_i the Eq. 12
//! quadratic damping from ν_i. Joint reactions do no work
//! on any motion compatible with the joints, so projecting with G_i eliminates them:
//!
//! `(Σ_i G_iᵀ M_i G_i) [ξ̇; φ̈] = Σ_i G_iᵀ (τ_i − C_i ν_i − M_i c_i) + Q_ext`
//!
//! where Q_ext holds the pectoral-fin loads on the forebody (surge force, M_PF of Eq. 7) and the
//! caudal-fin loads (force F at the caudal joint p(φ): `(F_x, F_y, p_x F_y − p_y F_x, p'·F)`;
//! moment M_T on link 3: `(0, 0, M_T, β'_3 M_T)`). This 4×4 symmetric positive-definite system is
//! the multibody form of Eq. 11–12: for a single body it reduces to Eq. 12 (with the corrected
//! Coriolis signs, see [`cylinder`]). When the tail crank is driven by its gearmotor, the rotor's
//! reflected inertia adds to the (φ, φ) entry and the motor torque to the φ row; when the crank
//! rate is prescribed (sweep), φ̈ is given and the φ row yields the shaft torque the tail needs.
//!
//! The kinematics are completed by `Ẋ = u cos ψ − v sin ψ`, `Ẏ = u sin ψ + v cos ψ`, `ψ̇ = r`
//! for the forebody centre in the world frame. With damping and external loads removed, the
//! total (rigid + added) momentum of the chain is conserved while the tail beats: a test checks it.
//!
//! # Mass
//! Every body is neutrally buoyant: mass = ρ × its cylinder volume (assumed: the robot is ballasted
//! to neutral buoyancy for plane motion); yaw inertia of a solid cylinder.

pub mod chain;
pub mod cylinder;

pub use chain::{Chain, ChainAccel, ChainPose, ExternalLoads, TailDof};
pub use cylinder::Cylinder;
