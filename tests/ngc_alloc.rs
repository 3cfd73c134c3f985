//! `Core::step` allocates nothing in steady state (the rig's counting global allocator): a
//! copy of the lockstep's core, stepped on the very measurements the lockstep's loop was handed
//! on a mission (position fixes included), after a warm-up.

// Integration tests may unwrap; clippy sees a test only under cfg(test).
#![cfg(test)]

mod common;

use scomber_daemon::ngc::{Command, Waypoint};
use scomber_daemon::vocabulary::Mode;
use scomber_plant::lockstep::{Lockstep, Sensed};
use scomber_rig::alloc::{CountingAlloc, count};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

#[test]
fn step_does_not_allocate() {
    assert!(
        scomber_rig::alloc::installed(),
        "the counting allocator counts"
    );
    let mut setup = common::setup();
    // Position fixes every second: their update runs in the counted steps too.
    setup.hardware.position_fix.enabled = true;
    setup.hardware.position_fix.period_s = 1.0;
    let mut sim = Lockstep::new(&setup).unwrap();
    sim.step();
    sim.command(Command::UploadMission {
        waypoints: vec![
            Waypoint { x_m: 5.0, y_m: 0.0 },
            Waypoint { x_m: 5.0, y_m: 5.0 },
        ],
    })
    .unwrap();
    sim.command(Command::SetSpeed { speed_bl_s: 0.5 }).unwrap();
    sim.command(Command::SetMode(Mode::Mission)).unwrap();
    // Warm up (the first steps fill buffers that were allocated in Core::new).
    for _ in 0..100 {
        sim.step();
    }
    let mut core = sim.core().clone();
    let dt = sim.control_dt_s();
    let mut engaged = false;
    let mut fixes = 0;
    let mut allocations = 0;
    for _ in 0..6000 {
        let now_s = sim.time_s();
        let mut sensed: Option<Sensed> = None;
        sim.step_with(|s| sensed = Some(*s));
        let input = common::core_input(&setup, &sensed.unwrap(), now_s);
        let (out, n) = count(|| core.step(&input, dt));
        allocations += n;
        engaged |= out.telemetry.fin_engaged;
        fixes = out.telemetry.position_fixes_accepted;
    }
    assert!(engaged, "the run exercised the fin drive");
    assert!(fixes >= 50, "the run fused position fixes: {fixes}");
    assert_eq!(allocations, 0, "allocations during step");
}
