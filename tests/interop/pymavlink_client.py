"""Stock pymavlink helpers against the SITL, as an ArduSub script would use them.

One JSON object per line on stdout; every wait is bounded. The depth target is sent exactly
as Blue Robotics' ArduSub pymavlink example ``set_target_depth_attitude.py`` (ardusub-gitbook)
does: SET_POSITION_TARGET_GLOBAL_INT, frame MAV_FRAME_GLOBAL_INT, alt = -depth, with the
example's current type_mask 0b0000_1101_1111_1011 (0xDFB, "ignore everything except z
position"). The example's earlier 0xdfe (which sets Z_IGNORE, so ArduSub ignores it) is sent
too, first, to show it is refused the ArduSub way. Usage::

    python pymavlink_client.py --url udpin:127.0.0.1:PORT --depth 3
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

from pymavlink import mavutil

DOC_TYPE_MASK = 0b0000_1101_1111_1011  # 0xDFB: ardusub-gitbook set_target_depth (current)
OLD_DOC_TYPE_MASK = 0xDFE  # the example's earlier mask: Z_IGNORE set
SPEED_M_S = 1.5  # way on: a torpedo changes depth only when moving
WALL_TIMEOUT_S = 30.0  # wall: one answer from the SITL, on a slow machine


def emit(step: str, **values: Any) -> None:
    print(json.dumps({"step": step, **values}, default=str), flush=True)


def set_target_depth(master: Any, depth: float, boot_time: float, type_mask: int) -> None:
    """As the ArduSub docs: 'depth' is an altitude, negative metres below the surface."""
    master.mav.set_position_target_global_int_send(
        int(1e3 * (time.time() - boot_time)),
        master.target_system, master.target_component,
        coordinate_frame=mavutil.mavlink.MAV_FRAME_GLOBAL_INT,
        type_mask=type_mask,
        lat_int=0, lon_int=0, alt=depth,
        vx=0, vy=0, vz=0, afx=0, afy=0, afz=0, yaw=0, yaw_rate=0,
    )  # fmt: skip


def collect(master: Any, seconds: float, types: list[str]) -> list[Any]:
    """Every message of ``types`` received within ``seconds`` of wall time."""
    out, deadline = [], time.monotonic() + seconds
    while time.monotonic() < deadline:
        msg = master.recv_match(type=types, blocking=True, timeout=0.1)
        if msg is not None:
            out.append(msg)
    return out


def wait_mode(master: Any, mode: str) -> bool:
    """The ArduSub example's loop: re-send set_mode until a HEARTBEAT shows the mode."""
    number = master.mode_mapping()[mode]
    deadline = time.monotonic() + WALL_TIMEOUT_S
    while time.monotonic() < deadline:
        master.set_mode(mode)
        hb = master.wait_heartbeat(timeout=2)
        if hb is not None and hb.custom_mode == number:
            return True
    return False


def wait_armed(master: Any) -> bool:
    deadline = time.monotonic() + WALL_TIMEOUT_S
    while time.monotonic() < deadline:
        if master.wait_heartbeat(timeout=2) is not None and master.motors_armed():
            return True
    return False


def dive(master: Any, args: argparse.Namespace, boot_time: float) -> None:
    """Send the old 0xdfe target (ignored), then the documented one, and watch the depth."""
    set_target_depth(master, -args.depth, boot_time, OLD_DOC_TYPE_MASK)
    texts = collect(master, 1.0, ["STATUSTEXT"])
    emit("old_mask", type_mask=OLD_DOC_TYPE_MASK,
         statustexts=[t.text for t in texts])  # fmt: skip
    set_target_depth(master, -args.depth, boot_time, DOC_TYPE_MASK)
    samples: list[tuple[float, float]] = []
    deadline = time.monotonic() + args.wall_budget
    while time.monotonic() < deadline:
        msg = master.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=0.5)
        if msg is None:
            continue
        t, depth = msg.time_boot_ms * 1e-3, -msg.relative_alt * 1e-3
        samples.append((round(t, 2), round(depth, 3)))
        if samples[0][0] + args.sim_seconds <= t:
            break
    target = master.recv_match(type="POSITION_TARGET_GLOBAL_INT", blocking=True, timeout=2)
    emit("dive", depth_target=args.depth, samples=samples,
         position_target_alt=None if target is None else target.alt,
         mode=master.flightmode)  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--url", required=True)
    ap.add_argument("--depth", type=float, default=3.0)
    ap.add_argument("--sim-seconds", type=float, default=60.0)
    ap.add_argument("--wall-budget", type=float, default=30.0)
    args = ap.parse_args()
    master = mavutil.mavlink_connection(args.url, source_system=255)
    boot_time = time.time()
    hb = master.wait_heartbeat(timeout=WALL_TIMEOUT_S)
    if hb is None:
        emit("heartbeat", error=f"no HEARTBEAT within {WALL_TIMEOUT_S} s")
        return 1
    emit("heartbeat", type=hb.type, autopilot=hb.autopilot, base_mode=hb.base_mode,
         custom_mode=hb.custom_mode, target_system=master.target_system,
         target_component=master.target_component, flightmode=master.flightmode)  # fmt: skip
    emit("mode_mapping", mapping=master.mode_mapping())
    master.arducopter_arm()
    emit("arm", armed=wait_armed(master), motors_armed=master.motors_armed())
    emit("set_mode", mode="ALT_HOLD", ok=wait_mode(master, "ALT_HOLD"),
         flightmode=master.flightmode)  # fmt: skip
    master.mav.command_long_send(master.target_system, master.target_component,
                                 mavutil.mavlink.MAV_CMD_DO_CHANGE_SPEED, 0,
                                 1, SPEED_M_S, -1, 0, 0, 0, 0)  # fmt: skip
    ack = master.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
    emit("speed", result=None if ack is None else ack.result)
    dive(master, args, boot_time)
    master.arducopter_disarm()
    deadline = time.monotonic() + WALL_TIMEOUT_S
    while master.motors_armed() and time.monotonic() < deadline:
        master.wait_heartbeat(timeout=2)
    emit("disarm", motors_armed=master.motors_armed())
    emit("done")
    return 0


if __name__ == "__main__":
    sys.exit(main())
