//! What the control loop reads and writes: its world. [`ControlLoop`] is generic over it, the
//! way copper-rs runs one task graph against hardware or a simulator with only its sources and
//! sinks swapped: scomberd plugs in the bus, the counter files and the serial link's thread
//! ([`crate::service::bus_world::BusWorld`]); the plant's lockstep plugs in simulated time,
//! the emulated hardware and the real [`crate::sabertooth::link::LinkCore`] on an in-memory
//! wire. Time is not part of the world: the loop is handed `now` by whoever drives it
//! (`CLOCK_MONOTONIC` in [`crate::service::control_thread::run`], simulated time in the lockstep).
//!
//! Every method runs on the control thread once per tick (or less): none may block or allocate
//! in steady state.
//!
//! [`ControlLoop`]: crate::service::control_thread::ControlLoop

use crate::bus::messages::{CommandReply, CommandRequest, Event, VehicleState};
use crate::ngc::{EncoderReading, ImuMeasurement, PositionFixMeasurement};
use crate::sabertooth::link::MotorDuties;
use crate::service::state::LinkSnapshot;

/// The control loop's sources (IMU, position fixes, encoders, operator commands, link state) and sinks (motor
/// duties, vehicle state, events).
pub trait ControlWorld {
    /// The newest IMU sample received since the last call, if any (the core ignores a repeated
    /// stamp and raises IMU stale after its timeout).
    fn latest_imu(&mut self) -> Option<ImuMeasurement>;
    /// The IMU feed as the shell sees it: publishers attached and samples received since start
    /// (`None` where there is no bus, e.g. a harness with one simulated IMU).
    fn imu_feed(&self) -> Option<(usize, u64)> {
        None
    }
    /// The newest position fix received since the last call, if any (from any source; the
    /// core checks its stamp, values and σ).
    fn latest_position_fix(&mut self) -> Option<PositionFixMeasurement>;
    /// The fin and tail encoder counters, read now.
    fn read_encoders(&mut self) -> (EncoderReading, EncoderReading);
    /// The serial link's state and read-backs.
    fn link(&self) -> LinkSnapshot;
    /// Answers every pending operator request with `serve` (request -> reply, as the bus's
    /// request-response service does).
    fn serve_commands(&mut self, serve: &mut dyn FnMut(&CommandRequest) -> CommandReply);
    /// Hands motor duties to the serial link (latest wins).
    fn set_duties(&mut self, duties: MotorDuties);
    /// Publishes a vehicle state.
    fn publish_state(&mut self, state: &VehicleState);
    /// Publishes an event.
    fn publish_event(&mut self, event: &Event);
    /// Publishes everything queued (the way out).
    fn flush(&mut self) {}
}
