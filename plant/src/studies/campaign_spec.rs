//! A simulation campaign's file (`configs/campaigns/*.toml`): what is run (a mission, or a
//! heading step), how many runs, and which `vehicle.toml` / `ngc.toml` values are perturbed,
//! with which distribution between which bounds.
//!
//! Run `k` (0-based) of a campaign is fixed by the file alone: IMU noise seed
//! `first_seed + k`, and perturbation index `k`, whose values are drawn from a random stream
//! seeded from (`perturbation_seed`, `k`) only — not from the thread or the shard that runs it.
//! A perturbed value is written into the file's text ([`replace_value`]) and the text is parsed
//! and validated as the file itself would be, so a perturbation goes through the same checks as
//! a hand edit.

use std::path::{Component, Path, PathBuf};

use serde::Deserialize;

use scomber_daemon::mission_file::Mission;
use scomber_daemon::ngc::NgcConfig;

use super::step_response;
use super::toml_patch::replace_value;
use crate::lockstep::LockstepSetup;
use crate::physics::params::VehicleParams;
use crate::rng::SplitMix64;
use crate::sim_config::{SimConfig, defining_file};

/// Runs a campaign file may ask for (a bound on the work and on the output, not a physical one).
pub const MAX_RUNS: u32 = 1_000_000;

/// Why a campaign cannot be loaded or a run set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("campaign {path}: {message}")]
pub struct CampaignError {
    pub path: String,
    pub message: String,
}

/// The file as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct CampaignFile {
    name: String,
    /// The simulation config (`configs/sim.toml`), relative to the campaign file.
    config: PathBuf,
    runs: u32,
    first_seed: u64,
    perturbation_seed: u64,
    study: StudyFile,
    #[serde(default)]
    perturb: Vec<Perturbation>,
    #[serde(default)]
    summary: SummarySettings,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, tag = "kind", rename_all = "snake_case")]
enum StudyFile {
    /// A mission file (waypoints, or heading legs: a heading hold is a mission of one leg).
    Mission { mission: PathBuf },
    /// A heading step from a straight cruise at heading 0 (`scomber-plant step`).
    Step {
        heading_deg: f64,
        speed_bl_s: f64,
        run_s: f64,
    },
}

/// What each run does.
#[derive(Debug, Clone, PartialEq)]
pub enum Study {
    Mission {
        path: PathBuf,
        mission: Mission,
    },
    Step {
        heading_deg: f64,
        speed_bl_s: f64,
        run_s: f64,
    },
}

/// Which file a perturbed key lives in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// The vehicle file the simulation config names (`[plant] vehicle`).
    Vehicle,
    /// The file that defines the simulation config's `[ngc]` tables (`configs/ngc.toml`).
    Ngc,
}

/// How a perturbed value is drawn between its bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Distribution {
    Uniform,
    /// Normal, centred between the bounds, the bounds at ±2σ, redrawn outside them.
    Normal,
}

/// One perturbed value.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Perturbation {
    pub file: Target,
    /// The key as the file spells it, table path and name: `body.forebody_radius_m`,
    /// `ngc.heading_control.manoeuvring_map.turn_rate_rad_s`.
    pub key: String,
    pub distribution: Distribution,
    /// The file's value times a factor in `[lo, hi]` (an array: every element by the same
    /// factor, a map mis-measured as a whole).
    pub scale: Option<[f64; 2]>,
    /// Or an absolute value in `[lo, hi]`, in the key's unit (scalars only).
    pub range: Option<[f64; 2]>,
    /// Where the bounds come from (the file's stated range, a table of the paper, or "assumed").
    pub provenance: String,
}

/// What the summary ranks.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SummarySettings {
    /// Report metric by which the worst completed runs are ranked (larger is worse).
    pub worst_by: String,
    /// How many worst runs the summary lists (the incomplete ones first).
    pub worst_count: usize,
}

impl Default for SummarySettings {
    fn default() -> Self {
        SummarySettings {
            worst_by: "max_cross_track_m".into(),
            worst_count: 5,
        }
    }
}

