"""``./rths damper-loops``: force-displacement and force-velocity loops of the simulated damper.

Like the report's Figure 5: a sinusoidal displacement command of the given amplitude and frequency
drives the simulated plant (actuator with its delay compensation, amplifier, coil, tanh damper)
from rest (the amplitude rises over the first cycle) for ``--cycles`` cycles at each constant current command; the last cycle is analysed.
All currents run side by side as dampers of one vectorised plant.

JSON: ``loops`` (one entry per current: ``current_A``, ``peak_force_kN`` = largest |force| over
the last cycle, ``energy_per_cycle_J`` = loop area  oint f dx  over the last cycle, and more),
plus the run settings and the plant configuration used.  Exit status 1 if the plant's interlock
tripped (e.g. forces beyond the 200 kN limit at 25.4 mm and 2.5 A; raise it with
``--set plant.limits.force_N=...``); the JSON is written either way, with the trip in
``interlock``.
"""

from __future__ import annotations

NAME = "damper-loops"
HELP = "force-displacement/-velocity loops of the simulated MR damper at constant currents (JSON, PNG)"


def add_arguments(parser) -> None:
    parser.add_argument("--amplitude-mm", type=float, default=2.54, help="displacement amplitude in mm (default 2.54)")
    parser.add_argument("--frequency-hz", type=float, default=0.5, help="frequency in Hz (default 0.5)")
    parser.add_argument("--currents", default="0,0.5,1,2,2.5", help="comma-separated current commands in A (default 0,0.5,1,2,2.5)")
    parser.add_argument("--cycles", type=int, default=4, help="cycles from rest; the last one is analysed (default 4)")
    parser.add_argument("--json", metavar="OUT.json", help="write the results here (default: stdout)")
    parser.add_argument("--plot", metavar="OUT.png", help="write the loops as a PNG")
    parser.add_argument("--scenario", metavar="FILE", help="scenario YAML whose plant section is used")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a scenario field, e.g. plant.damper.substeps=4 (repeatable)")


def parse_currents(text: str) -> list[float]:
    import math

    out = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        try:
            v = float(part)
        except ValueError:
            raise ValueError(f"--currents: not a number: {part!r}") from None
        if not math.isfinite(v):
            raise ValueError(f"--currents: must be finite, got {part!r}")
        out.append(v)
    if not out:
        raise ValueError("--currents: give at least one current")
    return out


def simulate_loops(plant_config, amplitude_m: float, frequency_hz: float, currents, cycles: int,
                   dt: float = 1.0 / 1024.0, progress=None) -> dict:
    """Run the plant; return arrays (t, x_cmd, x, v, f, i) of shape (n_steps, n_currents) + summary."""
    import numpy as np

    from rths_damper.plant import Plant

    n = len(currents)
    period_steps = int(round(1.0 / (frequency_hz * dt)))
    n_steps = period_steps * cycles
    plant = Plant(plant_config, n, dt)
    w = 2.0 * np.pi * frequency_hz
    cur = np.asarray(currents, dtype=float)
    t = (np.arange(n_steps) + 1) * dt  # the command of step k is reached at t_k + dt
    X = np.empty((n_steps, n))
    V = np.empty((n_steps, n))
    F = np.empty((n_steps, n))
    I = np.empty((n_steps, n))
    # from rest: the amplitude rises over the first cycle with a half-cosine envelope
    # r(t) = (1 - cos(pi t / T)) / 2, so displacement and velocity both start at zero
    T = period_steps * dt
    r = np.where(t < T, 0.5 * (1.0 - np.cos(np.pi * t / T)), 1.0)
    rd = np.where(t < T, 0.5 * np.pi / T * np.sin(np.pi * t / T), 0.0)
    xcmd = amplitude_m * r * np.sin(w * t)
    vcmd = amplitude_m * (rd * np.sin(w * t) + r * w * np.cos(w * t))
    tripped = None
    for k in range(n_steps):
        m = plant.step(k, xcmd[k], vcmd[k], current_cmd=cur)
        F[k] = m.force
        X[k] = m.displacement
        V[k] = plant.actuator.velocity
        I[k] = m.current
        if m.status.tripped and tripped is None:
            tripped = list(m.status.messages)
        if progress and (k + 1) % period_steps == 0:
            progress(f"cycle {(k + 1) // period_steps}/{cycles}: peak |f| so far "
                     f"{np.abs(F[: k + 1]).max() / 1e3:.2f} kN")
    last = slice(n_steps - period_steps - 1, n_steps)  # closed loop: includes the previous sample
    loops = []
    for j in range(n):
        f, x = F[last, j], X[last, j]
        energy = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x)))
        fl = F[n_steps - period_steps:, j]
        loops.append({
            "current_A": float(cur[j]),
            "peak_force_kN": float(np.abs(fl).max() / 1e3),
            "energy_per_cycle_J": energy,
            "max_force_kN": float(fl.max() / 1e3),
            "min_force_kN": float(fl.min() / 1e3),
            "coil_current_A": float(I[n_steps - period_steps:, j].mean()),
            "displacement_amplitude_mm": float(np.abs(X[n_steps - period_steps:, j]).max() * 1e3),
            "peak_velocity_mm_per_s": float(np.abs(V[n_steps - period_steps:, j]).max() * 1e3),
        })
    return {"t": t, "x_cmd": xcmd, "x": X, "v": V, "f": F, "i": I, "loops": loops,
            "period_steps": period_steps, "tripped": tripped}


