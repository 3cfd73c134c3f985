//! Zenoh key expressions of one vehicle: `scomber/<vehicle-id>/state`, `.../events` and
//! `.../command`.

/// First chunk of every Scomber key expression.
pub const ROOT: &str = "scomber";

/// Longest vehicle id, bytes.
pub const MAX_VEHICLE_ID_LEN: usize = 64;

/// Why a vehicle id cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("vehicle id {id:?} is not allowed: 1..=64 characters of A-Z a-z 0-9 _ - (one key chunk)")]
pub struct BadVehicleId {
    pub id: String,
}

/// The key expressions of one vehicle.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VehicleKeys {
    pub vehicle_id: String,
    /// States, JSON: `scomber/<id>/state`.
    pub state: String,
    /// Events, JSON: `scomber/<id>/events`.
    pub events: String,
    /// Commands (the gateway's queryable), JSON: `scomber/<id>/command`.
    pub command: String,
}

impl VehicleKeys {
    /// Keys of vehicle `id`: one key chunk, no wildcards or separators (`*`, `$`, `/`, `?`, `#`
    /// would change what a key expression matches).
    pub fn new(id: &str) -> Result<Self, BadVehicleId> {
        let ok = !id.is_empty()
            && id.len() <= MAX_VEHICLE_ID_LEN
            && id
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if !ok {
            return Err(BadVehicleId { id: id.to_string() });
        }
        Ok(VehicleKeys {
            vehicle_id: id.to_string(),
            state: format!("{ROOT}/{id}/state"),
            events: format!("{ROOT}/{id}/events"),
            command: format!("{ROOT}/{id}/command"),
        })
    }
}

/// Every vehicle's states (what a fleet view subscribes to).
pub const ALL_STATES: &str = "scomber/*/state";
/// Every vehicle's events.
pub const ALL_EVENTS: &str = "scomber/*/events";

/// The vehicle id in a key `scomber/<id>/state` or `scomber/<id>/events`.
pub fn vehicle_of(key: &str) -> Option<&str> {
    let mut parts = key.split('/');
    match (parts.next(), parts.next(), parts.next(), parts.next()) {
        (Some(ROOT), Some(id), Some("state" | "events"), None) => Some(id),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_one_chunk_per_vehicle() {
        let k = VehicleKeys::new("fish-2").unwrap();
        assert_eq!(k.state, "scomber/fish-2/state");
        assert_eq!(k.events, "scomber/fish-2/events");
        assert_eq!(k.command, "scomber/fish-2/command");
        assert_eq!(vehicle_of(&k.command), None, "not a state or events key");
        assert_eq!(vehicle_of(&k.state), Some("fish-2"));
        assert_eq!(vehicle_of(&k.events), Some("fish-2"));
        assert_eq!(vehicle_of("scomber/a/b/state"), None);
        assert_eq!(vehicle_of("other/a/state"), None);
    }

    #[test]
    fn ids_that_would_change_what_a_key_matches_are_refused() {
        for bad in [
            "",
            "*",
            "**",
            "a/b",
            "a$b",
            "a?b",
            "a#b",
            "a b",
            &"x".repeat(65),
        ] {
            assert_eq!(
                VehicleKeys::new(bad),
                Err(BadVehicleId {
                    id: bad.to_string()
                }),
                "{bad:?}"
            );
        }
    }
}
