"""Modal reduction of the shell model with a static (residual flexibility) correction.

Every output of the model is a linear functional of the nodal displacements, ``y_o = g_o^T u``
(an elongation is a projection of one node's displacement, a strain a difference of two web
displacements over the gauge length).  With ``n`` mass-normalised modes ``phi_n`` kept
(``K phi_n = omega_n^2 M phi_n``, ``phi_n^T M phi_n = 1``) the mode-acceleration method gives

    y_o = sum_n (g_o^T phi_n) q_n + [ g_o^T K^-1 F - sum_n (g_o^T phi_n)(phi_n^T F) / omega_n^2 ]

the bracket being the static response of the modes left out (exact in the quasi-static limit).
``g_o^T K^-1 F = r_o^T F`` with ``r_o = K^-1 g_o`` (K symmetric): ONE static solve per output
(the "adjoint" load ``g_o``) serves every load pattern F -- every truck position and every damper
-- instead of one solve per load pattern.  ``r_o`` is kept at the deck nodes (vertical component:
the truck loads are vertical) and at the damper attachment nodes.

This module needs an OpenSees domain built by :mod:`rths_bridge.fe.model`; the resulting
:class:`FEBasis` is plain numpy and is what :mod:`rths_bridge.fe.api` caches on disk.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .config import FEConfig
from .model import UX, UZ, FEMesh, build_domain, build_mesh, setup_static


# ---------------------------------------------------------------------------- outputs


@dataclass(frozen=True)
class DamperGeometry:
    x: float  # m from the north (entry) support
    node: int  # attachment node: bottom-flange/web node of the damper girder
    axis: tuple  # unit vector from the ground (pier/abutment) end to the bridge end, (x, y, z)
    angle_rad: float
    end: str  # 'north' | 'south'


def damper_geometry(mesh: FEMesh) -> list[DamperGeometry]:
    cfg = mesh.cfg
    L = cfg.span_m
    th = math.radians(cfg.damper_angle_deg)
    out = []
    for x in cfg.damper_positions():
        i = mesh.station(x)
        node = int(mesh.bottom_centre[cfg.damper_girder][i])
        # the brace runs down toward the nearer support: ground end at (x -+ c, z - c)
        sx = 1.0 if x < L / 2 else -1.0  # bridge end minus ground end, x component sign
        out.append(DamperGeometry(x=float(x), node=node, axis=(sx * math.cos(th), 0.0, math.sin(th)),
                                  angle_rad=th, end="north" if x < L / 2 else "south"))
    return out


def _strain_terms(mesh: FEMesh, girder: int, x: float, row: int | None = None):
    """Web strain at the gauge row: (u_x(i+1) - u_x(i-1)) / (x_{i+1} - x_{i-1}), tension +."""
    i = int(np.argmin(np.abs(mesh.xs - x)))
    i = min(max(i, 1), mesh.xs.size - 2)
    row = mesh.gauge_row if row is None else row
    web = mesh.web_nodes[girder]
    gl = mesh.xs[i + 1] - mesh.xs[i - 1]
    return ((int(web[i + 1, row]), UX, 1.0 / gl), (int(web[i - 1, row]), UX, -1.0 / gl)), float(mesh.xs[i])


@dataclass
class OutputSpec:
    names: list = field(default_factory=list)
    units: list = field(default_factory=list)
    keys: list = field(default_factory=list)  # functional key of each output
    rate: list = field(default_factory=list)  # True: time derivative of the functional
    functionals: dict = field(default_factory=dict)  # key -> tuple of (node, dof, coef)
    meta: dict = field(default_factory=dict)

    def add(self, name, unit, key, terms=None, rate=False):
        if terms is not None:
            self.functionals.setdefault(key, tuple(terms))
        self.names.append(name)
        self.units.append(unit)
        self.keys.append(key)
        self.rate.append(rate)


def output_spec(mesh: FEMesh) -> OutputSpec:
    """The model's outputs, named as in docs/ARCHITECTURE.md."""
    cfg = mesh.cfg
    L = cfg.span_m
    spec = OutputSpec()
    dg = damper_geometry(mesh)
    for j, d in enumerate(dg):
        ax = d.axis
        spec.add(f"damper{j}.elongation", "m", f"d{j}.el", ((d.node, UX, ax[0]), (d.node, UZ, ax[2])))
        spec.add(f"damper{j}.elongation_rate", "m/s", f"d{j}.el", rate=True)
        spec.add(f"damper{j}.dx", "m", f"d{j}.dx", ((d.node, UX, 1.0),))
        spec.add(f"damper{j}.dy", "m", f"d{j}.dy", ((d.node, UZ, 1.0),))
    gd = cfg.damper_girder
    ctrl_x = []
    for i, f in enumerate((0.25, 0.5, 0.75)):
        terms, x = _strain_terms(mesh, gd, f * L)
        spec.add(f"strain.ctrl{i}", "strain", f"s.G{gd}.{x:.4f}", terms)
        ctrl_x.append(x)
    i_mid = mesh.station(L / 2)
    spec.add("midspan.displacement", "m", "mid.w", ((int(mesh.bottom_centre[gd][i_mid]), UZ, -1.0),))
    # report section 3.3/3.4 gauges: G3 and G4, midspan and at the dampers
    for g in sorted({gd, gd + 1} if gd + 1 <= cfg.n_girders else {gd}):
        for label, x in [("mid", L / 2)] + [(d.end, d.x) for d in dg]:
            terms, xx = _strain_terms(mesh, g, x)
            spec.add(f"strain.G{g}.{label}", "strain", f"s.G{g}.{xx:.4f}", terms)
    grid_x = []
    n = cfg.n_strain_grid
    for i in range(n):
        terms, x = _strain_terms(mesh, gd, L * (i + 1) / (n + 1))
        spec.add(f"strain.grid{i}", "strain", f"s.G{gd}.{x:.4f}", terms)
        grid_x.append(x)
    spec.meta = {"grid_x_m": grid_x, "ctrl_x_m": ctrl_x, "midspan_x_m": float(mesh.xs[i_mid]),
                 "damper_x_m": [d.x for d in dg], "damper_angle_rad": [d.angle_rad for d in dg],
                 "damper_end": [d.end for d in dg], "damper_axis": [list(d.axis) for d in dg]}
    return spec


