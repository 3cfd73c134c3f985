//! The README's configuration reference and the shipped configuration files list the same keys.

mod common;

use std::collections::BTreeSet;

/// Keys the schema accepts that the shipped files leave at their default.
const OPTIONAL: &[&str] = &["plant.truth_rate_hz", "link.packet_ramp"];

fn leaf_keys(table: &toml::Table, prefix: &str, out: &mut BTreeSet<String>) {
    for (key, value) in table {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            toml::Value::Table(t) => leaf_keys(t, &path, out),
            _ if path == "include" => {}
            _ => {
                out.insert(path);
            }
        }
    }
}

fn readme_keys() -> BTreeSet<String> {
    let readme = std::fs::read_to_string(common::repo().join("README.md")).unwrap();
    let start = readme
        .find("<!-- config-reference:start -->")
        .expect("reference start marker");
    let end = readme
        .find("<!-- config-reference:end -->")
        .expect("reference end marker");
    readme[start..end]
        .lines()
        .filter_map(|line| line.strip_prefix("| `"))
        .filter_map(|rest| rest.split('`').next())
        .map(str::to_string)
        .collect()
}

#[test]
fn readme_reference_matches_the_shipped_configs() {
    let mut shipped = BTreeSet::new();
    for file in ["ngc.toml", "sim.toml", "onboard.toml"] {
        let text = std::fs::read_to_string(common::repo().join("configs").join(file)).unwrap();
        leaf_keys(&toml::from_str(&text).unwrap(), "", &mut shipped);
    }
    let documented = readme_keys();
    let undocumented: Vec<_> = shipped.difference(&documented).collect();
    assert!(
        undocumented.is_empty(),
        "keys in configs/ missing from the README reference: {undocumented:?}"
    );
    let unknown: Vec<_> = documented
        .iter()
        .filter(|k| !shipped.contains(*k) && !OPTIONAL.contains(&k.as_str()))
        .collect();
    assert!(
        unknown.is_empty(),
        "README documents keys no config has: {unknown:?}"
    );
}

#[test]
fn optional_keys_are_accepted_by_the_schema() {
    let dir = std::env::temp_dir().join(format!("scomber-optional-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("sim.toml");
    let sim = common::repo().join("configs/sim.toml");
    std::fs::write(
        &path,
        format!(
            "include = [{:?}]\n[plant]\ntruth_rate_hz = 50.0\n",
            sim.display().to_string()
        ),
    )
    .unwrap();
    let cfg = scomber_plant::sim_config::SimConfig::load(&path);
    std::fs::remove_dir_all(&dir).unwrap();
    let cfg = cfg.unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(cfg.plant.truth_rate_hz, 50.0);
}
