"""Configuration of the simulated physical substructure (scenario section ``plant``).

Plain data in frozen dataclasses.  :meth:`PlantConfig.from_dict` validates a mapping; unknown keys
and bad values raise ``ValueError`` naming the dotted field, e.g.
``plant.coil.resistance_ohm: must be > 0, got -1``.  Every default is documented next to its
field with its source (report section 2.2 / Table 1, or a stated assumption; see docs/damper.md).

Layout of the ``plant`` section (all keys optional)::

    plant:
      amplifier: {supply_voltage_V, tvs_clamp_V, max_duty, input_min_V, input_max_V,
                  gain_A_per_V, current_limit_A, loop_gain_V_per_A, feedforward_resistance_ohm,
                  substeps}
      coil:      {resistance_ohm, inductance_points: [[i_A, L_H], ...]}
      damper:    {model, m0_unit, current_min_A, current_max_A, scheme, substeps}
      actuator:  {model, delay_s, natural_frequency_Hz, damping_ratio, compensation,
                  compensation_delay_s}
      limits:    {stroke_m, velocity_m_per_s, force_N, interlock_scope}

Units are SI with the unit in the field name where it helps (``_V``, ``_A``, ``_ohm``, ``_s``,
``_Hz``, ``_m``, ``_N``).  The report's Table 1 (kN, mm, s) is converted to SI once, in
:mod:`rths_damper.mr_damper`.
"""

from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields
from typing import Any, Mapping

from rths_common import fields as F

DAMPER_MODELS = ("table1",)
M0_UNITS = ("kN*s^2/mm", "kg")
DAMPER_SCHEMES = ("ros2", "backward-euler", "rk4", "forward-euler")
ACTUATOR_MODELS = ("servo", "ideal")
COMPENSATIONS = ("inverse", "velocity", "none")
INTERLOCK_SCOPES = ("all", "damper")


# The checks live in rths_common.fields (one error style for every package); ``where`` is the
# full dotted field name here.
_fail = F.fail
_as_float = F.number
_as_int = F.integer
_as_str = F.choice
_positive = F.positive
_nonneg = F.nonnegative


def _build(cls, mapping: Mapping[str, Any] | None, where: str, converters: dict[str, Any]):
    """Generic from_dict: unknown keys rejected, each value converted by ``converters[name]``."""
    if mapping is None:
        mapping = {}
    if isinstance(mapping, cls):
        return mapping
    if not isinstance(mapping, Mapping):
        raise _fail(where, f"must be a mapping, got {type(mapping).__name__}")
    known = [f.name for f in fields(cls)]
    for key in mapping:
        if key not in known:
            raise _fail(f"{where}.{key}", f"unknown key (known: {', '.join(known)})")
    kw = {name: converters[name](f"{where}.{name}", value) for name, value in mapping.items()}
    obj = cls.__new__(cls)  # skip __post_init__ so that errors name ``where``, not the default
    for f in fields(cls):
        object.__setattr__(obj, f.name, kw[f.name] if f.name in kw else _default(f))
    obj.validate(where)
    return obj


def _default(f):
    return f.default_factory() if f.default_factory is not MISSING else f.default


