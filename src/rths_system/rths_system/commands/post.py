"""./rths post BAG: the CI method's third phase: the recorded damper forces drive the full model off-line.

Every response (strains along the girder, damper-point displacements), the comparison with the
on-line result (a Table-2-like table), the strain range along the girder and the fatigue life by
the report's eq. (1), uncontrolled against controlled.  See docs/post-processing.md.
"""

from __future__ import annotations

NAME = "post"
HELP = "post-process a run bag: full-model responses from the recorded forces, Table-2 comparison, strain range, fatigue life (eq. 1)"


def add_arguments(p):
    from rths_system.fatigue import DEFAULT_CATEGORY, DETAIL_CONSTANT_KSI3, FatigueParams

    d = FatigueParams()
    p.add_argument("bag", help="bag directory written by ./rths run")
    p.add_argument("--json", default=None, metavar="OUT", help="write the results as JSON to OUT")
    p.add_argument("--plot", default=None, metavar="DIR", help="write the PNG plots into DIR")
    g = p.add_argument_group("fatigue life, eq. (1): Y = R_R A / (365 n ADTT_SL dF_eff^3), dF_eff = R_s E strain range")
    g.add_argument("--category", default=DEFAULT_CATEGORY, choices=list(DETAIL_CONSTANT_KSI3),
                   help=f"AASHTO detail category giving A (default {DEFAULT_CATEGORY}: end of a welded cover plate "
                        "on a steel girder's bottom flange)")
    g.add_argument("--detail-constant-mpa3", type=float, default=None, metavar="A",
                   help="detail constant A in MPa^3 (overrides --category's; E' = 1.278e11)")
    g.add_argument("--rr", type=float, default=d.R_R, help=f"resistance factor R_R (default {d.R_R}: minimum life)")
    g.add_argument("--n-cycles", type=float, default=d.n_cycles_per_truck,
                   help=f"n: stress-range cycles per truck passage (default {d.n_cycles_per_truck}: simple span > 12 m)")
    g.add_argument("--adtt-sl", type=float, default=d.adtt_sl,
                   help=f"ADTT_SL: trucks per day in one lane over the fatigue life (default {d.adtt_sl:g})")
    g.add_argument("--e-steel-gpa", type=float, default=d.E_Pa / 1e9, help=f"steel modulus E in GPa (default {d.E_Pa / 1e9:g})")
    g.add_argument("--rs", type=float, default=d.R_s, help=f"stress-range estimate factor R_s (default {d.R_s:g})")
    p.add_argument("--no-cache", action="store_true", help="rebuild the artifact instead of using the cache")
    p.add_argument("--no-hash-check", action="store_true",
                   help="accept a rebuilt model whose hash differs from the run's artifact_hash (results then describe another model)")


def run(args) -> int:
    import json
    import sys

    from rths_system.fatigue import MPA3_PA3, FatigueParams
    from rths_system.post import format_table2, plot_post, post_process

    params = FatigueParams(category=args.category,
                           A_Pa3=None if args.detail_constant_mpa3 is None else args.detail_constant_mpa3 * MPA3_PA3,
                           R_R=args.rr, n_cycles_per_truck=args.n_cycles, adtt_sl=args.adtt_sl,
                           E_Pa=args.e_steel_gpa * 1e9, R_s=args.rs)  # GPa -> Pa
    res = post_process(args.bag, params, cache=not args.no_cache, check_hash=not args.no_hash_check,
                       progress=lambda m: print(f"[rths] {m}", file=sys.stderr, flush=True))
    s = res.summary
    print(f"[rths] post {s['bag']}: {s['control']} / {s['mode']}, {s['n_steps']} steps "
          f"({s['duration_s']:.3f} s{'' if s['complete'] else ', cut short'}), artifact {s['artifact_hash']} "
          f"(hash {s['artifact_hash_check']})")
    print(format_table2(s["table2"]))
    print("  effect % = RTHS vs uncontrolled; error % = RTHS vs post-processed")
    sr = s["strain_range"]
    print(f"max strain range over the girder: uncontrolled {sr['max_over_length_ue']['uncontrolled']:.2f} ue "
          f"(x={sr['x_of_max_m']['uncontrolled']:.2f} m), controlled {sr['max_over_length_ue']['controlled']:.2f} ue "
          f"(x={sr['x_of_max_m']['controlled']:.2f} m), change {sr['reduction_pct']['max_over_length']:+.1f} %")
    print(f"midspan strain range: uncontrolled {sr['midspan_ue']['uncontrolled']:.2f} ue, controlled "
          f"{sr['midspan_ue']['controlled']:.2f} ue, change {sr['reduction_pct']['midspan']:+.1f} %")

    def yrs(v):
        return "inf" if v is None else f"{v:,.1f}"

    fat = s["fatigue"]
    for label, fz in (("max over girder", fat), ("midspan", fat["midspan"]),
                      (f"at x={fat['same_station']['x_m']:.2f} m", fat["same_station"])):
        ratio = fz["life_ratio"]
        print(f"fatigue life ({label}, category {params.category}): uncontrolled {yrs(fz['uncontrolled_years'])} y, "
              f"controlled {yrs(fz['controlled_years'])} y, ratio {'n/a' if ratio is None else f'{ratio:.3f}'}"
              + ("  [below the constant-amplitude threshold: infinite life by MBE]" if all(fz["infinite_life"].values()) else ""))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(s, fh, indent=1)
        print(f"[rths] results written to {args.json}")
    if args.plot:
        files = plot_post(res, args.plot)
        print(f"[rths] {len(files)} plots in {args.plot}: " + ", ".join(f.rsplit('/', 1)[-1] for f in files))
    return 0
