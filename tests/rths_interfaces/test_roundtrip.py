"""Every rths message type round-trips between two processes inside the loopback sandbox."""

import pathlib
import sys

import pytest

from rths_common import sandbox
from rths_common.msgtypes import MESSAGES

pytestmark = pytest.mark.ros
PEER = pathlib.Path(__file__).with_name("roundtrip_peer.py")


def test_every_message_type_round_trips_between_two_processes():
    proc = sandbox.run([sys.executable, str(PEER), "drive"], capture_output=True, text=True, timeout=120)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT")]
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert sorted(ln.split()[1] for ln in lines if ln.split()[2] == "ok") == sorted(MESSAGES)