/// One drawn perturbation of a run, as its JSON line records it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Drawn {
    pub key: String,
    /// The factor on the file's value (`None` for a range around a nominal 0).
    pub factor: Option<f64>,
    /// The value written (scalars; `None` for an array).
    pub value: Option<f64>,
}

/// A perturbation resolved against its file: the nominal value and where to write it.
#[derive(Debug, Clone)]
struct Resolved {
    spec: Perturbation,
    table: String,
    name: String,
    nominal: toml::Value,
    /// `[lo, hi]` of the drawn number (a factor for `scale`, a value for `range`).
    bounds: [f64; 2],
}

/// A loaded, checked campaign.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The campaign file, as given (lexically normalised).
    pub path: PathBuf,
    pub name: String,
    pub runs: u32,
    pub first_seed: u64,
    pub perturbation_seed: u64,
    pub study: Study,
    pub summary: SummarySettings,
    /// FNV-1a 64 of the campaign file's text, in hex: every run line carries it, so a merge
    /// refuses lines of another campaign or of an edited file.
    pub fingerprint: String,
    base: LockstepSetup,
    vehicle_text: String,
    vehicle_origin: String,
    ngc_text: String,
    perturb: Vec<Resolved>,
}

impl Campaign {
    pub fn load(path: &Path) -> Result<Campaign, CampaignError> {
        let path = normalise(path);
        let shown = path.display().to_string();
        let err = |message: String| CampaignError {
            path: shown.clone(),
            message,
        };
        let text = std::fs::read_to_string(&path).map_err(|e| err(format!("cannot read: {e}")))?;
        let file: CampaignFile = toml::from_str(&text).map_err(|e| err(e.to_string()))?;
        if file.runs == 0 || file.runs > MAX_RUNS {
            return Err(err(format!(
                "runs = {} is out of range: allowed [1, {MAX_RUNS}]",
                file.runs
            )));
        }
        if file.first_seed.checked_add(u64::from(file.runs)).is_none() {
            return Err(err(format!(
                "first_seed = {}: first_seed + runs overflows 64 bits",
                file.first_seed
            )));
        }
        if file.summary.worst_count > 1000 {
            return Err(err(format!(
                "summary.worst_count = {} is out of range: allowed [0, 1000]",
                file.summary.worst_count
            )));
        }
        let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let config_path = normalise(&dir.join(&file.config));
        let sim = SimConfig::load(&config_path).map_err(|e| err(e.to_string()))?;
        let study = match &file.study {
            StudyFile::Mission { mission } => {
                let p = normalise(&dir.join(mission));
                let m = Mission::load(&p).map_err(|e| err(e.to_string()))?;
                Study::Mission {
                    path: p,
                    mission: m,
                }
            }
            StudyFile::Step {
                heading_deg,
                speed_bl_s,
                run_s,
            } => {
                step_response::check_inputs(*heading_deg, *speed_bl_s, *run_s)
                    .map_err(|e| err(format!("study: {e}")))?;
                Study::Step {
                    heading_deg: *heading_deg,
                    speed_bl_s: *speed_bl_s,
                    run_s: *run_s,
                }
            }
        };
        let vehicle_text = std::fs::read_to_string(&sim.vehicle_path)
            .map_err(|e| err(format!("cannot read {}: {e}", sim.vehicle_path.display())))?;
        let base = sim.lockstep_setup();
        let ngc_text = if file.perturb.iter().any(|p| p.file == Target::Ngc) {
            ngc_text(&config_path, &base.ngc).map_err(&err)?
        } else {
            String::new()
        };
        let mut perturb = Vec::with_capacity(file.perturb.len());
        for (i, p) in file.perturb.iter().enumerate() {
            if file.perturb[..i]
                .iter()
                .any(|q| q.key == p.key && q.file == p.file)
            {
                return Err(err(format!("perturb[{i}]: {} is perturbed twice", p.key)));
            }
            let source = match p.file {
                Target::Vehicle => &vehicle_text,
                Target::Ngc => &ngc_text,
            };
            perturb
                .push(resolve(p, source).map_err(|e| err(format!("perturb[{i}] {}: {e}", p.key)))?);
        }
        let campaign = Campaign {
            path,
            name: file.name,
            runs: file.runs,
            first_seed: file.first_seed,
            perturbation_seed: file.perturbation_seed,
            study,
            summary: file.summary,
            fingerprint: format!("{:016x}", fnv1a64(text.as_bytes())),
            base,
            vehicle_origin: sim.vehicle_path.display().to_string(),
            vehicle_text,
            ngc_text,
            perturb,
        };
        // Every value at its lower bound, then at its upper bound, must make a valid vehicle and
        // controller: a bad bound is found here, not in run 137.
        for corner in 0..2 {
            let draws: Vec<f64> = campaign.perturb.iter().map(|r| r.bounds[corner]).collect();
            campaign.apply(&draws).map_err(|e| {
                err(format!(
                    "every value at its {} bound: {}",
                    ["lower", "upper"][corner],
                    e.message
                ))
            })?;
        }
        Ok(campaign)
    }