# ---------------------------------------------------------------------------- OpenSees driver


class OpenSeesFE:
    """The OpenSees domain of one mesh: eigen analysis and static solves (Mumps, factor once)."""

    def __init__(self, mesh: FEMesh, progress=print):
        self.mesh = mesh
        self.progress = progress or (lambda *a, **k: None)
        t0 = time.perf_counter()
        self.ops = build_domain(mesh)
        setup_static(self.ops, factor_once=True)
        self.t_build = time.perf_counter() - t0
        self._pattern = 100
        self.n_static = 0
        self.mode = "static"  # 'transient' after rths_bridge.fe.transient.newmark

    def read_tag(self, tag: int) -> int:
        """Slaved deck nodes are read through their master (same uz: the link is vertical)."""
        return self.mesh.master_of.get(tag, tag)

    def eigen(self, n: int) -> np.ndarray:
        lam = np.asarray(self.ops.eigen(int(n)), dtype=float)
        if lam.size != n or np.any(~np.isfinite(lam)) or np.any(lam <= 0):
            raise RuntimeError(f"OpenSees eigen returned {lam.size} of {n} modes or bad values")
        return lam

    def equations(self) -> int:
        try:
            return int(self.ops.systemSize())
        except Exception:  # older builds
            return self.mesh.free_dof_estimate()

    def eig_values(self, n_modes: int, terms) -> np.ndarray:
        """sum coef * phi_n[node, dof] for n < n_modes."""
        out = np.zeros(n_modes)
        ops = self.ops
        for node, dof, c in terms:
            node = self.read_tag(node)
            for n in range(n_modes):
                out[n] += c * ops.nodeEigenvector(node, n + 1, dof + 1)
        return out

    def eig_uz(self, n_modes: int, tags: np.ndarray) -> np.ndarray:
        ops = self.ops
        read = [self.read_tag(int(t)) for t in tags]
        out = np.empty((len(read), n_modes))
        for n in range(n_modes):
            out[:, n] = [ops.nodeEigenvector(t, n + 1, UZ + 1) for t in read]
        return out

    def static(self, loads) -> None:
        """Solve K u = F for nodal loads [(node, dof, value)]; loads on slaved deck nodes go to
        the master (vertical force on a vertical rigid link: the same force, no moment)."""
        ops = self.ops
        if self.mode != "static":
            ops.reset()
            setup_static(ops, factor_once=True)
            self.mode = "static"
        self._pattern += 1
        p = self._pattern
        F = {}
        for node, dof, v in loads:
            node = self.read_tag(int(node))
            F.setdefault(node, np.zeros(6))[dof] += v
        ops.timeSeries("Constant", p)
        ops.pattern("Plain", p, p)
        for node, vec in F.items():
            ops.load(int(node), *[float(a) for a in vec])
        ok = ops.analyze(1)
        if ok != 0:
            raise RuntimeError(f"OpenSees static analysis failed ({ok})")
        self.n_static += 1
        ops.remove("loadPattern", p)
        ops.remove("timeSeries", p)

    def disp_values(self, terms) -> float:
        return float(sum(c * self.ops.nodeDisp(self.read_tag(node), dof + 1) for node, dof, c in terms))

    def disp_uz(self, tags) -> np.ndarray:
        ops = self.ops
        return np.array([ops.nodeDisp(self.read_tag(int(t)), UZ + 1) for t in tags])


