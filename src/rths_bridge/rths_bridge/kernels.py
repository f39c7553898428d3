"""Discretisation of a :class:`~rths_bridge.modal.ModalModel` and its impulse-response kernels.

Every mode is an exact 2x2 block (damped oscillator, ``0 <= zeta < 1``), discretised in closed
form, so the cost is linear in the number of modes and independent of the size of the model the
modes came from.  With ``sigma = zeta omega``, ``omega_d = omega sqrt(1 - zeta^2)``::

    E(t) = e^{A t} = e^{-sigma t} [[c + sigma/omega_d s,  s/omega_d],
                                   [-omega^2/omega_d s,    c - sigma/omega_d s]],
    c = cos(omega_d t), s = sin(omega_d t).

Time convention (shared by the truck and the dampers).  A force sample ``u[k]`` is the force *at*
``t_k``; the damper force ``f[k]`` measured at the end of plant step ``k`` is the force at
``t_{k+1}``, i.e. ``u[k+1] = f[k]``.  Every method is the per-mode recursion

    z[k] = Ad z[k-1] + g0 u[k] + g1 u[k-1],       y[k] = C z[k]   (+ D u[k] for a residual)

* ``zoh``: the sample stands for the interval that ends at it: ``g0 = Gamma`` (step response at
  dt), ``g1 = 0``; exact for piecewise-constant forces, first order in dt for smooth ones;
* ``foh``: piecewise-linear force between samples: ``g0 = R/dt``, ``g1 = Gamma - R/dt`` with ``R``
  the ramp response at dt; second order in dt;
* ``rectangle``: the report's rule, ``y(t_k) = sum_i dt h(t_k - t_i) u[i]`` with the sampled
  continuous impulse response ``h(t) = C e^{At} B``: ``g0 = dt [0, 1]``, ``g1 = 0``.  Modes above
  the Nyquist frequency alias (errata item 10); kept for comparison only.

Kernels on the damper forces (ARCHITECTURE: ``y[k] = y_t[k] + sum_{m>=1} H[m] f[k-m]``):
``H[1] = C g0 + D``, ``H[m] = C E((m-2) dt) (Ad g0 + g1)`` for ``m >= 2``; ``H[0] = 0``.  The
array ``kernels[m]`` is ``H[m]`` (index = lag in steps).

Truncation bound.  For ``m >= 2`` each mode contributes ``b * e^{-sigma t}(P cos + Q sin)`` with
``t = (m-2) dt``, so ``|H[m]_{oj}| <= sum_n |b_nj| a_no r_n^{m-2}`` with ``a_no = sqrt(P^2+Q^2)``
and ``r_n = e^{-sigma_n dt}``; summing the geometric series, the l1 norm of the omitted lags
``m > M`` is at most ``T_oj(M) = sum_n |b_nj| a_no r_n^{M-1} / (1 - r_n)``.  For any forces with
``|f_j| <= F_j`` the error of truncating after lag M is at most ``sum_j T_oj(M) F_j``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rths_bridge.modal import ModalModel

METHODS = ("zoh", "foh", "rectangle")


def check_method(method: str) -> str:
    if method not in METHODS:
        raise ValueError(f"run.method: must be one of {METHODS}, got {method!r}")
    return method


def check_dt(dt: float) -> float:
    dt = float(dt)
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"run.dt: must be > 0, got {dt!r}")
    return dt


def oscillator_exp(omega: np.ndarray, zeta: np.ndarray, t: np.ndarray) -> np.ndarray:
    """E(t) for every mode: shape t.shape + (n_modes, 2, 2)."""
    t = np.asarray(t, dtype=float)[..., None]
    sig = zeta * omega
    wd = omega * np.sqrt(1.0 - zeta**2)
    with np.errstate(under="ignore"):
        e = np.exp(-sig * t)
    c = np.cos(wd * t)
    s = np.sin(wd * t)
    E = np.empty(t.shape[:-1] + (omega.shape[0], 2, 2))
    E[..., 0, 0] = e * (c + sig / wd * s)
    E[..., 0, 1] = e * s / wd
    E[..., 1, 0] = -e * omega**2 / wd * s
    E[..., 1, 1] = e * (c - sig / wd * s)
    return E


@dataclass(frozen=True, eq=False)
class ModalDiscretization:
    """Per-mode discrete recursion ``z[k] = Ad z[k-1] + g0 u[k] + g1 u[k-1]`` (unit modal force)."""

    dt: float
    method: str
    omega: np.ndarray
    zeta: np.ndarray
    Ad: np.ndarray  # (n_modes, 2, 2)
    g0: np.ndarray  # (n_modes, 2)
    g1: np.ndarray  # (n_modes, 2)

    @property
    def w(self) -> np.ndarray:
        """State one step after a unit impulse sample: Ad g0 + g1, (n_modes, 2)."""
        return np.einsum("nab,nb->na", self.Ad, self.g0) + self.g1

    @property
    def decay(self) -> np.ndarray:
        """Spectral radius r_n = exp(-zeta omega dt) of each mode's Ad."""
        with np.errstate(under="ignore"):
            return np.exp(-self.zeta * self.omega * self.dt)


