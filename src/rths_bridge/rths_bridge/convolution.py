"""The convolution-integral engine (report section 3.1, eq. 20; ARCHITECTURE step 2).

    y[k] = y_t[k] + sum_{m=1}^{n_taps-1} H[m] f[k-m]

with ``f[k-m] = 0`` for ``k - m < 0``.  Only forces up to ``k-1`` enter (causal, as in the report).

Per step (:meth:`ConvolutionEngine.step`): the new force ``f[k-1]`` is written twice into a
doubled ring buffer, so the window ``[f[k-1], f[k-2], ..., f[k-n_taps+1]]`` is always one
contiguous slice; ``y[k]`` is then one matrix-vector product of the flattened kernels with that
slice, written into a preallocated buffer: no allocation, no history growth, cost
``n_out * n_in * (n_taps-1)`` multiply-adds whatever the size of the bridge model.

:meth:`ConvolutionEngine.batch` gives the same outputs for a whole force history at once (FFT
convolution) for off-line use.
"""

from __future__ import annotations

import numpy as np
from scipy import fft as _fft

from rths_bridge.artifact import Artifact


def _group_identical(blocks):
    """(representatives, group_of): indices of the first of each run of bit-identical arrays."""
    reps, group_of, keys = [], [], {}
    for i, b in enumerate(blocks):
        key = (b.shape, hash(np.ascontiguousarray(b).tobytes()))
        for g in keys.get(key, ()):
            if np.array_equal(blocks[reps[g]], b):
                group_of.append(g)
                break
        else:
            keys.setdefault(key, []).append(len(reps))
            group_of.append(len(reps))
            reps.append(i)
    return reps, group_of


