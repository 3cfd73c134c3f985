"""Scomber vehicle bus client for Python (iceoryx2 0.10 bindings, ``pip install iceoryx2==0.10.0``).

The payload classes follow the layout documented in ``daemon/src/bus/README.md`` (the Rust
definitions are ``daemon/src/bus/messages.rs`` and ``plant/src/hil/truth.rs``); the repository's
``tests/operator_tools.rs`` checks sizes and offsets against the Rust structs.

Services are only *opened*, never created: scomberd (or ``scomber-plant hil`` for the truth
topic) creates them with its limits, and a service created first by a client with other limits
would keep scomberd from starting. Start scomberd first.

    bus = ScomberBus("scomber")
    state = bus.wait_state(timeout_s=2.0)
    print(state.heading_rad, MODES.get(state.mode))
    reply = bus.command(CommandRequest.set_speed(0.25))
    print(reply.accepted, reply.reason_name(), reply.text())

Command line: ``python3 scomber_bus.py [--prefix P] state|events|speed BL_S|heading DEG|stop``.
"""

from __future__ import annotations

import argparse
import ctypes
import math
import sys
import time
from typing import Optional

import iceoryx2 as iox2

MAX_WAYPOINTS = 64
REPLY_TEXT_CAPACITY = 128

# Enumerations as carried on the bus (``daemon/src/vocabulary.rs``). Unknown values are unknown,
# not errors: look them up with ``.get``.
MODES = {0: "idle", 1: "heading-hold", 2: "mission", 3: "manual", 4: "failsafe"}
MODE_VALUES = {name: value for value, name in MODES.items()}
LINK_STATES = {0: "connecting", 1: "up", 2: "down", 3: "shut-down"}
FAULT_BITS = {
    0: "imu-stale",
    1: "imu-invalid",
    2: "link-down",
    3: "fin-encoder-frozen",
    4: "tail-encoder-frozen",
    5: "fin-encoder-read",
    6: "tail-encoder-read",
    7: "battery-low",
    8: "loop-overrun",
    9: "driver-over-temperature",
}
EVENT_KINDS = {
    1: "mode-changed",
    2: "fault-raised",
    3: "fault-cleared",
    4: "waypoint-reached",
    5: "mission-complete",
    6: "link-state-changed",
}
COMMAND_KINDS = {
    1: "set-mode",
    2: "set-heading",
    3: "set-speed",
    4: "upload-mission",
    5: "manual",
    6: "stop",
}
REJECT_REASONS = {
    1: "not-finite",
    2: "out-of-range",
    3: "wrong-mode",
    4: "bad-mission",
    5: "fault-active",
    6: "malformed",
}


def fault_names(flags: int) -> list[str]:
    """Names of the faults set in a ``fault_flags`` bit set (unknown bits as ``bit-N``)."""
    return [FAULT_BITS.get(bit, f"bit-{bit}") for bit in range(32) if flags & (1 << bit)]


def _fields(ctype, names: str):
    return [(name, ctype) for name in names.split()]


class _Payload(ctypes.Structure):
    """Common helpers: field values as a dict (NaN, meaning unknown, as ``None``)."""

    TYPE_NAME = ""
    PYTHON_STRUCT_FORMAT = ""

    @classmethod
    def type_name(cls) -> str:
        """The iceoryx2 type name; the bindings match it against the Rust ``#[type_name]``."""
        return cls.TYPE_NAME

    def to_dict(self) -> dict:
        out = {}
        for name, _ in self._fields_:
            value = getattr(self, name)
            if isinstance(value, float) and math.isnan(value):
                value = None
            out[name] = value
        return out


class ImuSample(_Payload):
    """``<prefix>/imu``: a heading sample from the AHRS (or the HIL plant)."""

    TYPE_NAME = "scomber::bus::ImuSample::v1"
    PYTHON_STRUCT_FORMAT = "<QQddII"
    _fields_ = (
        _fields(ctypes.c_uint64, "stamp_ns sequence")
        + _fields(ctypes.c_double, "heading_rad yaw_rate_rad_s")
        + _fields(ctypes.c_uint32, "valid reserved")
    )


