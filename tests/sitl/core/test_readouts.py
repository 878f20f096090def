"""sitl/core/readouts.py: the command acting now, decoded or read packed, headless."""

from __future__ import annotations

from sitl.core import simulation


def test_rpm_command_and_command_values_are_the_command_decoded_or_not():
    sim = simulation()

    def check(where: str) -> None:
        rpm, values = sim.rpm_command, sim.command_values  # first: it may still be packed
        cmd = sim.command
        assert rpm == cmd.n, f"{where}: want {cmd.n} rpm got {rpm} at t={sim.t}"
        want = (cmd.delta_s, cmd.delta_r, cmd.n)
        assert values == want, f"{where}: want {want} got {values} at t={sim.t}"
        assert sim.rpm_command == rpm, f"{where}: want the same once decoded"
        assert sim.command_values == values, f"{where}: want the same once decoded"

    check("disarmed")
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(1700)
    sim.set_depth(3.0)
    sim.step(50)
    assert sim.rpm_command != 0.0, "want a flying command"
    assert sim.command_values[0] != 0.0, "want a stern plane command in a dive"
    check("armed")
    sim.disarm()
    sim.arm()
    assert sim.motor_test(1, 900.0).ok
    sim.step(20)
    check("motor test")
    assert sim.rpm_command == 900.0
