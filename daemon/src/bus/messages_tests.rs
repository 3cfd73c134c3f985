use super::*;
use crate::vocabulary::Fault;

/// Size in bytes described by a Python `struct` format with '<' (no alignment padding).
fn python_struct_size(format: &str) -> usize {
    let body = format
        .strip_prefix('<')
        .expect("formats are little-endian '<'");
    let mut size = 0;
    let mut count = String::new();
    for c in body.chars() {
        if c.is_ascii_digit() {
            count.push(c);
            continue;
        }
        let n: usize = if count.is_empty() {
            1
        } else {
            count.parse().expect("digits")
        };
        count.clear();
        let item = match c {
            'Q' | 'q' | 'd' => 8,
            'I' | 'i' => 4,
            's' | 'B' => 1,
            other => panic!("unexpected format char {other}"),
        };
        size += n * item;
    }
    size
}

#[test]
fn python_formats_match_rust_layout_without_padding() {
    use core::mem::size_of;
    assert_eq!(
        python_struct_size(ImuSample::PYTHON_STRUCT_FORMAT),
        size_of::<ImuSample>()
    );
    assert_eq!(
        python_struct_size(VehicleState::PYTHON_STRUCT_FORMAT),
        size_of::<VehicleState>()
    );
    assert_eq!(
        python_struct_size(Event::PYTHON_STRUCT_FORMAT),
        size_of::<Event>()
    );
    assert_eq!(
        python_struct_size(CommandRequest::PYTHON_STRUCT_FORMAT),
        size_of::<CommandRequest>()
    );
    assert_eq!(
        python_struct_size(CommandReply::PYTHON_STRUCT_FORMAT),
        size_of::<CommandReply>()
    );
}

#[test]
fn field_offsets_follow_the_documented_order() {
    use core::mem::offset_of;
    assert_eq!(offset_of!(VehicleState, heading_rad), 16);
    assert_eq!(offset_of!(VehicleState, loop_lateness_p50_ns), 16 + 19 * 8);
    assert_eq!(offset_of!(VehicleState, mode), 16 + 19 * 8 + 5 * 8);
    assert_eq!(
        offset_of!(VehicleState, fin_direction),
        16 + 19 * 8 + 5 * 8 + 12
    );
    assert_eq!(offset_of!(VehicleState, imu_sequence_used), 240);
    assert_eq!(offset_of!(VehicleState, position_fixes_rejected), 284);
    assert_eq!(offset_of!(CommandRequest, waypoints), 48);
    assert_eq!(offset_of!(CommandRequest, kind), 48 + MAX_WAYPOINTS * 16);
    assert_eq!(offset_of!(CommandReply, message), 32);
    assert_eq!(offset_of!(Event, kind), 32);
}

#[test]
fn type_names_are_versioned_and_distinct() {
    use iceoryx2::prelude::ZeroCopySend;
    let names = unsafe {
        [
            ImuSample::type_name(),
            VehicleState::type_name(),
            Event::type_name(),
            CommandRequest::type_name(),
            CommandReply::type_name(),
        ]
    };
    for (i, n) in names.iter().enumerate() {
        // VehicleState v2: its loop fields became wake lateness (they were named period/jitter);
        // v3: the IMU sample used, the position's uncertainty and the fix counts were appended.
        let version = if i == 1 { "::v3" } else { "::v1" };
        assert!(
            n.starts_with("scomber::bus::") && n.ends_with(version),
            "{n}"
        );
        assert!(!names[i + 1..].contains(n));
    }
}

#[test]
fn commands_decode_to_what_they_were_built_from() {
    assert_eq!(
        CommandRequest::set_mode(Mode::Mission).decode(),
        Ok(Command::SetMode(Mode::Mission))
    );
    assert_eq!(
        CommandRequest::set_heading(1.25).decode(),
        Ok(Command::SetHeading { heading_rad: 1.25 })
    );
    assert_eq!(
        CommandRequest::set_speed(0.5).decode(),
        Ok(Command::SetSpeed { speed_bl_s: 0.5 })
    );
    assert_eq!(
        CommandRequest::manual(-2.0, 1.5).decode(),
        Ok(Command::Manual {
            fin_hz_signed: -2.0,
            tail_hz: 1.5
        })
    );
    assert_eq!(CommandRequest::stop().decode(), Ok(Command::Stop));
    let wps = [[1.0, 2.0], [3.0, -4.0], [5.5, 6.5]];
    let req = CommandRequest::upload_mission(&wps).expect("3 waypoints fit");
    assert_eq!(req.decode(), Ok(Command::UploadMission { waypoints: &wps }));
}

