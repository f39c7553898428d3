"""Per-step cost of the convolution engine vs direct time stepping (issue 3 benchmark).

Prints, from one run on this machine:

1. per-step time of ``ConvolutionEngine.step`` (4 s kernels, 2 dampers x 8 online outputs) and of
   direct state-space stepping (``rths_bridge.reference.DirectSimulation``, same outputs) for beams
   with 20, 200 and 2,000 modes, and their ratio;
2. per-step p50/p99 (microseconds) of the engine for 2 and 14 dampers with 4 s kernels.

Target: engine p99 < 50 us for 2 dampers x 8 outputs, flat in the number of modes.

    python benchmarks/bench_convolution.py [--json OUT.json] [--steps N]
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import sys
import time
from pathlib import Path

# one BLAS thread: a per-step matrix-vector product gains nothing from threads on a shared machine
for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src" / "rths_bridge"))

from rths_bridge.artifact import build_artifact  # noqa: E402
from rths_bridge.beam import build_beam  # noqa: E402
from rths_bridge.config import BeamConfig, DamperLayout, RunConfig  # noqa: E402
from rths_bridge.convolution import ConvolutionEngine  # noqa: E402
from rths_bridge.reference import DirectSimulation  # noqa: E402

DT = 1.0 / 1024
KERNEL_S = 4.0


def online_model(modes: int, per_end: int, duration: float):
    model, ex = build_beam(BeamConfig(modes=modes, grid_points=3), dampers=DamperLayout(per_end=per_end),
                           run=RunConfig(duration=duration))
    return model.select_outputs(model.meta["online_outputs"]), ex


def time_engine(art, n_steps, rng):
    eng = ConvolutionEngine(art)
    f = rng.normal(scale=1e4, size=(n_steps, len(art.input_names)))
    ts = np.empty(n_steps)
    pc = time.perf_counter_ns
    gc.disable()
    try:
        for k in range(n_steps):
            fp = f[k - 1]
            t0 = pc()
            eng.step(k, fp)
            ts[k] = pc() - t0
    finally:
        gc.enable()
    return ts[50:] * 1e-3  # us, without the first steps (warm-up)


def time_direct(model, ex, n_steps, rng):
    sim = DirectSimulation(model, ex)
    f = rng.normal(scale=1e4, size=(n_steps, model.n_inputs))
    ts = np.empty(n_steps)
    pc = time.perf_counter_ns
    gc.disable()
    try:
        for k in range(n_steps):
            t0 = pc()
            sim.output()
            sim.advance(f[k])
            ts[k] = pc() - t0
    finally:
        gc.enable()
    return ts[50:] * 1e-3


def stats(ts):
    return {"p50_us": float(np.percentile(ts, 50)), "p99_us": float(np.percentile(ts, 99)), "mean_us": float(ts.mean())}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", metavar="OUT.json")
    ap.add_argument("--steps", type=int, default=4000, help="timed steps per case (default 4000)")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    n_taps = int(round(KERNEL_S / DT)) + 1
    duration = (args.steps + 10) * DT
    results = {"dt": DT, "kernel_s": KERNEL_S, "n_taps": n_taps, "steps": args.steps, "vs_modes": [], "vs_dampers": []}
    print(f"kernels {KERNEL_S} s = {n_taps} taps (lags 1..{n_taps - 1}); {args.steps} timed steps per case", flush=True)
    print("\n1) per step: convolution engine vs direct time stepping, 2 dampers x 8 outputs")
    print(f"{'modes':>6} | {'engine p50':>10} {'p99':>8} | {'direct p50':>10} {'p99':>8} | direct/engine (p50)")
    for modes in (20, 200, 2000):
        model, ex = online_model(modes, 1, max(duration, KERNEL_S + 0.1))
        art = build_artifact(model, ex, tolerance=1e-12, max_taps=n_taps)
        se = stats(time_engine(art, args.steps, rng))
        sd = stats(time_direct(model, ex, args.steps, rng))
        ratio = sd["p50_us"] / se["p50_us"]
        results["vs_modes"].append({"modes": modes, "n_outputs": model.n_outputs, "n_inputs": model.n_inputs,
                                    "engine": se, "direct": sd, "direct_over_engine_p50": ratio})
        print(f"{modes:>6} | {se['p50_us']:>8.1f}us {se['p99_us']:>6.1f}us | {sd['p50_us']:>8.1f}us {sd['p99_us']:>6.1f}us | {ratio:.2f}",
              flush=True)
    print("\n2) engine per step with 4 s kernels (40 modes)")
    for per_end in (1, 7):
        model, ex = online_model(40, per_end, max(duration, KERNEL_S + 0.1))
        art = build_artifact(model, ex, tolerance=1e-12, max_taps=n_taps)
        se = stats(time_engine(art, args.steps, rng))
        results["vs_dampers"].append({"dampers": model.n_inputs, "n_outputs": model.n_outputs, "engine": se})
        print(f"{model.n_inputs:>3} dampers x {model.n_outputs:>2} outputs: p50 {se['p50_us']:.1f} us, p99 {se['p99_us']:.1f} us",
              flush=True)
    two = results["vs_dampers"][0]["engine"]["p99_us"]
    flat = [r["engine"]["p50_us"] for r in results["vs_modes"]]
    print(f"\ntarget p99 < 50 us for 2 dampers x 8 outputs: measured {two:.1f} us -> {'met' if two < 50 else 'NOT met'}")
    print(f"engine p50 at 20/200/2000 modes: {', '.join(f'{x:.1f}' for x in flat)} us "
          f"(max/min {max(flat) / min(flat):.2f})")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1) + "\n")
        print(f"written: {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
