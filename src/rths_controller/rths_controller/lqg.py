"""Primary controller: discrete LQG (LQR + Kalman filter) on a reduced modal design model.

Design model
------------
From the bridge's :class:`rths_bridge.modal.ModalModel` keep the ``design_modes`` lowest modes,
take the continuous state space with state ``x = [q; q']`` and discretise it with a zero-order
hold at ``dt`` (1/1024 s), the same hold the bridge kernels use::

    x[k+1] = Ad x[k] + Bd f[k] + Gd w[k]          (f: damper forces, N, tension positive)
    y[k]   = Cy x[k] + v[k]                        (y: strain.ctrl0..2, m/m)
    z[k]   = Cz x[k]                               (z: strain.grid*, m/m, the LQR output)

There is no direct feed-through: the bridge convolution only uses forces up to ``k-1``
(``y[k] = y_t[k] + sum_{m>=1} H[m] f[k-m]``), which is exactly the ZOH model above with the
force ``f[k-1]`` acting over ``[t_{k-1}, t_k]``.

Internally the design works on scaled signals (forces in kN, strains in microstrain, see
:mod:`rths_controller.config`); gains are converted back so that every public quantity is SI.

Truck as process noise
----------------------
The truck is not known to the controller.  It is modelled as a point force ``w`` (white, zero
mean, standard deviation ``process_noise_kN`` per step) whose position is uniformly distributed
over the span.  Its modal force is ``phi(x) w``; averaged over the position,
``E[phi phi'] = (1/L) int phi phi' dx = I / (m L)`` for mass-normalised modes of a girder line
of uniform mass per length ``m`` (orthogonality).  So the process noise enters every modal
acceleration independently with variance ``sigma_w^2 / M_line`` where ``M_line = m L`` is the
line mass of :func:`line_mass_kg`.  ``Gd`` is the ZOH input matrix of ``[0; I]``.

Gain conventions (stated once, used everywhere)
-----------------------------------------------
* LQR: ``f[k] = -K x_hat[k|k]`` with ``K = (R + Bd' P Bd)^{-1} Bd' P Ad`` and ``P`` from
  ``scipy.linalg.solve_discrete_are(Ad, Bd, Q, R)``; the cost is
  ``sum_k x' Q x + f' R f``.
* Kalman: the *measurement-update* (current-estimator, "MATLAB dlqe M") form::

      x_hat[k|k-1] = Ad x_hat[k-1|k-1] + Bd f[k-1]           (time update, known input)
      x_hat[k|k]   = x_hat[k|k-1] + M (y[k] - Cy x_hat[k|k-1])  (measurement update)

  with ``M = Pp Cy' (Cy Pp Cy' + V)^{-1}`` and ``Pp`` the steady *a-priori* error covariance
  from ``solve_discrete_are(Ad', Cy', W, V)``, ``W = Gd Qw Gd'``.  The predictor gain of
  python-control's ``dlqe`` is ``L = Ad M`` (``x_hat[k+1|k] = Ad x_hat[k|k-1] + Bd f[k] +
  L (y[k] - Cy x_hat[k|k-1])``); :attr:`LQGDesign.L_predictor` holds it for comparison.
  The current-estimator form uses ``y[k]`` in the force of step ``k`` (the controller runs
  after the convolution of step ``k``, ARCHITECTURE step 3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .config import FORCE_SCALE, SENSOR_NAMES, STRAIN_SCALE, ControllerConfig

_PSD_TOL = 1e-10


# --------------------------------------------------------------------------- generic helpers
def _check_square_psd(name: str, M: np.ndarray, n: int, definite: bool) -> np.ndarray:
    M = np.atleast_2d(np.asarray(M, dtype=float))
    if M.shape != (n, n):
        raise ValueError(f"{name}: shape {M.shape}, expected {(n, n)}")
    if not np.all(np.isfinite(M)):
        raise ValueError(f"{name}: contains NaN or infinite values")
    if not np.allclose(M, M.T, rtol=1e-10, atol=1e-12 * max(1.0, np.abs(M).max())):
        raise ValueError(f"{name}: must be symmetric")
    ev = np.linalg.eigvalsh(0.5 * (M + M.T))
    scale = max(1.0, float(np.abs(ev).max()))
    if definite and ev.min() <= _PSD_TOL * scale:
        raise ValueError(f"{name}: must be positive definite (smallest eigenvalue {ev.min():.3g})")
    if not definite and ev.min() < -_PSD_TOL * scale:
        raise ValueError(
            f"{name}: must be positive semi-definite (smallest eigenvalue {ev.min():.3g})"
        )
    return 0.5 * (M + M.T)


def dlqr(A, B, Q, R):
    """Discrete LQR: returns ``(K, P)`` with ``u = -K x`` minimising ``sum x'Qx + u'Ru``.

    ``Q`` must be symmetric positive semi-definite, ``R`` symmetric positive definite, else
    ValueError.  ``K = (R + B'PB)^{-1} B'PA``.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    Q = _check_square_psd("Q (LQR state weight)", Q, A.shape[0], definite=False)
    R = _check_square_psd("R (LQR input weight)", R, B.shape[1], definite=True)
    P = scipy.linalg.solve_discrete_are(A, B, Q, R)
    K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    return K, P


def dlqe(A, G, C, Qw, Rv):
    """Discrete steady-state Kalman filter.

    Model ``x[k+1] = A x + B u + G w``, ``y = C x + v``, ``cov(w) = Qw``, ``cov(v) = Rv``.
    Returns ``(M, L, Pp)``: the measurement-update gain ``M`` (``x[k|k] = x[k|k-1] +
    M (y - C x[k|k-1])``), the predictor gain ``L = A M`` and the a-priori covariance ``Pp``.
    ``Qw`` must be positive semi-definite, ``Rv`` positive definite, else ValueError.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    G = np.asarray(G, dtype=float).reshape(n, -1)
    C = np.asarray(C, dtype=float).reshape(-1, n)
    Qw = _check_square_psd("process noise covariance", Qw, G.shape[1], definite=False)
    Rv = _check_square_psd("measurement noise covariance", Rv, C.shape[0], definite=True)
    W = G @ Qw @ G.T
    W = 0.5 * (W + W.T)
    Pp = scipy.linalg.solve_discrete_are(A.T, C.T, W, Rv)
    S = C @ Pp @ C.T + Rv
    M = np.linalg.solve(S, C @ Pp).T  # Pp C' S^{-1} (S symmetric)
    return M, A @ M, Pp


def zoh(A, B, dt):
    """Zero-order-hold discretisation (matrix exponential of the augmented matrix)."""
    n, m = B.shape
    aug = np.zeros((n + m, n + m))
    aug[:n, :n] = A
    aug[:n, n:] = B
    E = scipy.linalg.expm(aug * dt)
    return E[:n, :n], E[:n, n:]


# --------------------------------------------------------------------------- sensors
def _positions(meta: dict, keys) -> np.ndarray | None:
    for k in keys:
        if k in meta and meta[k] is not None:
            return np.asarray(meta[k], dtype=float).ravel()
    return None


def check_sensor_positions(model, sensor_names=SENSOR_NAMES) -> None:
    """Refuse strain sensors outside the span ``0 < x < L`` (ValueError naming the sensor).

    Positions are read from ``model.meta`` (``ctrl_x_m``/``sensor_x_m``, span ``length_m``/
    ``span_m``/``L``) when the bridge model records them; a sensor missing from the model's
    outputs is refused too.
    """
    missing = [nm for nm in sensor_names if nm not in model.output_names]
    if missing:
        raise ValueError(
            f"controller sensors: {missing[0]!r} is not an output of the bridge model "
            f"(outputs include {[n for n in model.output_names if n.startswith('strain.ctrl')]})"
        )
    meta = model.meta or {}
    xs = _positions(meta, ("ctrl_x_m", "sensor_x_m", "ctrl_positions_m"))
    span = None
    for k in ("length_m", "span_m", "L_m", "L"):
        if k in meta:
            span = float(meta[k])
            break
    if xs is None or span is None:
        return
    for nm in sensor_names:
        i = int(nm.replace("strain.ctrl", "")) if nm.startswith("strain.ctrl") else None
        if i is None or i >= xs.size:
            continue
        if not 0.0 < xs[i] < span:
            raise ValueError(
                f"controller sensors: {nm} at x = {xs[i]:g} m lies outside the span (0, {span:g}) m"
            )


def line_mass_kg(model) -> float:
    """The mass ``M_line`` of the process-noise model.

    In order: ``meta["mass_kg"]``; ``meta["bridge"]["mass_per_length"] * meta["span_m"]`` (the
    beam); ``2 / phi_1(L/2)^2`` from the ``midspan.displacement`` output row of the lowest mode
    (exact for a uniform simply supported line, ``phi_1(L/2)^2 = 2 / (m L)``; the effective
    girder-line mass of the FE model); else 1 kg (noise per unit modal mass).
    """
    meta = model.meta or {}
    br = meta.get("bridge") or {}
    span = meta.get("span_m", meta.get("length_m"))
    mass = None
    if "mass_kg" in meta:
        mass = float(meta["mass_kg"])
    elif "mass_per_length" in br and span is not None:
        mass = float(br["mass_per_length"]) * float(span)
    elif "midspan.displacement" in model.output_names:
        i0 = int(np.argmin(model.omega))
        phi = float(model.output_q[model.output_names.index("midspan.displacement"), i0])
        if phi != 0.0:
            mass = 2.0 / phi**2
    if mass is None:
        mass = 1.0
    if not (np.isfinite(mass) and mass > 0):
        raise ValueError(f"bridge model meta: line mass must be > 0, got {mass}")
    return mass


def grid_output_names(model) -> list[str]:
    names = [nm for nm in model.output_names if nm.startswith("strain.grid")]
    if not names:
        raise ValueError("controller: the bridge model has no strain.grid* outputs to weight")
    return sorted(names, key=lambda s: int(s[len("strain.grid"):]))


# --------------------------------------------------------------------------- design
@dataclass(frozen=True, eq=False)
class LQGDesign:
    """The discrete design model and gains, all in SI units (see module docstring)."""

    dt: float
    Ad: np.ndarray  # (n, n)
    Bd: np.ndarray  # (n, n_d) per N
    Cy: np.ndarray  # (3, n) m/m per state
    Cz: np.ndarray  # (n_grid, n)
    K: np.ndarray  # (n_d, n): f = -K x_hat, N per state unit
    M: np.ndarray  # (n, 3): measurement-update gain, state per (m/m)
    L_predictor: np.ndarray  # (n, 3) = Ad M
    mode_indices: tuple[int, ...]
    sensor_names: tuple[str, ...]
    grid_names: tuple[str, ...]
    input_names: tuple[str, ...]

    @property
    def n_states(self) -> int:
        return int(self.Ad.shape[0])


def design_lqg(model, config: ControllerConfig, dt: float, sensor_names=SENSOR_NAMES,
               n_dampers: int | None = None) -> LQGDesign:
    """Reduced-order LQG design from a bridge ModalModel (see module docstring)."""
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"run.dt: must be > 0, got {dt!r}")
    check_sensor_positions(model, sensor_names)
    grid = grid_output_names(model)
    n_in = model.n_inputs
    if n_dampers is not None and n_dampers != n_in:
        raise ValueError(
            f"controller: the bridge model has {n_in} damper inputs, but {n_dampers} dampers were asked for"
        )
    if n_in == 0:
        raise ValueError("controller: the bridge model has no damper inputs")
    nm = min(config.design_modes, model.n_modes)
    order = np.argsort(model.omega, kind="stable")[:nm]
    om = model.omega[order]
    ze = model.zeta[order]
    A = np.zeros((2 * nm, 2 * nm))
    A[:nm, nm:] = np.eye(nm)
    A[nm:, :nm] = -np.diag(om**2)
    A[nm:, nm:] = -np.diag(2 * ze * om)
    Bf = np.zeros((2 * nm, n_in))
    Bf[nm:] = model.input_shapes[order]
    Bw = np.zeros((2 * nm, nm))
    Bw[nm:] = np.eye(nm)

    def c_of(names):
        idx = model.output_index(names)
        return np.hstack([model.output_q[idx][:, order], model.output_qdot[idx][:, order]])

    Cy = c_of(list(sensor_names))
    Cz = c_of(grid)

    # scaled design: u in kN, y and z in microstrain
    Ad, Bfd = zoh(A, np.hstack([Bf, Bw]), dt)
    Bd = Bfd[:, :n_in]
    Gd = Bfd[:, n_in:]
    Bs = Bd * FORCE_SCALE
    Cys = Cy / STRAIN_SCALE
    Czs = Cz / STRAIN_SCALE
    ng = Czs.shape[0]
    if config.output_weighting == "sum":
        row = Czs.sum(axis=0, keepdims=True) / ng
        Q = config.strain_weight * (row.T @ row)
    else:
        Q = config.strain_weight * (Czs.T @ Czs) / ng
    R = config.force_weight * np.eye(n_in)
    Ks, _ = dlqr(Ad, Bs, Q, R)

    mass = line_mass_kg(model)
    qw = (config.process_noise_kN * FORCE_SCALE) ** 2 / mass  # (modal force)^2 per mode
    Qw = qw * np.eye(nm)
    Rv = config.measurement_noise_ue**2 * np.eye(Cys.shape[0])
    Ms, Ls, _ = dlqe(Ad, Gd, Cys, Qw, Rv)

    K = Ks * FORCE_SCALE  # N per state unit
    M = Ms / STRAIN_SCALE  # state per (m/m)
    return LQGDesign(
        dt=float(dt), Ad=Ad, Bd=Bd, Cy=Cy, Cz=Cz, K=K, M=M, L_predictor=Ad @ M,
        mode_indices=tuple(int(i) for i in order), sensor_names=tuple(sensor_names),
        grid_names=tuple(grid), input_names=tuple(model.input_names),
    )


class LQGController:
    """The primary controller: ``desired(k, strains, f_prev) -> f_desired`` (N, per damper).

    ``strains``: the three sensor strains ``y[k]`` (m/m) in ``design.sensor_names`` order;
    ``f_prev``: the measured forces ``f[k-1]`` (N; zeros at k = 0).  Deterministic: the state
    is the estimate only; :meth:`reset` returns to the zero initial estimate.

    One step is the time update, the measurement update and the LQR gain of the module
    docstring, fused algebraically into one precomputed affine map of the stacked vector
    ``s = [x_hat[k-1|k-1]; f[k-1]; y[k]]``::

        x_hat[k|k] = (I - M Cy) Ad x_hat[k-1|k-1] + (I - M Cy) Bd f[k-1] + M y[k]
        f_des[k]   = -K x_hat[k|k]

    i.e. ``[x_hat[k|k]; f_des[k]] = G s`` with ``G = [Phi; -K Phi]``, ``Phi = [(I - M Cy) Ad,
    (I - M Cy) Bd, M]`` (:attr:`step_matrix`): one matrix-vector product per step.  At k = 0 the
    prior is zero (``x_hat[0|0] = M y[0]``).  The result equals the two-step form to round-off.
    """

    def __init__(self, design: LQGDesign):
        self.design = d = design
        n, nd, ny = d.n_states, d.Bd.shape[1], d.Cy.shape[0]
        self._n, self._nd, self._ny = n, nd, ny
        ImC = np.eye(n) - d.M @ d.Cy
        Phi = np.hstack([ImC @ d.Ad, ImC @ d.Bd, d.M])
        self.step_matrix = np.ascontiguousarray(np.vstack([Phi, -d.K @ Phi]))
        # two stacked vectors [x; f; y] used in turn: the product of one lands in the first
        # n + nd entries of the other ([x_hat[k|k]; f_des[k]]), whose f slot is refilled next step
        self._s = [np.zeros(n + nd + ny), np.zeros(n + nd + ny)]
        self._out = [s[: n + nd] for s in self._s]
        self.reset()

    def reset(self) -> None:
        for s in self._s:
            s[:] = 0.0
        self._cur = 0
        self._k_last: int | None = None

    @property
    def x_post(self) -> np.ndarray:
        """x_hat[k|k] of the last step (a view; zeros before the first step)."""
        return self._s[self._cur][: self._n]

    def desired(self, k: int, strains, f_prev) -> np.ndarray:
        d = self.design
        f = np.asarray(f_prev, dtype=float).reshape(-1)
        if f.shape[0] != self._nd:
            raise ValueError(f"controller: expected {self._nd} damper forces, got {f.shape[0]}")
        return self._step(k, strains, f).copy()

    def _step(self, k: int, strains, f: np.ndarray) -> np.ndarray:
        """One step on the checked forces; returns a view of f_des valid until the next step."""
        y = np.asarray(strains, dtype=float)
        if y.ndim != 1:
            y = y.reshape(-1)
        if y.shape[0] != self._ny:
            raise ValueError(f"controller: expected {self._ny} strains, got {y.shape[0]}")
        if self._k_last is None:
            if k != 0:
                raise ValueError(f"controller: first step must be k = 0, got {k}")
        elif k != self._k_last + 1:
            raise ValueError(f"controller: step {k} after step {self._k_last} (steps must be consecutive)")
        n, nd = self._n, self._nd
        s = self._s[self._cur]
        if k == 0:
            s[: n + nd] = 0.0  # nothing known before the first sample
        else:
            s[n : n + nd] = f
        s[n + nd :] = y
        self._cur ^= 1
        out = self._out[self._cur]
        np.dot(self.step_matrix, s, out=out)
        self._k_last = k
        return out[n:]

    def estimate(self) -> np.ndarray:
        """The current a-posteriori state estimate x_hat[k|k]."""
        return self.x_post.copy()
