//! Pure translations between the core and the bus: telemetry to [`VehicleState`], telemetry
//! changes to [`Event`]s, bus requests to core [`Command`]s. No I/O; unit-tested here.

use crate::bus::messages::{
    self as msg, CommandReply, CommandRequest, Event, EventKind, VehicleState,
};
use crate::ngc::{BODY_LENGTH_M, Command, Rejection, Telemetry, Waypoint};
use crate::sabertooth::Channel;
use crate::service::loop_stats::LoopStats;
use crate::vocabulary::{Fault, FaultSet, LinkState, Mode, RejectReason};

/// What the control loop knows of the link, copied out of the link's status without allocating.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LinkSnapshot {
    pub state: LinkState,
    pub battery_v: Option<f64>,
    pub fin_current_a: Option<f64>,
    pub tail_current_a: Option<f64>,
    pub fin_temperature_c: Option<f64>,
    pub tail_temperature_c: Option<f64>,
}

impl LinkSnapshot {
    /// Reads the link status, picking the fin and tail channels (1-based) out of it.
    pub fn from_status(
        status: &crate::sabertooth::link::LinkStatus,
        fin_channel: Channel,
        tail_channel: Channel,
    ) -> LinkSnapshot {
        let pick =
            |values: &[Option<f64>; 2], channel: Channel| values[channel.index().unwrap_or(0)];
        LinkSnapshot {
            state: status.state,
            battery_v: status.battery_v,
            fin_current_a: pick(&status.current_a, fin_channel),
            tail_current_a: pick(&status.current_a, tail_channel),
            fin_temperature_c: pick(&status.temperature_c, fin_channel),
            tail_temperature_c: pick(&status.temperature_c, tail_channel),
        }
    }

    /// The hotter channel's temperature read back, degrees C (`None` until one was read).
    pub fn hottest_temperature_c(&self) -> Option<f64> {
        match (self.fin_temperature_c, self.tail_temperature_c) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        }
    }
}

/// The bus's vehicle state from one step's telemetry.
pub fn vehicle_state(
    stamp_ns: u64,
    tel: &Telemetry,
    link: &LinkSnapshot,
    loop_stats: &LoopStats,
) -> VehicleState {
    let summary = loop_stats.summary();
    let moving = !matches!(tel.mode, Mode::Idle | Mode::Manual | Mode::Failsafe);
    let nan_if = |cond: bool, v: f64| if cond { v } else { f64::NAN };
    VehicleState {
        stamp_ns,
        sequence: 0,
        heading_rad: tel.heading_est_rad,
        yaw_rate_rad_s: tel.yaw_rate_est_rad_s,
        speed_bl_s: tel.speed_est_m_s / BODY_LENGTH_M,
        x_m: tel.x_m,
        y_m: tel.y_m,
        heading_setpoint_rad: nan_if(moving, tel.heading_setpoint_rad),
        speed_setpoint_bl_s: nan_if(moving, tel.speed_setpoint_m_s / BODY_LENGTH_M),
        fin_motor_hz_commanded: tel.fin_hz_commanded.abs(),
        fin_motor_hz_measured: tel.fin_hz_measured.abs(),
        fin_crank_angle_rad: tel.fin_crank_rad,
        tail_hz_commanded: tel.tail_hz_commanded,
        tail_hz_measured: tel.tail_hz_measured,
        fin_duty: tel.fin_duty,
        tail_duty: tel.tail_duty,
        battery_v: link.battery_v.unwrap_or(f64::NAN),
        fin_current_a: link.fin_current_a.unwrap_or(f64::NAN),
        tail_current_a: link.tail_current_a.unwrap_or(f64::NAN),
        fin_driver_temperature_c: link.fin_temperature_c.unwrap_or(f64::NAN),
        tail_driver_temperature_c: link.tail_temperature_c.unwrap_or(f64::NAN),
        loop_lateness_p50_ns: u64::from(summary.p50_ns),
        loop_lateness_p99_ns: u64::from(summary.p99_ns),
        loop_lateness_max_ns: u64::from(summary.window_max_ns),
        loop_overruns: loop_stats.overruns,
        loop_count: loop_stats.ticks,
        mode: tel.mode as u32,
        link_state: link.state as u32,
        fault_flags: tel.faults.0,
        fin_direction: tel.fin_direction as i32,
        fin_engaged: u32::from(tel.fin_engaged),
        mission_waypoint_index: tel.waypoint_index,
        mission_waypoint_count: tel.waypoints_total,
        mission_complete: u32::from(tel.mission_complete),
        imu_sequence_used: tel.imu_sequence_used,
        imu_stamp_used_ns: stamp_s_to_ns(tel.imu_stamp_used_s),
        position_sigma_x_m: tel.position_sigma_x_m,
        position_sigma_y_m: tel.position_sigma_y_m,
        speed_scale: tel.speed_scale,
        position_fixes_accepted: tel.position_fixes_accepted,
        position_fixes_rejected: tel.position_fixes_rejected,
    }
}

