//! The simulated position-fix source (`[plant.position_fix]` of sim.toml): the true position
//! (the fish's centre of mass, where the missions are judged: the antenna or tracker tag is
//! assumed there) plus white noise of the configured σ per axis, every `period_s`, delivered
//! `latency_s` after it was measured, lost with `loss_probability`, and none during outages
//! (the last `outage_s` of every `outage_every_s`: the vehicle submerged between surface
//! intervals). Seeded, so a run is reproducible.

use serde::Deserialize;

use crate::rng::SplitMix64;
use scomber_daemon::params::{Allowed, Bound, Get, Param, check};

/// Fix error model and schedule (`[plant.position_fix]`; absent: no fixes).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixModel {
    /// Emit fixes at all.
    pub enabled: bool,
    /// Time between fixes, s.
    pub period_s: f64,
    /// White noise per axis, 1σ, m (also the σ the fix reports).
    pub sigma_m: f64,
    /// Delivery delay after the measurement, s (< `period_s`).
    pub latency_s: f64,
    /// Outage cycle, s (0: no outages).
    pub outage_every_s: f64,
    /// No fixes in the last this-many seconds of each cycle, s.
    pub outage_s: f64,
    /// Probability that a due fix is lost.
    pub loss_probability: f64,
    /// Seed of the noise and the losses.
    pub seed: u64,
}

impl Default for FixModel {
    /// No fixes.
    fn default() -> FixModel {
        FixModel {
            enabled: false,
            period_s: 10.0,
            sigma_m: 0.5,
            latency_s: 0.0,
            outage_every_s: 0.0,
            outage_s: 0.0,
            loss_probability: 0.0,
            seed: 1,
        }
    }
}

const fn n(v: f64) -> Bound {
    Bound::Num(v)
}

/// Every key of `[plant.position_fix]`: unit, allowed values, meaning.
pub const FIX_PARAMS: &[Param<FixModel>] = &[
    Param {
        key: "enabled",
        unit: "",
        allowed: &[Allowed::Rule("`true` or `false`")],
        meaning: "emulate position fixes (lockstep: to the core; `hil`: `PositionFix` on `<prefix>/position_fix`)",
        get: Get::Other,
    },
    Param {
        key: "period_s",
        unit: "s",
        allowed: &[Allowed::Closed(n(0.01), n(3600.0))],
        meaning: "time between fixes",
        get: Get::Num(|m| m.period_s),
    },
    Param {
        key: "sigma_m",
        unit: "m",
        allowed: &[Allowed::Closed(n(0.001), n(100.0))],
        meaning: "white noise per axis, 1σ (the σ each fix reports)",
        get: Get::Num(|m| m.sigma_m),
    },
    Param {
        key: "latency_s",
        unit: "s",
        allowed: &[
            Allowed::Closed(n(0.0), n(10.0)),
            Allowed::Rule("below `period_s`"),
        ],
        meaning: "delivery delay after the measurement (the fix's stamp is the measurement's)",
        get: Get::Num(|m| m.latency_s),
    },
    Param {
        key: "outage_every_s",
        unit: "s",
        allowed: &[Allowed::Closed(n(0.0), n(1e6))],
        meaning: "outage cycle (0: none)",
        get: Get::Num(|m| m.outage_every_s),
    },
    Param {
        key: "outage_s",
        unit: "s",
        allowed: &[
            Allowed::Closed(n(0.0), n(1e6)),
            Allowed::Rule("at most `outage_every_s`"),
        ],
        meaning: "no fixes in the last this-many seconds of each cycle (submerged)",
        get: Get::Num(|m| m.outage_s),
    },
    Param {
        key: "loss_probability",
        unit: "",
        allowed: &[Allowed::Closed(n(0.0), n(1.0))],
        meaning: "probability that a due fix is lost",
        get: Get::Num(|m| m.loss_probability),
    },
    Param {
        key: "seed",
        unit: "",
        allowed: &[Allowed::Rule("an unsigned 64-bit integer")],
        meaning: "seed of the noise and the losses",
        get: Get::Other,
    },
];

impl FixModel {
    /// Checks every value against [`FIX_PARAMS`]; the error names `plant.position_fix.<key>`.
    pub fn validate(&self) -> Result<(), String> {
        check(FIX_PARAMS, self).map_err(|v| v.message("plant.position_fix."))?;
        if self.latency_s >= self.period_s {
            return Err(format!(
                "plant.position_fix.latency_s = {} is out of range: allowed below period_s = {}",
                self.latency_s, self.period_s
            ));
        }
        if self.outage_s > self.outage_every_s {
            return Err(format!(
                "plant.position_fix.outage_s = {} is out of range: allowed at most outage_every_s = {}",
                self.outage_s, self.outage_every_s
            ));
        }
        Ok(())
    }
}

/// One emulated fix (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmulatedFix {
    /// When the position was measured, s of plant time.
    pub stamp_s: f64,
    pub x_m: f64,
    pub y_m: f64,
    pub sigma_m: f64,
}