    /// The IMU noise seed of run `index`.
    pub fn seed(&self, index: u32) -> u64 {
        self.first_seed + u64::from(index)
    }

    /// The drawn numbers of perturbation `index` (a factor or a value per perturbation, in the
    /// file's order), from a stream that depends on (`perturbation_seed`, `index`) only.
    pub fn draws(&self, index: u32) -> Vec<f64> {
        let mut rng = run_stream(self.perturbation_seed, index);
        self.perturb
            .iter()
            .map(|r| draw(&mut rng, r.spec.distribution, r.bounds))
            .collect()
    }

    /// The lockstep set-up of perturbation `index`, and what was drawn.
    pub fn setup(&self, index: u32) -> Result<(LockstepSetup, Vec<Drawn>), CampaignError> {
        self.apply(&self.draws(index))
    }

    fn apply(&self, draws: &[f64]) -> Result<(LockstepSetup, Vec<Drawn>), CampaignError> {
        let err = |message: String| CampaignError {
            path: self.path.display().to_string(),
            message,
        };
        let mut setup = self.base.clone();
        let (mut vehicle, mut ngc) = (self.vehicle_text.clone(), self.ngc_text.clone());
        let mut drawn = Vec::with_capacity(draws.len());
        for (r, x) in self.perturb.iter().zip(draws) {
            let (value, record) = if r.spec.scale.is_some() {
                let scaled = scale_value(&r.nominal, *x);
                let value = scaled.as_float();
                (
                    scaled,
                    Drawn {
                        key: r.spec.key.clone(),
                        factor: Some(*x),
                        value,
                    },
                )
            } else {
                let nominal = r.nominal.as_float().unwrap_or(f64::NAN);
                (
                    toml::Value::Float(*x),
                    Drawn {
                        key: r.spec.key.clone(),
                        factor: (nominal != 0.0).then(|| x / nominal),
                        value: Some(*x),
                    },
                )
            };
            let text = match r.spec.file {
                Target::Vehicle => &mut vehicle,
                Target::Ngc => &mut ngc,
            };
            *text = replace_value(text, &r.table, &r.name, &toml_text(&value))
                .map_err(|e| err(format!("{}: {e}", r.spec.key)))?;
            drawn.push(record);
        }
        if self.perturb.iter().any(|r| r.spec.file == Target::Vehicle) {
            setup.vehicle = VehicleParams::from_toml_str(&vehicle, &self.vehicle_origin)
                .map_err(|e| err(e.to_string()))?;
        }
        if self.perturb.iter().any(|r| r.spec.file == Target::Ngc) {
            setup.ngc =
                NgcConfig::from_daemon_toml_str(&ngc).map_err(|e| err(format!("ngc: {e}")))?;
        }
        Ok((setup, drawn))
    }

