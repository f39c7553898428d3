"""./rths run: the RTHS graph on a scenario, inside the loopback-only sandbox, recorded to a bag."""

from __future__ import annotations

NAME = "run"
HELP = "run the ROS 2 RTHS graph (lockstep or real time) inside the loopback sandbox and record a bag"


def add_arguments(p):
    p.add_argument("--scenario", default=None, help="scenario YAML (default: the built-in default scenario)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario field, e.g. --set truck.speed=25 (repeatable)")
    p.add_argument("--mode", choices=("lockstep", "realtime"), default="realtime")
    p.add_argument("--layout", choices=("processes", "composed"), default="composed")
    p.add_argument("--damper", default="sim", help="'sim' (rths_damper damper_plant) or the executable of a real DAQ node")
    p.add_argument("--damper-node", default="damper_plant", help="node name of the --damper executable")
    p.add_argument("--control", choices=("uncontrolled", "passive-off", "passive-on", "semiactive"), default=None,
                   help="control mode (default: the scenario's controller.mode)")
    p.add_argument("--model", choices=("beam", "fe"), default="beam")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the scenario's run.duration)")
    p.add_argument("--bag", default=None, help="bag directory to create (default: bags/run-<time>)")
    p.add_argument("--fault-steps", type=int, default=100,
                   help="realtime: declare a fault when damper measurements are this many steps behind (default 100)")
    p.add_argument("--fault-timeout", type=float, default=2.0,
                   help="lockstep: declare a fault when no measurement arrives for this long, s (default 2)")
    p.add_argument("--json", default=None, help="write the run's outcome (exit codes, monitor summary) here")


def run(args) -> int:
    import json
    import sys

    from rths_common import sandbox
    from rths_system.launch import default_bag_name, plan_run, run_plan
    from rths_system.summary import print_run_summary

    if not sandbox.in_sandbox():
        # Validate before anything starts, then re-run this very command inside the sandbox.
        plan_run(args.scenario, args.overrides, args.control, args.mode, args.layout, args.damper,
                 args.damper_node, args.duration, args.bag, args.model, validate_only=True,
                 fault_steps=args.fault_steps, fault_timeout_s=args.fault_timeout)
        if args.bag is None:  # fix the bag name once, so that the re-run writes where we say
            args.bag = default_bag_name()
            sys.argv += ["--bag", args.bag]
        sandbox.reexec_in_sandbox(["-m", "rths_system.cli", *sys.argv[1:]])
    plan = plan_run(args.scenario, args.overrides, args.control, args.mode, args.layout, args.damper,
                    args.damper_node, args.duration, args.bag, args.model, progress=lambda m: None,
                    fault_steps=args.fault_steps, fault_timeout_s=args.fault_timeout)
    print(f"[rths] {plan.layout} / {plan.mode} / {plan.control}: {plan.n_steps} steps -> {plan.bag}", flush=True)
    outcome = run_plan(plan)
    print_run_summary(outcome)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(outcome, fh, indent=1)
    bad = [n for n, c in outcome["exit_codes"].items() if c != 0]
    return 1 if bad else 0
