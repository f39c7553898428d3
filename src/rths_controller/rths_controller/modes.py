"""Control modes and the one controller object the off-line loop and the ROS node both call.

``make_controller(mode, config, bridge_model, n_dampers, dt)`` returns a :class:`Controller`
whose ``step(k, strains, f_prev) -> currents`` (A, one per damper ``j``) is ARCHITECTURE step 3:
from the sensor strains ``y[k]`` (``strain.ctrl0..2``, m/m) and the measured damper forces
``f[k-1]`` (N, tension positive; zeros at ``k = 0``) the current command of step ``k``.

Modes (report section 2.3):

* ``uncontrolled``: the bridge without dampers.  ``connected`` is False: the closed loop does not
  step a plant and feeds zero forces to the bridge; ``step`` returns zeros (no current).
* ``passive-off``: constant ``passive_off_current_A`` (0 A) for the whole event.
* ``passive-on``: constant ``passive_on_current_A`` (2.5 A).
* ``semiactive``: LQG primary (:mod:`rths_controller.lqg`) -> desired forces, then the
  over-driven/back-driven clipped-optimal secondary (:mod:`rths_controller.clipped`).

``step`` also takes an optional ``i_prev``: the measured coil currents of step ``k-1``
(``DamperMeasurement.current``, zeros at ``k = 0``), used by the clipped-optimal *hold*; the
off-line loop passes it, and the ROS controller node should pass it too (it subscribes to the
damper measurement anyway) to reproduce the loop.

Everything is deterministic (no random numbers, no clocks): the same inputs give bit-identical
commands, which the lockstep ROS graph relies on.  After each step, ``last_desired`` (N) and
``last_action`` (+1/0/-1, see :mod:`rths_controller.clipped`) are kept for logging.
"""

from __future__ import annotations

import numpy as np

from .clipped import BACKDRIVE, ClippedOptimal
from .config import MODES, ControllerConfig
from .lqg import LQGController, design_lqg


class Controller:
    """Base: a mode's ``step(k, strains, f_prev) -> currents (A)``."""

    mode: str = ""
    connected: bool = True  # False: no dampers in the loop (uncontrolled)

    def __init__(self, config: ControllerConfig, n_dampers: int, dt: float):
        if n_dampers < 1 and self.connected:
            raise ValueError(f"dampers.count: must be >= 1 for mode {self.mode!r}, got {n_dampers}")
        self.config = config
        self.n_dampers = int(n_dampers)
        self.dt = float(dt)
        self.last_desired = np.zeros(self.n_dampers)
        self.last_action = np.full(self.n_dampers, BACKDRIVE, dtype=int)
        self._k_next = 0

    def reset(self) -> None:
        self.last_desired = np.zeros(self.n_dampers)
        self.last_action = np.full(self.n_dampers, BACKDRIVE, dtype=int)
        self._k_next = 0

    def _check(self, k: int, f_prev) -> np.ndarray:
        if int(k) != self._k_next:
            raise ValueError(f"controller: got step {k}, expected step {self._k_next}")
        self._k_next += 1
        f = np.asarray(f_prev, dtype=float)
        if f.ndim != 1:
            f = f.reshape(-1)
        if f.shape[0] != self.n_dampers:
            raise ValueError(f"controller: expected {self.n_dampers} damper forces, got {f.shape[0]}")
        return f

    def step(self, k: int, strains, f_prev, i_prev=None) -> np.ndarray:  # pragma: no cover
        """Currents (A) of step k; ``i_prev`` (optional): measured coil currents of step k-1."""
        raise NotImplementedError


class Uncontrolled(Controller):
    mode = "uncontrolled"
    connected = False

    def step(self, k, strains, f_prev, i_prev=None):
        self._check(k, f_prev)
        return np.zeros(self.n_dampers)


class Passive(Controller):
    """Constant current for the whole event."""

    def __init__(self, mode: str, current_A: float, config, n_dampers, dt):
        self.mode = mode
        super().__init__(config, n_dampers, dt)
        self.current_A = float(current_A)

    def step(self, k, strains, f_prev, i_prev=None):
        self._check(k, f_prev)
        return np.full(self.n_dampers, self.current_A)


class Semiactive(Controller):
    mode = "semiactive"

    def __init__(self, config, bridge_model, n_dampers, dt):
        super().__init__(config, n_dampers, dt)
        self.design = design_lqg(bridge_model, config, dt, n_dampers=n_dampers)
        self.primary = LQGController(self.design)
        self.secondary = ClippedOptimal(config, n_dampers)

    def reset(self) -> None:
        super().reset()
        self.primary.reset()
        self.secondary.reset()

    def step(self, k, strains, f_prev, i_prev=None):
        f = self._check(k, f_prev)
        im = None
        if i_prev is not None:
            im = np.asarray(i_prev, dtype=float)
            if im.ndim != 1:
                im = im.reshape(-1)
            if im.shape[0] != self.n_dampers:
                raise ValueError(f"clipped-optimal: expected {self.n_dampers} currents, got {im.shape[0]}")
        f_des = self.primary._step(k, strains, f)  # a view into the estimator's buffer
        currents = self.secondary._command(f_des, f, im)
        self.last_desired = f_des.copy()
        self.last_action = self.secondary.last_action
        return currents


def make_controller(mode: str, config: ControllerConfig, bridge_model, n_dampers: int,
                    dt: float) -> Controller:
    """The controller of ``mode`` (overrides ``config.mode``); see the module docstring."""
    if mode not in MODES:
        raise ValueError(f"controller.mode: must be one of {', '.join(MODES)}, got {mode!r}")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"run.dt: must be > 0, got {dt!r}")
    if mode == "uncontrolled":
        return Uncontrolled(config, n_dampers, dt)
    if mode == "passive-off":
        return Passive(mode, config.passive_off_current_A, config, n_dampers, dt)
    if mode == "passive-on":
        return Passive(mode, config.passive_on_current_A, config, n_dampers, dt)
    return Semiactive(config, bridge_model, n_dampers, dt)
