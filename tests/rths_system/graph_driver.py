"""Runs one graph inside the sandbox for the graph tests; prints the outcome as JSON on the last line.

usage: graph_driver.py JSON_ARGS   where JSON_ARGS holds plan_run keyword arguments plus optional
``kill_after_s`` (SIGKILL the damper node that long after truck_response started the steps).
"""

import json
import os
import signal
import sys
import threading
import time

from rths_common import sandbox
from rths_system.launch import plan_run, run_plan


def main():
    sandbox.require_sandbox("graph_driver")
    kw = json.loads(sys.argv[1])
    kill_after_s = kw.pop("kill_after_s", None)
    plan = plan_run(progress=lambda m: None, **kw)
    killed = {}

    def on_started(handles):
        if kill_after_s is None:
            return
        p = handles.get(plan.damper_node)
        truck = handles.get("truck_response")
        log = plan.run_dir / "logs" / "truck_response.log"

        def under_way():
            if hasattr(truck, "started"):  # composed: the node object itself
                return truck.started
            return log.exists() and "starting" in log.read_text()

        def killer():
            t_end = time.time() + 120
            while not under_way() and time.time() < t_end:
                time.sleep(0.05)
            time.sleep(kill_after_s)
            killed["t"] = time.time()
            os.kill(p.pid, signal.SIGKILL)

        threading.Thread(target=killer, daemon=True).start()

    out = run_plan(plan, timeout_s=180, on_started=on_started)
    out["killed"] = bool(killed)
    print(json.dumps(out, default=str))


if __name__ == "__main__":
    main()
