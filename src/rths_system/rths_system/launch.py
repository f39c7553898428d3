"""Launching the RTHS graph (what ``./rths run`` does), inside the loopback-only sandbox.

1. The scenario is loaded and validated (a malformed one is refused before any node starts), the
   bridge artifact is precomputed (cached) and a run directory is written: the resolved scenario
   (``scenario.yaml``), the design model of the controller (``bridge_model.npz``) and one ROS 2
   parameters file (``params.yaml``) with a section per node.
2. The nodes start either each as its own process, exactly as ``ros2 run <pkg> <exe> --ros-args
   --params-file params.yaml`` would start them (``layout="processes"``), or all in this process
   on one EventsExecutor (``layout="composed"``).  ``damper="sim"`` starts ``rths_damper
   damper_plant``; any other value is an executable (a real DAQ node) started in its place, as a
   process, with the same parameters file.
3. ``truck_response`` starts the steps once every node is READY; the run ends with its DONE (or
   any node's FAULT); the recorder closes the bag and the monitor writes ``monitor.json`` into it.
"""

from __future__ import annotations

import json
import os
import pathlib
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass, field

import yaml

from rths_common import sandbox

LAYOUTS = ("processes", "composed")
MODES = ("lockstep", "realtime")

# node name -> (package, executable, module:class for the composed layout)
NODES = {
    "truck_response": ("rths_bridge", "truck_response", "rths_bridge.nodes.truck_response:TruckResponseNode"),
    "convolution": ("rths_bridge", "convolution", "rths_bridge.nodes.convolution:ConvolutionNode"),
    "controller": ("rths_controller", "controller", "rths_controller.nodes.controller:ControllerNode"),
    "damper_plant": ("rths_damper", "damper_plant", "rths_damper.nodes.damper_plant:DamperPlantNode"),
    "latency_monitor": ("rths_system", "latency_monitor", "rths_system.nodes.latency_monitor:LatencyMonitorNode"),
    "recorder": ("rths_system", "recorder", "rths_system.nodes.recorder:RecorderNode"),
}


@dataclass
class RunPlan:
    run_dir: pathlib.Path
    bag: pathlib.Path
    params_file: pathlib.Path
    scenario_file: pathlib.Path
    artifact_path: str
    artifact_hash: str
    control: str
    mode: str
    layout: str
    damper: str
    damper_node: str
    n_steps: int
    dt: float
    model: str
    meta: dict = field(default_factory=dict)


def executable(package: str, exe: str) -> str:
    """Where ``ros2 run package exe`` finds it: <prefix>/lib/<package>/<exe> via the ament index."""
    from ament_index_python.packages import get_package_prefix

    path = pathlib.Path(get_package_prefix(package)) / "lib" / package / exe
    if not path.is_file():
        raise FileNotFoundError(f"{package} {exe}: no executable at {path} (run ./rths setup)")
    return str(path)


def default_bag_name() -> str:
    return "bags/run-" + time.strftime("%Y%m%d-%H%M%S")


def plan_run(scenario_path, overrides, control, mode, layout, damper="sim", damper_node="damper_plant",
             duration=None, bag=None, model="beam", progress=print, run_dir=None, validate_only=False,
             fault_steps=100, fault_timeout_s=2.0):
    """Validate everything and write the run directory; start nothing.

    ``validate_only``: stop after validating the scenario and the arguments (returns None)."""
    from rths_system.closed_loop import prepare_artifact
    from rths_system.scenario import load_mapping, scenario_from_mapping, with_model_defaults

    if mode not in MODES:
        raise ValueError(f"--mode: must be one of {MODES}, got {mode!r}")
    if layout not in LAYOUTS:
        raise ValueError(f"--layout: must be one of {LAYOUTS}, got {layout!r}")
    overrides = with_model_defaults(model, scenario_path, overrides)
    if duration is not None:
        if not duration > 0:
            raise ValueError(f"--duration: must be > 0, got {duration}")
        overrides.append(f"run.duration={float(duration)}")
    mapping = load_mapping(scenario_path, overrides)
    scn = scenario_from_mapping(mapping, None if scenario_path is None else str(scenario_path))
    if control is None:
        control = scn.controller.mode
    bag = pathlib.Path(bag or default_bag_name())
    if bag.exists():
        raise FileExistsError(f"--bag: {bag} exists already (bags are never overwritten)")
    if validate_only:
        return None
    art, art_path, mm = prepare_artifact(scn, model=model, cache=True, progress=progress)
    n_steps = art.n_steps  # --duration is the run.duration the artifact was built for
    run_dir = pathlib.Path(run_dir) if run_dir else pathlib.Path(os.environ.get("RTHS_ROOT", ".")) / ".cache" / "runs" / (bag.name + "-" + str(os.getpid()))
    run_dir.mkdir(parents=True, exist_ok=True)
    scenario_file = run_dir / "scenario.yaml"
    scenario_file.write_text(yaml.safe_dump(mapping, sort_keys=True))
    model_file = run_dir / "bridge_model.npz"
    mm.save(model_file)
    n_d = len(art.input_names)
    dt = art.dt
    wait_for = ["convolution", "controller", damper_node, "latency_monitor", "recorder"]
    meta = {
        "artifact_hash": art.meta.get("model_hash", ""),
        "artifact": art_path,
        "control": control,
        "mode": mode,
        "layout": layout,
        "damper": damper,
        "model": model,
        "n_steps": n_steps,
        "dt": dt,
        "scenario_source": None if scenario_path is None else str(scenario_path),
        "overrides": overrides,
    }
    if int(fault_steps) < 1 or not fault_timeout_s > 0:
        raise ValueError("--fault-steps must be >= 1 and --fault-timeout > 0")
    common = {"mode": mode, "fault_steps": int(fault_steps), "fault_timeout_s": float(fault_timeout_s)}
    params = {
        "truck_response": {**common, "artifact": art_path, "n_steps": n_steps, "wait_for": wait_for},
        "convolution": {**common, "artifact": art_path},
        "controller": {**common, "scenario": str(scenario_file), "control": control,
                       "bridge_model": str(model_file), "n_dampers": n_d, "dt": dt},
        damper_node: {**common, "scenario": str(scenario_file), "n_dampers": n_d, "dt": dt},
        "latency_monitor": {**common, "dt": dt, "summary_path": str(bag / "monitor.json")},
        "recorder": {**common, "bag_path": str(bag), "scenario_file": str(scenario_file),
                     "meta_json": json.dumps(meta)},
    }
    params_file = run_dir / "params.yaml"
    params_file.write_text(yaml.safe_dump({name: {"ros__parameters": p} for name, p in params.items()}, sort_keys=False))
    return RunPlan(run_dir=run_dir, bag=bag, params_file=params_file, scenario_file=scenario_file,
                   artifact_path=art_path, artifact_hash=meta["artifact_hash"], control=control, mode=mode,
                   layout=layout, damper=damper, damper_node=damper_node, n_steps=n_steps, dt=dt, model=model,
                   meta=meta)


