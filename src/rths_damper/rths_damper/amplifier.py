"""PWM servo-amplifier and MR damper coil (report section 2.2, errata 5).

Coil.  ``L(|i|) di/dt = v - R i`` with R = 4.8 ohm and the incremental inductance L(|i|) the
piecewise-linear interpolation through the measured points (5 H at 1 A, 3 H at 2 A), held
constant beyond the first and last point: positive and bounded, L in [3, 5] H by default.

Amplifier law (averaged over the PWM period, which is far shorter than L/R).  A current loop with
proportional gain K_p and a resistive feed-forward R_ff, saturating at the voltage limit::

    v = clip(R_ff i* + K_p (i* - i), -V_max, +V_max),   V_max = min(max_duty V_supply, V_TVS)

with the 80 V supply and the 75 V TVS clamp, V_max = 75 V.  With R_ff = R the steady-state
current equals the target i*.  Consequences, as on the real amplifier:

* over-drive: a target above the wanted current (up to 7.5 A) keeps v at +V_max until the
  controller lowers the target, so the current rises at the voltage-limited rate
  di/dt = (V_max - R i) / L(i), faster than the linear loop's approach to a plain target;
* back-drive: a target below the present current gives a negative (reverse) voltage, down to
  -V_max, which discharges the coil faster than its own L/R decay; a negative target keeps the
  full reverse voltage until the current crosses zero;
* disabled (interlock, safe state): the bridge stops switching; the coil current commutates into
  the TVS, v = -sign(i) V_max, until i = 0, and stays 0.

Integration.  Over each sub-step h, L is frozen at its value at the predicted mid-sub-step current
(an explicit half step with the present loop voltage; second order in h) and the update is exact
for the then linear ODE: the unsaturated solution is clipped between the two saturated (+-V_max)
solutions, which bound the true one (comparison principle; -V_max <= v <= V_max).  It is
unconditionally stable for any K_p, and never lets the current rise faster than
(V_max - R i) / L allows (with L between its values at the two ends of the sub-step).
"""

from __future__ import annotations

import numpy as np

from rths_damper.config import AmplifierConfig, CoilConfig


def inductance(current_A, coil: CoilConfig | None = None) -> np.ndarray:
    """L(|i|) in H: piecewise-linear through ``coil.inductance_points``, constant beyond them."""
    coil = coil or CoilConfig()
    pts = np.asarray(coil.inductance_points, dtype=float)
    return np.interp(np.abs(np.asarray(current_A, dtype=float)), pts[:, 0], pts[:, 1])


