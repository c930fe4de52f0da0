"""Hard cases: a stability suite with physical checks and named diagnoses.

Usage:
    .venv/bin/python scripts/hard_cases.py [--quick] [--only NAME ...] [--no-doc]

Each case runs ``python -m psph`` (on 1, 2 or 8 ranks) into a scratch folder and checks the
result against physics: the guards' stops (docs/robustness.md), energy, positions, the
deposit.  A case passes its check, or fails with the diagnosis it measured; nothing is
compared with a stored copy of psph's own output.  Without ``--no-doc`` the table (case,
check, result, wall time) replaces the "Hard cases" section of docs/robustness.md.
``--quick`` runs the fast subset that tests/test_hard_cases.py also runs.
"""
from __future__ import annotations

import argparse
import math
import os
import re
import sys
import tempfile
import time
from dataclasses import dataclass
from typing import Callable

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

from psph.config import load
from psph.diagnostics import beyond_faces
from psph.io import complete_snapshots, read_diagnostics
from psph.domain import faces_of
from runs import launch

DOC = os.path.join(ROOT, "docs", "robustness.md")
BEGIN, END = "<!-- hard-cases: begin -->", "<!-- hard-cases: end -->"


@dataclass
class Outcome:
    """What a case measured: passed or not, and the one-line result with its figures."""

    passed: bool
    result: str


@dataclass
class Run:
    """A finished psph run: exit status, its stderr, the file and the resolved config."""

    rc: int
    stderr: str
    path: str
    cfg: object
    wall_s: float

    def guard_line(self) -> str | None:
        """The guard's one line, if a guard stopped the run."""
        for ln in self.stderr.splitlines():
            if ln.startswith("psph: error: guard"):
                return ln
        return None

    def diagnosis(self) -> str:
        """The guard named, shortened: "guard 'x' at t_b = y"."""
        ln = self.guard_line()
        if ln is None:
            return f"exit status {self.rc}" if self.rc else ""
        m = re.search(r"guard '([^']+)' stopped the run at step (\d+) \(t_b = ([^)]+)\)", ln)
        return f"guard '{m.group(1)}' at t_b = {m.group(3)}" if m else ln

    def diagnostics(self) -> dict:
        with h5py.File(self.path, "r") as f:
            return read_diagnostics(f)

    def snapshots(self, fields=("id", "kind", "x")) -> list[dict]:
        """Complete snapshots, in order, as dicts of arrays (plus ``tb``)."""
        out = []
        with h5py.File(self.path, "r") as f:
            for name in complete_snapshots(f):
                g = f["snapshots"][name]
                snap = {k: g[k][:] for k in fields}
                snap["tb"] = float(g.attrs["tb"])
                out.append(snap)
        return out


def psph(workdir, name, sets, ranks=1, scene=None, oversubscribe=False) -> Run:
    """Run psph with ``--set`` overrides ``sets`` into ``workdir/name.h5``."""
    path = os.path.join(workdir, f"{name}.h5")
    t0 = time.perf_counter()
    r = launch(path, sets, os.path.join(ROOT, scene) if scene else None, ranks, ok=(0, 3))
    wall = time.perf_counter() - t0
    from psph.cli import default_scene
    cfg = load(os.path.join(ROOT, scene) if scene else None, sets,
               data=None if scene else default_scene(sets))
    return Run(r.returncode, r.stderr, path, cfg, wall)


def granular_x(snap) -> np.ndarray:
    return snap["x"][snap["kind"] == 0]


def rest_time(tb, ek, frac) -> float:
    """First t_b after the peak of E_k from which E_k stays below ``frac`` of its peak."""
    k = int(np.argmax(ek))
    above = np.flatnonzero(ek[k:] >= frac * ek[k])
    j = k + (above[-1] + 1 if len(above) else 0)
    return float(tb[j]) if j < len(tb) else math.inf


