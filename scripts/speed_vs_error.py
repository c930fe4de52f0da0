"""Speed against error on the paper's column (a = 0.5): sweep resolution d and sound speed Cs.

Usage: .venv/bin/python scripts/speed_vs_error.py [--d 2e-3 1.4e-3 1e-3] [--cs 15 30 60]
                                                  [--tb 4] [--schemes paper full_stress]
                                                  [--set KEY=VALUE ...] [--outdir DIR]

For every scheme (``sph.scheme``) and (d, Cs) the default scene runs to t_b = --tb; recorded: wall time, particle-steps per
second, runout (L - L0)/L0 (L the front of the connected deposit, :func:`runs.deposit_extent`),
final height H/H0, the E_p(t_b) curve and the median of -sigma_yy / (rho0 g depth) over the
deposit's grains deeper than 3 d (1 at rest: the analytic answer the two schemes differ on
most). Errors are taken against the scheme's most faithful run of the sweep (finest d,
stiffest Cs), against the weight, and against experiment: for a = 0.5
Lube et al. (2005) give (L - L0)/L0 = lambda_1 a with lambda_1 = 1.2-1.8 (taken here as
1.5 +- 0.3, i.e. 0.75 +- 0.15) and an undisturbed top, H/H0 = 1. The resolution study (the
observed order of convergence at each Cs) uses the same runs. Writes speed_vs_error.md/.json
and speed_vs_error.png (error against wall time, every scheme in one figure, each scheme's
Pareto front marked).
"""
import argparse
import itertools
import json
import math
import os


from geostatic import settled_vertical_stress
from runs import parse_sweep_args, ep_error, results, run_all

EXP_RUNOUT, EXP_RUNOUT_TOL, EXP_HEIGHT = 0.75, 0.15, 1.0


def order(values, ratio):
    """Observed order from three values at resolutions in a constant ratio (nan if none)."""
    e1, e2 = abs(values[0] - values[1]), abs(values[1] - values[2])
    if e1 == 0 or e2 == 0:
        return float("nan")
    return math.log(e1 / e2) / math.log(ratio)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--d", type=float, nargs="+", default=[2e-3, 1.4e-3, 1e-3])
    ap.add_argument("--cs", type=float, nargs="+", default=[15.0, 30.0, 60.0])
    ap.add_argument("--tb", type=float, default=4.0)
    ap.add_argument("--schemes", nargs="+", default=["paper"],
                    help="sph.scheme values, each swept over the same grid, in one figure")
    args = parse_sweep_args(ap)
    grid = list(itertools.product(args.schemes, args.d, args.cs))
    # one scheme keeps the file names of a sweep without --schemes
    named = (lambda sc: f"-{sc}") if len(args.schemes) > 1 else (lambda sc: "")
    jobs = [dict(path=os.path.join(args.outdir, f"sve{args.tag}{named(sc)}-d{d:g}-cs{cs:g}.h5"),
                 reuse=args.reuse,
                 overrides=[f"sph.scheme={sc}", f"sph.d={d!r}", f"sph.cs={cs!r}",
                            f"time.tb_end={args.tb!r}", "output.snapshot_every_tb=1.0",
                            *args.overrides])
            for sc, d, cs in grid]
    # costliest first, so the workers finish together
    order_idx = sorted(range(len(jobs)), key=lambda k: grid[k][2] / grid[k][1] ** 3,
                       reverse=True)
    paths = dict(zip(order_idx, run_all([jobs[k] for k in order_idx], args.jobs)))
    rows, conv = [], []
    for sc in args.schemes:
        res = {(d, cs): dict(results(paths[k]), stress=settled_vertical_stress(paths[k]))
               for k, (s, d, cs) in enumerate(grid) if s == sc}
        ref_key = (min(args.d), max(args.cs))
        rows += error_rows(res, res[ref_key], sc)
        conv += [f"", f"Scheme {sc}:"] + convergence_table(res, args.d, args.cs)
    rows.sort(key=lambda x: x["wall_s"])
    text = "\n".join(table(rows) + conv)
    print(text)
    with open(os.path.join(args.outdir, f"speed_vs_error{args.tag}.md"), "w") as fh:
        fh.write(f"`scripts/speed_vs_error.py` (t_b = {args.tb}, schemes {args.schemes}, "
                 f"each against its own run at d = {1e3 * min(args.d):g} mm, "
                 f"Cs = {max(args.cs):g} m/s; experiment: (L-L0)/L0 = {EXP_RUNOUT} +- "
                 f"{EXP_RUNOUT_TOL}, H/H0 = 1; at rest -sigma_yy = rho0 g depth; extra settings "
                 f"{args.overrides}):\n\n{text}\n")
    with open(os.path.join(args.outdir, f"speed_vs_error{args.tag}.json"), "w") as fh:
        json.dump(rows, fh, indent=1)
    figure(rows, os.path.join(args.outdir, f"speed_vs_error{args.tag}.png"))


L0, H0 = 0.1, 0.05


