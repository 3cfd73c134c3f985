//! The summary of a campaign's runs: completion rate, the distribution (p50, p95, max) of every
//! numeric field of the reports, how often each boolean field is true and each listed name
//! (a fault) occurs, and the worst runs with the command that replays each.
//!
//! The reports are read generically, as JSON objects: a field a study adds to its report is
//! summarised without a change here. The summary is a function of the records in run order:
//! one process and a merge of shards give the same, bit for bit.

use std::collections::BTreeMap;

use serde::Serialize;

use super::campaign_run::RunRecord;
use super::campaign_spec::Campaign;

/// Report fields that are inputs, not outcomes (the noise seed; a step's heading, speed and run
/// length).
const NOT_METRICS: &[&str] = &["seed", "heading_deg", "speed_bl_s", "run_s"];

/// p50 / p95 / max of one numeric report field.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricStats {
    /// Runs with a number in this field.
    pub n: usize,
    /// Runs whose report has it null (e.g. a step that never settled).
    pub null: usize,
    pub p50: Option<f64>,
    pub p95: Option<f64>,
    pub max: Option<f64>,
    /// The run with the largest value (the lowest index on a tie).
    pub max_run: Option<u32>,
}

/// One of the worst runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorstRun {
    pub run: u32,
    pub seed: u64,
    pub why: String,
    pub replay: String,
}

/// The summary of a campaign (or of a shard of it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub campaign: String,
    pub fingerprint: String,
    /// Runs summarised, and runs in the campaign.
    pub runs: usize,
    pub runs_in_campaign: u32,
    pub completed: usize,
    pub completion_rate: f64,
    /// Runs that could not be set up or run (counted as not completed).
    pub errors: usize,
    pub metrics: BTreeMap<String, MetricStats>,
    /// Fraction of the runs whose report has this boolean field true.
    pub flags: BTreeMap<String, f64>,
    /// For each list-of-names field (faults): in how many runs each name occurs.
    pub lists: BTreeMap<String, BTreeMap<String, usize>>,
    pub worst_by: String,
    pub worst: Vec<WorstRun>,
}

impl Summary {
    /// Pretty JSON with a final newline.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("\"{e}\""));
        s.push('\n');
        s
    }
}

