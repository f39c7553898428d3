"""Post-processing of a run bag: the third phase of the CI method (report section 4, Table 2).

The damper forces recorded during the RTHS, ``f[k]`` (``DamperMeasurement k``), together with the
truck drive the full bridge model off-line: the artifact is rebuilt from the bag's own
``scenario.yaml`` (through the cache; its hash must equal the ``artifact_hash`` of
``rths_meta.json``, so the model is the one the run used) and ``ConvolutionEngine(artifact).batch(f)``
gives every output: the strain grid along the girder, the damper-point elongations, the
controller strains, the midspan displacement.  The uncontrolled response is the truck response
``y_t`` over the same steps.

Comparison with the on-line result, like with like:

* damper-point elongation: on-line, the interface command plus the brace elongation it subtracted,
  ``displacement_cmd[k] + f[k-1]/k_brace`` (:class:`rths_bridge.convolution.InterfaceMap`); post,
  ``damper{j}.elongation`` of the batch evaluation;
* controller strains: on-line ``SensorOutputs k``; post ``strain.ctrl{i}``.

In lockstep both sides use the same forces and agree to round-off; in real time the on-line
convolution used the latest measurement received when ``f[k-1]`` was late, while post uses the
measurement of every step (a step the bag has no measurement of holds the last one before it),
so the error column measures what the missed deadlines cost.

A bag cut short (a fault) is post-processed up to its last measured step.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rths_common import topics as T
from rths_system.fatigue import FatigueParams, compare

UE = 1e6


@dataclass
class PostResult:
    summary: dict  # JSON-ready
    t: np.ndarray
    output_names: tuple
    y_post: np.ndarray  # (n, n_out) controlled, from the recorded forces
    y_unc: np.ndarray  # (n, n_out) truck only
    forces: np.ndarray  # (n, n_d)
    online: dict = field(default_factory=dict)  # name -> (n,) on-line histories (NaN where missing)
    grid_x_m: np.ndarray | None = None
    env_unc: np.ndarray | None = None
    env_ctrl: np.ndarray | None = None


def _peak(x) -> float:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    return float(np.max(np.abs(x))) if x.size else float("nan")


def _range(x) -> float:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    return float(x.max() - x.min()) if x.size else float("nan")


def _pct(a, b):
    return float(100.0 * (a - b) / b) if b not in (0.0,) and np.isfinite(b) and np.isfinite(a) else None


def _row(quantity, unit, unc, post, online):
    ok = np.isfinite(online)
    pu, pp, po = _peak(unc), _peak(post), _peak(online)
    d = (online - post)[ok]
    scale = float(np.sqrt(np.mean(post[ok] ** 2))) if ok.any() else 0.0
    return {
        "quantity": quantity,
        "unit": unit,
        "uncontrolled_peak": pu,
        "controlled_post_peak": pp,
        "controlled_rths_peak": po,
        "damper_effect_pct": _pct(po, pu),  # RTHS vs uncontrolled (report Table 2, *)
        "error_pct": _pct(po, pp),  # RTHS vs post-processed (report Table 2, **)
        "uncontrolled_range": _range(unc),  # max - min over the run
        "controlled_post_range": _range(post),
        "controlled_rths_range": _range(online),
        "max_abs_diff": float(np.max(np.abs(d))) if d.size else None,
        "rel_rms_diff": float(np.sqrt(np.mean(d ** 2)) / scale) if d.size and scale > 0 else None,
        "steps_compared": int(ok.sum()),
    }


def online_force_used(bag, n: int) -> tuple[np.ndarray, int]:
    """(f_used (n, n_d), stale steps): the force the real-time convolution node used for step k.

    That node uses ``f[k-1]`` when it has received it, else the latest measurement it has
    (``rths_bridge`` convolution node).  Its receive times are not in the bag; the recorder's
    (the bag's log times) stand in for them: ``f_used[k]`` is the force of the highest step whose
    measurement the recorder had received before ``InterfaceCommand k``'s stamp (zeros if none)."""
    m = bag.series(T.DAMPER_MEASUREMENT)
    ic = bag.series(T.INTERFACE_COMMAND)
    n_d = m.fields["force"].shape[1]
    ks = np.flatnonzero(m.present[:n])
    order = np.argsort(m.recv_ns[ks], kind="stable")
    recv_sorted = m.recv_ns[ks][order]
    k_latest = np.maximum.accumulate(ks[order]) if ks.size else ks
    f_used = np.zeros((n, n_d))
    stale = 0
    for k in range(1, n):
        if not ic.present[k]:
            continue
        i = int(np.searchsorted(recv_sorted, ic.stamp_ns[k], side="right")) - 1
        if i < 0:
            stale += 1
            continue
        kl = min(int(k_latest[i]), k - 1)
        stale += kl != k - 1
        f_used[k] = m.fields["force"][kl]
    return f_used, int(stale)


def load_artifact_for_bag(bag, cache: bool = True, progress=None, check_hash: bool = True):
    """(artifact, path) of the run's bridge model, rebuilt from the bag's scenario (cached)."""
    from rths_system.closed_loop import prepare_artifact
    from rths_system.scenario import scenario_from_mapping

    if bag.scenario is None:
        raise FileNotFoundError(f"{bag.path}/scenario.yaml: missing; cannot rebuild the bridge model")
    scn = scenario_from_mapping(bag.scenario, str(bag.path / "scenario.yaml"))
    model = bag.meta.get("model", "beam")
    art, path, _ = prepare_artifact(scn, model=model, cache=cache, progress=progress)
    want = bag.meta.get("artifact_hash")
    got = art.meta.get("model_hash")
    if check_hash and want and want != got:
        raise ValueError(f"artifact hash: the bag's scenario rebuilds model {got}, but the run used {want} "
                         "(changed model code or scenario defaults?)")
    return art, path


def post_process(bag, params: FatigueParams | None = None, artifact=None, cache: bool = True,
                 check_hash: bool = True, progress=None) -> PostResult:
    """Post-process a run bag (path or :class:`rths_system.bagread.RunBag`); see module docstring."""
    from rths_bridge.convolution import ConvolutionEngine
    from rths_bridge.metrics import response_metrics, strain_range_envelope
    from rths_system.bagread import RunBag, load_run_bag

    say = progress or (lambda m: None)
    params = params or FatigueParams()
    if not isinstance(bag, RunBag):
        bag = load_run_bag(bag, progress=progress)
    hash_status = "not checked"
    if artifact is None:
        artifact, _ = load_artifact_for_bag(bag, cache=cache, progress=progress, check_hash=check_hash)
        hash_status = "ok" if check_hash and bag.meta.get("artifact_hash") else hash_status
    elif check_hash and bag.meta.get("artifact_hash"):
        if bag.meta["artifact_hash"] != artifact.meta.get("model_hash"):
            raise ValueError(f"artifact hash: given artifact is {artifact.meta.get('model_hash')}, "
                             f"the run used {bag.meta['artifact_hash']}")
        hash_status = "ok"
    last = bag.last_measured_k
    if last is None:
        raise ValueError(f"{bag.path}: no damper measurement in the bag: nothing to post-process")
    n = min(last + 1, artifact.n_steps)
    f, measured = bag.forces(n)
    n_d = len(artifact.input_names)
    if f.shape[1] != n_d:
        raise ValueError(f"{bag.path}: {f.shape[1]} damper forces per measurement, the model has {n_d} dampers")
    names = tuple(artifact.output_names)
    say(f"post: {n} steps ({int((~measured).sum())} without a measurement, held), {len(names)} outputs")
    y = ConvolutionEngine(artifact).batch(f)
    y_u = artifact.y_truck[:n].copy()
    t = artifact.t[:n].copy()
    meta = artifact.meta["model"]

    # on-line histories, like with like
    kb = meta.get("k_brace_N_per_m", [None] * n_d)
    inv_k = np.array([0.0 if v is None or not np.isfinite(float(v)) else 1.0 / float(v) for v in kb])
    online = {}
    rows = []
    brace_force_source = "f[k-1] (lockstep: the on-line loop waited for it)"
    n_stale = 0
    if T.INTERFACE_COMMAND in bag.steps:
        ic = bag.steps[T.INTERFACE_COMMAND]
        if bag.meta.get("mode") == "realtime":
            f_used, n_stale = online_force_used(bag, n)
            brace_force_source = (f"estimated from the bag's receive times: the latest measurement received before "
                                  f"InterfaceCommand k was sent ({n_stale} steps stale)")
        else:
            f_used = np.vstack([np.zeros((1, n_d)), f[:-1]])
        cmd = ic["displacement"][:n]
        el_on = cmd + inv_k * f_used
        for j in range(n_d):
            nm = f"damper{j}.elongation"
            i = names.index(nm)
            online[nm] = el_on[:, j]
            rows.append(_row(nm, "m", y_u[:, i], y[:, i], el_on[:, j]))
    if T.SENSORS in bag.steps:
        s_on = bag.steps[T.SENSORS]["strain"][:n]
        ctrl = sorted((int(nm[len("strain.ctrl"):]), nm) for nm in names if nm.startswith("strain.ctrl"))
        for c, (_, nm) in enumerate(ctrl[: s_on.shape[1]]):
            i = names.index(nm)
            online[nm] = s_on[:, c]
            rows.append(_row(nm, "m/m", y_u[:, i], y[:, i], s_on[:, c]))
    if T.DAMPER_MEASUREMENT in bag.steps:  # measured stroke vs the post-processed interface command
        dm = bag.steps[T.DAMPER_MEASUREMENT]["displacement"][:n]
        for j in range(min(n_d, dm.shape[1])):
            online[f"damper{j}.measured_stroke"] = dm[:, j]

    freqs = artifact.meta.get("natural_frequencies_hz")
    m_u = response_metrics(t, y_u, names, meta, freqs, None)
    m_c = response_metrics(t, y, names, meta, freqs, f)
    env_u = strain_range_envelope(y_u, names)
    env_c = strain_range_envelope(y, names)
    xg = np.asarray(meta.get("grid_x_m", []), dtype=float)
    max_u, max_c = float(env_u.max()), float(env_c.max())
    mid_u, mid_c = m_u["midspan_strain_range_ue"] / UE, m_c["midspan_strain_range_ue"] / UE
    strain_range = {
        "grid_x_m": xg.tolist(),
        "uncontrolled_ue": (env_u * UE).tolist(),
        "controlled_ue": (env_c * UE).tolist(),
        "max_over_length_ue": {"uncontrolled": max_u * UE, "controlled": max_c * UE},
        "x_of_max_m": {"uncontrolled": m_u["x_of_max_strain_range_m"], "controlled": m_c["x_of_max_strain_range_m"]},
        "midspan_ue": {"uncontrolled": mid_u * UE, "controlled": mid_c * UE},
        "x_of_midspan_station_m": m_u["x_of_midspan_station_m"],
        "reduction_pct": {"max_over_length": _pct(max_c, max_u), "midspan": _pct(mid_c, mid_u)},
    }
    fat = compare(max_u, max_c, params)
    fat["basis"] = "maximum strain range over the girder length (strain.grid*), each case its own maximum"
    fat["midspan"] = compare(mid_u, mid_c, params)
    fat["midspan"]["basis"] = "strain range at the grid station nearest midspan"
    i_crit = int(np.argmax(env_u))
    fat["same_station"] = compare(float(env_u[i_crit]), float(env_c[i_crit]), params)
    fat["same_station"]["basis"] = (f"both cases at the station of the uncontrolled maximum, x = {xg[i_crit]:.3f} m "
                                    "(one detail at a fixed place)")
    fat["same_station"]["x_m"] = float(xg[i_crit])
    planned = bag.meta.get("n_steps")
    summary = {
        "bag": str(bag.path),
        "control": bag.meta.get("control"),
        "mode": bag.meta.get("mode"),
        "layout": bag.meta.get("layout"),
        "model": bag.meta.get("model", "beam"),
        "artifact_hash": artifact.meta.get("model_hash"),
        "artifact_hash_check": hash_status,
        "n_steps": int(n),
        "n_steps_planned": planned,
        "complete": bool(planned is None or n >= int(planned)),
        "steps_without_measurement": int((~measured).sum()),
        "online_brace_force": brace_force_source,
        "online_stale_steps": int(n_stale),
        "duration_s": float(n * artifact.dt),
        "recovered_bag": bool(bag.recovered),
        "table2": rows,
        "strain_range": strain_range,
        "max_strain_range_over_length_ue": {"uncontrolled": max_u * UE, "controlled": max_c * UE},
        "fatigue": fat,
        "responses": {
            "peak_midspan_displacement_m": {"uncontrolled": m_u.get("peak_midspan_displacement_m"),
                                            "controlled": m_c.get("peak_midspan_displacement_m")},
            "peak_damper_force_N": m_c.get("peak_damper_force_N"),
            "outputs": list(names),
        },
    }
    return PostResult(summary=summary, t=t, output_names=names, y_post=y, y_unc=y_u, forces=f, online=online,
                      grid_x_m=xg, env_unc=env_u, env_ctrl=env_c)


def format_table2(rows) -> str:
    """The Table-2-like comparison as text (mm for elongations, microstrain for strains)."""
    lines = [f"{'quantity':<22} {'unit':>4} {'uncontr.':>10} {'post':>10} {'RTHS':>10} {'effect %':>9} {'error %':>9}"]
    keys = ("uncontrolled_peak", "controlled_post_peak", "controlled_rths_peak", "damper_effect_pct", "error_pct")
    merged = []  # consecutive dampers with identical rows (dampers at one point) are shown once
    for r in rows:
        if merged and r["unit"] == merged[-1][0]["unit"] and all(r[k] == merged[-1][0][k] for k in keys) \
                and r["quantity"].startswith("damper") and merged[-1][0]["quantity"].startswith("damper"):
            merged[-1][1].append(r["quantity"])
        else:
            merged.append((r, [r["quantity"]]))
    for r, group in merged:
        r = dict(r)
        if len(group) > 1:
            first, last = group[0].split(".", 1)[0], group[-1].split(".", 1)[0]
            r["quantity"] = f"{first}-{last[len('damper'):]}.{group[0].split('.', 1)[1]}"
        sc, unit = (1e3, "mm") if r["unit"] == "m" else (UE, "ue")

        def v(x):
            return "n/a" if x is None or not np.isfinite(x) else f"{x * sc:10.4f}"

        def p(x):
            return "n/a" if x is None else f"{x:9.3f}"

        lines.append(f"{r['quantity']:<22} {unit:>4} {v(r['uncontrolled_peak']):>10} {v(r['controlled_post_peak']):>10} "
                     f"{v(r['controlled_rths_peak']):>10} {p(r['damper_effect_pct']):>9} {p(r['error_pct']):>9}")
    return "\n".join(lines)


def plot_post(res: PostResult, out_dir) -> list[str]:
    """PNGs: strain range along the girder, strain histories, damper-point displacements."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    names = list(res.output_names)
    s = res.summary
    # 1. strain range along the girder
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(res.grid_x_m, res.env_unc * UE, "k--", label="uncontrolled (truck only)")
    ax.plot(res.grid_x_m, res.env_ctrl * UE, "b-", label=f"controlled ({s.get('control')}, post)")
    ax.set_xlabel("position along the girder x (m)")
    ax.set_ylabel("strain range (microstrain)")
    ax.set_title("Strain range along the girder")
    ax.grid(True, alpha=0.3)
    ax.legend()
    files.append(str(out / "strain_range_along_girder.png"))
    fig.tight_layout()
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    # 2. strain histories: midspan grid station (post vs uncontrolled) and controller sensors (on-line vs post)
    ctrl = [nm for nm in names if nm.startswith("strain.ctrl")]
    fig, axes = plt.subplots(1 + len(ctrl), 1, figsize=(8, 2.2 * (1 + len(ctrl))), sharex=True, squeeze=False)
    xg = res.grid_x_m
    xm = s["strain_range"]["x_of_midspan_station_m"]
    from rths_bridge.metrics import grid_indices

    gi = grid_indices(names)[int(np.argmin(np.abs(xg - xm)))]
    ax = axes[0, 0]
    ax.plot(res.t, res.y_unc[:, gi] * UE, "k--", lw=1, label="uncontrolled")
    ax.plot(res.t, res.y_post[:, gi] * UE, "b-", lw=1, label="controlled (post)")
    ax.set_ylabel(f"x={xg[int(np.argmin(np.abs(xg - xm)))]:.1f} m (ue)")
    ax.legend(fontsize=8)
    for r, nm in enumerate(ctrl, start=1):
        ax = axes[r, 0]
        i = names.index(nm)
        ax.plot(res.t, res.y_unc[:, i] * UE, "k--", lw=1, label="uncontrolled")
        ax.plot(res.t, res.y_post[:, i] * UE, "b-", lw=1, label="post")
        if nm in res.online:
            ax.plot(res.t, res.online[nm] * UE, "r:", lw=1.2, label="RTHS on-line")
        ax.set_ylabel(f"{nm} (ue)")
        ax.legend(fontsize=8)
    axes[-1, 0].set_xlabel("t (s)")
    fig.suptitle("Strain histories")
    fig.tight_layout()
    files.append(str(out / "strain_histories.png"))
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    # 3. damper-point elongations: distinct dampers only (dampers at one point share a history)
    el = [nm for nm in names if nm.startswith("damper") and nm.endswith(".elongation")]
    distinct, seen = [], []
    for nm in el:
        col = res.y_post[:, names.index(nm)]
        if not any(np.array_equal(col, c) for c in seen):
            seen.append(col)
            distinct.append(nm)
    fig, axes = plt.subplots(len(distinct), 1, figsize=(8, 2.4 * max(1, len(distinct))), sharex=True, squeeze=False)
    for r, nm in enumerate(distinct):
        ax = axes[r, 0]
        i = names.index(nm)
        ax.plot(res.t, res.y_unc[:, i] * 1e3, "k--", lw=1, label="uncontrolled")
        ax.plot(res.t, res.y_post[:, i] * 1e3, "b-", lw=1, label="controlled (post)")
        if nm in res.online:
            ax.plot(res.t, res.online[nm] * 1e3, "r:", lw=1.2, label="RTHS on-line")
        ax.set_ylabel(f"{nm} (mm)")
        ax.legend(fontsize=8)
    axes[-1, 0].set_xlabel("t (s)")
    fig.suptitle("Damper-point displacement (elongation): on-line vs post-processed")
    fig.tight_layout()
    files.append(str(out / "damper_displacements.png"))
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    return files
