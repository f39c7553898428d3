"""Fatigue life by the report's eq. (1) (AASHTO LRFR / Manual for Bridge Evaluation, MBE 7.2.5.2).

    Y = R_R A / (365 n ADTT_SL Δf_eff^3)

* ``Y``: total finite fatigue life, years;
* ``R_R``: resistance factor for the evaluation, minimum or mean fatigue life;
* ``A``: detail category constant (AASHTO LRFD Table 6.6.1.2.5-1), stress^3 x cycles;
* ``n``: number of stress-range cycles per truck passage (LRFD Table 6.6.1.2.5-2);
* ``ADTT_SL``: average number of trucks per day in a single lane over the fatigue life;
* ``Δf_eff``: effective stress range, here ``E_steel x strain range`` (x an optional stress-range
  factor ``R_s``, MBE 7.2.2.2; 1 by default: the strain range is computed, not measured).

The report's text (section 1) swaps the definitions of ``n`` and ``ADTT_SL`` (it calls ADTT_SL "the
number of stress range cycles per truck passage" and n "the number of trucks per day"); this
module follows the MBE, where n is cycles per passage and ADTT_SL trucks per day.  The product
``n ADTT_SL`` is the same either way, so only the names are affected.

Units: SI inside (Pa, Pa^3).  The LRFD tabulates A in ksi^3; the conversion is done once, here:
1 ksi = 6.894757 MPa, so 1 ksi^3 = 327.7498 MPa^3 = 3.277498e20 Pa^3.

Defaults (each a flag of ``./rths post``): category E' (A = 3.9e8 ksi^3): the end of a welded
partial-length cover plate on the bottom flange of a rolled steel girder, the classic fatigue
critical detail of the 1960s multi-girder highway bridges the report studies (its post-processing
section names "the end of the cover plates on the bottom of the steel girders" as a location to check);
R_R = 1.0 (minimum life, MBE Table 7.2.5.2-1: 1.0 for every category); n = 1.0 (simple-span
girder longer than 12 m / 40 ft); ADTT_SL = 1000 trucks/day (an illustrative heavy-traffic
value: the report gives none; the life ratio does not depend on it); E = 200 GPa.

The life ratio controlled/uncontrolled is ``(Δf_u / Δf_c)^3``, independent of A, R_R, n and
ADTT_SL.  The MBE's infinite-life check is reported as well: a detail whose maximum stress range
``(Δf)_max = 2 Δf_eff`` (MBE 7.2.4) is below the constant-amplitude fatigue threshold
``(ΔF)_TH`` of its category has infinite life; eq. (1) is then still evaluated (as the report
does) but ``infinite_life`` is true.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

KSI_PA = 6.894757e6  # Pa per ksi
KSI3_PA3 = KSI_PA ** 3  # Pa^3 per ksi^3
MPA3_PA3 = 1e18  # Pa^3 per MPa^3

# AASHTO LRFD Table 6.6.1.2.5-1 (A, ksi^3) and Table 6.6.1.2.5-3 ((ΔF)_TH, ksi)
DETAIL_CONSTANT_KSI3 = {"A": 250e8, "B": 120e8, "B'": 61e8, "C": 44e8, "C'": 44e8, "D": 22e8, "E": 11e8, "E'": 3.9e8}
THRESHOLD_KSI = {"A": 24.0, "B": 16.0, "B'": 12.0, "C": 10.0, "C'": 12.0, "D": 7.0, "E": 4.5, "E'": 2.6}
DEFAULT_CATEGORY = "E'"


@dataclass(frozen=True)
class FatigueParams:
    """Parameters of eq. (1), SI.  ``A_Pa3`` None: the constant of ``category``."""

    category: str = DEFAULT_CATEGORY
    A_Pa3: float | None = None
    R_R: float = 1.0
    n_cycles_per_truck: float = 1.0
    adtt_sl: float = 1000.0
    E_Pa: float = 200e9
    R_s: float = 1.0

    def __post_init__(self):
        if self.category not in DETAIL_CONSTANT_KSI3:
            raise ValueError(f"fatigue.category: must be one of {', '.join(DETAIL_CONSTANT_KSI3)}, got {self.category!r}")
        for name in ("R_R", "n_cycles_per_truck", "adtt_sl", "E_Pa", "R_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and v > 0 and v < float("inf")):
                raise ValueError(f"fatigue.{name}: must be > 0, got {v!r}")
        if self.A_Pa3 is not None and not self.A_Pa3 > 0:
            raise ValueError(f"fatigue.A_Pa3: must be > 0, got {self.A_Pa3!r}")

    @property
    def A(self) -> float:
        """Detail constant, Pa^3 (cycles x stress^3)."""
        return float(self.A_Pa3) if self.A_Pa3 is not None else DETAIL_CONSTANT_KSI3[self.category] * KSI3_PA3

    @property
    def threshold_Pa(self) -> float:
        return THRESHOLD_KSI[self.category] * KSI_PA

    def to_json(self) -> dict:
        d = asdict(self)
        d["A_Pa3"] = self.A
        d["A_MPa3"] = self.A / MPA3_PA3
        d["A_ksi3"] = self.A / KSI3_PA3
        d["threshold_MPa"] = self.threshold_Pa * 1e-6
        d["equation"] = "Y = R_R A / (365 n ADTT_SL dF_eff^3), dF_eff = R_s E strain_range"
        return d


def stress_range(strain_range: float, p: FatigueParams) -> float:
    """Δf_eff (Pa) from a strain range (m/m)."""
    return p.R_s * p.E_Pa * float(strain_range)


def fatigue_life_years(strain_range: float, p: FatigueParams) -> float:
    """Eq. (1): Y in years for a strain range (m/m); inf for a zero range."""
    ds = stress_range(strain_range, p)
    if ds < 0:
        raise ValueError(f"strain_range: must be >= 0, got {strain_range}")
    if ds == 0:
        return float("inf")
    return p.R_R * p.A / (365.0 * p.n_cycles_per_truck * p.adtt_sl * ds ** 3)


def compare(strain_range_uncontrolled: float, strain_range_controlled: float, p: FatigueParams) -> dict:
    """Uncontrolled vs controlled life (years), ratio and stress ranges (JSON-ready)."""
    yu = fatigue_life_years(strain_range_uncontrolled, p)
    yc = fatigue_life_years(strain_range_controlled, p)
    su = stress_range(strain_range_uncontrolled, p)
    sc = stress_range(strain_range_controlled, p)

    def fin(x):
        return x if x != float("inf") else None

    return {
        "uncontrolled_years": fin(yu),
        "controlled_years": fin(yc),
        "life_ratio": fin(yc / yu) if yu not in (0.0, float("inf")) else None,
        "life_extension_years": fin(yc - yu) if yc != float("inf") else None,
        "strain_range_ue": {"uncontrolled": strain_range_uncontrolled * 1e6, "controlled": strain_range_controlled * 1e6},
        "stress_range_MPa": {"uncontrolled": su * 1e-6, "controlled": sc * 1e-6},
        "infinite_life": {"uncontrolled": bool(2.0 * su < p.threshold_Pa), "controlled": bool(2.0 * sc < p.threshold_Pa)},
        "parameters": p.to_json(),
    }
