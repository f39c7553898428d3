"""How the online outputs of an artifact map onto the graph's messages (plain Python).

The online outputs (``Artifact.online_outputs``) are split into the damper-axis elongations
``damper{j}.elongation``, their rates ``damper{j}.elongation_rate``, the controller strains
``strain.ctrl{i}`` and the rest (``extra``, e.g. ``midspan.displacement``), in that order of
fields, each in artifact order.  :meth:`OnlineLayout.join` puts the parts back into one vector in
artifact order, exactly (no arithmetic), so the convolution node sees the same ``y_t[k]`` as the
off-line loop.
"""

from __future__ import annotations

import numpy as np


class OnlineLayout:
    def __init__(self, online_outputs):
        names = list(online_outputs)
        self.names = tuple(names)
        n_d = sum(1 for n in names if n.startswith("damper") and n.endswith(".elongation"))
        self.n_dampers = n_d
        self.i_disp = np.array([names.index(f"damper{j}.elongation") for j in range(n_d)], dtype=int)
        self.i_vel = np.array([names.index(f"damper{j}.elongation_rate") for j in range(n_d)], dtype=int)
        self.i_strain = np.array([i for i, n in enumerate(names) if n.startswith("strain.ctrl")], dtype=int)
        used = set(self.i_disp) | set(self.i_vel) | set(self.i_strain)
        self.i_extra = np.array([i for i in range(len(names)) if i not in used], dtype=int)
        self.n = len(names)

    def split_rows(self, y):
        """(disp, vel, strain, extra) column blocks of y (..., n_online)."""
        y = np.asarray(y)
        return (np.ascontiguousarray(y[..., self.i_disp]), np.ascontiguousarray(y[..., self.i_vel]),
                np.ascontiguousarray(y[..., self.i_strain]), np.ascontiguousarray(y[..., self.i_extra]))

    def join(self, disp, vel, strain, extra, out=None):
        """The online vector from its parts (inverse of :meth:`split_rows` for one row)."""
        y = np.empty(self.n) if out is None else out
        y[self.i_disp] = disp
        y[self.i_vel] = vel
        y[self.i_strain] = strain
        y[self.i_extra] = extra
        return y
