"""Configuration of the bridge substructure (scenario sections ``bridge``, ``truck``, ``dampers``,
``run``).

Frozen dataclasses of plain data; ``from_dict(mapping, where)`` validates a mapping: unknown keys
and bad values raise ``ValueError`` naming the dotted field (``truck.speed: must be > 0, got -3``).
Missing keys take the documented defaults.  All values are SI (m, kg, N, Pa, s, rad/deg where the
name says so).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, Mapping

import numpy as np

from rths_common import fields as F

from rths_bridge.trucks import TRUCKS, Truck, get_truck

# ---------------------------------------------------------------------------- field helpers


# The checks themselves live in rths_common.fields (one error style for every package); these
# adapters keep the (where, name, value) form used throughout this module.


def _fail(where: str, name: str, msg: str) -> ValueError:
    return F.fail(F.join(where, name), msg)


def as_float(where: str, name: str, value: Any) -> float:
    return F.number(F.join(where, name), value)


def as_pos(where: str, name: str, value: Any) -> float:
    return F.positive(F.join(where, name), value)


def as_int(where: str, name: str, value: Any, minimum: int | None = None) -> int:
    return F.integer(F.join(where, name), value, minimum)


def as_bool(where: str, name: str, value: Any) -> bool:
    return F.boolean(F.join(where, name), value)


def as_floats(where: str, name: str, value: Any) -> tuple[float, ...]:
    return F.numbers(F.join(where, name), value)


def check_keys(where: str, mapping: Mapping[str, Any] | None, cls) -> dict:
    return F.known_keys(where, mapping, [f.name for f in fields(cls)])


# ---------------------------------------------------------------------------- bridge (beam)

#: Calibrated default of ``BeamConfig.strain_factor`` (m): bottom-fibre strain per unit curvature.
#: Chosen so that the uncontrolled maximum strain range over the length, for the default beam,
#: section-2 truck at 29 m/s and the default run, is the report's 45 microstrain (section 2.3,
#: Figure 10; errata item 6).  Recomputed by tests/rths_bridge/test_calibration.py and by
#: ``python -m rths_bridge.calibrate``.  It is larger than the depth of the section (~1.1 m):
#: the report's strains evidently carry a girder distribution factor (see docs/bridge.md).
STRAIN_FACTOR_M = 1.4808

#: Default number of sine modes: strains converge to within 1 % (see docs/bridge.md, table
#: printed by ``python -m rths_bridge.convergence``).
DEFAULT_MODES = 40


@dataclass(frozen=True)
class BeamConfig:
    """Scenario section ``bridge``: simply supported Euler-Bernoulli beam (report section 2.1)."""

    length: float = 23.05  # span L, m
    mass_per_length: float = 11.7e3  # m-bar, kg/m
    E: float = 2e11  # Pa (report: 2e8 kPa; 1 kPa = 1e3 Pa)
    I: float = 0.156074  # m^4, composite section  # noqa: E741
    damping_ratio: float = 0.05  # every mode (report: 5 %)
    modes: int = DEFAULT_MODES  # number of sine modes kept
    strain_factor: float = STRAIN_FACTOR_M  # m: strain = strain_factor * curvature
    grid_points: int = 47  # strain grid stations, equally spaced over [0, L] incl. the ends
    ctrl_stations: tuple[float, ...] = (0.25, 0.5, 0.75)  # controller strains, fractions of L
    fe: dict = field(default_factory=dict)  # FE-model options, parsed by rths_bridge.fe

    @classmethod
    def from_dict(cls, mapping: Mapping[str, Any] | None, where: str = "bridge") -> "BeamConfig":
        m = check_keys(where, mapping, cls)
        kw: dict[str, Any] = {}
        for name in ("length", "mass_per_length", "E", "I", "strain_factor"):
            if name in m:
                kw[name] = as_pos(where, name, m[name])
        if "damping_ratio" in m:
            z = as_float(where, "damping_ratio", m["damping_ratio"])
            if not 0 <= z < 1:
                raise _fail(where, "damping_ratio", f"must lie in [0, 1), got {m['damping_ratio']!r}")
            kw["damping_ratio"] = z
        if "modes" in m:
            kw["modes"] = as_int(where, "modes", m["modes"], minimum=1)
        if "grid_points" in m:
            kw["grid_points"] = as_int(where, "grid_points", m["grid_points"], minimum=3)
        if "ctrl_stations" in m:
            st = as_floats(where, "ctrl_stations", m["ctrl_stations"])
            for i, s in enumerate(st):
                if not 0 < s < 1:
                    raise _fail(where, f"ctrl_stations[{i}]", f"must lie in (0, 1) (fraction of L), got {s}")
            kw["ctrl_stations"] = st
        if "fe" in m:
            if not isinstance(m["fe"], Mapping):
                raise _fail(where, "fe", "must be a mapping")
            kw["fe"] = dict(m["fe"])
        return cls(**kw)

    def to_dict(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["ctrl_stations"] = list(self.ctrl_stations)
        return d


# ---------------------------------------------------------------------------- truck


@dataclass(frozen=True)
class TruckConfig:
    """Scenario section ``truck``: a named truck (``rths_bridge.trucks.TRUCKS``) and its speed."""

    name: str = "section2"
    speed: float | None = None  # m/s; None: the truck's default (29 m/s)
    weight: float | None = None  # N; None: the truck's gross weight
    normalize_axles: bool = False  # rescale the axle fractions to sum to 1

    @classmethod
    def from_dict(cls, mapping: Mapping[str, Any] | None, where: str = "truck") -> "TruckConfig":
        m = check_keys(where, mapping, cls)
        kw: dict[str, Any] = {}
        if "name" in m:
            if not isinstance(m["name"], str) or m["name"] not in TRUCKS:
                raise _fail(where, "name", f"unknown truck {m['name']!r}; known: {sorted(TRUCKS)}")
            kw["name"] = m["name"]
        for name in ("speed", "weight"):
            if name in m and m[name] is not None:
                kw[name] = as_pos(where, name, m[name])
        if "normalize_axles" in m:
            kw["normalize_axles"] = as_bool(where, "normalize_axles", m["normalize_axles"])
        return cls(**kw)

    def truck(self) -> Truck:
        """The resolved truck (speed, weight and normalisation applied)."""
        tr = get_truck(self.name, "truck.name")
        if self.normalize_axles:
            tr = tr.normalized()
        changes = {}
        if self.speed is not None:
            changes["speed_mps"] = self.speed
        if self.weight is not None:
            changes["weight_N"] = self.weight
        return tr.replace(**changes) if changes else tr

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


# ---------------------------------------------------------------------------- dampers

STEEL_E = 2e11  # Pa


@dataclass(frozen=True)
class DamperLayout:
    """Scenario section ``dampers``: where the dampers attach and how they are braced.

    Default (report section 2.3): 7 dampers per end (between the 8 girders) attached at 15 % of L
    from each support, 14 in all; ``per_end: 8`` gives the conclusion's 16.  Explicit positions
    (``x``, m from the entry support) override ``per_end``/``position_fraction``.

    Each damper and its brace (the 305 x 305 x 9.5 mm steel tube, in series with the 1.47 m
    damper) lie in the vertical plane of the beam, running down from the attachment point toward
    the nearer support at ``angle_deg`` from the horizontal.  The default 45 degrees is the angle
    the report gives for its RTHS dampers (section 3.2, Figure 15); section 2.3 states no angle.
    The brace length is the remaining length of the diagonal from the attachment point to the
    support line, ``d / cos(angle) - damper_length`` (d: horizontal distance to the nearer support),
    unless ``brace_length`` is given.  Brace axial stiffness ``k_brace = E A / L_tube`` with A of
    the square tube (sharp corners): the interface command subtracts ``f / k_brace``.
    """

    per_end: int = 7
    position_fraction: float = 0.15
    x: tuple[float, ...] | None = None  # explicit positions, m
    angle_deg: tuple[float, ...] | float = 45.0  # from the horizontal; one value or one per damper
    damper_length: float = 1.47  # m (report section 2.3)
    brace: bool = True  # include the brace compliance
    brace_length: tuple[float, ...] | float | None = None  # m; None: from the geometry
    brace_E: float = STEEL_E  # Pa
    tube_width: float = 0.305  # m, square hollow section 305 x 305
    tube_thickness: float = 0.0095  # m, 9.5 mm wall

    @classmethod
    def from_dict(cls, mapping: Mapping[str, Any] | None, where: str = "dampers") -> "DamperLayout":
        m = check_keys(where, mapping, cls)
        kw: dict[str, Any] = {}
        if "per_end" in m:
            kw["per_end"] = as_int(where, "per_end", m["per_end"], minimum=0)
        if "position_fraction" in m:
            p = as_float(where, "position_fraction", m["position_fraction"])
            if not 0 < p < 0.5:
                raise _fail(where, "position_fraction", f"must lie in (0, 0.5), got {p}")
            kw["position_fraction"] = p
        if "x" in m and m["x"] is not None:
            kw["x"] = as_floats(where, "x", m["x"])
        if "angle_deg" in m:
            a = as_floats(where, "angle_deg", m["angle_deg"])
            for i, v in enumerate(a):
                if not 0 < v <= 90:
                    raise _fail(where, f"angle_deg[{i}]", f"must lie in (0, 90] degrees, got {v}")
            kw["angle_deg"] = a[0] if len(a) == 1 and not isinstance(m["angle_deg"], (list, tuple)) else a
        for name in ("damper_length", "brace_E", "tube_width", "tube_thickness"):
            if name in m:
                kw[name] = as_pos(where, name, m[name])
        if "brace" in m:
            kw["brace"] = as_bool(where, "brace", m["brace"])
        if "brace_length" in m and m["brace_length"] is not None:
            bl = as_floats(where, "brace_length", m["brace_length"])
            for i, v in enumerate(bl):
                if v <= 0:
                    raise _fail(where, f"brace_length[{i}]", f"must be > 0, got {v}")
            kw["brace_length"] = bl[0] if not isinstance(m["brace_length"], (list, tuple)) else bl
        out = cls(**kw)
        if 2 * out.tube_thickness >= out.tube_width:
            raise _fail(where, "tube_thickness", "must be less than half of tube_width")
        return out

    # -- geometry (needs the span) --
    def positions(self, span: float) -> np.ndarray:
        if self.x is not None:
            return np.asarray(self.x, dtype=float)
        a = self.position_fraction * span
        return np.array([a] * self.per_end + [span - a] * self.per_end, dtype=float)

    def n_dampers(self, span: float) -> int:
        return int(self.positions(span).shape[0])

    def _per_damper(self, value, n: int, name: str, where: str) -> np.ndarray:
        v = np.atleast_1d(np.asarray(value, dtype=float))
        if v.shape[0] == 1:
            return np.full(n, v[0])
        if v.shape[0] != n:
            raise _fail(where, name, f"need 1 or {n} values (one per damper), got {v.shape[0]}")
        return v

    def angles_rad(self, span: float, where: str = "dampers") -> np.ndarray:
        n = self.n_dampers(span)
        return np.deg2rad(self._per_damper(self.angle_deg, n, "angle_deg", where))

    @property
    def tube_area(self) -> float:
        """Cross-section area of the square hollow tube, m^2 (sharp corners)."""
        b, t = self.tube_width, self.tube_thickness
        return b * b - (b - 2 * t) ** 2

    def brace_lengths(self, span: float, where: str = "dampers") -> np.ndarray:
        x = self.positions(span)
        n = x.shape[0]
        if self.brace_length is not None:
            return self._per_damper(self.brace_length, n, "brace_length", where)
        ang = self.angles_rad(span, where)
        d = np.minimum(x, span - x)
        with np.errstate(divide="ignore"):
            diag = d / np.cos(ang)
        lt = diag - self.damper_length
        for j in range(n):
            if not np.isfinite(lt[j]) or lt[j] <= 0:
                raise _fail(
                    where,
                    "brace_length",
                    f"damper {j}: the diagonal to the support ({diag[j]:.3f} m) leaves no room for a brace "
                    f"beyond the {self.damper_length} m damper; give brace_length",
                )
        return lt

    def k_brace(self, span: float, where: str = "dampers") -> np.ndarray:
        """Axial stiffness E A / L_tube of each damper's brace, N/m (inf when brace is false)."""
        n = self.n_dampers(span)
        if not self.brace:
            return np.full(n, np.inf)
        return self.brace_E * self.tube_area / self.brace_lengths(span, where)

    def validate_for_span(self, span: float, where: str = "dampers") -> None:
        x = self.positions(span)
        for j, xj in enumerate(x):
            if not (np.isfinite(xj) and 0 < xj < span):
                name = f"x[{j}]" if self.x is not None else "position_fraction"
                raise _fail(where, name, f"damper {j} at {xj} m lies outside the span (0, {span}) m")
        self.angles_rad(span, where)
        if self.brace:
            self.brace_lengths(span, where)

    def to_dict(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        for k in ("x", "angle_deg", "brace_length"):
            if isinstance(d[k], tuple):
                d[k] = list(d[k])
        return d


# ---------------------------------------------------------------------------- run

METHODS = ("zoh", "foh", "rectangle")


@dataclass(frozen=True)
class RunConfig:
    """Scenario section ``run``: time step, duration, discretisation of the kernels.

    ``duration`` None means: until the last axle leaves the span plus ``free_vibration`` seconds
    of free vibration (report Figure 7 shows the free vibration after about 1.4 s).
    ``tolerance``: the kernels are truncated after the first lag at which the proven bound on the
    omitted tail (relative to the kernel's l1 norm, worst output/input pair) is below it; never
    longer than the run.
    """

    dt: float = 1.0 / 1024.0  # s
    duration: float | None = None  # s
    free_vibration: float = 1.5  # s after the truck has left, when duration is None
    method: str = "zoh"  # kernel discretisation: zoh | foh | rectangle
    tolerance: float = 1e-3  # kernel truncation tolerance (relative l1 tail bound)

    @classmethod
    def from_dict(cls, mapping: Mapping[str, Any] | None, where: str = "run") -> "RunConfig":
        m = check_keys(where, mapping, cls)
        kw: dict[str, Any] = {}
        if "dt" in m:
            kw["dt"] = as_pos(where, "dt", m["dt"])
        if "duration" in m and m["duration"] is not None:
            kw["duration"] = as_pos(where, "duration", m["duration"])
        if "free_vibration" in m:
            fv = as_float(where, "free_vibration", m["free_vibration"])
            if fv < 0:
                raise _fail(where, "free_vibration", f"must be >= 0, got {fv}")
            kw["free_vibration"] = fv
        if "method" in m:
            if m["method"] not in METHODS:
                raise _fail(where, "method", f"must be one of {METHODS}, got {m['method']!r}")
            kw["method"] = m["method"]
        if "tolerance" in m:
            tol = as_float(where, "tolerance", m["tolerance"])
            if not 0 < tol < 1:
                raise _fail(where, "tolerance", f"must lie in (0, 1), got {tol}")
            kw["tolerance"] = tol
        return cls(**kw)

    def n_steps(self, span: float, truck: Truck) -> int:
        dur = self.duration if self.duration is not None else truck.crossing_time_s(span) + self.free_vibration
        return int(round(dur / self.dt)) + 1

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}
