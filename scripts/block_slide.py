"""A Drucker-Prager block sliding down a slope steeper than phi, against the analytic
acceleration g (sin theta - cos theta mu_b), mu_b = n alpha_phi = 0.453 at phi = 28 deg: the
ratio of shear to normal stress that the model holds in steady simple shear
(:func:`simple_shear_friction`; docs/validation.md §7).

The block (0.05 m x 0.01 m by default, phi = 28 deg, psi = 0, the strain-rate correction,
Cs = 20 m/s, free at both ends on a 1 m floor tilted by ``scene.slope_deg``) runs to
t_b = 5 without the Coulomb friction of lone grains (D27: the check is of the stress model's
basal friction).  One run is one draw (the flow amplifies rounding), so each resolution is
run ``--draws`` times with Cs nudged by k 1e-5, k = -1, 1, -2, 2, ... (``--skip N`` leaves
out the first N of them, to add draws to a set already run).  For each run:

- the acceleration of the centre of mass, twice the leading coefficient of a parabola
  fitted to x_c(t) over the whole run (snapshots every t_b = 0.5), and its ratio to the
  model's value g (sin theta - cos theta mu_b);
- the friction the floor carries, mu_eff = F_x / |F_y| of the grains' force on it
  (``/diagnostics/force/floor``) over the first, middle and last third of the run: the
  centre of mass accelerates at g (sin theta - cos theta mu_eff) exactly, since the block's
  ends are free;
- the bottom rows' stress at the end, over the middle half of the length
  (:func:`base_rows`): tau/sigma_n, sqrt(J2)/P and s_xx/P, which in steady simple shear at
  yield are mu_b, mu_b and 0.

``--periodic`` runs the infinite block instead: the same layer periodic along the slope
(its period the block's length), whose base shears in simple shear with no spreading, so
that g (sin theta - cos theta mu_b) is the continuum's acceleration exactly once the base is
at yield; its acceleration is the slope of a line fitted to its mean velocity.

Usage::

    .venv/bin/python scripts/block_slide.py [--theta 33] [--d 1e-3 5e-4] [--draws 4]
        [--skip 0] [--jobs 2] [--periodic] [--set KEY=VALUE ...]
"""
from __future__ import annotations

import argparse
import math
import statistics
import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import psph
from psph.config import load
from psph.derived import sqrt_j2
from psph.physics import yield_surface

PHI = 28.0
LENGTH, HEIGHT = 0.05, 0.01


def sliding_acceleration(theta: float, mu_b: float, g: float = 9.81) -> float:
    """Analytic acceleration g (sin theta - cos theta mu_b) of a block sliding on a base
    that mobilises the friction mu_b (m/s^2; theta in degrees)."""
    th = math.radians(theta)
    return g * (math.sin(th) - math.cos(th) * mu_b)


def simple_shear_friction(cfg) -> float:
    """mu_b = sqrt(J2)/P = n alpha_phi (+ k_c/P, 0 here) of a Drucker-Prager material in
    steady simple shear, where s_xx = s_yy = 0 and so the shear on the planes of flow is
    sqrt(J2) and the normal stress is P (D8: n = 3, 3 alpha_phi = tan phi /
    sqrt(1 + 4/3 tan^2 phi) = sin 26.9 deg at phi = 28 deg; Mohr-Coulomb's sin phi would
    need 3 alpha = sin phi)."""
    alpha, _ = yield_surface.dp_constants(cfg.material.phi_deg, cfg.material.cohesion)
    return yield_surface.n_invariant(cfg) * alpha


def block_keys(theta: float, d: float, cs: float, overrides=(), periodic=False) -> list[str]:
    """The block's keys over the schema's defaults (docs/validation.md §7); ``periodic``:
    the infinite block, a layer periodic along the slope (its period the block's length)."""
    floor = ["scene.periodic_x=true"] if periodic else ["scene.floor_length=1.0"]
    return [f"scene.length={LENGTH!r}", f"scene.height={HEIGHT!r}", f"sph.d={d!r}",
            f"sph.cs={cs!r}", 'scene.walls=["floor"]', *floor,
            'material.model="drucker_prager"', f"material.phi_deg={PHI}",
            'sph.gradient_correction="strain"', f"scene.slope_deg={theta}",
            "time.tb_end=5", "output.snapshot_every_tb=0.5",
            "contact.friction=0.0", "contact.damping=0.0", *overrides]


def block_config(theta: float, d: float, cs: float, overrides=(), periodic=False):
    """The block's configuration (docs/validation.md §7)."""
    return load(None, block_keys(theta, d, cs, overrides, periodic))