class VehicleState(_Payload):
    """``<prefix>/state``: scomberd's view of the vehicle (NaN = unknown)."""

    TYPE_NAME = "scomber::bus::VehicleState::v3"
    PYTHON_STRUCT_FORMAT = "<QQ19d5Q3Ii4I2Q3d2I"
    _fields_ = (
        _fields(ctypes.c_uint64, "stamp_ns sequence")
        + _fields(
            ctypes.c_double,
            "heading_rad yaw_rate_rad_s speed_bl_s x_m y_m heading_setpoint_rad "
            "speed_setpoint_bl_s fin_motor_hz_commanded fin_motor_hz_measured "
            "fin_crank_angle_rad tail_hz_commanded tail_hz_measured fin_duty tail_duty "
            "battery_v fin_current_a tail_current_a fin_driver_temperature_c "
            "tail_driver_temperature_c",
        )
        + _fields(
            ctypes.c_uint64,
            "loop_lateness_p50_ns loop_lateness_p99_ns loop_lateness_max_ns loop_overruns loop_count",
        )
        + _fields(ctypes.c_uint32, "mode link_state fault_flags")
        + [("fin_direction", ctypes.c_int32)]
        + _fields(
            ctypes.c_uint32,
            "fin_engaged mission_waypoint_index mission_waypoint_count mission_complete",
        )
        + _fields(ctypes.c_uint64, "imu_sequence_used imu_stamp_used_ns")
        + _fields(ctypes.c_double, "position_sigma_x_m position_sigma_y_m speed_scale")
        + _fields(ctypes.c_uint32, "position_fixes_accepted position_fixes_rejected")
    )

    def mode_name(self) -> Optional[str]:
        return MODES.get(self.mode)

    def link_state_name(self) -> Optional[str]:
        return LINK_STATES.get(self.link_state)

    def faults(self) -> list[str]:
        return fault_names(self.fault_flags)


class Event(_Payload):
    """``<prefix>/events``: a mode change, fault raised/cleared, waypoint, link change."""

    TYPE_NAME = "scomber::bus::Event::v1"
    PYTHON_STRUCT_FORMAT = "<QQqqII"
    _fields_ = (
        _fields(ctypes.c_uint64, "stamp_ns sequence")
        + _fields(ctypes.c_int64, "old_value new_value")
        + _fields(ctypes.c_uint32, "kind fault_bit")
    )

    def kind_name(self) -> Optional[str]:
        return EVENT_KINDS.get(self.kind)

    def fault_name(self) -> Optional[str]:
        """The fault's name for fault-raised/-cleared events, else ``None``. ``fault_bit`` is
        the fault's mask (``1 << bit``), like a one-fault ``fault_flags``."""
        names = fault_names(self.fault_bit) if self.kind in (2, 3) else []
        return names[0] if names else None


class CommandRequest(_Payload):
    """``<prefix>/command`` request; build one with the class methods."""

    TYPE_NAME = "scomber::bus::CommandRequest::v1"
    PYTHON_STRUCT_FORMAT = "<QQ4d128d4I"
    _fields_ = (
        _fields(ctypes.c_uint64, "stamp_ns sequence")
        + _fields(ctypes.c_double, "heading_rad speed_bl_s fin_hz_signed tail_hz")
        + [("waypoints", (ctypes.c_double * 2) * MAX_WAYPOINTS)]
        + _fields(ctypes.c_uint32, "kind mode waypoint_count reserved")
    )

    @classmethod
    def set_mode(cls, mode: str) -> "CommandRequest":
        """``mode``: a name of ``MODES``; an unknown name raises ``ValueError``."""
        if mode not in MODE_VALUES:
            raise ValueError(f"unknown mode {mode!r}; one of {sorted(MODE_VALUES)}")
        return cls(kind=1, mode=MODE_VALUES[mode])

    @classmethod
    def set_heading(cls, heading_rad: float) -> "CommandRequest":
        return cls(kind=2, heading_rad=heading_rad)

    @classmethod
    def set_speed(cls, speed_bl_s: float) -> "CommandRequest":
        return cls(kind=3, speed_bl_s=speed_bl_s)

    @classmethod
    def upload_mission(cls, waypoints_m: list[tuple[float, float]]) -> "CommandRequest":
        """Waypoints ``[(x_m, y_m), ...]``, world frame, 1..=64."""
        if not 1 <= len(waypoints_m) <= MAX_WAYPOINTS:
            raise ValueError(f"a mission has 1..={MAX_WAYPOINTS} waypoints, not {len(waypoints_m)}")
        request = cls(kind=4, waypoint_count=len(waypoints_m))
        for i, (x_m, y_m) in enumerate(waypoints_m):
            request.waypoints[i][0] = x_m
            request.waypoints[i][1] = y_m
        return request

    @classmethod
    def manual(cls, fin_hz_signed: float, tail_hz: float) -> "CommandRequest":
        return cls(kind=5, fin_hz_signed=fin_hz_signed, tail_hz=tail_hz)

    @classmethod
    def stop(cls) -> "CommandRequest":
        return cls(kind=6)