# ---------------------------------------------------------------------------- basis


@dataclass
class FEBasis:
    """Everything the reduced model needs, plain numpy (cached by :mod:`rths_bridge.fe.api`)."""

    omega: np.ndarray  # (n_modes,) rad/s
    keys: list  # functional keys
    phi_func: np.ndarray  # (n_func, n_modes) g^T phi_n
    phi_in: np.ndarray  # (n_modes, n_in) phi_n^T b_j (b_j: nodal force per N of tension)
    phi_deck: np.ndarray  # (n_deck, n_modes) phi_n uz at the deck grid nodes (row-major ix, iy)
    r_func_in: np.ndarray | None  # (n_func, n_in) g^T K^-1 b_j (full static)
    r_deck: np.ndarray | None  # (n_deck, n_func) uz of K^-1 g at the deck grid nodes
    deck_x: np.ndarray
    deck_y: np.ndarray
    info: dict

    def to_arrays(self) -> dict:
        d = {k: getattr(self, k) for k in ("omega", "phi_func", "phi_in", "phi_deck", "deck_x", "deck_y")}
        if self.r_deck is not None:
            d["r_func_in"] = self.r_func_in
            d["r_deck"] = self.r_deck
        return d


def damper_loads(mesh: FEMesh):
    """Nodal load of a unit damper tension on the bridge: minus the axis (pull toward ground)."""
    out = []
    for d in damper_geometry(mesh):
        out.append(((d.node, UX, -d.axis[0]), (d.node, UZ, -d.axis[2])))
    return out


