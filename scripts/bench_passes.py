"""Each pass of the step timed alone: ns per particle held, per call.

Usage: .venv/bin/python scripts/bench_passes.py [--n 1e4] [--calls 300] [--set KEY=VALUE ...]

Builds the paper's column as ``scripts/bench.py`` does (h = 1.1 d, Cs = 30 m/s, the
hypoplastic model unless ``--set material.model=...``), takes 20 steps, then times each
declared pass of the step before its integration (the scheme's, docs/architecture.md) and a
whole step, each ``--calls`` times in a row, the median of three rounds.  A pass timed alone finds its data in cache more often than inside a step, so the
parts add up to less than the step.  Compare two trees as ratios, in one sitting.
"""
import argparse
import math
import statistics
import time


from psph.config import load
from psph.decomposition import Distributor
from psph.driver import initial_share
from psph.integrator import Simulation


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
    cfg = load(None, [f"sph.d={d!r}", "sph.cs=30.0", 'sph.scheme="paper"',
                      'material.model="hypoplastic"', *args.overrides])
    dist = Distributor()
    sim = Simulation(cfg, dist, *initial_share(cfg, dist))
    for _ in range(20):
        sim.step()
    p, nl = sim.parts, sim.nlist
    # each declared pass of the step before the integration (psph.pipeline), then a step
    passes = {ps.name: (lambda ps=ps: ps.run(sim.st)) for ps in sim.scheme.passes
              if ps.stage != "integrate"}
    passes["step"] = sim.step
    print(f"{p.n} particles held, {nl.offsets[p.n] / p.n:.2f} list entries a row")
    for name, f in passes.items():
        print(f"  {name:34s} {timed(f, args.calls) * 1e9 / p.n:7.1f} ns per particle")


if __name__ == "__main__":
    main()
