"""The shell FE model in OpenSees, coarse mesh: frequency, static correction, kernels vs transient.

One coarse model (about 30k equations) is built, analysed and kept for the whole module
(about a minute in all on this machine).
"""

import numpy as np
import pytest

try:  # openseespy needs Debian's libblas3/liblapack3 at import time
    import openseespy.opensees  # noqa: F401

    _OPS_ERR = None
except Exception as exc:  # pragma: no cover - depends on the machine
    _OPS_ERR = f"openseespy cannot be imported ({exc}); install openseespy and libblas3/liblapack3"

pytestmark = [pytest.mark.slow, pytest.mark.skipif(_OPS_ERR is not None, reason=_OPS_ERR or "")]

#: Converged first frequency of the default model (Hz), from the mesh study in docs/fe-model.md:
#: ShellMITC4 f1 at element sizes 0.40/0.48 m (coarse), 0.25 m, 0.18 m and the report density
#: (0.11/0.13 m, 279,632 equations), extrapolated in h^2 to h -> 0.
F1_CONVERGED_HZ = 5.14


@pytest.fixture(scope="module")
def coarse():
    from rths_bridge.fe import reduction as R
    from rths_bridge.fe.config import FEConfig

    cfg = FEConfig.from_dict({"mesh": "coarse", "max_modes": 50}, where="bridge.fe")
    basis, fe = R.compute_basis(cfg, progress=None, keep_solver=True)
    spec = R.output_spec(fe.mesh)
    return cfg, basis, fe, spec


def test_first_frequency_within_5_percent_of_converged(coarse):
    cfg, basis, fe, spec = coarse
    f1 = basis.omega[0] / (2 * np.pi)
    assert abs(f1 - F1_CONVERGED_HZ) / F1_CONVERGED_HZ < 0.05
    # and it is the vertical bending mode: all eight girders move the same way at midspan
    i = fe.mesh.station(cfg.span_m / 2)
    uz = [fe.ops.nodeEigenvector(int(fe.mesh.bottom_centre[g][i]), 1, 3) for g in range(1, 9)]
    assert np.all(np.sign(uz) == np.sign(uz[0])) and min(np.abs(uz)) > 0.5 * max(np.abs(uz))


def test_reciprocity_of_the_adjoint_solves(coarse):
    """g_i^T K^-1 b_j with g = damper axis, b = -axis: a symmetric flexibility (Maxwell-Betti)."""
    cfg, basis, fe, spec = coarse
    col = {k: i for i, k in enumerate(basis.keys)}
    G = np.array([[basis.r_func_in[col[f"d{i}.el"], j] for j in range(2)] for i in range(2)])
    assert G[0, 1] == pytest.approx(G[1, 0], rel=1e-8)
    assert np.all(np.diag(G) < 0)  # a damper in tension pulls its own attachment toward the ground


def test_static_correction_reduces_parked_truck_strain_error(coarse):
    from rths_bridge.fe import reduction as R
    from rths_bridge.fe.api import truck_load_matrix
    from rths_bridge.fe.model import UZ
    from rths_bridge.trucks import TRUCKS

    cfg, basis, fe, spec = coarse
    tr = TRUCKS["section3"]
    t = np.array([(cfg.span_m / 2 + 6.0) / tr.speed_mps])  # drive tandem near midspan
    W = truck_load_matrix(basis, cfg, tr, t)
    deck = fe.mesh.deck_nodes.ravel()
    fe.static([(int(deck[c]), UZ, -v) for c, v in zip(W.indices, W.data)])  # direct static solve
    names = ["strain.G3.mid", "strain.G4.mid", "strain.G3.north", "strain.G4.north", "strain.ctrl0"]
    direct = np.array([fe.disp_values(spec.functionals[spec.keys[spec.names.index(n)]]) for n in names])
    sub = R.OutputSpec()
    for n in names:
        sub.add(n, "strain", spec.keys[spec.names.index(n)])
    modal = R.truck_static(basis, sub, W, correction=False)[0]
    corrected = R.truck_static(basis, sub, W, correction=True)[0]
    err_modal = np.abs(modal - direct) / np.abs(direct)
    err_corr = np.abs(corrected - direct) / np.abs(direct)
    assert np.max(err_modal) > 0.05  # truncation alone is visibly wrong near the loads
    assert np.all(err_corr < 1e-6)
    assert np.all(err_corr < err_modal)
    assert direct[0] > 0  # sagging: tension at the bottom of G3