@dataclass(frozen=True)
class AmplifierConfig:
    """PWM servo-amplifier (AMC 30A8DDE in the report), averaged over its PWM period.

    Law (see docs/damper.md, "Amplifier law"): a current loop with proportional gain and a
    resistive feed-forward, saturating at the voltage limit,
    ``v = clip(R_ff i* + K_p (i* - i), -V_max, V_max)``, ``V_max = min(max_duty * supply, TVS)``.
    The current target ``i*`` is the current command (A) clipped to +-current_limit_A, or the
    input signal (V) clipped to [input_min_V, input_max_V] times gain_A_per_V.

      supply_voltage_V: 80 V DC supply (report 2.2).
      tvs_clamp_V: 75 V, the 1.5KE75A transient suppressor across the coil (report 2.2).
      max_duty: largest PWM duty cycle (assumed 1.0: the H-bridge can apply the full supply).
      input_min_V, input_max_V: accepted input-signal range.  The report drives 0-5 V; the lower
        bound -5 V (assumption: the amplifier's reference input is bipolar) lets a negative
        target back-drive the coil past 0 A as ``DamperCommand`` allows.
      gain_A_per_V: 1.5 A/V maps the 5 V full-scale signal to the 7.5 A over-drive command.
      current_limit_A: 7.5 A, the largest |current target| (the report's over-drive command).
      loop_gain_V_per_A: K_p = 40 V/A (assumed): linear-range closed-loop time constant
        L/(K_p + R) = 0.07-0.11 s for L = 3-5 H, so a plain step command is slower than an
        over-driven one, as the report's over-driven controller presumes.
      feedforward_resistance_ohm: R_ff = 4.8 ohm (= coil R): zero steady-state current error.
      substeps: coil sub-steps per outer step (exponential update with mid-step L, >= 1; one
        is within 4e-5 A of a 256-sub-step solution through over-/back-drive cycles).
    """

    supply_voltage_V: float = 80.0
    tvs_clamp_V: float = 75.0
    max_duty: float = 1.0
    input_min_V: float = -5.0
    input_max_V: float = 5.0
    gain_A_per_V: float = 1.5
    current_limit_A: float = 7.5
    loop_gain_V_per_A: float = 40.0
    feedforward_resistance_ohm: float = 4.8
    substeps: int = 1

    @property
    def voltage_limit_V(self) -> float:
        """Largest |coil voltage|: the PWM bridge output, clamped by the TVS."""
        return min(self.max_duty * self.supply_voltage_V, self.tvs_clamp_V)

    def validate(self, where: str = "plant.amplifier") -> None:
        for name in ("supply_voltage_V", "tvs_clamp_V", "gain_A_per_V", "current_limit_A",
                     "loop_gain_V_per_A"):
            _positive(f"{where}.{name}", getattr(self, name))
        if not 0 < self.max_duty <= 1:
            raise _fail(f"{where}.max_duty", f"must be in (0, 1], got {self.max_duty}")
        _nonneg(f"{where}.feedforward_resistance_ohm", self.feedforward_resistance_ohm)
        if not self.input_min_V < self.input_max_V:
            raise _fail(f"{where}.input_max_V",
                        f"must be > input_min_V={self.input_min_V}, got {self.input_max_V}")
        if self.input_max_V <= 0:
            raise _fail(f"{where}.input_max_V", f"must be > 0, got {self.input_max_V}")
        if self.substeps < 1:
            raise _fail(f"{where}.substeps", f"must be >= 1, got {self.substeps}")

    @classmethod
    def from_dict(cls, mapping, where: str = "plant.amplifier") -> "AmplifierConfig":
        conv = {f.name: (_as_int if f.name == "substeps" else _as_float) for f in fields(cls)}
        return _build(cls, mapping, where, conv)

    def __post_init__(self) -> None:
        self.validate()


def _as_points(where: str, value: Any) -> tuple[tuple[float, float], ...]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise _fail(where, f"must be a list of [current_A, inductance_H] pairs, got {value!r}")
    pts = []
    for n, p in enumerate(value):
        if isinstance(p, (str, bytes)) or not hasattr(p, "__len__") or len(p) != 2:
            raise _fail(f"{where}[{n}]", f"must be a [current_A, inductance_H] pair, got {p!r}")
        pts.append((_as_float(f"{where}[{n}][0]", p[0]), _as_float(f"{where}[{n}][1]", p[1])))
    return tuple(pts)


@dataclass(frozen=True)
class CoilConfig:
    """MR damper coil: ``L(|i|) di/dt = v - R i``.

      resistance_ohm: 4.8 ohm (report 2.2).
      inductance_points: (|i| in A, L in H) pairs, 5 H at 1 A and 3 H at 2 A (report 2.2).
        L(|i|) is the piecewise-linear interpolation through the points, held constant beyond the
        first and last point (so it stays within [min L, max L] of the points: positive and
        bounded; the report gives no data outside 1-2 A).
    """

    resistance_ohm: float = 4.8
    inductance_points: tuple = ((1.0, 5.0), (2.0, 3.0))

    def validate(self, where: str = "plant.coil") -> None:
        _positive(f"{where}.resistance_ohm", self.resistance_ohm)
        pts = self.inductance_points
        if len(pts) < 1:
            raise _fail(f"{where}.inductance_points", "must hold at least one pair")
        for n, (i, L) in enumerate(pts):
            _nonneg(f"{where}.inductance_points[{n}][0]", i)
            _positive(f"{where}.inductance_points[{n}][1]", L)
            if n and not i > pts[n - 1][0]:
                raise _fail(f"{where}.inductance_points[{n}][0]",
                            f"currents must increase, got {i} after {pts[n - 1][0]}")

    @classmethod
    def from_dict(cls, mapping, where: str = "plant.coil") -> "CoilConfig":
        return _build(cls, mapping, where,
                      {"resistance_ohm": _as_float, "inductance_points": _as_points})

    def __post_init__(self) -> None:
        object.__setattr__(self, "inductance_points",
                           tuple((float(i), float(L)) for i, L in self.inductance_points))
        self.validate()


