"""Post-processing: a synthetic bag (forces known, on-line part computed by the on-line engine) gives
the direct batch evaluation; the on-line comparison is exact in lockstep; a cut-short bag works."""

import json

import numpy as np
import pytest

from bagtools import DT_NS, T0_NS, BagWriter, write_side_files, write_step
from rths_bridge.convolution import ConvolutionEngine, InterfaceMap
from rths_bridge.metrics import strain_range_envelope
from rths_bridge.online import OnlineLayout
from rths_system.closed_loop import prepare_artifact
from rths_system.fatigue import FatigueParams
from rths_system.post import post_process
from rths_system.scenario import scenario_from_mapping

SCENARIO = {"bridge": {"modes": 8, "grid_points": 11}, "dampers": {"per_end": 1}, "run": {"duration": 0.4}}


art_cache_dir = []  # the module's artifact cache directory


@pytest.fixture(scope="module")
def art(tmp_path_factory):
    import os

    cache = tmp_path_factory.mktemp("cache")
    old = os.environ.get("RTHS_CACHE_DIR")
    os.environ["RTHS_CACHE_DIR"] = str(cache)
    art_cache_dir[:] = [str(cache)]
    a, path, _ = prepare_artifact(scenario_from_mapping(SCENARIO), "beam")
    yield a
    if old is None:
        os.environ.pop("RTHS_CACHE_DIR")
    else:
        os.environ["RTHS_CACHE_DIR"] = old


@pytest.fixture(autouse=True)
def _cache(art, monkeypatch):
    """Every test sees the module's artifact cache (post rebuilds the artifact through it)."""
    monkeypatch.setenv("RTHS_CACHE_DIR", art_cache_dir[0])


def known_forces(art):
    n, n_d = art.n_steps, len(art.input_names)
    t = art.t
    f = np.stack([2e4 * np.sin(2 * np.pi * (3 + j) * t) * np.exp(-t) for j in range(n_d)], axis=1)
    return f


def write_run(path, art, f, n_written=None, meta_extra=None, hash_=None, drop=(), latency_ns=None):
    """A run bag: on-line outputs from the on-line engine driven by the known forces.

    With ``latency_ns`` (per step) the run is real-time-like: DamperMeasurement k arrives
    latency_ns[k] after InterfaceCommand k was sent, and step k uses the latest measurement that had
    arrived when InterfaceCommand k was sent (f[k-1] if on time), as the convolution node does.
    Returns the on-line outputs y (n, n_online)."""
    online = list(art.online_outputs)
    eng = ConvolutionEngine(art, outputs=online)
    kb = art.meta["model"]["k_brace_N_per_m"]
    imap = InterfaceMap(online, kb, art.dt)
    lay = OnlineLayout(online)
    n_d = f.shape[1]
    y_t_online = art.y_truck[:, art.output_index(online)]
    bw = BagWriter(path)
    n = art.n_steps if n_written is None else n_written
    zero = np.zeros(n_d)
    lat = np.full(n, 300_000) if latency_ns is None else np.asarray(latency_ns)
    t_ic = T0_NS + np.arange(n) * DT_NS + 20_000  # InterfaceCommand k's stamp (bagtools.write_step)
    ys = np.zeros((n, len(online)))
    for k in range(n):
        used = [m for m in range(k) if t_ic[m] + lat[m] <= t_ic[k]]  # measurements arrived before step k
        fp = f[max(used)] if used else zero
        fp2 = f[k - 2] if k >= 2 else zero
        y = eng.step(k, fp)
        ys[k] = y
        disp, vel = imap.compute(y, fp, fp2)
        write_step(bw, k, lay.split_rows(y_t_online[k]), disp, vel, y[lay.i_strain], np.full(n_d, 2.0), f[k],
                   disp + 1e-6, np.full(n_d, 1.9), np.zeros(n_d, dtype=int), loop_latency_ns=int(lat[k]),
                   skip_measurement=k in drop)
    bw.close()
    meta = {"artifact_hash": art.meta["model_hash"] if hash_ is None else hash_, "control": "semiactive",
            "mode": "lockstep", "layout": "composed", "model": "beam", "n_steps": art.n_steps, "dt": art.dt}
    meta.update(meta_extra or {})
    write_side_files(path, SCENARIO, meta)
    return ys


