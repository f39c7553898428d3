import json
import math

import numpy as np
import pytest

from rths_system.cli import main

KEYS = ["natural_frequencies_hz", "peak_midspan_displacement_m", "time_of_peak_midspan_displacement_s",
        "max_curvature_range_over_length_per_m", "x_of_max_strain_range_m", "midspan_curvature_range_per_m",
        "max_strain_range_over_length_ue", "midspan_strain_range_ue"]


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("RTHS_CACHE_DIR", str(tmp_path / "cache"))


def _sim(tmp_path, *extra):
    out = tmp_path / "out.json"
    rc = main(["simulate", "--model", "beam", "--control", "uncontrolled", "--json", str(out), *extra])
    return rc, (json.loads(out.read_text()) if rc == 0 else None)


def test_simulate_uncontrolled_default(tmp_path):
    rc, m = _sim(tmp_path, "--plot", str(tmp_path / "plots"))
    assert rc == 0
    for k in KEYS:
        assert k in m
    f = m["natural_frequencies_hz"]
    assert f == sorted(f) and math.isclose(f[0], math.pi / (2 * 23.05**2) * math.sqrt(2e11 * 0.156074 / 11.7e3), rel_tol=1e-9)
    assert m["max_strain_range_over_length_ue"] == pytest.approx(45.0, abs=0.01)  # calibrated default
    assert 0 < m["midspan_strain_range_ue"] <= m["max_strain_range_over_length_ue"]
    assert 0 < m["x_of_max_strain_range_m"] < 23.05
    assert m["peak_midspan_displacement_m"] > 0  # downward
    # the truck is on the span when the peak happens
    assert 0 < m["time_of_peak_midspan_displacement_s"] < (23.05 + 17.02) / 29
    sf = m["max_strain_range_over_length_ue"] * 1e-6 / m["max_curvature_range_over_length_per_m"]
    assert sf == pytest.approx(m["midspan_strain_range_ue"] * 1e-6 / m["midspan_curvature_range_per_m"])
    assert (tmp_path / "plots" / "midspan_strain.png").stat().st_size > 1000
    assert (tmp_path / "plots" / "strain_range_envelope.png").stat().st_size > 1000


def test_simulate_overrides_change_the_physics(tmp_path):
    rc, base = _sim(tmp_path, "--set", "bridge.modes=10", "--set", "run.duration=1.8")
    assert rc == 0 and len(base["natural_frequencies_hz"]) == 10
    rc, longer = _sim(tmp_path, "--set", "bridge.modes=10", "--set", "run.duration=3.0", "--set", "bridge.length=30")
    assert rc == 0
    assert longer["natural_frequencies_hz"][0] == pytest.approx(base["natural_frequencies_hz"][0] * (23.05 / 30) ** 2)
    rc, slow = _sim(tmp_path, "--set", "bridge.modes=10", "--set", "truck.speed=10", "--set", "run.duration=4.5")
    assert rc == 0
    assert slow["time_of_peak_midspan_displacement_s"] > 2 * base["time_of_peak_midspan_displacement_s"]


def test_simulate_bad_input_is_a_clear_error(tmp_path, capsys):
    rc, _ = _sim(tmp_path, "--set", "truck.speed=-3")
    assert rc == 2
    assert "truck.speed: must be > 0, got -3" in capsys.readouterr().err


def test_other_control_modes_are_parsed_but_not_wired_yet(tmp_path, capsys):
    out = tmp_path / "o.json"
    rc = main(["simulate", "--control", "semiactive", "--json", str(out), "--set", "run.duration=0.2"])
    if rc == 0:  # the controller package has wired it in
        assert "max_strain_range_over_length_ue" in json.loads(out.read_text())
    else:
        assert rc == 2 and "semiactive" in capsys.readouterr().err


def test_precompute_writes_the_artifact(tmp_path):
    out = tmp_path / "p.json"
    rc = main(["precompute", "--model", "beam", "--json", str(out), "--set", "run.duration=0.5"])
    assert rc == 0
    s = json.loads(out.read_text())
    assert s["method"] == "zoh" and s["n_taps"] >= 2
    assert (tmp_path / "cache" / f"{s['model_hash']}.npz").exists()
    assert (tmp_path / "cache" / f"{s['model_hash']}.json").exists()
