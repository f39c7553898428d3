"""``./rths study``: the off-line study of report section 2.3 (all four control modes).

Runs ``uncontrolled``, ``passive-off`` (0 A), ``passive-on`` (2.5 A) and ``semiactive`` (LQG +
clipped-optimal) through the same off-line closed loop as ``./rths simulate`` and writes

* ``--json OUT.json``: ``{"modes": {mode: <the simulate JSON of that mode> + "reduction",
  "midspan_reduction"}, "report": ..., "table_markdown": ..., "settings": ...}``; ``reduction``
  is ``1 - max_strain_range_over_length_ue / uncontrolled``, a fraction (report: 0.27), and
  ``midspan_reduction`` the same for the midspan strain range;
* ``--plot DIR``: PNGs like the report's Figures 7-10 (midspan strain, damper forces and
  currents of the passive cases, force and current of the semiactive case, strain range over
  the length) and ``study_table.md`` (the markdown table, also printed).

Section 2.3 is a *pure simulation* (no actuator, no test rig).  Unless ``--rig`` is given, the
study therefore applies these overrides before the user's ``--set`` ones (see
docs/controller.md, "Study settings"):

* ``plant.actuator.model=ideal`` -- the damper sees the bridge motion itself, not a 20 Hz servo
  actuator;
* ``dampers.brace=false`` -- the brace compliance is left out: the explicit brace correction of
  the interface command (``f[k-1]/k_brace``, and its backward-difference rate) makes the 0 A
  loop chatter at the Nyquist frequency and trip the velocity interlock with an ideal actuator.
"""

from __future__ import annotations

NAME = "study"
HELP = "report section 2.3: all four control modes, Figures 7-10 style PNGs, JSON and a table vs the report"

MODES = ("uncontrolled", "passive-off", "passive-on", "semiactive")
PURE_SIMULATION = ("plant.actuator.model=ideal", "dampers.brace=false")

#: The report's numbers (section 2.3 and conclusion), microstrain.
REPORT = {
    "max_strain_range_over_length_ue": {"uncontrolled": 45.0, "semiactive": 33.0},
    "reduction": {"semiactive": 0.27},
    "midspan_strain_range_ue": {"uncontrolled": 40.0, "semiactive": 32.0},
    "uncontrolled_free_vibration_peak_to_peak_ue": 5.0,
    "source": "report section 2.3 (Figures 7 and 10) and the conclusion",
}


def add_arguments(parser) -> None:
    parser.add_argument("--json", metavar="OUT.json", help="write the study JSON here (default: stdout)")
    parser.add_argument("--plot", metavar="DIR", help="write the Figure 7-10 style PNGs and study_table.md here")
    parser.add_argument("--scenario", metavar="FILE", help="scenario YAML (default: built-in defaults)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a scenario field (repeatable; applied after the study's own settings)")
    parser.add_argument("--rig", action="store_true",
                        help="keep the scenario's actuator and brace (RTHS rig) instead of the pure-simulation settings")
    parser.add_argument("--search", action="store_true",
                        help="also sweep the semiactive controller weights one at a time around the scenario's "
                             "(SEARCH_GRID) and record every result under 'search' in the JSON")
    parser.add_argument("--model", choices=("beam", "fe"), default="beam", help="bridge model (default: beam)")
    parser.add_argument("--no-cache", action="store_true", help="do not read or write the artifact cache")


def _fmt(x, nd=1):
    return "-" if x is None else f"{x:.{nd}f}"


def free_vibration_peak_to_peak(result, t_exit: float | None, midspan_index: int, f1_hz: float | None):
    """Peak-to-peak (microstrain) of the midspan free vibration after the last axle has left.

    The strain after the exit is the sum of a slow return to zero (fast for the uncontrolled
    bridge, slow when the dampers hold it) and the free vibration at the fundamental period
    ``T1 = 1/f1``.  The slow part is removed by a centred moving average over ``T1``; the
    peak-to-peak of the rest is taken where the whole window lies after the exit.
    """
    import numpy as np

    if t_exit is None or not f1_hz:
        return None
    dt = float(result.t[1] - result.t[0])
    w = max(1, int(round(1.0 / (f1_hz * dt))))
    sel = np.flatnonzero(result.t >= t_exit)
    if sel.size < 2 * w:
        return None
    y = result.y[sel, midspan_index]
    trend = np.convolve(y, np.ones(w) / w, mode="valid")  # trend[i] = mean(y[i : i + w])
    h = w // 2
    osc = y[h : h + trend.size] - trend
    return float((osc.max() - osc.min()) * 1e6)