/// A monotonic stamp in seconds back to the bus's nanoseconds (0 for NaN / negative: none).
/// Exact to the nanosecond while `stamp_s` × 2^-52 < 0.5 ns, i.e. for about 25 days of uptime.
fn stamp_s_to_ns(stamp_s: f64) -> u64 {
    if stamp_s.is_finite() && stamp_s > 0.0 {
        (stamp_s * 1e9).round() as u64
    } else {
        0
    }
}

/// The events between two consecutive steps, in a fixed-capacity buffer (no allocation).
#[derive(Debug, Default)]
pub struct Events {
    items: [Event; Events::CAPACITY],
    len: usize,
}

impl Events {
    /// Mode + link + mission + one per fault.
    pub const CAPACITY: usize = 4 + Fault::ALL.len();

    fn push(&mut self, e: Event) {
        if self.len < Self::CAPACITY {
            self.items[self.len] = e;
            self.len += 1;
        }
    }

    pub fn as_slice(&self) -> &[Event] {
        &self.items[..self.len]
    }
}

/// What changed from `before` to `after` (telemetry and link state).
pub fn events_between(
    stamp_ns: u64,
    before: &Telemetry,
    after: &Telemetry,
    link_before: LinkState,
    link_after: LinkState,
) -> Events {
    let mut out = Events::default();
    if before.mode != after.mode {
        out.push(Event::mode_changed(stamp_ns, before.mode, after.mode));
    }
    if link_before != link_after {
        out.push(Event::new(
            stamp_ns,
            EventKind::LinkStateChanged,
            link_before as i64,
            link_after as i64,
        ));
    }
    push_fault_changes(&mut out, stamp_ns, before.faults, after.faults);
    if after.waypoints_total > 0
        && after.waypoint_index > before.waypoint_index
        && before.waypoints_total == after.waypoints_total
    {
        out.push(Event::new(
            stamp_ns,
            EventKind::WaypointReached,
            i64::from(before.waypoint_index),
            i64::from(after.waypoint_index),
        ));
    }
    if after.mission_complete && !before.mission_complete {
        out.push(Event::new(
            stamp_ns,
            EventKind::MissionComplete,
            0,
            i64::from(after.waypoints_total),
        ));
    }
    out
}

fn push_fault_changes(out: &mut Events, stamp_ns: u64, before: FaultSet, after: FaultSet) {
    for fault in after.raised_since(before).iter() {
        out.push(Event::fault(stamp_ns, true, fault, before, after));
    }
    for fault in before.raised_since(after).iter() {
        out.push(Event::fault(stamp_ns, false, fault, before, after));
    }
}

/// A bus request as a core command; structural problems are rejections that say which field
/// held which value.
pub fn core_command(request: &CommandRequest) -> Result<Command, Rejection> {
    let decoded = request.decode().map_err(|reason| Rejection {
        reason,
        message: structural_problem(request, reason),
    })?;
    Ok(match decoded {
        msg::Command::SetMode(mode) => Command::SetMode(mode),
        msg::Command::SetHeading { heading_rad } => Command::SetHeading { heading_rad },
        msg::Command::SetSpeed { speed_bl_s } => Command::SetSpeed { speed_bl_s },
        msg::Command::UploadMission { waypoints } => Command::UploadMission {
            waypoints: waypoints
                .iter()
                .map(|&[x_m, y_m]| Waypoint { x_m, y_m })
                .collect(),
        },
        msg::Command::Manual {
            fin_hz_signed,
            tail_hz,
        } => Command::Manual {
            fin_hz_signed,
            tail_hz,
        },
        msg::Command::Stop => Command::Stop,
    })
}

