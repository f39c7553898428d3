"""Plant: the ARCHITECTURE API, interlocks, rejection of non-finite commands, physical limits."""

import math

import numpy as np
import pytest

from rths_damper.config import PlantConfig
from rths_damper.plant import (NOTE_CLIPPED, NOTE_SEQUENCE, STATUS_INTERLOCK, STATUS_OK,
                               STATUS_REJECTED, TRIP_FORCE, TRIP_NONFINITE, TRIP_OTHER,
                               TRIP_REQUESTED, TRIP_STROKE, TRIP_VELOCITY, Plant,
                               PlantMeasurement, flag_names)

DT = 1.0 / 1024.0


def sine(k, amplitude=2.54e-3, f=0.5):
    """Ramped sine command of step k (due at t = (k+1) dt): x, v."""
    t = (k + 1) * DT
    T = 1 / f
    w = 2 * math.pi * f
    r = 0.5 * (1 - math.cos(math.pi * t / T)) if t < T else 1.0
    rd = 0.5 * math.pi / T * math.sin(math.pi * t / T) if t < T else 0.0
    return amplitude * r * math.sin(w * t), amplitude * (rd * math.sin(w * t) + r * w * math.cos(w * t))


def drive(plant, n_steps, current=2.5, k0=0, amplitude=2.54e-3):
    ms = []
    for k in range(k0, k0 + n_steps):
        x, v = sine(k, amplitude)
        ms.append(plant.step(k, x, v, current_cmd=current))
    return ms


def test_step_api_shapes_and_sign():
    p = Plant(PlantConfig(), 3, DT)
    m = p.step(0, np.zeros(3), np.zeros(3), current_cmd=np.array([0.0, 1.0, 2.5]))
    assert isinstance(m, PlantMeasurement)
    for a in (m.force, m.displacement, m.current):
        assert a.shape == (3,) and a.dtype == float
    assert m.status.codes.dtype == np.uint8 and list(m.status.codes) == [STATUS_OK] * 3
    assert not m.status.tripped
    ms = drive(p, 200, current=1.0, k0=1)
    # elongating (the first quarter cycle): tension, positive force
    assert all(mm.force[1] > 0 for mm in ms[20:200])
    assert ms[-1].displacement[0] == pytest.approx(sine(200)[0], rel=0.05)
    # returned arrays are copies
    ms[-1].force[:] = 1e9
    assert p.step(201, 0.0, 0.0).force[0] < 1e9


def test_held_amplifier_command_and_both_commands_error():
    p = Plant(PlantConfig(), 1, DT)
    for k in range(2048):
        m = p.step(k, 0.0, 0.0, current_cmd=2.0 if k == 0 else None)
    assert m.current[0] == pytest.approx(2.0, rel=1e-6)
    with pytest.raises(ValueError, match="not both"):
        p.step(2048, 0.0, 0.0, current_cmd=1.0, voltage_cmd=1.0)
    q = Plant(PlantConfig(), 1, DT)
    for k in range(2048):
        m = q.step(k, 0.0, 0.0, voltage_cmd=1.0)
    assert m.current[0] == pytest.approx(1.5, rel=1e-6)  # 1.5 A/V


def test_overdrive_command_clipped_and_noted():
    p = Plant(PlantConfig(), 2, DT)
    m = p.step(0, 0.0, 0.0, current_cmd=np.array([9.0, 1.0]))
    assert m.status.flags[0] & NOTE_CLIPPED and not m.status.flags[1] & NOTE_CLIPPED
    assert not m.status.tripped


def test_polynomials_use_clipped_coil_current_not_the_command():
    # coils brought to steady 7.5 A and 2.5 A at rest; then the same motion gives the same forces
    p = Plant(PlantConfig(), 2, DT)
    cur = np.array([7.5, 2.5])
    for k in range(3072):
        p.step(k, 0.0, 0.0, current_cmd=cur)
    np.testing.assert_allclose(p.coil.current, cur, rtol=1e-9)
    F = np.array([p.step(k, *sine(k - 3072), current_cmd=cur).force for k in range(3072, 3072 + 2048)])
    np.testing.assert_allclose(F[:, 0], F[:, 1], rtol=1e-12, atol=1e-9)
    assert np.abs(F).max() > 50e3