def table_markdown(modes: dict) -> str:
    rows = [
        "| quantity | report | uncontrolled | passive-off | passive-on | semiactive |",
        "|---|---|---|---|---|---|",
    ]

    def row(label, key, report, nd=1, pct=False):
        vals = []
        for m in MODES:
            v = modes[m].get(key)
            vals.append("-" if v is None else (f"{100 * v:.1f} %" if pct else _fmt(v, nd)))
        rows.append(f"| {label} | {report} | " + " | ".join(vals) + " |")

    row("max strain range over the length (ue)", "max_strain_range_over_length_ue", "45 -> 33 (semiactive)")
    row("reduction of the max strain range", "reduction", "27 % (semiactive)", pct=True)
    row("midspan strain range (ue)", "midspan_strain_range_ue", "40 -> 32 (semiactive)")
    row("reduction of the midspan range", "midspan_reduction", "20 % (semiactive)", pct=True)
    row("midspan free vibration after exit, peak-to-peak less the slow trend (ue)", "free_vibration_peak_to_peak_ue",
        "5 (uncontrolled); highly damped (controlled)", nd=2)
    row("residual strain after exit (ue, mean of the last 0.5 s)", "residual_strain_after_exit_ue",
        "ratcheting with passive-on (not quantified)", nd=2)
    peak_f = {m: (max(modes[m]["peak_force_kN"]) if modes[m]["peak_force_kN"] else 0.0) for m in MODES}
    peak_i = {m: (max(modes[m]["peak_current_A"]) if modes[m]["peak_current_A"] else 0.0) for m in MODES}
    energy = {m: (sum(modes[m]["damper_energy_J"]) if modes[m]["damper_energy_J"] else 0.0) for m in MODES}
    rows.append("| peak damper force (kN) | well below 200 | " + " | ".join(_fmt(peak_f[m]) for m in MODES) + " |")
    rows.append("| peak coil current (A) | 0 / 2.5 / up to 7.5 command | " + " | ".join(_fmt(peak_i[m], 2) for m in MODES) + " |")
    rows.append("| energy dissipated by all dampers (J) | - | " + " | ".join(_fmt(energy[m]) for m in MODES) + " |")
    return "\n".join(rows) + "\n"


