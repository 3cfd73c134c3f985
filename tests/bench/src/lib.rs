//! `scomber-bench`: the real-time evidence, each figure measured side by side with a
//! baseline in the same run and printed as one table (see `tests/bench/README.md`). Process
//! guards, temp dirs and the counting allocator are the test rig's (`scomber-rig`).
//!
//! Scenarios, one file each: [`loop_timing`] (scomberd's 100 Hz loop vs a plain
//! `clock_nanosleep` thread, idle and loaded), [`alloc_check`] (the shell's tick allocates
//! nothing), [`bus_latency`] (iceoryx2 vs UDP loopback to monitor processes), [`sensor_actuator`]
//! (IMU publication, or an operator command, to the motor frame's last byte on the pseudo-serial
//! line), [`plant_speed`]
//! (real-time factor of the vehicle model, Table 3 sweep wall time), [`footprint`] (CPU share
//! and resident memory), [`zenoh_path`] (the Zenoh gateway: state age at shore, the daemon's
//! loop with and without it, its CPU and memory). Nothing here is a model: this is measurement plumbing (an imperative
//! shell); the pure parts (percentiles, table, `/proc` parsing) are unit-tested.

pub mod alloc_check;
pub mod bus_latency;
pub mod daemon;
pub mod footprint;
pub mod imu_wake;
pub mod loop_timing;
pub mod machine;
pub mod monitor_child;
pub mod plant_speed;
pub mod sensor_actuator;
pub mod stats;
pub mod table;
pub mod weave;
pub mod zenoh_path;

/// How big a run is: `full` is the documented run, `quick` a smoke run with tiny sample counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sizes {
    /// Length of each loop-timing phase, s (>= 10.24 s so the daemon's 1024-tick window holds
    /// only that phase's ticks).
    pub loop_phase_s: f64,
    /// Messages per bus-latency scenario.
    pub bus_messages: usize,
    /// Heading setpoint steps in the sensor-to-actuator scenario's command phase.
    pub flips: usize,
    /// Length of its pipeline phase, s.
    pub pipeline_s: f64,
    /// Simulated seconds of the plant-speed run.
    pub plant_sim_s: f64,
    /// Run the whole Table 3 sweep (else only its first motor frequency column).
    pub full_sweep: bool,
    /// Control ticks driven in the allocation check (after warm-up).
    pub alloc_ticks: usize,
}

impl Sizes {
    pub const FULL: Sizes = Sizes {
        loop_phase_s: 10.5,
        bus_messages: 2000,
        flips: 20,
        pipeline_s: 20.0,
        plant_sim_s: 20.0,
        full_sweep: true,
        alloc_ticks: 5000,
    };
    pub const QUICK: Sizes = Sizes {
        loop_phase_s: 1.0,
        bus_messages: 50,
        flips: 2,
        pipeline_s: 1.0,
        plant_sim_s: 0.5,
        full_sweep: false,
        alloc_ticks: 200,
    };
}