class CommandReply(_Payload):
    """``<prefix>/command`` reply: accepted, or a reason and a message."""

    TYPE_NAME = "scomber::bus::CommandReply::v1"
    PYTHON_STRUCT_FORMAT = "<QQ4I128s"
    _fields_ = _fields(ctypes.c_uint64, "stamp_ns sequence") + _fields(
        ctypes.c_uint32, "accepted reason message_len reserved"
    ) + [("message", ctypes.c_uint8 * REPLY_TEXT_CAPACITY)]

    def reason_name(self) -> Optional[str]:
        """``None`` when accepted; the reason's name (or ``reason-N``) when rejected."""
        if self.accepted == 1:
            return None
        return REJECT_REASONS.get(self.reason, f"reason-{self.reason}")

    def text(self) -> str:
        n = min(self.message_len, REPLY_TEXT_CAPACITY)
        return bytes(self.message[:n]).decode("utf-8", errors="replace")

    def to_dict(self) -> dict:
        out = super().to_dict()
        out["message"] = self.text()
        return out


class PlantTruth(_Payload):
    """``<prefix>/plant/truth`` (``scomber-plant hil`` only): what really happened."""

    TYPE_NAME = "scomber::plant::PlantTruth::v1"
    PYTHON_STRUCT_FORMAT = "<4Q12d2I"
    _fields_ = (
        _fields(
            ctypes.c_uint64,
            "stamp_ns sequence driver_frames_accepted driver_serial_timeouts",
        )
        + _fields(
            ctypes.c_double,
            "sim_time_s x_m y_m heading_rad heading_unwrapped_rad yaw_rate_rad_s surge_m_s "
            "fin_duty tail_duty fin_crank_rate_rad_s tail_crank_rate_rad_s since_last_frame_s",
        )
        + _fields(ctypes.c_uint32, "driver_timed_out reserved")
    )


PAYLOADS = (ImuSample, VehicleState, Event, CommandRequest, CommandReply, PlantTruth)


class BusError(RuntimeError):
    """A service could not be opened or a port created (is scomberd running on the prefix?)."""