    /// The command that runs run `index` alone, with a plot (missions).
    pub fn replay_command(&self, index: u32) -> String {
        let campaign = self.path.display();
        let seed = self.seed(index);
        match &self.study {
            Study::Mission { path, .. } => format!(
                "scomber-plant sim --mission {} --seed {seed} --perturb {campaign} --index {index} --plot run-{index}.png",
                path.display()
            ),
            Study::Step {
                heading_deg,
                speed_bl_s,
                run_s,
            } => format!(
                "scomber-plant step --heading-deg {heading_deg} --speed-bl-s {speed_bl_s} --run-s {run_s} --seed {seed} --perturb {campaign} --index {index}"
            ),
        }
    }
}

/// The text of the file that defines `config`'s `[ngc]` tables, checked to give exactly the
/// controller the simulation config gives (so patching it perturbs what the runs use).
fn ngc_text(config: &Path, effective: &NgcConfig) -> Result<String, String> {
    let file = defining_file(config, &["ngc"], 0)?
        .ok_or_else(|| format!("{}: no [ngc] tables to perturb", config.display()))?;
    let text = std::fs::read_to_string(&file)
        .map_err(|e| format!("cannot read {}: {e}", file.display()))?;
    let own =
        NgcConfig::from_daemon_toml_str(&text).map_err(|e| format!("{}: {e}", file.display()))?;
    if &own != effective {
        return Err(format!(
            "{} overrides [ngc] values of {}: perturb a simulation config whose controller is one file",
            config.display(),
            file.display()
        ));
    }
    Ok(text)
}

fn resolve(p: &Perturbation, text: &str) -> Result<Resolved, String> {
    let (table, name) = p
        .key
        .rsplit_once('.')
        .ok_or_else(|| "the key needs its table: table.key".to_string())?;
    let root: toml::Table = toml::from_str(text).map_err(|e| e.to_string())?;
    let mut tab = &root;
    for part in table.split('.') {
        tab = tab
            .get(part)
            .and_then(|v| v.as_table())
            .ok_or_else(|| format!("no [{table}] table in the file"))?;
    }
    let nominal = tab
        .get(name)
        .ok_or_else(|| format!("no key {name} in [{table}]"))?
        .clone();
    if !is_float_tree(&nominal) {
        return Err(format!("{nominal} is not a float or an array of floats"));
    }
    let bounds = match (p.scale, p.range) {
        (Some(s), None) => {
            if !(s[0].is_finite() && s[1].is_finite() && 0.0 < s[0] && s[0] <= s[1]) {
                return Err(format!(
                    "scale = {s:?} is not allowed: 0 < lo <= hi, finite"
                ));
            }
            s
        }
        (None, Some(r)) => {
            if nominal.as_float().is_none() {
                return Err("range is for scalars; an array takes scale".into());
            }
            if !(r[0].is_finite() && r[1].is_finite() && r[0] <= r[1]) {
                return Err(format!("range = {r:?} is not allowed: lo <= hi, finite"));
            }
            r
        }
        _ => return Err("give exactly one of scale = [lo, hi] or range = [lo, hi]".into()),
    };
    if p.provenance.trim().is_empty() {
        return Err("provenance is empty: say where the bounds come from".into());
    }
    Ok(Resolved {
        spec: p.clone(),
        table: table.to_string(),
        name: name.to_string(),
        nominal,
        bounds,
    })
}

fn is_float_tree(v: &toml::Value) -> bool {
    match v {
        toml::Value::Float(_) => true,
        toml::Value::Array(a) => !a.is_empty() && a.iter().all(is_float_tree),
        _ => false,
    }
}

fn scale_value(v: &toml::Value, factor: f64) -> toml::Value {
    match v {
        toml::Value::Float(x) => toml::Value::Float(x * factor),
        toml::Value::Array(a) => {
            toml::Value::Array(a.iter().map(|e| scale_value(e, factor)).collect())
        }
        other => other.clone(),
    }
}

/// TOML source of a float or a (nested) array of floats; `{:?}` is the shortest text that
/// reads back as the same f64, and always a TOML float (`0.05`, `1.0`, `1e-5`).
fn toml_text(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) => format!("{x:?}"),
        toml::Value::Array(a) => {
            let items: Vec<String> = a.iter().map(toml_text).collect();
            format!("[{}]", items.join(", "))
        }
        other => other.to_string(),
    }
}

