//! The vehicle model (Costa et al. 2022): what the paper's equations say the robot does.
//!
//! - [`mechanism`]: oscillating glyph and Geneva drive kinematics (Eq. 9, Table 1).
//! - [`fin`]: blade-element pectoral fins (Eq. 1–8, 14).
//! - [`fin_drive`]: the fin crank as one degree of freedom driven by its gearmotor.
//! - [`motor`]: brushed gearmotors with quadrature encoders.
//! - [`body`]: forebody and tail links, added mass and damping (Eq. 11–12, Table 2).
//! - [`tail`]: the tail's travelling wave and caudal forces (Eq. 13).
//! - [`vehicle`]: the assembled vehicle stepped with motor duties and `dt`.
//! - [`integrator`]: fixed-step RK4.
//! - [`imu`]: the heading sensor's error model.
//! - [`model`]: the `paper` and `corrected` profiles and the readings of the print.
//! - [`params`]: `configs/vehicle.toml`, every value with a unit and a provenance.

pub mod body;
pub mod fin;
pub mod fin_drive;
pub mod fix_source;
pub mod imu;
pub mod integrator;
pub mod mechanism;
pub mod model;
pub mod motor;
pub mod params;
pub mod tail;
pub mod vehicle;