def _ros_args(plan: RunPlan, node_name: str) -> list[str]:
    return ["--ros-args", "--params-file", str(plan.params_file), "-r", f"__node:={node_name}"]


def node_argv(plan: RunPlan, name: str) -> list[str]:
    if name == plan.damper_node and plan.damper != "sim":
        return [*shlex.split(plan.damper), *_ros_args(plan, name)]
    pkg, exe, _ = NODES[name]
    return [executable(pkg, exe), *_ros_args(plan, name)]


def start_processes(plan: RunPlan, names, log_dir: pathlib.Path) -> dict:
    """Start nodes as separate processes (inside the current sandbox); returns name -> Popen."""
    if not sandbox.in_sandbox():
        raise sandbox.SandboxError("start_processes: must run inside the rths sandbox")
    log_dir.mkdir(parents=True, exist_ok=True)
    procs = {}
    for name in names:
        log = open(log_dir / f"{name}.log", "w")
        procs[name] = subprocess.Popen(node_argv(plan, name), stdout=log, stderr=subprocess.STDOUT)
    return procs


def _composed_nodes(plan: RunPlan, names):
    import importlib

    nodes = []
    for name in names:
        mod, cls = NODES[name][2].split(":")
        nodes.append(getattr(importlib.import_module(mod), cls)())
    return nodes


def run_plan(plan: RunPlan, timeout_s: float | None = None, on_started=None) -> dict:
    """Run the graph of a plan to the end; returns the outcome (exit codes, monitor summary)."""
    sandbox.require_sandbox("the rths launcher")
    names = ["latency_monitor", "recorder", "damper_plant", "controller", "convolution", "truck_response"]
    if plan.damper_node != "damper_plant":
        names[names.index("damper_plant")] = plan.damper_node
    budget = timeout_s if timeout_s is not None else 120.0 + plan.n_steps * plan.dt * (3.0 if plan.mode == "realtime" else 40.0)
    log_dir = plan.run_dir / "logs"
    t0 = time.monotonic()
    outcome = {"layout": plan.layout, "mode": plan.mode, "bag": str(plan.bag), "exit_codes": {}}
    if plan.layout == "processes":
        procs = start_processes(plan, names, log_dir)
        if on_started:
            on_started(procs)
        try:
            for name, p in procs.items():
                remaining = max(1.0, budget - (time.monotonic() - t0))
                try:
                    outcome["exit_codes"][name] = p.wait(remaining)
                except subprocess.TimeoutExpired:
                    outcome["exit_codes"][name] = "timeout"
        finally:
            for p in procs.values():
                if p.poll() is None:
                    p.terminate()
            for p in procs.values():
                try:
                    p.wait(5)
                except subprocess.TimeoutExpired:
                    p.kill()
    else:
        import rclpy

        from rths_common.node import spin_until_finished

        external = {}
        inproc = list(names)
        if plan.damper != "sim":
            inproc.remove(plan.damper_node)
            external = start_processes(plan, [plan.damper_node], log_dir)
        rclpy.init(args=["--ros-args", "--params-file", str(plan.params_file)])
        try:
            nodes = _composed_nodes(plan, inproc)
            if on_started:
                on_started({**external, **{n.get_name(): n for n in nodes}})
            ok = spin_until_finished(nodes, "events", timeout_s=budget)
            for n in nodes:
                outcome["exit_codes"][n.get_name()] = 0 if n.final_state != 2 else 1
                n.destroy_node()
            outcome["spin_ok"] = ok
        finally:
            rclpy.shutdown()
            for p in external.values():
                try:
                    outcome["exit_codes"][plan.damper_node] = p.wait(5)
                except subprocess.TimeoutExpired:
                    p.terminate()
                    outcome["exit_codes"][plan.damper_node] = "terminated"
    outcome["wall_time_s"] = time.monotonic() - t0
    mon = plan.bag / "monitor.json"
    outcome["monitor"] = json.loads(mon.read_text()) if mon.exists() else None
    return outcome