def compute_basis(cfg: FEConfig, progress=print, extra_static=None, keep_solver=False):
    """Build the model, run the eigen analysis and the adjoint static solves.

    ``extra_static``: optional list of load lists [(node, dof, value)] solved directly (for
    validation); their functional values come back in ``info['extra_static']``.
    Returns the :class:`FEBasis` (and the :class:`OpenSeesFE` when ``keep_solver``).
    """
    say = progress or (lambda *a, **k: None)
    t_all = time.perf_counter()
    mesh = build_mesh(cfg)
    spec = output_spec(mesh)
    say(f"fe: mesh {cfg.mesh!r}: {mesh.n_nodes} nodes, {len(mesh.shells)} shells, "
        f"{len(mesh.links)} deck-flange ties, ~{mesh.free_dof_estimate()} equations")
    fe = OpenSeesFE(mesh, progress=say)
    eqs = mesh.free_dof_estimate()
    say(f"fe: eigen analysis, {cfg.max_modes} modes (OpenSees ARPACK, Mumps) ...")
    t0 = time.perf_counter()
    lam = fe.eigen(cfg.max_modes)
    t_eig = time.perf_counter() - t0
    f_hz = np.sqrt(lam) / (2 * np.pi)
    keep = int(np.sum(f_hz <= cfg.cutoff_hz))
    if keep == 0:
        raise ValueError(f"bridge.fe.cutoff_hz: no mode below {cfg.cutoff_hz} Hz (f1 = {f_hz[0]:.3f} Hz)")
    warn = None
    if keep == cfg.max_modes:
        warn = (f"all {keep} modes requested lie below the cut-off {cfg.cutoff_hz} Hz (highest "
                f"{f_hz[-1]:.2f} Hz): raise bridge.fe.max_modes to reach the cut-off")
        say("fe: warning: " + warn)
    say(f"fe: eigen {t_eig:.1f} s; f1 = {f_hz[0]:.3f} Hz; keeping {keep} modes <= {cfg.cutoff_hz} Hz")
    omega = np.sqrt(lam[:keep])
    keys = list(spec.functionals)
    t0 = time.perf_counter()
    phi_func = np.array([fe.eig_values(keep, spec.functionals[k]) for k in keys])
    dl = damper_loads(mesh)
    phi_in = np.array([fe.eig_values(keep, terms) for terms in dl]).T.reshape(keep, len(dl))
    deck_tags = mesh.deck_nodes.ravel()
    phi_deck = fe.eig_uz(keep, deck_tags)
    t_vec = time.perf_counter() - t0
    say(f"fe: mode shapes read at {deck_tags.size} deck nodes and {len(keys)} outputs in {t_vec:.1f} s")

    r_func_in = r_deck = None
    t_static = 0.0
    extra = []
    if cfg.static_correction or extra_static:
        t0 = time.perf_counter()
        if cfg.static_correction:
            r_deck = np.zeros((deck_tags.size, len(keys)))
            r_func_in = np.zeros((len(keys), len(dl)))
            for c, k in enumerate(keys):
                fe.static(spec.functionals[k])  # adjoint load g_o
                r_deck[:, c] = fe.disp_uz(deck_tags)
                for j, terms in enumerate(dl):
                    r_func_in[c, j] = fe.disp_values(terms)
                if (c + 1) % 10 == 0 or c + 1 == len(keys):
                    say(f"fe: static residual solves {c + 1}/{len(keys)}")
        for loads in extra_static or []:
            fe.static(loads)
            extra.append([fe.disp_values(spec.functionals[k]) for k in keys])
        t_static = time.perf_counter() - t0
        say(f"fe: {fe.n_static} static solves in {t_static:.1f} s")
    info = {
        "equations": int(eqs),
        "nodes": int(mesh.n_nodes),
        "shell_elements": len(mesh.shells),
        "beam_elements": len(mesh.beams),
        "rigid_links": len(mesh.links),
        "mesh_sizes_m": list(cfg.mesh_sizes),
        "eigen_requested": int(cfg.max_modes),
        "eigen_frequencies_hz": f_hz.tolist(),
        "modes_kept": keep,
        "cutoff_hz": cfg.cutoff_hz,
        "warning": warn,
        "time_build_s": fe.t_build,
        "time_eigen_s": t_eig,
        "time_vectors_s": t_vec,
        "time_static_s": t_static,
        "n_static_solves": fe.n_static,
        "time_total_s": time.perf_counter() - t_all,
        "extra_static": extra,
    }
    basis = FEBasis(omega=omega, keys=keys, phi_func=phi_func, phi_in=phi_in, phi_deck=phi_deck,
                    r_func_in=r_func_in, r_deck=r_deck, deck_x=mesh.xs.copy(), deck_y=mesh.deck_y.copy(),
                    info=info)
    if keep_solver:
        return basis, fe
    return basis


# ---------------------------------------------------------------------------- reduced model


def modal_model(basis: FEBasis, spec: OutputSpec, cfg: FEConfig, zeta=None, meta=None):
    """The :class:`~rths_bridge.modal.ModalModel` of the basis (with the static correction when
    the basis has it and ``cfg.static_correction``)."""
    from rths_bridge.modal import ModalModel

    nm = basis.omega.size
    col = {k: i for i, k in enumerate(basis.keys)}
    rows = np.array([basis.phi_func[col[k]] for k in spec.keys])  # (n_out, nm)
    rate = np.array(spec.rate, dtype=bool)
    oq = np.where(rate[:, None], 0.0, rows)
    ov = np.where(rate[:, None], rows, 0.0)
    residual = None
    if cfg.static_correction and basis.r_func_in is not None:
        full = np.array([basis.r_func_in[col[k]] for k in spec.keys])  # (n_out, n_in)
        modal = rows @ (basis.phi_in / basis.omega[:, None] ** 2)
        residual = full - modal
        residual[rate] = 0.0  # rate outputs: the residual's rate needs df/dt; dropped (docs)
    if zeta is None:
        zeta = np.full(nm, cfg.damping_ratio)
    n_in = basis.phi_in.shape[1]
    return ModalModel(
        omega=basis.omega,
        zeta=np.asarray(zeta, dtype=float),
        input_names=tuple(f"damper{j}" for j in range(n_in)),
        input_shapes=basis.phi_in,
        output_names=tuple(spec.names),
        output_units=tuple(spec.units),
        output_q=oq,
        output_qdot=ov,
        residual=residual,
        meta=dict(meta or {}),
    )


