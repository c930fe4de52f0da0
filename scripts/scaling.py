"""Strong scaling of a scene: the same run on several rank counts, in one invocation.

Usage: .venv/bin/python scripts/scaling.py [--ranks 1 2] [--tb 1.0] [--set KEY=VALUE ...]
                                           [--json FILE]

Runs ``mpirun -n N .venv/bin/python -m psph --quiet`` on the default scene in the paper's
scheme (``--set sph.scheme=full_stress`` for the other; or ``--scene``)
for each N, one after another, and reports the wall time of the step loop, the speed-up
against the first rank count (a ratio of runs made in this one invocation), and the share of
step time spent in halo exchange (including the per-step reduction, so waiting for the
slowest rank shows there) and in migration.  Each rank count is run ``--repeats`` times; the
median is reported.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = os.path.join(ROOT, ".venv", "bin", "python")

CODE = r"""
import json, sys
import numpy as np
from psph.cli import DEFAULT_SCENE
from psph.config import load
from psph.decomposition import Distributor
from psph.driver import run
args = json.loads(sys.argv[1])
paper = [] if args["scene"] else ['sph.scheme="paper"']
cfg = load(args["scene"], paper + args["overrides"],
           data=None if args["scene"] else DEFAULT_SCENE)
dist = Distributor()
s = run(cfg, dist, None, quiet=True)
if dist.rank == 0:
    keep = {k: s[k] for k in ("steps", "loop_s", "wall_s", "n_particles", "phases",
                              "ghost_share", "rebalances", "particle_steps_per_s")}
    # the scalar diagnostics (the wall forces are vectors)
    keep["final"] = {k: float(v) for k, v in s["final"].items() if np.ndim(v) == 0}
    print("RESULT " + json.dumps(keep))
"""


def one(n, scene, overrides):
    cmd = ["mpirun", "-n", str(n), PY, "-c", CODE,
           json.dumps({"scene": scene, "overrides": overrides})]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if r.returncode:
        sys.exit(f"scaling: {n} ranks failed:\n{r.stderr[-2000:]}")
    m = re.search(r"^RESULT (.*)$", r.stdout, re.M)
    return json.loads(m.group(1))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--tb", type=float, default=1.0, help="time.tb_end of each run")
    ap.add_argument("--scene")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--json")
    args = ap.parse_args()
    overrides = [f"time.tb_end={args.tb!r}", *args.overrides]
    rows, base = [], None
    for n in args.ranks:
        runs = [one(n, args.scene, overrides) for _ in range(args.repeats)]
        loop = statistics.median(r["loop_s"] for r in runs)
        r = runs[0]
        tot = sum(r["phases"].values())
        base = base or loop
        row = {"ranks": n, "loop_s": loop, "speedup": base / loop,
               "efficiency": base / loop / (n / args.ranks[0]),
               "halo_share": r["phases"]["halo"] / tot, "migrate_share": r["phases"]["migrate"] / tot,
               "ghost_share": r["ghost_share"], "steps": r["steps"], "n": r["n_particles"],
               "runout": r["final"]["runout"], "all_loops": [x["loop_s"] for x in runs]}
        rows.append(row)
        print(f"{n:3d} ranks: loop {loop:8.2f} s  speed-up {row['speedup']:.2f}  "
              f"efficiency {row['efficiency']:.2f}  halo {100 * row['halo_share']:.1f} %  "
              f"migration {100 * row['migrate_share']:.1f} %  ghosts {100 * row['ghost_share']:.1f} %"
              f"  runout {row['runout'] * 1e3:.3f} mm  ({r['steps']} steps, {r['n_particles']} "
              f"particles)", flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
