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
skipped.  The other control modes (passive-off, passive-on, semiactive) are wired in by the
controller package.  After the loop, every output (including the strain grid) is recomputed from
the recorded forces by the engine's batch (FFT) path.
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
        return m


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


def make_damper_loop(control: str, scenario, artifact, model):
    """The controller + plant of a control mode, or None for ``uncontrolled``."""
    if control not in CONTROL_MODES:
        raise ValueError(f"control: must be one of {CONTROL_MODES}, got {control!r}")
    if control == "uncontrolled":
        return None
    raise ValueError(f"control {control!r}: not wired into the off-line closed loop yet (controller package)")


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
