"""A small simply supported beam as a ModalModel, built here from closed-form sine modes.

It is a real (analytical) bridge model, independent of rths_bridge's builder, so the controller
tests run even while the bridge package changes: mass-normalised modes
phi_n(x) = sqrt(2/(m L)) sin(n pi x / L), bottom-fibre strain = -c w''(x), two vertical point
dampers at 0.15 L and 0.85 L running down to the abutments (as rths_bridge.beam with a 90 degree
angle): elongation -w(x_j), tension pulls the beam down (input shape +phi), so a passive damper
dissipates.
"""

import numpy as np

from rths_bridge.modal import ModalModel


def beam_model(n_modes=6, n_grid=21, L=23.05, m=11.7e3, EI=2e11 * 0.156074, c=2.57, zeta=0.05,
               ctrl=(0.25, 0.5, 0.75), damper_x=(0.15, 0.85)):
    n = np.arange(1, n_modes + 1)
    kn = n * np.pi / L
    omega = kn**2 * np.sqrt(EI / m)
    amp = np.sqrt(2.0 / (m * L))

    def phi(x):
        return amp * np.sin(np.outer(np.atleast_1d(x), kn))  # (n_x, n_modes)

    def strain(x):
        return c * kn**2 * phi(x)  # -c w'' with w'' = -kn^2 phi

    grid_x = np.linspace(0.0, L, n_grid)
    ctrl_x = np.asarray(ctrl) * L
    dx = np.asarray(damper_x) * L
    names = ([f"strain.ctrl{i}" for i in range(len(ctrl_x))] + [f"strain.grid{i}" for i in range(n_grid)]
             + ["midspan.displacement"] + [f"damper{j}.elongation" for j in range(len(dx))]
             + [f"damper{j}.elongation_rate" for j in range(len(dx))])
    nd = len(dx)
    oq = np.vstack([strain(ctrl_x), strain(grid_x), phi(L / 2), -phi(dx), np.zeros((nd, n_modes))])
    oqd = np.vstack([np.zeros((len(ctrl_x) + n_grid + 1 + nd, n_modes)), -phi(dx)])
    units = (["strain"] * (len(ctrl_x) + n_grid) + ["m"] + ["m"] * nd + ["m/s"] * nd)
    return ModalModel(
        omega=omega, zeta=np.full(n_modes, zeta), input_names=tuple(f"damper{j}" for j in range(nd)),
        input_shapes=phi(dx).T, output_names=tuple(names), output_units=tuple(units),
        output_q=oq, output_qdot=oqd,
        meta={"length_m": L, "grid_x_m": grid_x.tolist(), "ctrl_x_m": ctrl_x.tolist(), "bridge": {"mass_per_length": m}},
    )


