"""Configuration of the shell FE model of Cromwell Bridge span 1 (report sections 3.2-3.4).

Everything the report states is used as stated; everything it does not state is a named
parameter below with its default and the source or reason for the default (see also
docs/fe-model.md).  SI units throughout (m, N, Pa, kg, s).

Report facts used directly: span 1 length 23.05 m (section 2.1, 3.2), deck width about 15.5 m,
eight W36x194 girders, dampers under G3 3 m from each abutment at 45 degrees, strain gauges
50.8 mm above the top of the bottom flange, pinned south / roller north (section 3.4:
"south side is the pinned end").

Mesh: ``mesh: report`` (>= 263,178 equations, the report's model size), ``mesh: coarse`` (for
tests, about 20k equations) or ``mesh: <number>`` = target element size in metres.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, fields

from rths_common import fields as F

# AISC Steel Construction Manual, 15th ed., Table 1-1, W36x194 (imperial values converted with
# 1 in = 0.0254 m): d = 36.5 in, bf = 12.1 in, tf = 1.26 in, tw = 0.765 in.
IN = 0.0254  # m per inch (exact)
W36X194 = {"d": 36.5 * IN, "bf": 12.1 * IN, "tf": 1.26 * IN, "tw": 0.765 * IN}

# Named mesh densities: (longitudinal element length dx, transverse/vertical element size h).
# 'report' gives about 266.5k equations (>= the report's 263,178 DOF); 'coarse' about 29k.
MESH_PRESETS = {
    "report": (0.13, 0.11),
    "coarse": (0.48, 0.40),
}


def _num(where, name, value, *, lo=None, lo_incl=False, hi=None, hi_incl=True):
    v = F.number(F.join(where, name), value)  # the shared check: a finite number, not a bool
    if lo is not None and (v < lo or (v == lo and not lo_incl)):
        raise ValueError(f"{where}.{name}: must be {'>=' if lo_incl else '>'} {lo}, got {value!r}")
    if hi is not None and (v > hi or (v == hi and not hi_incl)):
        raise ValueError(f"{where}.{name}: must be {'<=' if hi_incl else '<'} {hi}, got {value!r}")
    return v


@dataclass(frozen=True)
class FEConfig:
    """Shell FE model of span 1.  Defaults with their sources; see module docstring."""

    model: str = "fe"
    # mesh density: 'report' | 'coarse' | target element size in m (float)
    mesh: str | float = "report"

    # --- geometry ---------------------------------------------------------------------------
    span_m: float = 23.05  # report 2.1/3.2: span 1 = 23.05 m (bearing to bearing assumed)
    deck_width_m: float = 15.5  # report 3.2: "approximately 15.5 m"
    n_girders: int = 8  # report 3.2: eight W36x194
    # not stated (Figure 13 not reproduced in the text): 6'-6" = 1.981 m is the spacing that fits
    # eight girders with about 0.8 m overhangs in a 15.5 m deck (7 x 1.981 + 2 x 0.82 = 15.5).
    girder_spacing_m: float = 1.981
    # W36x194 (AISC): see W36X194 above
    girder_depth_m: float = W36X194["d"]
    flange_width_m: float = W36X194["bf"]
    flange_thickness_m: float = W36X194["tf"]
    web_thickness_m: float = W36X194["tw"]
    # not stated: 8 in (203 mm) cast-in-place slab, the common Connecticut/AASHTO slab for
    # ~2 m girder spacing; with the steel and parapets it gives ~11.9 t/m, close to the report's
    # 11.7e3 kg/m of section 2.1.
    deck_thickness_m: float = 0.2032
    # not stated; CALIBRATED: haunch (top of steel to slab soffit, i.e. the lever arm of the
    # slab) chosen as 80 mm (3.15 in) so that the first frequency at the report density is the
    # report's 5.14 Hz (mesh study in docs/fe-model.md).  2-4 in haunches are usual in cambered
    # steel-girder bridges of this age; the haunch concrete itself is not modelled.
    haunch_m: float = 0.080
    # not stated: 32 in (0.81 m) high safety-shape parapet; a plate of uniform thickness with
    # the weight of a New Jersey barrier (~0.20 m^2 section -> 0.25 m), as report 3.2 describes.
    parapet_height_m: float = 0.81
    parapet_thickness_m: float = 0.25
    # parapet stiffness as a fraction of the concrete modulus (1: fully structural; parapets with
    # open contraction joints carry their weight but little bending: sensitivity in the docs)
    parapet_modulus_factor: float = 1.0
    # cover plates (Figure 13, dimensions not in the text): 11 in x 1 in plates on the bottom
    # flange over the middle 60 % of the span (typical 1960s partial-length cover plate).
    cover_plate_width_m: float = 11.0 * IN
    cover_plate_thickness_m: float = 1.0 * IN
    cover_plate_length_fraction: float = 0.6
    # diaphragms: full-depth steel plates at both bearings (fe-model-facts: single beams gave a
    # 3.4 Hz sway mode), plate thickness 1/2 in (not stated).  Intermediate diaphragms at the
    # third points (not stated, typical): full-depth plates of 3/8 in, standing for the
    # cross-frames that brace the bottom flanges (with mid-depth beams only, the unbraced bottom
    # flanges gave clusters of local lateral modes from 13 Hz up); with
    # intermediate_diaphragm_thickness_m = 0 they are C15x33 channels (A = 9.96 in^2,
    # Ix = 315 in^4) as beams between the webs at mid-depth.
    end_diaphragm_thickness_m: float = 0.5 * IN
    intermediate_diaphragms_at: tuple = (1.0 / 3.0, 2.0 / 3.0)
    intermediate_diaphragm_thickness_m: float = 0.375 * IN
    # diaphragm plates without mass (their ~0.3 % of the mass would only add local out-of-plane
    # plate modes at 19-20 Hz that the truck and dampers do not excite)
    diaphragm_mass: bool = False
    diaphragm_area_m2: float = 9.96 * IN**2
    diaphragm_inertia_m4: float = 315.0 * IN**4

    # --- materials --------------------------------------------------------------------------
    steel_modulus_pa: float = 200e9  # report 2.1: E = 2e8 kPa
    steel_poisson: float = 0.3
    steel_density_kg_m3: float = 7850.0
    # not stated: design f'c = 4 ksi deck; in-situ strength after 40+ years taken as 5 ksi
    # (34.5 MPa), Ec = 4700 sqrt(f'c) = 27.6 GPa (ACI 318-14 19.2.2.1b), times 1.2 for the
    # dynamic (small-strain) modulus, common practice in bridge model updating -> 33.1 GPa.
    concrete_modulus_pa: float = 33.1e9
    concrete_poisson: float = 0.2
    # not stated: 2400 kg/m^3 reinforced normal-weight concrete
    concrete_density_kg_m3: float = 2400.0
    # not stated: superimposed dead load (wearing surface) as added deck mass per area
    deck_added_mass_kg_m2: float = 0.0

    # --- dynamics and reduction -------------------------------------------------------------
    damping_ratio: float = 0.05  # issue 7 / report: 5 % modal damping (parameter)
    # keep the modes up to this frequency (fe-model-facts: without correction 80 modes <= 50 Hz
    # gave ~6 % strain errors; with the static correction the quasi-static part is exact)
    cutoff_hz: float = 50.0
    max_modes: int = 80  # eigen request (ARPACK needs a count); warns if the cut-off is not reached
    static_correction: bool = True  # residual flexibility (mode-acceleration) correction

    # --- interfaces -------------------------------------------------------------------------
    damper_girder: int = 3  # report 3.2: dampers under G3
    damper_offset_m: float = 3.0  # report 3.2: 3 m from each abutment
    # explicit damper positions (m from the north/entry support, all under damper_girder);
    # None: one at damper_offset_m from each support, damper0 north (roller), damper1 south
    damper_x_m: tuple | None = None
    damper_angle_deg: float = 45.0  # report 3.2
    gauge_height_m: float = 0.0508  # report 3.3: 50.8 mm above the top of the bottom flange
    n_strain_grid: int = 21  # strain.grid{i} stations along G3 for the strain-range envelope

    @property
    def mesh_sizes(self) -> tuple[float, float]:
        if isinstance(self.mesh, str):
            return MESH_PRESETS[self.mesh]
        h = float(self.mesh)
        return (h, h)

    @classmethod
    def from_dict(cls, mapping: dict | None, where: str = "bridge") -> "FEConfig":
        mapping = dict(mapping or {})
        names = {f.name for f in fields(cls)}
        for key in mapping:
            if key not in names:
                raise ValueError(f"{where}.{key}: unknown key (known: {', '.join(sorted(names))})")
        kw = {}
        defaults = cls()
        for f in fields(cls):
            if f.name not in mapping:
                continue
            v = mapping[f.name]
            d = getattr(defaults, f.name)
            if f.name == "model":
                if v != "fe":
                    raise ValueError(f"{where}.model: must be 'fe' for FEConfig, got {v!r}")
            elif f.name == "mesh":
                if isinstance(v, str) and v in MESH_PRESETS:
                    pass
                else:
                    try:
                        v = _num(where, "mesh", v, lo=0.02, lo_incl=True, hi=2.0)
                    except ValueError:
                        raise ValueError(
                            f"{where}.mesh: must be one of {sorted(MESH_PRESETS)} or an element "
                            f"size in m in [0.02, 2], got {v!r}") from None
            elif f.name in ("static_correction", "diaphragm_mass"):
                if not isinstance(v, bool):
                    raise ValueError(f"{where}.{f.name}: must be true or false, got {v!r}")
            elif f.name in ("n_girders", "damper_girder", "max_modes", "n_strain_grid"):
                if isinstance(v, bool) or not isinstance(v, int):
                    raise ValueError(f"{where}.{f.name}: must be an integer, got {v!r}")
                lo = {"n_girders": 2, "damper_girder": 1, "max_modes": 1, "n_strain_grid": 0}[f.name]
                if v < lo:
                    raise ValueError(f"{where}.{f.name}: must be >= {lo}, got {v!r}")
            elif f.name == "damper_x_m":
                if v is not None:
                    try:
                        v = tuple(float(a) for a in v)
                    except TypeError:
                        raise ValueError(f"{where}.damper_x_m: must be a list of positions in m, got {v!r}") from None
            elif f.name == "intermediate_diaphragms_at":
                try:
                    v = tuple(float(a) for a in v)
                except TypeError:
                    raise ValueError(f"{where}.{f.name}: must be a list of span fractions, got {v!r}") from None
                if any(not 0.0 < a < 1.0 for a in v):
                    raise ValueError(f"{where}.{f.name}: fractions must lie in (0, 1), got {v!r}")
            elif f.name in ("damping_ratio",):
                v = _num(where, f.name, v, lo=0.0, lo_incl=True, hi=1.0, hi_incl=False)
            elif f.name in ("cover_plate_length_fraction",):
                v = _num(where, f.name, v, lo=0.0, lo_incl=True, hi=1.0)
            elif f.name in ("deck_added_mass_kg_m2", "cover_plate_thickness_m", "cover_plate_width_m",
                            "intermediate_diaphragm_thickness_m", "end_diaphragm_thickness_m"):
                v = _num(where, f.name, v, lo=0.0, lo_incl=True)
            elif f.name in ("steel_poisson", "concrete_poisson"):
                v = _num(where, f.name, v, lo=0.0, lo_incl=True, hi=0.5, hi_incl=False)
            elif f.name == "damper_angle_deg":
                v = _num(where, f.name, v, lo=0.0, hi=90.0, hi_incl=False)
            else:
                v = _num(where, f.name, v, lo=0.0)
            kw[f.name] = v
        cfg = cls(**kw)
        cfg._check(where)
        return cfg

    def _check(self, where: str) -> None:
        if self.damper_girder > self.n_girders:
            raise ValueError(f"{where}.damper_girder: must be <= n_girders ({self.n_girders}), got {self.damper_girder}")
        if not 0 < self.damper_offset_m < self.span_m / 2:
            raise ValueError(f"{where}.damper_offset_m: must lie in (0, span/2), got {self.damper_offset_m}")
        for j, x in enumerate(self.damper_positions()):
            if not 0 < x < self.span_m:
                raise ValueError(f"{where}.damper_x_m[{j}]: must lie inside the span (0, {self.span_m}), got {x}")
        if (self.n_girders - 1) * self.girder_spacing_m + self.flange_width_m >= self.deck_width_m:
            raise ValueError(f"{where}.girder_spacing_m: girders do not fit in the deck width, got {self.girder_spacing_m}")
        if self.girder_spacing_m <= self.flange_width_m:
            raise ValueError(f"{where}.girder_spacing_m: must exceed the flange width, got {self.girder_spacing_m}")
        if self.gauge_height_m >= self.girder_depth_m - 2 * self.flange_thickness_m:
            raise ValueError(f"{where}.gauge_height_m: must lie inside the web, got {self.gauge_height_m}")

    def damper_positions(self) -> tuple:
        if self.damper_x_m is not None:
            return tuple(self.damper_x_m)
        return (self.damper_offset_m, self.span_m - self.damper_offset_m)

    def to_dict(self) -> dict:
        d = asdict(self)
        if self.damper_x_m is not None:
            d["damper_x_m"] = list(self.damper_x_m)
        d["intermediate_diaphragms_at"] = list(self.intermediate_diaphragms_at)
        return d

    def hash(self) -> str:
        """Stable hash of everything that enters the eigen analysis and the static solves."""
        s = json.dumps(self.to_dict(), sort_keys=True, default=str)
        return hashlib.sha256(s.encode()).hexdigest()[:16]
