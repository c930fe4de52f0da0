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

``--sphinxsys BIN`` compares with a granular peer instead: BIN is the executable of
SPHinXsys's 2-D column collapse (``tests/2d_examples/test_2d_column_collapse`` of
Xiangyu-Hu/SPHinXsys, built by the user; nothing here builds it).  Its column is Bui et al.'s
(2008) geometry, 0.2 m x 0.1 m against a wall, at dx = 2 mm, with its own soil (Drucker-Prager,
phi = 21.9 deg, E = 5.84 MPa, nu = 0.3, rho = 2040 kg/m^3) to t = 0.8 s.  It is run on one core
(``taskset -c 0``: TBB then starts one thread), then psph on the same column, material,
spacing, square lattice (the same particle count), gravity and time, with each ``--schemes``
(one rank, ``run/bui2008.toml``'s walls: the left one and a floor 0.6 m long, where
SPHinXsys's tank has a wall at x = 0.5 m that only its thrown grains reach; with an outflow,
so that a thrown grain that slides off the floor's end is removed, and the particle count
reported is of the grains left).  Reported for each: wall time per
simulated second, particles, the final E_p / E_p0 = sum y(t) / sum y(0) of the grains (equal
masses), and the deposit against Bui's measured surface and failure line by the rules of
``scripts/validate_bui.py`` (the measured rods are not SPHinXsys's soil: the same target for
every code).  ``--sphinxsys-done DIR`` reads a finished run of BIN instead (its stdout in
DIR/run.log, its DIR/output); ``--psph-side`` runs psph's rows alone (no BIN needed).  With
``--write FILE`` the table goes between ``<!-- granular-peer -->`` and
``<!-- /granular-peer -->``.
"""
import argparse
import glob
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile

import h5py
import numpy as np

import validate_bui
from runs import launch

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


#: SPHinXsys's column collapse (column_collapse.cpp): soil, spacing, gravity and end time
SPHX = {"rho": 2040.0, "E": 5.84e6, "nu": 0.3, "phi_deg": 21.9, "dx": 0.1 / 50, "g": 9.8,
        "t_end": 0.8, "L0": 0.2, "H0": 0.1}


def read_vtp_positions(path):
    """The (n, 2) particle positions of a SPHinXsys ASCII .vtp file, in the order of the
    particles' ``OriginalID`` (SPHinXsys may sort its particles in memory)."""
    with open(path) as fh:
        text = fh.read()

    def array(name):
        m = re.search(rf'<DataArray[^>]*Name="{name}"[^>]*>(.*?)</DataArray>', text, flags=re.S)
        return np.array(m.group(1).split(), dtype=float)

    x = array("Position").reshape(-1, 3)[:, :2]
    return x[np.argsort(array("OriginalID"), kind="stable")]


def sphinxsys_column(binary, repeats, done=None):
    """SPHinXsys's column collapse on one core, ``repeats`` times, or the finished run in
    folder ``done`` (its stdout in ``run.log``, its ``output/``): (wall times of the
    computation as it prints them, s; first and last positions of its soil)."""
    walls = []
    for _ in range(1 if done else repeats):
        with tempfile.TemporaryDirectory() as tmp:
            where = done or tmp
            if not done:
                src = os.path.join(os.path.dirname(os.path.abspath(binary)), "input")
                if os.path.isdir(src):
                    shutil.copytree(src, os.path.join(tmp, "input"))
                out = subprocess.run(["taskset", "-c", "0", os.path.abspath(binary),
                                      "--state_recording=1"], cwd=tmp, capture_output=True,
                                     text=True)
                with open(os.path.join(tmp, "run.log"), "w") as fh:
                    fh.write(out.stdout)
            with open(os.path.join(where, "run.log")) as fh:
                m = re.search(r"Total wall time for computation: ([0-9.]+) seconds", fh.read())
            if m is None:
                sys.exit(f"peer_compare: no wall time in {where}/run.log (SPHinXsys failed?)")
            walls.append(float(m.group(1)))
            files = sorted(glob.glob(os.path.join(where, "output", "GranularBody_*.vtp")))
            x0, x1 = read_vtp_positions(files[0]), read_vtp_positions(files[-1])
    return walls, x0, x1


