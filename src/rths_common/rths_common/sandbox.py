"""The loopback-only sandbox that every ROS 2 process of the project runs in.

DDS discovery multicasts on every interface it finds; on this project's machines nothing of it may
leave loopback.  :func:`sandbox_argv` wraps a command so that it runs in new network and mount
namespaces (``unshare --net --mount``, root needed) where

* the only interface is ``lo``, brought up, with multicast on and 224.0.0.0/4 routed to it;
* ``/dev/shm`` is a private tmpfs (Fast DDS shared-memory segments of a killed process die with
  the namespace instead of leaking into the next run);
* ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a per-run ``ROS_DOMAIN_ID`` are set;
* ``RTHS_SANDBOX=1`` marks the environment, and :func:`require_sandbox` (called by every node's
  ``main()`` before ``rclpy.init``) refuses to start a DDS participant anywhere else.

All processes of one graph run share one sandbox (one namespace) so that they can talk to each
other: the launcher starts *itself* inside the sandbox and spawns the nodes from there.

Command line: ``python -m rths_common.sandbox [--domain-id N] [--] CMD [ARG...]``.
"""

from __future__ import annotations

import argparse
import os
import random
import shlex
import socket
import subprocess
import sys

SANDBOX_ENV = "RTHS_SANDBOX"

# Runs inside the new namespaces, before exec'ing the wrapped command ("$@").
_INIT = (
    "set -e; "
    "ip link set lo up; "
    "ip link set lo multicast on; "
    "ip route add 224.0.0.0/4 dev lo; "
    "mount --make-rprivate / 2>/dev/null || true; "
    "mount -t tmpfs -o size=512m tmpfs /dev/shm; "
    'exec "$@"'
)


class SandboxError(RuntimeError):
    """The sandbox could not be created or a DDS participant would start outside it."""


def new_domain_id() -> int:
    """A ROS_DOMAIN_ID for one run (0-101 are the portable range; avoid 0, the default)."""
    return random.SystemRandom().randint(1, 101)


def sandbox_env(domain_id: int | None = None, base: dict | None = None) -> dict:
    env = dict(os.environ if base is None else base)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_DOMAIN_ID"] = str(new_domain_id() if domain_id is None else int(domain_id))
    env.pop("ROS_STATIC_PEERS", None)
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    env[SANDBOX_ENV] = "1"
    return env


def sandbox_argv(cmd: list[str]) -> list[str]:
    """argv that runs ``cmd`` inside fresh loopback-only network + mount namespaces."""
    if not cmd:
        raise ValueError("sandbox: no command given")
    return ["unshare", "--net", "--mount", "bash", "-c", _INIT, "rths-sandbox", *cmd]


def in_sandbox() -> bool:
    """True if this process is inside an rths sandbox: marked, and loopback is the only interface."""
    if os.environ.get(SANDBOX_ENV) != "1":
        return False
    return interfaces() == ["lo"]


def interfaces() -> list[str]:
    """Network interfaces of this process's network namespace (netlink, not the /sys mount)."""
    return sorted(name for _, name in socket.if_nameindex())


def require_sandbox(what: str = "this node") -> None:
    """Refuse to start a DDS participant outside the loopback-only sandbox."""
    if os.environ.get("RTHS_ALLOW_UNCONFINED") == "1":  # for a user's own full ROS 2 lab install
        return
    if not in_sandbox():
        ifaces = ", ".join(interfaces())
        raise SandboxError(
            f"{what} refuses to start a DDS participant outside the rths loopback sandbox "
            f"(interfaces here: {ifaces}). Start it through `python -m rths_common.sandbox -- ...` "
            "or `./rths run`; on a lab machine where DDS may use the network, set "
            "RTHS_ALLOW_UNCONFINED=1 deliberately."
        )


def popen(cmd: list[str], domain_id: int | None = None, env: dict | None = None, **kw) -> subprocess.Popen:
    """Start ``cmd`` in a new sandbox (or directly, if already inside one)."""
    full_env = sandbox_env(domain_id, env)
    argv = list(cmd) if in_sandbox() else sandbox_argv(list(cmd))
    return subprocess.Popen(argv, env=full_env, **kw)


def run(cmd: list[str], domain_id: int | None = None, env: dict | None = None, **kw) -> subprocess.CompletedProcess:
    """Run ``cmd`` to completion in a new sandbox (or directly, if already inside one)."""
    full_env = sandbox_env(domain_id, env)
    argv = list(cmd) if in_sandbox() else sandbox_argv(list(cmd))
    return subprocess.run(argv, env=full_env, **kw)


def reexec_in_sandbox(argv: list[str] | None = None, domain_id: int | None = None) -> None:
    """Replace this process by itself running inside a sandbox (no-op when already inside)."""
    if in_sandbox():
        return
    argv = list(sys.argv if argv is None else argv)
    full = sandbox_argv([sys.executable, *argv])
    os.execvpe(full[0], full, sandbox_env(domain_id))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m rths_common.sandbox", description=__doc__.split("\n\n")[0])
    p.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: random 1-101)")
    p.add_argument("cmd", nargs=argparse.REMAINDER, help="command and arguments")
    a = p.parse_args(argv)
    cmd = a.cmd[1:] if a.cmd[:1] == ["--"] else a.cmd
    if not cmd:
        p.error("no command given")
    child = popen(cmd, domain_id=a.domain_id)
    try:
        rc = child.wait()
    except KeyboardInterrupt:  # Ctrl-C reached the child too (same process group): let it stop
        try:
            rc = child.wait(10)
        except subprocess.TimeoutExpired:
            child.kill()
            rc = child.wait()
    proc = subprocess.CompletedProcess(cmd, rc)
    if proc.returncode != 0 and proc.returncode == 1 and os.geteuid() != 0:
        print(f"sandbox: {shlex.join(cmd)} failed; creating namespaces needs root", file=sys.stderr)
    return proc.returncode


if __name__ == "__main__":
    sys.exit(main())
