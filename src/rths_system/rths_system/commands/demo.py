"""./rths demo: the main job on the built-in default scenario.

1. precompute the default scenario's bridge artifact (cached in .cache/artifacts);
2. run the RTHS graph in real time (composed layout, semiactive control, beam model, one truck
   crossing plus free vibration) inside the loopback sandbox, recorded to bags/demo-<time>;
3. post-process the bag (the CI method's third phase): full responses from the recorded forces,
   strain range along the girder and fatigue life, uncontrolled against controlled;
4. print a summary and write the plots next to the bag (bags/demo-<time>-plots/).
"""

from __future__ import annotations

NAME = "demo"
HELP = "the main job: precompute, run the real-time RTHS graph on the default scenario, post-process, plot"


def add_arguments(p):
    p.add_argument("--scenario", default=None, help="scenario YAML (default: the built-in default scenario)")
    p.add_argument("--mode", choices=("lockstep", "realtime"), default="realtime")
    p.add_argument("--layout", choices=("processes", "composed"), default="composed")
    p.add_argument("--control", default="semiactive",
                   choices=("uncontrolled", "passive-off", "passive-on", "semiactive"))
    p.add_argument("--bag", default=None, help="bag directory (default: bags/demo-<time>)")


def _fmt(v, unit="", nd=1):
    return "n/a" if v is None else f"{v:.{nd}f}{unit}"


def run(args) -> int:
    import json
    import os
    import pathlib
    import subprocess
    import sys
    import time

    from rths_system.closed_loop import prepare_artifact
    from rths_system.scenario import load_scenario

    root = pathlib.Path(os.environ.get("RTHS_ROOT", "."))
    bag = pathlib.Path(args.bag or root / "bags" / ("demo-" + time.strftime("%Y%m%d-%H%M%S")))
    plots = bag.with_name(bag.name + "-plots")
    say = lambda m: print(f"[demo] {m}", flush=True)  # noqa: E731

    say("1/4 precompute: truck response and impulse-response kernels of the default scenario")
    scn = load_scenario(args.scenario)
    art, art_path, _ = prepare_artifact(scn, cache=True, progress=lambda m: say("    " + m))
    say(f"    artifact {art_path}: {art.n_steps} steps, {art.n_taps} taps, {len(art.input_names)} dampers")

    say(f"2/4 RTHS graph: {args.mode}, {args.layout} layout, {args.control}, in the loopback sandbox")
    run_json = plots / "run.json"
    plots.mkdir(parents=True, exist_ok=True)
    cli = [sys.executable, "-m", "rths_system.cli"]
    cmd = [*cli, "run", "--mode", args.mode, "--layout", args.layout, "--control", args.control,
           "--bag", str(bag), "--json", str(run_json)]
    if args.scenario:
        cmd += ["--scenario", args.scenario]
    rc_run = subprocess.call(cmd)
    if not bag.exists():
        say("the graph did not produce a bag: stopping")
        return 1

    say("3/4 post-processing the bag (full responses, strain range, fatigue life)")
    post_json = plots / "post.json"
    rc_post = subprocess.call([*cli, "post", str(bag), "--json", str(post_json), "--plot", str(plots)])
    subprocess.call([*cli, "inspect", str(bag), "--json", str(plots / "inspect.json"), "--plot", str(plots)],
                    stdout=subprocess.DEVNULL)

    say("4/4 summary")
    outcome = json.loads(run_json.read_text()) if run_json.exists() else {}
    mon = outcome.get("monitor") or {}
    post = json.loads(post_json.read_text()) if post_json.exists() else {}
    sr = post.get("max_strain_range_over_length_ue") or {}
    fat = post.get("fatigue") or {}
    unc, ctl = sr.get("uncontrolled"), sr.get("controlled")
    red = None if not unc or ctl is None else 100.0 * (1.0 - ctl / unc)
    print()
    print(f"  bag:                          {bag}")
    print(f"  plots:                        {plots}")
    print(f"  max strain range over girder: {_fmt(unc, ' ue')} uncontrolled -> {_fmt(ctl, ' ue')} {args.control}"
          f"  ({_fmt(red, ' %')} reduction; report: 45 -> 33 ue, 27 %)")
    print(f"  fatigue life (eq. 1):         {_fmt(fat.get('uncontrolled_years'), ' years', 0)} -> "
          f"{_fmt(fat.get('controlled_years'), ' years', 0)}  (ratio {_fmt(fat.get('life_ratio'), '', 2)})")
    print(f"  loop latency:                 p50 {_fmt(mon.get('loop_latency_p50_us'), ' us', 0)}, "
          f"p99 {_fmt(mon.get('loop_latency_p99_us'), ' us', 0)}, max {_fmt(mon.get('loop_latency_max_us'), ' us', 0)}")
    print(f"  missed deadlines (> 1/1024 s): {mon.get('deadline_misses')} of {mon.get('steps')} steps "
          f"({_fmt(100 * (mon.get('missed_fraction') or 0), ' %', 3)}), unanswered {mon.get('unanswered_steps')}")
    summary = {"bag": str(bag), "plots": str(plots), "max_strain_range_over_length_ue": sr,
               "strain_range_reduction_percent": red, "fatigue": fat,
               "loop_latency_p50_us": mon.get("loop_latency_p50_us"),
               "loop_latency_p99_us": mon.get("loop_latency_p99_us"),
               "loop_latency_max_us": mon.get("loop_latency_max_us"),
               "deadline_misses": mon.get("deadline_misses"), "missed_fraction": mon.get("missed_fraction"),
               "run_exit_code": rc_run, "post_exit_code": rc_post}
    (plots / "demo-summary.json").write_text(json.dumps(summary, indent=1))
    return 0 if rc_run == 0 and rc_post == 0 else 1
