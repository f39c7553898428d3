"""The simulated physical substructure: actuators + amplifiers + coils + MR dampers.

``Plant(config, n_dampers, dt)`` is stepped once per step ``k`` (docs/ARCHITECTURE.md)::

    m = plant.step(k, displacement_cmd, velocity_cmd, current_cmd=None, voltage_cmd=None)
    m.force         # N, load-cell force of damper j, tension positive   (this is f[k])
    m.displacement  # m, measured actuator position (damper elongation)
    m.current       # A, coil current
    m.status        # PlantStatus: per-damper codes (DamperMeasurement.STATUS_*) and flags

Order inside one step (advancing t_k -> t_k + dt):

1. commands checked: non-finite values are rejected (REJECTED: safe state), the displacement
   command against the stroke, the velocity command and the command's step-to-step rate against
   the velocity limit (INTERLOCK);
2. the amplifier target: ``current_cmd`` (A) or ``voltage_cmd`` (V input signal); with neither,
   the previous target is held (a DAQ output holds its value); both at once is an error;
3. the actuator follows the compensated displacement command (or holds, when tripped);
4. the coil current follows the amplifier (or discharges through the TVS, when tripped);
5. the damper model integrates over the step with the actuator motion and the mean coil current
   of the step; the force is checked against the force limit (INTERLOCK from this step on).

Trips latch until :meth:`Plant.reset`.  A tripped damper holds its position and its amplifier is
disabled (current to 0 A); with ``limits.interlock_scope = "all"`` (default) a trip of any damper
puts every damper in that state.  :meth:`Plant.safe_state` does the same on request.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from rths_damper.actuator import ServoActuator
from rths_damper.amplifier import AmplifierCoil
from rths_damper.config import PlantConfig
from rths_damper.mr_damper import TanhDamper

# Per-damper status codes, equal to rths_interfaces/DamperMeasurement STATUS_*.
STATUS_OK = 0
STATUS_INTERLOCK = 1
STATUS_REJECTED = 2

# Per-damper flags (bit mask).  Latching trips:
TRIP_STROKE = 1 << 0  # |displacement command| (or compensated command) > stroke limit
TRIP_VELOCITY = 1 << 1  # |velocity command| or |x_d[k] - x_d[k-1]| / dt > velocity limit
TRIP_FORCE = 1 << 2  # |measured force| > force limit
TRIP_NONFINITE = 1 << 3  # NaN or infinite command rejected
TRIP_REQUESTED = 1 << 4  # safe_state() called
TRIP_OTHER = 1 << 5  # another damper tripped (interlock_scope "all")
# Non-latching notes of this step:
NOTE_CLIPPED = 1 << 8  # amplifier command outside its range, clipped
NOTE_SEQUENCE = 1 << 9  # k was not the expected next step index
TRIP_MASK = 0xFF
FLAG_NAMES = {
    TRIP_STROKE: "stroke", TRIP_VELOCITY: "velocity", TRIP_FORCE: "force",
    TRIP_NONFINITE: "nonfinite_command", TRIP_REQUESTED: "safe_state_requested",
    TRIP_OTHER: "other_damper_tripped", NOTE_CLIPPED: "command_clipped",
    NOTE_SEQUENCE: "step_sequence",
}


def flag_names(flags: int) -> list[str]:
    """Names of the bits set in one damper's ``flags``."""
    return [name for bit, name in FLAG_NAMES.items() if flags & bit]


class PlantStatus(NamedTuple):
    """Status of one step: ``codes`` (uint8, per damper, STATUS_*), ``flags`` (uint32, per
    damper, TRIP_* | NOTE_*), ``tripped`` (any latched trip) and ``messages`` (latched trip
    reasons, oldest first, human readable)."""

    codes: np.ndarray
    flags: np.ndarray
    tripped: bool
    messages: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not self.tripped


class PlantMeasurement(NamedTuple):
    """What the load cells, actuator position sensors and coil current sensors read (SI)."""

    force: np.ndarray  # N, per damper, tension positive
    displacement: np.ndarray  # m, measured actuator position
    current: np.ndarray  # A, coil current
    status: PlantStatus


