"""``./rths simulate``: one truck crossing, off-line, and its response metrics as JSON (+ PNG)."""

from __future__ import annotations

NAME = "simulate"
HELP = "simulate one truck crossing off-line and write the response metrics (JSON, optional PNG plots)"

CONTROLS = ("uncontrolled", "passive-off", "passive-on", "semiactive")


def add_arguments(parser) -> None:
    parser.add_argument("--model", choices=("beam", "fe"), default="beam", help="bridge model (default: beam)")
    parser.add_argument("--control", choices=CONTROLS, default="uncontrolled", help="control mode")
    parser.add_argument("--json", metavar="OUT.json", help="write the metrics to this file (default: stdout)")
    parser.add_argument("--scenario", metavar="FILE", help="scenario YAML (default: built-in defaults)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a scenario field, e.g. truck.speed=25 (repeatable; YAML values)")
    parser.add_argument("--plot", metavar="DIR", help="write midspan strain and strain-range envelope PNGs here")
    parser.add_argument("--no-cache", action="store_true", help="do not read or write the artifact cache")


def plot_run(result, metrics: dict, outdir) -> list:
    """PNG of the midspan strain history and of the strain-range envelope; returns the paths."""
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from rths_bridge.metrics import grid_indices

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    xg = np.asarray(metrics["grid_x_m"])
    g = grid_indices(result.output_names)
    i_mid = int(np.argmin(np.abs(xg - metrics["x_of_midspan_station_m"])))
    paths = []
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(result.t, result.y[:, g[i_mid]] * 1e6, lw=1.2, label=result.control)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("midspan strain (microstrain)")
    ax.set_title(f"Midspan strain, range {metrics['midspan_strain_range_ue']:.1f} microstrain")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    p = out / "midspan_strain.png"
    fig.savefig(p, dpi=120)
    plt.close(fig)
    paths.append(p)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(xg, metrics["strain_range_envelope_ue"], "o-", ms=3, label=result.control)
    ax.axvline(metrics["x_of_max_strain_range_m"], color="k", lw=0.8, ls="--")
    ax.set_xlabel("x along the span (m)")
    ax.set_ylabel("strain range (microstrain)")
    ax.set_title(f"Strain range over the length, max {metrics['max_strain_range_over_length_ue']:.1f} microstrain")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    p = out / "strain_range_envelope.png"
    fig.savefig(p, dpi=120)
    plt.close(fig)
    paths.append(p)
    if "current" in (result.extras or {}):
        # controlled modes (controller package): force and current of the first and last damper
        nd = result.forces.shape[1]
        fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
        for j in sorted({0, nd - 1}):
            axes[0].plot(result.t, result.forces[:, j] / 1e3, lw=1.1, label=f"damper {j}")
            axes[1].plot(result.t, result.extras["current"][:, j], lw=1.1, label=f"damper {j} coil")
            axes[1].plot(result.t, result.extras["current_cmd"][:, j], lw=0.7, ls="--", label=f"damper {j} command")
        axes[0].set_ylabel("force (kN, tension +)")
        axes[1].set_ylabel("current (A)")
        axes[1].set_xlabel("time (s)")
        axes[0].set_title(f"Damper forces and currents ({result.control})")
        for a in axes:
            a.grid(alpha=0.3)
            a.legend(fontsize=8)
        fig.tight_layout()
        p = out / "damper_force_current.png"
        fig.savefig(p, dpi=120)
        plt.close(fig)
        paths.append(p)
    return paths


def run(args) -> int:
    import json
    import sys
    from pathlib import Path

    from rths_system.closed_loop import run_closed_loop
    from rths_system.scenario import load_scenario, with_model_defaults

    def say(msg):
        print(f"[simulate] {msg}", file=sys.stderr, flush=True)

    scenario = load_scenario(args.scenario, with_model_defaults(args.model, args.scenario, args.overrides))
    result = run_closed_loop(scenario, args.control, model=args.model, cache=not args.no_cache, progress=say)
    metrics = result.metrics()
    metrics["model"] = args.model
    if result.artifact_path:
        metrics["artifact"] = result.artifact_path
    text = json.dumps(metrics, indent=1) + "\n"
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(text)
        say(f"metrics written: {args.json}")
    else:
        sys.stdout.write(text)
    say(
        f"max strain range {metrics['max_strain_range_over_length_ue']:.2f} ue at x = "
        f"{metrics['x_of_max_strain_range_m']:.2f} m; midspan {metrics['midspan_strain_range_ue']:.2f} ue; "
        f"peak midspan displacement {metrics['peak_midspan_displacement_m'] * 1e3:.3f} mm"
    )
    if args.control != "uncontrolled":
        res = metrics.get("residual_strain_after_exit_ue")
        say(f"{args.control}: peak damper force {max(metrics['peak_force_kN']):.2f} kN, peak coil current "
            f"{max(metrics['peak_current_A']):.2f} A, residual strain after exit "
            f"{'-' if res is None else f'{res:.3f}'} ue" + ("; PLANT TRIPPED: " + "; ".join(metrics["plant_messages"])
                                                            if metrics.get("plant_tripped") else ""))
    if args.plot:
        for p in plot_run(result, metrics, args.plot):
            say(f"plot written: {p}")
    return 0
