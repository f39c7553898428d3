"""Hyperbolic-tangent damper: Table 1 in SI, the current clip, closed-form cases, convergence."""

import math

import numpy as np
import pytest

from rths_damper.config import DamperConfig
from rths_damper.mr_damper import (TABLE1, TanhDamper, damper_force_from_motion,
                                   table1_parameters)

DT = 1.0 / 1024.0


def ramped_sine(amplitude_m, frequency_hz, cycles, dt=DT):
    """Sine from rest (half-cosine amplitude envelope over the first cycle): t, x, xdot."""
    n = int(round(cycles / (frequency_hz * dt)))
    t = np.arange(n + 1) * dt
    T = 1.0 / frequency_hz
    w = 2 * np.pi * frequency_hz
    r = np.where(t < T, 0.5 * (1 - np.cos(np.pi * t / T)), 1.0)
    rd = np.where(t < T, 0.5 * np.pi / T * np.sin(np.pi * t / T), 0.0)
    return t, amplitude_m * r * np.sin(w * t), amplitude_m * (rd * np.sin(w * t) + r * w * np.cos(w * t))


def loops(currents, amplitude_m=2.54e-3, frequency_hz=0.5, cycles=2, config=None):
    """Forces along the ramped sine for each current; (x, F, last-cycle slice)."""
    t, x, xd = ramped_sine(amplitude_m, frequency_hz, cycles)
    cur = np.asarray(currents, float)
    n = len(cur)
    F = damper_force_from_motion(np.repeat(x[:, None], n, 1), np.repeat(xd[:, None], n, 1),
                                 cur[None, :], DT, config)
    per = int(round(1 / (frequency_hz * DT)))
    return x, F, slice(len(t) - per - 1, len(t))


def energy(x, F, sl):
    f = F[sl]
    return np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x[sl])[:, None], axis=0)


def test_table1_at_1A_by_hand():
    # Table 1 evaluated by hand at i = 1 A (sum of the coefficients), then converted:
    # kN/mm -> 1e6 N/m, kN*s/mm -> 1e6 N*s/m, kN*s^2/mm -> 1e6 kg, kN -> 1e3 N, mm/s -> 1e-3 m/s
    p = table1_parameters(1.0)
    assert p.k0 == pytest.approx((0.10 - 1.00 + 1.30 + 2.30 + 6.20) * 1e-4 * 1e6)  # 890 N/m
    assert p.k0 == pytest.approx(890.0)
    assert p.k1 == pytest.approx(65.13e6)
    assert p.c0 == pytest.approx(0.2683e6)
    assert p.c1 == pytest.approx(0.1019e6)
    assert p.m0 == pytest.approx(1820.0)
    assert p.f0 == pytest.approx(138.08e3)
    assert p.Vref == pytest.approx(8.1e-3)


def test_table1_at_2A_by_hand():
    p = table1_parameters(2.0)
    i = 2.0
    assert p.f0 == pytest.approx((2.24 * i**4 - 15.12 * i**3 + 4.12 * i**2 + 139.34 * i + 7.5) * 1e3)
    assert p.Vref == pytest.approx((-0.11 * 16 + 1.23 * 8 - 5.57 * 4 + 11.79 * 2 + 0.76) * 1e-3)
    assert p.m0 == pytest.approx((0.16 * 16 - 1.62 * 8 + 5.48 * 4 - 7.05 * 2 + 4.85) * 1e-3 * 1e6)


def test_parameters_positive_and_f0_vref_rising_on_fitted_range():
    i = np.linspace(0, 2.5, 251)
    p = table1_parameters(i)
    for name in TABLE1:
        assert np.all(getattr(p, name) > 0), name
    assert np.all(np.diff(p.f0) > 0)
    assert np.all(np.diff(p.Vref) > 0)


def test_polynomials_only_see_clipped_absolute_current():
    hi, top = table1_parameters(7.5), table1_parameters(2.5)
    neg, one = table1_parameters(-1.0), table1_parameters(1.0)
    for name in TABLE1:
        assert getattr(hi, name) == getattr(top, name)
        assert getattr(neg, name) == getattr(one, name)
    # unclipped, the polynomials would turn: k0 < 0 near 3.8 A, f0 ~ 2000 kN at 7.5 A (errata 3)
    f0_raw = np.polyval(TABLE1["f0"][0], 7.5) * 1e3
    assert f0_raw > 1.5e6 and hi.f0 < 0.25e6


def test_m0_literal_kg_puts_internal_mode_near_17_7_kHz():
    p = table1_parameters(0.0, DamperConfig(m0_unit="kg"))
    assert math.sqrt(p.k1 / p.m0) / (2 * math.pi) == pytest.approx(17.7e3, rel=0.01)
    q = table1_parameters(0.0)
    assert 10.0 < math.sqrt(q.k1 / q.m0) / (2 * math.pi) < 25.0


