"""./rths inspect BAG: topics, types, counts, duration, step gaps and the latency summary of a run bag."""

from __future__ import annotations

NAME = "inspect"
HELP = "summarise a run bag: topics, types, counts, duration, step gaps, loop latency; --plot draws the time histories"


def add_arguments(p):
    p.add_argument("bag", help="bag directory written by ./rths run")
    p.add_argument("--json", nargs="?", const="-", default=None, metavar="OUT",
                   help="write the summary as JSON to OUT (no OUT or '-': to stdout instead of the text summary)")
    p.add_argument("--plot", default=None, metavar="DIR",
                   help="draw PNG time histories (interface displacement, strains, damper forces, currents, loop latency) into DIR")


def run(args) -> int:
    import json
    import sys

    from rths_system.bagread import load_run_bag
    from rths_system.inspect_bag import format_summary, inspect_summary, plot_bag

    bag = load_run_bag(args.bag, progress=lambda m: print(f"[rths] {m}", file=sys.stderr))
    summary = inspect_summary(bag)
    if args.json == "-":
        json.dump(summary, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(format_summary(summary))
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(summary, fh, indent=1)
            print(f"[rths] summary written to {args.json}")
    if args.plot:
        files = plot_bag(bag, args.plot)
        print(f"[rths] {len(files)} plots in {args.plot}: " + ", ".join(f.rsplit('/', 1)[-1] for f in files),
              file=sys.stderr if args.json == "-" else sys.stdout)
    return 0
