import numpy as np
import pytest

from rths_bridge.artifact import build_artifact
from rths_bridge.beam import build_beam
from rths_bridge.config import BeamConfig, DamperLayout, RunConfig
from rths_bridge.reference import simulate
from rths_system.closed_loop import run_closed_loop, step_loop
from rths_system.scenario import load_scenario


class ViscousLoop:
    """A stand-in for controller + plant with a known law: f[k] = c * velocity_cmd[k] (damper side)."""

    def __init__(self, c):
        self.c = c

    def step(self, k, strains, disp, vel, f_prev):
        assert strains.shape == (3,)
        return self.c * vel


def test_step_loop_matches_direct_simulation_with_brace():
    model, ex = build_beam(BeamConfig(modes=10, grid_points=11), dampers=DamperLayout(per_end=1),
                           run=RunConfig(duration=1.2))
    art = build_artifact(model, ex)
    kb = np.array(model.meta["k_brace_N_per_m"])
    c = 2e5
    f, y_on, names = step_loop(art, ViscousLoop(c), kb)
    iv = [model.output_names.index(f"damper{j}.elongation_rate") for j in range(2)]
    hist = {}

    def force(k, y):  # the velocity command is the bridge-point rate (InterfaceMap's default)
        hist[k] = c * y[iv]
        return hist[k]

    y_ref, f_ref = simulate(model, ex, force=force)
    assert np.allclose(f, f_ref, rtol=1e-9, atol=1e-9 * np.abs(f_ref).max())
    i_mid = names.index("midspan.displacement")
    assert np.allclose(y_on[:, i_mid], y_ref[:, model.output_names.index("midspan.displacement")], rtol=0,
                       atol=1e-10 * np.abs(y_ref).max())


def test_uncontrolled_run_is_the_truck_response(tmp_path, monkeypatch):
    monkeypatch.setenv("RTHS_CACHE_DIR", str(tmp_path))
    s = load_scenario(None, ["bridge.modes=8", "run.duration=0.6"])
    r = run_closed_loop(s, "uncontrolled")
    assert np.all(r.forces == 0)
    model, ex = build_beam(s.bridge, s.truck, s.dampers, s.run)
    y_ref, _ = simulate(model, ex)
    assert np.allclose(r.y, y_ref, rtol=0, atol=1e-12 * np.abs(y_ref).max())
    assert r.metrics()["control"] == "uncontrolled"


# ---------------------------------------------------------------- controlled modes (controller)
PURE = ["plant.actuator.model=ideal", "dampers.brace=false"]


def _scn(*extra):
    return load_scenario(None, ["bridge.modes=12", "bridge.grid_points=23", *extra])


def test_damper_loop_is_exactly_the_graph_calls_in_order(tmp_path, monkeypatch):
    """run_closed_loop == a hand-written loop of engine.step, controller.step, plant.step (the nodes' calls)."""
    from rths_bridge.convolution import ConvolutionEngine, InterfaceMap
    from rths_bridge.models import build_model
    from rths_controller.modes import make_controller
    from rths_damper.plant import Plant

    monkeypatch.setenv("RTHS_CACHE_DIR", str(tmp_path))
    s = _scn("run.duration=0.8")
    r = run_closed_loop(s, "semiactive")
    mm, ex = build_model("beam", s.bridge, s.truck, s.dampers, s.run)
    art = build_artifact(mm, ex, s.run.method, s.run.tolerance)
    online = list(art.online_outputs)
    eng = ConvolutionEngine(art, outputs=online)
    imap = InterfaceMap(online, mm.meta["k_brace_N_per_m"], art.dt)
    i_s = [online.index(f"strain.ctrl{i}") for i in range(3)]
    nd = mm.n_inputs
    ctl = make_controller("semiactive", s.controller, mm, nd, art.dt)
    plant = Plant(s.plant, nd, art.dt)
    f = np.zeros((art.n_steps, nd))
    i_prev = np.zeros(nd)
    for k in range(art.n_steps):
        fp = f[k - 1] if k else np.zeros(nd)
        fp2 = f[k - 2] if k > 1 else np.zeros(nd)
        y = eng.step(k, fp)
        disp, vel = imap.compute(y, fp, fp2)
        cur = ctl.step(k, y[i_s], fp, i_prev)
        m = plant.step(k, disp, vel, current_cmd=cur)
        f[k], i_prev = m.force, m.current
    assert np.array_equal(f, r.forces)
    assert np.abs(f).max() > 100.0  # the dampers did work


@pytest.mark.parametrize("mode, current", [("passive-off", 0.0), ("passive-on", 2.5)])
def test_passive_modes_send_constant_current_through_the_loop(tmp_path, monkeypatch, mode, current):
    monkeypatch.setenv("RTHS_CACHE_DIR", str(tmp_path))
    r = run_closed_loop(_scn("run.duration=0.6", *PURE), mode)
    assert np.all(r.extras["current_cmd"] == current)
    m = r.metrics()
    assert len(m["peak_force_kN"]) == len(r.input_names) == 14
    assert max(m["peak_current_A"]) <= current + 1e-9
    assert m["control"] == mode


def test_semiactive_damper_never_injects_energy_and_leaves_less_residual_than_passive_on(tmp_path, monkeypatch):
    """Work done on each damper, sum f (x[k]-x[k-1]) (tension positive x elongation), is >= 0; and the
    semiactive run leaves less strain in the bridge after the truck than passive-on (ratcheting)."""
    monkeypatch.setenv("RTHS_CACHE_DIR", str(tmp_path))
    s = _scn(*PURE)
    semi = run_closed_loop(s, "semiactive")
    on = run_closed_loop(s, "passive-on")
    ms, mo = semi.metrics(), on.metrics()
    assert min(ms["damper_energy_J"]) > 0
    # the same from the bridge side: power into the dampers from the commanded elongation rate
    iv = [semi.output_names.index(f"damper{j}.elongation_rate") for j in range(len(semi.input_names))]
    bridge_work = np.sum(semi.forces * semi.y[:, iv], axis=0) * semi.t[1]
    assert np.all(bridge_work > 0)
    assert np.allclose(bridge_work, ms["damper_energy_J"], rtol=0.05)
    # over-drive and back-drive both happen; the over-drive command reaches 7.5 A
    assert ms["semiactive_action_fractions"]["over-drive"] > 0.05
    assert ms["semiactive_action_fractions"]["back-drive"] > 0.05
    assert max(ms["peak_current_command_A"]) == pytest.approx(7.5)
    assert abs(ms["residual_strain_after_exit_ue"]) < 0.5 * abs(mo["residual_strain_after_exit_ue"])
    unc = run_closed_loop(s, "uncontrolled").metrics()
    assert ms["max_strain_range_over_length_ue"] < 0.85 * unc["max_strain_range_over_length_ue"]
    assert unc["peak_force_kN"] == [0.0] * 14


def test_residual_strain_is_none_when_the_run_ends_with_the_truck_on(tmp_path, monkeypatch):
    monkeypatch.setenv("RTHS_CACHE_DIR", str(tmp_path))
    m = run_closed_loop(_scn("run.duration=0.6"), "uncontrolled").metrics()
    assert m["residual_strain_after_exit_ue"] is None
    assert m["truck_exit_time_s"] == pytest.approx((23.05 + 17.02) / 29.0)
