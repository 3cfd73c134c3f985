//! `Core::step` allocates nothing in steady state (counting global allocator).

use scomber_daemon::ngc::sim_test::{Harness, SimPlant, SimPlantParams};
use scomber_daemon::ngc::{Command, Core, NgcConfig, Waypoint};
use scomber_daemon::vocabulary::Mode;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static COUNT: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    // Armed on the test's own thread only: the test harness's other threads may allocate.
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

fn armed() -> bool {
    ARMED.try_with(Cell::get).unwrap_or(false)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if armed() {
            COUNT.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if armed() {
            COUNT.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
    ARMED.with(|a| a.set(true));
    let mut engaged = false;
    for _ in 0..6000 {
        let out = h.step();
        engaged |= out.telemetry.fin_engaged;
    }
    ARMED.with(|a| a.set(false));
    assert!(engaged, "the run exercised the fin drive");
    assert_eq!(COUNT.load(Ordering::SeqCst), 0, "allocations during step");
}
