import numpy as np
import pytest

from rths_bridge.calibration import REPORT_MAX_STRAIN_RANGE_UE, calibrated_strain_factor, convergence_table, uncontrolled
from rths_bridge.config import DEFAULT_MODES, STRAIN_FACTOR_M
from rths_bridge.metrics import response_metrics


def test_strain_factor_default_is_the_calibration():
    sf = calibrated_strain_factor()
    assert abs(sf / STRAIN_FACTOR_M - 1) < 1e-4
    _, _, _, met = uncontrolled()
    assert abs(met["max_strain_range_over_length_ue"] - REPORT_MAX_STRAIN_RANGE_UE) < 0.01


def test_default_mode_count_converges_within_one_percent():
    rows, _ = convergence_table(modes=(DEFAULT_MODES,), reference_modes=400)
    (_, _, e_max, _, e_mid, e_hist), = rows
    assert abs(e_max) < 0.01 and abs(e_mid) < 0.01 and e_hist < 0.01
    # and too few modes do not (the test can fail)
    rows, _ = convergence_table(modes=(3,), reference_modes=400)
    assert abs(rows[0][2]) > 0.01 or rows[0][5] > 0.01


def test_metrics_on_a_synthetic_run():
    t = np.arange(5) * 0.1
    names = ["midspan.displacement", "strain.grid0", "strain.grid1", "strain.grid2"]
    y = np.zeros((5, 4))
    y[:, 0] = [0, 1e-3, -3e-3, 2e-3, 0]
    y[:, 2] = [0, 10e-6, 30e-6, -5e-6, 0]  # midspan station: range 35 ue
    y[:, 3] = [0, 40e-6, -20e-6, 0, 0]  # x = 2: range 60 ue
    meta = {"grid_x_m": [0.0, 1.0, 2.0], "strain_factor_m": 2.0, "midspan_x_m": 1.0}
    m = response_metrics(t, y, names, meta, [9.0, 3.0])
    assert m["natural_frequencies_hz"] == [3.0, 9.0]
    assert m["peak_midspan_displacement_m"] == -3e-3 and m["time_of_peak_midspan_displacement_s"] == pytest.approx(0.2)
    assert m["max_strain_range_over_length_ue"] == pytest.approx(60.0)
    assert m["x_of_max_strain_range_m"] == 2.0
    assert m["midspan_strain_range_ue"] == pytest.approx(35.0)
    assert m["max_curvature_range_over_length_per_m"] == pytest.approx(30e-6)
    assert m["midspan_curvature_range_per_m"] == pytest.approx(17.5e-6)
