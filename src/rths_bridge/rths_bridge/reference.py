"""Direct state-space time stepping of the coupled bridge model, for verification.

Independent of :mod:`rths_bridge.kernels`: the per-mode discrete matrices come from the matrix
exponential of the augmented continuous system (``scipy.linalg.expm``), not from the closed
forms.  The time convention is the one of :mod:`rths_bridge.kernels`: the damper force ``f[k]``
returned by the callback at step ``k`` is the force at ``t_{k+1}`` and drives the state from
``t_k`` to ``t_{k+1}`` (ZOH: held over that interval; FOH: linear between ``f[k-1]`` and ``f[k]``).
The truck's modal force samples are at ``t_k``.  Per step (as ARCHITECTURE's closed loop):

1. ``y[k] = C z[k] (+ D f[k-1]) (+ truck residual)`` -- uses forces up to ``k-1``;
2. ``f[k] = force(k, y[k])`` (the dampers, e.g. a plant, a passive law, or zeros);
3. ``z[k+1] = Ad z[k] + g0 u[k+1] + g1 u[k]`` with ``u`` the total modal force.

Cost per step grows with the number of modes (O(n_modes * (n_out + n_in))).
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.linalg import expm

from rths_bridge.kernels import check_dt, check_method
from rths_bridge.modal import ModalModel
from rths_bridge.trucks import TruckExcitation


def expm_discretization(model: ModalModel, dt: float, method: str = "zoh"):
    """(Ad, g0, g1) per mode from expm of the augmented 4x4 system (for each mode)."""
    dt = check_dt(dt)
    check_method(method)
    n = model.n_modes
    Ad = np.empty((n, 2, 2))
    g0 = np.empty((n, 2))
    g1 = np.empty((n, 2))
    for i in range(n):
        w, z = model.omega[i], model.zeta[i]
        M = np.zeros((4, 4))
        M[0, 1] = 1.0
        M[1, 0] = -(w**2)
        M[1, 1] = -2 * z * w
        M[1, 2] = 1.0  # B = [0, 1]
        M[2, 3] = 1.0 / dt
        E = expm(M * dt)
        Ad[i] = E[:2, :2]
        gam = E[:2, 2]  # ZOH: integral of e^{As} B
        gb = E[:2, 3]  # FOH: response to a unit ramp over dt
        if method == "zoh":
            g0[i], g1[i] = gam, 0.0
        elif method == "foh":
            g0[i], g1[i] = gb, gam - gb
        else:
            g0[i], g1[i] = (0.0, dt), 0.0
    return Ad, g0, g1


class DirectSimulation:
    """State-space stepping of modal model + truck + damper forces."""

    def __init__(self, model: ModalModel, excitation: TruckExcitation, method: str = "zoh"):
        self.model = model
        self.excitation = excitation
        self.dt = check_dt(excitation.dt)
        self.method = method
        self.Ad, self.g0, self.g1 = expm_discretization(model, self.dt, method)
        self.C = np.hstack([model.output_q, model.output_qdot])  # (n_out, 2n)
        self.B = model.input_shapes  # (n, n_in)
        self.D = model.residual
        n = model.n_modes
        self._q = np.zeros(n)
        self._v = np.zeros(n)
        self._u_prev = np.zeros(n)
        self._f_prev = np.zeros(model.n_inputs)
        self._k = 0
        self._qv = np.zeros(2 * n)
        self._y = np.zeros(model.n_outputs)
        mf = excitation.modal_force
        # the truck sample at t_0 acts on z[0] (same convention as the kernels' truck response)
        self._q[:] = self.g0[:, 0] * mf[0]
        self._v[:] = self.g0[:, 1] * mf[0]
        self._u_prev[:] = mf[0]

    def output(self) -> np.ndarray:
        """y[k] of the current step (forces up to k-1)."""
        n = self.model.n_modes
        self._qv[:n] = self._q
        self._qv[n:] = self._v
        np.dot(self.C, self._qv, out=self._y)
        if self.D is not None:
            self._y += self.D @ self._f_prev
        r = self.excitation.residual_output
        if r is not None:
            self._y += r[self._k]
        return self._y

    def advance(self, f_k) -> None:
        """Apply the damper forces f[k] and move to step k+1."""
        k = self._k
        f_k = np.asarray(f_k, dtype=float).reshape(self.model.n_inputs)
        mf = self.excitation.modal_force
        u_next = (mf[k + 1] if k + 1 < mf.shape[0] else np.zeros(self.model.n_modes)) + self.B @ f_k
        A = self.Ad
        q, v = self._q, self._v
        qn = A[:, 0, 0] * q + A[:, 0, 1] * v + self.g0[:, 0] * u_next + self.g1[:, 0] * self._u_prev
        vn = A[:, 1, 0] * q + A[:, 1, 1] * v + self.g0[:, 1] * u_next + self.g1[:, 1] * self._u_prev
        self._q, self._v = qn, vn
        self._u_prev = u_next
        self._f_prev = f_k
        self._k = k + 1


def simulate(
    model: ModalModel,
    excitation: TruckExcitation,
    force: Callable[[int, np.ndarray], np.ndarray] | None = None,
    method: str = "zoh",
    n_steps: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Outputs y (n_steps, n_out) and forces f (n_steps, n_in) of the coupled model.

    ``force(k, y_k) -> f[k]`` closes the loop (None: no dampers acting, f = 0).
    """
    sim = DirectSimulation(model, excitation, method)
    n = excitation.n_steps if n_steps is None else int(n_steps)
    Y = np.empty((n, model.n_outputs))
    F = np.zeros((n, model.n_inputs))
    for k in range(n):
        y = sim.output()
        Y[k] = y
        if force is not None:
            fk = np.asarray(force(k, Y[k]), dtype=float)
            if not np.all(np.isfinite(fk)):
                raise ValueError(f"force: step {k} returned NaN or infinite forces")
            F[k] = fk
        sim.advance(F[k])
    return Y, F
