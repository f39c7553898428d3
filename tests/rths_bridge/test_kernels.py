import numpy as np
import pytest

from rths_bridge.artifact import build_artifact
from rths_bridge.convolution import ConvolutionEngine
from rths_bridge.kernels import (
    discretize,
    discretize_modes,
    markov_kernels,
    oscillator_exp,
    tail_bound,
    truncated_kernels,
)
from rths_bridge.modal import ModalModel
from rths_bridge.reference import expm_discretization, simulate
from rths_bridge.trucks import TruckExcitation


@pytest.mark.parametrize("method", ["zoh", "foh", "rectangle"])
def test_closed_form_discretisation_matches_expm(small_beam, method):
    model, _ = small_beam
    d = discretize(model, 1 / 1024, method)
    Ad, g0, g1 = expm_discretization(model, 1 / 1024, method)
    scale = np.abs(Ad).max(axis=(1, 2))[:, None, None]
    assert np.allclose(d.Ad / scale, Ad / scale, atol=1e-12)
    s0 = np.abs(g0).max(axis=1, keepdims=True) + 1e-300
    assert np.allclose(d.g0 / s0, g0 / s0, atol=1e-9)
    assert np.allclose(d.g1 / s0, g1 / s0, atol=1e-9)


def test_oscillator_exp_is_a_semigroup():
    om, ze = np.array([30.0, 3000.0]), np.array([0.05, 0.05])
    E1 = oscillator_exp(om, ze, np.array(0.01))
    E2 = oscillator_exp(om, ze, np.array(0.02))
    assert np.allclose(np.einsum("nab,nbc->nac", E1, E1), E2, atol=1e-12)


@pytest.mark.parametrize("method", ["zoh", "foh"])
def test_convolution_equals_state_space_simulation(small_beam, rng, method):
    """Open loop: random forces; truck + kernels vs direct stepping, to round-off."""
    model, ex = small_beam
    art = build_artifact(model, ex, method=method, tolerance=1e-6)
    assert art.meta["kernels_cover_run"]
    f = rng.normal(scale=5e3, size=(ex.n_steps, model.n_inputs))
    eng = ConvolutionEngine(art)
    y_conv = np.empty((ex.n_steps, model.n_outputs))
    for k in range(ex.n_steps):
        y_conv[k] = eng.step(k, f[k - 1] if k else np.zeros(model.n_inputs))
    y_ref, _ = simulate(model, ex, force=lambda k, y: f[k], method=method)
    scale = np.abs(y_ref).max(axis=0)
    assert np.all(np.abs(y_conv - y_ref) <= 1e-10 * scale + 1e-25)


def test_zoh_closed_loop_equals_state_space(small_beam):
    """Closed loop with a viscous law f[k] = c * elongation_rate[k]: same coupled model, round-off."""
    model, ex = small_beam
    art = build_artifact(model, ex, method="zoh", tolerance=1e-6)
    iv = [model.output_names.index(f"damper{j}.elongation_rate") for j in range(model.n_inputs)]
    c = 2e6  # N s/m
    eng = ConvolutionEngine(art)
    f = np.zeros((ex.n_steps, model.n_inputs))
    y_conv = np.empty((ex.n_steps, model.n_outputs))
    for k in range(ex.n_steps):
        y_conv[k] = eng.step(k, f[k - 1] if k else f[0])
        f[k] = c * y_conv[k, iv]
    y_ref, f_ref = simulate(model, ex, force=lambda k, y: c * y[iv], method="zoh")
    scale = np.abs(y_ref).max(axis=0)
    assert np.all(np.abs(y_conv - y_ref) <= 1e-9 * scale + 1e-25)
    assert np.max(np.abs(f - f_ref)) <= 1e-9 * np.abs(f_ref).max()
    # and the dampers did something: the midspan displacement changed
    y0 = art.y_truck[:, model.output_names.index("midspan.displacement")]
    assert np.max(np.abs(y_ref[:, model.output_names.index("midspan.displacement")] - y0)) > 1e-3 * np.abs(y0).max()


