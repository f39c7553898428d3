"""Strain-factor calibration and the mode-count convergence table of the beam.

``python -m rths_bridge.calibration`` prints both (used for docs/bridge.md):

* calibration: the uncontrolled (truck only, no damper force) maximum curvature range over the
  length for the default beam, section-2 truck at 29 m/s and default run; the strain factor that
  makes the maximum strain range over the length the report's 45 microstrain (section 2.3);
* convergence: strain-range metrics and the strain history error against a 400-mode reference.
"""

from __future__ import annotations

import numpy as np

from rths_bridge.beam import build_beam
from rths_bridge.config import BeamConfig, DamperLayout, RunConfig, TruckConfig
from rths_bridge.kernels import discretize, truck_response
from rths_bridge.metrics import grid_indices, response_metrics

REPORT_MAX_STRAIN_RANGE_UE = 45.0  # report section 2.3 / Figure 10, uncontrolled


def uncontrolled(bridge: BeamConfig | None = None, truck: TruckConfig | None = None, run: RunConfig | None = None):
    """(model, t, y, metrics) of the truck crossing with no damper force."""
    run = run or RunConfig()
    model, ex = build_beam(bridge or BeamConfig(), truck or TruckConfig(), DamperLayout(per_end=0), run)
    y = truck_response(model, discretize(model, ex.dt, run.method), ex)
    met = response_metrics(ex.t, y, model.output_names, model.meta, model.frequencies_hz)
    return model, ex.t, y, met


def calibrated_strain_factor(bridge: BeamConfig | None = None, truck: TruckConfig | None = None, run: RunConfig | None = None,
                             target_ue: float = REPORT_MAX_STRAIN_RANGE_UE) -> float:
    _, _, _, met = uncontrolled(bridge, truck, run)
    return target_ue * 1e-6 / met["max_curvature_range_over_length_per_m"]


def convergence_table(modes=(5, 10, 20, 30, 40, 60, 100, 200), reference_modes: int = 400, bridge: BeamConfig | None = None):
    """Rows (modes, max range ue, rel. err, midspan range ue, rel. err, history err) vs the reference."""
    base = bridge or BeamConfig()

    def run(n):
        from dataclasses import replace

        model, t, y, met = uncontrolled(replace(base, modes=n))
        return y[:, grid_indices(model.output_names)], met

    yr, mr = run(reference_modes)
    peak = np.max(np.abs(yr))
    rows = []
    for n in modes:
        yn, mn = run(n)
        rows.append(
            (
                n,
                mn["max_strain_range_over_length_ue"],
                mn["max_strain_range_over_length_ue"] / mr["max_strain_range_over_length_ue"] - 1,
                mn["midspan_strain_range_ue"],
                mn["midspan_strain_range_ue"] / mr["midspan_strain_range_ue"] - 1,
                float(np.max(np.abs(yn - yr)) / peak),
            )
        )
    return rows, mr


def main() -> int:
    model, t, y, met = uncontrolled()
    sf_now = model.meta["strain_factor_m"]
    sf = REPORT_MAX_STRAIN_RANGE_UE * 1e-6 / met["max_curvature_range_over_length_per_m"]
    print("uncontrolled, default beam/truck/run:")
    print(f"  max curvature range over the length: {met['max_curvature_range_over_length_per_m']:.6e} 1/m "
          f"at x = {met['x_of_max_strain_range_m']:.3f} m")
    print(f"  midspan curvature range:             {met['midspan_curvature_range_per_m']:.6e} 1/m")
    print(f"  strain factor for {REPORT_MAX_STRAIN_RANGE_UE} ue: {sf:.6f} m (default in config: {sf_now} m)")
    print(f"  with the default: max strain range {met['max_strain_range_over_length_ue']:.3f} ue, "
          f"midspan strain range {met['midspan_strain_range_ue']:.3f} ue (report: 45 and 40)")
    rows, _ = convergence_table()
    print("\nconvergence against 400 modes (default grid, truck only):")
    print("| modes | max strain range (ue) | rel. diff | midspan strain range (ue) | rel. diff | max history error / peak |")
    print("|---|---|---|---|---|---|")
    for n, a, ea, b, eb, eh in rows:
        print(f"| {n} | {a:.3f} | {100 * ea:+.2f} % | {b:.3f} | {100 * eb:+.2f} % | {100 * eh:.2f} % |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
