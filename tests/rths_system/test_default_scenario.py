"""scenarios/default.yaml is the built-in default scenario, written out."""

import dataclasses
import pathlib

from rths_system.scenario import load_scenario

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _plain(o):
    if dataclasses.is_dataclass(o):
        return {f.name: _plain(getattr(o, f.name)) for f in dataclasses.fields(o) if f.name != "source"}
    if isinstance(o, (list, tuple)):
        return [_plain(v) for v in o]
    if isinstance(o, dict):
        return {k: _plain(v) for k, v in o.items()}
    return o


def test_default_yaml_equals_builtin_defaults():
    assert _plain(load_scenario(ROOT / "scenarios" / "default.yaml")) == _plain(load_scenario(None))
