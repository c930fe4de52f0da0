"""Throughput benchmark: particle-steps per second of the time step, compile time excluded.

Usage: .venv/bin/python scripts/bench.py [--sizes 1e4 1e5] [--repeats 5] [--steps 200]
           [--order morton]
       mpirun -n 2 .venv/bin/python scripts/bench.py ...   (strips; rank 0 reports)
       .venv/bin/python scripts/bench.py --against WORKTREE [--sizes ...] [--repeats 5]

With ``--against``, another checkout of psph (a git worktree of an older commit, say) is
timed in the same invocation: for each size, ``--repeats`` rounds each run this tree's and
that tree's benchmark once, one after the other in fresh processes (each with its own
warm-up), and the ratio of the medians (this / that) is printed.

For each size N (granular particles, the paper's column at h = 1.1 d, its d chosen to give
N), the step loop is timed over ``--steps`` steps, ``--repeats`` times after a warm-up; the
median is reported, with all particles held (granular + boundary) counted.  Beside it: the
interacting pairs per second (list entries closer than h, of the owned rows, each pair
counted from both sides), the memory held per particle (every per-particle array and the
neighbour lists, at their allocated size, over all ranks, divided by the particle count) and
each phase's share of the step.
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time


import numpy as np

from psph.config import load
from psph.decomposition import Distributor
from psph.driver import initial_share
from psph.integrator import PHASES, Simulation


def d_for(n, L0=0.1, H0=0.05):
    """Spacing giving about n granular particles on the hexagonal lattice."""
    return math.sqrt(L0 * H0 / (n * math.sqrt(3) / 2))


def memory_bytes(sim) -> int:
    """Bytes of the particle arrays and neighbour lists this rank holds (allocated sizes)."""
    p, nl = sim.parts, sim.nlist
    held = sum(getattr(p, f).nbytes for f in p.fields if getattr(p, f) is not None)
    return held + sum(a.nbytes for a in vars(nl).values() if isinstance(a, np.ndarray))


def interacting_pairs(sim) -> int:
    """List entries of the owned rows with r < h (the pairs the step's sums visit)."""
    p, nl = sim.parts, sim.nlist
    return int(np.count_nonzero(nl.fw[: nl.offsets[p.n_owned]]))


def morton_order(x: np.ndarray, cell: float) -> np.ndarray:
    """Permutation of the points ``x`` along the Z-order (Morton) curve of square cells of
    side ``cell``: the cells' 16-bit indices interleaved, the points in a cell kept in order."""
    def spread(v):
        v = v & 0xFFFF
        v = (v | (v << 8)) & 0x00FF00FF
        v = (v | (v << 4)) & 0x0F0F0F0F
        v = (v | (v << 2)) & 0x33333333
        return (v | (v << 1)) & 0x55555555
    ix = np.floor((x[:, 0] - x[:, 0].min()) / cell).astype(np.int64)
    iy = np.floor((x[:, 1] - x[:, 1].min()) / cell).astype(np.int64)
    return np.argsort(spread(ix) | (spread(iy) << 1), kind="stable")


def one_run(root, n, args):
    """Median particle-steps/s of one fresh process of ``root``'s bench at size ``n``."""
    with tempfile.NamedTemporaryFile(suffix=".json") as tmp:
        cmd = [sys.executable, os.path.join(root, "scripts", "bench.py"), "--sizes", str(n),
               "--repeats", "1", "--steps", str(args.steps), "--cs", str(args.cs),
               "--json", tmp.name]
        for o in args.overrides:
            cmd += ["--set", o]
        env = dict(os.environ, PYTHONPATH=root)
        subprocess.run(cmd, env=env, check=True, capture_output=True)
        with open(tmp.name) as fh:
            return json.load(fh)[0]["median_particle_steps_per_s"]


def compare(args):
    """Interleaved runs of this tree and ``args.against``; print medians and their ratio."""
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    there = os.path.abspath(args.against)
    out = []
    for n in args.sizes:
        new, old = [], []
        for _ in range(args.repeats):
            new.append(one_run(here, n, args))
            old.append(one_run(there, n, args))
        mn, mo = statistics.median(new), statistics.median(old)
        out.append({"n": n, "this": new, "that": old, "ratio": mn / mo})
        print(f"N = {n:.0e}: this tree median {mn:.3g} particle-steps/s "
              f"({', '.join(f'{r:.3g}' for r in new)}); {there}: median {mo:.3g} "
              f"({', '.join(f'{r:.3g}' for r in old)}); ratio {mn / mo:.3f}", flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=float, nargs="+", default=[1e4, 1e5])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--cs", type=float, default=30.0)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--json", help="write results here (rank 0)")
    ap.add_argument("--order", choices=("scene", "morton"), default="scene",
                    help="memory order of the particles at the start: the scene's (the "
                         "lattice's rows), or along a Morton curve of cells of 2 d with the "
                         "ids renumbered in that order (rows are summed in id order)")
    ap.add_argument("--against", metavar="WORKTREE",
                    help="another psph checkout to time in the same invocation (one rank)")
    args = ap.parse_args()
    if args.against:
        return compare(args)
    dist = Distributor()
    results = [bench_size(args, dist, n) for n in args.sizes]
    if args.json and dist.rank == 0:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=1)


