from __future__ import annotations

from collections.abc import Iterator

import pytest

from ground.vehicle import Vehicle
from tests.ground.fake_vehicle import FakeVehicle


@pytest.fixture
def fake() -> Iterator[tuple[Vehicle, FakeVehicle]]:
    """A Vehicle connected to a fresh fake vehicle on an ephemeral loopback port."""
    vehicle = Vehicle.listen("udpin:127.0.0.1:0", ack_timeout_s=1.5)
    assert vehicle.local_port
    with FakeVehicle(vehicle.local_port) as fv:
        try:
            vehicle.wait(timeout_s=5)
            yield vehicle, fv
        finally:
            vehicle.close()
