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

try:  # the ufunc behind np.clip, without np.clip's Python-level wrapper (same results)
    from numpy._core.umath import clip as _clip
except ImportError:  # pragma: no cover - other numpy layouts
    _clip = np.clip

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


# The vectorised command (ClippedOptimal.command) evaluates, per damper j, the five conditions of
# the truth table as written in clipped_action (same expressions, same floating-point operations):
#   bit 0: f_des * f_meas > 0          bit 1: |f_des| > hold_band_N      bit 2: |f_meas| < |f_des| - tol
#   bit 3: ||f_meas| - |f_des|| <= tol bit 4: i_meas >= hold_current_max_A
# Each bit is one byte of an int64 (a (n, 8) bool buffer viewed as int64); the remainder of that
# int64 modulo _CODE_MOD (the smallest modulus that keeps the 32 byte patterns apart) indexes a
# table of the case: back-drive, hold, over-drive at max_current_A, over-drive at
# hold_current_max_A.  The case picks the command and the new hold level from per-damper tables
# (one fancy index each), so one step is a fixed sequence of about twenty small numpy calls and
# no Python loop over dampers.
_N_BITS = 5
_CASE_BACK, _CASE_HOLD, _CASE_OVER, _CASE_OVER_TOP = 0, 1, 2, 3
_CASE_ACTION = np.array([BACKDRIVE, HOLD, OVERDRIVE, OVERDRIVE], dtype=int)


def _patterns():
    for code in range(1 << _N_BITS):
        bits = [(code >> b) & 1 for b in range(_N_BITS)]
        yield bits, sum(bit << (8 * b) for b, bit in enumerate(bits))


def _code_modulus() -> int:
    values = [v for _, v in _patterns()]
    m = 1 << _N_BITS
    while len({v % m for v in values}) < len(values):
        m += 1
    return m


_CODE_MOD = _code_modulus()


def _case_table(with_current: bool) -> np.ndarray:
    """Case (0..3) per remainder: the if/elif order of ``clipped_action`` (hold wins over over-drive)."""
    table = np.zeros(_CODE_MOD, dtype=np.intp)
    for (same, wanted, over, hold, top), v in _patterns():
        if not (same and wanted):
            case = _CASE_BACK
        elif hold:
            case = _CASE_HOLD
        elif over:
            case = _CASE_OVER_TOP if (with_current and top) else _CASE_OVER
        else:
            case = _CASE_BACK
        table[v % _CODE_MOD] = case
    return table


_CASES_WITH_CURRENT = _case_table(True)
_CASES_WITHOUT_CURRENT = _case_table(False)