#[test]
fn malformed_and_non_finite_commands_are_rejected_with_a_reason() {
    assert_eq!(
        CommandRequest::set_heading(f64::NAN).decode(),
        Err(RejectReason::NotFinite)
    );
    assert_eq!(
        CommandRequest::set_speed(f64::INFINITY).decode(),
        Err(RejectReason::NotFinite)
    );
    assert_eq!(
        CommandRequest::manual(1.0, f64::NEG_INFINITY).decode(),
        Err(RejectReason::NotFinite)
    );
    let unknown_kind = CommandRequest {
        kind: 99,
        ..Default::default()
    };
    assert_eq!(unknown_kind.decode(), Err(RejectReason::Malformed));
    let unknown_mode = CommandRequest {
        mode: 77,
        ..CommandRequest::set_mode(Mode::Idle)
    };
    assert_eq!(unknown_mode.decode(), Err(RejectReason::Malformed));

    assert_eq!(
        CommandRequest::upload_mission(&[]),
        Err(RejectReason::BadMission)
    );
    let too_many = vec![[0.0, 0.0]; MAX_WAYPOINTS + 1];
    assert_eq!(
        CommandRequest::upload_mission(&too_many),
        Err(RejectReason::BadMission)
    );
    let full = vec![[1.0, 1.0]; MAX_WAYPOINTS];
    assert!(CommandRequest::upload_mission(&full).is_ok());

    let mut lying_count = CommandRequest::upload_mission(&[[1.0, 1.0]]).expect("one fits");
    lying_count.waypoint_count = 65;
    assert_eq!(lying_count.decode(), Err(RejectReason::BadMission));
    let mut nan_wp = CommandRequest::upload_mission(&[[1.0, 1.0], [2.0, 2.0]]).expect("fits");
    nan_wp.waypoints[1][1] = f64::NAN;
    assert_eq!(nan_wp.decode(), Err(RejectReason::NotFinite));
    // A NaN beyond the count is not part of the mission.
    nan_wp.waypoint_count = 1;
    assert!(nan_wp.decode().is_ok());
}

#[test]
fn reply_text_truncates_at_a_char_boundary_and_survives_garbage() {
    let long = "é".repeat(100); // 200 bytes, 2 per char
    let reply = CommandReply::rejected(RejectReason::OutOfRange, &long);
    assert_eq!(reply.message_len, 128);
    assert_eq!(reply.message(), "é".repeat(64));
    assert!(!reply.is_accepted());
    assert_eq!(reply.reason(), Some(RejectReason::OutOfRange));

    let mut odd = CommandReply::accepted("ok");
    assert!(odd.is_accepted());
    assert_eq!(odd.reason(), None);
    assert_eq!(odd.message(), "ok");
    odd.message_len = 10_000;
    odd.message[0] = 0xFF;
    let text = odd.message();
    assert!(text.starts_with('\u{FFFD}'));
    assert_eq!(odd.reason(), None);
}

#[test]
fn enums_decode_and_unknowns_are_none() {
    for k in EventKind::ALL {
        assert_eq!(EventKind::from_u32(k as u32), Some(k));
    }
    assert_eq!(EventKind::from_u32(0), None);
    for k in CommandKind::ALL {
        assert_eq!(CommandKind::from_u32(k as u32), Some(k));
    }
    assert_eq!(
        link_state_from_u32(LinkState::Down as u32),
        Some(LinkState::Down)
    );
    assert_eq!(link_state_from_u32(42), None);
    assert_eq!(fin_direction_from_i32(-1), Some(FinDirection::Starboard));
    assert_eq!(fin_direction_from_i32(2), None);
    for r in 1..=6 {
        assert_eq!(reject_reason_from_u32(r).map(|r| r as u32), Some(r));
    }
    assert_eq!(reject_reason_from_u32(0), None);

    let e = Event::fault(
        5,
        true,
        Fault::LinkDown,
        FaultSet(0),
        FaultSet(Fault::LinkDown as u32),
    );
    assert_eq!(e.kind(), Some(EventKind::FaultRaised));
    assert_eq!(e.fault_bit, Fault::LinkDown as u32);
    assert_eq!(e.new_value, Fault::LinkDown as i64);
    // `fault_bit` is the fault's mask `1 << bit`, as bus/README.md says (its example: 128 =
    // bit 7, battery-low), not the bit index.
    let battery = Event::fault(5, true, Fault::BatteryLow, FaultSet(0), FaultSet(128));
    assert_eq!(battery.fault_bit, 1 << 7);
    let readme = include_str!("README.md");
    assert!(readme.contains("the fault's mask `1 << bit` (e.g. 128 = bit 7, battery-low)"));
    let unknown = VehicleState::unknown();
    assert!(unknown.battery_v.is_nan() && unknown.heading_rad.is_nan());
    assert_eq!(unknown.mode(), Some(Mode::Idle));
}

#[test]
fn sizes_are_the_documented_ones() {
    use core::mem::{align_of, size_of};
    // These numbers are in bus/README.md for third-party decoders.
    assert_eq!(size_of::<ImuSample>(), 40);
    assert_eq!(size_of::<VehicleState>(), 288);
    assert_eq!(size_of::<Event>(), 40);
    assert_eq!(size_of::<CommandRequest>(), 1088);
    assert_eq!(size_of::<CommandReply>(), 160);
    assert_eq!(align_of::<VehicleState>(), 8);
    assert_eq!(align_of::<CommandReply>(), 8);
}
