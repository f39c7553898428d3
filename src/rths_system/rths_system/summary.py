"""Human-readable summaries of runs (plain Python)."""

from __future__ import annotations


def _us(v):
    return "n/a" if v is None else f"{v:,.0f} us"


def print_run_summary(outcome: dict, file=None) -> None:
    import sys

    out = file or sys.stdout
    mon = outcome.get("monitor") or {}
    codes = outcome.get("exit_codes", {})
    print(f"[rths] bag {outcome.get('bag')}  ({outcome.get('layout')}, {outcome.get('mode')}, "
          f"{outcome.get('wall_time_s', 0):.1f} s wall)", file=out)
    print("[rths] nodes: " + ", ".join(f"{n}={c}" for n, c in codes.items()), file=out)
    if mon:
        print(f"[rths] steps {mon.get('steps')}: loop latency p50 {_us(mon.get('loop_latency_p50_us'))}, "
              f"p99 {_us(mon.get('loop_latency_p99_us'))}, max {_us(mon.get('loop_latency_max_us'))}; "
              f"deadline misses {mon.get('deadline_misses')} ({100 * (mon.get('missed_fraction') or 0):.3f} %), "
              f"unanswered {mon.get('unanswered_steps')}", file=out)
    else:
        print("[rths] no monitor summary was written", file=out)
