"""What is in a run bag: topics, types, counts, duration, step gaps, latency (core of ``./rths inspect``).

The latency summary comes from the bag's ``monitor.json`` (the latency monitor node's own
figures) when present, else it is recomputed from the bag with
:class:`rths_system.monitor.LatencyMonitor` using the header stamps and the bag's log times (the
recorder's receive times): ``latency_source`` says which.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rths_common import topics as T

LATENCY_KEYS = ("loop_latency_p50_us", "loop_latency_p99_us", "loop_latency_max_us", "loop_latency_mean_us",
                "missed_fraction", "deadline_misses", "unanswered_steps", "deadline_us", "steps")


def inspect_summary(bag) -> dict:
    """JSON-ready summary of a :class:`rths_system.bagread.RunBag`."""
    from rths_system.bagread import MEASUREMENT_STATUS, latency_from_bag

    if bag.monitor and bag.monitor.get("loop_latency_p50_us", "absent") != "absent":
        lat, source = bag.monitor, "monitor.json"
    else:
        lat, source = latency_from_bag(bag), "recomputed from the bag (recorder receive times)"
    out = {
        "bag": str(bag.path),
        "topics": {tp: {"type": v["type"], "count": v["count"]} for tp, v in bag.topics.items()},
        "message_count": int(sum(v["count"] for v in bag.topics.values())),
        "duration_s": bag.duration_s,
        "n_steps": bag.n_steps,
        "n_steps_planned": bag.meta.get("n_steps"),
        "simulated_s": bag.n_steps * bag.dt,
        "last_measured_k": bag.last_measured_k,
        "complete": bool(bag.meta.get("n_steps") is None or (bag.last_measured_k is not None
                                                            and bag.last_measured_k + 1 >= int(bag.meta["n_steps"]))),
        "recovered_bag": bag.recovered,
        "step_gaps": bag.step_gaps(),
        "latency_source": source,
    }
    for key in LATENCY_KEYS:
        out[key] = lat.get(key)
    out["latency_topics"] = lat.get("topics", {})
    out["heartbeats"] = {"final": bag.heartbeats.final_states(), "faults": bag.heartbeats.faults()}
    if T.DAMPER_MEASUREMENT in bag.steps:
        stt = bag.steps[T.DAMPER_MEASUREMENT]["status"]
        vals = stt[np.isfinite(stt)].astype(int)
        out["measurement_status"] = {MEASUREMENT_STATUS.get(int(v), str(int(v))): int(np.count_nonzero(vals == v))
                                     for v in np.unique(vals)}
    out["run"] = {k: bag.meta.get(k) for k in ("control", "mode", "layout", "damper", "model", "artifact_hash", "dt", "overrides")}
    return out


def _frac(v) -> str:
    return "n/a" if v is None else f"{100 * v:.3f} %"


def format_summary(s: dict) -> str:
    def us(v):
        return "n/a" if v is None else f"{v:,.1f} us"

    lines = [f"bag {s['bag']}: {s['message_count']} messages over {s['duration_s']:.3f} s wall, "
             f"{s['n_steps']} steps ({s['simulated_s']:.3f} s simulated"
             + (f" of {s['n_steps_planned']} planned" if s.get("n_steps_planned") else "") + ")"
             + ("" if s["complete"] else "  [cut short]") + ("  [recovered from a damaged file]" if s["recovered_bag"] else "")]
    r = s["run"]
    lines.append(f"run: control {r.get('control')}, mode {r.get('mode')}, layout {r.get('layout')}, model {r.get('model')}, "
                 f"artifact {r.get('artifact_hash')}")
    lines.append(f"{'topic':<28} {'type':<40} {'count':>7}  step gaps")
    for tp, v in s["topics"].items():
        g = s["step_gaps"].get(tp)
        gs = "" if g is None else (f"{g['missing']} missing in {g['n_gaps']} gaps" + (f", {g['duplicated']} duplicated" if g["duplicated"] else "")
                                   if g["missing"] or g["duplicated"] else "none")
        lines.append(f"{tp:<28} {v['type']:<40} {v['count']:>7}  {gs}")
    lines.append(f"loop latency ({s['latency_source']}): p50 {us(s['loop_latency_p50_us'])}, p99 {us(s['loop_latency_p99_us'])}, "
                 f"max {us(s['loop_latency_max_us'])}; deadline misses {s.get('deadline_misses')}, unanswered {s.get('unanswered_steps')}, "
                 f"missed fraction {_frac(s['missed_fraction'])}")
    if s.get("measurement_status"):
        lines.append("damper status: " + ", ".join(f"{k} {v}" for k, v in s["measurement_status"].items()))
    hb = s["heartbeats"]
    if hb["final"]:
        lines.append("nodes (last heartbeat): " + ", ".join(f"{n}={v['state']}@{v['k']}" for n, v in sorted(hb["final"].items())))
    if hb["faults"]:
        lines.append("faults: " + ", ".join(f"{f['node']} at k={f['k']}" for f in hb["faults"][:10]))
    return "\n".join(lines)


def plot_bag(bag, out_dir) -> list[str]:
    """Time histories as PNGs: interface displacement, strains, damper forces, currents, loop latency."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = np.arange(bag.n_steps) * bag.dt
    files = []

    def one(name, title, series):
        """series: list of (label, t, (n, w) array, scale, unit)"""
        fig, axes = plt.subplots(len(series), 1, figsize=(8, 2.6 * len(series)), sharex=True, squeeze=False)
        for ax, (label, tt, a, scale, unit) in zip(axes[:, 0], series):
            a = np.atleast_2d(a.T).T
            for c in range(a.shape[1]):
                col = a[:, c]
                if c > 0 and np.array_equal(col, a[:, c - 1], equal_nan=True):
                    continue  # identical histories (dampers at one point): draw once
                ax.plot(tt, col * scale, lw=0.9, label=f"[{c}]")
            ax.set_ylabel(f"{label} ({unit})")
            ax.grid(True, alpha=0.3)
            if 1 < a.shape[1] <= 16:
                ax.legend(fontsize=7, ncol=4)
        axes[-1, 0].set_xlabel("t = k dt (s)")
        fig.suptitle(title)
        fig.tight_layout()
        files.append(str(out / name))
        fig.savefig(files[-1], dpi=110)
        plt.close(fig)

    S = bag.steps
    if T.INTERFACE_COMMAND in S:
        one("interface_displacement.png", "Interface command (damper stroke target)",
            [("displacement", t, S[T.INTERFACE_COMMAND]["displacement"], 1e3, "mm"),
             ("velocity", t, S[T.INTERFACE_COMMAND]["velocity"], 1e3, "mm/s")]
            + ([("measured", t, S[T.DAMPER_MEASUREMENT]["displacement"], 1e3, "mm")] if T.DAMPER_MEASUREMENT in S else []))
    if T.SENSORS in S:
        ser = [("strain", t, S[T.SENSORS]["strain"], 1e6, "ue")]
        if T.TRUCK_RESPONSE in S:
            ser.append(("truck only", t, S[T.TRUCK_RESPONSE]["strain"], 1e6, "ue"))
        one("strains.png", "Controller strains (on-line) and truck-only strains", ser)
    if T.DAMPER_MEASUREMENT in S:
        one("damper_forces.png", "Damper forces (load cells)", [("force", t, S[T.DAMPER_MEASUREMENT]["force"], 1e-3, "kN")])
        ser = [("measured current", t, S[T.DAMPER_MEASUREMENT]["current"], 1.0, "A")]
        if T.DAMPER_COMMAND in S:
            ser.insert(0, ("command current", t, S[T.DAMPER_COMMAND]["current"], 1.0, "A"))
        one("currents.png", "Damper coil currents", ser)
    if T.INTERFACE_COMMAND in S and T.DAMPER_MEASUREMENT in S:
        ic, dm = S[T.INTERFACE_COMMAND], S[T.DAMPER_MEASUREMENT]
        ok = ic.present & dm.present
        lat = np.where(ok, (dm.recv_ns - ic.stamp_ns) * 1e-3, np.nan)
        fig, ax = plt.subplots(figsize=(8, 3.2))
        ax.plot(t, lat, ".", ms=2, label="loop latency (bag receive - interface stamp)")
        ax.axhline(bag.dt * 1e6, color="r", lw=1, label="deadline dt")
        ax.set_yscale("log")
        ax.set_xlabel("t = k dt (s)")
        ax.set_ylabel("us")
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.set_title("Loop latency per step")
        fig.tight_layout()
        files.append(str(out / "loop_latency.png"))
        fig.savefig(files[-1], dpi=110)
        plt.close(fig)
    return files