/// Why [`CommandRequest::decode`] refused `request` with `reason`: the field and its value.
fn structural_problem(request: &CommandRequest, reason: RejectReason) -> String {
    use crate::bus::messages::{CommandKind, MAX_WAYPOINTS};
    let reason = reason.name();
    match request.kind() {
        Some(CommandKind::SetMode) => format!(
            "set-mode {} is {reason}: modes are 0 idle, 1 heading-hold, 2 mission, 3 manual, \
             4 failsafe",
            request.mode
        ),
        Some(CommandKind::SetHeading) => {
            format!(
                "set-heading heading_rad = {} is {reason}",
                request.heading_rad
            )
        }
        Some(CommandKind::SetSpeed) => {
            format!("set-speed speed_bl_s = {} is {reason}", request.speed_bl_s)
        }
        Some(CommandKind::Manual) => format!(
            "manual fin_hz_signed = {}, tail_hz = {} is {reason}",
            request.fin_hz_signed, request.tail_hz
        ),
        Some(CommandKind::UploadMission) => {
            let count = request.waypoint_count as usize;
            if count == 0 || count > MAX_WAYPOINTS {
                return format!(
                    "upload-mission waypoint_count = {count} is {reason}: 1..={MAX_WAYPOINTS} \
                     waypoints per mission"
                );
            }
            match request.waypoints[..count]
                .iter()
                .position(|w| w.iter().any(|v| !v.is_finite()))
            {
                Some(i) => format!(
                    "upload-mission waypoint {i} = ({}, {}) m is {reason}",
                    request.waypoints[i][0], request.waypoints[i][1]
                ),
                None => format!("upload-mission is {reason}"),
            }
        }
        Some(kind) => format!("request of kind {} is {reason}", kind.name()),
        None => format!("request of kind {} (unknown) is {reason}", request.kind),
    }
}

