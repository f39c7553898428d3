"""Modal truncation study of the FE model: truck response peaks against the number of modes,
with and without the static correction (``python -m rths_bridge.fe.convergence --mesh report``).

Uses the cached basis (run ``./rths precompute --model fe --mesh ...`` or benchmarks/bench_fe.py
first; otherwise it is computed).  Reference: all kept modes with the correction.  Writes JSON
and a PNG next to ``--out``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

OUTPUTS = ("strain.G3.mid", "strain.G4.mid", "strain.G3.north", "strain.G3.south", "damper0.elongation",
           "damper1.elongation")


def truncated(basis, n: int):
    return dataclasses.replace(basis, omega=basis.omega[:n], phi_func=basis.phi_func[:, :n],
                               phi_in=basis.phi_in[:n], phi_deck=basis.phi_deck[:, :n])


def study(mesh="report", counts=(3, 5, 10, 20, 40), progress=None) -> dict:
    from rths_bridge.config import RunConfig, TruckConfig
    from rths_bridge.kernels import discretize, truck_response
    from rths_bridge.trucks import TruckExcitation

    from . import api, reduction as R
    from .config import FEConfig
    from .model import build_mesh

    cfg = FEConfig.from_dict({"mesh": mesh}, where="bridge.fe")
    basis = api.load_or_compute_basis(cfg, progress=progress)
    spec = R.output_spec(build_mesh(cfg))
    tr = TruckConfig(name="section3").truck()
    run = RunConfig()
    t = np.arange(run.n_steps(cfg.span_m, tr)) * run.dt
    W = api.truck_load_matrix(basis, cfg, tr, t)
    rows = []
    nmax = basis.omega.size
    for n in sorted({c for c in counts if c < nmax} | {nmax}):
        b = truncated(basis, n)
        for corr in (False, True):
            c = dataclasses.replace(cfg, static_correction=corr)
            model = R.modal_model(b, spec, c)
            p, res = R.truck_excitation_arrays(b, spec, c, W, run.dt)
            y = truck_response(model, discretize(model, run.dt, "zoh"), TruckExcitation(run.dt, p, res))
            peaks = {}
            for nm in OUTPUTS:
                v = y[:, spec.names.index(nm)]
                peaks[nm] = float(v.max() if nm.startswith("strain") else -v.min())
            rows.append({"modes": n, "f_max_hz": float(b.omega[-1] / (2 * np.pi)), "static_correction": corr,
                         "peaks": peaks})
    ref = rows[-1]["peaks"]
    for r in rows:
        r["error_pct"] = {k: 100 * (v - ref[k]) / abs(ref[k]) for k, v in r["peaks"].items()}
    return {"mesh": mesh, "reference": "all kept modes with static correction", "rows": rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="FE modal truncation study")
    ap.add_argument("--mesh", default="report")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    mesh = a.mesh
    try:
        mesh = float(mesh)
    except ValueError:
        pass
    res = study(mesh, progress=lambda m: print(m, file=sys.stderr))
    out = Path(a.out or f"out/fe_convergence_{a.mesh}.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=1) + "\n")
    print(f"{'modes':>5} {'f_max Hz':>8} {'corr':>5} " + " ".join(f"{k:>20}" for k in OUTPUTS))
    for r in res["rows"]:
        print(f"{r['modes']:5d} {r['f_max_hz']:8.2f} {str(r['static_correction']):>5} "
              + " ".join(f"{r['error_pct'][k]:+19.2f}%" for k in OUTPUTS))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for corr, ls in ((False, "--"), (True, "-")):
        rr = [r for r in res["rows"] if r["static_correction"] == corr]
        for k in ("strain.G3.mid", "strain.G3.north", "damper0.elongation"):
            ax.plot([r["modes"] for r in rr], [abs(r["error_pct"][k]) + 1e-6 for r in rr], ls, marker="o",
                    label=f"{k} {'corrected' if corr else 'modal only'}")
    ax.set_yscale("log")
    ax.set_xlabel("modes kept")
    ax.set_ylabel("|error of peak| (%)")
    ax.set_title(f"FE truck response vs modes ({a.mesh} mesh)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out.with_suffix(".png"), dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
