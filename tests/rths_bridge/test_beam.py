import math

import numpy as np
import pytest

from rths_bridge.beam import build_beam, mode_shapes, static_midspan_deflection_modal
from rths_bridge.config import BeamConfig, DamperLayout, RunConfig, TruckConfig
from rths_bridge.kernels import discretize, truck_response
from rths_bridge.trucks import TruckExcitation

CFG = BeamConfig()


def test_closed_form_frequencies():
    model, _ = build_beam(CFG, run=RunConfig(duration=0.1))
    L, EI, m = 23.05, 2e11 * 0.156074, 11.7e3
    n = np.arange(1, CFG.modes + 1)
    f_closed = n**2 * math.pi / (2 * L**2) * math.sqrt(EI / m)
    assert np.allclose(model.frequencies_hz, f_closed, rtol=1e-6, atol=0)
    assert np.all(np.diff(model.frequencies_hz) > 0)
    assert 4.8 < model.frequencies_hz[0] < 4.9


def test_modes_are_mass_normalised():
    x = np.linspace(0, CFG.length, 20001)
    phi = mode_shapes(CFG, x, 6)
    M = CFG.mass_per_length * np.trapezoid(phi[:, :, None] * phi[:, None, :], x, axis=0)
    assert np.allclose(M, np.eye(6), atol=1e-6)


def test_static_midspan_deflection_closed_form():
    P = 100e3
    closed = P * CFG.length**3 / (48 * CFG.E * CFG.I)
    assert math.isclose(static_midspan_deflection_modal(CFG, P, CFG.length / 2, 2001), closed, rel_tol=1e-8)


def test_dynamic_model_settles_to_static_deflection():
    # a constant point load at midspan, applied from rest: the damped response settles on PL^3/48EI
    model, _ = build_beam(CFG, dampers=DamperLayout(per_end=0), run=RunConfig(duration=0.1))
    P = 100e3
    n_steps = int(8.0 * 1024)
    mf = np.tile(P * mode_shapes(CFG, np.array([CFG.length / 2]))[0], (n_steps, 1))
    y = truck_response(model, discretize(model, 1 / 1024), TruckExcitation(1 / 1024, mf))
    w = y[:, model.output_names.index("midspan.displacement")]
    closed = P * CFG.length**3 / (48 * CFG.E * CFG.I)
    assert abs(w[-1] / closed - 1) < 1e-4  # modal truncation (40 modes) and decay e^{-1.5*8}
    assert w.max() > 1.5 * closed  # it did overshoot dynamically


def test_damper_reciprocity_and_outputs():
    model, ex = build_beam(run=RunConfig(duration=0.2))
    nd = model.n_inputs
    assert nd == 14
    for j in range(nd):
        row = model.output_q[model.output_names.index(f"damper{j}.elongation")]
        assert np.allclose(model.input_shapes[:, j], -row)
        rate = model.output_qdot[model.output_names.index(f"damper{j}.elongation_rate")]
        assert np.allclose(rate, row)
    assert model.meta["grid_x_m"][0] == 0 and math.isclose(model.meta["grid_x_m"][-1], CFG.length)
    assert len(model.meta["k_brace_N_per_m"]) == nd
    for nm in ("strain.ctrl0", "strain.ctrl1", "strain.ctrl2", "midspan.displacement", "strain.grid0"):
        assert nm in model.output_names
    assert ex.modal_force.shape == (ex.n_steps, CFG.modes)


def test_truck_modal_force_is_eq9():
    tr = TruckConfig().truck()
    model, ex = build_beam(run=RunConfig(duration=2.0))
    k = 700
    t = k * ex.dt
    expect = np.zeros(CFG.modes)
    for lam, d in zip(tr.axle_fractions, tr.axle_offsets_m):
        x = tr.speed_mps * t - d
        if 0 <= x <= CFG.length:
            expect += 275e3 * lam * mode_shapes(CFG, np.array([x]))[0]
    assert np.allclose(ex.modal_force[k], expect)
    # the truck has left after (L + 17.02)/29 s: no force
    assert np.all(ex.modal_force[int(1.4 * 1024) :] == 0)


def test_default_run_covers_crossing_and_free_vibration():
    _, ex = build_beam()
    crossing = (23.05 + 17.02) / 29.0
    assert math.isclose(ex.n_steps * ex.dt, crossing + 1.5, abs_tol=2 / 1024)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(dampers=DamperLayout(x=(5.0, 25.0))), r"dampers\.x\[1\]"),
        (dict(run=RunConfig(dt=0.0)), r"run\.dt"),
        (dict(run=RunConfig(dt=-1.0)), r"run\.dt"),
        (dict(bridge=BeamConfig(modes=0)), r"bridge\.modes"),
        (dict(bridge=BeamConfig(length=float("nan"))), r"bridge\.length"),
    ],
)
def test_build_rejects_bad_inputs(kwargs, field):
    with pytest.raises(ValueError, match=field):
        build_beam(**kwargs)


def test_speed_must_be_positive():
    with pytest.raises(ValueError, match=r"truck\.speed"):
        TruckConfig.from_dict({"speed": 0})