@pytest.mark.parametrize("which", ["displacement", "velocity", "current", "voltage"])
@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_nonfinite_commands_rejected_into_safe_state(which, bad):
    p = Plant(PlantConfig(), 2, DT)
    drive(p, 200, current=2.0)
    x_at = p.actuator.position.copy()
    x, v = sine(200)
    cmd = {"displacement": np.array([x, x]), "velocity": np.array([v, v]),
           "current": np.array([2.0, 2.0]), "voltage": np.array([1.0, 1.0])}
    cmd[which][1] = bad
    amp = {"current_cmd": cmd["current"]} if which != "voltage" else {"voltage_cmd": cmd["voltage"]}
    m = p.step(200, cmd["displacement"], cmd["velocity"], **amp)
    assert m.status.tripped
    assert m.status.codes[1] == STATUS_REJECTED and m.status.flags[1] & TRIP_NONFINITE
    assert m.status.codes[0] == STATUS_INTERLOCK and m.status.flags[0] & TRIP_OTHER
    assert np.all(np.isfinite(m.force)) and np.all(np.isfinite(m.displacement))
    # latched: later finite commands are ignored; the plant holds and the current goes to 0 A
    for k in range(201, 600):
        x, v = sine(k)
        m = p.step(k, x, v, current_cmd=2.5)
    assert np.all(m.current == 0.0)
    assert np.all(np.abs(m.displacement - x_at) < 1e-4)  # holds (within the stopping distance)
    assert np.all(np.abs(p.actuator.velocity) < 1e-9)
    assert "nonfinite_command" in flag_names(int(m.status.flags[1]))
    # reset clears it
    p.reset()
    m = p.step(0, 0.0, 0.0, current_cmd=1.0)
    assert not m.status.tripped and p.k_next == 1


def trip_run(config, commands, n=2):
    p = Plant(config, n, DT)
    last = None
    for k, (x, v, i) in enumerate(commands):
        last = p.step(k, x, v, current_cmd=i)
        if last.status.tripped:
            return p, k, last
    return p, None, last


def test_stroke_interlock():
    cfg = PlantConfig().replace(limits={"stroke_m": 0.004})
    cmds = [(np.array([1e-5 * k, 0.0]), np.array([0.01, 0.0]), 1.0) for k in range(1000)]
    p, k, m = trip_run(cfg, cmds)
    assert k is not None and m.status.flags[0] & TRIP_STROKE
    assert 1e-5 * k > 0.004 - 1e-3  # tripped near the limit (the compensated command leads)
    assert m.status.codes[0] == STATUS_INTERLOCK and m.status.codes[1] == STATUS_INTERLOCK
    held = p.actuator.position.copy()
    for kk in range(k + 1, k + 600):
        m = p.step(kk, 0.01, 0.0, current_cmd=2.5)
    assert np.all(m.current == 0.0)
    assert np.all(np.abs(m.displacement - held) < 1e-4)
    assert any("stroke" in s for s in m.status.messages)


def test_stroke_limit_default_292mm():
    cfg = PlantConfig().replace(actuator={"compensation": "none"})
    # a jump from rest also trips the velocity limit; only the stroke flag is looked at here
    assert not Plant(cfg, 1, DT).step(0, 0.2915, 0.0).status.flags[0] & TRIP_STROKE
    assert Plant(cfg, 1, DT).step(0, 0.2925, 0.0).status.flags[0] & TRIP_STROKE
    assert Plant(cfg, 1, DT).step(0, -0.2925, 0.0).status.flags[0] & TRIP_STROKE


def test_velocity_interlock_on_command_and_on_jump():
    p, k, m = trip_run(PlantConfig(), [(0.0, np.array([0.0, 0.6]), 0.0)])
    assert k == 0 and m.status.flags[1] & TRIP_VELOCITY
    p, k, m = trip_run(PlantConfig(), [(0.0, 0.0, 0.0), (np.array([0.0, 0.01]), 0.0, 0.0)])
    assert k == 1 and m.status.flags[1] & TRIP_VELOCITY  # 10 mm in one step = 10 m/s


def test_force_interlock_and_scope_damper():
    cfg = PlantConfig().replace(limits={"force_N": 50e3, "interlock_scope": "damper"})
    p = Plant(cfg, 2, DT)
    tripped_at = None
    for k in range(4096):
        x, v = sine(k)
        m = p.step(k, x, v, current_cmd=np.array([2.5, 0.0]))
        if m.status.tripped and tripped_at is None:
            tripped_at = k
            assert abs(m.force[0]) > 50e3
    assert tripped_at is not None
    assert m.status.flags[0] & TRIP_FORCE and m.status.codes[1] == STATUS_OK
    assert m.current[0] == 0.0 and abs(p.actuator.velocity[0]) < 1e-9
    assert abs(m.displacement[1] - sine(4095)[0]) < 1e-4  # the other damper kept following


def test_safe_state_on_request():
    p = Plant(PlantConfig(), 2, DT)
    drive(p, 500)
    st = p.safe_state("operator stop")
    assert st.tripped and np.all(st.flags & TRIP_REQUESTED)
    m = drive(p, 500, k0=500)[-1]
    assert np.all(m.current == 0.0) and np.all(m.status.codes == STATUS_INTERLOCK)
    assert any("operator stop" in s for s in m.status.messages)


