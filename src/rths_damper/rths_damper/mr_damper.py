"""Hyperbolic-tangent model of the 200 kN MR damper: report eq. (10) with Table 1, in SI.

Model (docs/damper.md, "Force equation").  An internal mass m0 (state x0, x0dot) is tied to the
damper rod motion x (elongation, m) through a spring k1 and dashpot c1, and to the housing through
a spring k0 (accumulator), a dashpot c0 and a smooth Coulomb element f0 tanh(x0dot / Vref)::

    m0 x0ddot = k1 (x - x0) + c1 (xdot - x0dot) - k0 x0 - c0 x0dot - f0 tanh(x0dot / Vref)

which is eq. (10) row by row.  The rod force, i.e. the load-cell force with tension positive, is
the force carried by the (k1, c1) element::

    f = k1 (x - x0) + c1 (xdot - x0dot)
      = m0 x0ddot + k0 x0 + c0 x0dot + f0 tanh(x0dot / Vref)

(elongating the damper, xdot > 0, gives tension f > 0: the damper resists the motion, and
``oint f dx > 0`` is the energy it dissipates).

Units (errata 1).  Table 1 is in kN, mm, s.  The conversions, applied once in
:data:`TABLE1` below:

    1 kN/mm      = 1e3 N / 1e-3 m     = 1e6 N/m         (k0, k1)
    1 kN*s/mm    = 1e6 N*s/m                            (c0, c1)
    1 kN*s^2/mm  = 1e6 N*s^2/m = 1e6 kg                 (m0, read as kN*s^2/mm; see below)
    1 kN         = 1e3 N                                (f0)
    1 mm/s       = 1e-3 m/s                             (Vref)

Table 1 labels m0 "kg", but eq. (10) divides forces in kN by m0 and yields accelerations in
mm/s^2 only if m0 is in kN*s^2/mm.  Read as kg the internal mode sqrt(k1/m0) would sit near
17.7 kHz (1.1e5 rad/s), far beyond what 1024 Hz data can identify; read as kN*s^2/mm it is
m0 = 4850 kg at 0 A and the mode is a heavily damped ~16 Hz one.  ``m0_unit="kg"`` is kept as an
option for comparison only.

Current (errata 3).  The polynomials are evaluated at the coil's actual |current| clipped to the
fitted range [current_min_A, current_max_A] = [0, 2.5] A; never at the amplifier command.

Integration (errata 4).  With |tanh'| = 1 near x0dot = 0 the term f0 / (Vref m0) makes eq. (10)
stiff: eigenvalue times the 1/1024 s step ~2 at 0 A and ~9 at 2.5 A.  The default scheme is the
two-stage L-stable Rosenbrock method ROS2 (Verwer et al. 1999, gamma = 1 + 1/sqrt(2)) with the
exact 2x2 Jacobian solved in closed form, over ``substeps`` sub-steps of each outer step; the rod
motion inside a step is the cubic Hermite interpolant of the actuator's (x, xdot) at the step's
ends.  Explicit ``rk4`` and ``forward-euler`` are kept to reproduce errata 4 in tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rths_damper.config import DamperConfig

# Table 1, verbatim: name -> (coefficients of i^4, i^3, i^2, i^1, i^0; printed multiplier;
# report unit; SI factor of the report unit).  The SI polynomial is coeffs * multiplier * factor.
TABLE1: dict[str, tuple[tuple[float, ...], float, str, float]] = {
    "k0": ((0.10, -1.00, 1.30, 2.30, 6.20), 1e-4, "kN/mm", 1e6),
    "k1": ((-0.24, 2.38, -8.07, 11.06, 60.0), 1.0, "kN/mm", 1e6),
    "c0": ((-0.98, 9.33, -29.96, 35.80, 12.64), 1e-2, "kN*s/mm", 1e6),
    "c1": ((0.62, -6.73, 26.69, -46.06, 35.67), 1e-2, "kN*s/mm", 1e6),
    "m0": ((0.16, -1.62, 5.48, -7.05, 4.85), 1e-3, "kN*s^2/mm", 1e6),
    "f0": ((2.24, -15.12, 4.12, 139.34, 7.5), 1.0, "kN", 1e3),
    "Vref": ((-0.11, 1.23, -5.57, 11.79, 0.76), 1.0, "mm/s", 1e-3),
}
PARAM_NAMES = ("k0", "k1", "c0", "c1", "m0", "f0", "Vref")
SI_UNITS = {"k0": "N/m", "k1": "N/m", "c0": "N*s/m", "c1": "N*s/m", "m0": "kg", "f0": "N",
            "Vref": "m/s"}


def si_coefficients(m0_unit: str = "kN*s^2/mm") -> np.ndarray:
    """(7, 5) array: SI polynomial coefficients (rows PARAM_NAMES; columns i^0..i^4)."""
    rows = []
    for name in PARAM_NAMES:
        coeffs, mult, _unit, factor = TABLE1[name]
        if name == "m0" and m0_unit == "kg":
            factor = 1.0  # literal Table 1 label (comparison only, see module docstring)
        rows.append([c * mult * factor for c in reversed(coeffs)])
    return np.array(rows, dtype=float)


@dataclass(frozen=True)
class TanhParameters:
    """Eq. (10) parameters in SI, arrays over dampers j."""

    k0: np.ndarray
    k1: np.ndarray
    c0: np.ndarray
    c1: np.ndarray
    m0: np.ndarray
    f0: np.ndarray
    Vref: np.ndarray


def table1_parameters(current_A, config: DamperConfig | None = None) -> TanhParameters:
    """Table 1 in SI at the coil current(s) ``current_A`` (|i| clipped to the fitted range)."""
    config = config or DamperConfig()
    i = np.clip(np.abs(np.asarray(current_A, dtype=float)), config.current_min_A,
                config.current_max_A)
    P = si_coefficients(config.m0_unit)
    powers = i[..., None] ** np.arange(5)
    vals = powers @ P.T
    return TanhParameters(*(vals[..., r] for r in range(7)))


def _hermite_weights(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cubic Hermite basis (h00, h10, h01, h11) and its first and second derivatives at s."""
    s2, s3 = s * s, s * s * s
    w = np.stack([2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2], axis=1)
    dw = np.stack([6 * s2 - 6 * s, 3 * s2 - 4 * s + 1, -6 * s2 + 6 * s, 3 * s2 - 2 * s], axis=1)
    ddw = np.stack([12 * s - 6, 6 * s - 4, -12 * s + 6, 6 * s - 2], axis=1)
    return w, dw, ddw