class Plant:
    """Vectorised plant of ``n_dampers`` actuator + damper channels, stepped by ``dt``."""

    def __init__(self, config: PlantConfig | None = None, n_dampers: int = 1,
                 dt: float = 1.0 / 1024.0):
        if int(n_dampers) != n_dampers or n_dampers < 1:
            raise ValueError(f"n_dampers: must be an integer >= 1, got {n_dampers!r}")
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: must be > 0, got {dt!r}")
        self.config = config if config is not None else PlantConfig()
        self.n = int(n_dampers)
        self.dt = float(dt)
        self.actuator = ServoActuator(self.n, self.dt, self.config.actuator)
        self.coil = AmplifierCoil(self.n, self.dt, self.config.amplifier, self.config.coil)
        self.damper = TanhDamper(self.n, self.dt, self.config.damper)
        self._lim = self.config.limits
        self._all = self._lim.interlock_scope == "all"
        self._flags = np.zeros(self.n, dtype=np.uint32)
        self._target = np.zeros(self.n)
        self._xd_prev = np.zeros(self.n)
        self._messages: list[str] = []
        self._latched = False
        # rows: x_d, v_d, amplifier command, x_d rate, compensated x_c
        self._cmd = np.zeros((5, self.n))
        self._cmd3 = self._cmd[:3].reshape(-1)  # x_d, v_d, amplifier command (flat view)
        self._chk = np.zeros((5, self.n))  # |rows of _cmd|
        self._abs = np.zeros(self.n)
        # the checks as one peak: max(|row| - limit) > 0 (exact: a - b > 0 iff a > b);
        # the current-command row only counts for current commands (clip note)
        st, vl = self._lim.stroke_m, self._lim.velocity_m_per_s
        amp_lim = self.config.amplifier.current_limit_A
        self._lim_col = np.array([[st], [vl], [amp_lim], [vl], [st]])
        self._lim_col_v = np.array([[st], [vl], [np.inf], [vl], [st]])
        self._excess = np.zeros((5, self.n))
        self._amp_lim = amp_lim
        self._rows = tuple(self._cmd)  # x_d, v_d, amplifier command, x_d rate, x_c (views)
        self._ones3 = np.ones(3 * self.n)
        self._notes = np.zeros(self.n, dtype=np.uint32)
        self._i_start = np.zeros(self.n)
        self._latch_changed()
        self.k_next = 0

    # ---- public API -------------------------------------------------------------------------
    def reset(self) -> None:
        """Back to rest: zero position and current, no trips, next step index 0."""
        self.actuator.reset(0.0)
        self.coil.reset()
        self.damper.reset()
        self._flags[:] = 0
        self._target[:] = 0.0
        self._xd_prev[:] = 0.0
        self._messages.clear()
        self._latched = False
        self._latch_changed()
        self.k_next = 0

    def safe_state(self, reason: str = "requested") -> PlantStatus:
        """Latch the safe state on every damper: hold position, amplifier disabled (to 0 A)."""
        self._trip(np.ones(self.n, dtype=bool), TRIP_REQUESTED, f"safe state: {reason}")
        return self.status()

    @property
    def tripped(self) -> np.ndarray:
        """Per-damper: in the latched safe state (holding, 0 A)."""
        return (self._flags & TRIP_MASK) != 0

    def status(self, notes: np.ndarray | None = None) -> PlantStatus:
        flags = self._flags.copy() if notes is None else self._flags | notes
        codes = np.where((flags & TRIP_NONFINITE) != 0, STATUS_REJECTED,
                         np.where((flags & TRIP_MASK) != 0, STATUS_INTERLOCK, STATUS_OK))
        return PlantStatus(codes.astype(np.uint8), flags, bool(np.any(flags & TRIP_MASK)),
                           tuple(self._messages))

    def step(self, k: int, displacement_cmd, velocity_cmd, current_cmd=None,
             voltage_cmd=None) -> PlantMeasurement:
        """Follow interface command k and damper command k for one step; return f[k] etc."""
        if current_cmd is not None and voltage_cmd is not None:
            raise ValueError("step: give current_cmd or voltage_cmd, not both")
        n = self.n
        note = 0 if k == self.k_next else NOTE_SEQUENCE
        self.k_next = int(k) + 1
        cmd = self._cmd  # (5, n): x_d, v_d, amplifier command, x_d rate, x_c
        use_current = current_cmd is not None
        has_amp = use_current or voltage_cmd is not None
        try:
            cmd[0] = displacement_cmd
            cmd[1] = velocity_cmd
            cmd[2] = (current_cmd if use_current else voltage_cmd) if has_amp else 0.0
        except (ValueError, TypeError) as exc:
            raise ValueError(f"step: each command must be a number or an array of shape ({n},) "
                             f"({exc})") from None
        x_d, v_d, amp_cmd, dx_d, x_c = self._rows  # (dx_d: the x_d rate)
        lim = self._lim

        # 1. command checks (one reduction on the fast path) -----------------------------------
        if not math.isfinite(self._ones3 @ self._cmd3):
            bad = ~np.isfinite(cmd[:3]).all(axis=0)
            if bad.any():
                self._trip(bad, TRIP_NONFINITE, "non-finite command rejected")
                x_d[bad] = self.actuator.position[bad]
                v_d[bad] = 0.0
                amp_cmd[bad] = 0.0
        self.actuator.compensate(x_d, v_d, out=x_c)
        free = None if not self._latched else self._free  # None: no damper tripped
        np.subtract(x_d, self._xd_prev, out=dx_d)
        dx_d *= 1.0 / self.dt
        chk = self._chk
        np.abs(cmd, out=chk)  # |x_d|, |v_d|, |amplifier command|, |x_d rate|, |x_c|
        if free is not None:
            held = self._held
            chk[:2, held] = 0.0
            chk[3:, held] = 0.0
        # one reduction decides whether any limit is exceeded; the comparisons below say which
        np.subtract(chk, self._lim_col if use_current else self._lim_col_v, out=self._excess)
        if np.fmax.reduce(self._excess, axis=None) > 0.0:  # (fmax: a NaN hides no other row)
            peak = chk.max(axis=1)
            if peak[0] > lim.stroke_m or peak[4] > lim.stroke_m:
                over = (chk[0] > lim.stroke_m) | (chk[4] > lim.stroke_m)
                self._trip(over, TRIP_STROKE, f"stroke: |x_cmd| (or compensated) "
                                              f"{max(peak[0], peak[4]):.4g} m > {lim.stroke_m} m")
            if peak[1] > lim.velocity_m_per_s or peak[3] > lim.velocity_m_per_s:
                fast = (chk[1] > lim.velocity_m_per_s) | (chk[3] > lim.velocity_m_per_s)
                self._trip(fast, TRIP_VELOCITY,
                           f"velocity: |v_cmd| or |dx_cmd/dt| {max(peak[1], peak[3]):.4g} m/s "
                           f"> {lim.velocity_m_per_s} m/s")
            amp_clipped = use_current and peak[2] > self._amp_lim
        else:
            amp_clipped = False
        self._xd_prev[:] = x_d
        hold = self._held.copy() if self._latched else None

        # 2. amplifier target ------------------------------------------------------------------
        if has_amp:
            if use_current:
                lim_A = self._amp_lim
                np.maximum(amp_cmd, -lim_A, out=self._target)
                np.minimum(self._target, lim_A, out=self._target)
                if amp_clipped:
                    clipped = self._target != amp_cmd
            else:
                tgt, clipped = self.coil.target_from_voltage(amp_cmd)
                self._target[:] = tgt
                amp_clipped = clipped.any()
            if amp_clipped:
                self._notes[:] = note
                self._notes[clipped] |= NOTE_CLIPPED
                note = -1
        if hold is not None:
            self._target[hold] = 0.0

        # 3. actuator, 4. coil, 5. damper ------------------------------------------------------
        act = self.actuator
        act.advance(x_c, v_d, hold)
        i_start = self._i_start
        i_start[:] = self.coil.current
        i_end = self.coil.advance(self._target, None if hold is None else ~hold)
        i_start += i_end
        i_start *= 0.5
        force = self.damper.advance_stacked(act.motion, i_start)
        if np.maximum.reduce(np.abs(force, out=self._abs)) > lim.force_N:
            big = (np.abs(force) > lim.force_N) & self._free
            if big.any():
                self._trip(big, TRIP_FORCE, f"force: |f| {np.abs(force).max():.6g} N "
                                            f"> {lim.force_N:.6g} N")
        # (step notes are NOTE_* bits only: the codes depend on the latched trips alone)
        if note == -1:
            flags = self._flags | self._notes
        elif note == 0:
            flags = self._flags.copy()
        else:
            flags = self._flags | np.uint32(note)
        status = PlantStatus(self._codes.copy(), flags, self._latched_any, self._messages_t)
        return PlantMeasurement(force.copy(), act.position.copy(), i_end.copy(), status)

    # ---- internals --------------------------------------------------------------------------
    def _latch_changed(self) -> None:
        """Cache what the latched flags imply (after a trip or a reset)."""
        f = self._flags
        self._held = (f & TRIP_MASK) != 0
        self._free = ~self._held
        self._codes = np.where((f & TRIP_NONFINITE) != 0, STATUS_REJECTED,
                               np.where(self._held, STATUS_INTERLOCK, STATUS_OK)).astype(np.uint8)
        self._latched_any = bool(self._held.any())
        self._messages_t = tuple(self._messages)

    def _trip(self, mask: np.ndarray, flag: int, message: str) -> None:
        before = self.tripped
        self._flags[mask] |= np.uint32(flag)
        if self._all:
            self._flags[~self.tripped] |= np.uint32(TRIP_OTHER)
        self._latched = True
        newly = self.tripped & ~before
        if newly.any():
            self.actuator.hold(newly)
        if (mask & ~before).any() and len(self._messages) < 64:
            idx = np.flatnonzero(mask & ~before)
            self._messages.append(f"{message} [damper {', '.join(map(str, idx))}]")
        self._target[self.tripped] = 0.0
        self._latch_changed()
