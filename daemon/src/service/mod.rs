//! The imperative shell of scomberd: clocks, the real-time control thread, encoder files, the
//! serial link, the bus, systemd and signals. Everything here is thin; decisions are made in
//! [`crate::ngc`].

pub mod bus_world;
pub mod command_log;
pub mod config;
pub mod control_thread;
pub mod encoder_file;
pub mod logging;
pub mod loop_stats;
pub mod notify;
pub mod realtime;
pub mod rt_alloc;
pub mod run;
pub mod sensor_process;
pub mod state;
pub mod wake;
pub mod world;
