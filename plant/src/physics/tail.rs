//! Tail kinematics driven by the tail motor's cam shaft, and the caudal-fin loads of Eq. 13.
//!
//! # Kinematics (prescribed internal motion)
//! The cam shaft of \[5\] turns the tail motor's crank angle φ (rad; one crank revolution = one
//! tail beat, so the crank frequency is the tail-beat frequency) into the three tail-joint
//! angles. We model the cams as producing a carangiform travelling wave on the last 300 mm of
//! the body (s = arc length from the forebody/tail joint, m):
//!
//! `h(s, φ) = A_tip (s / s_tip)^p sin(φ − 2π s / λ)`
//!
//! with tip amplitude `A_tip`, envelope exponent `p` (2: amplitude growing toward the tail) and
//! wavelength `λ`, values assumed from mackerel kinematics (Videler & Hess 1984: λ ≈ 1 L, tail
//! amplitude ≈ 0.1 L, carangiform envelope concentrated in the posterior third). Each link j
//! spanning s_j..s_{j+1} follows the chord of the wave: its lateral rise
//! Δh_j(φ) = h(s_{j+1}) − h(s_j) = C_j sin(φ − ϕ_j) is a sinusoid in φ, and the link's angle to the
//! forebody axis is taken as the sinusoid `β_j(φ) = −asin(C_j/ℓ_j) sin(φ − ϕ_j)` (the cam law:
//! exact at the extremes and zero crossings of the chord, smooth in between; the minus sign is
//! because links point backward, so a counter-clockwise link lowers the next joint).
//!
//! # Caudal-fin loads (Eq. 13, honest mean)
//! Eq. 13 as printed gives zero-mean sinusoids. We keep its scaling `X = ρ A0² f² B c` and choose:
//! - thrust `F_T = K_T X cos²(φ − ϕ_tip)` (`[model] caudal_thrust = "cos_squared"`): two thrust
//!   peaks per beat, when the caudal fin crosses the midline at maximum lateral speed (the
//!   sin²(2πft + φ_T) form with φ_T = π/2 − ϕ_tip); mean `K_T X / 2 > 0`; or
//!   `K_T X |cos(φ − ϕ_tip)|` (`"abs_cos"`), the same peaks, mean `2 K_T X / π`;
//! - lateral force `F_L = −K_L X cos(φ − ϕ_tip)`: at the tail frequency, zero mean, opposing the
//!   caudal fin's lateral velocity (the fin pushes water sideways);
//! - moment `M_T = +K_M X c cos(φ − ϕ_tip)`: the lateral force acting a quarter chord behind the
//!   caudal joint, so φ_M = φ_L + π and K_M ≈ K_L / 4.
//!
//! F_T and F_L act at the caudal joint along the forebody's x and y axes (Eq. 11 states them in
//! the body frame Σ_b); M_T acts on the last tail link. Running the crank backwards (φ̇ < 0)
//! reverses the wave, and all three loads change sign (a reversed wave pushes water forward).
//! Coefficient values (assumed, see `configs/vehicle.toml`): K_T from Lighthill's elongated-body
//! thrust ρπB²A0²ω²(1 − U²/c²)/16 at a slip U/c ≈ 0.7, K_L = 2 K_T (lateral force amplitude about
//! twice the peak thrust, typical of flapping-foil measurements), K_M = K_L / 4.

use std::f64::consts::PI;

use crate::physics::model::CaudalThrust;

/// Joint angles of the three tail links and their derivatives with respect to the crank angle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TailShape {
    /// Angle of link j to the forebody axis (rad), β_j.
    pub angle_rad: [f64; 3],
    /// dβ_j/dφ (rad/rad).
    pub dangle_dphi: [f64; 3],
    /// d²β_j/dφ² (rad/rad²).
    pub d2angle_dphi2: [f64; 3],
}

/// The cam law: link-angle amplitudes and phases from the travelling wave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TailWave {
    /// Link-angle amplitudes (rad).
    pub amplitude_rad: [f64; 3],
    /// Link-angle phase lags ϕ_j (rad).
    pub phase_rad: [f64; 3],
    /// Phase lag of the caudal-joint lateral displacement, ϕ_tip = 2π s_tip / λ (rad).
    pub tip_phase_rad: f64,
}

/// Why a tail wave cannot be realised by the links.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TailError {
    #[error(
        "tail link {link}: the wave rises {rise_m} m over a link of {length_m} m; reduce the amplitude"
    )]
    WaveTooSteep {
        link: usize,
        rise_m: f64,
        length_m: f64,
    },
}