def test_post_equals_direct_batch_and_online(tmp_path, art):
    f = known_forces(art)
    write_run(tmp_path / "b", art, f)
    res = post_process(tmp_path / "b", FatigueParams())
    s = res.summary
    y_direct = ConvolutionEngine(art).batch(f)
    assert res.y_post.shape == y_direct.shape
    assert np.allclose(res.y_post, y_direct, rtol=0, atol=1e-12 * np.abs(y_direct).max())
    assert np.array_equal(res.y_unc, art.y_truck)
    assert np.array_equal(res.forces, f)
    assert s["artifact_hash_check"] == "ok" and s["complete"] and s["n_steps"] == art.n_steps
    # like with like: on-line damper-point elongation and strains equal the post-processed ones
    rows = {r["quantity"]: r for r in s["table2"]}
    assert set(rows) == {"damper0.elongation", "damper1.elongation", "strain.ctrl0", "strain.ctrl1", "strain.ctrl2"}
    for r in rows.values():
        assert abs(r["error_pct"]) < 1e-7 and r["rel_rms_diff"] < 1e-9
        assert r["steps_compared"] == art.n_steps
    names = list(art.output_names)
    i0 = names.index("damper0.elongation")
    assert rows["damper0.elongation"]["uncontrolled_peak"] == pytest.approx(np.abs(art.y_truck[:, i0]).max())
    assert rows["damper0.elongation"]["controlled_post_peak"] == pytest.approx(np.abs(y_direct[:, i0]).max())
    assert rows["damper0.elongation"]["controlled_post_range"] == pytest.approx(np.ptp(y_direct[:, i0]))
    po, pu = rows["damper0.elongation"]["controlled_rths_peak"], rows["damper0.elongation"]["uncontrolled_peak"]
    assert rows["damper0.elongation"]["damper_effect_pct"] == pytest.approx(100 * (po - pu) / pu)
    # strain range and fatigue from the strain grid
    env_c = strain_range_envelope(y_direct, names)
    env_u = strain_range_envelope(art.y_truck, names)
    assert s["max_strain_range_over_length_ue"]["controlled"] == pytest.approx(env_c.max() * 1e6)
    assert s["max_strain_range_over_length_ue"]["uncontrolled"] == pytest.approx(env_u.max() * 1e6)
    assert s["fatigue"]["life_ratio"] == pytest.approx((env_u.max() / env_c.max()) ** 3)
    assert len(s["strain_range"]["controlled_ue"]) == 11
    json.dumps(s)  # JSON-ready


def test_cut_short_bag_is_post_processed_to_its_last_step(tmp_path, art):
    f = known_forces(art)
    write_run(tmp_path / "b", art, f, n_written=150)
    res = post_process(tmp_path / "b")
    assert res.summary["n_steps"] == 150 and not res.summary["complete"]
    y_direct = ConvolutionEngine(art).batch(f[:150])
    assert np.allclose(res.y_post, y_direct, rtol=0, atol=1e-12 * np.abs(y_direct).max())
    assert np.array_equal(res.y_unc, art.y_truck[:150])
    assert all(abs(r["error_pct"]) < 1e-7 for r in res.summary["table2"])


def test_steps_without_measurement_hold_the_last_force(tmp_path, art):
    f = known_forces(art)
    write_run(tmp_path / "b", art, f, n_written=120, drop={30, 31, 90})
    res = post_process(tmp_path / "b")
    held = f[:120].copy()
    held[30] = held[31] = f[29]
    held[90] = f[89]
    assert res.summary["steps_without_measurement"] == 3
    assert np.array_equal(res.forces, held)
    y_direct = ConvolutionEngine(art).batch(held)
    assert np.allclose(res.y_post, y_direct, rtol=0, atol=1e-12 * np.abs(y_direct).max())


def test_realtime_online_side_is_reconstructed_with_the_force_it_used(tmp_path, art):
    f = known_forces(art)
    rng = np.random.default_rng(3)
    lat = np.where(rng.uniform(size=200) < 0.3, 2_500_000, 300_000)  # 30 % of the measurements late
    y_on = write_run(tmp_path / "b", art, f, n_written=200, meta_extra={"mode": "realtime"}, latency_ns=lat)
    res = post_process(tmp_path / "b")
    online = list(art.online_outputs)
    for j in range(2):
        ref = y_on[:, online.index(f"damper{j}.elongation")]
        assert np.allclose(res.online[f"damper{j}.elongation"], ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    assert res.summary["online_stale_steps"] == int(np.count_nonzero(lat[:199] > DT_NS))
    # post uses every step's own force, so it differs from the stale on-line loop, and says by how much
    y_direct = ConvolutionEngine(art).batch(f[:200])
    assert np.allclose(res.y_post, y_direct, rtol=0, atol=1e-12 * np.abs(y_direct).max())
    assert max(r["rel_rms_diff"] for r in res.summary["table2"]) > 1e-6


def test_hash_mismatch_is_refused(tmp_path, art):
    write_run(tmp_path / "b", art, known_forces(art), n_written=20, hash_="0123456789abcdef0123")
    with pytest.raises(ValueError, match="artifact hash"):
        post_process(tmp_path / "b")
    assert post_process(tmp_path / "b", check_hash=False).summary["artifact_hash_check"] == "not checked"


def test_post_cli_writes_json_and_plots(tmp_path, art):
    from rths_system.cli import main

    write_run(tmp_path / "b", art, known_forces(art), n_written=200)
    out = tmp_path / "post.json"
    rc = main(["post", str(tmp_path / "b"), "--json", str(out), "--plot", str(tmp_path / "plots"),
               "--category", "C", "--adtt-sl", "500", "--e-steel-gpa", "199.9"])
    assert rc == 0
    s = json.loads(out.read_text())
    for key in ("fatigue", "strain_range", "table2", "max_strain_range_over_length_ue"):
        assert key in s
    fz = s["fatigue"]
    assert set(fz) >= {"uncontrolled_years", "controlled_years", "life_ratio", "parameters"}
    assert fz["parameters"]["category"] == "C" and fz["parameters"]["adtt_sl"] == 500
    assert fz["parameters"]["E_Pa"] == pytest.approx(199.9e9)
    for png in ("strain_range_along_girder.png", "strain_histories.png", "damper_displacements.png"):
        assert (tmp_path / "plots" / png).stat().st_size > 1000
