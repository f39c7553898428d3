import re
import math

import numpy as np
import pytest

from rths_bridge.config import BeamConfig, DamperLayout, RunConfig, TruckConfig
from rths_bridge.trucks import TRUCKS, Truck, TruckExcitation


def test_section2_truck_as_printed():
    tr = TRUCKS["section2"]
    assert tr.weight_N == 275e3
    assert tr.axle_fractions == (0.17, 0.22, 0.21, 0.20, 0.19)
    assert tr.axle_offsets_m == (0.0, 5.31, 6.63, 15.70, 17.02)
    # decision: fractions kept as printed, total axle load 0.99 W
    assert math.isclose(tr.axle_loads_N.sum(), 0.99 * 275e3, rel_tol=1e-12)
    assert math.isclose(TruckConfig(normalize_axles=True).truck().axle_loads_N.sum(), 275e3, rel_tol=1e-12)
    assert tr.speed_mps == 29.0


def test_section3_truck():
    tr = TRUCKS["section3"]
    assert math.isclose(tr.length_m, 14.3, abs_tol=1e-12)
    assert math.isclose(tr.axle_loads_N.sum(), 310.3e3, rel_tol=1e-12)
    assert tr.n_axles == 5 and tr.track_m == 1.8 and tr.tire_patch_m == (0.25, 0.5)
    assert all(np.diff(tr.axle_offsets_m) > 0)


def test_truck_config_resolves_speed_and_weight():
    tr = TruckConfig.from_dict({"name": "section3", "speed": 20, "weight": 3e5}).truck()
    assert tr.speed_mps == 20 and tr.weight_N == 3e5


@pytest.mark.parametrize(
    "mapping, field",
    [
        ({"speed": 0}, "truck.speed"),
        ({"speed": -3}, "truck.speed"),
        ({"speed": float("nan")}, "truck.speed"),
        ({"name": "lorry"}, "truck.name"),
        ({"colour": "red"}, "truck.colour"),
    ],
)
def test_truck_config_errors_name_the_field(mapping, field):
    with pytest.raises(ValueError, match=re.escape(field) + ":"):
        TruckConfig.from_dict(mapping)


@pytest.mark.parametrize(
    "cls, mapping, field",
    [
        (BeamConfig, {"modes": 0}, "bridge.modes"),
        (BeamConfig, {"length": float("nan")}, "bridge.length"),
        (BeamConfig, {"E": -1}, "bridge.E"),
        (BeamConfig, {"damping_ratio": 1.0}, "bridge.damping_ratio"),
        (BeamConfig, {"lenght": 3}, "bridge.lenght"),
        (RunConfig, {"dt": 0}, "run.dt"),
        (RunConfig, {"dt": -1e-3}, "run.dt"),
        (RunConfig, {"duration": float("inf")}, "run.duration"),
        (RunConfig, {"method": "euler"}, "run.method"),
        (DamperLayout, {"angle_deg": 0}, "dampers.angle_deg[0]"),
        (DamperLayout, {"x": [3.0, float("nan")]}, "dampers.x[1]"),
        (DamperLayout, {"per_end": -1}, "dampers.per_end"),
    ],
)
def test_config_errors_name_the_field(cls, mapping, field):
    with pytest.raises(ValueError, match=re.escape(field) + ":"):
        cls.from_dict(mapping, {BeamConfig: "bridge", RunConfig: "run", DamperLayout: "dampers"}[cls])


def test_damper_outside_span_is_rejected():
    with pytest.raises(ValueError, match=r"dampers\.x\[1\].*outside the span"):
        DamperLayout.from_dict({"x": [3.0, 30.0]}).validate_for_span(23.05)


def test_default_damper_layout_and_brace():
    d = DamperLayout()
    x = d.positions(23.05)
    assert x.shape == (14,) and np.allclose(x[:7], 0.15 * 23.05) and np.allclose(x[7:], 0.85 * 23.05)
    assert DamperLayout(per_end=8).n_dampers(23.05) == 16
    # 305 x 305 x 9.5 mm tube: A = 0.305^2 - 0.286^2
    assert math.isclose(d.tube_area, 0.305**2 - 0.286**2, rel_tol=1e-12)
    lt = d.brace_lengths(23.05)
    assert np.allclose(lt, 0.15 * 23.05 / math.cos(math.radians(45)) - 1.47)
    assert np.allclose(d.k_brace(23.05), 2e11 * d.tube_area / lt)
    assert np.all(np.isinf(DamperLayout(brace=False).k_brace(23.05)))


def test_truck_excitation_validates():
    with pytest.raises(ValueError, match="run.dt"):
        TruckExcitation(dt=0.0, modal_force=np.zeros((3, 2)))
    with pytest.raises(ValueError, match="modal_force"):
        TruckExcitation(dt=1e-3, modal_force=np.array([[0.0, np.nan]]))
    with pytest.raises(ValueError, match="speed_mps"):
        Truck("t", 1e3, (1.0,), (0.0,), speed_mps=-1)
