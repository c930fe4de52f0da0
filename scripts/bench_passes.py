"""Each pass of the step timed alone: ns per particle held, per call.

Usage: .venv/bin/python scripts/bench_passes.py [--n 1e4] [--calls 300] [--set KEY=VALUE ...]

Builds the paper's column as ``scripts/bench.py`` does (h = 1.1 d, Cs = 30 m/s, the
hypoplastic model unless ``--set material.model=...``), takes 20 steps, then times the pair
pass (with the volumes and pressures), the stress model's update, the wall stress, the
momentum equation and a whole step, each ``--calls`` times in a row, the median of three
rounds.  A pass timed alone finds its data in cache more often than inside a step, so the
parts add up to less than the step.  Compare two trees as ratios, in one sitting.
"""
import argparse
import math
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from psph.config import load  # noqa: E402
from psph.decomposition import Distributor  # noqa: E402
from psph.driver import initial_share  # noqa: E402
from psph.integrator import Simulation  # noqa: E402


def timed(f, calls):
    """Median seconds per call of ``f`` over three rounds of ``calls`` calls."""
    f()
    rounds = []
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(calls):
            f()
        rounds.append((time.perf_counter() - t0) / calls)
    return statistics.median(rounds)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=float, default=1e4)
    ap.add_argument("--calls", type=int, default=300)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args()
    d = math.sqrt(0.1 * 0.05 / (args.n * math.sqrt(3) / 2))
    cfg = load(None, [f"sph.d={d!r}", "sph.cs=30.0", 'material.model="hypoplastic"',
                      *args.overrides])
    dist = Distributor()
    sim = Simulation(cfg, dist, *initial_share(cfg, dist))
    for _ in range(20):
        sim.step()
    p, nl, ph = sim.parts, sim.nlist, sim.physics
    passes = {
        "pair pass": sim._pair_pass,
        "stress model": lambda: ph.model.deviator(sim),
        "wall stress": lambda: ph.wall_stress.apply(sim),
        "momentum": lambda: sim.momentum_pass(nl.fw, p.acc),
        "step": sim.step,
    }
    print(f"{p.n} particles held, {nl.offsets[p.n] / p.n:.2f} list entries a row")
    for name, f in passes.items():
        print(f"  {name:13s} {timed(f, args.calls) * 1e9 / p.n:7.1f} ns per particle")


if __name__ == "__main__":
    main()