@pytest.mark.parametrize("current, v", [(0.0, 0.02), (1.0, 0.04), (2.5, 0.05)])
def test_constant_velocity_steady_force_closed_form(current, v):
    # At constant rod velocity V the internal mass moves with the rod and
    #   f = k0 x0 + c0 V + f0 tanh(V / Vref)            (m0 x0ddot = 0, x0dot = V)
    n = 1024
    t = np.arange(n + 1) * DT
    x, xd = v * t, np.full_like(t, v)
    d = TanhDamper(1, DT)
    for k in range(1, n + 1):
        f = d.advance(x[k - 1], xd[k - 1], x[k], xd[k], np.array([current]))[0]
    p = table1_parameters(current)
    expected = p.k0 * d.x0[0] + p.c0 * v + p.f0 * math.tanh(v / p.Vref)
    assert f == pytest.approx(expected, rel=1e-5)
    assert d.v0[0] == pytest.approx(v, rel=1e-4)  # k0 x0 grows: x0dot lags V by ~k0/k1


def test_force_is_tension_when_elongating():
    d = TanhDamper(1, DT)
    f = d.advance(0.0, 0.0, 1e-5, 0.01, np.array([1.0]))
    assert f[0] > 0
    d.reset()
    assert d.advance(0.0, 0.0, -1e-5, -0.01, np.array([1.0]))[0] < 0


@pytest.mark.parametrize("amplitude_m", [2.54e-3, 25.4e-3])
def test_halving_the_step_changes_peak_forces_below_1e_4(amplitude_m):
    currents = [0.0, 0.5, 1.0, 2.0, 2.5]
    cfg = DamperConfig()
    peaks = []
    for ns in (cfg.substeps, 2 * cfg.substeps, 8 * cfg.substeps):
        _, F, sl = loops(currents, amplitude_m, config=DamperConfig(substeps=ns))
        peaks.append(np.abs(F[sl]).max(axis=0))
    assert np.all(np.abs(peaks[1] / peaks[0] - 1) < 1e-4)
    # and the default is within 1e-4 of an 8x finer solution
    assert np.all(np.abs(peaks[0] / peaks[2] - 1) < 1e-4)


def test_explicit_single_step_is_wrong_at_high_current_errata_4():
    # forward Euler and RK4 with one step per 1/1024 s settle on a wrong but finite force
    _, F_ref, sl = loops([2.5], config=DamperConfig(substeps=8))
    ref = np.abs(F_ref[sl]).max()
    for scheme in ("rk4", "forward-euler"):
        _, F, _ = loops([2.5], config=DamperConfig(scheme=scheme, substeps=1))
        assert np.all(np.isfinite(F))
        assert abs(np.abs(F[sl]).max() / ref - 1) > 0.1, scheme


def test_ros2_stays_bounded_when_very_stiff():
    # literal-kg m0: internal mode ~17.7 kHz, eigenvalue x step >> 100; L-stable ROS2 must not blow up
    _, F, sl = loops([0.0, 2.5], config=DamperConfig(m0_unit="kg", substeps=1))
    assert np.all(np.isfinite(F))
    assert np.abs(F).max() < 1e6


def test_energy_per_cycle_positive_and_increasing_with_current():
    # report's current set at Figure 5(a) conditions (2.54 mm, 0.5 Hz)
    x, F, sl = loops([0.0, 0.5, 1.0, 2.0, 2.5])
    E = energy(x, F, sl)
    assert np.all(E > 0)
    assert np.all(np.diff(E) > 0)
    # a fine grid at a larger amplitude (5 mm)
    x, F, sl = loops(np.linspace(0, 2.5, 11), amplitude_m=5e-3)
    E = energy(x, F, sl)
    assert np.all(E > 0) and np.all(np.diff(E) > 0)


def test_energy_is_flat_above_2A_at_low_amplitude():
    # Table 1 at 2.54 mm: the loop area saturates above ~2 A (within 0.05 %); not strictly monotone
    x, F, sl = loops(np.linspace(2.0, 2.5, 5))
    E = energy(x, F, sl)
    assert np.ptp(E) / E.mean() < 5e-4


def test_reset_at_position_is_static_equilibrium():
    d = TanhDamper(2, DT)
    d.reset(np.array([1e-3, -2e-3]), np.array([0.0, 2.5]))
    f0 = d.force.copy()
    f = d.advance(d.x0 * 0 + np.array([1e-3, -2e-3]), 0.0, np.array([1e-3, -2e-3]), 0.0,
                  np.array([0.0, 2.5]))
    np.testing.assert_allclose(f, f0, rtol=1e-9)
    p = table1_parameters(np.array([0.0, 2.5]))
    np.testing.assert_allclose(f0, p.k0 * p.k1 / (p.k0 + p.k1) * np.array([1e-3, -2e-3]))
