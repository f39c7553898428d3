import numpy as np
import pytest

from ctrl_beam import beam_model
from rths_controller.clipped import BACKDRIVE, HOLD, OVERDRIVE
from rths_controller.config import ControllerConfig
from rths_controller.modes import make_controller

DT = 1.0 / 1024.0


@pytest.mark.parametrize("mode, current", [("passive-off", 0.0), ("passive-on", 2.5)])
def test_passive_modes_send_constant_current(beam, mode, current):
    ctl = make_controller(mode, ControllerConfig(), beam, 2, DT)
    rng = np.random.default_rng(0)
    out = np.array([ctl.step(k, rng.normal(0, 1e-5, 3), rng.normal(0, 1e4, 2)) for k in range(200)])
    assert out.shape == (200, 2)
    assert np.all(out == current)
    assert ctl.connected


def test_passive_currents_follow_the_config(beam):
    cfg = ControllerConfig.from_dict({"passive_on_current_A": 1.5, "passive_off_current_A": 0.25})
    assert make_controller("passive-on", cfg, beam, 2, DT).step(0, [0, 0, 0], [0, 0]).tolist() == [1.5, 1.5]
    assert make_controller("passive-off", cfg, beam, 2, DT).step(0, [0, 0, 0], [0, 0]).tolist() == [0.25, 0.25]


def test_uncontrolled_is_not_connected(beam):
    ctl = make_controller("uncontrolled", ControllerConfig(), beam, 2, DT)
    assert not ctl.connected
    assert ctl.step(0, [1e-5, 0, 0], [0, 0]).tolist() == [0.0, 0.0]


def test_semiactive_commands_are_the_clipped_levels_and_deterministic(beam):
    cfg = ControllerConfig()
    runs = []
    for _ in range(2):
        ctl = make_controller("semiactive", cfg, beam, 2, DT)
        rng = np.random.default_rng(5)
        out, acts = [], []
        for k in range(300):
            out.append(ctl.step(k, rng.normal(0, 2e-5, 3), rng.normal(0, 1e4, 2), rng.uniform(0, 3, 2)))
            acts.append(ctl.last_action.copy())
        runs.append((np.array(out), np.array(acts)))
    assert np.array_equal(runs[0][0], runs[1][0])
    out, acts = runs[0]
    assert np.all(np.isin(out[acts == OVERDRIVE], [cfg.max_current_A, cfg.hold_current_max_A]))
    assert np.all(out[acts == BACKDRIVE] == cfg.backdrive_current_A)
    assert np.all((out[acts == HOLD] >= 0) & (out[acts == HOLD] <= cfg.hold_current_max_A))
    assert {OVERDRIVE, BACKDRIVE} <= set(np.unique(acts).tolist())


def test_steps_must_be_consecutive(beam):
    ctl = make_controller("passive-on", ControllerConfig(), beam, 2, DT)
    ctl.step(0, [0, 0, 0], [0, 0])
    with pytest.raises(ValueError, match="got step 5, expected step 1"):
        ctl.step(5, [0, 0, 0], [0, 0])
    ctl.reset()
    ctl.step(0, [0, 0, 0], [0, 0])


def test_bad_mode_and_dt(beam):
    with pytest.raises(ValueError, match="controller.mode"):
        make_controller("active", ControllerConfig(), beam, 2, DT)
    with pytest.raises(ValueError, match="run.dt"):
        make_controller("passive-on", ControllerConfig(), beam, 2, 0.0)


def test_semiactive_refuses_sensors_outside_the_span():
    model = beam_model(ctrl=(-0.1, 0.5, 0.75))
    with pytest.raises(ValueError, match="strain.ctrl0 at x = -2.305 m lies outside the span"):
        make_controller("semiactive", ControllerConfig(), model, 2, DT)