/// A fix source on the plant clock.
#[derive(Debug, Clone)]
pub struct FixSource {
    model: FixModel,
    rng: SplitMix64,
    next_s: f64,
    pending: Option<(f64, EmulatedFix)>,
}

impl FixSource {
    /// The first fix is measured one period after start.
    pub fn new(model: FixModel) -> FixSource {
        FixSource {
            model,
            rng: SplitMix64::new(model.seed),
            next_s: model.period_s,
            pending: None,
        }
    }

    /// The fix delivered at `now_s`, if any, measuring the true position `(x_m, y_m)` when one
    /// is due (call once per tick, times increasing).
    pub fn poll(&mut self, now_s: f64, x_m: f64, y_m: f64) -> Option<EmulatedFix> {
        let m = self.model;
        if !m.enabled {
            return None;
        }
        let mut out = None;
        if let Some((at_s, fix)) = self.pending
            && at_s <= now_s + 1e-12
        {
            self.pending = None;
            out = Some(fix);
        }
        if now_s + 1e-12 < self.next_s {
            return out;
        }
        self.next_s += m.period_s;
        if self.next_s <= now_s {
            self.next_s = now_s + m.period_s;
        }
        let submerged = m.outage_every_s > 0.0
            && now_s.rem_euclid(m.outage_every_s) >= m.outage_every_s - m.outage_s;
        let lost = m.loss_probability > 0.0 && self.rng.uniform() < m.loss_probability;
        if submerged || lost {
            return out;
        }
        let fix = EmulatedFix {
            stamp_s: now_s,
            x_m: x_m + m.sigma_m * self.rng.normal(),
            y_m: y_m + m.sigma_m * self.rng.normal(),
            sigma_m: m.sigma_m,
        };
        if m.latency_s > 0.0 {
            self.pending = Some((now_s + m.latency_s, fix));
            out
        } else {
            Some(fix)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> FixModel {
        FixModel {
            enabled: true,
            period_s: 1.0,
            sigma_m: 0.5,
            ..FixModel::default()
        }
    }

    fn run(m: FixModel, seconds: u32) -> Vec<(f64, EmulatedFix)> {
        let mut src = FixSource::new(m);
        let mut out = Vec::new();
        for k in 0..seconds * 100 {
            let t = f64::from(k) * 0.01;
            if let Some(f) = src.poll(t, 3.0, -4.0) {
                out.push((t, f));
            }
        }
        out
    }

    #[test]
    fn fixes_come_every_period_with_the_configured_noise_and_are_reproducible() {
        let fixes = run(model(), 2000);
        assert_eq!(fixes.len(), 1999);
        let n = fixes.len() as f64;
        let mean_x = fixes.iter().map(|(_, f)| f.x_m).sum::<f64>() / n;
        let var_x = fixes
            .iter()
            .map(|(_, f)| (f.x_m - mean_x).powi(2))
            .sum::<f64>()
            / n;
        assert!((mean_x - 3.0).abs() < 0.05, "{mean_x}");
        assert!((var_x.sqrt() - 0.5).abs() < 0.03, "{}", var_x.sqrt());
        assert!(
            fixes
                .iter()
                .all(|(t, f)| f.stamp_s == *t && f.sigma_m == 0.5)
        );
        assert_eq!(fixes, run(model(), 2000));
        assert!(run(FixModel::default(), 100).is_empty());
    }

    #[test]
    fn latency_outages_and_losses() {
        let late = run(
            FixModel {
                latency_s: 0.3,
                ..model()
            },
            10,
        );
        assert!(!late.is_empty());
        assert!(
            late.iter()
                .all(|(t, f)| (t - f.stamp_s - 0.3).abs() < 0.011)
        );
        // Submerged the last 6 s of every 10 s: fixes at 1..=4 s of each cycle.
        let outages = run(
            FixModel {
                outage_every_s: 10.0,
                outage_s: 6.0,
                ..model()
            },
            100,
        );
        assert!(
            outages.iter().all(|(t, _)| t.rem_euclid(10.0) < 4.0 + 1e-9),
            "{outages:?}"
        );
        assert_eq!(outages.len(), 40 - 1);
        let lossy = run(
            FixModel {
                loss_probability: 0.5,
                ..model()
            },
            2000,
        );
        assert!((800..1200).contains(&lossy.len()), "{}", lossy.len());
    }

    #[test]
    fn bad_values_are_named() {
        let mut m = model();
        m.latency_s = 1.0;
        assert!(
            m.validate()
                .unwrap_err()
                .contains("plant.position_fix.latency_s")
        );
        let mut m = model();
        m.sigma_m = f64::NAN;
        assert!(
            m.validate()
                .unwrap_err()
                .contains("plant.position_fix.sigma_m")
        );
        let mut m = model();
        m.outage_every_s = 5.0;
        m.outage_s = 6.0;
        assert!(
            m.validate()
                .unwrap_err()
                .contains("plant.position_fix.outage_s")
        );
        assert_eq!(model().validate(), Ok(()));
    }
}
