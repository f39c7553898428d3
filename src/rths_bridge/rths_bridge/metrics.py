"""Response metrics of one run (truck crossing) from the outputs of a bridge model.

Used by ``./rths simulate``, the off-line closed loop and post-processing.  The strain range at a
station is ``max_t strain - min_t strain`` over the run (peak positive minus peak negative, the
report's "strain range", section 2.3); the envelope is that range at every ``strain.grid{i}``
station (positions ``meta["grid_x_m"]``).  Curvature = strain / ``meta["strain_factor_m"]`` when
the model has a strain factor (the beam); otherwise the curvature keys are None.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

UE = 1e6  # microstrain per unit strain (m/m)


def grid_indices(output_names: Sequence[str]) -> list[int]:
    idx = [(int(n[len("strain.grid"):]), i) for i, n in enumerate(output_names) if n.startswith("strain.grid")]
    return [i for _, i in sorted(idx)]


def strain_range_envelope(y: np.ndarray, output_names: Sequence[str]) -> np.ndarray:
    """Strain range (m/m) at each grid station, in grid order."""
    g = grid_indices(output_names)
    if not g:
        raise KeyError("no strain.grid{i} outputs in this run")
    yg = np.asarray(y)[:, g]
    return yg.max(axis=0) - yg.min(axis=0)


def response_metrics(
    t: np.ndarray,
    y: np.ndarray,
    output_names: Sequence[str],
    meta: dict,
    natural_frequencies_hz: Sequence[float] | None = None,
    forces: np.ndarray | None = None,
) -> dict:
    """The metrics of ARCHITECTURE/issue 3 (JSON-ready), SI unless the key names the unit."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    names = list(output_names)
    if y.shape != (t.shape[0], len(names)):
        raise ValueError(f"y: shape {y.shape}, expected {(t.shape[0], len(names))}")
    out: dict = {}
    if natural_frequencies_hz is not None:
        out["natural_frequencies_hz"] = sorted(float(f) for f in natural_frequencies_hz)
    if "midspan.displacement" in names:
        w = y[:, names.index("midspan.displacement")]
        k = int(np.argmax(np.abs(w)))
        out["peak_midspan_displacement_m"] = float(w[k])
        out["time_of_peak_midspan_displacement_s"] = float(t[k])
    xg = np.asarray(meta.get("grid_x_m", []), dtype=float)
    sf = meta.get("strain_factor_m")
    env = strain_range_envelope(y, names)
    if xg.shape[0] != env.shape[0]:
        raise ValueError("meta.grid_x_m: one position per strain.grid output")
    i_max = int(np.argmax(env))
    mid_x = float(meta.get("midspan_x_m", 0.5 * (xg[0] + xg[-1])))
    i_mid = int(np.argmin(np.abs(xg - mid_x)))
    out["max_curvature_range_over_length_per_m"] = float(env[i_max] / sf) if sf else None
    out["x_of_max_strain_range_m"] = float(xg[i_max])
    out["midspan_curvature_range_per_m"] = float(env[i_mid] / sf) if sf else None
    out["max_strain_range_over_length_ue"] = float(env[i_max] * UE)
    out["midspan_strain_range_ue"] = float(env[i_mid] * UE)
    # extras
    g = grid_indices(names)
    mid = y[:, g[i_mid]]
    out["midspan_strain_max_ue"] = float(mid.max() * UE)
    out["midspan_strain_min_ue"] = float(mid.min() * UE)
    out["x_of_midspan_station_m"] = float(xg[i_mid])
    out["grid_x_m"] = xg.tolist()
    out["strain_range_envelope_ue"] = (env * UE).tolist()
    out["duration_s"] = float(t[-1] - t[0]) if t.shape[0] else 0.0
    out["n_steps"] = int(t.shape[0])
    if forces is not None and np.size(forces):
        out["peak_damper_force_N"] = float(np.max(np.abs(forces)))
    return out
