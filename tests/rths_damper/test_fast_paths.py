"""The optimised per-step paths equal the plain statements of the same schemes they are kept beside."""

import numpy as np

from rths_damper.amplifier import AmplifierCoil
from rths_damper.config import PlantConfig
from rths_damper.mr_damper import TanhDamper

DT = 1.0 / 1024.0


def test_coil_fast_path_equals_reference_form():
    cfg = PlantConfig()
    fast = AmplifierCoil(5, DT, cfg.amplifier, cfg.coil)
    ref = AmplifierCoil(5, DT, cfg.amplifier, cfg.coil)
    rng = np.random.default_rng(3)
    for k in range(2000):
        target = rng.choice([0.0, 2.5, 7.5, -7.5, 1.2], size=5)
        enabled = None if k % 7 else rng.random(5) > 0.3
        a = fast.advance(target, enabled).copy()
        b = ref._advance_reference(target, enabled).copy()
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12), k


def test_damper_fast_ros2_step_equals_plain_loop():
    cfg = PlantConfig().damper
    assert cfg.scheme == "ros2"
    fast = TanhDamper(4, DT, cfg)
    ref = TanhDamper(4, DT, cfg)
    rng = np.random.default_rng(5)
    x = v = np.zeros(4)
    for k in range(3000):
        t = (k + 1) * DT
        xb = 2.54e-3 * np.sin(2 * np.pi * 0.5 * t + np.arange(4)) + 1e-5 * rng.normal(size=4)
        vb = 2.54e-3 * 2 * np.pi * 0.5 * np.cos(2 * np.pi * 0.5 * t + np.arange(4))
        i = np.clip(rng.normal(1.2, 1.0, size=4), 0.0, 2.5)
        fa = fast.advance(x, v, xb, vb, i).copy()
        fb = ref._advance_generic(x, v, xb, vb, i).copy()
        assert np.allclose(fa, fb, rtol=1e-11, atol=1e-9 * max(1.0, np.abs(fb).max())), k
        x, v = xb, vb
