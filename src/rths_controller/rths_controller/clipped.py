"""Secondary controller: over-driven / back-driven clipped-optimal (bang-bang) law.

An MR damper cannot be commanded a force, only a coil current, and it can only resist motion.
Per damper ``j``, from the primary controller's desired force ``f_des`` and the measured
load-cell force ``f_meas = f[k-1]`` (both in N, tension positive, ARCHITECTURE), the law picks
one of three actions (in the spirit of Phillips et al. 2010 and the over-driven/back-driven
clipped-optimal controller of Jiang and Christenson):

* **over-drive**: command ``max_current_A`` (7.5 A, three times the 2.5 A top of the damper
  model's fitted range) so that the amplifier drives the coil at its full voltage and the
  current, and with it the force, rises as fast as the inductance allows.  Once the measured
  coil current has reached ``hold_current_max_A`` (when ``i_meas`` is given) the command is
  ``hold_current_max_A`` instead: the damper's force does not grow beyond the fitted range
  (errata 3), and a coil charged to 7.5 A would take three times as long to discharge when
  the law later back-drives;
* **back-drive**: command ``backdrive_current_A`` (<= 0 A).  A current-loop amplifier answers a
  command below the coil current with its full reverse voltage (limited by the 75 V TVS
  clamp), discharging the coil fast; a negative command is passed on unchanged for amplifiers
  that accept it;
* **hold**: keep the current where it is, i.e. stop over- or back-driving: command the measured
  coil current ``i[k-1]`` (``DamperMeasurement.current``; with the current-loop amplifier of
  ``rths_damper`` a command equal to the coil current applies just ``R i``, so the current
  stays), clipped to ``[0, hold_current_max_A]``.  When no current measurement is passed
  (``i_meas=None``; ARCHITECTURE step 3 only promises strains and forces) it holds the *last
  level it drove the coil to*: ``hold_current_max_A`` (the 2.5 A top of the fitted range)
  after an over-drive, 0 A after a back-drive, unchanged after a hold.  Either way hold
  commands never exceed ``hold_current_max_A`` and never go below 0 A.

Truth table (``tol = hold_band * |f_des| + hold_band_N``; "same sign" means
``f_des * f_meas > 0``)::

    | f_des, f_meas                                   | action     | current command       |
    |-------------------------------------------------|------------|-----------------------|
    | |f_des| <= hold_band_N (no force wanted)         | back-drive | backdrive_current_A   |
    | opposite signs or f_meas == 0                    | back-drive | backdrive_current_A   |
    | same sign, |f_meas| <  |f_des| - tol             | over-drive | max_current_A (*)     |
    | same sign, ||f_meas| - |f_des|| <= tol           | hold       | i_meas or hold level  |
    | same sign, |f_meas| >  |f_des| + tol             | back-drive | backdrive_current_A   |

(*) ``hold_current_max_A`` once ``i_meas >= hold_current_max_A``.

The classical clipped-optimal law (Dyke et al. 1996) is the special case ``hold_band = 0``,
``hold_band_N = 0``, ``max_current_A`` = the current limit and ``backdrive_current_A = 0``:
``i = i_max H((f_des - f_meas) f_meas)``.
"""

from __future__ import annotations

import numpy as np

from .config import ControllerConfig

OVERDRIVE = 1
HOLD = 0
BACKDRIVE = -1
ACTION_NAMES = {OVERDRIVE: "over-drive", HOLD: "hold", BACKDRIVE: "back-drive"}


def clipped_action(f_des, f_meas, hold_band: float, hold_band_N: float) -> np.ndarray:
    """The action code (+1 over-drive, 0 hold, -1 back-drive) per damper (truth table above)."""
    fd = np.asarray(f_des, dtype=float)
    fm = np.asarray(f_meas, dtype=float)
    if fd.shape != fm.shape:
        raise ValueError(f"clipped-optimal: f_des shape {fd.shape} != f_meas shape {fm.shape}")
    ad = np.abs(fd)
    am = np.abs(fm)
    tol = hold_band * ad + hold_band_N
    same = fd * fm > 0
    act = np.full(fd.shape, BACKDRIVE, dtype=int)
    wanted = ad > hold_band_N
    act[wanted & same & (am < ad - tol)] = OVERDRIVE
    act[wanted & same & (np.abs(am - ad) <= tol)] = HOLD
    return act


class ClippedOptimal:
    """Per-damper over-driven/back-driven clipped-optimal law with its hold memory."""

    def __init__(self, config: ControllerConfig, n_dampers: int):
        if n_dampers < 1:
            raise ValueError(f"dampers.count: must be >= 1, got {n_dampers}")
        self.config = config
        self.n_dampers = int(n_dampers)
        self.reset()

    def reset(self) -> None:
        self.hold_level = np.zeros(self.n_dampers)  # the coil level the last drive aimed at, A
        self.last_action = np.full(self.n_dampers, BACKDRIVE, dtype=int)

    def command(self, f_des, f_meas, i_meas=None) -> np.ndarray:
        """Current commands (A) per damper for desired and measured forces (N).

        ``i_meas``: the measured coil currents of the previous step (A), used by *hold*; None
        falls back to the hold-level memory (module docstring).
        """
        c = self.config
        fd = np.asarray(f_des, dtype=float).reshape(-1)
        fm = np.asarray(f_meas, dtype=float).reshape(-1)
        if fd.shape[0] != self.n_dampers or fm.shape[0] != self.n_dampers:
            raise ValueError(
                f"clipped-optimal: expected {self.n_dampers} forces, got {fd.shape[0]} desired "
                f"and {fm.shape[0]} measured"
            )
        act = clipped_action(fd, fm, c.hold_band, c.hold_band_N)
        if i_meas is None:
            hold = self.hold_level
            over = np.full(self.n_dampers, c.max_current_A)
        else:
            im = np.asarray(i_meas, dtype=float).reshape(-1)
            if im.shape[0] != self.n_dampers:
                raise ValueError(f"clipped-optimal: expected {self.n_dampers} currents, got {im.shape[0]}")
            hold = np.clip(im, 0.0, c.hold_current_max_A)
            over = np.where(im >= c.hold_current_max_A, c.hold_current_max_A, c.max_current_A)
        i_cmd = np.where(
            act == OVERDRIVE,
            over,
            np.where(act == HOLD, hold, c.backdrive_current_A),
        )
        self.hold_level = np.where(
            act == OVERDRIVE, c.hold_current_max_A, np.where(act == BACKDRIVE, 0.0, self.hold_level)
        )
        self.last_action = act
        return i_cmd.astype(float)
