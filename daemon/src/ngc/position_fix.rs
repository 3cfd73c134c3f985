//! Position: dead reckoning corrected by position fixes, a small Kalman filter.
//!
//! **State** `X = [x, y, k]`: world position (m, x east, y north) and the speed scale
//! `k = true speed / cruise-map speed` (the map's error: the dead reckoning's main error, a few
//! %, see [`super::navigation`]). Covariance `P` (3 x 3). All fixed-size arrays: no allocation.
//!
//! **Predict** (every step, heading `psi` from the heading filter, map speed `V`, step `dt`):
//! `x += k V cos(psi) dt`, `y += k V sin(psi) dt`; `P = F P F' + Q` with
//! `F = I + [[0, 0, V cos(psi) dt], [0, 0, V sin(psi) dt], [0, 0, 0]]` and
//! `Q = diag(q_p dt, q_p dt, q_k dt)` (`navigation.position_fix.position_psd_m2_s`,
//! `speed_scale_psd_1_s`): without fixes σ grows, and the uncertain scale grows the position's σ
//! with the distance swum.
//!
//! **Update** with a fix `z = (x_f, y_f)`, 1σ `s_f` per axis, measured at `t_f`, at step time
//! `now` (age `a = now - t_f`):
//! - refused (counted as rejected): the source's invalid flag, a value not finite, σ not
//!   positive; `a > max_age_s` (stale) or `a < -max_future_s` (from the future: another clock);
//!   a stamp older than the last fix seen (out of order);
//! - latency: the fix is compared with where the filter puts the vehicle at `t_f`, the present
//!   estimate moved back along the present velocity,
//!   `h = [x - k V cos(psi) a, y - k V sin(psi) a]`, `H = [[1, 0, -V cos(psi) a], [0, 1, -V sin(psi) a]]` (a straight line over the age, at most
//!   `max_age_s`: centimetres of curvature at the vehicle's speeds);
//! - `R = max(s_f, min_sigma_m)^2 I`; innovation `v = z - h`, `S = H P H' + R`; the squared
//!   Mahalanobis distance `v' S^-1 v` (chi-square, 2 degrees of freedom) above `gate_chi2` is an
//!   outlier (rejected, counted); otherwise `K = P H' S^-1`, `X += K v`, `P = (I - K H) P (I - K H)'
//!   + K R K'` (Joseph form: stays symmetric positive definite), `k` held to
//!   [`SPEED_SCALE_RANGE`].
//!
//! A fix repeated (the same stamp as the last one seen) is ignored, not counted.
//!
//! **Re-initialisation.** A gate alone locks a diverged estimate out for good (a wrong start
//! pose, a long dive in a current): every later fix is an outlier. So when
//! `reinit_after_outliers` fixes in a row are outliers *and agree with each other* (each one's
//! displacement from the one before matches the dead reckoning's over the same interval, within
//! the same gate on their two σ), the fixes are taken to be right and the estimate wrong: the
//! position is put at the newest fix (moved to now along the velocity) with the fix's σ, the
//! speed scale kept ([`FixOutcome::Reinitialised`], counted as accepted). Outliers that do not
//! agree with each other (a source jumping about) restart the count and never move the estimate.

use super::config::PositionFixConfig;

/// Plausible speed scales: outside, the cruise map is not the vehicle's (the estimate is held
/// at the bound; the filter still tracks the position with the fixes).
pub const SPEED_SCALE_RANGE: (f64, f64) = (0.5, 2.0);

/// One position fix as navigation takes it (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionFixMeasurement {
    /// When the position was measured, s (same clock as `CoreInput::now_s`).
    pub stamp_s: f64,
    /// World x, m.
    pub x_m: f64,
    /// World y, m.
    pub y_m: f64,
    /// Horizontal 1σ per axis, m.
    pub sigma_m: f64,
    /// The source's own validity flag.
    pub valid: bool,
}

/// What became of one fix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FixOutcome {
    Accepted,
    /// The last `reinit_after_outliers` fixes were consistent outliers: the position was put at
    /// this one (see the module docs). Counted as accepted.
    Reinitialised,
    /// The same stamp as the last fix seen: not counted.
    Repeated,
    Rejected(FixRejection),
}

