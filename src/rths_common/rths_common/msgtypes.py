"""The rths message definitions for rosbags (no rclpy): register them from the package's own .msg files.

The bag recorder, ``./rths inspect`` and ``./rths post`` read and write bags with rosbags; the
types they register come from the very ``.msg`` files that rosidl builds, so the RIHS01 type hashes
in a bag equal those of the built interface package.
"""

from __future__ import annotations

import os
import pathlib

PACKAGE = "rths_interfaces"
MESSAGES = (
    "InterfaceCommand",
    "DamperMeasurement",
    "DamperCommand",
    "SensorOutputs",
    "TruckResponse",
    "StepHeartbeat",
)


def msg_dir() -> pathlib.Path:
    """Directory holding rths_interfaces' .msg files: the install space, else the source tree."""
    candidates = []
    try:
        from ament_index_python.packages import get_package_share_directory

        candidates.append(pathlib.Path(get_package_share_directory(PACKAGE)) / "msg")
    except Exception:  # not built / not sourced: fall back to the source tree
        pass
    root = os.environ.get("RTHS_ROOT")
    if root:
        candidates.append(pathlib.Path(root) / "src" / PACKAGE / "msg")
    candidates.append(pathlib.Path(__file__).resolve().parents[2] / PACKAGE / "msg")
    for c in candidates:
        if (c / "InterfaceCommand.msg").is_file():
            return c
    raise FileNotFoundError(f"cannot find the {PACKAGE} .msg files (looked in {', '.join(map(str, candidates))})")


def type_name(msg: str) -> str:
    return f"{PACKAGE}/msg/{msg}"


def rths_typestore():
    """A rosbags type store for ROS 2 Jazzy plus every rths message type."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    d = msg_dir()
    types = {}
    for m in MESSAGES:
        types.update(get_types_from_msg((d / f"{m}.msg").read_text(), type_name(m)))
    store.register(types)
    return store
