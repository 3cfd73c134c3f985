//! scomberd's world: IMU samples, position fixes and operator commands from the iceoryx2 bus, encoder counts
//! from the counter files, duties to the serial link's thread and its status back, states and
//! events published on the bus.
//!
//! All bus ports live on the control thread (iceoryx2 ports are not `Send`), the state and
//! event publishers included: iceoryx2 0.10 allocates one small shared state for every sample
//! it publishes (`tests/bus_alloc.rs`), which scomberd's allocator serves from the control
//! thread's pool ([`crate::service::rt_alloc`]). So a steady-state tick makes no
//! system-allocator call: the link status is copied field by field, the encoder reader reuses
//! its buffer, the duty hand-over is a mutex slot plus a bounded channel.
//! Reclaiming the ports of dead monitors (which allocates a lot) is the shell's housekeeping
//! task, not this thread's.
//!
//! With `loop.wake = "imu_event"` the control thread also waits here for the IMU publisher's
//! wake-up ([`BusWorld::wait_imu`], a `ppoll` that allocates nothing) and looks whether a new
//! sample is held ([`BusWorld::poll_imu_stamp`]) before it ticks.

use std::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::FileDescriptorBased;
use iceoryx2::service::Service;
use tokio::sync::watch;

use crate::bus::daemon_side::{DaemonInputs, DaemonOutputs};
use crate::bus::error::BusError;
use crate::bus::messages::{CommandReply, CommandRequest, Event, VehicleState};
use crate::ngc::{EncoderReading, ImuMeasurement, PositionFixMeasurement};
use crate::sabertooth::Channel;
use crate::sabertooth::link::{DutySender, LinkStatus, MotorDuties};
use crate::service::config::DaemonConfig;
use crate::service::encoder_file::EncoderFile;
use crate::service::state::LinkSnapshot;
use crate::service::world::ControlWorld;

/// The vehicle's (or `scomber-plant hil`'s) hardware as scomberd reaches it.
pub struct BusWorld<S: Service> {
    bus: DaemonInputs<S>,
    outputs: DaemonOutputs<S>,
    publish_failures: u64,
    duties: DutySender,
    link_status: watch::Receiver<LinkStatus>,
    fin_encoder: EncoderFile,
    tail_encoder: EncoderFile,
    fin_read_ok: bool,
    tail_read_ok: bool,
    imu_wait_ok: bool,
    fin_channel: Channel,
    tail_channel: Channel,
}

impl<S: Service + 'static> BusWorld<S> {
    /// Cleans up shared memory of dead processes, opens the daemon's bus inputs on this thread
    /// and its outputs, on this thread.
    pub fn open(
        cfg: &DaemonConfig,
        duties: DutySender,
        link_status: watch::Receiver<LinkStatus>,
    ) -> Result<BusWorld<S>, BusError> {
        match crate::bus::node::cleanup_stale_resources::<S>() {
            Ok(report) if report.cleaned > 0 || report.failed > 0 => {
                tracing::info!(?report, "cleaned shared memory left by dead processes")
            }
            Ok(_) => {}
            Err(e) => tracing::warn!("stale shared-memory cleanup failed: {e}"),
        }
        let bus = DaemonInputs::<S>::open(&cfg.bus.prefix, &cfg.bus.node_name)?;
        let outputs = DaemonOutputs::<S>::open(&cfg.bus.prefix, &cfg.bus.node_name)?;
        Ok(BusWorld {
            bus,
            outputs,
            publish_failures: 0,
            duties,
            link_status,
            fin_encoder: EncoderFile::new(&cfg.encoder_files.fin_count_path),
            tail_encoder: EncoderFile::new(&cfg.encoder_files.tail_count_path),
            fin_read_ok: true,
            tail_read_ok: true,
            imu_wait_ok: true,
            fin_channel: cfg.motors.fin_channel,
            tail_channel: cfg.motors.tail_channel,
        })
    }
}

impl<S: Service> BusWorld<S> {
    /// Attaches the IMU wake-up listener (`loop.wake = "imu_event"`).
    pub fn attach_imu_listener(&mut self) -> Result<(), BusError>
    where
        Listener<S>: FileDescriptorBased,
    {
        self.bus.attach_imu_listener()
    }

