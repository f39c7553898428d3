"""Linear bridge models in modal coordinates: the common currency of the beam and FE models.

Every bridge model of the project (the Euler-Bernoulli beam of report section 2.1 and the shell
FE model of section 3.2) is reduced to a :class:`ModalModel`: uncoupled, mass-normalised modes

    q_n'' + 2 zeta_n omega_n q_n' + omega_n^2 q_n = input_shapes[n, :] @ u(t)

with outputs

    y = output_q @ q + output_qdot @ q' + residual @ u

``u`` holds the damper inputs (index ``j``), each the force measured by damper j's load cell in N,
tension positive; the sign and the projection on the damper axis are already inside
``input_shapes`` (the force on the bridge is minus the tension along the axis).  ``residual`` is
the optional static residual flexibility (mode-acceleration correction) of the modes left out;
the beam has none (all of its modes are kept), the FE model uses it.

The truck is not an input of the model: it enters as modal forces (and, for the FE model, a
residual static output) computed once by the model that owns the geometry.

Units are SI throughout: rad/s, N, m, s.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def index_of(available, names, owner: str) -> list[int]:
    """Indices of ``names`` in ``available``; a KeyError names the first missing output."""
    pos = {n: i for i, n in enumerate(available)}
    try:
        return [pos[nm] for nm in names]
    except KeyError as exc:
        raise KeyError(f"output {exc.args[0]!r} is not an output of {owner}") from None


def _finite(name: str, a: np.ndarray) -> None:
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: contains NaN or infinite values")


@dataclass(frozen=True, eq=False)
class ModalModel:
    """Uncoupled modal model with named inputs and outputs (see module docstring)."""

    omega: np.ndarray  # (n_modes,) natural circular frequencies, rad/s, ascending
    zeta: np.ndarray  # (n_modes,) modal damping ratios
    input_names: tuple[str, ...]  # damper inputs, index j
    input_shapes: np.ndarray  # (n_modes, n_in) modal force per unit input (N per N)
    output_names: tuple[str, ...]
    output_units: tuple[str, ...]  # 'm', 'm/s', 'strain' (m/m)
    output_q: np.ndarray  # (n_out, n_modes) output per unit modal displacement
    output_qdot: np.ndarray  # (n_out, n_modes) output per unit modal velocity
    residual: np.ndarray | None = None  # (n_out, n_in) static residual flexibility
    meta: dict = field(default_factory=dict)  # model description that enters the model hash

    def __post_init__(self) -> None:
        om = np.asarray(self.omega, dtype=float)
        ze = np.asarray(self.zeta, dtype=float)
        object.__setattr__(self, "omega", om)
        object.__setattr__(self, "zeta", ze)
        n = om.shape[0]
        if om.ndim != 1 or n == 0:
            raise ValueError("omega: need a 1-D array with at least one mode")
        if ze.shape != om.shape:
            raise ValueError(f"zeta: shape {ze.shape} does not match omega {om.shape}")
        _finite("omega", om)
        _finite("zeta", ze)
        if np.any(om <= 0):
            raise ValueError("omega: natural frequencies must be positive")
        if np.any(ze < 0) or np.any(ze >= 1):
            raise ValueError("zeta: damping ratios must lie in [0, 1)")
        for name in ("input_shapes", "output_q", "output_qdot"):
            a = np.asarray(getattr(self, name), dtype=float)
            object.__setattr__(self, name, a)
            _finite(name, a)
        n_in = len(self.input_names)
        n_out = len(self.output_names)
        if self.input_shapes.shape != (n, n_in):
            raise ValueError(f"input_shapes: shape {self.input_shapes.shape}, expected {(n, n_in)}")
        if self.output_q.shape != (n_out, n):
            raise ValueError(f"output_q: shape {self.output_q.shape}, expected {(n_out, n)}")
        if self.output_qdot.shape != (n_out, n):
            raise ValueError(f"output_qdot: shape {self.output_qdot.shape}, expected {(n_out, n)}")
        if len(self.output_units) != n_out:
            raise ValueError("output_units: one unit per output name")
        if self.residual is not None:
            r = np.asarray(self.residual, dtype=float)
            object.__setattr__(self, "residual", r)
            _finite("residual", r)
            if r.shape != (n_out, n_in):
                raise ValueError(f"residual: shape {r.shape}, expected {(n_out, n_in)}")

    @property
    def n_modes(self) -> int:
        return int(self.omega.shape[0])

    @property
    def n_inputs(self) -> int:
        return len(self.input_names)

    @property
    def n_outputs(self) -> int:
        return len(self.output_names)

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.omega / (2.0 * np.pi)

    def output_index(self, names) -> list[int]:
        """Indices of the named outputs; a clear error names a missing one."""
        return index_of(self.output_names, names, "this model")

    def state_space(self):
        """Continuous state space (A, B, C, D) with state [q; q'] (2 n_modes), input u, output y."""
        n = self.n_modes
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -np.diag(self.omega**2)
        A[n:, n:] = -np.diag(2.0 * self.zeta * self.omega)
        B = np.zeros((2 * n, self.n_inputs))
        B[n:, :] = self.input_shapes
        C = np.hstack([self.output_q, self.output_qdot])
        D = np.zeros((self.n_outputs, self.n_inputs)) if self.residual is None else self.residual.copy()
        return A, B, C, D

    def select_outputs(self, names) -> "ModalModel":
        """The same model restricted to the named outputs (order as given)."""
        idx = self.output_index(names)
        return ModalModel(
            omega=self.omega,
            zeta=self.zeta,
            input_names=self.input_names,
            input_shapes=self.input_shapes,
            output_names=tuple(self.output_names[i] for i in idx),
            output_units=tuple(self.output_units[i] for i in idx),
            output_q=self.output_q[idx],
            output_qdot=self.output_qdot[idx],
            residual=None if self.residual is None else self.residual[idx],
            meta=dict(self.meta),
        )

    # -- files (the launcher hands a node its design model this way) -------------------------
    def save(self, path) -> "Path":
        """Write the model to ``path`` (.npz: arrays + JSON metadata); exact round trip."""
        import json
        from pathlib import Path

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = dict(omega=self.omega, zeta=self.zeta, input_shapes=self.input_shapes,
                      output_q=self.output_q, output_qdot=self.output_qdot)
        if self.residual is not None:
            arrays["residual"] = self.residual
        head = {"input_names": list(self.input_names), "output_names": list(self.output_names),
                "output_units": list(self.output_units), "meta": jsonable(self.meta)}
        with open(path, "wb") as fh:
            np.savez(fh, header_json=np.array(json.dumps(head)), **arrays)
        return path

    @classmethod
    def load(cls, path) -> "ModalModel":
        import json

        with np.load(path, allow_pickle=False) as z:
            head = json.loads(str(z["header_json"]))
            return cls(omega=z["omega"], zeta=z["zeta"], input_names=tuple(head["input_names"]),
                       input_shapes=z["input_shapes"], output_names=tuple(head["output_names"]),
                       output_units=tuple(head["output_units"]), output_q=z["output_q"],
                       output_qdot=z["output_qdot"],
                       residual=z["residual"] if "residual" in z.files else None, meta=head["meta"])


def jsonable(obj):
    """Plain JSON types for model metadata: arrays become lists, numpy scalars numbers, non-finite None."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        x = float(obj)
        return x if np.isfinite(x) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    return obj
