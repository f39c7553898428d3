"""Benchmark and validation run of the shell FE model (issue 7).

    OMP_NUM_THREADS=1 python benchmarks/bench_fe.py [--mesh report|coarse|<h>] [--out out/bench_fe_report.json]

Measures, at the chosen density (default: report, >= 263,178 equations):
- precompute wall time and peak memory (RSS): OpenSees eigen + adjoint static solves + reduced
  model + truck response + kernels (the artifact), from scratch (no cache);
- the CI method's per-step cost (``ConvolutionEngine.step``, online outputs and all outputs)
  against one step of implicit time integration of the same model (OpenSees Newmark, average
  acceleration, Rayleigh damping, Mumps, linear with the factorisation reused ("factor once") and
  with a refactorisation every step), ratio;
- validation numbers: first frequency, peak strains G3/G4 at midspan, peak damper-axis
  displacements (uncontrolled), and the parked-truck static check (modal sum with/without the
  static correction against a direct static solve).
The basis it computes is stored in the FE cache, so a following ``./rths precompute --model fe``
with the same options is a cache hit.  Prints a summary; writes JSON and PNG plots.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src" / "rths_bridge"))

import numpy as np  # noqa: E402


def rss_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2  # ru_maxrss in kB on Linux


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh", default="report")
    ap.add_argument("--out", default=None)
    ap.add_argument("--implicit-steps", type=int, default=20)
    args = ap.parse_args(argv)
    mesh = args.mesh
    try:
        mesh = float(mesh)
    except ValueError:
        pass
    out = Path(args.out or ROOT / "out" / f"bench_fe_{args.mesh}.json")
    out.parent.mkdir(parents=True, exist_ok=True)

    from rths_bridge.artifact import build_artifact, default_cache_dir
    from rths_bridge.config import BeamConfig, RunConfig, TruckConfig
    from rths_bridge.convolution import ConvolutionEngine
    from rths_bridge.fe import api, reduction as R, transient as T
    from rths_bridge.fe.config import FEConfig
    from rths_bridge.fe.model import UZ

    def say(msg):
        print(f"[bench_fe {time.strftime('%H:%M:%S')}] {msg}", flush=True)

    res: dict = {"mesh": args.mesh}
    cfg = FEConfig.from_dict({"mesh": mesh}, where="bridge.fe")
    truck = TruckConfig(name="section3")
    run = RunConfig()

    # ---- precompute from scratch ------------------------------------------------------------
    t0 = time.perf_counter()
    basis, fe = R.compute_basis(cfg, progress=say, keep_solver=True)
    t_basis = time.perf_counter() - t0
    api.save_basis(cfg, basis, progress=say)
    t1 = time.perf_counter()
    model, exc = api.build_fe_model(bridge=cfg, truck=truck, run=run, progress=say)
    art = build_artifact(model, exc, run.method, run.tolerance, progress=say)
    try:
        art.save(default_cache_dir() / f"{art.meta['model_hash']}.npz")
    except Exception as e:  # the cache is a convenience here
        say(f"artifact not cached ({e})")
    t_pre = time.perf_counter() - t0
    res["precompute"] = {
        "wall_time_s": t_pre, "basis_s": t_basis, "reduced_model_and_artifact_s": time.perf_counter() - t1,
        "peak_rss_gb": rss_gb(), "equations": basis.info["equations"], "nodes": basis.info["nodes"],
        "shell_elements": basis.info["shell_elements"], "eigen_s": basis.info["time_eigen_s"],
        "static_solves": basis.info["n_static_solves"], "static_s": basis.info["time_static_s"],
        "modes_requested": basis.info["eigen_requested"], "modes_kept": basis.info["modes_kept"],
        "cutoff_hz": cfg.cutoff_hz, "n_taps": int(art.kernels.shape[0]), "n_steps": int(art.n_steps),
    }
    say(f"precompute: {t_pre:.1f} s, peak RSS {rss_gb():.2f} GB, {basis.info['equations']} equations")
    f_hz = model.frequencies_hz
    res["natural_frequencies_hz"] = f_hz.tolist()

    # ---- validation: truck response ---------------------------------------------------------
    names = list(model.output_names)
    y = art.y_truck

    def peak(nm, sign=1.0):
        v = sign * y[:, names.index(nm)]
        return float(v.max()), float(art.t[int(v.argmax())])

    val = {"f1_hz": float(f_hz[0])}
    for nm in ("strain.G3.mid", "strain.G4.mid", "strain.G3.north", "strain.G3.south", "strain.G4.north",
               "strain.G4.south", "strain.ctrl0", "strain.ctrl1", "strain.ctrl2"):
        val[nm] = peak(nm)
    for j in range(model.n_inputs):
        val[f"damper{j}.elongation(-)"] = peak(f"damper{j}.elongation", -1.0)
        val[f"damper{j}.dx(abs)"] = float(np.abs(y[:, names.index(f"damper{j}.dx")]).max())
        val[f"damper{j}.dy(-)"] = peak(f"damper{j}.dy", -1.0)
    val["midspan.displacement"] = peak("midspan.displacement")
    res["validation"] = val

    # ---- parked truck: modal sum vs corrected vs direct static solve -----------------------
    spec = R.output_spec(fe.mesh)
    t_pk = val["strain.G3.mid"][1]
    W = api.truck_load_matrix(basis, cfg, exc_truck(truck), np.array([t_pk]))
    deck = fe.mesh.deck_nodes.ravel()
    loads = [(int(deck[c]), UZ, -v) for c, v in zip(W.indices, W.data)]
    fe.static(loads)
    col = {k: i for i, k in enumerate(basis.keys)}
    direct = {nm: fe.disp_values(spec.functionals[k]) for nm, k, r in zip(spec.names, spec.keys, spec.rate) if not r}
    p = -(W @ basis.phi_deck)[0]
    park = {"first_axle_x_m": float(t_pk * truck.truck().speed_mps), "rows": []}
    for nm in ("strain.G3.mid", "strain.G4.mid", "strain.G3.north", "strain.G3.south", "damper0.elongation",
               "damper1.elongation", "midspan.displacement"):
        k = spec.keys[spec.names.index(nm)]
        row = {"output": nm, "direct": direct[nm]}
        for n in sorted({5, 10, 20, 40, basis.omega.size}):
            n = min(n, basis.omega.size)
            modal = float(np.sum(basis.phi_func[col[k], :n] * p[:n] / basis.omega[:n] ** 2))
            row[f"modal_{n}"] = modal
            row[f"modal_{n}_err_pct"] = 100 * (modal - direct[nm]) / abs(direct[nm])
        corr = float(-(W @ basis.r_deck[:, col[k]])[0])
        row["corrected"] = corr
        row["corrected_err_pct"] = 100 * (corr - direct[nm]) / abs(direct[nm])
        park["rows"].append(row)
    res["parked_truck"] = park

    # ---- CI per-step cost --------------------------------------------------------------------
    ci = {}
    for label, outs in (("online", model.meta["online_outputs"]), ("all", None)):
        eng = ConvolutionEngine(art, outputs=outs)
        f_prev = np.zeros(eng.n_in)
        n = art.n_steps
        ts = time.perf_counter()
        for k in range(n):
            eng.step(k, f_prev)
            f_prev = np.full(eng.n_in, 1e3 * np.sin(0.01 * k))
        ci[label] = {"per_step_s": (time.perf_counter() - ts) / n, "n_outputs": eng.n_out, "n_taps": int(art.kernels.shape[0])}
    res["ci_step"] = ci
    say(f"CI step: {ci['online']['per_step_s'] * 1e6:.1f} us (online outputs), {ci['all']['per_step_s'] * 1e6:.1f} us (all)")

    # ---- implicit time integration of the same model ----------------------------------------
    dl = R.damper_loads(fe.mesh)
    a0, a1 = T.rayleigh_coefficients(float(f_hz[0]), 30.0, cfg.damping_ratio)
    n_imp = max(3, args.implicit_steps)
    force = np.concatenate([[0.0], np.full(n_imp, 10e3)])
    outs = {nm: spec.functionals[spec.keys[spec.names.index(nm)]] for nm in model.meta["online_outputs"]
            if not nm.endswith("rate")}
    imp = {}
    for label, fo, steps in (("factor_once", True, n_imp + 1), ("refactor_each_step", False, 4)):
        r = T.newmark(fe, dl[0], force[:steps], run.dt, outs, a0, a1, factor_once=fo)
        st = r["step_seconds"]
        imp[label] = {"first_step_s": float(st[0]), "per_step_s": float(np.mean(st[1:])), "steps_timed": int(st.size - 1)}
        say(f"implicit ({label}): first step {st[0]:.2f} s, then {np.mean(st[1:]):.3f} s per step")
    res["implicit_step"] = imp
    res["ratio_implicit_over_ci"] = {
        f"{a}/{b}": imp[a]["per_step_s"] / ci[b]["per_step_s"] for a in imp for b in ci}
    res["peak_rss_gb_total"] = rss_gb()
    res["realtime_budget_s"] = run.dt

    out.write_text(json.dumps(res, indent=1) + "\n")
    say(f"written {out}")
    _plots(art, model, out.with_suffix(".png"))
    _summary(res)
    return 0


def exc_truck(truck_cfg):
    return truck_cfg.truck()


def _plots(art, model, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(model.output_names)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for nm in ("strain.G3.mid", "strain.G4.mid", "strain.G3.north"):
        ax[0].plot(art.t, 1e6 * art.y_truck[:, names.index(nm)], label=nm)
    ax[0].set_xlabel("t (s)")
    ax[0].set_ylabel("strain (microstrain)")
    ax[0].legend()
    ax[0].set_title("truck response, FE model (uncontrolled)")
    for j in range(model.n_inputs):
        for c in ("elongation", "dx", "dy"):
            ax[1].plot(art.t, 1e3 * art.y_truck[:, names.index(f"damper{j}.{c}")], label=f"damper{j}.{c}")
    ax[1].set_xlabel("t (s)")
    ax[1].set_ylabel("mm")
    ax[1].legend(fontsize=7)
    ax[1].set_title("damper points (damper0 north, damper1 south)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _summary(res):
    p = res["precompute"]
    v = res["validation"]
    print(f"\nFE model, mesh {res['mesh']}: {p['equations']} equations, {p['modes_kept']} modes kept (<= {p['cutoff_hz']} Hz)")
    print(f"precompute {p['wall_time_s']:.1f} s (eigen {p['eigen_s']:.1f} s, {p['static_solves']} static solves "
          f"{p['static_s']:.1f} s), peak RSS {p['peak_rss_gb']:.2f} GB")
    print(f"f1 = {v['f1_hz']:.3f} Hz; peak strain G3 {1e6 * v['strain.G3.mid'][0]:.1f}, G4 {1e6 * v['strain.G4.mid'][0]:.1f} microstrain")
    print(f"peak damper-axis displacement north {1e3 * v['damper0.elongation(-)'][0]:.3f} mm, "
          f"south {1e3 * v['damper1.elongation(-)'][0]:.3f} mm")
    for row in res["parked_truck"]["rows"]:
        errs = ", ".join(f"{k[6:-8]} modes {row[k]:+.1f}%" for k in row if k.startswith("modal_") and k.endswith("err_pct"))
        print(f"parked truck {row['output']}: {errs}; corrected {row['corrected_err_pct']:+.1e}%")
    for a, r in res["ratio_implicit_over_ci"].items():
        print(f"implicit/CI per-step ratio {a}: {r:.3g}")


if __name__ == "__main__":
    sys.exit(main())
