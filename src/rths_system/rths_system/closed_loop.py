"""The off-line closed loop: the same objects, in the same order, as the lockstep graph.

Per step ``k`` (ARCHITECTURE "The closed-loop step"):

1. truck response ``y_t[k]`` (precomputed, in the artifact);
2. convolution engine: ``y[k] = y_t[k] + sum_{m>=1} H[m] f[k-m]`` on the online outputs, and
   the interface command (damper elongation and rate less the brace elongation, see
   :class:`rths_bridge.convolution.InterfaceMap`) and the controller strains;
3. controller: damper command of step ``k`` from ``strains[k]`` and ``f[k-1]``;
4. plant: advances by ``dt``; its force is ``f[k]``, used by the convolution from ``k+1`` on.

Steps 3-4 are a *damper loop* object with ``step(k, strains, displacement_cmd, velocity_cmd,
f_prev) -> f[k]`` (made by :func:`make_damper_loop`).  ``uncontrolled`` is the bridge without
dampers: no damper loop, ``f = 0`` at every step, so ``y = y_t`` exactly and the step loop is
skipped.  After the loop, every output (including the strain grid) is recomputed from the
recorded forces by the engine's batch (FFT) path.

The damper loop of passive-off, passive-on and semiactive is :class:`DamperLoop`: a
:class:`rths_controller.modes.Controller` and a :class:`rths_damper.plant.Plant`.  Its
``step`` is exactly the two calls the graph's nodes make, in this order, and nothing else:

* step 3 (controller node): ``currents = controller.step(k, strains, f_prev, i_prev)`` with
  ``strains`` = ``SensorOutputs.strain`` of step k, ``f_prev`` = ``DamperMeasurement.force`` of
  step k-1 and ``i_prev`` = ``DamperMeasurement.current`` of step k-1 (zeros at k = 0);
  published as ``DamperCommand`` (``MODE_CURRENT``, ``current = currents``);
* step 4 (damper_plant node): ``m = plant.step(k, displacement_cmd, velocity_cmd,
  current_cmd=currents)`` with the ``InterfaceCommand`` of step k; ``m.force`` is ``f[k]``.

Per-mode metrics added to the bridge's (``RunResult.metrics``, :func:`control_metrics`):
``peak_force_kN`` and ``peak_current_A`` (lists, one per damper j; measured coil current),
``peak_current_command_A``, ``damper_energy_J`` (work done on damper j by the bridge,
``sum_k f[k] (x[k] - x[k-1])`` with the measured elongation x: positive = dissipated),
``residual_strain_after_exit_ue`` (see :func:`residual_strain`) and the plant status.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

CONTROL_MODES = ("uncontrolled", "passive-off", "passive-on", "semiactive")


@dataclass
class RunResult:
    t: np.ndarray  # (n_steps,)
    y: np.ndarray  # (n_steps, n_out): every output of the model
    output_names: tuple[str, ...]
    forces: np.ndarray  # (n_steps, n_in): f[k]
    input_names: tuple[str, ...]
    meta: dict  # model meta (grid_x_m, strain_factor_m, ...)
    natural_frequencies_hz: list
    control: str
    artifact_path: str | None = None
    extras: dict = field(default_factory=dict)  # per-mode records (currents, plant status, ...)

    def output(self, name: str) -> np.ndarray:
        return self.y[:, self.output_names.index(name)]

    def metrics(self) -> dict:
        from rths_bridge.metrics import response_metrics

        m = response_metrics(self.t, self.y, self.output_names, self.meta, self.natural_frequencies_hz,
                             self.forces if self.forces.size else None)
        m["control"] = self.control
        m.update(control_metrics(self))
        return m


def truck_exit_time(meta: dict) -> float | None:
    """Time (s) at which the last axle leaves the span, from the model meta (None if unknown)."""
    try:
        tr = meta["truck"]["resolved"]
        span = float(meta["span_m"])
        return (span + max(tr["axle_offsets_m"])) / float(tr["speed_mps"])
    except (KeyError, TypeError, ValueError):
        return None


RESIDUAL_WINDOW_S = 0.5  # the residual strain is averaged over the last 0.5 s of the run


def residual_strain(result: "RunResult") -> dict:
    """Strain left in the bridge after the truck has gone (the report's "ratcheting").

    For each grid station: the mean strain over the last ``RESIDUAL_WINDOW_S`` of the run (all of
    it after the last axle has left; the mean removes the free vibration).  Returned: the value
    of largest magnitude over the grid (signed, microstrain) and its position, and the midspan
    value.  None when the run ends less than the window after the truck has left.
    """
    from rths_bridge.metrics import UE, grid_indices

    t_exit = truck_exit_time(result.meta)
    out = {"truck_exit_time_s": t_exit, "residual_strain_after_exit_ue": None,
           "x_of_residual_strain_m": None, "residual_midspan_strain_after_exit_ue": None}
    if t_exit is None or result.t.shape[0] == 0:
        return out
    t0 = result.t[-1] - RESIDUAL_WINDOW_S
    if t0 < t_exit:
        return out
    sel = result.t >= t0
    g = grid_indices(result.output_names)
    mean = result.y[sel][:, g].mean(axis=0)
    i = int(np.argmax(np.abs(mean)))
    xg = np.asarray(result.meta.get("grid_x_m", []), dtype=float)
    mid_x = float(result.meta.get("midspan_x_m", 0.5 * (xg[0] + xg[-1]))) if xg.size else None
    out["residual_strain_after_exit_ue"] = float(mean[i] * UE)
    if xg.size == mean.size:
        out["x_of_residual_strain_m"] = float(xg[i])
        out["residual_midspan_strain_after_exit_ue"] = float(mean[int(np.argmin(np.abs(xg - mid_x)))] * UE)
    return out


def control_metrics(result: "RunResult") -> dict:
    """Per-damper peaks, dissipated energy and the residual strain (module docstring)."""
    out = residual_strain(result)
    ex = result.extras or {}
    n_in = len(result.input_names)
    if result.control == "uncontrolled" or "current" not in ex:
        out.update({"peak_force_kN": [0.0] * n_in, "peak_current_A": [0.0] * n_in,
                    "peak_current_command_A": [0.0] * n_in, "damper_energy_J": [0.0] * n_in})
        return out
    f = result.forces
    x = ex["displacement"]
    dx = np.diff(np.vstack([np.zeros((1, x.shape[1])), x]), axis=0)
    out["peak_force_kN"] = (np.abs(f).max(axis=0) / 1e3).tolist()
    out["peak_current_A"] = np.abs(ex["current"]).max(axis=0).tolist()
    out["peak_current_command_A"] = np.abs(ex["current_cmd"]).max(axis=0).tolist()
    out["damper_energy_J"] = (f * dx).sum(axis=0).tolist()
    out["plant_tripped"] = bool(ex.get("tripped", False))
    out["plant_messages"] = list(ex.get("messages", ()))
    if "action" in ex:
        a = ex["action"]
        out["semiactive_action_fractions"] = {
            "over-drive": float(np.mean(a == 1)), "hold": float(np.mean(a == 0)), "back-drive": float(np.mean(a == -1))}
    return out


def prepare_artifact(scenario, model: str = "beam", cache: bool = True, progress=None):
    """(artifact, path or None, model) for a scenario, through the artifact cache."""
    from rths_bridge.artifact import build_artifact, cached_artifact
    from rths_bridge.models import build_model

    say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    mm, ex = build_model(model, scenario.bridge, scenario.truck, scenario.dampers, scenario.run)
    say(f"model {model}: {mm.n_modes} modes, {mm.n_outputs} outputs, {mm.n_inputs} dampers, "
        f"{ex.n_steps} steps ({time.perf_counter() - t0:.2f} s)")
    if cache:
        art, path = cached_artifact(mm, ex, scenario.run.method, scenario.run.tolerance, progress=progress)
        return art, str(path), mm
    return build_artifact(mm, ex, scenario.run.method, scenario.run.tolerance, progress=progress), None, mm


class DamperLoop:
    """Steps 3-4 of one closed-loop step: controller, then plant (module docstring).

    ``step(k, strains, displacement_cmd, velocity_cmd, f_prev) -> f[k]``; records the commands
    and measurements of every step for :meth:`records`.
    """

    def __init__(self, controller, plant, n_steps: int):
        self.controller = controller
        self.plant = plant
        n, nd = int(n_steps), int(plant.n)
        self.n_dampers = nd
        self._i_prev = np.zeros(nd)
        self.current_cmd = np.zeros((n, nd))
        self.current = np.zeros((n, nd))
        self.displacement = np.zeros((n, nd))
        self.desired = np.zeros((n, nd))
        self.action = np.zeros((n, nd), dtype=np.int8)
        self.status = np.zeros((n, nd), dtype=np.uint8)
        self.semiactive = controller.mode == "semiactive"

    def step(self, k, strains, displacement_cmd, velocity_cmd, f_prev):
        currents = self.controller.step(k, strains, f_prev, self._i_prev)  # step 3
        m = self.plant.step(k, displacement_cmd, velocity_cmd, current_cmd=currents)  # step 4
        self._i_prev = m.current
        self.current_cmd[k] = currents
        self.current[k] = m.current
        self.displacement[k] = m.displacement
        self.status[k] = m.status.codes
        if self.semiactive:
            self.desired[k] = self.controller.last_desired
            self.action[k] = self.controller.last_action
        return m.force

    def records(self) -> dict:
        st = self.plant.status()
        rec = {"current_cmd": self.current_cmd, "current": self.current, "displacement": self.displacement,
               "status": self.status, "tripped": st.tripped, "messages": st.messages}
        if self.semiactive:
            rec["desired_force"] = self.desired
            rec["action"] = self.action
        return rec


def make_damper_loop(control: str, scenario, artifact, model):
    """The controller + plant of a control mode, or None for ``uncontrolled``.

    ``model`` is the bridge ModalModel (the semiactive design model comes from it); when None
    it is rebuilt from the scenario (``artifact.meta["model"]["model"]``, beam by default).
    """
    if control not in CONTROL_MODES:
        raise ValueError(f"control: must be one of {CONTROL_MODES}, got {control!r}")
    if control == "uncontrolled":
        return None
    from rths_controller.modes import make_controller
    from rths_damper.plant import Plant

    n_in = len(artifact.input_names)
    if n_in == 0:
        raise ValueError(f"control {control!r}: the bridge model has no dampers (dampers.per_end = 0?)")
    if model is None and control == "semiactive":
        from rths_bridge.models import build_model

        kind = (artifact.meta.get("model") or {}).get("model", "beam")
        model, _ = build_model(kind, scenario.bridge, scenario.truck, scenario.dampers, scenario.run)
    ctl = make_controller(control, scenario.controller, model, n_in, artifact.dt)
    plant = Plant(scenario.plant, n_in, artifact.dt)
    return DamperLoop(ctl, plant, artifact.n_steps)


def step_loop(artifact, damper_loop, k_brace, n_steps: int | None = None, progress=None):
    """Run steps 2-4 for every k; returns f (n_steps, n_in) and the online outputs."""
    from rths_bridge.convolution import ConvolutionEngine, InterfaceMap

    online = list(artifact.online_outputs)
    eng = ConvolutionEngine(artifact, outputs=online)
    imap = InterfaceMap(online, k_brace, artifact.dt)
    i_strain = np.array([i for i, n in enumerate(online) if n.startswith("strain.ctrl")], dtype=int)
    n = artifact.n_steps if n_steps is None else int(n_steps)
    n_in = len(artifact.input_names)
    f = np.zeros((n, n_in))
    y_online = np.empty((n, len(online)))
    zero = np.zeros(n_in)
    strains = np.zeros(i_strain.shape[0])
    say = progress or (lambda msg: None)
    every = max(1, n // 10)
    for k in range(n):
        f_prev = f[k - 1] if k >= 1 else zero
        f_prev2 = f[k - 2] if k >= 2 else zero
        y = eng.step(k, f_prev)  # step 2
        y_online[k] = y
        disp, vel = imap.compute(y, f_prev, f_prev2)
        np.take(y, i_strain, out=strains)
        f[k] = damper_loop.step(k, strains, disp, vel, f_prev)  # steps 3-4
        if not np.all(np.isfinite(f[k])):
            raise ValueError(f"damper forces: step {k} gave NaN or infinite forces")
        if (k + 1) % every == 0:
            say(f"step {k + 1}/{n}")
    return f, y_online, online


def run_closed_loop(scenario, control: str = "uncontrolled", model: str = "beam", cache: bool = True,
                    progress=None, artifact=None, artifact_path: str | None = None) -> RunResult:
    """Run one truck crossing in the given control mode (see module docstring)."""
    from rths_bridge.convolution import ConvolutionEngine

    if control not in CONTROL_MODES:
        raise ValueError(f"control: must be one of {CONTROL_MODES}, got {control!r}")
    mm = None
    if artifact is None:
        artifact, artifact_path, mm = prepare_artifact(scenario, model, cache, progress)
    meta = artifact.meta["model"]
    damper_loop = make_damper_loop(control, scenario, artifact, mm)
    n = artifact.n_steps
    n_in = len(artifact.input_names)
    if damper_loop is None:
        f = np.zeros((n, n_in))
    else:
        f, _, _ = step_loop(artifact, damper_loop, meta.get("k_brace_N_per_m", [None] * n_in), progress=progress)
    y = ConvolutionEngine(artifact).batch(f)
    extras = damper_loop.records() if damper_loop is not None and hasattr(damper_loop, "records") else {}
    return RunResult(t=artifact.t.copy(), y=y, output_names=artifact.output_names, forces=f,
                     input_names=artifact.input_names, meta=meta,
                     natural_frequencies_hz=list(artifact.meta["natural_frequencies_hz"]), control=control,
                     artifact_path=artifact_path, extras=extras)