def _smooth_response(method, dt, T=0.5):
    """Outputs at t = T of a 3-mode model driven by a smooth force; f[k-1] is the force at t_k."""
    omega = np.array([30.0, 120.0, 270.0])
    model = ModalModel(
        omega=omega,
        zeta=np.full(3, 0.05),
        input_names=("damper0",),
        input_shapes=np.array([[1.0], [0.7], [-0.4]]),
        output_names=("q", "v"),
        output_units=("m", "m/s"),
        output_q=np.array([[1.0, 1.0, 1.0], [0, 0, 0]]),
        output_qdot=np.array([[0, 0, 0], [1.0, 1.0, 1.0]]),
    )
    n = int(round(T / dt)) + 1
    ex = TruckExcitation(dt, np.zeros((n, 3)))
    art = build_artifact(model, ex, method=method, tolerance=1e-9)
    t_force = (np.arange(n) + 1) * dt  # f[i] is the force at t_{i+1}
    f = (np.sin(2 * np.pi * 7 * t_force) * t_force)[:, None]
    y = ConvolutionEngine(art).batch(f)
    return y[-1]


def test_foh_error_falls_as_dt_squared_and_zoh_as_dt():
    ref = _smooth_response("foh", 1 / 16384)
    errs = {m: [np.abs(_smooth_response(m, dt) - ref).max() for dt in (1 / 256, 1 / 512, 1 / 1024)] for m in ("foh", "zoh")}
    r_foh = np.array(errs["foh"][:-1]) / np.array(errs["foh"][1:])
    r_zoh = np.array(errs["zoh"][:-1]) / np.array(errs["zoh"][1:])
    assert np.all((r_foh > 3.5) & (r_foh < 4.5)), r_foh
    assert np.all((r_zoh > 1.7) & (r_zoh < 2.3)), r_zoh


def test_rectangle_rule_aliases_modes_above_nyquist():
    # one mode at 800 Hz (> 512 Hz Nyquist): the sampled impulse response * dt is far off the ZOH kernel's
    d_zoh = discretize_modes([2 * np.pi * 800], [0.05], 1 / 1024, "zoh")
    d_rec = discretize_modes([2 * np.pi * 800], [0.05], 1 / 1024, "rectangle")
    model = ModalModel(np.array([2 * np.pi * 800]), np.array([0.05]), ("damper0",), np.array([[1.0]]),
                       ("q",), ("m",), np.array([[1.0]]), np.array([[0.0]]))
    Hz = markov_kernels(model, d_zoh, 200)[:, 0, 0]
    Hr = markov_kernels(model, d_rec, 200)[:, 0, 0]
    assert np.abs(Hz - Hr).sum() > 0.5 * np.abs(Hz).sum()
    # and the static gain (sum of the kernel) of ZOH is exact: 1/omega^2; the rectangle rule's is not
    assert np.isclose(Hz.sum(), 1 / (2 * np.pi * 800) ** 2, rtol=1e-6)
    assert not np.isclose(Hr.sum(), 1 / (2 * np.pi * 800) ** 2, rtol=1e-2)


@pytest.mark.parametrize("method", ["zoh", "foh", "rectangle"])
def test_truncation_bound_holds(small_beam, rng, method):
    model, ex = small_beam
    d = discretize(model, ex.dt, method)
    tk = truncated_kernels(model, d, tolerance=2e-2, max_taps=4000)
    M = tk.kernels.shape[0] - 1
    assert tk.tolerance_met and tk.relative_error <= 2e-2
    long = markov_kernels(model, d, 12000)
    assert np.allclose(long[: M + 1], tk.kernels)
    actual_tail = np.abs(long[M + 1 :]).sum(axis=0)
    assert np.all(actual_tail <= tk.tail_bound * (1 + 1e-12) + 1e-300)
    # bound at a few more lags
    for L in (1, 2, 50, 700):
        assert np.all(np.abs(long[L + 1 :]).sum(axis=0) <= tail_bound(model, d, L) * (1 + 1e-12))
    # effect on a convolution with |f| <= F: error <= sum_j bound_oj F
    F = 1e4
    f = rng.uniform(-F, F, size=(6000, model.n_inputs))
    k = 5999
    full = sum(long[m] @ f[k - m] for m in range(1, 6000))
    trunc = sum(tk.kernels[m] @ f[k - m] for m in range(1, M + 1))
    assert np.all(np.abs(full - trunc) <= tk.tail_bound.sum(axis=1) * F * (1 + 1e-9))
