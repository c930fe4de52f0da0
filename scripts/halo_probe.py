"""What the halo phase of a strip run is made of: transfer against waiting.

Usage: mpirun -n 2 .venv/bin/python scripts/halo_probe.py [--set KEY=VALUE ...]

Runs the default scene in the paper's scheme (with the overrides) and, on every rank, puts a
barrier in front of the step's two synchronisations, the reduction of the CFL speed (``Distributor.max3``) and
the posting of the ghost refresh (``Distributor.start_refresh``). The time in each barrier is
the wait for the slower rank; the time after it is the operation itself with both ranks
present. The refresh's completion (``Distributor.finish_refresh``, in the next step's pair
pass after the strip's interior rows) is timed without a barrier: what is left of the
messages' time once the interior's work has hidden part of it. The barriers change the
timing they measure a little (they add two messages a step), so read the split, not the
total. Prints, per rank, the totals and the cost per step in microseconds.
"""
import argparse
import time


from psph.cli import DEFAULT_SCENE
from psph.config import load
from psph.decomposition import Distributor
from psph.driver import run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args()
    dist = Distributor()
    tot = {"refresh wait": 0.0, "refresh": 0.0, "finish": 0.0, "reduction wait": 0.0,
           "reduction": 0.0}
    count = {"refresh": 0, "finish": 0, "reduction": 0}
    start, finish, max3 = dist.start_refresh, dist.finish_refresh, dist.max3

    def timed(name, op, barrier=True):
        def call(*a):
            if not barrier and not dist.refresh_pending:
                return op(*a)
            t0 = time.perf_counter()
            if barrier:
                dist.comm.Barrier()
            t1 = time.perf_counter()
            out = op(*a)
            if barrier:
                tot[name + " wait"] += t1 - t0
            tot[name] += time.perf_counter() - t1
            count[name] += 1
            return out
        return call

    dist.start_refresh = timed("refresh", start)
    dist.finish_refresh = timed("finish", finish, barrier=False)
    dist.max3 = timed("reduction", max3)
    cfg = load(None, ['sph.scheme="paper"', *args.overrides], data=DEFAULT_SCENE)
    summary = run(cfg, dist, None, quiet=True)
    rows = dist.allgather((tot, count))
    if dist.rank == 0:
        steps = summary["steps"]
        print(f"{steps} steps, step loop {summary['loop_s']:.2f} s "
              f"({1e6 * summary['loop_s'] / steps:.0f} us a step)")
        for r, (t, c) in enumerate(rows):
            print(f"rank {r}: " + ", ".join(
                f"{k} {v:.3f} s ({1e6 * v / max(c[k.split()[0]], 1):.1f} us each)"
                for k, v in t.items()))


if __name__ == "__main__":
    main()
