"""Named truck definitions and the truck excitation of a bridge model (report sections 2.1, 3.3).

A truck is a set of constant axle loads moving at constant speed (vehicle dynamics and
vehicle-bridge interaction are neglected, as in the report; see errata item 9).  Axle ``i`` sits
``axle_offsets_m[i]`` behind the first axle and carries ``axle_fractions[i] * weight_N``.  At
``t = 0`` the first axle is at the entry support (x = 0); axle ``i`` is at
``x_i(t) = speed * t - axle_offsets_m[i]`` and loads the bridge while ``0 <= x_i <= L``
(report eq. 9).

Decisions (documented in docs/bridge.md, errata item 8):

* ``section2`` -- the known-weight truck of report section 2.1 (Figure 2): 275 kN, fractions
  0.17/0.22/0.21/0.20/0.19 and offsets 0/5.31/6.63/15.70/17.02 m as printed.  The fractions sum
  to 0.99; they are kept *as printed* because the report's eq. (9) applies them literally
  (total axle load 0.99 * 275 kN = 272.25 kN).  ``TruckConfig.normalize_axles = True`` rescales
  them to sum to 1 instead.  The strain factor is calibrated with the literal fractions.  Track
  and tire patches are not given in section 2 (the beam uses point loads): ``None``.
* ``section3`` -- the RTHS test truck of section 3.3 (Figure 16): 310.3 kN, five axles, 14.3 m
  first to last axle, 1.8 m track, 0.25 m x 0.5 m tire patches.  The text gives neither the axle
  spacings nor the axle fractions (Cardini and DeWolf 2009 is not reproduced).  Chosen: the same
  FHWA class-9 (3S2) layout as the section-2 truck -- steer axle, tandem drive, tandem trailer --
  with the 1.32 m tandem spacings of the section-2 truck kept and the two long gaps scaled in
  the section-2 ratio 5.31 : 9.07 to give 14.3 m overall (offsets 0 / 4.306 / 5.626 / 12.980 /
  14.300 m); the section-2 fractions normalised to sum to 1 so that the axles carry the stated
  310.3 kN.  Which tire patch dimension is along the travel direction is also not stated: the
  0.25 m side is taken along the travel direction (``tire_patch_m = (along, across)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

DEFAULT_SPEED_MPS = 29.0  # report: 29 m/s (65 mph), sections 2.1 and 3.3


@dataclass(frozen=True)
class Truck:
    """A truck as constant axle loads at fixed offsets behind the first axle (SI units)."""

    name: str
    weight_N: float  # gross vehicle weight W_t
    axle_fractions: tuple[float, ...]  # lambda_i: share of weight_N on axle i
    axle_offsets_m: tuple[float, ...]  # d_i: distance of axle i behind the first axle (d_0 = 0)
    track_m: float | None = None  # transverse distance between the wheels of an axle
    tire_patch_m: tuple[float, float] | None = None  # (along travel, across travel)
    speed_mps: float = DEFAULT_SPEED_MPS  # default speed
    source: str = ""  # where the numbers come from

    def __post_init__(self) -> None:
        object.__setattr__(self, "axle_fractions", tuple(float(a) for a in self.axle_fractions))
        object.__setattr__(self, "axle_offsets_m", tuple(float(a) for a in self.axle_offsets_m))
        w = f"truck[{self.name}]"
        if not (math.isfinite(self.weight_N) and self.weight_N > 0):
            raise ValueError(f"{w}.weight_N: must be > 0, got {self.weight_N!r}")
        if len(self.axle_fractions) == 0 or len(self.axle_fractions) != len(self.axle_offsets_m):
            raise ValueError(f"{w}.axle_fractions: need one fraction per axle offset")
        if any(not math.isfinite(a) or a <= 0 for a in self.axle_fractions):
            raise ValueError(f"{w}.axle_fractions: must be finite and > 0, got {self.axle_fractions}")
        if any(not math.isfinite(d) or d < 0 for d in self.axle_offsets_m) or self.axle_offsets_m[0] != 0:
            raise ValueError(f"{w}.axle_offsets_m: must start at 0 and be >= 0, got {self.axle_offsets_m}")
        if not (math.isfinite(self.speed_mps) and self.speed_mps > 0):
            raise ValueError(f"{w}.speed_mps: must be > 0, got {self.speed_mps!r}")

    @property
    def n_axles(self) -> int:
        return len(self.axle_fractions)

    @property
    def length_m(self) -> float:
        """First to last axle."""
        return max(self.axle_offsets_m)

    @property
    def axle_loads_N(self) -> np.ndarray:
        return self.weight_N * np.asarray(self.axle_fractions)

    def replace(self, **changes) -> "Truck":
        from dataclasses import replace

        return replace(self, **changes)

    def normalized(self) -> "Truck":
        """The same truck with fractions rescaled to sum to 1."""
        s = sum(self.axle_fractions)
        return self.replace(axle_fractions=tuple(a / s for a in self.axle_fractions))

    def crossing_time_s(self, span_m: float, speed_mps: float | None = None) -> float:
        """Time at which the last axle leaves a span of length ``span_m``."""
        v = self.speed_mps if speed_mps is None else speed_mps
        return (span_m + self.length_m) / v

    def axle_positions(self, t: np.ndarray, speed_mps: float | None = None) -> np.ndarray:
        """(len(t), n_axles) positions x_i(t) = v t - d_i of the axles (m)."""
        v = self.speed_mps if speed_mps is None else speed_mps
        return v * np.asarray(t, dtype=float)[:, None] - np.asarray(self.axle_offsets_m)[None, :]


_S2_SPACING_LONG = (5.31, 9.07)  # section-2 truck: steer-to-drive and drive-to-trailer gaps, m
_TANDEM = 1.32  # section-2 truck: 6.63 - 5.31 and 17.02 - 15.70, m
_S3_LENGTH = 14.3
_scale = (_S3_LENGTH - 2 * _TANDEM) / sum(_S2_SPACING_LONG)
_g1 = _S2_SPACING_LONG[0] * _scale
_g2 = _S2_SPACING_LONG[1] * _scale
_S3_OFFSETS = (0.0, _g1, _g1 + _TANDEM, _g1 + _TANDEM + _g2, _S3_LENGTH)
_S2_FRACTIONS = (0.17, 0.22, 0.21, 0.20, 0.19)

TRUCKS: dict[str, Truck] = {
    "section2": Truck(
        name="section2",
        weight_N=275e3,
        axle_fractions=_S2_FRACTIONS,
        axle_offsets_m=(0.0, 5.31, 6.63, 15.70, 17.02),
        track_m=None,
        tire_patch_m=None,
        source="report section 2.1, Figure 2 (fractions as printed, sum 0.99)",
    ),
    "section3": Truck(
        name="section3",
        weight_N=310.3e3,
        axle_fractions=tuple(a / sum(_S2_FRACTIONS) for a in _S2_FRACTIONS),
        axle_offsets_m=_S3_OFFSETS,
        track_m=1.8,
        tire_patch_m=(0.25, 0.5),
        source=(
            "report section 3.3, Figure 16 (310.3 kN, 14.3 m, 1.8 m track, 0.25 x 0.5 m patches); "
            "axle spacings and fractions chosen: section-2 class-9 layout scaled to 14.3 m"
        ),
    ),
}


def get_truck(name: str, where: str = "truck.name") -> Truck:
    try:
        return TRUCKS[name]
    except KeyError:
        raise ValueError(f"{where}: unknown truck {name!r}; known: {sorted(TRUCKS)}") from None


@dataclass(frozen=True, eq=False)
class TruckExcitation:
    """The truck as seen by one bridge model, sampled at ``t_k = k dt``.

    ``modal_force[k, n]``: the modal force of mode n at time t_k (N per unit modal mass for
    mass-normalised modes), ``residual_output[k, i]``: an optional static residual response of
    output i (same units as the output; the FE model's correction for the modes left out).
    """

    dt: float
    modal_force: np.ndarray  # (n_steps, n_modes)
    residual_output: np.ndarray | None = None  # (n_steps, n_out)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"run.dt: must be > 0, got {self.dt!r}")
        mf = np.asarray(self.modal_force, dtype=float)
        if mf.ndim != 2 or mf.shape[0] == 0:
            raise ValueError("modal_force: need a (n_steps, n_modes) array")
        if not np.all(np.isfinite(mf)):
            raise ValueError("modal_force: contains NaN or infinite values")
        object.__setattr__(self, "modal_force", mf)
        if self.residual_output is not None:
            r = np.asarray(self.residual_output, dtype=float)
            if r.ndim != 2 or r.shape[0] != mf.shape[0]:
                raise ValueError("residual_output: need (n_steps, n_out) with n_steps of modal_force")
            if not np.all(np.isfinite(r)):
                raise ValueError("residual_output: contains NaN or infinite values")
            object.__setattr__(self, "residual_output", r)

    @property
    def n_steps(self) -> int:
        return int(self.modal_force.shape[0])

    @property
    def t(self) -> np.ndarray:
        return np.arange(self.n_steps) * self.dt