/// Why a fix was not used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FixRejection {
    /// Flagged invalid by the source, a value not finite, or σ not positive.
    Invalid,
    /// Measured longer ago than `max_age_s`.
    Stale,
    /// Stamped later than now by more than `max_future_s`.
    Future,
    /// Older than a fix already seen.
    OutOfOrder,
    /// Beyond the innovation gate.
    Outlier,
}

type M3 = [[f64; 3]; 3];

/// The position filter (see the module docs).
#[derive(Debug, Clone)]
pub struct PositionFilter {
    x: [f64; 3],
    p: M3,
    initial_sigma_m: f64,
    /// Stamp of the last fix handed in (a repeat of it is ignored), s.
    last_seen_stamp_s: f64,
    /// Stamp of the newest fix that passed the checks (older ones are out of order), s.
    last_fix_stamp_s: f64,
    accepted: u32,
    rejected: u32,
    /// The outliers seen in a row that agree with each other.
    outlier_run: Option<OutlierRun>,
    reinitialisations: u32,
}

/// The newest of a run of outliers that agree with each other.
#[derive(Debug, Clone, Copy, PartialEq)]
struct OutlierRun {
    /// How many in a row.
    count: u32,
    /// The fix moved to the step it arrived at, m.
    fix_now: [f64; 2],
    /// The estimate at that step, m.
    estimate: [f64; 2],
    /// Its σ as used, m.
    sigma_m: f64,
}

impl PositionFilter {
    /// At the origin, speed scale 1, σ as configured.
    pub fn new(cfg: &PositionFixConfig) -> PositionFilter {
        let s0 = cfg.initial_sigma_m * cfg.initial_sigma_m;
        let k0 = cfg.initial_speed_scale_sigma * cfg.initial_speed_scale_sigma;
        PositionFilter {
            x: [0.0, 0.0, 1.0],
            p: [[s0, 0.0, 0.0], [0.0, s0, 0.0], [0.0, 0.0, k0]],
            initial_sigma_m: cfg.initial_sigma_m,
            last_seen_stamp_s: f64::NAN,
            last_fix_stamp_s: f64::NEG_INFINITY,
            accepted: 0,
            rejected: 0,
            outlier_run: None,
            reinitialisations: 0,
        }
    }

    /// Puts the position at `(x_m, y_m)` (a known pose) with the initial σ; the speed scale and
    /// its σ are kept.
    pub fn set_position(&mut self, x_m: f64, y_m: f64) {
        let s0 = self.initial_sigma_m * self.initial_sigma_m;
        self.x[0] = x_m;
        self.x[1] = y_m;
        for i in 0..2 {
            for j in 0..3 {
                self.p[i][j] = 0.0;
                self.p[j][i] = 0.0;
            }
            self.p[i][i] = s0;
        }
    }

    pub fn x_m(&self) -> f64 {
        self.x[0]
    }
    pub fn y_m(&self) -> f64 {
        self.x[1]
    }
    /// True speed over cruise-map speed, as estimated.
    pub fn speed_scale(&self) -> f64 {
        self.x[2]
    }
    /// 1σ of x, m.
    pub fn sigma_x_m(&self) -> f64 {
        self.p[0][0].max(0.0).sqrt()
    }
    /// 1σ of y, m.
    pub fn sigma_y_m(&self) -> f64 {
        self.p[1][1].max(0.0).sqrt()
    }
    /// 1σ of the speed scale.
    pub fn sigma_speed_scale(&self) -> f64 {
        self.p[2][2].max(0.0).sqrt()
    }
    /// Fixes used since start.
    pub fn accepted(&self) -> u32 {
        self.accepted
    }
    /// Fixes refused since start (invalid, stale, future, out of order, outliers).
    pub fn rejected(&self) -> u32 {
        self.rejected
    }
    /// Times the position was put at a fix after consistent outliers, since start.
    pub fn reinitialisations(&self) -> u32 {
        self.reinitialisations
    }