class ClippedOptimal:
    """Per-damper over-driven/back-driven clipped-optimal law with its hold memory.

    ``command`` gives exactly the commands of the truth table (module docstring; the action is
    ``clipped_action``'s), vectorised over the dampers with preallocated buffers.
    """

    def __init__(self, config: ControllerConfig, n_dampers: int):
        if n_dampers < 1:
            raise ValueError(f"dampers.count: must be >= 1, got {n_dampers}")
        self.config = config
        self.n_dampers = n = int(n_dampers)
        c = config
        # constants as 0-d arrays (cheaper ufunc operands than Python floats; same values)
        self._band = np.array(float(c.hold_band))
        self._band_N = np.array(float(c.hold_band_N))
        self._top = np.array(float(c.hold_current_max_A))
        self._zero = np.array(0.0)
        # work rows (one (10, n) buffer laid out so that strided row views pair up operands):
        #   0: 0   2: p = f_des f_meas   3: band_N   4: tol   5: |f_des|   6: |f_meas|
        #   8: |f_des| - tol   9: ||f_meas| - |f_des||          (rows 1 and 7 unused)
        # rows (2, 5, 8) > rows (0, 3, 6) gives bits 0, 1, 2 in one np.greater, and
        # rows (5, 6) - rows (4, 5) gives rows (8, 9) in one np.subtract
        self._work = W = np.zeros((10, n))
        W[3] = c.hold_band_N
        self._gt_lhs, self._gt_rhs = W[2:9:3], W[0:7:3]
        self._sub_lhs, self._sub_rhs, self._sub_out = W[5:7], W[4:6], W[8:10]
        self._p, self._tol, self._ad, self._am, self._dabs = W[2], W[4], W[5], W[6], W[9]
        self._bits = np.zeros((n, 8), dtype=bool)
        self._bits_gt = self._bits[:, 0:3].T  # bits 0..2 (one np.greater)
        self._bit_hold = self._bits[:, 3]
        self._bit_top = self._bits[:, 4]
        self._code64 = self._bits.view(np.int64)[:, 0]
        self._code = np.empty(n, dtype=np.intp)
        self._flat = np.empty(n, dtype=np.intp)
        self._row = 4 * np.arange(n, dtype=np.intp)  # flat offset of damper j in the (n, 4) tables
        # command per case: back-drive, hold (source written per step), max, top
        self._cmd = np.empty((n, 4))
        self._cmd[:, _CASE_BACK] = c.backdrive_current_A
        self._cmd[:, _CASE_OVER] = c.max_current_A
        self._cmd[:, _CASE_OVER_TOP] = c.hold_current_max_A
        self._cmd_flat = self._cmd.reshape(-1)
        self._cmd_hold = self._cmd[:, _CASE_HOLD]
        # hold level after the step per case: 0, unchanged (the memory itself), top, top
        self._level = np.empty((n, 4))
        self._level[:, _CASE_BACK] = 0.0
        self._level[:, _CASE_OVER] = c.hold_current_max_A
        self._level[:, _CASE_OVER_TOP] = c.hold_current_max_A
        self._level_flat = self._level.reshape(-1)
        self._level_now = self._level[:, _CASE_HOLD]
        self.reset()

    @property
    def hold_level(self) -> np.ndarray:
        """The coil level (A) the last drive aimed at, per damper (the no-``i_meas`` hold)."""
        return self._level_now.copy()

    def reset(self) -> None:
        self._level_now[:] = 0.0
        self.last_action = np.full(self.n_dampers, BACKDRIVE, dtype=int)

    def command(self, f_des, f_meas, i_meas=None) -> np.ndarray:
        """Current commands (A) per damper for desired and measured forces (N).

        ``i_meas``: the measured coil currents of the previous step (A), used by *hold*; None
        falls back to the hold-level memory (module docstring).
        """
        n = self.n_dampers
        fd = np.asarray(f_des, dtype=float).reshape(-1)
        fm = np.asarray(f_meas, dtype=float).reshape(-1)
        if fd.shape[0] != n or fm.shape[0] != n:
            raise ValueError(
                f"clipped-optimal: expected {n} forces, got {fd.shape[0]} desired "
                f"and {fm.shape[0]} measured"
            )
        im = None
        if i_meas is not None:
            im = np.asarray(i_meas, dtype=float).reshape(-1)
            if im.shape[0] != n:
                raise ValueError(f"clipped-optimal: expected {n} currents, got {im.shape[0]}")
        return self._command(fd, fm, im)

    def _command(self, fd: np.ndarray, fm: np.ndarray, im) -> np.ndarray:
        """``command`` on float arrays of the right length (no checks)."""
        ad, tol, dabs = self._ad, self._tol, self._dabs
        np.multiply(fd, fm, out=self._p)  # same sign: f_des f_meas > 0
        np.abs(fd, out=ad)
        np.abs(fm, out=self._am)
        np.multiply(ad, self._band, out=tol)
        np.add(tol, self._band_N, out=tol)  # tol = hold_band |f_des| + hold_band_N
        np.subtract(self._sub_lhs, self._sub_rhs, out=self._sub_out)  # |f_des| - tol, |f_meas| - |f_des|
        np.greater(self._gt_lhs, self._gt_rhs, out=self._bits_gt)  # bits 0, 1, 2
        np.abs(dabs, out=dabs)
        np.less_equal(dabs, tol, out=self._bit_hold)  # bit 3
        if im is None:
            cases = _CASES_WITHOUT_CURRENT
            self._cmd_hold[:] = self._level_now
        else:
            cases = _CASES_WITH_CURRENT
            np.greater_equal(im, self._top, out=self._bit_top)
            _clip(im, self._zero, self._top, out=self._cmd_hold)
        code = self._code
        np.remainder(self._code64, _CODE_MOD, out=code)
        case = cases[code]
        flat = self._flat
        np.add(case, self._row, out=flat)
        i_cmd = self._cmd_flat[flat]
        self._level_now[:] = self._level_flat[flat]
        self.last_action = _CASE_ACTION[case]
        return i_cmd