def test_kernels_reproduce_newmark_transient_under_damper_pulse(coarse):
    """FOH kernels of the reduced model (47 modes + residual) against OpenSees Newmark on the
    full model, same Rayleigh damping, a 0.1 s sin^2 pulse of 10 kN in damper 0."""
    from rths_bridge.fe import reduction as R, transient as T
    from rths_bridge.kernels import discretize, markov_kernels

    cfg, basis, fe, spec = coarse
    dt, n = 1.0 / 512, 200
    a0, a1 = T.rayleigh_coefficients(basis.omega[0] / (2 * np.pi), 30.0, 0.05)
    zeta = T.rayleigh_zeta(basis.omega, a0, a1)
    model = R.modal_model(basis, spec, cfg, zeta=zeta)
    t = np.arange(n) * dt
    g = np.where(t <= 0.1, np.sin(np.pi * t / 0.1) ** 2, 0.0) * 10e3
    outs = {nm: spec.functionals[spec.keys[spec.names.index(nm)]]
            for nm in ("damper0.elongation", "damper1.elongation", "strain.G3.north", "midspan.displacement")}
    ref = T.newmark(fe, R.damper_loads(fe.mesh)[0], g, dt, outs, a0, a1)
    H = markov_kernels(model, discretize(model, dt, "foh"), n)
    f = np.zeros(n)
    f[:-1] = g[1:]  # f[k] is the force at t_{k+1} (kernels' time convention)
    no_res = R.modal_model(basis, spec, cfg, zeta=zeta)
    object.__setattr__(no_res, "residual", None)
    H0 = markov_kernels(no_res, discretize(no_res, dt, "foh"), n)
    for nm in outs:
        i = model.output_names.index(nm)
        y = np.convolve(H[:, i, 0], f)[:n]
        y0 = np.convolve(H0[:, i, 0], f)[:n]
        scale = np.abs(ref[nm]).max()
        assert scale > 0
        err = np.abs(y - ref[nm]).max() / scale
        print(f"{nm}: kernels vs Newmark max error {100 * err:.2f} % of peak")
        assert err < 0.02, (nm, err)
        assert err <= np.abs(y0 - ref[nm]).max() / scale + 1e-12  # the residual never hurts


def test_registry_model_matches_direct_static_solve_for_a_slow_truck(coarse, tmp_path, monkeypatch):
    """End to end through ``rths_bridge.models.build_model('fe', ...)``: a truck crawling at 2 m/s
    gives the quasi-static response, which must equal a direct static solve of the full model with
    the truck where it is at the last step (time convention, load placement, signs, residual)."""
    from rths_bridge.config import BeamConfig, RunConfig, TruckConfig
    from rths_bridge.fe import api
    from rths_bridge.fe.model import UZ
    from rths_bridge.kernels import discretize, truck_response
    from rths_bridge.models import build_model

    cfg, basis, fe, spec = coarse
    monkeypatch.setenv("RTHS_CACHE_DIR", str(tmp_path / "artifacts"))
    api.save_basis(cfg, basis)  # the registry finds the module's basis in the cache
    run = RunConfig(dt=1.0 / 256, duration=8.0)
    truck = TruckConfig(name="section3", speed=2.0)
    model, exc = build_model("fe", BeamConfig(fe={"mesh": "coarse", "max_modes": 50}), truck, None, run)
    assert model.input_names == ("damper0", "damper1") and model.residual.shape == (model.n_outputs, 2)
    assert exc.modal_force.shape == (run.n_steps(cfg.span_m, truck.truck()), model.n_modes)
    y = truck_response(model, discretize(model, run.dt, "zoh"), exc)[-1]
    t_last = (exc.n_steps - 1) * run.dt
    W = api.truck_load_matrix(basis, cfg, truck.truck(), np.array([t_last]))
    deck = fe.mesh.deck_nodes.ravel()
    fe.static([(int(deck[c]), UZ, -v) for c, v in zip(W.indices, W.data)])
    for nm in ("strain.G3.mid", "strain.G4.mid", "strain.G3.north", "damper0.elongation", "damper1.elongation",
               "midspan.displacement", "damper0.dx", "damper1.dy"):
        ref = fe.disp_values(spec.functionals[spec.keys[spec.names.index(nm)]])
        assert y[model.output_names.index(nm)] == pytest.approx(ref, rel=0.01), nm
    assert y[model.output_names.index("midspan.displacement")] > 0  # downward positive
    assert y[model.output_names.index("damper0.elongation")] < 0  # the bridge sags onto the brace


def test_fe_model_refuses_a_truck_without_tire_patches():
    from rths_bridge.config import BeamConfig, TruckConfig
    from rths_bridge.fe.api import build_fe_model

    with pytest.raises(ValueError, match=r"truck\.name"):
        build_fe_model(bridge=BeamConfig(fe={"mesh": "coarse"}), truck=TruckConfig(name="section2"))