def one_block(theta: float, d: float, k: int, overrides=(), comm=None,
              periodic=False) -> dict:
    """Run one draw (Cs = 20 (1 + k 1e-5) m/s) in this process (:func:`psph.run`, on the
    ranks of ``comm``, default COMM_WORLD) and measure it: ``acc`` (m/s^2), ``ratio`` to the
    model's value g (sin theta - cos theta mu_b) (:func:`simple_shear_friction`) and ``mu``,
    the floor's friction over the run's three thirds.  ``periodic``: the infinite block,
    whose acceleration is the slope of its mean velocity (its positions wrap)."""
    cs = 20.0 * (1.0 + k * 1e-5)
    cfg = block_config(theta, d, cs, overrides, periodic)
    result = psph.run({}, set=block_keys(theta, d, cs, overrides, periodic), comm=comm)
    snaps = result.snapshots
    t, xc, uc = [], [], []
    for n in range(len(snaps)):
        g = snaps[n]
        t.append(g["time"])
        xc.append(g["x"][g["kind"] == 0][:, 0].mean())
        uc.append(g["v"][g["kind"] == 0][:, 0].mean())
    tt, force = result.diagnostics["time"], result.forces["floor"]
    model = sliding_acceleration(theta, simple_shear_friction(cfg), cfg.scene.g)
    acc = np.polyfit(t, uc, 1)[0] if periodic else 2.0 * np.polyfit(t, xc, 2)[0]
    thirds = np.array_split(np.arange(len(tt)), 3)
    mu = [float(force[s, 0].sum() / abs(force[s, 1].sum())) for s in thirds]
    return {"k": k, "acc": float(acc), "ratio": float(acc / model), "mu": mu,
            "rows": base_rows(snaps[len(snaps) - 1], d)}


def base_rows(g, d, n_rows=6):
    """The stress of the bottom ``n_rows`` rows of snapshot ``g`` over the middle half of the
    block's length: per row, the means of tau/sigma_n = s_xy / (P - s_yy), sqrt(J2)/P
    (:func:`psph.derived.sqrt_j2`, what the yield surface reads) and s_xx/P (sigma = -P I + s;
    s_xx = s_yy = 0 in steady simple shear)."""
    gr = g["kind"] == 0
    x, p, s = g["x"][gr], g["p"][gr], g["s"][gr]
    lo, hi = np.percentile(x[:, 0], [25, 75])
    rows = np.round((x[:, 1] - x[:, 1].min()) / (d * math.sqrt(3.0) / 2.0)).astype(int)
    out = []
    for r in range(n_rows):
        m = (rows == r) & (x[:, 0] > lo) & (x[:, 0] < hi)
        if not m.any():
            break
        pm = p[m].mean()
        out.append((float(s[m, 2].mean() / (pm - s[m, 1].mean())),
                    float(sqrt_j2(s[m]).mean() / pm), float(s[m, 0].mean() / pm)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--theta", type=float, default=33.0)
    ap.add_argument("--d", type=float, nargs="+", default=[1e-3, 5e-4])
    ap.add_argument("--draws", type=int, default=4)
    ap.add_argument("--skip", type=int, default=0,
                    help="leave out the first SKIP draws of the sequence (to add draws to a "
                         "set already run)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--periodic", action="store_true",
                    help="the infinite block: a layer periodic along the slope, whose base is "
                         "in simple shear (no spreading)")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args()
    n = args.skip + args.draws
    ks = [s * (i // 2 + 1) for i, s in zip(range(n), [-1, 1] * n)][args.skip:]
    mu_b = simple_shear_friction(block_config(args.theta, args.d[0], 20.0, args.overrides))
    sphi, tphi = math.sin(math.radians(PHI)), math.tan(math.radians(PHI))
    print(f"theta = {args.theta} deg, phi = {PHI} deg: the model's mu_b = n alpha_phi = "
          f"{mu_b:.4f} gives g (sin th - cos th mu_b) = "
          f"{sliding_acceleration(args.theta, mu_b):.4f} m/s^2; sin phi = {sphi:.4f} gives "
          f"{sliding_acceleration(args.theta, sphi):.4f}, tan phi "
          f"{sliding_acceleration(args.theta, tphi):.4f}")
    with ProcessPoolExecutor(max_workers=args.jobs,
                             mp_context=multiprocessing.get_context("spawn")) as pool:
        for d in args.d:
            res = list(pool.map(one_block, [args.theta] * len(ks), [d] * len(ks), ks,
                                [tuple(args.overrides)] * len(ks), [None] * len(ks),
                                [args.periodic] * len(ks)))
            r = [x["ratio"] for x in res]
            sem = statistics.stdev(r) / math.sqrt(len(r)) if len(r) > 1 else 0.0
            mu = np.array([x["mu"] for x in res]).mean(axis=0)
            mids = ", ".join(f"{x['mu'][1]:.3f}" for x in res)
            print(f"d = {d:g} m ({HEIGHT / d:.0f} d deep): acceleration / "
                  f"the model's value {statistics.mean(r):.3f} +- {sem:.3f} "
                  f"(runs {', '.join(f'{x:.3f}' for x in r)}); floor's mu_eff over the "
                  f"thirds of the run {mu[0]:.3f}, {mu[1]:.3f}, {mu[2]:.3f} (the middle "
                  f"one's runs {mids})", flush=True)
            for x in res:
                print("  bottom rows at the end (tau/sigma_n, sqrt(J2)/P, s_xx/P): " + "; ".join(
                    f"{a:.3f} {b:.3f} {c:+.3f}" for a, b, c in x["rows"]), flush=True)


if __name__ == "__main__":
    main()