def plot_study(results: dict, modes: dict, outdir) -> list:
    """Figures 7-10 style PNGs; returns their paths."""
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from rths_bridge.metrics import grid_indices

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    colors = {"uncontrolled": "k", "passive-off": "tab:blue", "passive-on": "tab:red", "semiactive": "tab:green"}
    styles = {"uncontrolled": "-", "passive-off": "--", "passive-on": "-.", "semiactive": "-"}
    widths = {"uncontrolled": 1.2, "passive-off": 1.2, "passive-on": 2.6, "semiactive": 1.2}  # on-top visibility
    paths = []
    unc = modes["uncontrolled"]
    xg = np.asarray(unc["grid_x_m"])
    i_mid = int(np.argmin(np.abs(xg - unc["x_of_midspan_station_m"])))
    t_exit = unc.get("truck_exit_time_s")

    # Figure 7: midspan strain
    fig, ax = plt.subplots(figsize=(8, 4))
    for m in MODES:
        r = results[m]
        g = grid_indices(r.output_names)
        ax.plot(r.t, r.y[:, g[i_mid]] * 1e6, styles[m], color=colors[m], lw=widths[m],
                label=f"{m} (range {modes[m]['midspan_strain_range_ue']:.1f})")
    if t_exit:
        ax.axvline(t_exit, color="0.5", lw=0.8, ls=":", label="last axle leaves")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("midspan strain (microstrain)")
    ax.set_title("Midspan strain due to the crossing truck (cf. report Figure 7)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = out / "fig7_midspan_strain.png"
    fig.savefig(p, dpi=120)
    plt.close(fig)
    paths.append(p)

    # Figure 8: forces and currents, constant-current cases (and semiactive for comparison)
    nd = len(results["passive-on"].input_names)
    js = sorted({0, nd - 1})
    fig, axes = plt.subplots(2, len(js), figsize=(5 * len(js), 6), sharex=True, squeeze=False)
    for c, j in enumerate(js):
        for m in ("passive-off", "passive-on", "semiactive"):
            r = results[m]
            axes[0, c].plot(r.t, r.forces[:, j] / 1e3, styles[m], color=colors[m], lw=1.1, label=m)
            axes[1, c].plot(r.t, r.extras["current"][:, j], styles[m], color=colors[m], lw=1.1, label=m)
        x_j = results["passive-on"].meta.get("damper_x_m", [None] * nd)[j]
        axes[0, c].set_title(f"damper {j}" + (f" at x = {x_j:.2f} m" if x_j is not None else ""))
        axes[0, c].set_ylabel("force (kN, tension +)")
        axes[1, c].set_ylabel("coil current (A)")
        axes[1, c].set_xlabel("time (s)")
        for a in axes[:, c]:
            a.grid(alpha=0.3)
            a.legend(fontsize=8)
    fig.suptitle("MR damper force and current due to the crossing truck (cf. report Figure 8)")
    fig.tight_layout()
    p = out / "fig8_damper_force_current.png"
    fig.savefig(p, dpi=120)
    plt.close(fig)
    paths.append(p)

    # Figure 9: semiactive force (measured and desired) and current (command and coil)
    r = results["semiactive"]
    fig, axes = plt.subplots(2, len(js), figsize=(5 * len(js), 6), sharex=True, squeeze=False)
    for c, j in enumerate(js):
        axes[0, c].plot(r.t, r.forces[:, j] / 1e3, color="tab:green", lw=1.2, label="measured f")
        if "desired_force" in r.extras:
            fd = r.extras["desired_force"][:, j] / 1e3
            lim = 3 * max(1e-9, np.abs(r.forces[:, j]).max() / 1e3)
            axes[0, c].plot(r.t, np.clip(fd, -lim, lim), color="0.4", lw=0.8, ls="--",
                            label="LQG desired (clipped to the plot)")
        axes[1, c].plot(r.t, r.extras["current_cmd"][:, j], color="tab:orange", lw=0.8, label="current command")
        axes[1, c].plot(r.t, r.extras["current"][:, j], color="tab:green", lw=1.2, label="coil current")
        axes[0, c].set_title(f"semiactive, damper {j}")
        axes[0, c].set_ylabel("force (kN, tension +)")
        axes[1, c].set_ylabel("current (A)")
        axes[1, c].set_xlabel("time (s)")
        for a in axes[:, c]:
            if t_exit:
                a.axvline(t_exit, color="0.5", lw=0.8, ls=":")
            a.grid(alpha=0.3)
            a.legend(fontsize=8)
    fig.suptitle("Force output and current input for semiactive control (cf. report Figure 9)")
    fig.tight_layout()
    p = out / "fig9_semiactive_force_current.png"
    fig.savefig(p, dpi=120)
    plt.close(fig)
    paths.append(p)

    # Figure 10: strain range over the length
    fig, ax = plt.subplots(figsize=(8, 4))
    for m in MODES:
        ax.plot(modes[m]["grid_x_m"], modes[m]["strain_range_envelope_ue"], styles[m], color=colors[m], lw=widths[m],
                label=f"{m} (max {modes[m]['max_strain_range_over_length_ue']:.1f})")
    ax.set_xlabel("x along the span (m)")
    ax.set_ylabel("strain range (microstrain)")
    ax.set_title("Strain range over the length of the bridge (cf. report Figure 10)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = out / "fig10_strain_range_over_length.png"
    fig.savefig(p, dpi=120)
    plt.close(fig)
    paths.append(p)
    return paths


#: One-at-a-time sweep of the semiactive design around the scenario's controller section
#: (``--search``).  Each entry: a controller field and the values tried.
SEARCH_GRID = {
    "force_weight": [1e-8, 1e-6, 1e-4, 1e-2, 1.0],
    "output_weighting": ["sum", "each"],
    "design_modes": [1, 3, 6],
    "hold_band": [0.0, 0.1, 0.3],
    "hold_band_N": [0.0, 50.0, 500.0],
    "process_noise_kN": [1.0, 10.0, 100.0],
}


def weight_search(scenario, artifact, artifact_path, model="beam", progress=None) -> list:
    """Semiactive runs for the one-at-a-time sweep of :data:`SEARCH_GRID`, best first.

    Ranked by the max strain range over the length, then by the residual strain after exit.
    """
    from dataclasses import replace

    from rths_system.closed_loop import run_closed_loop

    say = progress or (lambda msg: None)
    out = []
    seen = set()
    for field_name, values in SEARCH_GRID.items():
        for v in values:
            ctl = scenario.controller.from_dict({**scenario.controller.to_dict(), field_name: v})
            key = tuple(sorted(ctl.to_dict().items()))
            if key in seen:
                continue
            seen.add(key)
            r = run_closed_loop(replace(scenario, controller=ctl), "semiactive", model=model,
                                artifact=artifact, artifact_path=artifact_path)
            m = r.metrics()
            row = {"changed": {field_name: v},
                   "max_strain_range_over_length_ue": m["max_strain_range_over_length_ue"],
                   "midspan_strain_range_ue": m["midspan_strain_range_ue"],
                   "residual_strain_after_exit_ue": m["residual_strain_after_exit_ue"],
                   "semiactive_action_fractions": m.get("semiactive_action_fractions")}
            out.append(row)
            say(f"search {field_name}={v}: max strain range {row['max_strain_range_over_length_ue']:.3f} ue, "
                f"residual {_fmt(row['residual_strain_after_exit_ue'], 3)} ue")
    out.sort(key=lambda r: (r["max_strain_range_over_length_ue"], abs(r["residual_strain_after_exit_ue"] or 0.0)))
    return out


def run_study(scenario, model: str = "beam", cache: bool = True, progress=None):
    """(results by mode, per-mode JSON dicts): the four modes on one shared artifact."""
    import time

    from rths_bridge.metrics import grid_indices
    from rths_system.closed_loop import prepare_artifact, run_closed_loop

    say = progress or (lambda msg: None)
    art, path, _ = prepare_artifact(scenario, model, cache, progress)
    results, modes = {}, {}
    for m in MODES:
        t0 = time.perf_counter()
        r = run_closed_loop(scenario, m, model=model, cache=cache, artifact=art, artifact_path=path)
        js = r.metrics()
        js["model"] = model
        if path:
            js["artifact"] = path
        xg = js["grid_x_m"]
        i_mid = min(range(len(xg)), key=lambda i: abs(xg[i] - js["x_of_midspan_station_m"]))
        js["free_vibration_peak_to_peak_ue"] = free_vibration_peak_to_peak(
            r, js.get("truck_exit_time_s"), grid_indices(r.output_names)[i_mid],
            (js.get("natural_frequencies_hz") or [None])[0])
        results[m], modes[m] = r, js
        say(f"{m}: max strain range {js['max_strain_range_over_length_ue']:.2f} ue, midspan "
            f"{js['midspan_strain_range_ue']:.2f} ue, residual {_fmt(js['residual_strain_after_exit_ue'], 2)} ue "
            f"({time.perf_counter() - t0:.1f} s)")
    base = modes["uncontrolled"]
    for m in MODES:
        js = modes[m]
        js["reduction"] = 1.0 - js["max_strain_range_over_length_ue"] / base["max_strain_range_over_length_ue"]
        js["midspan_reduction"] = 1.0 - js["midspan_strain_range_ue"] / base["midspan_strain_range_ue"]
    return results, modes


def run(args) -> int:
    import json
    import sys
    from pathlib import Path

    from rths_system.scenario import load_scenario

    def say(msg):
        print(f"[study] {msg}", file=sys.stderr, flush=True)

    overrides = ([] if args.rig else list(PURE_SIMULATION)) + list(args.overrides)
    scenario = load_scenario(args.scenario, overrides)
    results, modes = run_study(scenario, args.model, cache=not args.no_cache, progress=say)
    table = table_markdown(modes)
    search = None
    if args.search:
        from rths_system.closed_loop import prepare_artifact

        art, path, _ = prepare_artifact(scenario, args.model, not args.no_cache)
        search = weight_search(scenario, art, path, args.model, progress=say)
    doc = {
        "modes": modes,
        "report": REPORT,
        "table_markdown": table,
        "settings": {"scenario": args.scenario, "overrides": overrides, "rig": bool(args.rig), "model": args.model,
                     "controller": scenario.controller.to_dict()},
    }
    if search is not None:
        doc["search"] = {"grid": SEARCH_GRID, "ranking": "max strain range, then |residual strain|",
                         "results": search}
    if args.plot:
        paths = plot_study(results, modes, args.plot)
        tp = Path(args.plot) / "study_table.md"
        tp.write_text(table)
        paths.append(tp)
        doc["figures"] = [str(p) for p in paths]
        for p in paths:
            say(f"written: {p}")
    text = json.dumps(doc, indent=1) + "\n"
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(text)
        say(f"study JSON written: {args.json}")
        sys.stdout.write(table)
    else:
        sys.stdout.write(text)
    return 0
