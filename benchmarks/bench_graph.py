"""Real-time 1024 Hz RTHS graph for 10 s in both layouts: loop latency and missed deadlines.

usage: .venv/bin/python benchmarks/bench_graph.py [--duration 10] [--json OUT]

Each layout runs `./rths run --mode realtime --layout L --control semiactive --duration D` (inside
the loopback sandbox, as every run) and reads the latency monitor's summary from the bag.  Prints
p50/p99/max loop latency (interface command k -> damper measurement k), the fraction of missed
deadlines (loop latency over 1/1024 s, or never answered) and the composed/processes ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def run_layout(layout: str, duration: float, control: str, workdir: pathlib.Path) -> dict:
    bag = workdir / f"bag-{layout}"
    out_json = workdir / f"{layout}.json"
    cmd = [str(ROOT / "rths"), "run", "--mode", "realtime", "--layout", layout, "--control", control,
           "--duration", str(duration), "--bag", str(bag), "--json", str(out_json),
           "--fault-steps", str(int(duration * 1024))]
    t0 = time.monotonic()
    proc = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "RTHS_SKIP_SETUP": "1"})
    wall = time.monotonic() - t0
    if not out_json.exists():
        raise RuntimeError(f"{layout}: run failed ({proc.returncode}):\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    outcome = json.loads(out_json.read_text())
    mon = outcome.get("monitor") or {}
    return {
        "layout": layout,
        "steps": mon.get("steps"),
        "loop_latency_p50_us": mon.get("loop_latency_p50_us"),
        "loop_latency_p99_us": mon.get("loop_latency_p99_us"),
        "loop_latency_max_us": mon.get("loop_latency_max_us"),
        "deadline_misses": mon.get("deadline_misses"),
        "unanswered_steps": mon.get("unanswered_steps"),
        "missed_fraction": mon.get("missed_fraction"),
        "exit_codes": outcome.get("exit_codes"),
        "wall_s": wall,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--control", default="semiactive")
    ap.add_argument("--layouts", default="composed,processes")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    results = []
    with tempfile.TemporaryDirectory(prefix="rths-bench-") as tmp:
        for layout in a.layouts.split(","):
            r = run_layout(layout, a.duration, a.control, pathlib.Path(tmp))
            results.append(r)
            print(f"{layout:10s} steps {r['steps']}: loop latency p50 {r['loop_latency_p50_us']:.0f} us, "
                  f"p99 {r['loop_latency_p99_us']:.0f} us, max {r['loop_latency_max_us']:.0f} us, "
                  f"missed {100 * r['missed_fraction']:.3f} % ({r['deadline_misses']} late, "
                  f"{r['unanswered_steps']} unanswered)", flush=True)
    load = os.getloadavg()
    by = {r["layout"]: r for r in results}
    if "composed" in by and "processes" in by:
        c, p = by["composed"], by["processes"]
        print(f"processes/composed loop latency: p50 x{p['loop_latency_p50_us'] / c['loop_latency_p50_us']:.2f}, "
              f"p99 x{p['loop_latency_p99_us'] / c['loop_latency_p99_us']:.2f}")
    print(f"load average during the run: {load[0]:.2f} (2 cores)")
    if a.json:
        pathlib.Path(a.json).write_text(json.dumps({"results": results, "loadavg": load}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
