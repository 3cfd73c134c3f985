//! Simulation campaigns: the first runs of the shipped campaign complete within the bounds the
//! README states; shards merged give the summary of one run, bit for bit; a run replays alone
//! with `sim --perturb --index`; bad campaign files and bad shard sets are refused.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use std::path::{Path, PathBuf};
use std::process::Command;

use scomber_plant::studies::campaign_run::{self, RunRecord, Shard};
use scomber_plant::studies::campaign_spec::Campaign;
use scomber_plant::studies::campaign_summary::{self, Summary};

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs")
}

fn shipped() -> Campaign {
    Campaign::load(&configs().join("campaigns/square.toml")).unwrap_or_else(|e| panic!("{e}"))
}

struct TempDir(PathBuf);
impl TempDir {
    fn new(tag: &str) -> TempDir {
        let d = std::env::temp_dir().join(format!("scomber-campaign-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        TempDir(d)
    }
}
impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A campaign file in `dir` on the shipped configs, with `body` after the header.
fn campaign_file(dir: &Path, name: &str, runs: u32, body: &str) -> PathBuf {
    let c = configs();
    let text = format!(
        "name = \"{name}\"\nconfig = \"{}\"\nruns = {runs}\nfirst_seed = 11\nperturbation_seed = 5\n{body}",
        c.join("sim.toml").display()
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

const STEP_STUDY: &str = "[study]\nkind = \"step\"\nheading_deg = 90.0\nspeed_bl_s = 0.25\nrun_s = 30.0\n\
[summary]\nworst_by = \"overshoot_deg\"\nworst_count = 3\n\
[[perturb]]\nfile = \"vehicle\"\nkey = \"body.forebody_radius_m\"\ndistribution = \"normal\"\nrange = [0.050, 0.062]\nprovenance = \"vehicle.toml\"\n\
[[perturb]]\nfile = \"ngc\"\nkey = \"ngc.heading_control.manoeuvring_map.turn_rate_rad_s\"\ndistribution = \"uniform\"\nscale = [0.8, 1.2]\nprovenance = \"assumed\"\n";

/// The first runs of configs/campaigns/square.toml (the same seeds and perturbations as the
/// shipped campaign's runs 0..10) complete, and their p95 stay within the bounds the README
/// states for the whole campaign.
#[test]
fn the_first_runs_of_the_shipped_campaign_complete_within_the_readme_bounds() {
    let campaign = shipped();
    let records = campaign_run::run_range(&campaign, 0..10, 0, &|| {}).unwrap();
    let s = campaign_summary::summarize(&campaign, &records);
    assert_eq!(s.completion_rate, 1.0, "{}", campaign_summary::render(&s));
    let p95 = |k: &str| {
        s.metrics
            .get(k)
            .and_then(|m| m.p95)
            .unwrap_or_else(|| panic!("no {k}"))
    };
    // README "Simulation campaigns": the bounds the shipped campaign's p95 stays within.
    for (key, bound) in [
        ("cross_track_rmse_m", 1.0),
        ("max_cross_track_m", 3.0),
        ("heading_rmse_deg", 17.0),
        ("sim_time_s", 160.0),
    ] {
        assert!(
            p95(key) <= bound,
            "p95 {key} = {} > {bound}\n{}",
            p95(key),
            campaign_summary::render(&s)
        );
    }
    // The perturbation is real: the drawn vehicles differ from run to run and from the file.
    let radii: Vec<f64> = records
        .iter()
        .map(|r| r.perturbation[0].value.unwrap())
        .collect();
    assert!(
        radii.iter().all(|r| (0.050..=0.062).contains(r)),
        "{radii:?}"
    );
    assert!(radii.windows(2).all(|w| w[0] != w[1]), "{radii:?}");
    let xt: Vec<f64> = records
        .iter()
        .map(|r| {
            r.report.as_ref().unwrap()["max_cross_track_m"]
                .as_f64()
                .unwrap()
        })
        .collect();
    assert!(xt.windows(2).any(|w| w[0] != w[1]), "{xt:?}");
}

fn lines(records: &[RunRecord]) -> String {
    records.iter().map(|r| r.to_line() + "\n").collect()
}

/// Shards on one thread each, written as JSON lines, read back and merged, give the lines and
/// the summary of the whole campaign on two threads, byte for byte.
#[test]
fn shards_merged_equal_one_run_bit_for_bit() {
    let dir = TempDir::new("shards");
    let campaign = Campaign::load(&campaign_file(&dir.0, "steps", 7, STEP_STUDY)).unwrap();
    let whole = campaign_run::run_range(&campaign, 0..7, 2, &|| {}).unwrap();
    let whole_summary: Summary = campaign_summary::summarize(&campaign, &whole);
    let mut shard_text = Vec::new();
    for index in [2, 0, 1] {
        let range = Shard { index, count: 3 }.range(campaign.runs);
        let records = campaign_run::run_range(&campaign, range, 1, &|| {}).unwrap();
        shard_text.push((index, lines(&records)));
    }
    let mut read = Vec::new();
    for (index, text) in &shard_text {
        read.extend(campaign_run::parse_lines(text, &format!("shard {index}")).unwrap());
    }
    let merged = campaign_summary::merge(&campaign, &read).unwrap();
    assert_eq!(merged.to_json(), whole_summary.to_json());
    shard_text.sort_by_key(|(index, _)| *index);
    let joined: String = shard_text.iter().map(|(_, t)| t.as_str()).collect();
    assert_eq!(joined, lines(&whole));
    // Not a summary of nothing: all runs are in it, with their distribution.
    assert_eq!(merged.runs, 7);
    let settle = &merged.metrics["settling_time_s"];
    assert_eq!(settle.n + settle.null, 7);
    assert!(settle.max >= settle.p50, "{settle:?}");
    assert_eq!(merged.worst.len(), 3);
}

#[test]
fn merge_refuses_missing_duplicated_and_foreign_runs() {
    let dir = TempDir::new("merge");
    let campaign = Campaign::load(&campaign_file(&dir.0, "steps", 3, STEP_STUDY)).unwrap();
    let records = campaign_run::run_range(&campaign, 0..3, 1, &|| {}).unwrap();
    let err = campaign_summary::merge(&campaign, &records[..2]).unwrap_err();
    assert!(
        err.contains("1 of the 3 runs are missing (the first: run 2)"),
        "{err}"
    );
    let mut twice = records.clone();
    twice.push(records[1].clone());
    let err = campaign_summary::merge(&campaign, &twice).unwrap_err();
    assert!(err.contains("run 1 is there twice"), "{err}");
    // The same campaign with one more run is another file: another fingerprint.
    let other = Campaign::load(&campaign_file(&dir.0, "steps", 4, STEP_STUDY)).unwrap();
    let err = campaign_summary::merge(&other, &records).unwrap_err();
    assert!(err.contains("another or an edited campaign file"), "{err}");
    let err = campaign_run::parse_lines("{\"run\": 1}\n", "f.jsonl").unwrap_err();
    assert!(err.starts_with("f.jsonl:1: not a run record"), "{err}");
}

/// The replay command of a record runs that run alone: the same report.
#[test]
fn a_run_replays_alone_with_sim_perturb_index() {
    let campaign = shipped();
    let record = campaign_run::run_one(&campaign, 3);
    assert!(record.replay.contains("--perturb") && record.replay.contains("--index 3"));
    let out = Command::new(env!("CARGO_BIN_EXE_scomber-plant"))
        .current_dir(configs().join(".."))
        .args([
            "sim",
            "--mission",
            "configs/missions/square.toml",
            "--seed",
            &record.seed.to_string(),
            "--perturb",
            "configs/campaigns/square.toml",
            "--index",
            "3",
            "--report",
            "json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    report.as_object_mut().unwrap().remove("wall_time_s");
    assert_eq!(Some(report), record.report);
    let nominal = Command::new(env!("CARGO_BIN_EXE_scomber-plant"))
        .current_dir(configs().join(".."))
        .args(["sim", "--mission", "configs/missions/square.toml", "--seed"])
        .arg(record.seed.to_string())
        .args(["--report", "json"])
        .output()
        .unwrap();
    let mut nominal: serde_json::Value = serde_json::from_slice(&nominal.stdout).unwrap();
    nominal.as_object_mut().unwrap().remove("wall_time_s");
    assert_ne!(
        Some(nominal),
        record.report,
        "the perturbation changed nothing"
    );
}

#[test]
fn bad_campaign_files_are_refused_naming_the_problem() {
    let dir = TempDir::new("bad");
    let perturb = |extra: &str| {
        format!(
            "[study]\nkind = \"step\"\nheading_deg = 90.0\nspeed_bl_s = 0.25\nrun_s = 30.0\n[[perturb]]\nfile = \"vehicle\"\ndistribution = \"uniform\"\nprovenance = \"p\"\n{extra}"
        )
    };
    for (body, expected) in [
        (
            perturb("key = \"body.no_such_key\"\nscale = [0.9, 1.1]\n"),
            "no key no_such_key in [body]",
        ),
        (
            perturb("key = \"body.forebody_radius_m\"\nscale = [0.9, 1.1]\nrange = [0.05, 0.06]\n"),
            "give exactly one of scale",
        ),
        (
            perturb("key = \"body.forebody_radius_m\"\nscale = [1.1, 0.9]\n"),
            "scale = [1.1, 0.9] is not allowed",
        ),
        (
            perturb("key = \"fin_motor.counts_per_rev\"\nscale = [0.9, 1.1]\n"),
            "is not a float",
        ),
        (
            perturb("key = \"body.tail_link_radii_m\"\nrange = [0.01, 0.02]\n"),
            "range is for scalars",
        ),
        (
            // The vehicle's own validation refuses a negative radius: found at load.
            perturb("key = \"body.forebody_radius_m\"\nrange = [-0.01, 0.06]\n"),
            "every value at its lower bound",
        ),
        (
            "[study]\nkind = \"step\"\nheading_deg = 0.0\nspeed_bl_s = 0.25\nrun_s = 30.0\n"
                .to_string(),
            "heading_deg 0 is out of range",
        ),
        (
            "[study]\nkind = \"hover\"\n".to_string(),
            "unknown variant `hover`",
        ),
    ] {
        let path = campaign_file(&dir.0, "bad", 4, &body);
        let err = Campaign::load(&path).unwrap_err().to_string();
        assert!(err.contains(expected), "{body}\n=> {err}");
    }
    let path = campaign_file(&dir.0, "zero", 0, STEP_STUDY);
    let err = Campaign::load(&path).unwrap_err().to_string();
    assert!(err.contains("runs = 0 is out of range"), "{err}");
}