def discretize(model: ModalModel, dt: float = 1.0 / 1024, method: str = "zoh") -> ModalDiscretization:
    """Exact per-mode discretisation of a model's modes (closed form, see module docstring)."""
    return discretize_modes(model.omega, model.zeta, dt, method)


def discretize_modes(omega, zeta, dt: float = 1.0 / 1024, method: str = "zoh") -> ModalDiscretization:
    """Exact per-mode discretisation for frequencies omega (rad/s) and damping ratios zeta."""
    omega, zeta = np.asarray(omega, dtype=float), np.asarray(zeta, dtype=float)
    dt = check_dt(dt)
    check_method(method)
    sig = zeta * omega
    wd = omega * np.sqrt(1.0 - zeta**2)
    with np.errstate(under="ignore"):
        e = np.exp(-sig * dt)
    c, s = np.cos(wd * dt), np.sin(wd * dt)
    Ad = oscillator_exp(omega, zeta, np.array(dt))
    # step response (unit modal force held over dt): displacement, velocity
    step = np.stack([(1.0 - e * (c + sig / wd * s)) / omega**2, e * s / wd], axis=-1)
    if method == "zoh":
        g0, g1 = step, np.zeros_like(step)
    elif method == "foh":
        # ramp response: integral of the step response; from g1'' + 2 sig g1' + w^2 g1 = 1:
        ramp = np.stack([(dt - step[:, 1] - 2.0 * sig * step[:, 0]) / omega**2, step[:, 0]], axis=-1)
        g0 = ramp / dt
        g1 = step - g0
    else:  # rectangle
        g0 = np.zeros_like(step)
        g0[:, 1] = dt
        g1 = np.zeros_like(step)
    return ModalDiscretization(dt=dt, method=method, omega=omega, zeta=zeta, Ad=Ad, g0=g0, g1=g1)


def _output_projection(model: ModalModel):
    """(n_modes, n_out*n_in) projections of q and q' on (output, input) pairs."""
    b = model.input_shapes  # (n, n_in)
    Pq = model.output_q.T[:, :, None] * b[:, None, :]  # (n, n_out, n_in)
    Pv = model.output_qdot.T[:, :, None] * b[:, None, :]
    n = model.n_modes
    return Pq.reshape(n, -1), Pv.reshape(n, -1)


