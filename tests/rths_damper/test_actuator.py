"""Servo-hydraulic actuator model and delay compensation."""

import math

import numpy as np
import pytest

from rths_damper.actuator import ServoActuator
from rths_damper.config import ActuatorConfig

DT = 1.0 / 1024.0


def track(cfg, f_hz, amplitude=1e-3, seconds=4.0):
    a = ServoActuator(1, DT, cfg)
    w = 2 * math.pi * f_hz
    n = int(seconds / DT)
    xd = np.empty(n)
    xm = np.empty(n)
    for k in range(n):
        t = (k + 1) * DT
        x, v = np.array([amplitude * math.sin(w * t)]), np.array([amplitude * w * math.cos(w * t)])
        xm[k] = a.advance(a.compensate(x, v), v)[0][0]
        xd[k] = x[0]
    return xd, xm


def test_dc_gain_one_and_step_delayed():
    cfg = ActuatorConfig()
    a = ServoActuator(1, DT, cfg)
    xs = [a.advance(np.array([1e-3]), np.array([0.0]))[0][0] for _ in range(2048)]
    assert xs[-1] == pytest.approx(1e-3, rel=1e-9)
    d = int(cfg.delay_s / DT)  # whole steps of pure delay: no motion yet
    assert np.all(np.abs(xs[:d]) < 1e-15)
    assert abs(xs[d + 5]) > 0


def test_lag_of_uncompensated_actuator_matches_model():
    cfg = ActuatorConfig(compensation="none")
    f = 0.5
    xd, xm = track(cfg, f)
    w = 2 * math.pi * f
    t = (np.arange(len(xd)) + 1) * DT
    last = slice(-2048, None)
    # phase of the measured motion by projection on sin/cos over the last cycle
    s, c = np.sin(w * t[last]), np.cos(w * t[last])
    phase = math.atan2(-(xm[last] @ c), xm[last] @ s)
    # the command of step k is due at the end of step k: an ideal plant has zero lag here
    assert phase / w == pytest.approx(cfg.lag_s, rel=0.03)


@pytest.mark.parametrize("comp", ["inverse", "velocity"])
def test_compensation_reduces_tracking_error(comp):
    for f in (0.5, 2.0):
        xd0, xm0 = track(ActuatorConfig(compensation="none"), f)
        xd1, xm1 = track(ActuatorConfig(compensation=comp), f)
        e0 = np.sqrt(np.mean((xm0[-2048:] - xd0[-2048:]) ** 2))
        e1 = np.sqrt(np.mean((xm1[-2048:] - xd1[-2048:]) ** 2))
        assert e1 < e0 / 8, (comp, f, e0, e1)


def test_inverse_compensation_formula():
    cfg = ActuatorConfig()
    a = ServoActuator(1, DT, cfg)
    alpha = 1 + cfg.lag_s / DT
    assert a.alpha == pytest.approx(alpha)
    a.compensate(np.array([1.0]), np.array([0.0]))
    out = a.compensate(np.array([2.0]), np.array([0.0]))
    assert out[0] == pytest.approx(alpha * 2.0 - (alpha - 1) * 1.0)


def test_ideal_model_imposes_the_command():
    a = ServoActuator(2, DT, ActuatorConfig(model="ideal"))
    x, v = a.advance(a.compensate(np.array([1e-3, -2e-3]), np.array([0.1, 0.2])), np.array([0.1, 0.2]))
    np.testing.assert_array_equal(x, [1e-3, -2e-3])
    np.testing.assert_array_equal(v, [0.1, 0.2])


def test_hold_stops_at_present_position():
    a = ServoActuator(2, DT)
    for k in range(300):
        x = np.array([1e-4 * k, 1e-4 * k])
        a.advance(a.compensate(x, np.full(2, 0.1)), np.full(2, 0.1))
    held = a.position.copy()
    a.hold(np.array([True, False]))
    for k in range(300, 1300):
        x = np.array([1e-4 * k, 1e-4 * k])
        a.advance(a.compensate(x, np.full(2, 0.1)), np.full(2, 0.1), hold=np.array([True, False]))
    assert abs(a.position[0] - held[0]) < 1e-9  # settles back to the hold point
    assert abs(a.velocity[0]) < 1e-6
    assert a.position[1] > 0.1  # the other one kept moving
