import numpy as np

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
    c = 2e5  # c / (k_brace dt) ~ 0.3: the explicit test law stays stable
    f, y_on, names = step_loop(art, ViscousLoop(c), kb)
    iv = [model.output_names.index(f"damper{j}.elongation_rate") for j in range(2)]
    hist = {}

    def force(k, y):
        fp = hist.get(k - 1, np.zeros(2))
        fp2 = hist.get(k - 2, np.zeros(2))
        hist[k] = c * (y[iv] - (fp - fp2) / (kb * ex.dt))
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