/// The random stream of perturbation `index`: SplitMix64 seeded by a hash of the campaign's
/// seed and the index (adjacent indices get unrelated streams, not shifted copies of one).
fn run_stream(perturbation_seed: u64, index: u32) -> SplitMix64 {
    let key = SplitMix64::new(perturbation_seed).next_u64() ^ u64::from(index);
    SplitMix64::new(SplitMix64::new(key).next_u64())
}

fn draw(rng: &mut SplitMix64, distribution: Distribution, [lo, hi]: [f64; 2]) -> f64 {
    match distribution {
        Distribution::Uniform => lo + (hi - lo) * rng.uniform(),
        Distribution::Normal => {
            // Redrawn beyond 2σ (4.6 % of draws); the loop is bounded for safety.
            let mut z = rng.normal();
            for _ in 0..64 {
                if z.abs() <= 2.0 {
                    break;
                }
                z = rng.normal();
            }
            let z = z.clamp(-2.0, 2.0);
            0.5 * (lo + hi) + z * 0.25 * (hi - lo)
        }
    }
}

/// FNV-1a, 64 bits.
fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// `a/b/../c` as `a/c` (lexically; the replay commands name the files a reader recognises).
fn normalise(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir
                if matches!(out.components().next_back(), Some(Component::Normal(_))) =>
            {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_depend_on_seed_and_index_only() {
        let a: Vec<u64> = (0..4).map(|_| run_stream(7, 3).next_u64()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]));
        let mut s3 = run_stream(7, 3);
        let mut s4 = run_stream(7, 4);
        let x3: Vec<u64> = (0..3).map(|_| s3.next_u64()).collect();
        let x4: Vec<u64> = (0..3).map(|_| s4.next_u64()).collect();
        // Not a shifted copy of the neighbour's stream.
        assert!(x3.iter().all(|x| !x4.contains(x)), "{x3:?} {x4:?}");
        assert_ne!(run_stream(8, 3).next_u64(), x3[0]);
    }

    #[test]
    fn draws_stay_in_bounds_and_spread() {
        let mut rng = SplitMix64::new(1);
        for dist in [Distribution::Uniform, Distribution::Normal] {
            let xs: Vec<f64> = (0..2000)
                .map(|_| draw(&mut rng, dist, [0.9, 1.1]))
                .collect();
            assert!(xs.iter().all(|x| (0.9..=1.1).contains(x)), "{dist:?}");
            let below = xs.iter().filter(|x| **x < 0.95).count();
            let mean = xs.iter().sum::<f64>() / xs.len() as f64;
            assert!((mean - 1.0).abs() < 0.01, "{dist:?} mean {mean}");
            // Uniform: a quarter below 0.95; normal with the bounds at 2 sigma: ~14 %.
            let expected = if dist == Distribution::Uniform {
                500.0
            } else {
                270.0
            };
            assert!((below as f64 - expected).abs() < 80.0, "{dist:?} {below}");
        }
    }

    #[test]
    fn values_are_written_as_floats_that_read_back_exactly() {
        let v = toml::Value::Array(vec![
            toml::Value::Array(vec![toml::Value::Float(0.0398), toml::Value::Float(1.0)]),
            toml::Value::Array(vec![toml::Value::Float(2.5e-5), toml::Value::Float(0.3)]),
        ]);
        let scaled = scale_value(&v, 1.1);
        let text = format!("x = {}\n", toml_text(&scaled));
        let back: toml::Table = toml::from_str(&text).expect("parses");
        assert_eq!(back.get("x"), Some(&scaled), "{text}");
        assert_eq!(toml_text(&toml::Value::Float(1.0)), "1.0");
    }

    #[test]
    fn paths_are_normalised_lexically() {
        assert_eq!(
            normalise(Path::new("configs/campaigns/../missions/./square.toml")),
            PathBuf::from("configs/missions/square.toml")
        );
        assert_eq!(normalise(Path::new("../a/b")), PathBuf::from("../a/b"));
    }
}
