//! Closed-loop simulation in lockstep: the daemon's core against the plant, deterministic and
//! faster than real time (issue 5, items 2–3).

pub mod lockstep;
pub mod mission_run;
pub mod plot;
pub mod step_response;
pub mod trace;
