import numpy as np
import pytest

from rths_bridge.beam import build_beam
from rths_bridge.config import BeamConfig, DamperLayout, RunConfig


@pytest.fixture(scope="module")
def small_beam():
    """Beam with 12 modes (several above the 512 Hz Nyquist frequency), 2 dampers, 1.5 s."""
    model, ex = build_beam(
        BeamConfig(modes=12, grid_points=11),
        dampers=DamperLayout(per_end=1),
        run=RunConfig(duration=1.5),
    )
    return model, ex


@pytest.fixture
def rng():
    return np.random.default_rng(1234)
