"""Entry point of the FE model for the bridge-model registry (``rths_bridge.models``, ``--model fe``).

``build_fe_model(bridge=BeamConfig, truck=TruckConfig, dampers=DamperLayout, run=RunConfig)``
returns ``(ModalModel, TruckExcitation)`` like the beam.  The FE options are
``bridge.fe`` (a mapping parsed by :meth:`FEConfig.from_dict` with ``where="bridge.fe"``); the
beam fields of ``bridge`` are not used.  An :class:`FEConfig` may be passed as ``bridge`` too.

The expensive part (OpenSees eigen analysis and the adjoint static solves) depends on the
FEConfig only and is cached in ``<cache>/fe/<hash>.npz`` (``<cache>`` = ``$RTHS_CACHE_DIR`` or
``.cache``; the artifact cache lives beside it); the truck (any truck, lane, speed or run length)
is applied to the cached deck mode shapes and residual flexibilities in well under a second.

Dampers: two under G3, 3 m from each abutment, 45 degrees (report 3.2), damper0 north (roller,
entry end), damper1 south (pinned end).  Explicit ``dampers.x`` (m from the north support)
overrides the positions; the brace stiffness in the model meta comes from ``dampers`` (tube
geometry) for these positions.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from .config import FEConfig
from .model import build_mesh
from . import reduction as R

#: bump when the model or the reduction changes in a way that invalidates cached bases
FE_CODE_VERSION = 3


def fe_cache_dir() -> Path:
    base = os.environ.get("RTHS_CACHE_DIR")
    return (Path(base).parent if base else Path.cwd() / ".cache") / "fe"


def basis_key(cfg: FEConfig) -> str:
    return f"v{FE_CODE_VERSION}-{cfg.hash()}"


def _stderr(msg) -> None:
    print(msg, file=sys.stderr, flush=True)


def load_or_compute_basis(cfg: FEConfig, progress=_stderr, cache_dir=None, rebuild=False) -> R.FEBasis:
    say = progress or (lambda *a, **k: None)
    cache = Path(cache_dir) if cache_dir is not None else fe_cache_dir()
    path = cache / f"{basis_key(cfg)}.npz"
    if path.exists() and not rebuild:
        try:
            with np.load(path, allow_pickle=False) as z:
                info = json.loads(str(z["info_json"]))
                basis = R.FEBasis(
                    omega=z["omega"], keys=list(info["keys"]), phi_func=z["phi_func"], phi_in=z["phi_in"],
                    phi_deck=z["phi_deck"], r_func_in=z["r_func_in"] if "r_func_in" in z else None,
                    r_deck=z["r_deck"] if "r_deck" in z else None, deck_x=z["deck_x"], deck_y=z["deck_y"],
                    info=info["info"])
            if cfg.static_correction and basis.r_deck is None:
                raise ValueError("cached basis has no static correction")
            say(f"fe: modal basis from cache: {path}")
            basis.info = dict(basis.info, cache_hit=True, cache_path=str(path))
            return basis
        except (OSError, KeyError, ValueError) as exc:
            say(f"fe: cached basis unusable ({exc}); recomputing")
    basis = R.compute_basis(cfg, progress=say)
    save_basis(cfg, basis, cache, progress=say)
    return basis


def save_basis(cfg: FEConfig, basis: R.FEBasis, cache_dir=None, progress=None) -> Path:
    cache = Path(cache_dir) if cache_dir is not None else fe_cache_dir()
    path = cache / f"{basis_key(cfg)}.npz"
    cache.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    info = {k: v for k, v in basis.info.items() if k not in ("extra_static",)}
    np.savez(tmp, **basis.to_arrays(),
             info_json=json.dumps({"keys": basis.keys, "info": info, "config": cfg.to_dict()}))
    os.replace(tmp, path)
    if progress:
        progress(f"fe: modal basis written: {path}")
    basis.info = dict(basis.info, cache_hit=False, cache_path=str(path))
    return path


def fe_config_of(bridge) -> FEConfig:
    if isinstance(bridge, FEConfig):
        return bridge
    if bridge is None:
        return FEConfig()
    opts = getattr(bridge, "fe", None)
    if isinstance(bridge, dict):
        opts = bridge
    return FEConfig.from_dict(dict(opts or {}), where="bridge.fe")


def _resolve_truck(truck):
    from rths_bridge.config import TruckConfig

    if truck is None:
        truck = TruckConfig(name="section3")
    tr = truck.truck() if hasattr(truck, "truck") else truck
    if tr.track_m is None or tr.tire_patch_m is None:
        raise ValueError(
            f"truck.name: the FE model needs a truck with a track and tire patches (e.g. 'section3'), "
            f"{tr.name!r} has none")
    return truck, tr


def truck_load_matrix(basis: R.FEBasis, cfg: FEConfig, tr, t: np.ndarray, n_sub: int = 4):
    """(n_steps, n_deck) downward nodal loads of the truck at times t (first axle at the north
    support at t = 0, moving south at tr.speed_mps), straddling the damper girder (G3)."""
    yg = (np.arange(cfg.n_girders) - (cfg.n_girders - 1) / 2) * cfg.girder_spacing_m
    yc = yg[cfg.damper_girder - 1]
    wheel_y = (yc - tr.track_m / 2, yc + tr.track_m / 2)
    ax = tr.axle_positions(t)  # (n_steps, n_axles), x from the north support
    x, y, w = R.tire_points(tr, ax, wheel_y, n_sub=n_sub)
    return R.deck_load_matrix(basis, x, y, w)


def build_fe_model(bridge=None, truck=None, dampers=None, run=None, progress=_stderr, cache_dir=None,
                   rebuild=False, zeta=None):
    """``(ModalModel, TruckExcitation)`` of the shell FE model (see the module docstring)."""
    from rths_bridge.config import DamperLayout, RunConfig
    from rths_bridge.modal import ModalModel  # noqa: F401  (documents the return type)
    from rths_bridge.trucks import TruckExcitation

    t0 = time.perf_counter()
    if isinstance(dampers, RunConfig) and run is None:  # build_fe_model(fe_config, truck, run)
        dampers, run = None, dampers
    cfg = fe_config_of(bridge)
    dampers = dampers if dampers is not None else DamperLayout()
    if getattr(dampers, "x", None) is not None and cfg.damper_x_m is None:
        cfg = dataclasses.replace(cfg, damper_x_m=tuple(float(a) for a in dampers.x))
        cfg._check("bridge.fe")
    run = run if run is not None else RunConfig()
    truck_cfg, tr = _resolve_truck(truck)
    basis = load_or_compute_basis(cfg, progress=progress, cache_dir=cache_dir, rebuild=rebuild)
    mesh = build_mesh(cfg)  # geometry only (cheap): output definitions and node grid
    spec = R.output_spec(mesh)
    if basis.deck_x.size != mesh.xs.size or not np.allclose(basis.deck_x, mesh.xs):
        raise ValueError("fe: cached basis does not match the mesh (stale cache?); rebuild it")

    L = cfg.span_m
    pos = cfg.damper_positions()
    lay = dataclasses.replace(dampers, x=tuple(pos), angle_deg=cfg.damper_angle_deg, brace_length=None)
    try:
        k_brace = [None if not np.isfinite(k) else float(k) for k in lay.k_brace(L)]
    except ValueError:
        k_brace = [None] * len(pos)

    n_steps = run.n_steps(L, tr)
    t = np.arange(n_steps) * run.dt
    W = truck_load_matrix(basis, cfg, tr, t)
    p, res = R.truck_excitation_arrays(basis, spec, cfg, W, run.dt)

    online = [n for n in spec.names if n.startswith("damper") and n.endswith(("elongation", "elongation_rate"))]
    online += [n for n in spec.names if n.startswith("strain.ctrl")] + ["midspan.displacement"]
    info = {k: v for k, v in basis.info.items() if k not in ("extra_static", "cache_path", "cache_hit")}
    meta = {
        "model": "fe",
        "fe": cfg.to_dict(),
        "fe_basis_key": basis_key(cfg),
        "fe_info": info,
        "truck": {**(truck_cfg.to_dict() if hasattr(truck_cfg, "to_dict") else {}), "name": tr.name,
                  "weight_N": tr.weight_N, "axle_offsets_m": list(tr.axle_offsets_m),
                  "axle_fractions": list(tr.axle_fractions), "track_m": tr.track_m,
                  "tire_patch_m": list(tr.tire_patch_m), "speed_mps": tr.speed_mps,
                  "lane": f"straddling G{cfg.damper_girder}", "direction": "north to south"},
        "run": {**run.to_dict(), "n_steps": n_steps},
        "dampers": {"x_m": list(pos), "girder": cfg.damper_girder, "angle_deg": cfg.damper_angle_deg},
        "span_m": L,
        "k_brace_N_per_m": k_brace,
        "online_outputs": online,
        **spec.meta,
    }
    model = R.modal_model(basis, spec, cfg, zeta=zeta, meta=meta)
    exc = TruckExcitation(dt=run.dt, modal_force=p, residual_output=res)
    if progress:
        progress(f"fe: reduced model: {model.n_modes} modes, {model.n_outputs} outputs, {model.n_inputs} inputs; "
                 f"truck {tr.name} {n_steps} steps ({time.perf_counter() - t0:.1f} s)")
    return model, exc