/// Nearest-rank percentile `p` (0 < p <= 100) of ascending `sorted` (not empty).
fn percentile(sorted: &[f64], p: f64) -> f64 {
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// Summarises `records` (any order: they are taken in run order) of `campaign`.
pub fn summarize(campaign: &Campaign, records: &[RunRecord]) -> Summary {
    let mut records: Vec<&RunRecord> = records.iter().collect();
    records.sort_by_key(|r| r.run);
    let mut numbers: BTreeMap<String, Vec<(f64, u32)>> = BTreeMap::new();
    let mut nulls: BTreeMap<String, usize> = BTreeMap::new();
    let mut trues: BTreeMap<String, usize> = BTreeMap::new();
    let mut lists: BTreeMap<String, BTreeMap<String, usize>> = BTreeMap::new();
    for r in &records {
        let Some(obj) = r.report.as_ref().and_then(|v| v.as_object()) else {
            continue;
        };
        for (key, value) in obj {
            if NOT_METRICS.contains(&key.as_str()) {
                continue;
            }
            match value {
                serde_json::Value::Number(x) => {
                    if let Some(x) = x.as_f64() {
                        numbers.entry(key.clone()).or_default().push((x, r.run));
                    }
                }
                serde_json::Value::Null => *nulls.entry(key.clone()).or_default() += 1,
                serde_json::Value::Bool(b) => {
                    *trues.entry(key.clone()).or_default() += usize::from(*b);
                }
                serde_json::Value::Array(items) => {
                    let names = lists.entry(key.clone()).or_default();
                    let mut seen: Vec<&str> = items.iter().filter_map(|v| v.as_str()).collect();
                    seen.sort_unstable();
                    seen.dedup();
                    for name in seen {
                        *names.entry(name.to_string()).or_default() += 1;
                    }
                }
                _ => {}
            }
        }
    }
    let mut metrics = BTreeMap::new();
    for key in numbers.keys().chain(nulls.keys()) {
        if metrics.contains_key(key) {
            continue;
        }
        let values = numbers.get(key).map_or(&[][..], |v| v.as_slice());
        let mut sorted: Vec<f64> = values.iter().map(|(x, _)| *x).collect();
        sorted.sort_by(f64::total_cmp);
        let max_run = values
            .iter()
            .fold(None::<(f64, u32)>, |best, &(x, run)| match best {
                Some((b, _)) if b >= x => best,
                _ => Some((x, run)),
            })
            .map(|(_, run)| run);
        metrics.insert(
            key.clone(),
            MetricStats {
                n: sorted.len(),
                null: nulls.get(key).copied().unwrap_or(0),
                p50: (!sorted.is_empty()).then(|| percentile(&sorted, 50.0)),
                p95: (!sorted.is_empty()).then(|| percentile(&sorted, 95.0)),
                max: sorted.last().copied(),
                max_run,
            },
        );
    }
    let n = records.len();
    let completed = records.iter().filter(|r| r.complete).count();
    let with_report = records.iter().filter(|r| r.report.is_some()).count().max(1);
    let flags = trues
        .into_iter()
        .map(|(k, t)| (k, t as f64 / with_report as f64))
        .collect();
    Summary {
        campaign: campaign.name.clone(),
        fingerprint: campaign.fingerprint.clone(),
        runs: n,
        runs_in_campaign: campaign.runs,
        completed,
        completion_rate: if n == 0 {
            0.0
        } else {
            completed as f64 / n as f64
        },
        errors: records.iter().filter(|r| r.error.is_some()).count(),
        metrics,
        flags,
        lists,
        worst_by: campaign.summary.worst_by.clone(),
        worst: worst_runs(
            &records,
            &campaign.summary.worst_by,
            campaign.summary.worst_count,
        ),
    }
}

/// The incomplete runs first (in run order), then the completed ones with the largest
/// `worst_by`, up to `count`.
fn worst_runs(records: &[&RunRecord], worst_by: &str, count: usize) -> Vec<WorstRun> {
    let entry = |r: &RunRecord, why: String| WorstRun {
        run: r.run,
        seed: r.seed,
        why,
        replay: r.replay.clone(),
    };
    let mut out: Vec<WorstRun> = records
        .iter()
        .filter(|r| !r.complete)
        .map(|r| {
            let why = match &r.error {
                Some(e) => format!("error: {e}"),
                None => "not complete".to_string(),
            };
            entry(r, why)
        })
        .collect();
    let mut ranked: Vec<(f64, &RunRecord)> = records
        .iter()
        .filter(|r| r.complete)
        .filter_map(|r| {
            let x = r.report.as_ref()?.get(worst_by)?.as_f64()?;
            Some((x, *r))
        })
        .collect();
    // Largest first; a tie keeps run order (the sort is stable).
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
    out.extend(
        ranked
            .into_iter()
            .map(|(x, r)| entry(r, format!("{worst_by} = {x}"))),
    );
    out.truncate(count);
    out
}

/// The summary of shard outputs: every record must be of this campaign (same fingerprint),
/// no run twice, and every run of the campaign there.
pub fn merge(campaign: &Campaign, records: &[RunRecord]) -> Result<Summary, String> {
    if let Some(r) = records
        .iter()
        .find(|r| r.fingerprint != campaign.fingerprint)
    {
        return Err(format!(
            "run {} is of campaign {:?} with fingerprint {}, not of {} ({}): another or an edited campaign file",
            r.run,
            r.campaign,
            r.fingerprint,
            campaign.path.display(),
            campaign.fingerprint
        ));
    }
    let mut seen = vec![false; campaign.runs as usize];
    for r in records {
        match seen.get_mut(r.run as usize) {
            None => {
                return Err(format!(
                    "run {} is beyond the campaign's {} runs",
                    r.run, campaign.runs
                ));
            }
            Some(true) => return Err(format!("run {} is there twice", r.run)),
            Some(s) => *s = true,
        }
    }
    let missing: Vec<usize> = seen
        .iter()
        .enumerate()
        .filter(|(_, s)| !**s)
        .map(|(i, _)| i)
        .collect();
    if let Some(first) = missing.first() {
        return Err(format!(
            "{} of the {} runs are missing (the first: run {first}): a shard did not finish?",
            missing.len(),
            campaign.runs
        ));
    }
    Ok(summarize(campaign, records))
}

/// The summary as text for a terminal.
pub fn render(s: &Summary) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "campaign {}: {} of {} runs, completed {} ({:.1} %), errors {}",
        s.campaign,
        s.runs,
        s.runs_in_campaign,
        s.completed,
        100.0 * s.completion_rate,
        s.errors
    );
    let width = s.metrics.keys().map(|k| k.len()).max().unwrap_or(6).max(6);
    let num = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.4}"));
    let _ = writeln!(
        out,
        "  {:width$}  {:>11} {:>11} {:>11}  {:>7}",
        "metric", "p50", "p95", "max", "max run"
    );
    for (k, m) in &s.metrics {
        let _ = writeln!(
            out,
            "  {k:width$}  {:>11} {:>11} {:>11}  {:>7}{}",
            num(m.p50),
            num(m.p95),
            num(m.max),
            m.max_run.map_or("-".to_string(), |r| r.to_string()),
            if m.null > 0 {
                format!("  ({} null)", m.null)
            } else {
                String::new()
            }
        );
    }
    for (k, f) in &s.flags {
        let _ = writeln!(out, "  {k}: true in {:.1} % of the runs", 100.0 * f);
    }
    for (k, names) in &s.lists {
        let listed: Vec<String> = names.iter().map(|(n, c)| format!("{n} in {c}")).collect();
        let _ = writeln!(
            out,
            "  {k}: {}",
            if listed.is_empty() {
                "none".to_string()
            } else {
                listed.join(", ")
            }
        );
    }
    if !s.metrics.contains_key(&s.worst_by) {
        let _ = writeln!(
            out,
            "  (worst_by = {:?} is not a numeric field of these reports)",
            s.worst_by
        );
    }
    let _ = writeln!(
        out,
        "  worst runs (incomplete first, then by {}):",
        s.worst_by
    );
    for w in &s.worst {
        let _ = writeln!(out, "    run {} (seed {}): {}", w.run, w.seed, w.why);
        let _ = writeln!(out, "      {}", w.replay);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(percentile(&v, 50.0), 10.0);
        assert_eq!(percentile(&v, 95.0), 19.0);
        assert_eq!(percentile(&v, 100.0), 20.0);
        assert_eq!(percentile(&[3.0], 95.0), 3.0);
        let v: Vec<f64> = (1..=200).map(f64::from).collect();
        assert_eq!(percentile(&v, 95.0), 190.0);
    }
}
