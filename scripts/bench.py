"""Throughput benchmark: particle-steps per second of the time step, compile time excluded.

Usage: .venv/bin/python scripts/bench.py [--sizes 1e4 1e5] [--repeats 5] [--steps 200]
       mpirun -n 2 .venv/bin/python scripts/bench.py ...   (strips; rank 0 reports)

For each size N (granular particles, the paper's column at h = 1.1 d, its d chosen to give
N), the step loop is timed over ``--steps`` steps, ``--repeats`` times after a warm-up; the
median is reported, with all particles held (granular + boundary) counted.
"""
import argparse
import json
import math
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import numpy as np  # noqa: E402

from psph.config import load  # noqa: E402
from psph.decomposition import Distributor  # noqa: E402
from psph.driver import initial_share  # noqa: E402
from psph.integrator import PHASES, Simulation  # noqa: E402


def d_for(n, L0=0.1, H0=0.05):
    """Spacing giving about n granular particles on the hexagonal lattice."""
    return math.sqrt(L0 * H0 / (n * math.sqrt(3) / 2))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=float, nargs="+", default=[1e4, 1e5])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--cs", type=float, default=30.0)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--json", help="write results here (rank 0)")
    args = ap.parse_args()
    dist = Distributor()
    results = []
    for n in args.sizes:
        d = d_for(n)
        cfg = load(None, [f"sph.d={d!r}", f"sph.cs={args.cs!r}", *args.overrides])
        ids, kind, state = initial_share(cfg, dist)
        sim = Simulation(cfg, dist, ids, kind, state)
        for _ in range(20):                      # compile and settle
            sim.step()
        ntot = dist.allsum_int(sim.parts.n_owned)
        ngran = dist.allsum_int(int(np.count_nonzero(sim.parts.owned("kind") == 0)))
        rates, phase_tot = [], dict.fromkeys(PHASES, 0.0)
        for _ in range(args.repeats):
            t0 = dict(sim.timers.t)
            dist.comm.Barrier()
            w0 = time.perf_counter()
            for _ in range(args.steps):
                sim.step()
            dist.comm.Barrier()
            wall = time.perf_counter() - w0
            rates.append(ntot * args.steps / wall)
            for k in PHASES:
                phase_tot[k] += sim.timers.t[k] - t0[k]
        med = statistics.median(rates)
        tot = sum(phase_tot.values()) or 1.0
        res = {"n_granular": ngran, "n_total": ntot, "d": d, "ranks": dist.size,
               "median_particle_steps_per_s": med,
               "per_rank": med / dist.size,
               "runs": rates, "phase_share": {k: v / tot for k, v in phase_tot.items()}}
        results.append(res)
        if dist.rank == 0:
            print(f"N = {ngran} granular + {ntot - ngran} boundary, {dist.size} rank(s): "
                  f"median {med:.3g} particle-steps/s ({med / dist.size:.3g} per rank), "
                  f"runs {', '.join(f'{r:.3g}' for r in rates)}", flush=True)
            print("   phases: " + ", ".join(f"{k} {100 * v:.0f}%"
                                           for k, v in res["phase_share"].items() if v > 0.005))
    if args.json and dist.rank == 0:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=1)


if __name__ == "__main__":
    main()
