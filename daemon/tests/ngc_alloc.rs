//! `Core::step` allocates nothing in steady state (counting global allocator).

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

use scomber_daemon::ngc::sim_test::{Harness, SimPlant, SimPlantParams};
use scomber_daemon::ngc::{Command, Core, NgcConfig, Waypoint};
use scomber_daemon::vocabulary::Mode;
#[path = "support/counting_alloc.rs"]
mod counting_alloc;

#[derive(serde::Deserialize)]
struct File {
    ngc: NgcConfig,
}

#[test]
fn step_does_not_allocate() {
    let f: File = toml::from_str(include_str!("../../configs/ngc.toml")).unwrap();
    let mut h = Harness::new(
        Core::new(&f.ngc).unwrap(),
        SimPlant::new(SimPlantParams::default(), 0.0),
        0.01,
    );
    h.core
        .command(Command::UploadMission {
            waypoints: vec![
                Waypoint { x_m: 5.0, y_m: 0.0 },
                Waypoint { x_m: 5.0, y_m: 5.0 },
            ],
        })
        .unwrap();
    h.core
        .command(Command::SetSpeed { speed_bl_s: 0.5 })
        .unwrap();
    h.core.command(Command::SetMode(Mode::Mission)).unwrap();
    // Warm up (the first steps fill buffers that were allocated in Core::new).
    h.run_for(1.0, |_, _| {});
    let (engaged, allocations) = counting_alloc::count(|| {
        let mut engaged = false;
        for _ in 0..6000 {
            let out = h.step();
            engaged |= out.telemetry.fin_engaged;
        }
        engaged
    });
    assert!(engaged, "the run exercised the fin drive");
    assert_eq!(allocations, 0, "allocations during step");
}