class ScomberBus:
    """One node on the bus under ``prefix``: a state and an event subscriber, a command client.

    Ports are made by the thread that calls the constructor; use them on that thread.
    """

    def __init__(self, prefix: str = "scomber", node_name: str = "scomber-py"):
        self.prefix = prefix
        # iceoryx2's defaults given explicitly, as every Scomber process does: no config-file
        # lookup (and none of its "No config file was loaded" notice).
        try:
            self.node = (
                iox2.NodeBuilder.new()
                .name(iox2.NodeName.new(node_name))
                .config(iox2.config.default())
                .create(iox2.ServiceType.Ipc)
            )
        except Exception as e:  # the bindings raise their own exception types
            raise BusError(f"cannot create the node {node_name!r}: {e!r}") from e
        self._state_service = self._open_pubsub("state", VehicleState)
        self._events_service = self._open_pubsub("events", Event)
        # Events first: by the first state, the daemon has connected this subscriber and handed
        # it the event history.
        self._events = self._events_service.subscriber_builder().create()
        self._state = self._state_service.subscriber_builder().create()
        self._command_service = None
        self._client = None
        self._sequence = 0

    def _name(self, suffix: str):
        return iox2.ServiceName.new(f"{self.prefix}/{suffix}")

    def _open_pubsub(self, suffix: str, payload):
        try:
            return (
                self.node.service_builder(self._name(suffix))
                .publish_subscribe(payload)
                .open()
            )
        except Exception as e:
            raise BusError(
                f"cannot open {self.prefix}/{suffix} ({payload.TYPE_NAME}): {e!r}; "
                f"is scomberd running on prefix {self.prefix!r}?"
            ) from e

    def states(self) -> list[VehicleState]:
        """Every state received since the last call, oldest first (copies)."""
        return self._drain(self._state, VehicleState)

    def events(self) -> list[Event]:
        """Every event received since the last call, oldest first (copies)."""
        return self._drain(self._events, Event)

    @staticmethod
    def _drain(subscriber, payload) -> list:
        out = []
        while True:
            sample = subscriber.receive()
            if sample is None:
                return out
            # Copy out of shared memory before the sample is released.
            out.append(payload.from_buffer_copy(sample.payload().contents))
            sample.delete()

    def wait_state(
        self, timeout_s: float = 2.0, newer_than_ns: int = 0, poll_s: float = 0.01
    ) -> VehicleState:
        """The newest state stamped after ``newer_than_ns`` (CLOCK_MONOTONIC), waiting up to
        ``timeout_s`` for one; ``TimeoutError`` if none came."""
        end = time.monotonic() + timeout_s
        while True:
            states = self.states()
            if states and states[-1].stamp_ns > newer_than_ns:
                return states[-1]
            if time.monotonic() >= end:
                raise TimeoutError(f"no state on {self.prefix}/state within {timeout_s} s")
            time.sleep(poll_s)

    def command(self, request: CommandRequest, timeout_s: float = 2.0) -> CommandReply:
        """Sends ``request`` and returns the daemon's reply; ``TimeoutError`` if none came."""
        if self._client is None:
            try:
                self._command_service = (
                    self.node.service_builder(self._name("command"))
                    .request_response(CommandRequest, CommandReply)
                    .open()
                )
                self._client = self._command_service.client_builder().create()
            except Exception as e:
                raise BusError(f"cannot open {self.prefix}/command: {e!r}") from e
        self._sequence += 1
        request.sequence = self._sequence
        request.stamp_ns = time.clock_gettime_ns(time.CLOCK_MONOTONIC)
        pending = self._client.send_copy(request)
        end = time.monotonic() + timeout_s
        try:
            while time.monotonic() < end:
                response = pending.receive()
                if response is not None:
                    reply = CommandReply.from_buffer_copy(response.payload().contents)
                    response.delete()
                    return reply
                time.sleep(0.0005)
        finally:
            pending.delete()
        raise TimeoutError(f"no reply on {self.prefix}/command within {timeout_s} s")

    def close(self) -> None:
        """Releases the ports and the node now (they are also released at exit)."""
        for port in (self._client, self._state, self._events):
            if port is not None:
                port.delete()
        self._client = self._state = self._events = None


def _main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description="Watch or command scomberd from Python.")
    parser.add_argument("--prefix", default="scomber")
    sub = parser.add_subparsers(dest="what", required=True)
    sub.add_parser("state", help="print the newest state")
    sub.add_parser("events", help="print events until Ctrl-C")
    sub.add_parser("speed").add_argument("bl_s", type=float)
    sub.add_parser("heading").add_argument("deg", type=float)
    sub.add_parser("stop")
    args = parser.parse_args(argv)
    try:
        bus = ScomberBus(args.prefix)
        if args.what == "state":
            print(bus.wait_state().to_dict())
            return 0
        if args.what == "events":
            while True:
                for e in bus.events():
                    print(e.kind_name(), e.old_value, e.new_value, e.fault_name() or "")
                time.sleep(0.05)
        request = {
            "speed": lambda: CommandRequest.set_speed(args.bl_s),
            "heading": lambda: CommandRequest.set_heading(math.radians(args.deg)),
            "stop": CommandRequest.stop,
        }[args.what]()
        reply = bus.command(request)
    except (BusError, TimeoutError) as e:
        print(e, file=sys.stderr)
        return 4
    except KeyboardInterrupt:
        return 0
    if reply.accepted == 1:
        print(f"accepted: {reply.text()}")
        return 0
    print(f"rejected ({reply.reason_name()}): {reply.text()}")
    return 1


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