class TanhDamper:
    """State and integrator of eq. (10) for ``n_dampers`` dampers, advanced one outer step at a time.

    ``advance(xa, va, xb, vb, current_A)`` integrates from the rod motion (x, xdot) = (xa, va) at
    the start of the step to (xb, vb) at its end (cubic Hermite in between), with the parameters of
    ``current_A`` (held over the step), and returns the rod force at the end of the step (N).
    """

    _GAMMA = 1.0 + 1.0 / math.sqrt(2.0)  # ROS2

    def __init__(self, n_dampers: int, dt: float, config: DamperConfig | None = None):
        if n_dampers < 1:
            raise ValueError(f"n_dampers: must be >= 1, got {n_dampers}")
        if not dt > 0:
            raise ValueError(f"dt: must be > 0, got {dt}")
        self.config = config or DamperConfig()
        self.n = int(n_dampers)
        self.dt = float(dt)
        ns = self.config.substeps
        self.h = self.dt / ns
        # motion at 2*ns+1 equally spaced points of the step (even ones are the sub-step nodes)
        w, dw, ddw = _hermite_weights(np.linspace(0.0, 1.0, 2 * ns + 1))
        scale = np.array([1.0, self.dt, 1.0, self.dt])
        self._np = 2 * ns + 1
        # x, xdot, xddot at those points = W_all @ [x_a, xdot_a, x_b, xdot_b]
        self._Wall = np.vstack([w * scale, dw * scale / self.dt, ddw * scale / self.dt**2])
        self._motion = np.zeros((4, self.n))
        # polynomial rows in the order the integrator uses them:
        #   K = k0 + k1, C = c0 + c1, f0, k1, c1, m0, Vref   (SI; columns i^0..i^4)
        P = si_coefficients(self.config.m0_unit)
        r = {name: P[j] for j, name in enumerate(PARAM_NAMES)}
        self._coefR = np.array([r["k0"] + r["k1"], r["c0"] + r["c1"], r["f0"], r["k1"], r["c1"],
                                r["m0"], r["Vref"]])
        self._powc = np.arange(5)[:, None]
        self.x0 = np.zeros(self.n)
        self.v0 = np.zeros(self.n)
        self.force = np.zeros(self.n)
        if self.config.scheme == "ros2":
            self._init_ros2()

    def _init_ros2(self) -> None:
        """Constants and work buffers of the ROS2 step path (:meth:`advance_stacked`).

        The scheme is the one of the plain loop in :meth:`_advance_generic`, with the stage
        algebra folded (same arithmetic up to round-off) and every array preallocated: with kx = v0 + g kv, xs = x0 + h kx,
        vs = v0 + h kv and rx = vs - 2 kx eliminated, one sub-step is::

            D   = 1 + g (g a + b + q/Vref) - g q/Vref tanh^2(v0/Vref)       (det of W)
            kv  = (U1 - a x0 - (b + g a) v0 - q tanh(v0/Vref)) / D
            kv2 = (U2 - a x0 - (a (h - g) + b) v0 - (2 a g (h - g) + b h + 2) kv
                   - q tanh((v0 + h kv)/Vref)) / D
            x0 += h v0 + h/2 (g + h) kv + h/2 g kv2,   v0 += 3h/2 kv + h/2 kv2
        """
        n, ns, h = self.n, self.config.substeps, self.h
        g = self._GAMMA * h
        # forcing at the sub-step nodes from the (x, xdot, xddot) rows of _Wall:
        #   U1[m] = k1/m0 (x + g xdot)[2m] + c1/m0 (xdot + g xddot)[2m]
        #   U2[m] = k1/m0 (x[2m+2] - g xdot[2m]) + c1/m0 (xdot[2m+2] - g xddot[2m])
        npt = self._np
        Wx, Wv, Wa = self._Wall[:npt], self._Wall[npt:2 * npt], self._Wall[2 * npt:]
        rows = []
        for m in range(ns):
            j0, j2 = 2 * m, 2 * m + 2
            rows += [Wx[j0] + g * Wv[j0], Wv[j0] + g * Wa[j0],
                     Wx[j2] - g * Wv[j0], Wv[j2] - g * Wa[j0]]
        # U = _Wq @ [k1/m0 * motion; c1/m0 * motion]  (rows U1[0], U2[0], U1[1], U2[1], ...)
        self._Wq = np.array([np.concatenate([rows[2 * r], rows[2 * r + 1]])
                             for r in range(2 * ns)])
        self._QM = np.zeros((2, 4, n))
        self._QM8 = self._QM.reshape(8, n)
        self._U = np.zeros((2 * ns, n))
        self._Urows = [(self._U[2 * m], self._U[2 * m + 1]) for m in range(ns)]
        self._pow = np.ones((5, n))  # i^0 .. i^4
        # P rows: K, C, k1, c1, f0, m0, Vref (SI)
        self._coefF = self._coefR[[0, 1, 3, 4, 2, 5, 6]]
        self._P = np.zeros((7, n))
        # Q rows: a = K/m0, b = C/m0, k1/m0, c1/m0, q = f0/m0, 1, q/Vref, 1/Vref
        self._Q = np.ones((8, n))
        self._Q34 = self._Q[2:4].reshape(2, 1, n)
        # per-step coefficients, rows of _Lc @ Q:
        #   0 c0 = 1 + g (g a + b + q/Vref),  1 e = g q/Vref,  2 h/Vref,
        #   3:6 C1 = (q, a, bga = b + g a)                           times (th, x0, v0),
        #   6:10 C2 = (a, beta = a (h - g) + b, delta = 2 a g (h - g) + b h + 2, q)
        #                                                           times (x0, v0, kv, th2)
        L = np.zeros((10, 8))
        L[0, [0, 1, 6, 5]] = g * g, g, g, 1.0
        L[1, 6] = g
        L[2, 7] = h
        L[3, 4] = 1.0
        L[4, 0] = 1.0
        L[5, [0, 1]] = g, 1.0
        L[6, 0] = 1.0
        L[7, [0, 1]] = h - g, 1.0
        L[8, [0, 1, 5]] = 2.0 * g * (h - g), h, 2.0
        L[9, 4] = 1.0
        self._Lc = L
        self._coef = np.zeros((10, n))
        c = self._coef
        self._cviews = (c[0], c[1], c[2], c[3:6], c[6:10])
        # state-and-stage rows: th, x0, v0, kv, th2, kv2
        self._Z = np.zeros((6, n))
        Z = self._Z
        self._Pr = np.zeros((4, n))
        hh = 0.5 * h
        # [x0, v0] += Cm @ [v0, kv, th2, kv2]
        self._Cm = np.array([[h, hh * (g + h), 0.0, hh * g], [0.0, 3.0 * hh, 0.0, hh]])
        self._T2 = np.zeros((2, n))
        self._w0 = np.zeros(n)
        self._w = np.zeros(n)
        self._D = np.zeros(n)
        self.x0, self.v0 = Z[1], Z[2]  # the state lives in the stage rows (views)
        self._views = (Z[0], Z[1:3], Z[2], Z[3], Z[4], Z[5], Z[0:3], Z[1:5], Z[2:6],
                       self._Pr[:3], self._Pr[:4])

    def reset(self, x=None, current_A=None) -> None:
        """Rest at rod position ``x`` (default 0): x0 at its static equilibrium, x0dot = 0."""
        self.v0[:] = 0.0
        if x is None:
            self.x0[:] = 0.0
            self.force[:] = 0.0
            return
        p = self.parameters(np.zeros(self.n) if current_A is None else current_A)
        x = np.broadcast_to(np.asarray(x, float), (self.n,))
        self.x0[:] = p.k1 * x / (p.k0 + p.k1)
        self.force[:] = p.k1 * (x - self.x0)

    def parameters(self, current_A) -> TanhParameters:
        return table1_parameters(np.broadcast_to(np.asarray(current_A, float), (self.n,)),
                                 self.config)

    def advance(self, xa, va, xb, vb, current_A) -> np.ndarray:
        """Integrate one outer step; return the rod force at its end (N, tension positive)."""
        if self.config.scheme == "ros2":
            return self._advance_ros2(xa, va, xb, vb, current_A)
        return self._advance_generic(xa, va, xb, vb, current_A)

    def _advance_ros2(self, xa, va, xb, vb, current_A) -> np.ndarray:
        """ROS2 step (scheme of :meth:`_init_ros2`) from separate motion arrays."""
        M = self._motion
        M[0], M[1], M[2], M[3] = xa, va, xb, vb
        return self.advance_stacked(M, current_A)

    def advance_stacked(self, motion: np.ndarray, current_A) -> np.ndarray:
        """:meth:`advance` with the rod motion as one (4, n) array (rows xa, va, xb, vb)."""
        cfg = self.config
        if cfg.scheme != "ros2":
            return self._advance_generic(*motion, current_A)
        M = motion
        pw = self._pow
        i = pw[1]
        np.abs(current_A, out=i)
        if cfg.current_min_A > 0.0:  # (max(|i|, 0) = |i|)
            np.maximum(i, cfg.current_min_A, out=i)
        np.minimum(i, cfg.current_max_A, out=i)
        np.multiply(i, i, out=pw[2])
        np.multiply(pw[2], i, out=pw[3])
        np.multiply(pw[2], pw[2], out=pw[4])
        P, Q = self._P, self._Q
        np.dot(self._coefF, pw, out=P)
        np.divide(P[:5], P[5], out=Q[:5])
        np.divide(Q[4:6], P[6], out=Q[6:8])
        ivr = Q[7]
        np.dot(self._Lc, Q, out=self._coef)
        c0, e, hivr, C1, C2 = self._cviews
        np.multiply(self._Q34, M, out=self._QM)
        np.dot(self._Wq, self._QM8, out=self._U)
        th, S, v0, kv, th2, kv2, Z1, Z2, Zm, Pr3, Pr4 = self._views
        w0, w, D, T2, Cm = self._w0, self._w, self._D, self._T2, self._Cm
        mul, sub, div, tanh, red, dot = (np.multiply, np.subtract, np.divide, np.tanh,
                                         np.add.reduce, np.dot)
        for U1, U2 in self._Urows:
            mul(v0, ivr, out=w0)
            tanh(w0, out=th)
            mul(th, th, out=w)
            mul(w, e, out=w)
            sub(c0, w, out=D)
            mul(C1, Z1, out=Pr3)
            red(Pr3, axis=0, out=w)
            sub(U1, w, out=w)
            div(w, D, out=kv)
            mul(kv, hivr, out=w)
            w += w0
            tanh(w, out=th2)
            mul(C2, Z2, out=Pr4)
            red(Pr4, axis=0, out=w)
            sub(U2, w, out=w)
            div(w, D, out=kv2)
            dot(Cm, Zm, out=T2)
            S += T2
        sub(M[2:4], S, out=T2)  # f = k1 (x - x0) + c1 (xdot - x0dot)
        T2 *= P[2:4]
        np.add(T2[0], T2[1], out=self.force)
        return self.force

    def _advance_generic(self, xa, va, xb, vb, current_A) -> np.ndarray:
        """Integrate one outer step, any scheme (plain loop; ROS2 here is the reference form)."""
        cfg = self.config
        M = self._motion
        M[0], M[1], M[2], M[3] = xa, va, xb, vb
        XVA = self._Wall @ M  # (3 (2ns+1), n)
        npt = self._np
        X, V, A = XVA[:npt], XVA[npt:2 * npt], XVA[2 * npt:]
        i = np.minimum(np.maximum(np.abs(current_A), cfg.current_min_A), cfg.current_max_A)
        P = self._coefR @ (i ** self._powc)  # (7, n): K, C, f0, k1, c1, m0, Vref
        inv_m = 1.0 / P[5]
        Q = P[:5] * inv_m  # a = K/m0, b = C/m0, q = f0/m0, k1/m0, c1/m0
        a, b, q = Q[0], Q[1], Q[2]
        ivr = 1.0 / P[6]
        U = Q[3] * X + Q[4] * V  # forcing (k1 x + c1 xdot) / m0 at the 2ns+1 points
        scheme = self.config.scheme
        ns = self.config.substeps
        h = self.h
        x0, v0 = self.x0, self.v0
        if scheme == "ros2":
            # W = I - g J = [[1, -g], [g a, 1 + g bj]];  W k = r  solved as
            #   kv = (r_v - g a r_x) / (1 + g bj + g^2 a),  kx = r_x + g kv
            g = self._GAMMA * h
            gUt = g * (Q[3] * V[0:-1:2] + Q[4] * A[0:-1:2])  # g d(forcing)/dt
            U1 = U[0:-1:2] + gUt  # stage-1 forcing incl. the time-derivative term
            U2 = U[2::2] - gUt  # stage-2 forcing
            ga = g * a
            gga_1 = 1.0 + g * ga
            gb = g * b
            gqv = g * ivr * q
            hh = 0.5 * h
            for m in range(ns):
                th = np.tanh(v0 * ivr)
                gbj = gb + gqv * (1.0 - th * th)
                idet = 1.0 / (gga_1 + gbj)
                rv = U1[m] - a * x0 - b * v0 - q * th
                kv = (rv - ga * v0) * idet
                kx = v0 + g * kv
                xs = x0 + h * kx
                vs = v0 + h * kv
                rx = vs - 2.0 * kx
                rv = U2[m] - a * xs - b * vs - q * np.tanh(vs * ivr) - 2.0 * kv
                kv2 = (rv - ga * rx) * idet
                kx2 = rx + g * kv2
                x0 = x0 + hh * (3.0 * kx + kx2)
                v0 = v0 + hh * (3.0 * kv + kv2)
        elif scheme == "backward-euler":
            for m in range(ns):
                u = U[2 * m + 2]
                v = v0.copy()
                c_lin = 1.0 + h * (a * h + b)
                for _ in range(8):  # Newton on the scalar residual (monotone in v)
                    th = np.tanh(v * ivr)
                    r = v - v0 - h * (u - a * (x0 + h * v) - b * v - q * th)
                    v = v - r / (c_lin + h * q * ivr * (1.0 - th * th))
                x0 = x0 + h * v
                v0 = v
        elif scheme == "rk4":
            def acc(j, x, v):
                return U[j] - a * x - b * v - q * np.tanh(v * ivr)

            for m in range(ns):
                j0, j1, j2 = 2 * m, 2 * m + 1, 2 * m + 2
                ax1, av1 = v0, acc(j0, x0, v0)
                ax2, av2 = v0 + 0.5 * h * av1, acc(j1, x0 + 0.5 * h * ax1, v0 + 0.5 * h * av1)
                ax3, av3 = v0 + 0.5 * h * av2, acc(j1, x0 + 0.5 * h * ax2, v0 + 0.5 * h * av2)
                ax4, av4 = v0 + h * av3, acc(j2, x0 + h * ax3, v0 + h * av3)
                x0 = x0 + h / 6.0 * (ax1 + 2 * ax2 + 2 * ax3 + ax4)
                v0 = v0 + h / 6.0 * (av1 + 2 * av2 + 2 * av3 + av4)
        elif scheme == "forward-euler":
            for m in range(ns):
                acc = U[2 * m] - a * x0 - b * v0 - q * np.tanh(v0 * ivr)
                x0, v0 = x0 + h * v0, v0 + h * acc
        else:  # pragma: no cover - validated by DamperConfig
            raise ValueError(f"plant.damper.scheme: unknown {scheme!r}")
        self.x0[:] = x0
        self.v0[:] = v0
        np.multiply(P[3], X[-1] - x0, out=self.force)  # f = k1 (x - x0) + c1 (xdot - x0dot)
        self.force += P[4] * (V[-1] - v0)
        return self.force


