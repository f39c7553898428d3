"""Amplifier + coil: finite current rise, over-/back-driving, the voltage limit, disable."""

import numpy as np
import pytest
from scipy.integrate import quad

from rths_damper.amplifier import AmplifierCoil, inductance
from rths_damper.config import AmplifierConfig, CoilConfig

DT = 1.0 / 1024.0
R, VMAX = 4.8, 75.0


def run(policy, n_steps=1024, i0=0.0, amp=None, coil=None):
    """Drive one coil with target = policy(i); return currents after each step."""
    c = AmplifierCoil(1, DT, amp, coil)
    c.current[:] = i0
    out = np.empty(n_steps)
    for k in range(n_steps):
        out[k] = c.advance(np.array([policy(c.current[0])]))[0]
    return out


def first_within(i, target, tol=0.01):
    k = np.flatnonzero(np.abs(i - target) <= tol * abs(target))
    return k[0] if len(k) else None


def test_inductance_interpolation_positive_bounded():
    assert inductance(1.0) == pytest.approx(5.0)
    assert inductance(2.0) == pytest.approx(3.0)
    assert inductance(1.5) == pytest.approx(4.0)
    assert inductance(0.0) == pytest.approx(5.0) and inductance(7.5) == pytest.approx(3.0)
    assert inductance(-1.5) == pytest.approx(4.0)
    i = np.random.default_rng(0).uniform(-20, 20, 1000)
    L = inductance(i)
    assert np.all(L >= 3.0) and np.all(L <= 5.0)
    c = AmplifierCoil(1, DT)
    np.testing.assert_allclose(c.inductance(i), L)
    coil3 = CoilConfig(inductance_points=((0.0, 6.0), (1.0, 5.0), (2.0, 3.0)))
    c3 = AmplifierCoil(1, DT, coil=coil3)
    np.testing.assert_allclose(c3.inductance(np.array([0.5, 3.0])), [5.5, 3.0])


@pytest.mark.parametrize("target", [0.5, 1.0, 2.5, 7.5])
def test_steady_state_current_equals_target(target):
    i = run(lambda _: target, n_steps=4096)
    assert i[-1] == pytest.approx(target, rel=1e-6)


def test_overdriven_faster_than_plain_but_not_faster_than_voltage_limit():
    target = 2.5
    plain = run(lambda _: target)
    over = run(lambda i: 7.5 if i < target else target)
    k_plain, k_over = first_within(plain, target), first_within(over, target)
    assert k_over is not None and k_plain is not None
    assert k_over < k_plain
    # closed form: at +V_max all the way, t = int_0^2.5 L(i) / (V_max - R i) di
    t_min = quad(lambda i: float(inductance(i)) / (VMAX - R * i), 0.0, target * 0.99, points=[1, 2])[0]
    assert (k_over + 1) * DT >= t_min - 1e-12
    assert (k_over + 1) * DT <= t_min + 2 * DT  # over-driving uses the full voltage
    # step by step: L(i) di/dt <= V_max - R i  (L is non-increasing in |i|, so L(i_{k+1}) bounds it)
    for i in (plain, over):
        i_prev = np.concatenate([[0.0], i[:-1]])
        rate = np.diff(np.concatenate([[0.0], i])) / DT
        assert np.all(rate * inductance(i) <= VMAX - R * i_prev + 1e-9)


def test_backdrive_discharges_faster_and_never_reverses_with_zero_target():
    natural_tau = 3.0 / R  # short-circuited coil: L/R with the smallest L of the range
    zero = run(lambda _: 0.0, i0=2.5)
    neg = run(lambda i: -7.5 if i > 0 else 0.0, i0=2.5)
    assert np.all(zero >= 0.0) and zero[-1] < 1e-3
    k_zero, k_neg = np.argmax(zero < 0.025), np.argmax(neg < 0.025)
    assert k_neg < k_zero
    assert (k_zero + 1) * DT < natural_tau * np.log(100.0)
    # reverse voltage never exceeds V_max: L di/dt >= -(V_max + R i)
    for i in (zero, neg):
        i_prev = np.concatenate([[2.5], i[:-1]])
        rate = np.diff(np.concatenate([[2.5], i])) / DT
        assert np.all(rate * inductance(i_prev) >= -(VMAX + R * i_prev) - 1e-9)


def test_disabled_amplifier_discharges_through_tvs_to_exactly_zero():
    c = AmplifierCoil(2, DT)
    c.current[:] = [2.5, -1.0]
    hist = []
    for _ in range(300):
        hist.append(c.advance(np.array([7.5, 7.5]), enabled=np.array([False, False])).copy())
    hist = np.array(hist)
    assert np.all(hist[:, 0] >= 0) and np.all(hist[:, 1] <= 0)
    assert np.all(hist[-1] == 0.0)
    # at -V_max from 2.5 A: t = int_0^2.5 L / (V_max + R i) di
    t_exact = quad(lambda i: float(inductance(i)) / (VMAX + R * i), 0.0, 2.5, points=[1, 2])[0]
    k0 = np.argmax(hist[:, 0] == 0.0)
    assert abs((k0 + 1) * DT - t_exact) < 2 * DT


def test_current_within_physical_limits_under_random_commands():
    rng = np.random.default_rng(1)
    c = AmplifierCoil(8, DT)
    for k in range(3000):
        if k % 50 == 0:
            cmd = rng.uniform(-20, 20, 8)
        tgt, _ = c.target_from_current(cmd)
        i = c.advance(tgt)
        assert np.all(np.abs(i) <= 7.5 + 1e-9)


def test_command_scaling_and_clipping():
    c = AmplifierCoil(3, DT)
    t, clipped = c.target_from_voltage(np.array([5.0, 2.0, 9.0]))
    np.testing.assert_allclose(t, [7.5, 3.0, 7.5])
    assert list(clipped) == [False, False, True]
    t, clipped = c.target_from_voltage(np.array([-9.0, 0.0, -2.0]))
    np.testing.assert_allclose(t, [-7.5, 0.0, -3.0])
    assert list(clipped) == [True, False, False]
    t, clipped = c.target_from_current(np.array([9.0, -9.0, 1.0]))
    np.testing.assert_allclose(t, [7.5, -7.5, 1.0])
    assert list(clipped) == [True, True, False]
    # a report-style 0-5 V input range: no negative targets
    c05 = AmplifierCoil(1, DT, AmplifierConfig(input_min_V=0.0))
    assert c05.target_from_voltage(np.array([-1.0]))[0][0] == 0.0


def test_voltage_limit_is_tvs_or_supply():
    assert AmplifierConfig().voltage_limit_V == 75.0
    assert AmplifierConfig(tvs_clamp_V=100.0).voltage_limit_V == 80.0
    assert AmplifierConfig(tvs_clamp_V=100.0, max_duty=0.5).voltage_limit_V == 40.0
    # a higher clamp lets the over-driven current rise faster
    slow = run(lambda i: 7.5 if i < 2.5 else 2.5)
    fast = run(lambda i: 7.5 if i < 2.5 else 2.5, amp=AmplifierConfig(tvs_clamp_V=100.0))
    assert first_within(fast, 2.5) < first_within(slow, 2.5)