class ConvolutionEngine:
    """Step-by-step and batch evaluation of the convolution integral on selected outputs."""

    def __init__(self, artifact: Artifact, outputs=None):
        names = tuple(artifact.output_names if outputs is None else outputs)
        idx = artifact.output_index(names)
        self.artifact = artifact
        self.output_names: tuple[str, ...] = names
        self.input_names: tuple[str, ...] = artifact.input_names
        self.dt = artifact.dt
        self.n_in = len(self.input_names)
        self.n_out = len(names)
        H = artifact.kernels[1:, idx, :]  # lags 1..n_taps-1: (N, n_out, n_in)
        self.n_lags = int(H.shape[0])
        self._H = H
        # Structural sharing (exact): inputs with identical kernels (dampers at the same point and
        # angle, e.g. the seven dampers at each end of the beam) act on the bridge only through
        # the sum of their forces, and outputs with identical kernels (the elongations of those
        # dampers) are one product.  The per-step product runs over the distinct ones only.
        in_rep, in_of = _group_identical([H[:, :, j] for j in range(self.n_in)])
        self._G = np.zeros((len(in_rep), self.n_in))  # force of each input group = G @ f
        self._G[in_of, np.arange(self.n_in)] = 1.0
        Hg = H[:, :, in_rep]
        out_rep, out_of = _group_identical([Hg[:, o, :] for o in range(self.n_out)])
        self._out_map = np.asarray(out_of, dtype=int)
        self.n_in_groups = len(in_rep)
        self.n_out_groups = len(out_rep)
        Hu = Hg[:, out_rep, :]
        # W[:, m*n_g + g] = Hu[m][:, g]: matches the flattened window [fg[k-1], fg[k-2], ...]
        self._W = np.ascontiguousarray(Hu.transpose(1, 0, 2).reshape(self.n_out_groups, self.n_lags * self.n_in_groups))
        self._y_truck = np.ascontiguousarray(artifact.y_truck[:, idx])
        self.n_steps = int(self._y_truck.shape[0])
        self._buf = np.zeros((2 * self.n_lags, self.n_in_groups))
        self._fg = np.zeros(self.n_in_groups)
        self._yu = np.zeros(self.n_out_groups)
        self._y = np.zeros(self.n_out)
        self.reset()

    def reset(self) -> None:
        """Back to rest: no past forces, next step k = 0."""
        self._buf[:] = 0.0
        self._pos = self.n_lags  # window = buf[pos : pos + n_lags]
        self._k = 0

    @property
    def next_k(self) -> int:
        return self._k

    def step(self, k: int, f_prev, y_truck=None) -> np.ndarray:
        """y[k] from f_prev = f[k-1] (ignored for k = 0).  Steps must come in order k = 0, 1, ...

        ``y_truck``: the truck response y_t[k] on this engine's outputs as received from the
        truck-response node (default: the artifact's own row k; the two are the same numbers).
        Returns an internal buffer, overwritten by the next call: copy it to keep it.
        """
        if k != self._k:
            raise ValueError(f"step: expected k = {self._k}, got {k} (call reset() to start again)")
        if k >= self.n_steps:
            raise ValueError(f"step: k = {k} is beyond the precomputed truck response ({self.n_steps} steps)")
        buf = self._buf
        if k > 0 and self.n_lags > 0:
            p = self._pos - 1
            if p < 0:
                p = self.n_lags - 1
            row = buf[p]
            np.dot(self._G, f_prev, out=row)
            if not np.isfinite(row.sum()):
                row[:] = 0.0
                raise ValueError(f"f_prev: step {k} got NaN or infinite damper forces {np.asarray(f_prev)!r}")
            buf[p + self.n_lags] = row
            self._pos = p
        y = self._y
        if self.n_lags > 0 and self.n_in > 0:
            np.dot(self._W, buf[self._pos : self._pos + self.n_lags].reshape(-1), out=self._yu)
            np.take(self._yu, self._out_map, out=y)
            y += self._y_truck[k] if y_truck is None else y_truck
        else:
            y[:] = self._y_truck[k] if y_truck is None else y_truck
        self._k = k + 1
        return y

    def batch(self, f) -> np.ndarray:
        """y (n, n_out) for a force history f (n, n_in), f[k] = force of step k, by FFT.

        Equals calling :meth:`step` for k = 0..n-1 with f_prev = f[k-1], to round-off.
        """
        f = np.asarray(f, dtype=float)
        if f.ndim != 2 or f.shape[1] != self.n_in:
            raise ValueError(f"batch: f must be (n_steps, {self.n_in}), got {f.shape}")
        n = f.shape[0]
        if n > self.n_steps:
            raise ValueError(f"batch: {n} steps, the truck response has {self.n_steps}")
        if not np.all(np.isfinite(f)):
            raise ValueError("batch: f contains NaN or infinite values")
        y = self._y_truck[:n].copy()
        if n < 2 or self.n_lags == 0 or self.n_in == 0:
            return y
        L = min(self.n_lags, n - 1)  # lags beyond n-1 never act within the history
        nfft = _fft.next_fast_len(n + L, real=True)
        # y[k] += sum_{m=1}^{L} H[m] f[k-m]  ==  (H[1:] * f) full convolution shifted by one
        F = _fft.rfft(f, n=nfft, axis=0)  # (nf, n_in)
        chunk = max(1, int(2e7 // (nfft * max(1, self.n_in))))
        for o0 in range(0, self.n_out, chunk):
            o1 = min(self.n_out, o0 + chunk)
            Hf = _fft.rfft(self._H[:L, o0:o1, :], n=nfft, axis=0)  # (nf, no, n_in)
            Y = np.einsum("foj,fj->fo", Hf, F)
            conv = _fft.irfft(Y, n=nfft, axis=0)  # conv[i] = sum_m H[m+1] f[i-m]
            y[1:, o0:o1] += conv[: n - 1]
        return y


def _index_view(idx):
    """``idx`` (integer indices) as a slice when it is an increasing arithmetic progression.

    ``y[_index_view(idx)]`` selects the same elements as ``y[idx]``; a slice gives a view (no
    gather, no temporary).  Otherwise ``idx`` itself is returned.
    """
    idx = np.asarray(idx, dtype=int).reshape(-1)
    if idx.size == 1 and idx[0] >= 0:
        return slice(int(idx[0]), int(idx[0]) + 1)
    if idx.size >= 2 and idx[0] >= 0:
        step = int(idx[1] - idx[0])
        if step > 0 and np.all(np.diff(idx) == step):
            return slice(int(idx[0]), int(idx[-1]) + 1, step)
    return idx


class InterfaceMap:
    """The interface command of ARCHITECTURE step 2 from the engine's outputs.

    Damper j's commanded displacement is the bridge-point elongation along its axis less the
    brace elongation ``f_j[k-1] / k_brace_j`` (the brace is part of the numerical substructure;
    the explicit one-step lag is stable because k_damper / k_brace << 1).  The commanded velocity
    is the bridge-point elongation rate.  Subtracting the brace elongation *rate* too, as the
    backward difference ``(f_j[k-1] - f_j[k-2]) / (k_brace_j dt)`` (``brace_rate=True``), is
    unstable with the dampers' viscous branch: the force recursion f[k] ~ -a (f[k-1] - f[k-2])
    with a = c1 / (k_brace dt) ~ 0.56 at 0 A has a root at z ~ -1.08 (a 512 Hz oscillation that
    grows until the velocity interlock trips), so it is off by default and kept only to show this.
    ``k_brace = inf`` (or None) means a rigid brace.  No allocation per call.
    """

    def __init__(self, output_names, k_brace, dt: float, brace_rate: bool = False):
        names = list(output_names)
        n = len(k_brace)
        self.n_dampers = n
        self.i_disp = np.array([names.index(f"damper{j}.elongation") for j in range(n)], dtype=int)
        self.i_vel = np.array([names.index(f"damper{j}.elongation_rate") for j in range(n)], dtype=int)
        kb = np.array([np.inf if k is None else float(k) for k in k_brace])
        self.inv_k = np.where(np.isfinite(kb), 1.0 / kb, 0.0)
        self.dt = float(dt)
        self.brace_rate = bool(brace_rate)
        self.disp = np.zeros(n)
        self.vel = np.zeros(n)
        self._tmp = np.zeros(n)
        self._sel_disp = _index_view(self.i_disp)  # slices where regular: views, no gather
        self._sel_vel = _index_view(self.i_vel)

    def compute(self, y, f_prev, f_prev2):
        """(displacement_cmd, velocity_cmd), each (n_dampers,), internal buffers."""
        tmp = self._tmp
        np.multiply(self.inv_k, f_prev, out=tmp)
        np.subtract(y[self._sel_disp], tmp, out=self.disp)  # y_disp - inv_k f[k-1]
        if self.brace_rate:
            np.subtract(f_prev, f_prev2, out=tmp)
            np.multiply(self.inv_k, tmp, out=tmp)
            np.divide(tmp, self.dt, out=tmp)
            np.subtract(y[self._sel_vel], tmp, out=self.vel)  # y_vel - inv_k (f[k-1] - f[k-2]) / dt
        else:
            self.vel[:] = y[self._sel_vel]
        return self.disp, self.vel