def damper_force_from_motion(x, xdot, current_A, dt: float, config: DamperConfig | None = None,
                             ) -> np.ndarray:
    """Stand-alone characterisation: damper force (N) along a sampled rod motion.

    ``x``, ``xdot``: (n_steps,) or (n_steps, n) rod elongation (m) and rate (m/s) at t_k = k dt;
    ``current_A``: scalar, (n_steps,) or (n_steps, n) coil current (A) held over each step (the
    value at step k is used on [t_{k-1}, t_k]).  The damper starts at rest at x[0].  Returns
    forces of the same shape as ``x`` (force[0] is the static force at x[0]).
    """
    x = np.asarray(x, dtype=float)
    xdot = np.asarray(xdot, dtype=float)
    if x.shape != xdot.shape:
        raise ValueError(f"xdot: shape {xdot.shape} differs from x {x.shape}")
    squeeze = x.ndim == 1
    X = x[:, None] if squeeze else x
    Xd = xdot[:, None] if squeeze else xdot
    n_steps, n = X.shape
    cur = np.broadcast_to(np.asarray(current_A, float).reshape(
        (-1, 1) if np.ndim(current_A) == 1 and squeeze else np.shape(current_A)), (n_steps, n))
    d = TanhDamper(n, dt, config)
    d.reset(X[0], cur[0])
    out = np.empty((n_steps, n))
    out[0] = d.force
    for k in range(1, n_steps):
        out[k] = d.advance(X[k - 1], Xd[k - 1], X[k], Xd[k], cur[k])
    return out[:, 0] if squeeze else out
