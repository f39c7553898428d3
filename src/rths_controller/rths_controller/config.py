"""Configuration of the controller (scenario section ``controller``).

All fields are plain data in a frozen dataclass; :meth:`ControllerConfig.from_dict` validates a
mapping (unknown keys and bad values raise ``ValueError`` naming the dotted field, e.g.
``controller.max_current_A: must be > 0, got -1``).

Units.  Currents in A, forces in N, strains in m/m (SI).  The LQR and Kalman weights are
dimensionless numbers on *scaled* signals so that they read naturally; the scales are fixed
constants of the design, written here once:

* strains enter the LQR cost and the Kalman measurement noise in microstrain
  (``STRAIN_SCALE = 1e-6`` m/m per unit);
* damper forces enter the LQR cost in kN (``FORCE_SCALE = 1e3`` N per unit);
* the Kalman process noise is a point force on the girder line in kN (``FORCE_SCALE``).

LQR cost (discrete, per step; see :mod:`rths_controller.lqg`)::

    J = sum_k  strain_weight * z_k' W z_k  +  force_weight * sum_j (f_j,k / FORCE_SCALE)^2

with ``z_k`` the grid strains in microstrain and ``W`` either ``1 1'`` (``output_weighting:
"sum"``, the square of the sum of the strains over the length, divided by the number of grid
points squared so the weight does not depend on the grid density) or ``I / n_grid``
(``output_weighting: "each"``, the mean of the squared strains).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Mapping

from rths_common import fields as F

MODES = ("uncontrolled", "passive-off", "passive-on", "semiactive")
OUTPUT_WEIGHTINGS = ("sum", "each")
SENSOR_NAMES = ("strain.ctrl0", "strain.ctrl1", "strain.ctrl2")

STRAIN_SCALE = 1e-6  # m/m per microstrain
FORCE_SCALE = 1e3  # N per kN


def _fail(where: str, name: str, msg: str) -> ValueError:
    return F.fail(F.join(where, name), msg)


def _as_float(where: str, name: str, value: Any) -> float:
    return F.number(F.join(where, name), value)


def _as_int(where: str, name: str, value: Any) -> int:
    return F.integer(F.join(where, name), value)


@dataclass(frozen=True)
class ControllerConfig:
    """Controller parameters; defaults are the design used for the section 2.3 study.

    Primary (LQG, :mod:`rths_controller.lqg`):
      mode: one of ``uncontrolled``, ``passive-off``, ``passive-on``, ``semiactive``.
      design_modes: number of lowest bridge modes kept in the reduced design model (>= 1).
      output_weighting: ``"sum"`` (square of the sum of the grid strains) or ``"each"``
        (sum of the squared grid strains), both normalised by the grid size.
      strain_weight: LQR weight on the strain term (>= 0; microstrain^2).
      force_weight: LQR weight on each damper force (> 0; kN^2).
      process_noise_kN: standard deviation (per step) of the truck-like process noise, a point
        force in kN spread uniformly over the span (> 0).
      measurement_noise_ue: standard deviation of each strain sensor's noise in microstrain (> 0).
    Secondary (clipped-optimal, :mod:`rths_controller.clipped`):
      max_current_A: over-drive current command (> 0), the report's 7.5 A.
      backdrive_current_A: back-drive command (<= 0 A; 0 A lets the amplifier discharge the coil
        at its reverse-voltage limit, negative values are passed on as a reverse command).
      hold_current_max_A: the largest current a *hold* command may keep (the fitted range of the
        damper model, 2.5 A; 0 < hold_current_max_A <= max_current_A).
      hold_band: relative tolerance |f_meas| within (1 +/- hold_band)|f_des| counted as on
        target (0 <= hold_band < 1).
      hold_band_N: absolute force tolerance in N added to the relative band (>= 0); it also
        keeps the dampers off when the desired force is negligible.
    Passive:
      passive_off_current_A: constant current of ``passive-off`` (report: 0 A).
      passive_on_current_A: constant current of ``passive-on`` (report: 2.5 A).
    """

    mode: str = "semiactive"
    design_modes: int = 3
    output_weighting: str = "sum"
    strain_weight: float = 1.0
    force_weight: float = 1e-4
    process_noise_kN: float = 10.0
    measurement_noise_ue: float = 1.0
    max_current_A: float = 7.5
    backdrive_current_A: float = 0.0
    hold_current_max_A: float = 2.5
    hold_band: float = 0.1
    hold_band_N: float = 50.0
    passive_off_current_A: float = 0.0
    passive_on_current_A: float = 2.5

    def __post_init__(self) -> None:
        self.validate("controller")

    def validate(self, where: str = "controller") -> None:
        """Raise ValueError naming ``where.<field>`` for the first bad value."""
        if self.mode not in MODES:
            raise _fail(where, "mode", f"must be one of {', '.join(MODES)}, got {self.mode!r}")
        if self.output_weighting not in OUTPUT_WEIGHTINGS:
            raise _fail(
                where,
                "output_weighting",
                f"must be one of {', '.join(OUTPUT_WEIGHTINGS)}, got {self.output_weighting!r}",
            )
        if self.design_modes < 1:
            raise _fail(where, "design_modes", f"must be >= 1, got {self.design_modes}")
        if self.strain_weight < 0:
            raise _fail(where, "strain_weight", f"must be >= 0, got {self.strain_weight}")
        for name in ("force_weight", "process_noise_kN", "measurement_noise_ue", "max_current_A"):
            v = getattr(self, name)
            if not v > 0:
                raise _fail(where, name, f"must be > 0, got {v}")
        if self.backdrive_current_A > 0:
            raise _fail(
                where, "backdrive_current_A", f"must be <= 0, got {self.backdrive_current_A}"
            )
        if not 0 < self.hold_current_max_A <= self.max_current_A:
            raise _fail(
                where,
                "hold_current_max_A",
                f"must be in (0, max_current_A={self.max_current_A}], got {self.hold_current_max_A}",
            )
        if not 0 <= self.hold_band < 1:
            raise _fail(where, "hold_band", f"must be in [0, 1), got {self.hold_band}")
        if self.hold_band_N < 0:
            raise _fail(where, "hold_band_N", f"must be >= 0, got {self.hold_band_N}")
        for name in ("passive_off_current_A", "passive_on_current_A"):
            v = getattr(self, name)
            if not 0 <= v <= self.max_current_A:
                raise _fail(where, name, f"must be in [0, max_current_A={self.max_current_A}], got {v}")

    @classmethod
    def from_dict(cls, mapping: Mapping[str, Any] | None, where: str = "controller") -> "ControllerConfig":
        """Build from a mapping (scenario section); missing keys take the defaults."""
        if mapping is None:
            mapping = {}
        if not isinstance(mapping, Mapping):
            raise ValueError(f"{where}: must be a mapping, got {type(mapping).__name__}")
        known = {f.name: f for f in fields(cls)}
        unknown = sorted(set(mapping) - set(known))
        if unknown:
            raise ValueError(
                f"{where}.{unknown[0]}: unknown key (known: {', '.join(sorted(known))})"
            )
        kw: dict[str, Any] = {}
        for name, value in mapping.items():
            default = known[name].default
            if isinstance(default, str):
                if not isinstance(value, str):
                    raise _fail(where, name, f"must be a string, got {value!r}")
                kw[name] = value
            elif isinstance(default, bool):  # pragma: no cover - no bool fields yet
                kw[name] = bool(value)
            elif isinstance(default, int):
                kw[name] = _as_int(where, name, value)
            else:
                kw[name] = _as_float(where, name, value)
        obj = cls.__new__(cls)
        for f in fields(cls):
            object.__setattr__(obj, f.name, kw.get(f.name, f.default))
        obj.validate(where)
        return obj

    def to_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}