    /// Dead reckoning over `dt_s` at heading `heading_rad` and cruise-map speed `map_speed_m_s`.
    /// A heading or speed that is not finite moves nothing (σ still grows).
    pub fn predict(
        &mut self,
        cfg: &PositionFixConfig,
        heading_rad: f64,
        map_speed_m_s: f64,
        dt_s: f64,
    ) {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return;
        }
        let (vx, vy) = if heading_rad.is_finite() && map_speed_m_s.is_finite() {
            (
                map_speed_m_s * heading_rad.cos(),
                map_speed_m_s * heading_rad.sin(),
            )
        } else {
            (0.0, 0.0)
        };
        let k = self.x[2];
        self.x[0] += k * vx * dt_s;
        self.x[1] += k * vy * dt_s;
        let mut f = identity();
        f[0][2] = vx * dt_s;
        f[1][2] = vy * dt_s;
        self.p = mul_abt(&mul(&f, &self.p), &f);
        self.p[0][0] += cfg.position_psd_m2_s * dt_s;
        self.p[1][1] += cfg.position_psd_m2_s * dt_s;
        self.p[2][2] += cfg.speed_scale_psd_1_s * dt_s;
    }

    /// Moves the estimate by a modelled displacement the dead reckoning's surge leaves out (the
    /// sideslip's sway, [`super::sideslip`]), m; σ unchanged. Non-finite values move nothing.
    pub fn displace(&mut self, dx_m: f64, dy_m: f64) {
        if dx_m.is_finite() && dy_m.is_finite() {
            self.x[0] += dx_m;
            self.x[1] += dy_m;
        }
    }

    /// Fuses `fix` at step time `now_s`; the vehicle moves at heading `heading_rad` and
    /// cruise-map speed `map_speed_m_s` (the fix's latency is bridged along that velocity).
    pub fn update(
        &mut self,
        cfg: &PositionFixConfig,
        fix: &PositionFixMeasurement,
        now_s: f64,
        heading_rad: f64,
        map_speed_m_s: f64,
    ) -> FixOutcome {
        let outcome = self.try_update(cfg, fix, now_s, heading_rad, map_speed_m_s);
        match outcome {
            FixOutcome::Accepted => self.accepted = self.accepted.saturating_add(1),
            FixOutcome::Reinitialised => {
                self.accepted = self.accepted.saturating_add(1);
                self.reinitialisations = self.reinitialisations.saturating_add(1);
            }
            FixOutcome::Rejected(_) => self.rejected = self.rejected.saturating_add(1),
            FixOutcome::Repeated => {}
        }
        outcome
    }

    /// An outlier at `fix_now` (the fix moved to now), σ `sigma_m`: counted into the run of
    /// outliers that agree with each other, and the position put there when the run is long
    /// enough (see the module docs).
    fn outlier(&mut self, cfg: &PositionFixConfig, fix_now: [f64; 2], sigma_m: f64) -> FixOutcome {
        let estimate = [self.x[0], self.x[1]];
        let agrees = |run: &OutlierRun| {
            let dx = (fix_now[0] - run.fix_now[0]) - (estimate[0] - run.estimate[0]);
            let dy = (fix_now[1] - run.fix_now[1]) - (estimate[1] - run.estimate[1]);
            (dx * dx + dy * dy) / (sigma_m * sigma_m + run.sigma_m * run.sigma_m) <= cfg.gate_chi2
        };
        let count = match &self.outlier_run {
            Some(run) if agrees(run) => run.count.saturating_add(1),
            _ => 1,
        };
        if count < cfg.reinit_after_outliers {
            self.outlier_run = Some(OutlierRun {
                count,
                fix_now,
                estimate,
                sigma_m,
            });
            return FixOutcome::Rejected(FixRejection::Outlier);
        }
        self.outlier_run = None;
        self.x[0] = fix_now[0];
        self.x[1] = fix_now[1];
        for i in 0..2 {
            for j in 0..3 {
                self.p[i][j] = 0.0;
                self.p[j][i] = 0.0;
            }
            self.p[i][i] = sigma_m * sigma_m;
        }
        FixOutcome::Reinitialised
    }

    fn try_update(
        &mut self,
        cfg: &PositionFixConfig,
        fix: &PositionFixMeasurement,
        now_s: f64,
        heading_rad: f64,
        map_speed_m_s: f64,
    ) -> FixOutcome {
        use FixRejection as R;
        if fix.stamp_s == self.last_seen_stamp_s {
            return FixOutcome::Repeated;
        }
        self.last_seen_stamp_s = fix.stamp_s;
        let finite = [fix.stamp_s, fix.x_m, fix.y_m, fix.sigma_m, now_s]
            .iter()
            .all(|v| v.is_finite());
        if !(fix.valid && finite && fix.sigma_m > 0.0) {
            return FixOutcome::Rejected(R::Invalid);
        }
        let age_s = now_s - fix.stamp_s;
        if age_s > cfg.max_age_s {
            return FixOutcome::Rejected(R::Stale);
        }
        if age_s < -cfg.max_future_s {
            return FixOutcome::Rejected(R::Future);
        }
        if fix.stamp_s < self.last_fix_stamp_s {
            return FixOutcome::Rejected(R::OutOfOrder);
        }
        self.last_fix_stamp_s = fix.stamp_s;
        let (vx, vy) = if heading_rad.is_finite() && map_speed_m_s.is_finite() {
            (
                map_speed_m_s * heading_rad.cos(),
                map_speed_m_s * heading_rad.sin(),
            )
        } else {
            (0.0, 0.0)
        };
        let k = self.x[2];
        // H (2 x 3) and the innovation.
        let h = [[1.0, 0.0, -vx * age_s], [0.0, 1.0, -vy * age_s]];
        let innovation = [
            fix.x_m - (self.x[0] - k * vx * age_s),
            fix.y_m - (self.x[1] - k * vy * age_s),
        ];
        let sigma = fix.sigma_m.max(cfg.min_sigma_m);
        let r = sigma * sigma;
        // P H' (3 x 2) and S = H P H' + R (2 x 2).
        let mut pht = [[0.0; 2]; 3];
        for (i, row) in pht.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = (0..3).map(|m| self.p[i][m] * h[j][m]).sum();
            }
        }
        let mut s = [[0.0; 2]; 2];
        for (i, row) in s.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v =
                    (0..3).map(|m| h[i][m] * pht[m][j]).sum::<f64>() + if i == j { r } else { 0.0 };
            }
        }
        let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
        if !(det.is_finite() && det > 0.0) {
            return FixOutcome::Rejected(R::Invalid);
        }
        let s_inv = [
            [s[1][1] / det, -s[0][1] / det],
            [-s[1][0] / det, s[0][0] / det],
        ];
        let d2 = (0..2)
            .map(|i| {
                (0..2)
                    .map(|j| innovation[i] * s_inv[i][j] * innovation[j])
                    .sum::<f64>()
            })
            .sum::<f64>();
        // NaN (a degenerate S) is an outlier too.
        if d2.is_nan() {
            return FixOutcome::Rejected(R::Outlier);
        }
        if d2 > cfg.gate_chi2 {
            let fix_now = [fix.x_m + k * vx * age_s, fix.y_m + k * vy * age_s];
            return self.outlier(cfg, fix_now, sigma);
        }
        self.outlier_run = None;
        // K = P H' S^-1 (3 x 2).
        let mut gain = [[0.0; 2]; 3];
        for (i, row) in gain.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = (0..2).map(|m| pht[i][m] * s_inv[m][j]).sum();
            }
        }
        for (i, row) in gain.iter().enumerate() {
            self.x[i] += row[0] * innovation[0] + row[1] * innovation[1];
        }
        // Joseph form: (I - K H) P (I - K H)' + K R K'.
        let mut a = identity();
        for (i, row) in a.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v -= gain[i][0] * h[0][j] + gain[i][1] * h[1][j];
            }
        }
        let mut p = mul_abt(&mul(&a, &self.p), &a);
        for (i, row) in p.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v += r * (gain[i][0] * gain[j][0] + gain[i][1] * gain[j][1]);
            }
        }
        self.p = p;
        self.x[2] = self.x[2].clamp(SPEED_SCALE_RANGE.0, SPEED_SCALE_RANGE.1);
        FixOutcome::Accepted
    }
}