def bench_size(args, dist, n) -> dict:
    """Time the step of the paper's column with about ``n`` granular particles; print and
    return the figures (rank 0 prints)."""
    d = d_for(n)
    # the paper's column and model, as every figure of docs/performance.md (the schema's
    # default model is now mu(I)); --set material.model=... times another
    cfg = load(None, [f"sph.d={d!r}", f"sph.cs={args.cs!r}", 'sph.scheme="paper"',
                      'material.model="hypoplastic"', *args.overrides])
    ids, kind, values = initial_share(cfg, dist)
    if args.order == "morton":
        perm = morton_order(values["x"], 2.0 * d)
        ids, kind = np.sort(ids), kind[perm]
        values = {k: v[perm] for k, v in values.items()}
    sim = Simulation(cfg, dist, ids, kind, values)
    for _ in range(20):                      # compile and settle
        sim.step()
    ntot = dist.allsum_int(sim.parts.n_owned)
    ngran = dist.allsum_int(int(np.count_nonzero(sim.parts.owned("kind") == 0)))
    rates, phase_tot = time_steps(sim, dist, ntot, args.steps, args.repeats)
    med = statistics.median(rates)
    tot = sum(phase_tot.values()) or 1.0
    pairs = dist.allsum_int(interacting_pairs(sim))
    nbytes = dist.allsum_int(memory_bytes(sim))
    res = {"n_granular": ngran, "n_total": ntot, "d": d, "ranks": dist.size,
           "median_particle_steps_per_s": med,
           "per_rank": med / dist.size,
           "pairs_per_particle": pairs / ntot,
           "median_pairs_per_s": med * pairs / ntot,
           "bytes_per_particle": nbytes / ntot,
           "runs": rates, "phase_share": {k: v / tot for k, v in phase_tot.items()}}
    if dist.rank == 0:
        print(f"N = {ngran} granular + {ntot - ngran} boundary, {dist.size} rank(s): "
              f"median {med:.3g} particle-steps/s ({med / dist.size:.3g} per rank), "
              f"runs {', '.join(f'{r:.3g}' for r in rates)}", flush=True)
        print(f"   {res['median_pairs_per_s']:.3g} interacting pairs/s "
              f"({res['pairs_per_particle']:.1f} per particle); "
              f"{res['bytes_per_particle']:.0f} bytes per particle held", flush=True)
        print("   phases: " + ", ".join(f"{k} {100 * v:.0f}%"
                                       for k, v in res["phase_share"].items() if v > 0.005))
    return res



def time_steps(sim, dist, ntot, steps, repeats):
    """Particle-steps per second of ``repeats`` rounds of ``steps`` steps, and the seconds
    spent in each phase over them all."""
    rates, phase_tot = [], dict.fromkeys(PHASES, 0.0)
    for _ in range(repeats):
        t0 = dict(sim.timers.t)
        dist.comm.Barrier()
        w0 = time.perf_counter()
        for _ in range(steps):
            sim.step()
        dist.comm.Barrier()
        wall = time.perf_counter() - w0
        rates.append(ntot * steps / wall)
        for k in PHASES:
            phase_tot[k] += sim.timers.t[k] - t0[k]
    return rates, phase_tot

if __name__ == "__main__":
    main()
