import json

import pytest

from rths_system.cli import main
from rths_system.commands.study import MODES


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("RTHS_CACHE_DIR", str(tmp_path / "cache"))


def test_study_writes_all_modes_figures_and_table(tmp_path, capsys):
    out = tmp_path / "study.json"
    plots = tmp_path / "plots"
    rc = main(["study", "--json", str(out), "--plot", str(plots), "--set", "bridge.modes=12",
               "--set", "bridge.grid_points=23"])
    assert rc == 0
    doc = json.loads(out.read_text())
    assert set(doc["modes"]) == set(MODES)
    unc = doc["modes"]["uncontrolled"]
    assert unc["reduction"] == 0.0
    for m in MODES:
        js = doc["modes"][m]
        for key in ("max_strain_range_over_length_ue", "midspan_strain_range_ue", "residual_strain_after_exit_ue",
                    "peak_force_kN", "peak_current_A", "reduction", "strain_range_envelope_ue"):
            assert key in js, (m, key)
        assert js["reduction"] == pytest.approx(
            1 - js["max_strain_range_over_length_ue"] / unc["max_strain_range_over_length_ue"])
    # the dampers help, and the semiactive run does not ratchet like passive-on
    assert doc["modes"]["semiactive"]["reduction"] > 0.15
    assert abs(doc["modes"]["semiactive"]["residual_strain_after_exit_ue"]) < abs(
        doc["modes"]["passive-on"]["residual_strain_after_exit_ue"])
    assert doc["settings"]["overrides"][:2] == ["plant.actuator.model=ideal", "dampers.brace=false"]
    for name in ("fig7_midspan_strain.png", "fig8_damper_force_current.png", "fig9_semiactive_force_current.png",
                 "fig10_strain_range_over_length.png"):
        assert (plots / name).stat().st_size > 5000
    table = (plots / "study_table.md").read_text()
    assert table.startswith("| quantity | report | uncontrolled | passive-off | passive-on | semiactive |")
    assert "45 -> 33" in table and table == doc["table_markdown"]
    assert "| max strain range over the length" in capsys.readouterr().out


def test_study_bad_override_is_a_clear_error(tmp_path, capsys):
    rc = main(["study", "--json", str(tmp_path / "x.json"), "--set", "controller.force_weight=-1"])
    assert rc == 2
    assert "controller.force_weight: must be > 0" in capsys.readouterr().err
