"""FE model configuration, mesh geometry and truck load distribution (pure numpy, no OpenSees)."""

import math

import numpy as np
import pytest

from rths_bridge.fe.config import FEConfig, W36X194
from rths_bridge.fe.model import build_mesh
from rths_bridge.fe import reduction as R
from rths_bridge.fe.api import truck_load_matrix
from rths_bridge.trucks import TRUCKS


def test_defaults_and_errors_name_the_field():
    cfg = FEConfig.from_dict({"mesh": "coarse"}, where="bridge.fe")
    assert cfg.mesh == "coarse" and cfg.model == "fe"
    with pytest.raises(ValueError, match=r"bridge\.fe\.mesh"):
        FEConfig.from_dict({"mesh": "ultra"}, where="bridge.fe")
    with pytest.raises(ValueError, match=r"bridge\.fe\.damping_ratio"):
        FEConfig.from_dict({"damping_ratio": -0.1}, where="bridge.fe")
    with pytest.raises(ValueError, match=r"bridge\.fe\.colour"):
        FEConfig.from_dict({"colour": 1}, where="bridge.fe")
    with pytest.raises(ValueError, match=r"bridge\.fe\.damper_x_m\[1\]"):
        FEConfig.from_dict({"damper_x_m": [3.0, 30.0]}, where="bridge.fe")
    assert FEConfig.from_dict({"mesh": 0.3}).mesh_sizes == (0.3, 0.3)
    assert FEConfig().hash() != FEConfig.from_dict({"haunch_m": 0.05}).hash()


def test_report_mesh_has_at_least_the_reports_dof():
    mesh = build_mesh(FEConfig.from_dict({"mesh": "report"}))
    assert mesh.free_dof_estimate() >= 263178


def test_mass_per_length_matches_hand_calculation():
    """Sum of shell area x thickness x density against the section dimensions."""
    cfg = FEConfig.from_dict({"mesh": "coarse", "cover_plate_thickness_m": 0.0})
    mesh = build_mesh(cfg)
    X = mesh.coords
    total = 0.0
    for n1, n2, n3, n4, sec in mesh.shells:
        p = X[[n1 - 1, n2 - 1, n3 - 1, n4 - 1]]
        area = 0.5 * np.linalg.norm(np.cross(p[2] - p[0], p[3] - p[1]))
        E, nu, t, rho = mesh.sections[sec]
        total += area * t * rho
    d, bf, tf, tw = W36X194["d"], W36X194["bf"], W36X194["tf"], W36X194["tw"]
    steel = cfg.n_girders * (2 * bf * tf + (d - tf) * tw) * cfg.steel_density_kg_m3
    deck = cfg.deck_width_m * cfg.deck_thickness_m * cfg.concrete_density_kg_m3
    parapets = 2 * cfg.parapet_height_m * cfg.parapet_thickness_m * cfg.concrete_density_kg_m3
    assert total / cfg.span_m == pytest.approx(steel + deck + parapets, rel=1e-9)
    # the report's beam mass (section 2.1) is 11.7e3 kg/m: the same order, within 10 %
    assert abs(total / cfg.span_m - 11.7e3) / 11.7e3 < 0.1


def test_damper_geometry_and_stations():
    cfg = FEConfig.from_dict({"mesh": "coarse"})
    mesh = build_mesh(cfg)
    dg = R.damper_geometry(mesh)
    assert [d.end for d in dg] == ["north", "south"]
    for d in dg:
        assert np.linalg.norm(d.axis) == pytest.approx(1.0)
        assert math.degrees(math.atan2(d.axis[2], abs(d.axis[0]))) == pytest.approx(45.0)
        assert mesh.coords[d.node - 1][2] == 0.0  # bottom flange
        assert mesh.coords[d.node - 1][1] == pytest.approx(mesh.girder_y[cfg.damper_girder - 1])
    assert dg[0].x == pytest.approx(3.0) and dg[1].x == pytest.approx(cfg.span_m - 3.0)
    spec = R.output_spec(mesh)
    for nm in ("damper0.elongation", "damper1.elongation_rate", "damper0.dx", "damper1.dy", "strain.G3.mid",
               "strain.G4.mid", "strain.G3.north", "strain.G4.south", "strain.ctrl0", "strain.ctrl2",
               "midspan.displacement", "strain.grid0"):
        assert nm in spec.names
    assert spec.meta["ctrl_x_m"] == pytest.approx([cfg.span_m / 4, cfg.span_m / 2, 3 * cfg.span_m / 4])
    # the gauge row is 50.8 mm above the top of the bottom flange
    assert mesh.web_z[mesh.gauge_row] == pytest.approx(W36X194["tf"] / 2 + 0.0508)


def test_truck_loads_conserve_force_and_moment():
    """Bilinear distribution of the tire patches keeps the resultant and its line of action."""
    cfg = FEConfig.from_dict({"mesh": "coarse"})
    mesh = build_mesh(cfg)

    class Grid:
        deck_x, deck_y = mesh.xs, mesh.deck_y

    tr = TRUCKS["section3"]
    t = np.array([(cfg.span_m / 2 + tr.length_m / 2) / tr.speed_mps])  # truck centred on the span
    W = truck_load_matrix(Grid, cfg, tr, t).toarray()[0]
    xg, yg = np.meshgrid(mesh.xs, mesh.deck_y, indexing="ij")
    assert W.sum() == pytest.approx(tr.weight_N, rel=1e-12)
    x_res = (W * xg.ravel()).sum() / W.sum()
    x_axles = t[0] * tr.speed_mps - np.asarray(tr.axle_offsets_m)
    assert x_res == pytest.approx(np.sum(tr.axle_loads_N * x_axles) / tr.weight_N, abs=1e-9)
    y_res = (W * yg.ravel()).sum() / W.sum()
    assert y_res == pytest.approx(mesh.girder_y[cfg.damper_girder - 1], abs=1e-9)  # straddles G3
    # before entry and after exit: nothing on the deck
    W0 = truck_load_matrix(Grid, cfg, tr, np.array([-0.1, (cfg.span_m + tr.length_m + 0.5) / tr.speed_mps]))
    assert W0.sum() == 0.0