def test_step_sequence_noted():
    p = Plant(PlantConfig(), 1, DT)
    p.step(0, 0.0, 0.0)
    m = p.step(5, 0.0, 0.0)
    assert m.status.flags[0] & NOTE_SEQUENCE and not m.status.tripped
    assert not (p.step(6, 0.0, 0.0).status.flags[0] & NOTE_SEQUENCE)


def test_current_and_force_within_physical_limits():
    # random bridge-like motion (|v| <= ~12 mm/s) and random amplifier commands incl. over/back-drive
    rng = np.random.default_rng(3)
    n = 6
    p = Plant(PlantConfig(), n, DT)
    amps = rng.uniform(1e-3, 4e-3, n)
    freqs = rng.uniform(0.3, 0.5, n)
    cmd = np.zeros(n)
    fmax = 0.0
    for k in range(4096):
        if k % 64 == 0:
            cmd = rng.choice([-7.5, 0.0, 1.0, 2.5, 7.5], n)
        t = (k + 1) * DT
        r = min(1.0, t)
        x = amps * r * np.sin(2 * np.pi * freqs * t)
        v = amps * (r * 2 * np.pi * freqs * np.cos(2 * np.pi * freqs * t) + (t < 1) * np.sin(2 * np.pi * freqs * t))
        m = p.step(k, x, v, current_cmd=cmd)
        assert not m.status.tripped
        assert np.all(np.abs(m.current) <= 7.5 + 1e-9)
        fmax = max(fmax, np.abs(m.force).max())
    # the largest force the fitted model can make at these velocities: f0 + (c0 + c1) v + k0 x
    from rths_damper.mr_damper import table1_parameters
    pp = table1_parameters(np.linspace(0, 2.5, 26))
    vmax = np.max(amps * (2 * np.pi * freqs + 1))
    bound = pp.f0.max() + (pp.c0 + pp.c1).max() * vmax + pp.k0.max() * amps.max()
    assert 0 < fmax < bound


def test_halving_damper_step_inside_plant():
    peaks = []
    for ns in (2, 4):
        cfg = PlantConfig().replace(damper={"substeps": ns})
        p = Plant(cfg, 5, DT)
        cur = np.array([0.0, 0.5, 1.0, 2.0, 2.5])
        F = np.array([m.force for m in drive(p, 4096, current=cur)])
        peaks.append(np.abs(F[-2048:]).max(axis=0))
    assert np.all(np.abs(peaks[1] / peaks[0] - 1) < 1e-4)


def test_bad_construction():
    with pytest.raises(ValueError, match="n_dampers"):
        Plant(PlantConfig(), 0, DT)
    with pytest.raises(ValueError, match="dt"):
        Plant(PlantConfig(), 1, -1.0)


def test_scope_damper_keeps_checking_the_others():
    cfg = PlantConfig().replace(limits={"interlock_scope": "damper"})
    p = Plant(cfg, 2, DT)
    m = p.step(0, 0.0, np.array([0.0, 0.6]))  # damper 1 trips on velocity
    assert m.status.codes[1] == STATUS_INTERLOCK and m.status.codes[0] == STATUS_OK
    m = p.step(1, 0.0, np.array([0.0, 0.0]))
    assert m.status.codes[0] == STATUS_OK
    m = p.step(2, 0.0, np.array([0.7, 0.0]))  # now damper 0 trips too
    assert m.status.flags[0] & TRIP_VELOCITY and not m.status.flags[0] & TRIP_OTHER


def test_wrong_command_shape_is_an_error():
    p = Plant(PlantConfig(), 3, DT)
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        p.step(0, np.zeros(2), 0.0)


def test_overdrive_and_backdrive_through_the_plant():
    # damper 0 plain 2.5 A, damper 1 over-driven at 7.5 A until its coil reaches 2.5 A
    p = Plant(PlantConfig(), 2, DT)
    reached = [None, None]
    for k in range(1024):
        cmd = np.array([2.5, 7.5 if p.coil.current[1] < 2.5 else 2.5])
        m = p.step(k, 0.0, 0.0, current_cmd=cmd)
        for j in range(2):
            if reached[j] is None and abs(m.current[j] - 2.5) <= 0.025:
                reached[j] = k
    assert reached[1] < reached[0]
    # back-drive: -5 V input (bipolar range) vs 0 V, from 2.5 A
    fall = [None, None]
    for k in range(1024, 2048):
        m = p.step(k, 0.0, 0.0, voltage_cmd=np.array([0.0, -5.0 if p.coil.current[1] > 0 else 0.0]))
        for j in range(2):
            if fall[j] is None and m.current[j] < 0.025:
                fall[j] = k
    assert fall[1] < fall[0]
    # the back-driven coil may cross zero by at most one step at full reverse voltage, then returns
    assert m.current[1] > -75.0 / 5.0 * DT and abs(m.current[1]) < 1e-4