def markov_kernels(model: ModalModel, disc: ModalDiscretization, n_taps: int, outputs=None) -> np.ndarray:
    """kernels[m] = H[m] for m = 0..n_taps-1 (kernels[0] = 0): shape (n_taps, n_out, n_in)."""
    if n_taps < 2:
        raise ValueError(f"n_taps: need at least 2 (lag 0 and lag 1), got {n_taps}")
    if outputs is not None:
        model = model.select_outputs(outputs)
    n_out, n_in = model.n_outputs, model.n_inputs
    H = np.zeros((n_taps, n_out, n_in))
    if n_in == 0 or n_out == 0:
        return H
    Pq, Pv = _output_projection(model)
    H[1] = (disc.g0[:, 0] @ Pq + disc.g0[:, 1] @ Pv).reshape(n_out, n_in)
    if model.residual is not None:
        H[1] += model.residual
    w = disc.w  # (n, 2)
    x0, v0 = w[:, 0], w[:, 1]
    om, sig = disc.omega, disc.zeta * disc.omega
    wd = om * np.sqrt(1.0 - disc.zeta**2)
    cx, sx = x0, (v0 + sig * x0) / wd  # q(t) = e^{-sig t} (cx cos + sx sin)
    cv, sv = v0, -(om**2 * x0 + sig * v0) / wd  # q'(t) likewise
    chunk = max(16, 2_000_000 // max(1, model.n_modes))
    for m0 in range(2, n_taps, chunk):
        m1 = min(n_taps, m0 + chunk)
        t = ((np.arange(m0, m1) - 2) * disc.dt)[:, None]
        with np.errstate(under="ignore"):
            e = np.exp(-sig * t)
        c, s = np.cos(wd * t), np.sin(wd * t)
        zq = e * (cx * c + sx * s)
        zv = e * (cv * c + sv * s)
        H[m0:m1] = (zq @ Pq + zv @ Pv).reshape(m1 - m0, n_out, n_in)
    return H


def tail_amplitudes(model: ModalModel, disc: ModalDiscretization) -> np.ndarray:
    """(n_modes, n_out, n_in) amplitudes |b_nj| a_no of the decaying terms of H[m], m >= 2."""
    sig = disc.zeta * disc.omega
    wd = disc.omega * np.sqrt(1.0 - disc.zeta**2)
    w = disc.w
    x0, v0 = w[:, 0], w[:, 1]
    cq, cv = model.output_q, model.output_qdot  # (n_out, n)
    P = cq * x0 + cv * v0
    Q = (cq * (v0 + sig * x0) - cv * (disc.omega**2 * x0 + sig * v0)) / wd
    a = np.hypot(P, Q)  # (n_out, n)
    return a.T[:, :, None] * np.abs(model.input_shapes)[:, None, :]


def tail_bound(model: ModalModel, disc: ModalDiscretization, last_lag: int, amps: np.ndarray | None = None) -> np.ndarray:
    """(n_out, n_in) bound on sum_{m > last_lag} |H[m]| (proof in the module docstring)."""
    if last_lag < 1:
        raise ValueError("last_lag: must be >= 1")
    amps = tail_amplitudes(model, disc) if amps is None else amps
    r = disc.decay
    with np.errstate(under="ignore", divide="ignore", invalid="ignore"):
        fac = np.where(r < 1.0, r ** (last_lag - 1) / (1.0 - r), np.inf)
    fac = np.where(np.isnan(fac), 0.0, fac)
    return np.einsum("noj,n->oj", amps, fac)


@dataclass(frozen=True, eq=False)
class TruncatedKernels:
    kernels: np.ndarray  # (n_taps, n_out, n_in), kernels[m] = H[m]
    tail_bound: np.ndarray  # (n_out, n_in): l1 bound of the omitted lags
    l1_norm: np.ndarray  # (n_out, n_in): l1 norm of the kept lags
    relative_error: float  # max over pairs of tail_bound / l1_norm
    tolerance: float
    tolerance_met: bool


def _rel(tb: np.ndarray, nrm: np.ndarray) -> float:
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(nrm > 0, tb / nrm, np.where(tb > 0, np.inf, 0.0))
    return float(np.max(rel)) if rel.size else 0.0


def truncated_kernels(
    model: ModalModel, disc: ModalDiscretization, tolerance: float, max_taps: int
) -> TruncatedKernels:
    """Kernels cut after the first lag whose relative tail bound is <= tolerance (<= max_taps)."""
    if not 0 < tolerance < 1:
        raise ValueError(f"run.tolerance: must lie in (0, 1), got {tolerance}")
    max_taps = max(int(max_taps), 2)
    H = markov_kernels(model, disc, max_taps)
    if model.n_inputs == 0 or model.n_outputs == 0:
        z = np.zeros((model.n_outputs, model.n_inputs))
        return TruncatedKernels(H[:2], z, z, 0.0, tolerance, True)
    amps = tail_amplitudes(model, disc)
    cum = np.cumsum(np.abs(H), axis=0)  # cum[M] = l1 norm of lags 0..M

    def rel_at(M: int) -> float:
        return _rel(tail_bound(model, disc, M, amps), cum[M])

    lo, hi = 1, max_taps - 1
    if rel_at(hi) > tolerance:
        M = hi
    else:
        while lo < hi:  # the ratio decreases with M (tail shrinks, norm grows)
            mid = (lo + hi) // 2
            if rel_at(mid) <= tolerance:
                hi = mid
            else:
                lo = mid + 1
        M = lo
    tb = tail_bound(model, disc, M, amps)
    rel = _rel(tb, cum[M])
    return TruncatedKernels(H[: M + 1].copy(), tb, cum[M], rel, tolerance, rel <= tolerance)


def modal_response(disc: ModalDiscretization, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Modal displacements and velocities (n_steps, n_modes) for modal force samples u (n_steps, n_modes).

    Runs the exact recursion of the chosen method from rest (z[0] = g0 u[0]).
    """
    u = np.asarray(u, dtype=float)
    n_steps, n = u.shape
    q = np.empty((n_steps, n))
    v = np.empty((n_steps, n))
    a11, a12, a21, a22 = disc.Ad[:, 0, 0], disc.Ad[:, 0, 1], disc.Ad[:, 1, 0], disc.Ad[:, 1, 1]
    b0q, b0v, b1q, b1v = disc.g0[:, 0], disc.g0[:, 1], disc.g1[:, 0], disc.g1[:, 1]
    qk = b0q * u[0]
    vk = b0v * u[0]
    q[0], v[0] = qk, vk
    for k in range(1, n_steps):
        uk, up = u[k], u[k - 1]
        qn = a11 * qk + a12 * vk + b0q * uk + b1q * up
        vk = a21 * qk + a22 * vk + b0v * uk + b1v * up
        qk = qn
        q[k], v[k] = qk, vk
    return q, v


def truck_response(model: ModalModel, disc: ModalDiscretization, excitation) -> np.ndarray:
    """y_t (n_steps, n_out): the truck response on every output, same discretisation as the kernels."""
    if excitation.modal_force.shape[1] != model.n_modes:
        raise ValueError(
            f"modal_force: {excitation.modal_force.shape[1]} modes, the model has {model.n_modes}"
        )
    if abs(excitation.dt - disc.dt) > 1e-15 * disc.dt:
        raise ValueError(f"run.dt: excitation dt {excitation.dt} differs from the discretisation dt {disc.dt}")
    q, v = modal_response(disc, excitation.modal_force)
    y = q @ model.output_q.T + v @ model.output_qdot.T
    if excitation.residual_output is not None:
        if excitation.residual_output.shape[1] != model.n_outputs:
            raise ValueError("residual_output: one column per model output")
        y = y + excitation.residual_output
    return y