impl TailWave {
    /// Fit the links (lengths ℓ_j, m) to the wave of tip amplitude `tip_amplitude_m`,
    /// `wavelength_m` and envelope exponent `envelope_exponent`.
    pub fn from_wave(
        link_lengths_m: [f64; 3],
        tip_amplitude_m: f64,
        wavelength_m: f64,
        envelope_exponent: f64,
    ) -> Result<TailWave, TailError> {
        let s_tip: f64 = link_lengths_m.iter().sum();
        let k = 2.0 * PI / wavelength_m;
        let amp = |s: f64| tip_amplitude_m * (s / s_tip).powf(envelope_exponent);
        let mut amplitude_rad = [0.0; 3];
        let mut phase_rad = [0.0; 3];
        let mut s0 = 0.0;
        for j in 0..3 {
            let s1 = s0 + link_lengths_m[j];
            // Δh = a sin φ + b cos φ = C sin(φ − ϕ).
            let a = amp(s1) * (k * s1).cos() - amp(s0) * (k * s0).cos();
            let b = -amp(s1) * (k * s1).sin() + amp(s0) * (k * s0).sin();
            let c = a.hypot(b);
            if c >= 0.95 * link_lengths_m[j] {
                return Err(TailError::WaveTooSteep {
                    link: j + 1,
                    rise_m: c,
                    length_m: link_lengths_m[j],
                });
            }
            amplitude_rad[j] = (c / link_lengths_m[j]).asin();
            phase_rad[j] = (-b).atan2(a);
            s0 = s1;
        }
        Ok(TailWave {
            amplitude_rad,
            phase_rad,
            tip_phase_rad: k * s_tip,
        })
    }

    /// Link angles at crank angle `phi_rad` (any real).
    pub fn shape(&self, phi_rad: f64) -> TailShape {
        let mut out = TailShape::default();
        for j in 0..3 {
            let (s, c) = (phi_rad - self.phase_rad[j]).sin_cos();
            let a = self.amplitude_rad[j];
            out.angle_rad[j] = -a * s;
            out.dangle_dphi[j] = -a * c;
            out.d2angle_dphi2[j] = a * s;
        }
        out
    }
}

/// Caudal-fin loads of Eq. 13 (honest-mean form, see module doc), in the forebody frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CaudalLoads {
    /// Thrust along forebody +x (N).
    pub thrust_n: f64,
    /// Lateral force along forebody +y (N).
    pub lateral_n: f64,
    /// Yaw moment on the last tail link (N m).
    pub moment_nm: f64,
}

/// Eq. 13 coefficients and caudal-fin geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaudalFin {
    /// K_T (–).
    pub thrust_coefficient: f64,
    /// K_L (–).
    pub lateral_coefficient: f64,
    /// K_M (–).
    pub moment_coefficient: f64,
    /// A0, translation amplitude of the caudal fin (m).
    pub translation_amplitude_m: f64,
    /// B, span (m).
    pub span_m: f64,
    /// c, mean chord (m).
    pub chord_m: f64,
    /// ρ (kg/m³).
    pub water_density_kg_m3: f64,
    /// ϕ_tip (rad), from [`TailWave::tip_phase_rad`].
    pub tip_phase_rad: f64,
    /// Thrust waveform (Eq. 13 reading).
    pub thrust_wave: CaudalThrust,
}

impl CaudalFin {
    /// The scale ρ A0² B c (kg m) of Eq. 13; multiply by f² for newtons.
    fn scale_kg_m(&self) -> f64 {
        self.water_density_kg_m3
            * self.translation_amplitude_m
            * self.translation_amplitude_m
            * self.span_m
            * self.chord_m
    }

    /// Loads at crank angle `phi_rad` and crank rate `rate_rad_s` (f = |φ̇| / 2π).
    pub fn loads(&self, phi_rad: f64, rate_rad_s: f64) -> CaudalLoads {
        let f_hz = rate_rad_s.abs() / (2.0 * PI);
        let x = self.scale_kg_m() * f_hz * f_hz * rate_rad_s.signum();
        let c = (phi_rad - self.tip_phase_rad).cos();
        let wave = match self.thrust_wave {
            CaudalThrust::CosSquared => c * c,
            CaudalThrust::AbsCos => c.abs(),
        };
        CaudalLoads {
            thrust_n: self.thrust_coefficient * x * wave,
            lateral_n: -self.lateral_coefficient * x * c,
            moment_nm: self.moment_coefficient * x * self.chord_m * c,
        }
    }

