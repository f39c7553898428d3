"""Simply supported Euler-Bernoulli beam by Galerkin sine modes (report section 2.1).

Mass-normalised modes ``phi_n(x) = sqrt(2 / (m L)) sin(n pi x / L)``, ``n = 1..N``, are exact
eigenfunctions of the uniform simply supported beam, so the Galerkin mass and stiffness matrices
of report eq. (4) are diagonal (identity and ``omega_n^2``) and

    omega_n = (n pi / L)^2 sqrt(E I / m).

Damping: ``zeta`` in every mode (report: 5 %), i.e. modal damping eq. (5).

Sign conventions: displacement ``w`` downward positive; bending curvature ``kappa = -w''``
(sagging positive), bottom-fibre strain ``strain_factor * kappa`` (tension positive).

Dampers (see :class:`rths_bridge.config.DamperLayout`): damper j is attached under the beam at
``x_j`` and runs down to its abutment at ``theta_j`` from the horizontal.  A downward beam
displacement ``w(x_j)`` shortens it by ``sin(theta_j) w(x_j)``:
``elongation_j = -sin(theta_j) w(x_j)``; its tension ``f_j`` pulls the beam toward the abutment,
a downward force ``sin(theta_j) f_j`` (so ``input_shapes = -output_q.T`` for the elongations:
power ``-f . elongation_rate`` flows into the beam, a passive damper dissipates).  The horizontal
force component acts along the beam axis, which this bending model has no degree of freedom
for; it is neglected (it goes into the bearing).  The brace compliance is not part of the beam:
the interface command subtracts the brace elongation ``f / k_brace`` (ARCHITECTURE step 2); the
brace stiffness of each damper is in ``meta["k_brace_N_per_m"]``.

Truck: axle loads at ``x_i(t) = v t - d_i`` (report eqs. 7-9): modal force
``sum_i P_i phi_n(x_i(t))`` while the axle is on the span.
"""

from __future__ import annotations

import numpy as np

from rths_bridge.config import BeamConfig, DamperLayout, RunConfig, TruckConfig
from rths_bridge.modal import ModalModel
from rths_bridge.trucks import Truck, TruckExcitation


def beam_omega(cfg: BeamConfig, n_modes: int | None = None) -> np.ndarray:
    """Closed-form natural circular frequencies (rad/s) of the first modes."""
    n = np.arange(1, (cfg.modes if n_modes is None else n_modes) + 1, dtype=float)
    return (n * np.pi / cfg.length) ** 2 * np.sqrt(cfg.E * cfg.I / cfg.mass_per_length)


def mode_shapes(cfg: BeamConfig, x: np.ndarray, n_modes: int | None = None) -> np.ndarray:
    """(len(x), n_modes) mass-normalised mode shapes phi_n(x)."""
    n = np.arange(1, (cfg.modes if n_modes is None else n_modes) + 1, dtype=float)
    x = np.asarray(x, dtype=float)
    return np.sqrt(2.0 / (cfg.mass_per_length * cfg.length)) * np.sin(np.outer(x, n) * np.pi / cfg.length)


def curvature_shapes(cfg: BeamConfig, x: np.ndarray, n_modes: int | None = None) -> np.ndarray:
    """(len(x), n_modes) sagging curvature -phi_n''(x) per unit modal displacement (1/m)."""
    n = np.arange(1, (cfg.modes if n_modes is None else n_modes) + 1, dtype=float)
    return mode_shapes(cfg, x, n_modes) * (n * np.pi / cfg.length)[None, :] ** 2


def grid_x(cfg: BeamConfig) -> np.ndarray:
    return np.linspace(0.0, cfg.length, cfg.grid_points)


def truck_modal_force(cfg: BeamConfig, truck: Truck, t: np.ndarray) -> np.ndarray:
    """(len(t), n_modes) modal truck force (report eq. 9)."""
    xa = truck.axle_positions(t)  # (n_t, n_axles)
    on = (xa >= 0.0) & (xa <= cfg.length)
    loads = truck.axle_loads_N
    out = np.zeros((xa.shape[0], cfg.modes))
    for i in range(truck.n_axles):
        sel = on[:, i]
        if np.any(sel):
            out[sel] += loads[i] * mode_shapes(cfg, xa[sel, i])
    return out


def _check_run(run: RunConfig) -> None:
    if not (np.isfinite(run.dt) and run.dt > 0):
        raise ValueError(f"run.dt: must be > 0, got {run.dt!r}")


