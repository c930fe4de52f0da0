"""psph against PySPH 1.0b2 per particle-step and per pair, one after the other in one invocation.

Usage: .venv/bin/python scripts/peer_compare.py [--dx 0.01] [--n 25000] [--repeats 3]
                                                [--write docs/performance.md]

Runs, one core each, one after another:

- PySPH's 2-D dam break (``../shared/tools/peer-pysph.sh DX``, which installs PySPH on first use
  and times the stepping alone from the difference of two runs; about 21 neighbours a
  particle, one force evaluation a step);
- ``scripts/bench.py`` on the paper's column with about ``--n`` granular particles, at
  h = 2.6 d (about 18 neighbours, near PySPH's count; the walls 3 layers deep) and at the
  paper's h = 1.1 d.

Per pair means particle-steps/s times the neighbours a particle has within h (both codes count
each pair from both sides).  Prints a Markdown table; with ``--write FILE`` it replaces the
text between ``<!-- peer -->`` and ``<!-- /peer -->`` in FILE.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PEER = os.path.join(os.path.dirname(ROOT), "shared", "tools", "peer-pysph.sh")
#: PySPH's dam break neighbours per particle, as its tool states (not measured here)
PYSPH_NEIGHBOURS = 21.0


def pysph(dx):
    """(particles, particle-steps/s) of PySPH's dam break at ``dx``."""
    out = subprocess.run(["bash", PEER, str(dx)], capture_output=True, text=True, check=True)
    line = [ln for ln in out.stdout.splitlines() if "particle-steps/s" in ln][-1]
    n = int(re.search(r"(\d+) particles", line).group(1))
    rate = float(re.search(r"([0-9.e+]+) particle-steps/s", line).group(1))
    return n, rate


def psph(n, h_over_d, repeats, extra=()):
    """The bench's record for ``n`` granular particles at h = ``h_over_d`` d."""
    with tempfile.NamedTemporaryFile(suffix=".json") as tmp:
        cmd = [sys.executable, os.path.join(ROOT, "scripts", "bench.py"), "--sizes", str(n),
               "--repeats", str(repeats), "--json", tmp.name,
               "--set", f"sph.h_over_d={h_over_d}", *extra]
        subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True)
        with open(tmp.name) as fh:
            return json.load(fh)[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dx", type=float, default=0.01)
    ap.add_argument("--n", type=float, default=25000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--write")
    a = ap.parse_args()
    peer = [pysph(a.dx) for _ in range(a.repeats)]
    p_rate = statistics.median(r for _, r in peer)
    wide = psph(a.n, 2.6, a.repeats, ("--set", "scene.wall_layers=3"))
    narrow = psph(a.n, 1.1, a.repeats)
    rows = [("PySPH 1.0b2, dam break (WCSPH, one force evaluation a step)", peer[0][0],
             PYSPH_NEIGHBOURS, p_rate, [r for _, r in peer])]
    for label, r in (("psph, h = 2.6 d (the neighbour count matched)", wide),
                     ("psph, h = 1.1 d (the paper's)", narrow)):
        rows.append((label, r["n_total"], r["pairs_per_particle"],
                     r["median_particle_steps_per_s"], r["runs"]))
    lines = ["| code, setting | particles | neighbours within h | particle-steps/s | "
             "pairs/s | against PySPH per particle-step, per pair | runs |",
             "|---|---|---|---|---|---|---|"]
    for label, n, nb, rate, runs in rows:
        lines.append(f"| {label} | {n} | {nb:.1f} | {rate:.3g} | {rate * nb:.3g} | "
                     f"{rate / p_rate:.2f}, {rate * nb / (p_rate * PYSPH_NEIGHBOURS):.2f} | "
                     f"{', '.join(f'{x:.3g}' for x in runs)} |")
    table = "\n".join(lines)
    print(table)
    if a.write:
        with open(a.write) as fh:
            text = fh.read()
        new = re.sub(r"<!-- peer -->.*?<!-- /peer -->",
                     lambda m: f"<!-- peer -->\n{table}\n<!-- /peer -->", text, flags=re.S)
        if new == text and "<!-- peer -->" not in text:
            sys.exit(f"peer_compare: no <!-- peer --> markers in {a.write}")
        with open(a.write, "w") as fh:
            fh.write(new)


if __name__ == "__main__":
    main()
