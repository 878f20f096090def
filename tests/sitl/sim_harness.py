"""An in-process MAVLink vehicle with a capturing link (no sockets): send, step, read replies."""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

import autopilot as ap
from sitl.core import SimConfig, Simulation
from sitl.geo import Home
from sitl.mavlink.addressing import Ids
from sitl.mavlink.encoders import ENCODERS
from sitl.mavlink.link import Link, LinkSet
from sitl.mavlink.streams import StreamTable
from sitl.mavlink.vehicle import MavlinkVehicle
from sitl.ocean import load_environment
from sitl.pacing import Pacing
from sitl.plant import load_vehicle
from sitl.vehicle.battery import load_battery

HOME = Home(lat_deg=33.81, lon_deg=-118.39, alt_m=0.0, heading=0.0)
GCS = (255, 190)


class _Capture:
    """Stands in for a UdpEndpoint: parses what the vehicle sends."""

    def __init__(self) -> None:
        self.parser = mavlink.MAVLink(None)
        self.received: list[Any] = []
        self.default_peer = None
        self.spec = type("Spec", (), {"url": "capture"})()

    def send(self, data: bytes, addr: Any) -> None:
        self.received.extend(self.parser.parse_buffer(data) or [])

    def receive(self) -> list[Any]:
        return []

    def close(self) -> None:
        pass


class Harness:
    def __init__(self, *, script: Any = (), environment: str | None = None, seed: int = 0) -> None:
        self.model = load_vehicle()
        ids = Ids(1, 1)
        links = LinkSet([], ids=ids, dt=0.01, available=set(ENCODERS))
        self.cap = _Capture()
        self.link = Link(
            self.cap,  # type: ignore[arg-type]
            ("127.0.0.1", 1),
            ids=ids,
            streams=StreamTable(0.01, available=set(ENCODERS)),
        )
        links.links.append(self.link)
        core = Simulation(SimConfig(home=HOME), model=self.model, gains=ap.load_gains(),
                          battery=load_battery(),
                          environment=environment and load_environment(environment),
                          seed=seed)  # fmt: skip
        self.sim = MavlinkVehicle(core, links=links, ids=ids, pacing=Pacing(speedup=float("inf")),
                                  script=script)  # fmt: skip
        self.core = core
        self.gcs = mavlink.MAVLink(None, srcSystem=GCS[0], srcComponent=GCS[1])

    def feed(self, msg: Any) -> None:
        """Deliver a message as if it came over the wire, applied at the next boundary."""
        parsed = mavlink.MAVLink(None).parse_buffer(msg.pack(self.gcs))[0]
        self.sim._handle(self.link, parsed)

    def run(self, seconds: float) -> None:
        for _ in range(round(seconds / self.sim.dt)):
            self.sim.step()

    def take(self, kind: str | None = None) -> list[Any]:
        out = [m for m in self.cap.received if kind is None or m.get_type() == kind]
        self.cap.received = [m for m in self.cap.received if m not in out]
        return out

    def command(self, command: int, *params: float, target: tuple[int, int] = (1, 1)) -> Any:
        p = list(params) + [0.0] * (7 - len(params))
        self.take()
        self.feed(mavlink.MAVLink_command_long_message(target[0], target[1], command, 0, *p))
        acks = self.take("COMMAND_ACK")
        assert len(acks) <= 1, f"want one COMMAND_ACK got {len(acks)}"
        return acks[0] if acks else None


def flying(seconds: float) -> Harness:
    """A harness armed in GUIDED at 1500 rpm toward 5 m depth, after ``seconds`` of flight."""
    h = Harness()
    h.core.arm()
    h.core.set_mode("GUIDED")
    h.core.set_rpm(1500)
    h.core.set_depth(5.0)
    h.run(seconds)
    return h
