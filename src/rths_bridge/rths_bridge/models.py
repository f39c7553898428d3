"""Registry of bridge models: ``build_model(name, bridge, truck, dampers, run)``.

Every entry returns ``(ModalModel, TruckExcitation)``.  ``"beam"``: :func:`rths_bridge.beam.build_beam`.
``"fe"``: the shell FE model of report section 3.2, imported lazily from
``rths_bridge.fe.api.build_fe_model(bridge=..., truck=..., dampers=..., run=...)`` (keyword
arguments; written by the FE package).
"""

from __future__ import annotations

import importlib
from typing import Callable

from rths_bridge.config import BeamConfig, DamperLayout, RunConfig, TruckConfig
from rths_bridge.modal import ModalModel
from rths_bridge.trucks import TruckExcitation


def _beam(bridge, truck, dampers, run):
    from rths_bridge.beam import build_beam

    return build_beam(bridge, truck, dampers, run)


def _fe(bridge, truck, dampers, run):
    try:
        api = importlib.import_module("rths_bridge.fe.api")
    except ImportError as exc:
        raise ValueError(f"model 'fe': rths_bridge.fe.api is not available ({exc})") from None
    return api.build_fe_model(bridge=bridge, truck=truck, dampers=dampers, run=run)


MODELS: dict[str, Callable] = {"beam": _beam, "fe": _fe}


def build_model(
    name: str,
    bridge: BeamConfig | None = None,
    truck: TruckConfig | None = None,
    dampers: DamperLayout | None = None,
    run: RunConfig | None = None,
) -> tuple[ModalModel, TruckExcitation]:
    """Build the named bridge model for a scenario's sections (defaults for None)."""
    if name not in MODELS:
        raise ValueError(f"model: unknown bridge model {name!r}; known: {sorted(MODELS)}")
    return MODELS[name](
        bridge if bridge is not None else BeamConfig(),
        truck if truck is not None else TruckConfig(),
        dampers if dampers is not None else DamperLayout(),
        run if run is not None else RunConfig(),
    )