class AmplifierCoil:
    """Amplifier + coil of ``n_dampers`` dampers; state: the coil currents ``current`` (A)."""

    def __init__(self, n_dampers: int, dt: float, amplifier: AmplifierConfig | None = None,
                 coil: CoilConfig | None = None):
        self.amp = amplifier or AmplifierConfig()
        self.coil = coil or CoilConfig()
        self.n = int(n_dampers)
        self.dt = float(dt)
        self.h = self.dt / self.amp.substeps
        self.R = self.coil.resistance_ohm
        self.v_max = self.amp.voltage_limit_V
        self._pts = np.asarray(self.coil.inductance_points, dtype=float)
        self.current = np.zeros(self.n)
        self._i_start = np.zeros(self.n)
        self.target = np.zeros(self.n)  # current target i* of the last step (A)
        # constants and work buffers of advance()
        # the table mirrored to negative currents: np.interp(i, xp, fp) = L(|i|)
        xs, Ls = self._pts[:, 0], self._pts[:, 1]
        if xs[0] == 0.0:
            xs, Ls = np.concatenate([-xs[:0:-1], xs]), np.concatenate([Ls[:0:-1], Ls])
        else:
            xs, Ls = np.concatenate([-xs[::-1], xs]), np.concatenate([Ls[::-1], Ls])
        self._xp, self._fp = xs, Ls
        n = self.n
        kp, rff, R = self.amp.loop_gain_V_per_A, self.amp.feedforward_resistance_ohm, self.R
        i_sat = self.v_max / R
        # rows: +V_max bound (up), -V_max bound (down), linear loop, each of the form
        #   (i - B) exp(-h a / L) + B  with  B = i_sat, -i_sat, i_inf  and  a = R, R, kp + R
        # (row 3: (rff + kp) i*, the loop voltage's target part)
        self._B4 = np.zeros((4, n))
        self._B = self._B4[:3]
        self._B[0], self._B[1] = i_sat, -i_sat
        self._c2 = np.array([[(rff + kp) / (kp + R)], [rff + kp]])
        self._mh3 = np.array([[-self.h * R], [-self.h * R], [-self.h * (kp + R)]])
        self._E = np.zeros((3, n))
        self._UDL = np.zeros((3, n))
        self._fp_mid = self._fp / (0.5 * self.h)  # L / (h/2), for the mid-sub-step predictor
        self._v = np.zeros(n)
        self._w = np.zeros(n)

    def reset(self) -> None:
        self.current[:] = 0.0
        self._i_start = np.zeros(self.n)
        self.target[:] = 0.0

    # ---- command scaling --------------------------------------------------------------------
    def target_from_current(self, current_cmd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(i*, clipped mask): a current command (A, per damper) limited to +-current_limit_A."""
        lim = self.amp.current_limit_A
        t = np.minimum(np.maximum(current_cmd, -lim), lim)
        return t, t != current_cmd

    def target_from_voltage(self, voltage_cmd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(i*, clipped mask): the input signal (V, per damper) limited to [input_min_V,
        input_max_V], times gain_A_per_V, limited to +-current_limit_A."""
        amp = self.amp
        v = np.minimum(np.maximum(voltage_cmd, amp.input_min_V), amp.input_max_V)
        lim = amp.current_limit_A
        t = np.minimum(np.maximum(v * amp.gain_A_per_V, -lim), lim)
        return t, v != voltage_cmd

    # ---- dynamics ---------------------------------------------------------------------------
    def inductance(self, current_A: np.ndarray) -> np.ndarray:
        """L(|i|) in H (fast path for the two-point default)."""
        pts = self._pts
        if len(pts) == 2:
            (i0, L0), (i1, L1) = pts
            slope = (L1 - L0) / (i1 - i0)
            L = L0 + slope * (np.abs(current_A) - i0)
            return np.minimum(np.maximum(L, min(L0, L1)), max(L0, L1))
        return np.interp(np.abs(current_A), pts[:, 0], pts[:, 1])

    def advance(self, target_A: np.ndarray, enabled: np.ndarray | None = None) -> np.ndarray:
        """Advance the coil currents by dt toward ``target_A``; disabled channels discharge.

        Same scheme as :meth:`_advance_reference` (the plain form), with preallocated buffers."""
        amp = self.amp
        R, kp, vmax = self.R, amp.loop_gain_V_per_A, self.v_max
        mul, sub, mx, mn, interp = np.multiply, np.subtract, np.maximum, np.minimum, np.interp
        i = self.current  # read until overwritten by the sub-step's result
        self._i_start[:] = i
        T = self.target
        T[:] = target_A
        B, E, UDL, v, w, ffk = self._B, self._E, self._UDL, self._v, self._w, self._B4[3]
        xp = self._xp
        # i_inf = (rff + kp) / (kp + R) i* (equilibrium of the unsaturated loop), (rff + kp) i*
        mul(T, self._c2, out=self._B4[2:4])
        up, down, lin = UDL
        for _ in range(amp.substeps):
            # v = clip(rff i* + kp (i* - i)); L at the predicted mid-sub-step current
            mul(i, kp, out=v)
            sub(ffk, v, out=v)
            mx(v, -vmax, out=v)
            mn(v, vmax, out=v)
            mul(i, R, out=w)
            sub(v, w, out=w)
            w /= interp(i, xp, self._fp_mid)  # (h/2) (v - R i) / L(|i|)
            w += i
            np.divide(self._mh3, interp(w, xp, self._fp), out=E)
            np.exp(E, out=E)
            sub(i, B, out=UDL)
            UDL *= E
            UDL += B
            mx(lin, down, out=lin)
            if enabled is not None:
                mn(lin, up, out=lin)
                off = np.where(i > 0.0, np.maximum(down, 0.0), np.minimum(up, 0.0))
                i[:] = np.where(enabled, lin, off)
            else:
                mn(lin, up, out=i)
        return self.current

    def _advance_reference(self, target_A: np.ndarray, enabled: np.ndarray | None = None
                           ) -> np.ndarray:
        """:meth:`advance` in its plain form (kept as the readable statement of the scheme)."""
        amp = self.amp
        R, h = self.R, self.h
        kp, rff = amp.loop_gain_V_per_A, amp.feedforward_resistance_ohm
        i = self.current
        i_start = i.copy()
        i_sat = self.v_max / R
        i_inf = ((rff + kp) / (kp + R)) * target_A  # equilibrium of the unsaturated loop
        vmax = self.v_max
        for _ in range(amp.substeps):
            # L at the predicted mid-sub-step current (explicit half step with the loop voltage)
            v = np.minimum(np.maximum(rff * target_A + kp * (target_A - i), -vmax), vmax)
            L0 = self.inductance(i)
            mh_over_L = -h / self.inductance(i + (0.5 * h) * (v - R * i) / L0)
            e_r = np.exp(R * mh_over_L)
            up = (i - i_sat) * e_r + i_sat  # v = +V_max throughout the sub-step
            down = (i + i_sat) * e_r - i_sat  # v = -V_max throughout the sub-step
            lin = (i - i_inf) * np.exp((kp + R) * mh_over_L) + i_inf
            new = np.minimum(np.maximum(lin, down), up)
            if enabled is not None:
                off = np.where(i > 0.0, np.maximum(down, 0.0), np.minimum(up, 0.0))
                new = np.where(enabled, new, off)
            i = new
        self._i_start = i_start
        self.current[:] = i
        self.target[:] = target_A
        return self.current

    @property
    def voltage(self) -> np.ndarray:
        """Step-average coil voltage of the last step (V), from  int L di = int (v - R i) dt
        with the mid-step L (approximate; for inspection)."""
        i0, i1 = self._i_start, self.current
        L_mid = self.inductance(0.5 * (i0 + i1))
        return L_mid * (i1 - i0) / self.dt + self.R * 0.5 * (i0 + i1)
