"""Displacement-controlled servo-hydraulic actuator and its delay compensation.

Model ``servo`` (parameters in :class:`rths_damper.config.ActuatorConfig`; defaults are assumed
values typical of large-scale RTHS actuators, not report data)::

    x_m(s) / x_c(s) = exp(-s T_d) wn^2 / (s^2 + 2 zeta wn s + wn^2)

T_d = 5 ms transport delay (controller, servo-valve), wn = 2 pi 20 Hz, zeta = 0.7; its
low-frequency lag is T_d + 2 zeta / wn = 16.1 ms (~16.5 steps of 1/1024 s), inside the 10-30 ms
usually reported for large actuators.  The command is first-order held (ramped) between steps by
the servo-controller; the delay is applied to the sample sequence (fractional delays by linear
interpolation between samples) and the second-order loop is discretised exactly for the ramp
input (matrix exponential of the augmented system, computed once).  Model ``ideal`` imposes the
command exactly (measured position = command, velocity = velocity command).

Compensation ``inverse`` (default): the inverse compensation of Chen and Ricles (2009).  They
model the actuator as the first-order discrete system ``G_a(z) = 1 / (alpha z - (alpha - 1))``
(low-frequency lag alpha dt) and put its inverse times one step of delay in front of it,
``G_c(z) = (alpha z - (alpha - 1)) / z``, so that ``G_c G_a = 1/z``::

    x_c[k] = alpha x_d[k] - (alpha - 1) x_d[k-1]

The one-step delay is the step of the plant itself (the command of step k is reached at the
measurement of step k), so alpha - 1 = tau / dt with tau the lag to remove, by default the model's
T_d + 2 zeta / wn (``compensation_delay_s`` overrides it, e.g. to study mis-estimated delay).
``velocity``: first-order polynomial extrapolation with the velocity command, x_d + tau v_d.
``none``: x_c = x_d.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from rths_damper.config import ActuatorConfig


class ServoActuator:
    """``n_dampers`` actuators; state: ``position`` (m) and ``velocity`` (m/s) at the step end.

    ``motion`` is the (4, n) array of rows ``prev_position, prev_velocity, position, velocity``
    (views of the same memory), the motion over the last step."""

    def __init__(self, n_dampers: int, dt: float, config: ActuatorConfig | None = None):
        self.config = cfg = config or ActuatorConfig()
        self.n = int(n_dampers)
        self.dt = float(dt)
        self.tau = cfg.tau_s
        self.alpha = 1.0 + self.tau / self.dt
        self.ideal = cfg.model == "ideal"
        wn = 2.0 * math.pi * cfg.natural_frequency_Hz
        zeta = cfg.damping_ratio
        Maug = np.zeros((4, 4))
        Maug[0, 1] = 1.0
        Maug[1, 0], Maug[1, 1], Maug[1, 2] = -wn * wn, -2.0 * zeta * wn, wn * wn
        Maug[2, 3] = 1.0 / self.dt  # u(t) = u0 + (u1 - u0) t / dt
        E = expm(Maug * self.dt)
        self._Phi = E[:2, :2].copy()
        self._Gu = E[:2, 2].copy()
        self._Gr = E[:2, 3].copy()
        D = 0.0 if self.ideal else cfg.delay_s / self.dt
        self._d_int = int(math.floor(D + 1e-12))
        self._frac = D - self._d_int
        self._buf = np.zeros((self._d_int + 2, self.n))  # ring of compensated commands x_c
        self._head = 0
        # state rows x, xdot and the two buffer samples of the delayed command at the previous
        # step end and at this one, u = (1 - frac) b1 + frac b2:
        # [x, xdot] at the step end = _G @ _Z, one product (exact discretisation above)
        # (the rows prev_position, prev_velocity, position, velocity are ``motion``)
        self._S = np.zeros((8, self.n))
        self.motion = self._S[:4]
        self._prev, self._Z = self._S[:2], self._S[2:]
        self.prev_position, self.prev_velocity = self._prev
        self.position, self.velocity = self._Z[0], self._Z[1]
        self._u_prev, self._b = self._Z[2:4], self._Z[4:6]
        f = self._frac
        self._G = np.column_stack([self._Phi, (1.0 - f) * (self._Gu - self._Gr),
                                   f * (self._Gu - self._Gr), (1.0 - f) * self._Gr, f * self._Gr])
        self._new = np.zeros((2, self.n))
        self._w = np.zeros(self.n)
        self.command = np.zeros(self.n)  # last compensated command x_c sent to the servo
        self._xd_prev = np.zeros(self.n)  # previous desired displacement (compensator state)

    def reset(self, x=0.0) -> None:
        x = np.broadcast_to(np.asarray(x, float), (self.n,))
        for a in (self._buf,):
            a[:] = x
        for a in (self.position, self.prev_position, self.command, self._u_prev, self._xd_prev):
            a[:] = x
        self.velocity[:] = 0.0
        self.prev_velocity[:] = 0.0
        self._head = 0

    def compensate(self, x_d: np.ndarray, v_d: np.ndarray, out: np.ndarray | None = None
                   ) -> np.ndarray:
        """Compensated command x_c of step k from the desired x_d[k] (and v_d[k] for ``velocity``);
        into ``out`` when given (a new array otherwise)."""
        comp = self.config.compensation
        if comp == "inverse":
            x_c = np.multiply(x_d, self.alpha, out=out)
            np.multiply(self._xd_prev, -(self.alpha - 1.0), out=self._w)
            x_c += self._w
        elif comp == "velocity":
            x_c = np.multiply(v_d, self.tau, out=out)
            x_c += x_d
        else:
            x_c = np.array(x_d, dtype=float)
            if out is not None:
                out[:] = x_c
                x_c = out
        self._xd_prev[:] = x_d
        return x_c

    def hold(self, mask: np.ndarray) -> None:
        """Hold the present position for ``mask``-ed actuators (interlock): flush their commands."""
        if not np.any(mask):
            return
        self._buf[:, mask] = self.position[mask]
        self._xd_prev[mask] = self.position[mask]

    def advance(self, x_c: np.ndarray, v_c: np.ndarray, hold: np.ndarray | None = None):
        """Send x_c (step k) and advance by dt; ``hold`` masks actuators holding their position."""
        Z = self._Z
        self._prev[:] = Z[:2]
        if hold is not None and np.any(hold):
            x_c = np.where(hold, self._buf[self._head - 1], x_c)
            v_c = np.where(hold, 0.0, v_c)
        self.command[:] = x_c
        if self.ideal:
            self.position[:] = x_c
            self.velocity[:] = v_c
            return self.position, self.velocity
        nb = self._buf.shape[0]
        self._buf[self._head] = x_c
        # delayed sample: x_c[k - d] with d = d_int + frac (linear interpolation)
        buf, b = self._buf, self._b
        b[0] = buf[(self._head - self._d_int) % nb]
        if self._frac > 0.0:
            b[1] = buf[(self._head - self._d_int - 1) % nb]
        self._head = (self._head + 1) % nb
        Z = self._Z
        np.dot(self._G, Z, out=self._new)
        Z[:2] = self._new
        self._u_prev[:] = b
        return self.position, self.velocity
