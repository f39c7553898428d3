import json

import numpy as np
import pytest

from rths_bridge.artifact import FORMAT_VERSION, Artifact, build_artifact, cached_artifact, model_hash
from rths_bridge.beam import build_beam
from rths_bridge.config import BeamConfig, DamperLayout, RunConfig, TruckConfig

KEYS = {"format_version", "model_hash", "dt", "method", "tolerance", "truncation_error", "input_names",
        "output_names", "output_units", "online_outputs", "model"}


def test_save_load_roundtrip_and_sidecar(small_beam, tmp_path):
    model, ex = small_beam
    art = build_artifact(model, ex, method="foh")
    p = art.save(tmp_path / "a.npz")
    side = json.loads(p.with_suffix(".json").read_text())
    assert KEYS <= set(side)
    assert side["format_version"] == FORMAT_VERSION and side["method"] == "foh"
    with np.load(p) as z:
        assert set(z.files) == {"t", "y_truck", "kernels", "meta_json"}
    back = Artifact.load(p)
    assert np.array_equal(back.kernels, art.kernels) and np.array_equal(back.y_truck, art.y_truck)
    assert back.output_names == model.output_names and back.input_names == model.input_names
    assert back.meta["model"]["grid_x_m"] == model.meta["grid_x_m"]
    assert art.kernels.shape == (art.n_taps, model.n_outputs, model.n_inputs)
    assert np.all(art.kernels[0] == 0)


def test_cache_hit_and_hash_sensitivity(tmp_path):
    run = RunConfig(duration=0.5)
    m1, e1 = build_beam(BeamConfig(modes=8), run=run)
    a1, p1 = cached_artifact(m1, e1, cache_dir=tmp_path)
    msgs = []
    a2, p2 = cached_artifact(m1, e1, cache_dir=tmp_path, progress=msgs.append)
    assert p1 == p2 and any("from cache" in m for m in msgs)
    assert p1.name == f"{a1.meta['model_hash']}.npz"
    h = model_hash(m1, e1, "zoh", 1e-3)
    for other in (
        build_beam(BeamConfig(modes=9), run=run),
        build_beam(BeamConfig(modes=8), TruckConfig(speed=25), run=run),
        build_beam(BeamConfig(modes=8), dampers=DamperLayout(angle_deg=30), run=run),
    ):
        assert model_hash(*other, "zoh", 1e-3) != h
    assert model_hash(m1, e1, "foh", 1e-3) != h


def test_bad_format_version_is_rejected(small_beam, tmp_path):
    model, ex = small_beam
    art = build_artifact(model, ex)
    art.meta["format_version"] = 999
    p = art.save(tmp_path / "b.npz")
    with pytest.raises(ValueError, match="format_version"):
        Artifact.load(p)


def test_artifact_rejects_nan():
    with pytest.raises(ValueError, match="NaN"):
        Artifact(t=np.zeros(2), y_truck=np.full((2, 1), np.nan), kernels=np.zeros((2, 1, 0)),
                 meta={"dt": 1.0, "input_names": [], "output_names": ["a"], "output_units": ["m"]})