# ------------------------------------------------------------------------------- cases
def tall_column(a: float, band: tuple[float, float]) -> Callable:
    """A column of aspect ratio a on a floor twice the band's top long, in an open domain
    (grains thrown off the floor's end are removed and counted): it must come to rest (E_k
    below 10^-3 of its peak) within t_b = 12, lose no grain off the floor, and run out
    (L - L0)/L0 within the band of the plane-strain simulations
    (../shared/seed/collapse-scaling.md)."""
    def case(workdir):
        L0, d = 0.02, 2e-3
        sets = [f"scene.length={L0}", f"scene.height={a * L0}", f"sph.d={d}",
                f"scene.floor_length={L0 * (1 + 2 * band[1])}", "time.tb_end=12",
                "output.snapshot_every_tb=1.0", "scene.outflow=true"]
        run = psph(workdir, f"tall_a{a:g}", sets, ranks=2)
        rec = run.diagnostics()
        with h5py.File(run.path, "r") as f:
            front = float(f.attrs["deposit_front"])
        runout = (front - L0) / L0
        t3 = rest_time(rec["tb"], rec["Ek"], 1e-3)
        lost = int(rec["outflow"][-1])
        figs = (f"runout {runout:.1f} L0 (band {band[0]:g}-{band[1]:g}); E_k/peak at the end "
                f"{rec['Ek'][-1] / rec['Ek'].max():.2g}; at rest (1e-3) at t_b {t3:.3g}; "
                f"{lost} grains fell off the floor's end")
        if run.guard_line():
            return Outcome(False, f"{run.diagnosis()}; {figs}")
        ok = t3 <= 12 and band[0] <= runout <= band[1] and lost == 0
        why = [] if ok else [w for c, w in ((t3 > 12, "does not come to rest by t_b = 12"),
                                            (not band[0] <= runout <= band[1],
                                             "runout outside the band"),
                                            (lost > 0, "grains thrown off the floor")) if c]
        return Outcome(ok, "; ".join(why + [figs]))
    case.__doc__ = (f"a = {a:g}: at rest (E_k < 1e-3 peak) by t_b = 12, no grain off the floor "
                    f"(open domain, counted), runout in {band[0]:g}-{band[1]:g} L0 "
                    f"(plane-strain DEM and mu(I))")
    return case


def default_to_tb40(workdir):
    """Default scene to t_b = 40: E_k ends below 1e-4 of its peak, E_p >= 0, no grain below
    the floor, and the top moves less than 0.5 d after the deposit forms."""
    run = psph(workdir, "default_tb40", ["time.tb_end=40", "output.snapshot_every_tb=2.0"],
               ranks=2)
    rec = run.diagnostics()
    d = run.cfg.sph.d
    ek_end = rec["Ek"][-1] / rec["Ek"].max()
    t_formed = rest_time(rec["tb"], rec["Ek"], 1e-3)
    after = rec["tb"] >= t_formed
    top_move = float(np.ptp(rec["height"][after])) / d if after.any() else math.nan
    below = max(int((granular_x(s)[:, 1] < 0).sum()) for s in run.snapshots())
    figs = (f"E_k/peak at the end {ek_end:.2g} (t_b {rec['tb'][-1]:.3g}); min E_p "
            f"{rec['Ep'].min():.3g}; grains below the floor {below}; deposit formed at t_b "
            f"{t_formed:.3g}, its top then moved {top_move:.2g} d")
    if run.guard_line():
        return Outcome(False, f"{run.diagnosis()}; {figs}")
    ok = ek_end < 1e-4 and rec["Ep"].min() >= 0 and below == 0 and top_move < 0.5
    return Outcome(ok, figs)