def plot_loops(res: dict, path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = res["period_steps"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for j, lp in enumerate(res["loops"]):
        x = res["x"][-p:, j] * 1e3
        v = res["v"][-p:, j] * 1e3
        f = res["f"][-p:, j] / 1e3
        lab = f"{lp['current_A']:g} A"
        a1.plot(x, f, lw=1.3, label=lab)
        a2.plot(v, f, lw=1.3, label=lab)
    a1.set_xlabel("displacement (mm)")
    a2.set_xlabel("velocity (mm/s)")
    for a in (a1, a2):
        a.set_ylabel("force (kN, tension +)")
        a.grid(alpha=0.3)
        a.axhline(0, color="k", lw=0.5)
        a.axvline(0, color="k", lw=0.5)
    a1.legend(title="current", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(args) -> int:
    import json
    import sys
    from pathlib import Path

    from rths_damper.config import PlantConfig
    from rths_system.scenario import load_mapping

    if not args.amplitude_mm > 0:
        raise ValueError(f"--amplitude-mm: must be > 0, got {args.amplitude_mm}")
    if not args.frequency_hz > 0:
        raise ValueError(f"--frequency-hz: must be > 0, got {args.frequency_hz}")
    if args.cycles < 2:
        raise ValueError(f"--cycles: must be >= 2 (the last cycle is analysed), got {args.cycles}")
    currents = parse_currents(args.currents)
    mapping = load_mapping(args.scenario, args.overrides)
    cfg = PlantConfig.from_dict(mapping.get("plant"), "plant")
    dt = 1.0 / 1024.0

    def progress(msg: str) -> None:
        print(f"damper-loops: {msg}", file=sys.stderr, flush=True)

    res = simulate_loops(cfg, args.amplitude_mm * 1e-3, args.frequency_hz, currents, args.cycles, dt,
                         progress)
    out = {
        "amplitude_mm": args.amplitude_mm,
        "frequency_hz": args.frequency_hz,
        "cycles": args.cycles,
        "dt": dt,
        "loops": res["loops"],
        "interlock": res["tripped"],
        "plant": cfg.to_dict(),
        "notes": "forces are the load-cell force (tension positive) over the last cycle; "
                 "energy_per_cycle_J is the loop area oint f dx with the measured displacement",
    }
    if res["tripped"]:
        progress(f"interlock tripped: {res['tripped']}")
    text = json.dumps(out, indent=2)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(text + "\n")
        progress(f"wrote {args.json}")
    else:
        print(text)
    if args.plot:
        Path(args.plot).parent.mkdir(parents=True, exist_ok=True)
        plot_loops(res, args.plot, f"Simulated 200 kN MR damper, {args.amplitude_mm:g} mm at "
                                   f"{args.frequency_hz:g} Hz (last of {args.cycles} cycles)")
        progress(f"wrote {args.plot}")
    for lp in res["loops"]:
        progress(f"{lp['current_A']:g} A: peak {lp['peak_force_kN']:.2f} kN, "
                 f"{lp['energy_per_cycle_J']:.2f} J/cycle")
    return 0 if not res["tripped"] else 1
