"""Direct implicit time integration of the full shell model in OpenSees (Newmark).

The reference the CI method is checked against (tests: kernels vs transient under a damper force
pulse) and the per-step cost the CI method replaces (benchmarks/bench_fe.py).  Damping is
Rayleigh (``C = a0 M + a1 K``), which modal coordinates diagonalise exactly, so the reduced model
compared with it uses the per-mode ratios ``zeta_n = a0 / (2 omega_n) + a1 omega_n / 2``.
"""

from __future__ import annotations

import time

import numpy as np


def rayleigh_coefficients(f1_hz: float, f2_hz: float, zeta: float) -> tuple[float, float]:
    """a0, a1 giving damping ratio ``zeta`` at f1 and f2."""
    w1, w2 = 2 * np.pi * f1_hz, 2 * np.pi * f2_hz
    a1 = 2 * zeta / (w1 + w2)
    return a1 * w1 * w2, a1


def rayleigh_zeta(omega: np.ndarray, a0: float, a1: float) -> np.ndarray:
    return a0 / (2 * omega) + a1 * omega / 2


def newmark(fe, load_terms, force: np.ndarray, dt: float, output_terms: dict, a0: float, a1: float,
            factor_once: bool = True, progress=None, n_steps: int | None = None) -> dict:
    """Newmark (average acceleration) response of the full model from rest.

    ``load_terms``: [(node, dof, coef)] nodal load per unit of the force history; ``force[k]`` is
    the force at ``t_k = k dt`` (linear between samples).  Returns ``{"t": ..., name: y}`` and the
    wall time per step.  ``fe`` is an :class:`~rths_bridge.fe.reduction.OpenSeesFE`.
    """
    ops = fe.ops
    n = force.shape[0] if n_steps is None else int(n_steps)
    fe.mode = "transient"
    ops.wipeAnalysis()
    ops.setTime(0.0)
    ops.reset()  # back to rest (linear model: the initial state)
    ops.rayleigh(float(a0), 0.0, float(a1), 0.0)  # alphaM, betaK(current), betaKinit, betaKcomm
    tag = 9000 + fe._pattern
    fe._pattern += 1
    ops.timeSeries("Path", tag, "-dt", float(dt), "-values", *[float(v) for v in force])
    ops.pattern("Plain", tag, tag)
    F = {}
    for node, dof, c in load_terms:
        node = fe.read_tag(int(node))
        F.setdefault(node, np.zeros(6))[dof] += c
    for node, vec in F.items():
        ops.load(int(node), *[float(a) for a in vec])
    ops.constraints("Transformation")
    ops.numberer("RCM")
    ops.system("Mumps")
    ops.test("NormUnbalance", 1e30, 1)
    ops.algorithm("Linear", "-factorOnce") if factor_once else ops.algorithm("Linear")
    ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")
    out = {name: np.zeros(n) for name in output_terms}
    times = np.zeros(n)
    step_t = []
    for k in range(1, n):
        t0 = time.perf_counter()
        ok = ops.analyze(1, float(dt))
        step_t.append(time.perf_counter() - t0)
        if ok != 0:
            raise RuntimeError(f"OpenSees transient step {k} failed ({ok})")
        times[k] = ops.getTime()
        for name, terms in output_terms.items():
            out[name][k] = fe.disp_values(terms)
        if progress and k % 200 == 0:
            progress(f"fe transient: step {k}/{n - 1}")
    ops.remove("loadPattern", tag)
    ops.rayleigh(0.0, 0.0, 0.0, 0.0)
    out["t"] = times
    out["step_seconds"] = np.array(step_t)
    return out