    /// Beat mean of the thrust waveform: 1/2 (cos²) or 2/π (|cos|).
    fn wave_mean(&self) -> f64 {
        match self.thrust_wave {
            CaudalThrust::CosSquared => 0.5,
            CaudalThrust::AbsCos => 2.0 / PI,
        }
    }

    /// Beat-averaged thrust (N) at tail frequency `tail_hz`: K_T ρ A0² f² B c / 2 (cos²).
    pub fn mean_thrust_n(&self, tail_hz: f64) -> f64 {
        self.wave_mean() * self.thrust_coefficient * self.scale_kg_m() * tail_hz * tail_hz
    }

    /// Tail frequency (Hz) whose mean thrust is `thrust_n` (≥ 0).
    pub fn frequency_for_thrust_hz(&self, thrust_n: f64) -> f64 {
        (thrust_n.max(0.0) / (self.wave_mean() * self.thrust_coefficient * self.scale_kg_m()))
            .sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fin() -> CaudalFin {
        CaudalFin {
            thrust_coefficient: 25.0,
            lateral_coefficient: 50.0,
            moment_coefficient: 12.5,
            translation_amplitude_m: 0.064,
            span_m: 0.16,
            chord_m: 0.05,
            water_density_kg_m3: 1000.0,
            tip_phase_rad: 1.3,
            thrust_wave: CaudalThrust::CosSquared,
        }
    }

    #[test]
    fn thrust_mean_is_positive_and_matches_formula_lateral_mean_zero() {
        let f = fin();
        let rate = 2.0 * PI * 1.7;
        let n = 10_000;
        let (mut t, mut l, mut m) = (0.0, 0.0, 0.0);
        for i in 0..n {
            let phi = 2.0 * PI * i as f64 / n as f64;
            let loads = f.loads(phi, rate);
            t += loads.thrust_n / n as f64;
            l += loads.lateral_n / n as f64;
            m += loads.moment_nm / n as f64;
        }
        assert!((t - f.mean_thrust_n(1.7)).abs() < 1e-9 * t.abs().max(1.0));
        assert!(t > 0.0);
        assert!(l.abs() < 1e-9 && m.abs() < 1e-9);
        assert!((f.frequency_for_thrust_hz(t) - 1.7).abs() < 1e-9);
    }

    #[test]
    fn reversed_crank_reverses_loads() {
        let f = fin();
        let a = f.loads(0.4, 5.0);
        let b = f.loads(0.4, -5.0);
        assert!((a.thrust_n + b.thrust_n).abs() < 1e-12 && a.thrust_n > 0.0);
        assert!((a.lateral_n + b.lateral_n).abs() < 1e-12);
    }

    #[test]
    fn wave_links_follow_the_wave_and_grow_toward_the_tip() {
        let lengths = [0.08, 0.08, 0.08];
        let w = TailWave::from_wave(lengths, 0.064, 0.8, 2.0).expect("feasible wave");
        assert!(w.amplitude_rad[0] < w.amplitude_rad[1] && w.amplitude_rad[1] < w.amplitude_rad[2]);
        // The chain's caudal-joint lateral position tracks h(s_tip) within a few mm.
        let mut worst: f64 = 0.0;
        for i in 0..64 {
            let phi = 2.0 * PI * i as f64 / 64.0;
            let shape = w.shape(phi);
            let y: f64 = (0..3).map(|j| -lengths[j] * shape.angle_rad[j].sin()).sum();
            let h = 0.064 * (phi - w.tip_phase_rad).sin();
            worst = worst.max((y - h).abs());
        }
        assert!(worst < 0.01, "tip tracking error {worst} m");
        // Derivatives against finite differences.
        let (phi, d) = (0.7, 1e-5);
        let (a, b, c) = (w.shape(phi - d), w.shape(phi), w.shape(phi + d));
        for j in 0..3 {
            let num1 = (c.angle_rad[j] - a.angle_rad[j]) / (2.0 * d);
            let num2 = (c.angle_rad[j] - 2.0 * b.angle_rad[j] + a.angle_rad[j]) / (d * d);
            assert!((num1 - b.dangle_dphi[j]).abs() < 1e-8);
            assert!((num2 - b.d2angle_dphi2[j]).abs() < 1e-4);
        }
    }

    #[test]
    fn too_steep_wave_is_an_error() {
        assert!(TailWave::from_wave([0.08; 3], 0.5, 0.8, 2.0).is_err());
    }
}