def psph_column(scheme, repeats, extra=()):
    """psph on SPHinXsys's column and soil (run/bui2008.toml with its material), one rank:
    (wall times, s; first and last grain positions)."""
    c = SPHX
    rho_s = c["rho"] / 0.8
    cs = math.sqrt(c["E"] / (3.0 * (1.0 - 2.0 * c["nu"])) / c["rho"])
    ov = ["material.model=\"drucker_prager\"", f"material.phi_deg={c['phi_deg']}",
          "material.psi_deg=0.0", "material.cohesion=0.0", "material.porosity=0.2",
          f"material.rho_s={rho_s!r}", f"material.youngs_modulus={c['E']!r}",
          f"material.poisson={c['nu']}", f"sph.cs={cs!r}", f"sph.d={c['dx']!r}",
          f"scene.g={c['g']}", "scene.lattice=\"square\"", "scene.outflow=true",
          f"time.tb_end={c['t_end'] / math.sqrt(c['H0'] / c['g'])!r}",
          f"output.snapshot_every_tb={c['t_end'] / math.sqrt(c['H0'] / c['g'])!r}",
          f"sph.scheme=\"{scheme}\""]
    if scheme == "full_stress":
        ov += ["sph.h_over_d=2.6", "contact.friction=0.0"]
    ov += list(extra)
    walls = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "column.h5")
            launch(path, ov, os.path.join(ROOT, "run", "bui2008.toml"))
            with h5py.File(path, "r") as f:
                walls.append(float(f.attrs["wall_s"]))
            x0, x1, _ = validate_bui.first_and_last_grains(path)
    return walls, x0, x1


def granular(binary, schemes, repeats, write, done=None, extra=()):
    """The granular peer's table (module docstring); ``extra``: overrides for psph's runs."""
    exp_s, exp_f = validate_bui.load_csv("bui2008_surface.csv"), \
        validate_bui.load_csv("bui2008_failure.csv")
    runs = [] if binary is None else [("SPHinXsys, test_2d_column_collapse (one TBB thread)",
                                       sphinxsys_column(binary, repeats, done))]
    runs += [(f"psph, sph.scheme = {sc}", psph_column(sc, repeats, extra)) for sc in schemes]
    lines = ["| code | particles | wall per simulated s (s) | E_p/E_p0 | RMS surface, connected, "
             "5 mm envelope (mm) | runout where 2 mm deep (m) | height at the wall (m) | "
             "failure line (deg) | runs (s) |", "|---|---|---|---|---|---|---|---|---|"]
    r = None
    for label, (walls, x0, x1) in runs:
        r = validate_bui.evaluate_positions(x0, x1, SPHX["dx"], SPHX["L0"], SPHX["H0"],
                                            exp_s, exp_f)
        ep = x1[:, 1].sum() / x0[:, 1].sum()
        lines.append(f"| {label} | {len(x1)} | {statistics.median(walls) / SPHX['t_end']:.3g} | "
                     f"{ep:.4f} | {r['rms_mm']:.2f}, {r['rms_env_mm']:.2f} | "
                     f"{r['runout_2mm_m']:.3f} | {r['wall_height_m']:.4f} | "
                     f"{r['failure_angle_deg']:.1f} | {', '.join(f'{w:.1f}' for w in walls)} |")
    lines.append(f"| Bui et al. (2008), measured | – | – | – | – | {r['runout_exp_m']:.3f} | "
                 f"{r['wall_height_exp_m']:.4f} | {r['failure_angle_exp_deg']:.1f} | – |")
    table = "\n".join(lines)
    print(table)
    if write:
        replace_between(write, "granular-peer", table)


def replace_between(path, tag, table):
    """Put ``table`` between ``<!-- TAG -->`` and ``<!-- /TAG -->`` in file ``path``."""
    with open(path) as fh:
        text = fh.read()
    if f"<!-- {tag} -->" not in text:
        sys.exit(f"peer_compare: no <!-- {tag} --> markers in {path}")
    new = re.sub(rf"<!-- {tag} -->.*?<!-- /{tag} -->",
                 lambda m: f"<!-- {tag} -->\n{table}\n<!-- /{tag} -->", text, flags=re.S)
    with open(path, "w") as fh:
        fh.write(new)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dx", type=float, default=0.01)
    ap.add_argument("--n", type=float, default=25000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--write")
    ap.add_argument("--sphinxsys", metavar="BIN",
                    help="SPHinXsys's test_2d_column_collapse executable: the granular peer")
    ap.add_argument("--schemes", nargs="+", default=["paper", "full_stress"],
                    help="psph's schemes beside SPHinXsys")
    ap.add_argument("--sphinxsys-done", metavar="DIR",
                    help="read a finished run of BIN (DIR/run.log, its stdout, and DIR/output) "
                         "instead of running it")
    ap.add_argument("--psph-side", action="store_true",
                    help="run only psph's rows of the granular peer's table (no SPHinXsys; "
                         "printed, never written)")
    ap.add_argument("--set", action="append", default=[], dest="overrides",
                    metavar="KEY=VALUE", help="an override for psph's runs of the granular "
                                              "table (after the column's own)")
    a = ap.parse_args()
    if a.psph_side:
        granular(None, a.schemes, a.repeats, None, extra=tuple(a.overrides))
        return
    if a.sphinxsys:
        if not os.access(a.sphinxsys, os.X_OK):
            sys.exit(f"peer_compare: {a.sphinxsys} is not an executable file")
        granular(a.sphinxsys, a.schemes, a.repeats, a.write, a.sphinxsys_done,
                 tuple(a.overrides))
        return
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
        replace_between(a.write, "peer", table)


if __name__ == "__main__":
    main()