def error_rows(res, ref, scheme="paper") -> list:
    """One row per run of ``scheme``: its cost and its errors against the reference run, against
    experiment and, at rest, against the weight (``stress``: the median of -sigma_yy /
    (rho0 g depth) in the deposit), sorted by wall time, with its place on the scheme's Pareto
    front of (wall time, E_p error)."""
    rows = []
    for (d, cs), r in res.items():
        ro = (r["front"] - L0) / L0
        hh = r["top"] / H0
        rows.append({
            "scheme": scheme, "d": d, "cs": cs, "n": r["n"], "steps": r["steps"], "wall_s": r["wall_s"],
            "pps": r["n"] * r["steps"] / r["wall_s"], "runout": ro, "height": hh,
            "err_runout_ref": abs(ro - (ref["front"] - L0) / L0),
            "err_height_ref": abs(hh - ref["top"] / H0),
            "err_ep_ref": ep_error(r, ref),
            "err_runout_exp": abs(ro - EXP_RUNOUT), "err_height_exp": abs(hh - EXP_HEIGHT),
            "stress": r["stress"], "err_stress": abs(r["stress"] - 1.0),
        })
    rows.sort(key=lambda x: x["wall_s"])
    best = math.inf
    for row in rows:
        row["pareto"] = row["err_ep_ref"] < best
        best = min(best, row["err_ep_ref"])
    return rows


def table(rows) -> list:
    """The rows as markdown lines."""
    lines = ["| scheme | d (mm) | Cs (m/s) | particles | steps | wall (s) | particle-steps/s | "
             "(L-L0)/L0 | H/H0 | err runout vs ref | err H vs ref | RMS E_p vs ref | "
             "err runout vs exp | err H vs exp | -sigma_yy/(rho0 g depth) | Pareto |",
             "|" + "---|" * 16]
    for r in rows:
        lines.append(f"| {r['scheme']} | {1e3 * r['d']:.2f} | {r['cs']:g} | {r['n']} | {r['steps']} | "
                     f"{r['wall_s']:.1f} | {r['pps']:.3g} | {r['runout']:.3f} | {r['height']:.3f} | "
                     f"{r['err_runout_ref']:.3f} | {r['err_height_ref']:.3f} | "
                     f"{r['err_ep_ref']:.4f} | {r['err_runout_exp']:.3f} | "
                     f"{r['err_height_exp']:.3f} | {r['stress']:.3f} | "
                     f"{'*' if r['pareto'] else ''} |")
    return lines


def convergence_table(res, d_list, cs_list) -> list:
    """Markdown lines of each Cs's runs over three d: the figures and their observed orders."""
    conv = ["", "| Cs (m/s) | runout at d = " + ", ".join(f"{1e3 * d:g}" for d in d_list) +
            " mm | observed order (runout) | H/H0 | observed order (H) | "
            "RMS E_p difference, d1-d2 and d2-d3 | observed order (E_p) |",
            "|---|---|---|---|---|---|---|"]
    ds = sorted(d_list, reverse=True)
    if len(ds) != 3:
        return conv
    ratio = ds[0] / ds[1]
    for cs in cs_list:
        ro = [(res[(d, cs)]["front"] - L0) / L0 for d in ds]
        hh = [res[(d, cs)]["top"] / H0 for d in ds]
        e12 = ep_error(res[(ds[0], cs)], res[(ds[1], cs)])
        e23 = ep_error(res[(ds[1], cs)], res[(ds[2], cs)])
        p_ep = math.log(e12 / e23) / math.log(ratio) if e12 > 0 and e23 > 0 else float("nan")
        conv.append(f"| {cs:g} | {', '.join(f'{v:.3f}' for v in ro)} | {order(ro, ratio):.2f} "
                    f"| {', '.join(f'{v:.3f}' for v in hh)} | {order(hh, ratio):.2f} "
                    f"| {e12:.4f}, {e23:.4f} | {p_ep:.2f} |")
    return conv


def figure(rows, path) -> None:
    """Error against wall time, log-log, every scheme in one figure: E_p against the scheme's
    finest run, runout against experiment, the deposit's vertical stress against its weight;
    filled markers on the scheme's Pareto front."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, 3, figsize=(14, 4))
    schemes = list(dict.fromkeys(r["scheme"] for r in rows))
    for ax, key, label in ((axs[0], "err_ep_ref", "RMS E_p error vs the scheme's finest run"),
                           (axs[1], "err_runout_exp", "|runout - experiment| / L0"),
                           (axs[2], "err_stress", "|median -sigma_yy/(rho0 g depth) - 1|")):
        for c, sc in enumerate(schemes):
            # the scheme's reference run has no E_p error by construction
            mine = [r for r in rows if r["scheme"] == sc
                    and not (key == "err_ep_ref" and r["err_ep_ref"] == 0.0)]
            for r in mine:
                y = max(r[key], 1e-5)
                ax.loglog(r["wall_s"], y, "os"[c % 2], color=f"C{c}",
                          fillstyle="full" if r["pareto"] else "none",
                          label=sc if r is mine[0] else None)
                ax.annotate(f"{1e3 * r['d']:.1f}/{r['cs']:g}", (r["wall_s"], y), fontsize=7)
        ax.set(xlabel="wall time (s)", ylabel=label)
        ax.legend(fontsize=8)
    axs[0].set_title("labels: d (mm) / Cs (m/s); filled: the Pareto front of E_p error",
                     fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120, bbox_inches="tight")


if __name__ == "__main__":
    main()
