"""Per-step cost of the simulated damper plant (issue 4 benchmark).

Prints, from one run on this machine, for 2 and 14 dampers: the p50/p99 wall time of one
``Plant.step`` (microseconds per step and per damper), and the p50 of its parts (actuator,
amplifier + coil, tanh damper).  The motion is a 2.54 mm, 0.5 Hz sine (different phase per
damper, amplitude ramped up from rest during a 1 s warm-up); the current commands switch every 32 steps among -7.5, 0, 1, 2.5 and 7.5 A, as an
over-/back-driving secondary controller would.  The 1/1024 s step is 977 us; the plant shares it
with the rest of the loop.

    python benchmarks/bench_plant.py [--json OUT.json] [--steps N]
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import sys
import time
from pathlib import Path

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src" / "rths_damper"))

from rths_damper.config import PlantConfig  # noqa: E402
from rths_damper.plant import Plant  # noqa: E402

DT = 1.0 / 1024.0


def commands(n: int, n_steps: int, rng):
    k = np.arange(n_steps)[:, None]
    phase = rng.uniform(0, 2 * np.pi, n)[None, :]
    w = 2 * np.pi * 0.5
    t = (k + 1) * DT
    r = np.where(t < 1.0, 0.5 * (1 - np.cos(np.pi * t)), 1.0)  # from rest over the warm-up second
    rd = np.where(t < 1.0, 0.5 * np.pi * np.sin(np.pi * t), 0.0)
    x = 2.54e-3 * r * np.sin(w * t + phase)
    v = 2.54e-3 * (rd * np.sin(w * t + phase) + r * w * np.cos(w * t + phase))
    levels = np.array([-7.5, 0.0, 1.0, 2.5, 7.5])
    blocks = rng.integers(0, len(levels), (n_steps // 32 + 1, n))
    cur = levels[np.repeat(blocks, 32, axis=0)[:n_steps]]
    return x, v, cur


def time_plant(n: int, n_steps: int, rng) -> dict:
    plant = Plant(PlantConfig(), n, DT)
    x, v, cur = commands(n, n_steps + 1024, rng)
    for k in range(1024):  # warm-up
        plant.step(k, x[k], v[k], current_cmd=cur[k])
    ts = np.empty(n_steps)
    gc.disable()
    try:
        for s in range(n_steps):
            k = 1024 + s
            t0 = time.perf_counter_ns()
            m = plant.step(k, x[k], v[k], current_cmd=cur[k])
            ts[s] = time.perf_counter_ns() - t0
    finally:
        gc.enable()
    assert not m.status.tripped, m.status.messages
    # parts, timed separately on the same state
    a, c, d = plant.actuator, plant.coil, plant.damper
    parts = {}
    for name, fn in (
        ("actuator", lambda: a.advance(a.compensate(x[0], v[0]), v[0])),
        ("amplifier_coil", lambda: c.advance(cur[0])),
        ("tanh_damper", lambda: d.advance(a.prev_position, a.prev_velocity, a.position,
                                          a.velocity, c.current)),
    ):
        tp = np.empty(2000)
        for r in range(2000):
            t0 = time.perf_counter_ns()
            fn()
            tp[r] = time.perf_counter_ns() - t0
        parts[name] = float(np.percentile(tp, 50) / 1e3)
    us = ts / 1e3
    return {
        "n_dampers": n,
        "steps": n_steps,
        "p50_us_per_step": float(np.percentile(us, 50)),
        "p99_us_per_step": float(np.percentile(us, 99)),
        "p50_us_per_damper": float(np.percentile(us, 50) / n),
        "p99_us_per_damper": float(np.percentile(us, 99) / n),
        "max_us_per_step": float(us.max()),
        "parts_p50_us": parts,
        "p99_fraction_of_step": float(np.percentile(us, 99) / (DT * 1e6)),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", metavar="OUT.json")
    ap.add_argument("--steps", type=int, default=8192)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    cfg = PlantConfig()
    print(f"plant step cost (damper scheme {cfg.damper.scheme}, {cfg.damper.substeps} sub-steps; "
          f"coil {cfg.amplifier.substeps} sub-steps; actuator {cfg.actuator.model}, "
          f"compensation {cfg.actuator.compensation}); load average {os.getloadavg()[0]:.2f}")
    results = []
    for n in (2, 14):
        r = time_plant(n, args.steps, rng)
        results.append(r)
        print(f"  {n:2d} dampers: step p50 {r['p50_us_per_step']:7.1f} us  p99 {r['p99_us_per_step']:7.1f} us"
              f"   per damper p50 {r['p50_us_per_damper']:6.2f} us  p99 {r['p99_us_per_damper']:6.2f} us"
              f"   (p99 = {100 * r['p99_fraction_of_step']:.1f} % of the 977 us step)")
        print("      parts p50: " + ", ".join(f"{k} {v:.1f} us" for k, v in r["parts_p50_us"].items()))
    if args.json:
        Path(args.json).write_text(json.dumps({"results": results}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
