"""OpenSeesPy shell model of Cromwell Bridge span 1 (report section 3.2, Figures 13-15).

Coordinates: x along the span from the north bearing (x = 0, roller, laterally guided; the
truck's entry support, as x in rths_bridge.trucks) to the south bearing (x = L, pinned), y
across (girder G1 at the most negative y), z up with z = 0 at the mid-surface of the bottom
flanges.  The truck runs North to South (increasing x).

Parts, all ShellMITC4 with ElasticMembranePlateSection unless noted:
- concrete deck (mid-surface at top of steel + haunch + t/2), parapets as vertical plates on
  both deck edges (uniform thickness approximating their weight and dimensions, report 3.2);
- eight W36x194 girders: bottom flange, web, top flange as shells (flanges at their
  mid-surfaces, web between them); bottom-flange cover plates over the middle of the span as an
  area-equivalent thicker bottom flange;
- full-depth end diaphragm plates between the webs at both bearings; intermediate diaphragms
  as elastic beams (C15x33) between the webs at mid-depth;
- composite action: every deck node above a top-flange node is tied to it with
  ``rigidLink('beam')`` (report 3.2: "the nodes in the top flanges of the girders were tied to
  the nodes in the concrete deck");
- supports at the bottom-flange/web node of every girder: south (x = L) ux = uy = uz = 0 (pin),
  north (x = 0) uy = uz = 0 (roller, laterally guided: a laterally free roller gives a 2.3 Hz lateral
  first mode, see notes/fe-model-facts.md).

The geometry (node coordinates and tags, element connectivity) is plain numpy in
:class:`FEMesh`; :func:`build_domain` creates the OpenSees domain from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .config import FEConfig

# DOF indices (OpenSees 1-based dof = index + 1)
UX, UY, UZ, RX, RY, RZ = range(6)


def _snap_grid(length: float, target: float, stations) -> np.ndarray:
    """Uniform grid on [0, length] with about ``target`` spacing, nearest lines moved to stations."""
    n = max(4, int(math.ceil(length / target - 1e-9)))
    xs = np.linspace(0.0, length, n + 1)
    used = {0, n}
    for s in sorted(stations):
        order = np.argsort(np.abs(xs - s))
        for i in order:
            if int(i) not in used:
                xs[int(i)] = s
                used.add(int(i))
                break
    xs.sort()
    if np.any(np.diff(xs) <= 1e-6):
        raise ValueError("mesh: too coarse for the required stations (element size too large)")
    return xs


def _lin(a: float, b: float, n: int) -> np.ndarray:
    return np.linspace(a, b, max(1, n) + 1)


@dataclass
class FEMesh:
    """Nodes, elements, constraints and named locations of the model (no OpenSees here)."""

    cfg: FEConfig
    coords: np.ndarray = None  # (n_nodes, 3); node tag = index + 1
    shells: list = field(default_factory=list)  # (n1, n2, n3, n4, section_name) tags
    beams: list = field(default_factory=list)  # (n1, n2) intermediate diaphragm beams
    links: list = field(default_factory=list)  # (master, slave) rigid beam links
    fixes: list = field(default_factory=list)  # (node, 6 flags)
    sections: dict = field(default_factory=dict)  # name -> (E, nu, t, rho_per_volume)
    xs: np.ndarray = None
    deck_nodes: np.ndarray = None  # (n_x, n_y) tags of the deck grid
    deck_y: np.ndarray = None
    deck_elements: list = field(default_factory=list)  # ((ix, iy) lower-left index pairs)
    girder_y: np.ndarray = None
    web_nodes: dict = field(default_factory=dict)  # girder g (1-based) -> (n_x, n_zrows) tags
    web_z: np.ndarray = None
    gauge_row: int = 1
    bottom_centre: dict = field(default_factory=dict)  # g -> (n_x,) tags (= web row 0)
    master_of: dict = field(default_factory=dict)  # slave tag -> master tag

    @property
    def n_nodes(self) -> int:
        return int(self.coords.shape[0])

    def station(self, x: float) -> int:
        i = int(np.argmin(np.abs(self.xs - x)))
        if abs(self.xs[i] - x) > 1e-6:
            raise ValueError(f"no mesh station at x = {x}")
        return i

    def free_dof_estimate(self) -> int:
        """6 per node, minus slaved nodes (rigid links) and fixed DOFs: the equation count."""
        n = 6 * (self.n_nodes - len(self.links))
        n -= sum(sum(f) for _, f in self.fixes)
        return n


def build_mesh(cfg: FEConfig) -> FEMesh:
    dx, h = cfg.mesh_sizes
    L = cfg.span_m
    d, bf, tf, tw = cfg.girder_depth_m, cfg.flange_width_m, cfg.flange_thickness_m, cfg.web_thickness_m
    s = cfg.girder_spacing_m
    ng = cfg.n_girders
    z_tf = d - tf  # top flange mid-surface
    z_deck = d - tf / 2 + cfg.haunch_m + cfg.deck_thickness_m / 2

    mesh = FEMesh(cfg)
    # longitudinal stations: dampers, controller sensors (L/4, L/2, 3L/4), strain grid, cover
    # plate ends, intermediate diaphragms
    stations = list(cfg.damper_positions()) + [L / 4, L / 2, 3 * L / 4]
    cp = cfg.cover_plate_length_fraction
    if cp > 0 and cfg.cover_plate_thickness_m > 0:
        stations += [L * (1 - cp) / 2, L * (1 + cp) / 2]
    stations += [f * L for f in cfg.intermediate_diaphragms_at]
    xs = _snap_grid(L, dx, stations)
    mesh.xs = xs
    nx = xs.size

    # transverse lines: girders, flange edges, deck subdivisions
    yg = (np.arange(ng) - (ng - 1) / 2) * s
    mesh.girder_y = yg
    nf = 2 * max(1, int(round(bf / (2 * h))))  # even: a node at the web line
    W = cfg.deck_width_m
    ys = []
    over = yg[0] - bf / 2 - (-W / 2)
    ys.extend(_lin(-W / 2, yg[0] - bf / 2, int(round(over / h)))[:-1])
    for g in range(ng):
        ys.extend(_lin(yg[g] - bf / 2, yg[g] + bf / 2, nf)[:-1])
        if g < ng - 1:
            clear = s - bf
            ys.extend(_lin(yg[g] + bf / 2, yg[g + 1] - bf / 2, int(round(clear / h)))[:-1])
    ys.extend(_lin(yg[-1] + bf / 2, W / 2, int(round(over / h))))
    ys = np.array(ys)
    mesh.deck_y = ys
    flange_cols = {}  # g -> indices into ys of that girder's flange lines
    for g in range(ng):
        flange_cols[g] = np.where(np.abs(ys - yg[g]) <= bf / 2 + 1e-9)[0]
        assert flange_cols[g].size == nf + 1

    # web rows: 0, gauge height (above the top of the bottom flange), then uniform to z_tf
    z_g = tf / 2 + cfg.gauge_height_m
    n_up = max(2, int(round((z_tf - z_g) / h)))
    web_z = np.concatenate([[0.0], _lin(z_g, z_tf, n_up)])
    mesh.web_z = web_z
    mesh.gauge_row = 1

    coords = []

    def add(x, y, z):
        coords.append((x, y, z))
        return len(coords)  # tag

    # deck grid
    deck = np.zeros((nx, ys.size), dtype=int)
    for i, x in enumerate(xs):
        for k, y in enumerate(ys):
            deck[i, k] = add(x, y, z_deck)
    mesh.deck_nodes = deck

    # girders: flange nodes (bottom, top) and web nodes
    bot = {}
    top = {}
    for g in range(ng):
        gb = np.zeros((nx, nf + 1), dtype=int)
        gt = np.zeros((nx, nf + 1), dtype=int)
        web = np.zeros((nx, web_z.size), dtype=int)
        yf = ys[flange_cols[g]]
        c = nf // 2
        for i, x in enumerate(xs):
            for k, y in enumerate(yf):
                gb[i, k] = add(x, y, 0.0)
                gt[i, k] = add(x, y, z_tf)
            web[i, 0] = gb[i, c]
            web[i, -1] = gt[i, c]
            for r in range(1, web_z.size - 1):
                web[i, r] = add(x, yg[g], web_z[r])
        bot[g], top[g] = gb, gt
        mesh.web_nodes[g + 1] = web
        mesh.bottom_centre[g + 1] = web[:, 0]

    # parapets on both deck edges, from the deck mid-surface up
    n_p = max(2, int(round(cfg.parapet_height_m / h)))
    zp = _lin(z_deck, z_deck + cfg.parapet_height_m, n_p)
    parapets = []
    for col in (0, ys.size - 1):
        par = np.zeros((nx, zp.size), dtype=int)
        for i, x in enumerate(xs):
            par[i, 0] = deck[i, col]
            for r in range(1, zp.size):
                par[i, r] = add(x, ys[col], zp[r])
        parapets.append(par)

    # end diaphragm plates (x = 0 and x = L) between adjacent webs: y lines = deck lines of the
    # bay (so their edges conform with the flanges), z rows = web rows
    diaph = []
    plate_st = []
    if cfg.end_diaphragm_thickness_m > 0:
        plate_st += [(0, "diaphragm"), (nx - 1, "diaphragm")]
    if cfg.intermediate_diaphragm_thickness_m > 0:
        plate_st += [(mesh.station(f * L), "diaphragm_int") for f in cfg.intermediate_diaphragms_at]
    if plate_st:
        for i, dsec in plate_st:
            for g in range(ng - 1):
                cols = np.where((ys >= yg[g] - 1e-9) & (ys <= yg[g + 1] + 1e-9))[0]
                grid = np.zeros((cols.size, web_z.size), dtype=int)
                for kk, col in enumerate(cols):
                    y = ys[col]
                    for r, z in enumerate(web_z):
                        if kk == 0:
                            grid[kk, r] = mesh.web_nodes[g + 1][i, r]
                        elif kk == cols.size - 1:
                            grid[kk, r] = mesh.web_nodes[g + 2][i, r]
                        elif r == 0 and col in flange_cols[g]:
                            grid[kk, r] = bot[g][i, list(flange_cols[g]).index(col)]
                        elif r == 0 and col in flange_cols[g + 1]:
                            grid[kk, r] = bot[g + 1][i, list(flange_cols[g + 1]).index(col)]
                        elif r == web_z.size - 1 and col in flange_cols[g]:
                            grid[kk, r] = top[g][i, list(flange_cols[g]).index(col)]
                        elif r == web_z.size - 1 and col in flange_cols[g + 1]:
                            grid[kk, r] = top[g + 1][i, list(flange_cols[g + 1]).index(col)]
                        else:
                            grid[kk, r] = add(xs[i], y, z)
                diaph.append((grid, dsec))

    mesh.coords = np.array(coords, dtype=float)

    # sections: (E, nu, thickness, density per volume)
    Es, nus, rs = cfg.steel_modulus_pa, cfg.steel_poisson, cfg.steel_density_kg_m3
    Ec, nuc, rc = cfg.concrete_modulus_pa, cfg.concrete_poisson, cfg.concrete_density_kg_m3
    td = cfg.deck_thickness_m
    mesh.sections = {
        "deck": (Ec, nuc, td, rc + cfg.deck_added_mass_kg_m2 / td),
        "parapet": (Ec * max(cfg.parapet_modulus_factor, 1e-6), nuc, cfg.parapet_thickness_m, rc),
        "flange": (Es, nus, tf, rs),
        "flange_cp": (Es, nus, tf + cfg.cover_plate_thickness_m * cfg.cover_plate_width_m / bf, rs),
        "web": (Es, nus, tw, rs),
        # diaphragm plates massless by default (cfg.diaphragm_mass): their out-of-plane plate
        # modes (19-20 Hz, 28 near-identical plates) would clutter the spectrum; their mass is
        # about 0.3 % of the span's
        "diaphragm": (Es, nus, max(cfg.end_diaphragm_thickness_m, 1e-6), rs if cfg.diaphragm_mass else 0.0),
        "diaphragm_int": (Es, nus, max(cfg.intermediate_diaphragm_thickness_m, 1e-6),
                          rs if cfg.diaphragm_mass else 0.0),
    }

    def quad(grid, i, k, sec):
        mesh.shells.append((int(grid[i, k]), int(grid[i + 1, k]), int(grid[i + 1, k + 1]), int(grid[i, k + 1]), sec))

    for i in range(nx - 1):
        for k in range(ys.size - 1):
            quad(deck, i, k, "deck")
            mesh.deck_elements.append((i, k))
    x_cp0, x_cp1 = L * (1 - cp) / 2, L * (1 + cp) / 2
    has_cp = cp > 0 and cfg.cover_plate_thickness_m > 0
    for g in range(ng):
        for i in range(nx - 1):
            xm = 0.5 * (xs[i] + xs[i + 1])
            bsec = "flange_cp" if has_cp and x_cp0 < xm < x_cp1 else "flange"
            for k in range(nf):
                quad(bot[g], i, k, bsec)
                quad(top[g], i, k, "flange")
            for r in range(web_z.size - 1):
                quad(mesh.web_nodes[g + 1], i, r, "web")
    for par in parapets:
        for i in range(nx - 1):
            for r in range(zp.size - 1):
                quad(par, i, r, "parapet")
    for grid, dsec in diaph:
        for kk in range(grid.shape[0] - 1):
            for r in range(grid.shape[1] - 1):
                quad(grid, kk, r, dsec)

    # intermediate diaphragm beams at mid-depth
    rmid = int(np.argmin(np.abs(web_z - z_tf / 2)))
    for f in (cfg.intermediate_diaphragms_at if cfg.intermediate_diaphragm_thickness_m == 0 else ()):
        i = mesh.station(f * L)
        for g in range(ng - 1):
            mesh.beams.append((int(mesh.web_nodes[g + 1][i, rmid]), int(mesh.web_nodes[g + 2][i, rmid])))

    # composite ties: deck node (slave) above each top-flange node (master)
    for g in range(ng):
        for i in range(nx):
            for k, col in enumerate(flange_cols[g]):
                m, sl = int(top[g][i, k]), int(deck[i, col])
                mesh.links.append((m, sl))
                mesh.master_of[sl] = m

    # supports at the bottom-flange/web node of each girder
    for g in range(ng):
        mesh.fixes.append((int(mesh.bottom_centre[g + 1][0]), (0, 1, 1, 0, 0, 0)))  # north: roller
        mesh.fixes.append((int(mesh.bottom_centre[g + 1][-1]), (1, 1, 1, 0, 0, 0)))  # south: pin
    return mesh


def build_domain(mesh: FEMesh, ops=None):
    """Create the OpenSees domain of ``mesh`` (wipes the current one); returns the ops module."""
    if ops is None:
        import openseespy.opensees as ops
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    for t, (x, y, z) in enumerate(mesh.coords, start=1):
        ops.node(t, float(x), float(y), float(z))
    sec_tag = {}
    for k, (name, (E, nu, t, rho)) in enumerate(mesh.sections.items(), start=1):
        ops.section("ElasticMembranePlateSection", k, E, nu, t, rho)
        sec_tag[name] = k
    e = 0
    for n1, n2, n3, n4, sec in mesh.shells:
        e += 1
        ops.element("ShellMITC4", e, n1, n2, n3, n4, sec_tag[sec])
    if mesh.beams:
        cfg = mesh.cfg
        # beams run along y; vecxz = global z makes local z vertical and local y horizontal, so
        # vertical bending (the channel's strong axis, web vertical) is about local y: Iy = I.
        ops.geomTransf("Linear", 1, 0.0, 0.0, 1.0)
        A, I = cfg.diaphragm_area_m2, cfg.diaphragm_inertia_m4
        G = cfg.steel_modulus_pa / (2 * (1 + cfg.steel_poisson))
        J = 1e-2 * I  # open channel: small torsion constant
        mass = A * cfg.steel_density_kg_m3
        for n1, n2 in mesh.beams:
            e += 1
            ops.element("elasticBeamColumn", e, n1, n2, A, cfg.steel_modulus_pa, G, J, I, 0.1 * I, 1,
                        "-mass", mass)
    for m, sl in mesh.links:
        ops.rigidLink("beam", m, sl)
    for node, flags in mesh.fixes:
        ops.fix(node, *flags)
    return ops


def setup_static(ops, factor_once: bool = True) -> None:
    """Linear static analysis with Mumps (see fe-model-facts: the only fast solver here)."""
    ops.wipeAnalysis()
    ops.constraints("Transformation")
    ops.numberer("RCM")
    ops.system("Mumps")
    ops.test("NormUnbalance", 1e30, 1)
    if factor_once:
        ops.algorithm("Linear", "-factorOnce")
    else:
        ops.algorithm("Linear")
    ops.integrator("LoadControl", 1.0)
    ops.analysis("Static")
