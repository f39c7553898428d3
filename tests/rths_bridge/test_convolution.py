import tracemalloc

import numpy as np
import pytest

from rths_bridge.artifact import Artifact, build_artifact
from rths_bridge.convolution import ConvolutionEngine, InterfaceMap


def _artifact(n_steps=300, n_taps=40, n_out=3, n_in=2, seed=0):
    rng = np.random.default_rng(seed)
    H = rng.normal(size=(n_taps, n_out, n_in))
    H[0] = 0.0
    meta = {"dt": 1 / 1024, "input_names": [f"damper{j}" for j in range(n_in)],
            "output_names": [f"o{i}" for i in range(n_out)], "output_units": ["m"] * n_out}
    return Artifact(t=np.arange(n_steps) / 1024, y_truck=rng.normal(size=(n_steps, n_out)), kernels=H, meta=meta)


def _direct(art, f):
    """y[k] = y_t[k] + sum_{m=1}^{n_taps-1} H[m] f[k-m], by the definition."""
    n = f.shape[0]
    y = art.y_truck[:n].copy()
    for k in range(n):
        for m in range(1, min(art.n_taps, k + 1)):
            y[k] += art.kernels[m] @ f[k - m]
    return y


def test_step_matches_definition_through_many_ring_wraps(rng):
    art = _artifact()
    f = rng.normal(size=(300, 2))
    eng = ConvolutionEngine(art)
    y = np.array([eng.step(k, f[k - 1] if k else np.zeros(2)).copy() for k in range(300)])
    assert np.allclose(y, _direct(art, f), rtol=0, atol=1e-12)


def test_step_is_causal(rng):
    art = _artifact()
    f = rng.normal(size=(100, 2))
    g = f.copy()
    g[60:] += 100.0  # change forces from step 60 on
    ya, yb = (np.array([e.step(k, x[k - 1] if k else np.zeros(2)).copy() for k in range(100)])
              for e, x in ((ConvolutionEngine(art), f), (ConvolutionEngine(art), g)))
    assert np.array_equal(ya[:61], yb[:61])  # y[60] uses forces up to 59 only
    assert not np.allclose(ya[61:], yb[61:])


def test_batch_equals_step_to_round_off(small_beam, rng):
    model, ex = small_beam
    art = build_artifact(model, ex)
    f = rng.normal(scale=1e4, size=(ex.n_steps, model.n_inputs))
    eng = ConvolutionEngine(art)
    ys = np.array([eng.step(k, f[k - 1] if k else np.zeros(model.n_inputs)).copy() for k in range(ex.n_steps)])
    yb = ConvolutionEngine(art).batch(f)
    scale = np.abs(ys).max(axis=0)
    assert np.all(np.abs(yb - ys) <= 1e-11 * scale + 1e-25)
    # short history and output subset
    sub = ["strain.ctrl1", "damper0.elongation"]
    yb2 = ConvolutionEngine(art, outputs=sub).batch(f[:100])
    assert np.allclose(yb2, ys[:100, art.output_index(sub)], rtol=1e-11, atol=1e-25)


def test_no_allocation_growth_per_step(rng):
    art = _artifact(n_steps=5000, n_taps=400)
    eng = ConvolutionEngine(art)
    f = rng.normal(size=(5000, 2))
    for k in range(200):
        y = eng.step(k, f[k - 1] if k else f[0])
    first = y
    tracemalloc.start()
    s0 = tracemalloc.take_snapshot()
    for k in range(200, 4000):
        y = eng.step(k, f[k - 1])
    s1 = tracemalloc.take_snapshot()
    tracemalloc.stop()
    grown = sum(st.size_diff for st in s1.compare_to(s0, "filename") if st.size_diff > 0)
    assert grown < 20_000, grown  # bytes, for 3,800 steps: no history kept
    assert y is first  # the same output buffer every step


def test_step_order_and_range_errors():
    art = _artifact(n_steps=5)
    eng = ConvolutionEngine(art)
    with pytest.raises(ValueError, match="expected k = 0"):
        eng.step(1, np.zeros(2))
    for k in range(5):
        eng.step(k, np.zeros(2))
    with pytest.raises(ValueError, match="beyond"):
        eng.step(5, np.zeros(2))
    eng.reset()
    eng.step(0, None)
    with pytest.raises(KeyError, match="nope"):
        ConvolutionEngine(art, outputs=["nope"])
    with pytest.raises(ValueError, match="NaN"):
        ConvolutionEngine(art).batch(np.full((3, 2), np.nan))
    eng = ConvolutionEngine(art)
    eng.step(0, None)
    with pytest.raises(ValueError, match="f_prev"):
        eng.step(1, np.array([0.0, np.nan]))


def test_interface_map_subtracts_brace_elongation():
    names = ["damper0.elongation", "damper0.elongation_rate", "damper1.elongation", "damper1.elongation_rate"]
    im = InterfaceMap(names, [2e8, None], dt=0.5)
    y = np.array([1e-3, 2e-3, 3e-3, 4e-3])
    d, v = im.compute(y, np.array([2e4, 5.0]), np.array([1e4, 1.0]))
    assert np.allclose(d, [1e-3 - 2e4 / 2e8, 3e-3])
    assert np.allclose(v, [2e-3, 4e-3])  # default: the bridge-point rate (see InterfaceMap)
    im = InterfaceMap(names, [2e8, None], dt=0.5, brace_rate=True)
    d, v = im.compute(y, np.array([2e4, 5.0]), np.array([1e4, 1.0]))
    assert np.allclose(v, [2e-3 - (1e4 / 2e8) / 0.5, 4e-3])


def test_brace_rate_differencing_is_the_unstable_recursion_it_is_documented_to_be():
    """f[k] = -a (f[k-1] - f[k-2]) with a = c1 / (k_brace dt): a root outside the unit circle."""
    c1 = 35.67e-2 * 1e6  # Table 1 c1 at 0 A: kN s/mm -> N s/m
    a = c1 / (6.567e8 / 1024.0)
    roots = np.roots([1.0, a, -a])
    assert a > 0.5 and np.max(np.abs(roots)) > 1.05