/// The reply for a core command's outcome.
pub fn reply(
    stamp_ns: u64,
    outcome: Result<(), Rejection>,
    request: &CommandRequest,
) -> CommandReply {
    let mut reply = match outcome {
        Ok(()) => CommandReply::accepted(request.kind().map_or("accepted", |k| k.name())),
        Err(rejection) => CommandReply::rejected(rejection.reason, &rejection.message),
    };
    reply.stamp_ns = stamp_ns;
    reply
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_carries_telemetry_in_bus_units_and_nan_for_unknowns() {
        let tel = Telemetry {
            mode: Mode::HeadingHold,
            speed_est_m_s: 0.2,
            speed_setpoint_m_s: 0.4,
            heading_setpoint_rad: 1.0,
            fin_hz_commanded: -2.0,
            fin_engaged: true,
            faults: FaultSet(Fault::LinkDown as u32),
            ..Default::default()
        };
        let link = LinkSnapshot {
            state: LinkState::Up,
            battery_v: Some(12.1),
            ..Default::default()
        };
        let mut stats = LoopStats::default();
        stats.record(1000, 10_000_000);
        let s = vehicle_state(5, &tel, &link, &stats);
        assert!((s.speed_bl_s - 0.25).abs() < 1e-12);
        assert!((s.speed_setpoint_bl_s - 0.5).abs() < 1e-12);
        assert_eq!(s.heading_setpoint_rad, 1.0);
        assert_eq!(s.fin_motor_hz_commanded, 2.0);
        assert_eq!(s.battery_v, 12.1);
        assert!(s.fin_current_a.is_nan());
        assert_eq!(s.fault_flags, Fault::LinkDown as u32);
        assert_eq!(s.loop_lateness_p50_ns, 1_000);
        assert_eq!(s.link_state, LinkState::Up as u32);
        let idle = vehicle_state(5, &Telemetry::default(), &link, &stats);
        assert!(
            idle.heading_setpoint_rad.is_nan(),
            "idle has no heading setpoint"
        );
    }

    #[test]
    fn events_report_each_change_once() {
        let a = Telemetry {
            faults: FaultSet(Fault::ImuStale as u32),
            waypoints_total: 3,
            ..Default::default()
        };
        let b = Telemetry {
            mode: Mode::Failsafe,
            faults: FaultSet(Fault::LinkDown as u32),
            waypoints_total: 3,
            waypoint_index: 1,
            ..Default::default()
        };
        let ev = events_between(9, &a, &b, LinkState::Up, LinkState::Down);
        let kinds: Vec<_> = ev.as_slice().iter().map(|e| e.kind().unwrap()).collect();
        assert_eq!(
            kinds,
            [
                EventKind::ModeChanged,
                EventKind::LinkStateChanged,
                EventKind::FaultRaised,
                EventKind::FaultCleared,
                EventKind::WaypointReached
            ]
        );
        assert_eq!(ev.as_slice()[2].fault_bit, Fault::LinkDown as u32);
        assert_eq!(ev.as_slice()[3].fault_bit, Fault::ImuStale as u32);
        assert!(
            events_between(9, &b, &b, LinkState::Down, LinkState::Down)
                .as_slice()
                .is_empty()
        );
    }

    #[test]
    fn requests_become_commands_or_reasoned_rejections() {
        assert_eq!(
            core_command(&CommandRequest::set_heading(0.5)).unwrap(),
            Command::SetHeading { heading_rad: 0.5 }
        );
        let up = CommandRequest::upload_mission(&[[1.0, 2.0], [3.0, 4.0]]).unwrap();
        assert_eq!(
            core_command(&up).unwrap(),
            Command::UploadMission {
                waypoints: vec![
                    Waypoint { x_m: 1.0, y_m: 2.0 },
                    Waypoint { x_m: 3.0, y_m: 4.0 }
                ]
            }
        );
        let nan = core_command(&CommandRequest::set_speed(f64::NAN)).unwrap_err();
        assert_eq!(nan.reason, RejectReason::NotFinite);
        let junk = CommandRequest {
            kind: 99,
            ..Default::default()
        };
        assert_eq!(
            core_command(&junk).unwrap_err().reason,
            RejectReason::Malformed
        );
        let r = reply(3, Err(nan), &CommandRequest::set_speed(f64::NAN));
        assert!(!r.is_accepted());
        assert_eq!(r.reason(), Some(RejectReason::NotFinite));
    }

    #[test]
    fn a_bad_set_mode_names_its_value() {
        let request = CommandRequest {
            mode: 99,
            ..CommandRequest::set_mode(Mode::Idle)
        };
        let r = core_command(&request).expect_err("mode 99 is malformed");
        assert_eq!(r.reason, RejectReason::Malformed);
        assert!(r.message.contains("set-mode 99"), "{}", r.message);
    }

    /// A structurally bad upload says which field held which value, and fits the reply.
    #[test]
    fn a_bad_mission_says_why() {
        let mut up = CommandRequest::upload_mission(&[[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]).unwrap();
        up.waypoints[2][1] = f64::INFINITY;
        let r = core_command(&up).expect_err("inf waypoint");
        assert_eq!(r.reason, RejectReason::NotFinite);
        assert!(r.message.contains("waypoint 2 = (5, inf)"), "{}", r.message);
        for count in [0, 65] {
            up.waypoint_count = count;
            let r = core_command(&up).expect_err("bad count");
            assert_eq!(r.reason, RejectReason::BadMission);
            assert!(
                r.message.contains(&format!("waypoint_count = {count}"))
                    && r.message.contains("1..=64"),
                "{}",
                r.message
            );
            let reply = reply(1, Err(r.clone()), &up);
            assert_eq!(
                reply.message(),
                r.message,
                "the whole reason reaches the client"
            );
        }
        let r = core_command(&CommandRequest::set_heading(f64::NEG_INFINITY)).unwrap_err();
        assert!(r.message.contains("heading_rad = -inf"), "{}", r.message);
    }
}
