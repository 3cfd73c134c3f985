"""Drives daemon/python/scomber_bus.py against a running scomberd for tests/operator_tools.rs.

Prints one JSON document on stdout: the payload layouts as Python sees them, a state, the
replies to a good and two bad commands, and the events seen. The Rust test judges them; this
script only fails (exit 1) if the client itself raises.
Usage: check_client.py PREFIX
"""

import ctypes
import json
import math
import os
import struct
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "daemon", "python"))
import scomber_bus as sb  # noqa: E402


def layout(payload):
    return {
        "type_name": payload.type_name(),
        "size": ctypes.sizeof(payload),
        "align": ctypes.alignment(payload),
        "struct_size": struct.calcsize(payload.PYTHON_STRUCT_FORMAT),
        "fields": [
            [name, getattr(payload, name).offset, getattr(payload, name).size]
            for name, _ in payload._fields_
        ],
    }


def main(prefix):
    out = {"layouts": {p.__name__: layout(p) for p in sb.PAYLOADS}}
    bus = sb.ScomberBus(prefix, "python-client-test")
    out["state"] = bus.wait_state(timeout_s=10.0).to_dict()
    out["replies"] = {
        "speed_ok": bus.command(sb.CommandRequest.set_speed(0.25), timeout_s=5.0).to_dict(),
        "speed_out_of_range": bus.command(
            sb.CommandRequest.set_speed(99.0), timeout_s=5.0
        ).to_dict(),
        "heading_nan": bus.command(
            sb.CommandRequest.set_heading(math.nan), timeout_s=5.0
        ).to_dict(),
        "heading_ok": bus.command(sb.CommandRequest.set_heading(0.5), timeout_s=5.0).to_dict(),
    }
    # The event history (link up) plus the mode change the heading command causes.
    events = []
    end = time.monotonic() + 10.0
    while time.monotonic() < end:
        events += [e.to_dict() | {"kind_name": e.kind_name()} for e in bus.events()]
        if any(e["kind_name"] == "mode-changed" for e in events):
            break
        time.sleep(0.02)
    out["events"] = events
    after_ns = out["replies"]["heading_ok"]["stamp_ns"]
    out["state_after"] = bus.wait_state(timeout_s=5.0, newer_than_ns=after_ns).to_dict()
    out["replies"]["stop"] = bus.command(sb.CommandRequest.stop(), timeout_s=5.0).to_dict()
    bus.close()
    print(json.dumps(out, allow_nan=False))


if __name__ == "__main__":
    main(sys.argv[1])
