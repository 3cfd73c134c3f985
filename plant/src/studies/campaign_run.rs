//! Runs of a campaign: one run is the study of the campaign's file at one (seed, perturbation
//! index), recorded as one JSON line; a range of runs goes over all cores (rayon's work
//! stealing: runs differ in length), a `--shard K/N` slice over a cluster.
//!
//! A run's record depends on the campaign file and its index only, never on the thread or the
//! shard that ran it: the lines of a run in one process and in shards are the same, byte for
//! byte, and so is the summary of their merge. The wall time of a run is therefore not in
//! its record (the caller measures the campaign's).

use std::ops::Range;

use serde::{Deserialize, Serialize};

use super::campaign_spec::{Campaign, Drawn, Study};
use super::mission_run::run_mission;
use super::step_response::run_step;

/// The JSON line of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The campaign's name and its file's fingerprint.
    pub campaign: String,
    pub fingerprint: String,
    /// Run index (0-based) = perturbation index.
    pub run: u32,
    /// IMU noise seed.
    pub seed: u64,
    pub perturbation: Vec<Drawn>,
    /// The mission completed (missions), the heading settled (steps).
    pub complete: bool,
    /// The study's report (`sim --report json`, `step --report json`) without its wall time.
    pub report: Option<serde_json::Value>,
    /// Why the run could not be done (a set-up the plant or the core refused).
    pub error: Option<String>,
    /// The command that runs it alone.
    pub replay: String,
}

impl RunRecord {
    /// One line of JSON (no newline).
    pub fn to_line(&self) -> String {
        // A struct of strings, numbers, bools and JSON values: serialising cannot fail; the
        // fallback keeps the line parseable anyway.
        serde_json::to_string(self).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
    }
}

/// A deterministic slice `K/N` (0 <= K < N) of a campaign's runs: contiguous blocks, their
/// sizes differing by at most one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl Shard {
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// The run indices of this shard among `runs`.
    pub fn range(self, runs: u32) -> Range<u32> {
        let at = |k: u32| (u64::from(k) * u64::from(runs) / u64::from(self.count)) as u32;
        at(self.index)..at(self.index + 1)
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("--shard {s:?}: K/N with 0 <= K < N, e.g. 0/4");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (u32, u32) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

/// Run `index` of the campaign.
pub fn run_one(campaign: &Campaign, index: u32) -> RunRecord {
    let seed = campaign.seed(index);
    let mut record = RunRecord {
        campaign: campaign.name.clone(),
        fingerprint: campaign.fingerprint.clone(),
        run: index,
        seed,
        perturbation: Vec::new(),
        complete: false,
        report: None,
        error: None,
        replay: campaign.replay_command(index),
    };
    let (mut setup, drawn) = match campaign.setup(index) {
        Ok(x) => x,
        Err(e) => {
            record.error = Some(e.message);
            return record;
        }
    };
    record.perturbation = drawn;
    let result = match &campaign.study {
        Study::Mission { mission, .. } => run_mission(&setup, mission, seed, |_| {})
            .map(|(r, _trace)| (r.mission_complete, serde_json::to_value(r))),
        Study::Step {
            heading_deg,
            speed_bl_s,
            run_s,
        } => {
            setup.hardware.imu.seed = seed;
            run_step(&setup, *heading_deg, *speed_bl_s, *run_s)
                .map(|r| (r.settling_time_s.is_some(), serde_json::to_value(r)))
        }
    };
    match result {
        Ok((complete, Ok(mut report))) => {
            if let Some(obj) = report.as_object_mut() {
                obj.remove("wall_time_s");
            }
            record.complete = complete;
            record.report = Some(report);
        }
        Ok((_, Err(e))) => record.error = Some(format!("the report: {e}")),
        Err(e) => record.error = Some(e.to_string()),
    }
    record
}

/// Runs `indices` on `threads` worker threads (0: one per core); `done` is called after each
/// run (from the worker). The records come back in index order.
pub fn run_range(
    campaign: &Campaign,
    indices: Range<u32>,
    threads: usize,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<RunRecord>, String> {
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("cannot start the worker threads: {e}"))?;
    Ok(pool.install(|| {
        indices
            .into_par_iter()
            .map(|k| {
                let r = run_one(campaign, k);
                done();
                r
            })
            .collect()
    }))
}

/// Reads the JSON lines of `text` (`origin` names the file in errors); blank lines are skipped.
pub fn parse_lines(text: &str, origin: &str) -> Result<Vec<RunRecord>, String> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l)
                .map_err(|e| format!("{origin}:{}: not a run record: {e}", i + 1))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_cover_the_runs_once_in_order() {
        for runs in [1u32, 7, 200] {
            for count in [1u32, 2, 3, 8] {
                let mut all = Vec::new();
                for index in 0..count {
                    let r = Shard { index, count }.range(runs);
                    assert!(r.len() as u32 <= runs.div_ceil(count));
                    all.extend(r);
                }
                assert_eq!(
                    all,
                    (0..runs).collect::<Vec<_>>(),
                    "{runs} runs, {count} shards"
                );
            }
        }
    }

    #[test]
    fn shard_arguments_are_checked() {
        assert_eq!("2/5".parse(), Ok(Shard { index: 2, count: 5 }));
        for bad in ["5/5", "1/0", "x/2", "3", "-1/2", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }
}
