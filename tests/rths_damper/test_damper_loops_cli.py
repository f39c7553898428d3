"""./rths damper-loops: JSON contract, physical sanity of the loops, PNG written, bad input."""

import json

import numpy as np

from rths_system.cli import main


def test_damper_loops_json_and_plot(tmp_path, capsys):
    out, png = tmp_path / "loops.json", tmp_path / "loops.png"
    rc = main(["damper-loops", "--amplitude-mm", "2.54", "--frequency-hz", "0.5",
               "--currents", "0,0.5,1,2,2.5", "--cycles", "2", "--json", str(out), "--plot", str(png)])
    assert rc == 0
    data = json.loads(out.read_text())
    loops = data["loops"]
    assert [lp["current_A"] for lp in loops] == [0.0, 0.5, 1.0, 2.0, 2.5]
    for lp in loops:
        assert {"current_A", "peak_force_kN", "energy_per_cycle_J"} <= set(lp)
    E = np.array([lp["energy_per_cycle_J"] for lp in loops])
    P = np.array([lp["peak_force_kN"] for lp in loops])
    assert np.all(E > 0) and np.all(np.diff(E) > 0)
    assert np.all(np.diff(P) > 0) and P.max() < 200.0
    # the measured displacement amplitude follows the command (compensated actuator)
    assert all(abs(lp["displacement_amplitude_mm"] - 2.54) < 0.05 for lp in loops)
    # energy is bounded by the rectangle peak force x peak-to-peak stroke
    assert np.all(E < P * 1e3 * 2 * 2.54e-3 * 2)
    assert png.stat().st_size > 10_000
    assert data["interlock"] is None


def test_damper_loops_bad_input(capsys):
    assert main(["damper-loops", "--currents", "a,b"]) == 2
    assert "--currents" in capsys.readouterr().err
    assert main(["damper-loops", "--set", "plant.coil.resistance_ohm=-1"]) == 2
    assert "plant.coil.resistance_ohm" in capsys.readouterr().err