def rest_cs600(workdir):
    """Cs = 600 m/s, a column at rest in a closed box for 2e5 steps: no grain drifts by 0.1 d
    and E_k does not grow (its mean over the last quarter is below that of the first)."""
    L0, d = 0.02, 1e-3
    sets = [f"scene.length={L0}", f"scene.height={L0}", f"sph.d={d}", "sph.cs=600.0",
            'scene.walls=["left", "right", "floor"]', "time.max_steps=200000",
            "time.tb_end=1000", "time.diag_every=1000", "output.snapshot_every_tb=1000"]
    run = psph(workdir, "rest_cs600", sets, ranks=1)
    rec = run.diagnostics()
    snaps = run.snapshots()
    a, b = snaps[0], snaps[-1]
    oa, ob = np.argsort(a["id"]), np.argsort(b["id"])
    g = a["kind"][oa] == 0
    drift = float(np.hypot(*(b["x"][ob][g] - a["x"][oa][g]).T).max()) / d
    ek = rec["Ek"][1:]
    q = max(1, len(ek) // 4)
    first, last = float(ek[:q].mean()), float(ek[-q:].mean())
    figs = (f"{int(rec['step'][-1])} steps; largest drift {drift:.2g} d; mean E_k first "
            f"quarter {first:.2g}, last quarter {last:.2g}")
    if run.guard_line():
        return Outcome(False, f"{run.diagnosis()}; {figs}")
    return Outcome(drift < 0.1 and last <= first, figs)


def cohesive_cut(stands: bool) -> Callable:
    """A vertical cut in cohesive sand (Drucker-Prager, phi = 28 deg) against a wall.

    The Rankine critical height of an unsupported vertical cut is H_c = 4 c K / gamma with
    K = tan(45 deg + phi/2), or 2 c K / gamma where the soil takes no tension (psph's
    pressure is never negative, (5)).  The cut of H0 = 0.05 m must stand where H0 is half the
    lower bound (c = gamma H0 / K) and collapse where H0 is twice the upper (c = gamma H0 /
    (8 K)).
    """
    def case(workdir):
        H0, d, phi = 0.05, 2.5e-3, 28.0
        cfg = load(None, [])
        gamma = cfg.rho0 * cfg.scene.g
        k = math.tan(math.radians(45 + phi / 2))
        c = gamma * H0 / k if stands else gamma * H0 / (8 * k)
        sets = [f"scene.length={H0}", f"scene.height={H0}", f"sph.d={d}",
                'material.model="drucker_prager"', f"material.phi_deg={phi}",
                f"material.cohesion={c:.6g}", "material.youngs_modulus=5e6",
                'sph.gradient_correction="strain"', "sph.cs=60.0", "time.tb_end=6",
                "output.snapshot_every_tb=1.0"]
        run = psph(workdir, f"cut_{'stands' if stands else 'fails'}", sets, ranks=1)
        rec = run.diagnostics()
        front = (rec["runout"] - H0) / d
        moved = float(front.max() - front[0])
        drop = float(rec["height"][0] - rec["height"].min()) / d
        figs = (f"c = {c:.4g} Pa, H_c = {2 * c * k / gamma * 100:.3g}-"
                f"{4 * c * k / gamma * 100:.3g} cm against H0 = {H0 * 100:g} cm; the face "
                f"moved {moved:.2g} d, the top fell {drop:.2g} d")
        if run.guard_line():
            return Outcome(False, f"{run.diagnosis()}; {figs}")
        ok = (moved < 1.0 and drop < 1.0) if stands else (moved > 0.2 * H0 / d)
        return Outcome(ok, figs)
    case.__doc__ = ("cohesive vertical cut at half the lower Rankine height: stands (face and "
                    "top move < 1 d)" if stands else
                    "cohesive vertical cut at twice the upper Rankine height: collapses (face "
                    "moves > 0.2 H0)")
    return case


def thrown_at_wall(wall: str) -> Callable:
    """Grains thrown at a wall at 10 m/s (Cs = 100 m/s, Mach 0.1): none ever lies beyond a
    wall's face (below the side walls' top: grains may fly over them), and no guard trips."""
    def case(workdir):
        u = "scene.velocity_x=-10.0" if wall == "left" else "scene.velocity_y=-10.0"
        # the splash that flies over the walls' ends is not what this case checks (the
        # spray of docs/validation.md): the domain guard is relaxed to half the grains
        sets = ["sph.d=2.5e-3", "sph.cs=100.0", u, "time.tb_end=1.0", "time.diag_every=20",
                "output.snapshot_every_tb=0.05", "guards.outside=0.5"]
        run = psph(workdir, f"thrown_at_{wall}", sets, ranks=2)
        rec = run.diagnostics()
        faces = np.array(faces_of(run.cfg))
        beyond = max(int(sum(beyond_faces(x, y, faces, 0.0) for x, y in granular_x(s)))
                     for s in run.snapshots())
        with h5py.File(run.path, "r") as f:
            hits = int(f.attrs["wall_hits"])
        figs = (f"grains beyond a face: {beyond} in any snapshot, "
                f"{int(rec['in_walls'].max())} more than d/2 in at any record; wall-face "
                f"corrections {hits}; rho/rho0 max {rec['rho_max'].max():.3f}")
        if run.guard_line():
            return Outcome(False, f"{run.diagnosis()}; {figs}")
        return Outcome(beyond == 0, figs)
    case.__doc__ = (f"grains thrown at the {'left wall' if wall == 'left' else 'floor'} at "
                    f"10 m/s (Cs = 100 m/s): none ever beyond a wall's face")
    return case


def strips_8(workdir):
    """8 strips on this machine's cores (oversubscribed), bitwise equal to 1 rank after 1000
    steps, with strips that empty and strips that fill: the column is thrown up and along a
    3 m floor at (4, 2) m/s, so its first strip loses all its grains and strips over the bare
    floor get their first; the strips rebalance only when the imbalance passes 2."""
    sets = ["sph.d=2.5e-3", "sph.cs=20.0", "scene.velocity_x=4.0", "scene.velocity_y=2.0",
            "scene.floor_length=3.0", "time.max_steps=1000", "time.tb_end=100", "output.snapshot_every_tb=0.04", "time.diag_every=50",
            "parallel.rebalance_threshold=2.0"]
    one = psph(workdir, "strips_1", sets, ranks=1)
    eight = psph(workdir, "strips_8", sets, ranks=8)
    fields = ("id", "kind", "x", "v", "vp", "rho", "s", "rank")
    a, b = one.snapshots(fields)[-1], eight.snapshots(fields)
    oa, ob = np.argsort(a["id"]), np.argsort(b[-1]["id"])
    same = all(np.array_equal(a[k][oa], b[-1][k][ob]) for k in fields if k != "rank")
    # grains per strip in each snapshot: strips that empty, and strips that fill again
    counts = np.array([np.bincount(s["rank"][s["kind"] == 0], minlength=8) for s in b])
    emptied = bool(np.any((counts[:-1] > 0) & (counts[1:] == 0)))
    filled = bool(np.any((counts[:-1] == 0) & (counts[1:] > 0)))
    figs = (f"bitwise {'equal' if same else 'DIFFERENT'} after 1000 steps; grains per strip "
            f"first {counts[0].tolist()}, min {counts.min(axis=0).tolist()}, last "
            f"{counts[-1].tolist()}; a strip lost all its grains: {emptied}; an empty one "
            f"filled: {filled}")
    if one.guard_line() or eight.guard_line():
        return Outcome(False, f"{one.diagnosis() or eight.diagnosis()}; {figs}")
    return Outcome(same and emptied and filled, figs)


def courant_09(workdir):
    """sph.cfl = 0.9, which the paper's scheme accepts: the energy guard (or another) names
    the blow-up and the run exits 3; no run ends "done" with garbage.  (The full-stress
    scheme refuses a Courant number above 0.5 before any work, tests/test_config.py.)"""
    sets = ['sph.scheme="paper"', "sph.d=2.5e-3", "sph.cs=20.0", "sph.cfl=0.9",
            "time.tb_end=4", "time.diag_every=50"]
    run = psph(workdir, "cfl09", sets, ranks=2)
    if run.rc == 3 and run.guard_line():
        return Outcome(True, f"stopped, exit 3: {run.diagnosis()}")
    rec = run.diagnostics()
    return Outcome(False, f"ran to the end (exit {run.rc}) with E_p + E_k/2 up to "
                          f"{(rec['Ep'] + rec['Ek'] / 2).max():.3g}")


#: name -> (case, in the quick subset)
CASES = {
    "tall_a10": (tall_column(10, (10.0, 22.0)), False),
    "tall_a20": (tall_column(20, (17.0, 44.0)), False),
    "default_tb40": (default_to_tb40, False),
    "rest_cs600": (rest_cs600, False),
    "cut_stands": (cohesive_cut(True), True),
    "cut_fails": (cohesive_cut(False), True),
    "thrown_at_wall": (thrown_at_wall("left"), True),
    "thrown_at_floor": (thrown_at_wall("floor"), True),
    "strips_8": (strips_8, False),
    "courant_0.9": (courant_09, True),
}


def first_line(doc: str) -> str:
    return " ".join(doc.strip().split("\n\n")[0].split())


def run_cases(names, workdir) -> list[tuple[str, str, Outcome, float]]:
    """Run the named cases; (name, check, outcome, wall seconds) for each."""
    rows = []
    for name in names:
        case, _ = CASES[name]
        t0 = time.perf_counter()
        out = case(workdir)
        wall = time.perf_counter() - t0
        rows.append((name, first_line(case.__doc__), out, wall))
        print(f"{name:16s} {'pass' if out.passed else 'FAIL'}  {wall:7.1f} s  {out.result}",
              flush=True)
    return rows


def table(rows) -> str:
    lines = ["| case | check | result | wall |", "|---|---|---|---|"]
    for name, check, out, wall in rows:
        verdict = "pass" if out.passed else "**fail**"
        lines.append(f"| `{name}` | {check} | {verdict}: {out.result} | {wall:.0f} s |")
    return "\n".join(lines)


def write_doc(rows, command: str, total: float) -> None:
    with open(DOC) as fh:
        text = fh.read()
    body = (f"{BEGIN}\nWritten by `{command}` ({total / 60:.1f} min on "
            f"{os.cpu_count()} cores, {time.strftime('%Y-%m-%d')}).\n\n{table(rows)}\n{END}")
    if BEGIN in text:
        text = text[:text.index(BEGIN)] + body + text[text.index(END) + len(END):]
    else:
        text = text.rstrip() + "\n\n## Hard cases (`scripts/hard_cases.py`)\n\n" + body + "\n"
    with open(DOC, "w") as fh:
        fh.write(text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="the fast subset only")
    ap.add_argument("--only", nargs="+", choices=list(CASES), help="these cases only")
    ap.add_argument("--no-doc", action="store_true", help="do not rewrite docs/robustness.md")
    ap.add_argument("--workdir", help="keep the run files here (default: a scratch folder)")
    args = ap.parse_args(argv)
    names = args.only or [n for n, (_, quick) in CASES.items() if quick or not args.quick]
    t0 = time.perf_counter()
    if args.workdir:
        os.makedirs(args.workdir, exist_ok=True)
        rows = run_cases(names, args.workdir)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            rows = run_cases(names, tmp)
    total = time.perf_counter() - t0
    print(f"{sum(r[2].passed for r in rows)} of {len(rows)} cases pass; {total / 60:.1f} min")
    if not args.no_doc:
        cmd = "scripts/hard_cases.py" + (" --quick" if args.quick else "") + \
              (" --only " + " ".join(args.only) if args.only else "")
        write_doc(rows, cmd, total)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