@dataclass(frozen=True)
class DamperConfig:
    """Hyperbolic-tangent MR damper model, eq. (10) with Table 1.

      model: ``table1`` (the report's Table 1 polynomials).
      m0_unit: unit of Table 1's m0 column.  ``kN*s^2/mm`` (default, errata 1: the only reading
        that makes eq. (10) dimensionally consistent); ``kg`` (the literal table, for comparison
        only: internal mode near 17.7 kHz, needs very many sub-steps).
      current_min_A, current_max_A: fitted current range, 0-2.5 A (errata 3); the polynomials see
        the coil's actual |current| clipped to it.
      scheme: integrator of eq. (10) inside each outer step: ``ros2`` (default; 2-stage
        L-stable Rosenbrock ROS2, linearly implicit, second order), ``backward-euler`` (Newton,
        first order), and the explicit ``rk4`` / ``forward-euler`` kept only to show
        errata 4.
      substeps: integration sub-steps per outer step (>= 1).
    """

    model: str = "table1"
    m0_unit: str = "kN*s^2/mm"
    current_min_A: float = 0.0
    current_max_A: float = 2.5
    scheme: str = "ros2"
    substeps: int = 2

    def validate(self, where: str = "plant.damper") -> None:
        _as_str(f"{where}.model", self.model, DAMPER_MODELS)
        _as_str(f"{where}.m0_unit", self.m0_unit, M0_UNITS)
        _as_str(f"{where}.scheme", self.scheme, DAMPER_SCHEMES)
        _nonneg(f"{where}.current_min_A", self.current_min_A)
        if not self.current_max_A > self.current_min_A:
            raise _fail(f"{where}.current_max_A",
                        f"must be > current_min_A={self.current_min_A}, got {self.current_max_A}")
        if self.substeps < 1:
            raise _fail(f"{where}.substeps", f"must be >= 1, got {self.substeps}")

    @classmethod
    def from_dict(cls, mapping, where: str = "plant.damper") -> "DamperConfig":
        conv = {
            "model": lambda w, v: _as_str(w, v, DAMPER_MODELS),
            "m0_unit": lambda w, v: _as_str(w, v, M0_UNITS),
            "scheme": lambda w, v: _as_str(w, v, DAMPER_SCHEMES),
            "current_min_A": _as_float,
            "current_max_A": _as_float,
            "substeps": _as_int,
        }
        return _build(cls, mapping, where, conv)

    def __post_init__(self) -> None:
        self.validate()


@dataclass(frozen=True)
class ActuatorConfig:
    """Displacement-controlled servo-hydraulic actuator (assumed typical large-scale values).

    ``servo``: x_m(s)/x_c(s) = exp(-s delay) wn^2 / (s^2 + 2 zeta wn s + wn^2), the command
    first-order-held between steps; low-frequency lag ~ delay + 2 zeta/wn (10.6 ms by default).
    ``ideal``: the measured motion is the command (cubic Hermite between steps).

      delay_s: pure transport delay (servo-valve, controller, 5 ms assumed).
      natural_frequency_Hz: 40 Hz, damping_ratio: 0.7 (closed displacement loop, assumed; with
        20 Hz the compensated RTHS loop of the default beam goes unstable with stiff dampers:
        docs/damper.md section 5).
      compensation: ``inverse`` (default; inverse compensation of Chen and Ricles 2009,
        x_c[k] = a x_d[k] - (a - 1) x_d[k-1] with a = 1 + compensation_delay_s/dt), ``velocity``
        (first-order polynomial extrapolation x_d + tau v_d with the velocity command), ``none``.
      compensation_delay_s: the delay tau the compensator removes; negative (default -1) means
        "use the model's low-frequency lag, delay_s + 2 zeta / wn".
    """

    model: str = "servo"
    delay_s: float = 0.005
    natural_frequency_Hz: float = 40.0
    damping_ratio: float = 0.7
    compensation: str = "inverse"
    compensation_delay_s: float = -1.0

    @property
    def lag_s(self) -> float:
        """Low-frequency lag of the servo model: delay + 2 zeta / wn (0 for ``ideal``)."""
        if self.model == "ideal":
            return 0.0
        return self.delay_s + 2.0 * self.damping_ratio / (2.0 * math.pi * self.natural_frequency_Hz)

    @property
    def tau_s(self) -> float:
        """Delay the compensator removes (0 when compensation is ``none``)."""
        if self.compensation == "none":
            return 0.0
        return self.lag_s if self.compensation_delay_s < 0 else self.compensation_delay_s

    def validate(self, where: str = "plant.actuator") -> None:
        _as_str(f"{where}.model", self.model, ACTUATOR_MODELS)
        _as_str(f"{where}.compensation", self.compensation, COMPENSATIONS)
        _nonneg(f"{where}.delay_s", self.delay_s)
        if self.delay_s > 1.0:
            raise _fail(f"{where}.delay_s", f"must be <= 1 s, got {self.delay_s}")
        _positive(f"{where}.natural_frequency_Hz", self.natural_frequency_Hz)
        _positive(f"{where}.damping_ratio", self.damping_ratio)
        if self.compensation_delay_s > 1.0:
            raise _fail(f"{where}.compensation_delay_s",
                        f"must be <= 1 s (negative = auto), got {self.compensation_delay_s}")

    @classmethod
    def from_dict(cls, mapping, where: str = "plant.actuator") -> "ActuatorConfig":
        conv = {
            "model": lambda w, v: _as_str(w, v, ACTUATOR_MODELS),
            "compensation": lambda w, v: _as_str(w, v, COMPENSATIONS),
            "delay_s": _as_float,
            "natural_frequency_Hz": _as_float,
            "damping_ratio": _as_float,
            "compensation_delay_s": _as_float,
        }
        return _build(cls, mapping, where, conv)

    def __post_init__(self) -> None:
        self.validate()


