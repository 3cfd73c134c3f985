//! The shore's view of a fleet: the newest state heard from each vehicle and when.
//!
//! Plain state fed with `(key, state JSON, receive time)`; [`Fleet::rows`] is what
//! `scomber-shore fleet` prints. The age is shore-side (receive time), so it needs no clock
//! agreement with the vehicles.

use std::collections::BTreeMap;

use serde_json::Value;

use crate::keys;

/// One vehicle as the fleet view shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetRow {
    pub vehicle_id: String,
    /// Since its newest state reached shore, s.
    pub age_s: f64,
    pub mode: String,
    pub faults: Vec<String>,
    /// Battery voltage, V (`None` when the vehicle does not know it).
    pub battery_v: Option<f64>,
}

/// The newest state of every vehicle heard.
#[derive(Debug, Clone, Default)]
pub struct Fleet {
    newest: BTreeMap<String, (u64, Value)>,
}

impl Fleet {
    /// Takes a state received on `key` at `received_ns` (shore monotonic); keys that are not
    /// a vehicle's state are ignored (returns `false`).
    pub fn observe(&mut self, key: &str, state: Value, received_ns: u64) -> bool {
        let Some(id) = keys::vehicle_of(key).filter(|_| key.ends_with("/state")) else {
            return false;
        };
        self.newest.insert(id.to_string(), (received_ns, state));
        true
    }

    /// The newest state of `vehicle_id`, if heard.
    pub fn state(&self, vehicle_id: &str) -> Option<&Value> {
        self.newest.get(vehicle_id).map(|(_, s)| s)
    }

    /// One row per vehicle, by id, ages at `now_ns`.
    pub fn rows(&self, now_ns: u64) -> Vec<FleetRow> {
        self.newest
            .iter()
            .map(|(id, (at, s))| FleetRow {
                vehicle_id: id.clone(),
                age_s: now_ns.saturating_sub(*at) as f64 * 1e-9,
                mode: s["mode"].as_str().unwrap_or("unknown").to_string(),
                faults: s["faults"]
                    .as_array()
                    .map(|a| {
                        a.iter()
                            .filter_map(|f| f.as_str().map(String::from))
                            .collect()
                    })
                    .unwrap_or_default(),
                battery_v: s["battery_v"].as_f64(),
            })
            .collect()
    }
}

impl FleetRow {
    /// `fish-1  age 0.2 s  mode heading-hold  battery 15.8 V  faults none`.
    pub fn text(&self) -> String {
        let battery = self
            .battery_v
            .map_or_else(|| "?".to_string(), |v| format!("{v:.1} V"));
        let faults = if self.faults.is_empty() {
            "none".to_string()
        } else {
            self.faults.join(",")
        };
        format!(
            "{:<16} age {:>5.1} s  mode {:<12} battery {:>7}  faults {faults}",
            self.vehicle_id, self.age_s, self.mode, battery
        )
    }

    pub fn json(&self) -> Value {
        serde_json::json!({
            "vehicle_id": self.vehicle_id,
            "age_s": self.age_s,
            "mode": self.mode,
            "faults": self.faults,
            "battery_v": self.battery_v,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn each_vehicle_shows_its_newest_state_and_its_age() {
        let mut f = Fleet::default();
        assert!(f.observe("scomber/b/state", json!({"mode": "idle"}), 0));
        assert!(f.observe(
            "scomber/a/state",
            json!({"mode": "mission", "faults": ["battery-low"], "battery_v": 13.2}),
            1_000_000_000
        ));
        assert!(f.observe(
            "scomber/b/state",
            json!({"mode": "heading-hold"}),
            2_000_000_000
        ));
        assert!(!f.observe("scomber/a/events", json!({"kind": "mode-changed"}), 0));
        assert!(!f.observe("elsewhere/x", json!({}), 0));
        let rows = f.rows(2_500_000_000);
        assert_eq!(rows.len(), 2);
        assert_eq!(
            rows[0],
            FleetRow {
                vehicle_id: "a".into(),
                age_s: 1.5,
                mode: "mission".into(),
                faults: vec!["battery-low".into()],
                battery_v: Some(13.2),
            }
        );
        assert_eq!(
            (rows[1].mode.as_str(), rows[1].battery_v),
            ("heading-hold", None)
        );
        assert!(
            rows[1].text().contains("battery       ?"),
            "{}",
            rows[1].text()
        );
        assert!((rows[1].age_s - 0.5).abs() < 1e-12);
        assert_eq!(f.state("a").unwrap()["mode"], "mission");
    }
}
