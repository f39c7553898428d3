"""Per-step cost of every core the 1024 Hz loop calls, on the default scenario (one run, one table).

usage (inside the project environment):
    bash -c 'source <(sed -n "/^enter_env()/,/^}/p" rths); ROOT=$PWD; VENV=$PWD/.venv; enter_env;
             python benchmarks/bench_step_budget.py [--steps 3000] [--json OUT]'

Times (p50 / p99, microseconds) of: the convolution engine step (default beam, 14 dampers at two
points), the interface map, the semiactive controller step, the plant step (14 dampers), and the
CDR encode/decode of the messages of one step; and their sum against the 976.6 us step.  These
are the numerical parts of a step; the rest of the loop's cost is ROS (publish, executor,
delivery), measured by benchmarks/bench_graph.py.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np


def timed(fn, n):
    ts = np.empty(n)
    for k in range(n):
        t0 = time.perf_counter_ns()
        fn(k)
        ts[k] = time.perf_counter_ns() - t0
    return float(np.percentile(ts, 50) / 1e3), float(np.percentile(ts, 99) / 1e3)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    from rths_bridge.convolution import ConvolutionEngine, InterfaceMap
    from rths_common.cdr import layout
    from rths_controller.modes import make_controller
    from rths_damper.plant import Plant
    from rths_system.closed_loop import prepare_artifact
    from rths_system.scenario import load_scenario

    scn = load_scenario(None)
    art, _, model = prepare_artifact(scn)
    online = list(art.online_outputs)
    nd = len(art.input_names)
    n = min(a.steps, art.n_steps)
    rng = np.random.default_rng(0)
    F = rng.normal(0.0, 1e4, (n, nd))
    S = rng.normal(0.0, 2e-5, (n, 3))
    I = rng.uniform(0.0, 2.5, (n, nd))
    X = 1e-4 * np.sin(np.arange(n) / 60.0)[:, None] * np.ones(nd)
    eng = ConvolutionEngine(art, outputs=online)
    imap = InterfaceMap(online, art.meta["model"]["k_brace_N_per_m"], art.dt)
    ctrl = make_controller("semiactive", scn.controller, model, nd, art.dt)
    plant = Plant(scn.plant, nd, art.dt)
    y = np.zeros(len(online))
    codecs = {m: layout(m) for m in ("TruckResponse", "InterfaceCommand", "SensorOutputs", "DamperCommand",
                                     "DamperMeasurement")}
    z = np.zeros(nd)
    st = np.zeros(nd, dtype=np.uint8)

    def codec_step(k):
        raws = [
            codecs["TruckResponse"].encode(k, k, last=False, displacement=z, velocity=z, strain=S[k], extra=z[:1]),
            codecs["InterfaceCommand"].encode(k, k, displacement=z, velocity=z),
            codecs["SensorOutputs"].encode(k, k, strain=S[k]),
            codecs["DamperCommand"].encode(k, k, mode=0, current=I[k]),
            codecs["DamperMeasurement"].encode(k, k, force=F[k], displacement=z, current=z, status=st),
        ]
        for name, raw in zip(("TruckResponse", "InterfaceCommand", "SensorOutputs", "DamperCommand",
                              "DamperMeasurement"), raws):
            codecs[name].decode(raw)
        codecs["DamperMeasurement"].decode(raws[-1])  # three nodes read the measurement
        codecs["DamperMeasurement"].decode(raws[-1])

    rows = {
        "convolution engine": timed(lambda k: eng.step(k, F[k - 1] if k else z), n),
        "interface map": timed(lambda k: imap.compute(y, F[k], F[k - 1]), n),
        "semiactive controller": timed(lambda k: ctrl.step(k, S[k], F[k - 1] if k else z, I[k - 1] if k else z), n),
        "plant (14 dampers)": timed(lambda k: plant.step(k, X[k], z, current_cmd=I[k]), n),
        "CDR codec (5 encodes, 7 decodes)": timed(codec_step, n),
    }
    total50 = sum(v[0] for v in rows.values())
    total99 = sum(v[1] for v in rows.values())
    print(f"per-step cost of the loop's cores, default scenario ({nd} dampers), {n} steps, "
          f"load average {os.getloadavg()[0]:.2f}")
    for name, (p50, p99) in rows.items():
        print(f"  {name:34s} p50 {p50:8.1f} us   p99 {p99:8.1f} us")
    print(f"  {'sum':34s} p50 {total50:8.1f} us   p99 {total99:8.1f} us   "
          f"({100 * total50 / 976.5625:.0f} % / {100 * total99 / 976.5625:.0f} % of the 976.6 us step)")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"rows": rows, "sum_p50_us": total50, "sum_p99_us": total99}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