@dataclass(frozen=True)
class LimitsConfig:
    """Interlock limits; a command or measurement beyond one trips the interlock (hold, 0 A).

      stroke_m: 0.292 m, half the 584 mm stroke (report 2.2), on |displacement command|.
      velocity_m_per_s: 0.5 m/s (assumed typical), on |velocity command| and on the command's
        step-to-step rate |x_d[k] - x_d[k-1]| / dt.
      force_N: 200 kN (report: damper capacity), on |measured force|.
      interlock_scope: ``all`` (default: one trip stops every damper, as a test rig's interlock
        does) or ``damper`` (only the tripped damper goes to its safe state).
    """

    stroke_m: float = 0.292
    velocity_m_per_s: float = 0.5
    force_N: float = 200e3
    interlock_scope: str = "all"

    def validate(self, where: str = "plant.limits") -> None:
        for name in ("stroke_m", "velocity_m_per_s", "force_N"):
            _positive(f"{where}.{name}", getattr(self, name))
        _as_str(f"{where}.interlock_scope", self.interlock_scope, INTERLOCK_SCOPES)

    @classmethod
    def from_dict(cls, mapping, where: str = "plant.limits") -> "LimitsConfig":
        conv = {
            "stroke_m": _as_float,
            "velocity_m_per_s": _as_float,
            "force_N": _as_float,
            "interlock_scope": lambda w, v: _as_str(w, v, INTERLOCK_SCOPES),
        }
        return _build(cls, mapping, where, conv)

    def __post_init__(self) -> None:
        self.validate()


@dataclass(frozen=True)
class PlantConfig:
    """The whole simulated substructure: amplifier, coil, damper model, actuator and limits."""

    amplifier: AmplifierConfig = field(default_factory=AmplifierConfig)
    coil: CoilConfig = field(default_factory=CoilConfig)
    damper: DamperConfig = field(default_factory=DamperConfig)
    actuator: ActuatorConfig = field(default_factory=ActuatorConfig)
    limits: LimitsConfig = field(default_factory=LimitsConfig)

    _SECTIONS = {
        "amplifier": AmplifierConfig,
        "coil": CoilConfig,
        "damper": DamperConfig,
        "actuator": ActuatorConfig,
        "limits": LimitsConfig,
    }

    @classmethod
    def from_dict(cls, mapping: Mapping[str, Any] | None, where: str = "plant") -> "PlantConfig":
        """Build from the scenario's ``plant`` mapping; missing keys take the defaults."""
        if mapping is None:
            mapping = {}
        if isinstance(mapping, PlantConfig):
            return mapping
        if not isinstance(mapping, Mapping):
            raise _fail(where, f"must be a mapping, got {type(mapping).__name__}")
        for key in mapping:
            if key not in cls._SECTIONS:
                raise _fail(f"{where}.{key}",
                            f"unknown key (known: {', '.join(cls._SECTIONS)})")
        kw = {name: sub.from_dict(mapping.get(name), f"{where}.{name}")
              for name, sub in cls._SECTIONS.items()}
        return cls(**kw)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for name in self._SECTIONS:
            sub = getattr(self, name)
            d = {f.name: getattr(sub, f.name) for f in fields(sub)}
            if name == "coil":
                d["inductance_points"] = [list(p) for p in d["inductance_points"]]
            out[name] = d
        return out

    def replace(self, **sections: Mapping[str, Any]) -> "PlantConfig":
        """A copy with some fields of some sections replaced, e.g. ``replace(damper={"substeps": 16})``."""
        d = self.to_dict()
        for name, upd in sections.items():
            if name not in d:
                raise _fail(f"plant.{name}", "unknown key")
            d[name].update(upd)
        return PlantConfig.from_dict(d)
