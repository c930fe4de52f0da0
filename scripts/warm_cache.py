"""Compile psph's numba kernels into the on-disk cache, as the last step of the set-up.

    .venv/bin/python scripts/warm_cache.py          (scripts/setup.sh runs it)

numba keys its cache by the path of each source file, so a fresh clone compiles every kernel
on its first run: about a minute on 2 cores. Done here, it is part of the set-up, and the
first run, or the first test, starts at once. Two steps of a tiny scene for each variant of
the physics whose kernels differ (each stress model, the density treatments, the contact laws,
a periodic layer), on one rank; ``--ranks 2`` adds a short run on two ranks for the halo's
kernels. A kernel whose source changes later is compiled again on its first use.
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time

from psph.config import load
from psph.decomposition import Distributor
from psph.diagnostics import Diagnostics
from psph.driver import initial_share
from psph.integrator import Simulation

TINY = ["sph.d=5e-3", "scene.length=0.06", "scene.height=0.04", "time.tb_end=0.01"]

PAPER = 'sph.scheme="paper"'

#: The variants whose kernels differ (the rest are arguments of the same kernels): the
#: full-stress scheme (the default) and the paper's.
VARIANTS = [
    [],
    ['material.model="drucker_prager"', "material.psi_deg=10.0", "material.k0=0.7"],
    ["scene.periodic_x=true", 'scene.walls=["floor"]', "scene.slope_deg=20"],
    [PAPER],
    [PAPER, 'material.model="hypoplastic"'],
    [PAPER, 'material.model="hypoplastic"', 'material.deviator="maxwell"'],
    [PAPER, 'material.model="drucker_prager"', "material.psi_deg=10.0", "material.k0=0.7"],
    [PAPER, 'sph.density="summation"', 'sph.gradient_correction="all"'],
    [PAPER, "sph.nonaffine_visc=0.05", "contact.friction_neighbours=3",
     "scene.channel_width=0.1", 'scene.wall_velocity="no_slip"'],
    [PAPER, "scene.periodic_x=true", 'scene.walls=["floor"]', "scene.slope_deg=20"],
]


def warm(dist) -> int:
    """Two steps and a diagnostics record of each variant; returns how many ran."""
    for sets in VARIANTS:
        cfg = load(None, TINY + sets)
        sim = Simulation(cfg, dist, *initial_share(cfg, dist))
        sim.step()
        sim.step()
        Diagnostics(sim).record()
    return len(VARIANTS)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ranks", type=int, default=2,
                    help="also a short run on this many ranks (0: none)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    from mpi4py import MPI
    n = warm(Distributor(MPI.COMM_SELF))
    if args.ranks > 1 and shutil.which("mpirun"):
        from runs import launch
        with tempfile.TemporaryDirectory() as tmp:
            launch(os.path.join(tmp, "warm.h5"), TINY, ranks=args.ranks)
    print(f"psph setup: numba kernels compiled into the cache ({n} variants, "
          f"{time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