def build_beam(
    bridge: BeamConfig | None = None,
    truck: TruckConfig | None = None,
    dampers: DamperLayout | None = None,
    run: RunConfig | None = None,
) -> tuple[ModalModel, TruckExcitation]:
    """The beam as a :class:`ModalModel` (outputs named as in ARCHITECTURE) and the truck on it."""
    bridge = bridge or BeamConfig()
    truck = truck or TruckConfig()
    dampers = dampers if dampers is not None else DamperLayout()
    run = run or RunConfig()
    _check_run(run)
    if bridge.modes < 1:
        raise ValueError(f"bridge.modes: must be >= 1, got {bridge.modes}")
    for name in ("length", "mass_per_length", "E", "I", "strain_factor"):
        v = getattr(bridge, name)
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"bridge.{name}: must be > 0, got {v!r}")
    L = bridge.length
    dampers.validate_for_span(L)
    tr = truck.truck()

    omega = beam_omega(bridge)
    zeta = np.full(bridge.modes, bridge.damping_ratio)

    xd = dampers.positions(L)
    nd = xd.shape[0]
    sin_t = np.sin(dampers.angles_rad(L))
    phi_d = mode_shapes(bridge, xd)  # (nd, n)
    input_shapes = (phi_d * sin_t[:, None]).T  # (n, nd): downward modal force per N of tension
    k_brace = dampers.k_brace(L)

    x_ctrl = np.asarray(bridge.ctrl_stations) * L
    x_grid = grid_x(bridge)
    sf = bridge.strain_factor

    names, units, rows_q, rows_v = [], [], [], []
    zero = np.zeros(bridge.modes)
    for j in range(nd):
        shape = -sin_t[j] * phi_d[j]
        names += [f"damper{j}.elongation", f"damper{j}.elongation_rate"]
        units += ["m", "m/s"]
        rows_q += [shape, zero]
        rows_v += [zero, shape]
    for i, row in enumerate(sf * curvature_shapes(bridge, x_ctrl)):
        names.append(f"strain.ctrl{i}")
        units.append("strain")
        rows_q.append(row)
        rows_v.append(zero)
    names.append("midspan.displacement")
    units.append("m")
    rows_q.append(mode_shapes(bridge, np.array([L / 2]))[0])
    rows_v.append(zero)
    for i, row in enumerate(sf * curvature_shapes(bridge, x_grid)):
        names.append(f"strain.grid{i}")
        units.append("strain")
        rows_q.append(row)
        rows_v.append(zero)

    n_steps = run.n_steps(L, tr)
    t = np.arange(n_steps) * run.dt
    modal_force = truck_modal_force(bridge, tr, t)

    online = [n for n in names if n.startswith("damper") or n.startswith("strain.ctrl")] + ["midspan.displacement"]
    meta = {
        "model": "beam",
        "bridge": {k: v for k, v in bridge.to_dict().items() if k != "fe"},
        "dampers": dampers.to_dict(),
        "truck": {**truck.to_dict(), "resolved": _truck_dict(tr)},
        "run": {**run.to_dict(), "n_steps": n_steps},
        "span_m": L,
        "strain_factor_m": sf,
        "grid_x_m": x_grid.tolist(),
        "ctrl_x_m": x_ctrl.tolist(),
        "midspan_x_m": L / 2,
        "damper_x_m": xd.tolist(),
        "damper_angle_rad": dampers.angles_rad(L).tolist(),
        "k_brace_N_per_m": [None if not np.isfinite(k) else float(k) for k in k_brace],
        "online_outputs": online,
    }
    model = ModalModel(
        omega=omega,
        zeta=zeta,
        input_names=tuple(f"damper{j}" for j in range(nd)),
        input_shapes=input_shapes.reshape(bridge.modes, nd),
        output_names=tuple(names),
        output_units=tuple(units),
        output_q=np.array(rows_q),
        output_qdot=np.array(rows_v),
        residual=None,
        meta=meta,
    )
    return model, TruckExcitation(dt=run.dt, modal_force=modal_force, residual_output=None)


def _truck_dict(tr: Truck) -> dict:
    return {
        "name": tr.name,
        "weight_N": tr.weight_N,
        "axle_fractions": list(tr.axle_fractions),
        "axle_offsets_m": list(tr.axle_offsets_m),
        "track_m": tr.track_m,
        "tire_patch_m": None if tr.tire_patch_m is None else list(tr.tire_patch_m),
        "speed_mps": tr.speed_mps,
    }


def static_midspan_deflection_modal(cfg: BeamConfig, load_N: float, x_load: float, n_modes: int) -> float:
    """Static deflection at L/2 under a point load at x_load by the modal sum (for tests/docs)."""
    om = beam_omega(cfg, n_modes)
    phi_l = mode_shapes(cfg, np.array([x_load]), n_modes)[0]
    phi_m = mode_shapes(cfg, np.array([cfg.length / 2]), n_modes)[0]
    return float(np.sum(phi_m * phi_l * load_N / om**2))
