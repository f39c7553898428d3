"""The precomputation artifact: truck response and kernels of one bridge model, saved to disk.

File format (``FORMAT_VERSION`` 1; ARCHITECTURE "Artifact"): one ``.npz`` with the arrays

* ``t`` (n_steps,) s, ``t_k = k dt``;
* ``y_truck`` (n_steps, n_out): the truck response on every output;
* ``kernels`` (n_taps, n_out, n_in): ``kernels[m] = H[m]`` (lag m in steps, ``H[0] = 0``);
* ``meta_json``: the metadata as a JSON string (0-d unicode array),

plus a sidecar ``.json`` with the same metadata: ``format_version``, ``model_hash``, ``dt``,
``method`` (zoh|foh|rectangle), ``tolerance``, ``truncation_error`` (max over output/input pairs
of the proven l1 tail bound of the omitted lags relative to the kernel's l1 norm),
``input_names``, ``output_names``, ``output_units``, ``online_outputs``, ``model`` (the model's
meta: its description), and extras (``n_taps``, ``tolerance_met``, ``truncation_bound_per_output``
(per output, max over inputs, absolute per N of force), ``natural_frequencies_hz``).

Cache: ``<cache_dir>/<model_hash>.npz`` (+ ``.json``), ``cache_dir`` defaulting to
``$RTHS_CACHE_DIR`` or ``./.cache/artifacts``.  The model hash is the SHA-256 (first 20 hex digits)
of the model description (the model's ``meta``, the discretisation method, dt, tolerance, the
format version) together with the bytes of the model's arrays and of the truck excitation, so a
changed model can never pick up a stale file.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rths_bridge.kernels import check_dt, check_method, discretize, truck_response, truncated_kernels
from rths_bridge.modal import ModalModel, index_of, jsonable
from rths_bridge.trucks import TruckExcitation

FORMAT_VERSION = 1


_jsonable = jsonable  # one implementation (rths_bridge.modal)


def default_cache_dir() -> Path:
    return Path(os.environ.get("RTHS_CACHE_DIR", Path.cwd() / ".cache" / "artifacts"))


def model_hash(model: ModalModel, excitation: TruckExcitation, method: str, tolerance: float) -> str:
    h = hashlib.sha256()
    desc = {
        "format_version": FORMAT_VERSION,
        "meta": _jsonable(model.meta),
        "method": method,
        "dt": float(excitation.dt),
        "tolerance": float(tolerance),
        "input_names": list(model.input_names),
        "output_names": list(model.output_names),
    }
    h.update(json.dumps(desc, sort_keys=True).encode())
    arrays = [model.omega, model.zeta, model.input_shapes, model.output_q, model.output_qdot, excitation.modal_force]
    if model.residual is not None:
        arrays.append(model.residual)
    if excitation.residual_output is not None:
        arrays.append(excitation.residual_output)
    for a in arrays:
        a = np.ascontiguousarray(a, dtype=float)
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:20]


@dataclass(frozen=True, eq=False)
class Artifact:
    """Precomputed truck response and kernels (see module docstring)."""

    t: np.ndarray
    y_truck: np.ndarray
    kernels: np.ndarray
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("t", "y_truck", "kernels"):
            a = np.asarray(getattr(self, name), dtype=float)
            if not np.all(np.isfinite(a)):
                raise ValueError(f"artifact.{name}: contains NaN or infinite values")
            object.__setattr__(self, name, a)
        n_steps, n_out = self.y_truck.shape
        if self.t.shape != (n_steps,):
            raise ValueError("artifact.t: one time per row of y_truck")
        if self.kernels.ndim != 3 or self.kernels.shape[1] != n_out:
            raise ValueError("artifact.kernels: need (n_taps, n_out, n_in) with n_out of y_truck")
        if len(self.output_names) != n_out or len(self.input_names) != self.kernels.shape[2]:
            raise ValueError("artifact.meta: input_names/output_names do not match the arrays")

    @property
    def dt(self) -> float:
        return float(self.meta["dt"])

    @property
    def n_steps(self) -> int:
        return int(self.y_truck.shape[0])

    @property
    def n_taps(self) -> int:
        return int(self.kernels.shape[0])

    @property
    def input_names(self) -> tuple[str, ...]:
        return tuple(self.meta["input_names"])

    @property
    def output_names(self) -> tuple[str, ...]:
        return tuple(self.meta["output_names"])

    @property
    def output_units(self) -> tuple[str, ...]:
        return tuple(self.meta["output_units"])

    @property
    def online_outputs(self) -> tuple[str, ...]:
        return tuple(self.meta.get("online_outputs", self.output_names))

    def output_index(self, names) -> list[int]:
        return index_of(self.output_names, names, "this artifact")

    # -- files --
    def save(self, path: str | Path) -> Path:
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(".npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        meta_s = json.dumps(_jsonable(self.meta), sort_keys=True)
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez(tmp, t=self.t, y_truck=self.y_truck, kernels=self.kernels, meta_json=np.array(meta_s))
        os.replace(tmp, path)
        path.with_suffix(".json").write_text(json.dumps(_jsonable(self.meta), sort_keys=True, indent=1) + "\n")
        return path

    @classmethod
    def load(cls, path: str | Path) -> "Artifact":
        path = Path(path)
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta_json"]))
            if meta.get("format_version") != FORMAT_VERSION:
                raise ValueError(
                    f"{path}: artifact format_version {meta.get('format_version')!r}, expected {FORMAT_VERSION}"
                )
            return cls(t=z["t"], y_truck=z["y_truck"], kernels=z["kernels"], meta=meta)


def build_artifact(
    model: ModalModel,
    excitation: TruckExcitation,
    method: str = "zoh",
    tolerance: float = 1e-3,
    max_taps: int | None = None,
    online_outputs=None,
    progress=None,
) -> Artifact:
    """Truck response and truncated kernels of ``model`` (kernels never longer than the run)."""
    check_method(method)
    dt = check_dt(excitation.dt)
    say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    disc = discretize(model, dt=dt, method=method)
    y_t = truck_response(model, disc, excitation)
    say(f"truck response: {y_t.shape[0]} steps x {y_t.shape[1]} outputs ({time.perf_counter() - t0:.2f} s)")
    cap = excitation.n_steps if max_taps is None else int(max_taps)
    tk = truncated_kernels(model, disc, tolerance, cap)
    say(
        f"kernels: {tk.kernels.shape[0]} taps x {model.n_outputs} outputs x {model.n_inputs} inputs, "
        f"truncation error {tk.relative_error:.3g} (tolerance {tolerance:g}"
        f"{'' if tk.tolerance_met else '; not reached within the run length'}) ({time.perf_counter() - t0:.2f} s)"
    )
    covers = tk.kernels.shape[0] >= excitation.n_steps
    if covers:
        say("kernels span the whole run: their truncation has no effect on this run's outputs")
    online = list(online_outputs) if online_outputs is not None else list(model.meta.get("online_outputs", model.output_names))
    meta = {
        "format_version": FORMAT_VERSION,
        "model_hash": model_hash(model, excitation, method, tolerance),
        "dt": dt,
        "method": method,
        "tolerance": float(tolerance),
        "truncation_error": float(tk.relative_error),
        "tolerance_met": bool(tk.tolerance_met),
        "truncation_bound_per_output": (tk.tail_bound.max(axis=1) if model.n_inputs else np.zeros(model.n_outputs)).tolist(),
        "n_taps": int(tk.kernels.shape[0]),
        "kernels_cover_run": bool(covers),
        "input_names": list(model.input_names),
        "output_names": list(model.output_names),
        "output_units": list(model.output_units),
        "online_outputs": online,
        "natural_frequencies_hz": model.frequencies_hz.tolist(),
        "model": _jsonable(model.meta),
    }
    t = np.arange(excitation.n_steps) * dt
    return Artifact(t=t, y_truck=y_t, kernels=tk.kernels, meta=meta)


def cached_artifact(
    model: ModalModel,
    excitation: TruckExcitation,
    method: str = "zoh",
    tolerance: float = 1e-3,
    cache_dir: str | Path | None = None,
    progress=None,
    rebuild: bool = False,
) -> tuple[Artifact, Path]:
    """Load the artifact of this model from the cache, or build and store it."""
    cache = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    key = model_hash(model, excitation, method, tolerance)
    path = cache / f"{key}.npz"
    say = progress or (lambda msg: None)
    if path.exists() and not rebuild:
        try:
            art = Artifact.load(path)
            say(f"artifact from cache: {path}")
            return art, path
        except (ValueError, OSError, KeyError) as exc:
            say(f"cached artifact unusable ({exc}); rebuilding")
    art = build_artifact(model, excitation, method, tolerance, progress=progress)
    art.save(path)
    say(f"artifact written: {path}")
    return art, path
