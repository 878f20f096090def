"""Step-response metrics on responses whose figures are known in closed form."""

import math

import numpy as np
import pytest

from autopilot.metrics import step_metrics

DT_S = 0.001
TIME_TOL_S = 2 * DT_S  # sampled crossings: within two samples
VALUE_TOL = 1e-9


def _second_order(zeta, wn, t):
    wd = wn * math.sqrt(1.0 - zeta * zeta)
    phi = math.acos(zeta)
    return 1.0 - np.exp(-zeta * wn * t) * np.sin(wd * t + phi) / math.sqrt(1.0 - zeta * zeta)


@pytest.mark.parametrize("scale", [2.0, -3.0])  # a step up and a step down
def test_underdamped_second_order_overshoot_and_settling(scale):
    zeta, wn = 0.5, 2.0
    t = np.arange(0.0, 30.0, DT_S)
    y = 10.0 + scale * _second_order(zeta, wn, t)
    m = step_metrics(t, y, start=10.0, target=10.0 + scale, band=0.02 * abs(scale),
                     steady_window=5.0)  # fmt: skip
    want_pct = 100.0 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta * zeta))  # 16.3 %
    assert m.overshoot_pct == pytest.approx(want_pct, rel=1e-4), (
        f"want overshoot {want_pct:.3f} % got {m.overshoot_pct:.3f} %"
    )
    assert m.overshoot == pytest.approx(want_pct / 100.0 * abs(scale), rel=1e-4)
    assert m.settled, f"want settled got settling time {m.settling_time}"
    assert 0.0 < m.settling_time < 4.6 / (zeta * wn) + 1.0, f"got {m.settling_time} s"
    # last sample outside the 2 % band: just before the envelope's last crossing
    y_after = y[t > m.settling_time + DT_S / 2]
    assert np.all(np.abs(y_after - (10.0 + scale)) <= m.band), "want inside the band after"
    assert abs(m.steady_error) < 1e-6 * abs(scale), f"want ~0 got {m.steady_error}"


def test_first_order_rise_time_is_tau_ln9():
    tau = 0.8
    t = np.arange(0.0, 20.0, DT_S)
    m = step_metrics(t, 1.0 - np.exp(-t / tau), start=0.0, target=1.0, band=0.02,
                     steady_window=1.0)  # fmt: skip
    want = tau * math.log(9.0)
    assert m.rise_time == pytest.approx(want, abs=TIME_TOL_S), f"want {want} got {m.rise_time}"
    assert m.overshoot == 0.0, f"want no overshoot got {m.overshoot}"
    want_settle = tau * math.log(1.0 / 0.02)
    assert m.settling_time == pytest.approx(want_settle, abs=TIME_TOL_S), (
        f"want {want_settle:.4f} s got {m.settling_time:.4f} s"
    )


def test_never_settled_is_inf_and_steady_error_uses_the_window():
    i = np.arange(1000)
    t = 1.0 + 0.01 * i  # the step at t = 1 s, 10 s of samples
    y = np.where(i < 900, 1.0, 0.5)  # settled at once, out of the band in the last second
    m = step_metrics(t, y, start=0.0, target=1.0, band=0.1, steady_window=1.0)
    assert m.settling_time == math.inf, f"want inf (never settled) got {m.settling_time}"
    assert not m.settled, "want settled False"
    assert m.steady_error == pytest.approx(-0.5, abs=VALUE_TOL), f"got {m.steady_error}"
    m2 = step_metrics(t, y, start=0.0, target=1.0, band=0.1, steady_window=4.0)
    want = (100 * -0.5) / 400  # the last 4 s: 300 samples at 0, 100 at -0.5
    assert m2.steady_error == pytest.approx(want, abs=VALUE_TOL), (
        f"want {want} got {m2.steady_error}"
    )


def test_already_inside_and_zero_step():
    t = np.arange(0.0, 1.0, 0.01)
    m = step_metrics(t, np.full(t.size, 2.0), start=2.0, target=2.0, band=0.1, steady_window=0.5)
    assert m.settling_time == 0.0, f"want 0 got {m.settling_time}"
    assert math.isnan(m.overshoot_pct), f"want NaN % for a zero step got {m.overshoot_pct}"
    assert math.isnan(m.rise_time), f"want NaN rise for a zero step got {m.rise_time}"


def test_settling_time_is_measured_from_t_step():
    t = np.arange(5.0, 8.0, 0.5)
    y = np.array([0.0, 0.5, 2.0, 1.0, 1.0, 1.0])
    m = step_metrics(t, y, start=0.0, target=1.0, band=0.1, steady_window=1.0, t_step=4.0)
    assert m.settling_time == pytest.approx(2.0), f"want 6 - 4 = 2 s got {m.settling_time}"
    assert m.overshoot == pytest.approx(1.0), f"want 1 got {m.overshoot}"


def test_rejects_empty_or_mismatched():
    with pytest.raises(ValueError, match="want equal"):
        step_metrics(np.zeros(3), np.zeros(2), start=0.0, target=1.0, band=0.1, steady_window=1)
