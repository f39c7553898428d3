"""Scenario loading: YAML file + ``--set a.b=v`` overrides -> one frozen :class:`Scenario`.

Sections (ARCHITECTURE "Configuration"): ``bridge``, ``truck``, ``dampers``, ``run``
(:mod:`rths_bridge.config`), ``plant`` (:class:`rths_damper.config.PlantConfig`) and
``controller`` (:class:`rths_controller.config.ControllerConfig`).  Missing sections take their
defaults; unknown sections and bad fields raise ``ValueError`` naming the dotted field.

Overrides are applied to the mapping before validation; each value is parsed as YAML
(``--set truck.speed=25`` gives a number, ``--set dampers.x=[3,20]`` a list,
``--set truck.name=section3`` a string).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

import yaml

from rths_bridge.config import BeamConfig, DamperLayout, RunConfig, TruckConfig

SECTIONS = ("bridge", "truck", "dampers", "plant", "controller", "run")


@dataclass(frozen=True)
class Scenario:
    bridge: BeamConfig
    truck: TruckConfig
    dampers: DamperLayout
    plant: Any  # rths_damper.config.PlantConfig
    controller: Any  # rths_controller.config.ControllerConfig
    run: RunConfig
    source: str | None = None  # the YAML file, if any


def parse_override(item: str) -> tuple[list[str], Any]:
    if "=" not in item:
        raise ValueError(f"--set {item}: expected key=value (e.g. truck.speed=25)")
    key, raw = item.split("=", 1)
    key = key.strip()
    parts = key.split(".")
    if not key or any(not p for p in parts):
        raise ValueError(f"--set {item}: bad key {key!r}")
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError as exc:
        raise ValueError(f"{key}: cannot parse value {raw!r} ({exc})") from None
    return parts, value


def apply_overrides(mapping: dict, overrides: Iterable[str]) -> dict:
    """A copy of ``mapping`` with the ``a.b=v`` overrides applied (intermediate mappings created)."""
    import copy

    out = copy.deepcopy(mapping)
    for item in overrides or ():
        parts, value = parse_override(item)
        node = out
        for i, p in enumerate(parts[:-1]):
            nxt = node.get(p)
            if nxt is None:
                nxt = node[p] = {}
            elif not isinstance(nxt, dict):
                raise ValueError(f"{'.'.join(parts[: i + 1])}: is not a section, cannot set {'.'.join(parts)}")
            node = nxt
        node[parts[-1]] = value
    return out


def _lazy_from_dict(module: str, cls: str, mapping, where: str):
    try:
        mod = importlib.import_module(module)
        klass = getattr(mod, cls)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"{where}: cannot load {module}.{cls} to parse this section ({exc})") from None
    return klass.from_dict(mapping, where)


def scenario_from_mapping(mapping: Mapping[str, Any] | None, source: str | None = None) -> Scenario:
    mapping = {} if mapping is None else mapping
    if not isinstance(mapping, Mapping):
        raise ValueError(f"scenario: the top level must be a mapping of sections, got {type(mapping).__name__}")
    for k in mapping:
        if k not in SECTIONS:
            raise ValueError(f"{k}: unknown section (known: {', '.join(SECTIONS)})")
    bridge = BeamConfig.from_dict(mapping.get("bridge"), "bridge")
    truck = TruckConfig.from_dict(mapping.get("truck"), "truck")
    dampers = DamperLayout.from_dict(mapping.get("dampers"), "dampers")
    run = RunConfig.from_dict(mapping.get("run"), "run")
    dampers.validate_for_span(bridge.length, "dampers")
    plant = _lazy_from_dict("rths_damper.config", "PlantConfig", mapping.get("plant"), "plant")
    controller = _lazy_from_dict("rths_controller.config", "ControllerConfig", mapping.get("controller"), "controller")
    return Scenario(bridge=bridge, truck=truck, dampers=dampers, plant=plant, controller=controller, run=run,
                    source=source)


def load_mapping(path: str | Path | None = None, overrides: Iterable[str] = ()) -> dict:
    """The scenario as a plain mapping: the YAML file (None: empty) with the overrides applied.

    This is what the launcher writes for the nodes (each node validates its own sections)."""
    mapping: dict = {}
    if path is not None:
        p = Path(path)
        if not p.exists():
            raise FileNotFoundError(f"scenario file not found: {p}")
        try:
            loaded = yaml.safe_load(p.read_text())
        except yaml.YAMLError as exc:
            raise ValueError(f"{p}: not valid YAML ({exc})") from None
        if loaded is None:
            loaded = {}
        if not isinstance(loaded, dict):
            raise ValueError(f"{p}: the top level must be a mapping of sections")
        mapping = loaded
    return apply_overrides(mapping, overrides)


def load_scenario(path: str | Path | None = None, overrides: Iterable[str] = ()) -> Scenario:
    """Load a scenario YAML (None: all defaults), apply ``a.b=v`` overrides, validate."""
    mapping = load_mapping(path, overrides)
    return scenario_from_mapping(mapping, None if path is None else str(path))


def with_model_defaults(model: str, path: str | Path | None, overrides: Iterable[str]) -> list[str]:
    """The overrides, plus the defaults a bridge model implies where the scenario is silent.

    ``fe``: the shell model of span 1 is loaded through tire patches by the section-3.3 truck, so
    ``truck.name=section3`` unless the scenario or an override names a truck."""
    overrides = list(overrides or [])
    if model == "fe" and "name" not in (load_mapping(path, overrides).get("truck") or {}):
        overrides.insert(0, "truck.name=section3")
    return overrides