    /// Waits at most `timeout` for an IMU wake-up (see [`DaemonInputs::wait_imu`]). A failed
    /// wait is logged and counts as a timeout: the loop then ticks on its deadline.
    pub fn wait_imu(&mut self, timeout: Duration) {
        if let Err(e) = self.bus.wait_imu(timeout) {
            if self.imu_wait_ok {
                tracing::warn!("IMU wake-up wait failed (ticking on the deadline): {e}");
            }
            self.imu_wait_ok = false;
            std::thread::sleep(timeout);
        } else {
            self.imu_wait_ok = true;
        }
    }

    /// The publication stamp (ns) of the newest IMU sample received since the last tick, if any.
    pub fn poll_imu_stamp(&mut self) -> Option<u64> {
        match self.bus.poll_imu() {
            Ok(sample) => sample.map(|s| s.stamp_ns),
            Err(e) => {
                // The tick's own receive reports it again; the deadline keeps the loop going.
                tracing::debug!("IMU poll failed: {e}");
                None
            }
        }
    }
}

impl<S: Service> ControlWorld for BusWorld<S> {
    fn imu_feed(&self) -> Option<(usize, u64)> {
        Some((self.bus.imu_publishers(), self.bus.stats().imu_received))
    }

    fn latest_imu(&mut self) -> Option<ImuMeasurement> {
        match self.bus.latest_imu() {
            Ok(sample) => sample.map(|s| ImuMeasurement {
                stamp_s: s.stamp_ns as f64 * 1e-9,
                heading_rad: s.heading_rad,
                yaw_rate_rad_s: s.yaw_rate_rad_s,
                valid: s.is_usable(),
                sequence: s.sequence,
            }),
            // The core sees no new sample and raises IMU stale after its timeout.
            Err(e) => {
                tracing::warn!("IMU receive failed: {e}");
                None
            }
        }
    }

    fn latest_position_fix(&mut self) -> Option<PositionFixMeasurement> {
        let mut newest = None;
        match self.bus.drain_position_fixes(|f| newest = Some(f)) {
            Ok(_) => newest.map(|f| PositionFixMeasurement {
                stamp_s: f.stamp_ns as f64 * 1e-9,
                x_m: f.x_m,
                y_m: f.y_m,
                sigma_m: f.sigma_m,
                valid: f.is_usable(),
            }),
            Err(e) => {
                tracing::warn!("position-fix receive failed: {e}");
                None
            }
        }
    }

    fn read_encoders(&mut self) -> (EncoderReading, EncoderReading) {
        (
            read_encoder(&mut self.fin_encoder, &mut self.fin_read_ok),
            read_encoder(&mut self.tail_encoder, &mut self.tail_read_ok),
        )
    }

    fn link(&self) -> LinkSnapshot {
        let status = self.link_status.borrow();
        LinkSnapshot::from_status(&status, self.fin_channel, self.tail_channel)
    }

    fn serve_commands(&mut self, serve: &mut dyn FnMut(&CommandRequest) -> CommandReply) {
        if let Err(e) = self.bus.serve_commands(serve) {
            tracing::warn!("command service failed: {e}");
        }
    }

    fn set_duties(&mut self, duties: MotorDuties) {
        self.duties.set_duties(duties);
    }

    fn publish_state(&mut self, state: &VehicleState) {
        let result = self.outputs.publish_state(state).map(|_| ());
        self.count_failure(result);
    }

    fn publish_event(&mut self, event: &Event) {
        let result = self.outputs.publish_event(event).map(|_| ());
        self.count_failure(result);
    }
}

impl<S: Service> BusWorld<S> {
    /// A failed publish is logged at 1, 2, 4, ... failures (monitors see a sequence gap).
    fn count_failure(&mut self, result: Result<(), BusError>) {
        if let Err(e) = result {
            self.publish_failures += 1;
            if self.publish_failures.is_power_of_two() {
                tracing::warn!(failures = self.publish_failures, "bus publish failed: {e}");
            }
        }
    }
}

fn read_encoder(file: &mut EncoderFile, was_ok: &mut bool) -> EncoderReading {
    match file.read_count() {
        Ok(count) => {
            if !*was_ok {
                tracing::info!(path = %file.path().display(), "encoder readable again");
            }
            *was_ok = true;
            EncoderReading::Count(count)
        }
        Err(e) => {
            if *was_ok {
                tracing::error!("{e}");
            }
            *was_ok = false;
            EncoderReading::ReadError
        }
    }
}