fn identity() -> M3 {
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
}

fn mul(a: &M3, b: &M3) -> M3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|m| a[i][m] * b[m][j]).sum();
        }
    }
    out
}

/// `a b'`.
fn mul_abt(a: &M3, b: &M3) -> M3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|m| a[i][m] * b[j][m]).sum();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> PositionFixConfig {
        crate::ngc::NgcConfig::from_daemon_toml_str(include_str!("../../../configs/ngc.toml"))
            .unwrap()
            .navigation
            .position_fix
    }

    fn fix(stamp_s: f64, x_m: f64, y_m: f64, sigma_m: f64) -> PositionFixMeasurement {
        PositionFixMeasurement {
            stamp_s,
            x_m,
            y_m,
            sigma_m,
            valid: true,
        }
    }

    /// Deterministic normal noise (SplitMix64 + Box-Muller), for the convergence test.
    struct Noise(u64);
    impl Noise {
        fn uniform(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 + 1e-17
        }
        fn normal(&mut self) -> f64 {
            let (u1, u2) = (self.uniform(), self.uniform());
            (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        }
    }

    #[test]
    fn without_fixes_it_dead_reckons_and_sigma_grows_with_time_and_distance() {
        let c = cfg();
        let mut f = PositionFilter::new(&c);
        let s0 = f.sigma_x_m();
        assert!((s0 - c.initial_sigma_m).abs() < 1e-12);
        for _ in 0..100 {
            f.predict(&c, std::f64::consts::FRAC_PI_2, 0.5, 0.01);
        }
        assert!(f.x_m().abs() < 1e-9 && (f.y_m() - 0.5).abs() < 1e-9);
        // Along track (y) the speed scale's σ adds 0.5 m x 0.1 = 0.05 m in quadrature.
        let expect_x = (s0 * s0 + c.position_psd_m2_s * 1.0).sqrt();
        assert!((f.sigma_x_m() - expect_x).abs() < 1e-9, "{}", f.sigma_x_m());
        let expect_y = (expect_x * expect_x + (0.5 * c.initial_speed_scale_sigma).powi(2)).sqrt();
        assert!((f.sigma_y_m() - expect_y).abs() < 1e-6, "{}", f.sigma_y_m());
        // Standing still, σ still grows.
        let before = f.sigma_x_m();
        for _ in 0..1000 {
            f.predict(&c, 0.0, 0.0, 0.01);
        }
        assert!(f.sigma_x_m() > before);
        assert_eq!((f.accepted(), f.rejected()), (0, 0));
    }

    #[test]
    fn noisy_fixes_pull_a_biased_dead_reckoning_to_the_truth_and_learn_the_speed_scale() {
        // A dead reckoning whose only error is the map's scale: a small position walk.
        let c = PositionFixConfig {
            position_psd_m2_s: 1e-3,
            ..cfg()
        };
        let mut f = PositionFilter::new(&c);
        let mut noise = Noise(3);
        // The map says 0.25 m/s; the vehicle swims 0.2 m/s (scale 0.8) due east, then north.
        let (map_v, true_k, dt) = (0.25, 0.8, 0.01);
        let (mut tx, mut ty) = (0.0, 0.0);
        let mut t = 0.0;
        for step in 1..=30_000 {
            let heading: f64 = if step < 15_000 { 0.0 } else { 1.5 };
            tx += true_k * map_v * heading.cos() * dt;
            ty += true_k * map_v * heading.sin() * dt;
            t += dt;
            f.predict(&c, heading, map_v, dt);
            if step % 1000 == 0 {
                let m = fix(t, tx + 0.5 * noise.normal(), ty + 0.5 * noise.normal(), 0.5);
                assert_eq!(f.update(&c, &m, t, heading, map_v), FixOutcome::Accepted);
            }
        }
        let err = ((f.x_m() - tx).powi(2) + (f.y_m() - ty).powi(2)).sqrt();
        // Dead reckoning alone would be 20 % of 75 m off: 15 m.
        assert!(err < 0.6, "position error {err} m");
        assert!(
            (f.speed_scale() - true_k).abs() < 0.03,
            "scale {}",
            f.speed_scale()
        );
        assert!(f.sigma_x_m() < 0.5 && f.sigma_y_m() < 0.5);
        assert!(f.sigma_speed_scale() < 0.02, "{}", f.sigma_speed_scale());
        assert_eq!((f.accepted(), f.rejected()), (30, 0));
    }

    #[test]
    fn the_gate_rejects_an_outlier_and_counts_it() {
        let c = cfg();
        let mut f = PositionFilter::new(&c);
        f.predict(&c, 0.0, 0.0, 1.0);
        // 20 m off with σ 0.5 m: far beyond the gate.
        let outlier = fix(1.0, 20.0, 0.0, 0.5);
        assert_eq!(
            f.update(&c, &outlier, 1.0, 0.0, 0.0),
            FixOutcome::Rejected(FixRejection::Outlier)
        );
        assert_eq!((f.x_m(), f.y_m()), (0.0, 0.0));
        // The same offset claimed with σ 20 m is within the gate and barely moves the estimate.
        let vague = fix(2.0, 20.0, 0.0, 20.0);
        assert_eq!(f.update(&c, &vague, 2.0, 0.0, 0.0), FixOutcome::Accepted);
        assert!(f.x_m() > 0.0 && f.x_m() < 0.01, "{}", f.x_m());
        // A good fix nearby is taken.
        let good = fix(3.0, 0.2, -0.1, 0.3);
        assert_eq!(f.update(&c, &good, 3.0, 0.0, 0.0), FixOutcome::Accepted);
        assert_eq!((f.accepted(), f.rejected()), (2, 1));
    }

    #[test]
    fn consistent_outliers_put_a_diverged_estimate_at_the_fixes() {
        let c = cfg();
        assert_eq!(c.reinit_after_outliers, 3);
        let mut f = PositionFilter::new(&c);
        // The estimate starts 20 m off (a wrong start pose); the vehicle swims east at 0.25 m/s
        // and fixes (σ 0.5 m, on the truth) come every 10 s.
        f.set_position(-20.0, 0.0);
        let (v, dt) = (0.25, 0.01);
        let mut outcomes = Vec::new();
        for step in 1..=6000 {
            let t = step as f64 * dt;
            f.predict(&c, 0.0, v, dt);
            if step % 1000 == 0 {
                outcomes.push(f.update(&c, &fix(t, v * t, 0.0, 0.5), t, 0.0, v));
            }
        }
        let outlier = FixOutcome::Rejected(FixRejection::Outlier);
        assert_eq!(outcomes[..3], [outlier, outlier, FixOutcome::Reinitialised]);
        assert!(
            outcomes[3..].iter().all(|o| *o == FixOutcome::Accepted),
            "{outcomes:?}"
        );
        assert!((f.x_m() - v * 60.0).abs() < 0.5, "{}", f.x_m());
        assert_eq!(
            (f.accepted(), f.rejected(), f.reinitialisations()),
            (4, 2, 1)
        );
    }

    #[test]
    fn outliers_that_disagree_with_each_other_never_move_the_estimate() {
        let c = cfg();
        let mut f = PositionFilter::new(&c);
        // A source jumping ±20 m about a vehicle at rest at the origin.
        for i in 1..=20 {
            let t = i as f64;
            f.predict(&c, 0.0, 0.0, 1.0);
            let y = if i % 2 == 0 { 20.0 } else { -20.0 };
            assert_eq!(
                f.update(&c, &fix(t, 0.0, y, 0.5), t, 0.0, 0.0),
                FixOutcome::Rejected(FixRejection::Outlier),
                "fix {i}"
            );
        }
        assert_eq!((f.x_m(), f.y_m()), (0.0, 0.0));
        assert_eq!((f.rejected(), f.reinitialisations()), (20, 0));
    }

    #[test]
    fn nan_invalid_stale_future_and_out_of_order_fixes_are_refused_and_a_repeat_ignored() {
        let c = cfg();
        let mut f = PositionFilter::new(&c);
        let now = 10.0;
        let cases = [
            (fix(now, f64::NAN, 0.0, 0.5), FixRejection::Invalid),
            (fix(now, 0.0, f64::INFINITY, 0.5), FixRejection::Invalid),
            (fix(now, 0.0, 0.0, f64::NAN), FixRejection::Invalid),
            (fix(now, 0.0, 0.0, 0.0), FixRejection::Invalid),
            (fix(f64::NAN, 0.0, 0.0, 0.5), FixRejection::Invalid),
            (
                PositionFixMeasurement {
                    valid: false,
                    ..fix(now, 0.0, 0.0, 0.5)
                },
                FixRejection::Invalid,
            ),
            (
                fix(now - c.max_age_s - 0.1, 0.0, 0.0, 0.5),
                FixRejection::Stale,
            ),
            (
                fix(now + c.max_future_s + 0.1, 0.0, 0.0, 0.5),
                FixRejection::Future,
            ),
        ];
        for (k, (mut m, why)) in cases.into_iter().enumerate() {
            // Distinct stamps: a repeated one would be ignored, not judged.
            m.stamp_s -= 1e-3 * k as f64;
            assert_eq!(
                f.update(&c, &m, now, 0.0, 0.0),
                FixOutcome::Rejected(why),
                "{m:?}"
            );
        }
        assert_eq!((f.x_m(), f.y_m(), f.speed_scale()), (0.0, 0.0, 1.0));
        assert!(f.sigma_x_m().is_finite());
        let good = fix(now - 0.5, 0.1, 0.0, 0.5);
        assert_eq!(f.update(&c, &good, now, 0.0, 0.0), FixOutcome::Accepted);
        assert_eq!(
            f.update(&c, &good, now + 0.01, 0.0, 0.0),
            FixOutcome::Repeated
        );
        assert_eq!(
            f.update(&c, &fix(now - 0.6, 0.1, 0.0, 0.5), now, 0.0, 0.0),
            FixOutcome::Rejected(FixRejection::OutOfOrder)
        );
        assert_eq!((f.accepted(), f.rejected()), (1, 9));
    }

    #[test]
    fn a_late_fix_is_compared_with_where_the_vehicle_was_when_it_was_measured() {
        let c = cfg();
        let mut f = PositionFilter::new(&c);
        for _ in 0..1000 {
            f.predict(&c, 0.0, 0.2, 0.01);
        }
        let (x_now, sigma_before) = (f.x_m(), f.sigma_x_m());
        assert!((x_now - 2.0).abs() < 1e-9);
        // A perfect fix of where the vehicle was 1 s ago (1.8 m): nothing to correct.
        let late = fix(9.0, 1.8, 0.0, 0.5);
        assert_eq!(f.update(&c, &late, 10.0, 0.0, 0.2), FixOutcome::Accepted);
        assert!((f.x_m() - x_now).abs() < 1e-6, "{}", f.x_m());
        assert!(f.sigma_x_m() < sigma_before);
    }

    #[test]
    fn set_position_moves_the_estimate_and_resets_its_sigma() {
        let c = cfg();
        let mut f = PositionFilter::new(&c);
        for _ in 0..1000 {
            f.predict(&c, 0.3, 0.3, 0.01);
        }
        f.set_position(4.0, -2.0);
        assert_eq!((f.x_m(), f.y_m()), (4.0, -2.0));
        assert!((f.sigma_x_m() - c.initial_sigma_m).abs() < 1e-12);
        assert!((f.sigma_y_m() - c.initial_sigma_m).abs() < 1e-12);
        // Kept: only its own random walk over the 10 s.
        assert!((f.sigma_speed_scale() - c.initial_speed_scale_sigma).abs() < 1e-3);
    }
}