def deck_load_matrix(basis: FEBasis, x_pts: np.ndarray, y_pts: np.ndarray, w_pts: np.ndarray):
    """Sparse (n_rows, n_deck) matrix of downward nodal forces: row r carries point loads
    ``w_pts[r, p]`` (N, downward) at (x_pts[r, p], y_pts[r, p]) distributed bilinearly to the four
    nodes of the deck element that contains each point (consistent loads of the bilinear
    element); points off the deck (x outside [0, L]) carry nothing."""
    import scipy.sparse as sp

    xs, ys = basis.deck_x, basis.deck_y
    ny = ys.size
    n_rows, n_p = x_pts.shape
    x = x_pts.ravel()
    y = y_pts.ravel()
    w = w_pts.ravel()
    r = np.repeat(np.arange(n_rows), n_p)
    on = (x >= xs[0]) & (x <= xs[-1]) & (y >= ys[0]) & (y <= ys[-1]) & (w != 0)
    x, y, w, r = x[on], y[on], w[on], r[on]
    i = np.clip(np.searchsorted(xs, x, side="right") - 1, 0, xs.size - 2)
    k = np.clip(np.searchsorted(ys, y, side="right") - 1, 0, ny - 2)
    a = (x - xs[i]) / (xs[i + 1] - xs[i])
    b = (y - ys[k]) / (ys[k + 1] - ys[k])
    rows, cols, vals = [], [], []
    for di, dk, f in ((0, 0, (1 - a) * (1 - b)), (1, 0, a * (1 - b)), (1, 1, a * b), (0, 1, (1 - a) * b)):
        rows.append(r)
        cols.append((i + di) * ny + (k + dk))
        vals.append(w * f)
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(n_rows, xs.size * ny))


def tire_points(truck, axle_x: np.ndarray, wheel_y: tuple, n_sub: int = 4):
    """Sample points of the tire patches: axle_x (n_rows, n_axles) first-axle-relative positions
    of each axle; each axle = two patches (wheel lines ``wheel_y``), each patch a uniform
    ``n_sub x 2 n_sub`` grid of points carrying equal shares (midpoint rule of the uniform
    pressure).  Returns (x, y, w) of shape (n_rows, n_points); w in N, downward."""
    lx, ly = truck.tire_patch_m
    u = (np.arange(n_sub) + 0.5) / n_sub - 0.5
    v = (np.arange(2 * n_sub) + 0.5) / (2 * n_sub) - 0.5
    du, dv = np.meshgrid(u * lx, v * ly, indexing="ij")
    du, dv = du.ravel(), dv.ravel()
    npp = du.size
    loads = truck.axle_loads_N
    n_rows, n_ax = axle_x.shape
    xs, ys, ws = [], [], []
    for a in range(n_ax):
        for yw in wheel_y:
            xs.append(axle_x[:, a:a + 1] + du[None, :])
            ys.append(np.broadcast_to(yw + dv[None, :], (n_rows, npp)))
            ws.append(np.full((n_rows, npp), loads[a] / 2 / npp))
    return np.hstack(xs), np.hstack(ys), np.hstack(ws)


def truck_static(basis: FEBasis, spec: OutputSpec, W, correction: bool):
    """Static outputs under the nodal loads of W (rows): modal sum, plus residual if asked."""
    col = {k: i for i, k in enumerate(basis.keys)}
    idx = [col[k] for k in spec.keys]
    p = -(W @ basis.phi_deck)  # modal force (z up; loads down)
    modal = (p / basis.omega**2) @ basis.phi_func[idx].T
    if not correction:
        return modal
    full = -(W @ basis.r_deck[:, idx])
    return full


def truck_excitation_arrays(basis: FEBasis, spec: OutputSpec, cfg: FEConfig, W, dt: float):
    """Modal truck forces (n_steps, n_modes) and the residual output (n_steps, n_out) or None."""
    p = -(W @ basis.phi_deck)
    if not (cfg.static_correction and basis.r_deck is not None):
        return p, None
    col = {k: i for i, k in enumerate(basis.keys)}
    idx = [col[k] for k in spec.keys]
    full = -(W @ basis.r_deck[:, idx])  # exact static response of each output
    modal = (p / basis.omega**2) @ basis.phi_func[idx].T
    res = np.asarray(full - modal)
    rate = np.array(spec.rate, dtype=bool)
    if np.any(rate):
        # rate outputs: time derivative of the displacement-type residual (central differences)
        res[:, rate] = np.gradient(res[:, rate], dt, axis=0)
    return np.asarray(p), res
