"""``./rths precompute``: build (or find in the cache) the artifact of a bridge model."""

from __future__ import annotations

NAME = "precompute"
HELP = "precompute the truck response and impulse-response kernels of a bridge model (cached artifact)"


def add_arguments(parser) -> None:
    parser.add_argument("--model", choices=("beam", "fe"), default="beam", help="bridge model (default: beam)")
    parser.add_argument("--mesh", choices=("report", "coarse"), default=None,
                        help="FE mesh (fe model only; sets bridge.fe.mesh)")
    parser.add_argument("--scenario", metavar="FILE", help="scenario YAML (default: built-in defaults)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a scenario field (repeatable)")
    parser.add_argument("--json", metavar="OUT.json", help="write the artifact metadata summary here")
    parser.add_argument("--rebuild", action="store_true", help="rebuild even if the cache has the artifact")


def run(args) -> int:
    import json
    import sys
    import time
    from pathlib import Path

    from rths_bridge.artifact import cached_artifact
    from rths_bridge.models import build_model
    from rths_system.scenario import load_scenario, with_model_defaults

    def say(msg):
        print(f"[precompute] {msg}", file=sys.stderr, flush=True)

    overrides = list(args.overrides)
    if args.mesh is not None:
        if args.model != "fe":
            raise ValueError("--mesh: only for --model fe")
        overrides.append(f"bridge.fe.mesh={args.mesh}")
    overrides = with_model_defaults(args.model, args.scenario, overrides)
    scenario = load_scenario(args.scenario, overrides)
    t0 = time.perf_counter()
    say(f"building model {args.model}")
    model, ex = build_model(args.model, scenario.bridge, scenario.truck, scenario.dampers, scenario.run)
    say(f"model: {model.n_modes} modes, {model.n_outputs} outputs, {model.n_inputs} inputs, {ex.n_steps} steps "
        f"({time.perf_counter() - t0:.2f} s)")
    art, path = cached_artifact(model, ex, scenario.run.method, scenario.run.tolerance, progress=say,
                                rebuild=args.rebuild)
    summary = {k: art.meta[k] for k in ("format_version", "model_hash", "dt", "method", "tolerance",
                                         "truncation_error", "tolerance_met", "n_taps")}
    summary.update(path=str(path), n_steps=art.n_steps, n_outputs=len(art.output_names),
                   n_inputs=len(art.input_names), natural_frequencies_hz=art.meta["natural_frequencies_hz"][:10],
                   seconds=time.perf_counter() - t0)
    if args.model == "fe":  # issue 7 contract keys (fe helper's addition)
        info = model.meta.get("fe_info", {})
        summary.update(dof=info.get("equations"), natural_frequencies_hz=model.frequencies_hz.tolist(),
                       modes_kept=model.n_modes, cutoff_hz=info.get("cutoff_hz"), mesh=model.meta["fe"]["mesh"],
                       nodes=info.get("nodes"), shell_elements=info.get("shell_elements"),
                       basis_time_s=info.get("time_total_s"), wall_time_s=time.perf_counter() - t0)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(summary, indent=1) + "\n")
        say(f"summary written: {args.json}")
    else:
        print(json.dumps(summary, indent=1))
    return 0
