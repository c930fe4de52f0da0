"""Regression check of the step: the state after a number of steps, per particle id.

Usage:
    .venv/bin/python scripts/state_check.py --save REF.npz [--steps 2000]
    .venv/bin/python scripts/state_check.py --compare REF.npz [--steps 2000]

For each scene of :data:`SCENES` (the built-in default scene and the shipped scene files), the
run is advanced ``--steps`` steps on one rank and every particle's state (position, both
velocity levels, deviator, density, pressure; the dilatancy strain where the model has one),
sorted by id, is saved, or compared bitwise with a file saved earlier, e.g. by an older
commit of psph run from a git worktree (``PYTHONPATH=WORKTREE``).  This is a regression test
of the code against itself, not a validation.
"""
import argparse
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

from psph.cli import default_scene
from psph.config import load
from psph.decomposition import Distributor
from psph.driver import initial_share
from psph.integrator import Simulation

SCENES = {
    # the paper's scheme on the built-in default scene (its D29), then the shipped scenes
    "default": (None, ['sph.scheme="paper"']),
    "paper_column": ("run/paper_column.toml", []),
    "bui2008": ("run/bui2008.toml", []),
    "channel_column": ("run/channel_column.toml", []),
    # Drucker-Prager with dilatancy and a K0 start: the optional field e_d in play (Bui's own
    # model at d = 2 mm: run/bui2008.toml before it shipped mu(I) at 1.25 mm)
    "bui2008_dilatant": ("run/bui2008.toml", ["material.model=\"drucker_prager\"",
                                              "material.phi_deg=19.8", "sph.d=2e-3",
                                              "material.psi_deg=10.0", "material.k0=0.7"]),
    # a scene of bodies and named boundaries, with a gate
    "chute_obstacle": ("run/chute_obstacle.toml", []),
    # the full-stress scheme (D32-D34), the default, on the default scene and on Bui's walls
    # (run/bui2008.toml's scheme, h and contact friction are the paper's: set to the
    # full-stress scheme's)
    "full_stress": (None, []),
    "full_stress_bui2008": ("run/bui2008.toml", ['sph.scheme="full_stress"', "sph.h_over_d=2.6",
                                                 "contact.friction=0.0"]),
    # bodies, named boundaries and a gate with the full-stress scheme
    "full_stress_chute_obstacle": ("run/chute_obstacle.toml", ['sph.scheme="full_stress"']),
}
FIELDS = ("x", "v", "vp", "s", "rho", "rhop", "p", "m", "kind")


def state_after(scene, steps):
    """Arrays of :data:`FIELDS` (and ``ed`` where held) sorted by id, after ``steps`` steps."""
    scene, overrides = scene
    path = os.path.join(ROOT, scene) if scene else None
    cfg = load(path, overrides, data=None if scene else default_scene(overrides))
    dist = Distributor()
    sim = Simulation(cfg, dist, *initial_share(cfg, dist))
    for _ in range(steps):
        sim.step()
    p = sim.parts
    names = [f for f in FIELDS + ("ed",) if getattr(p, f, None) is not None]
    got = dist.gather_owned(p, ("id",) + tuple(names))
    order = np.argsort(got["id"])
    out = {k: v[order] for k, v in got.items()}
    out["t"] = np.array(sim.t)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--save")
    g.add_argument("--compare")
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--scenes", nargs="+", default=list(SCENES))
    args = ap.parse_args()
    import psph
    print(f"psph from {os.path.dirname(psph.__file__)}", flush=True)
    if args.save:
        data = {}
        for name in args.scenes:
            t0 = time.perf_counter()
            st = state_after(SCENES[name], args.steps)
            data.update({f"{name}/{k}": v for k, v in st.items()})
            print(f"{name}: {len(st['id'])} particles, {time.perf_counter() - t0:.1f} s",
                  flush=True)
        np.savez(args.save, **data)
        return 0
    ref = np.load(args.compare)
    total = 0
    for name in args.scenes:
        bad = 0
        st = state_after(SCENES[name], args.steps)
        for k, v in st.items():
            key = f"{name}/{k}"
            if key not in ref:
                if k == "ed" and not np.any(v):
                    continue
                print(f"{name}: {k} not in the reference")
                bad += 1
                continue
            same = np.array_equal(ref[key], v)
            bad += not same
            if not same and np.shape(ref[key]) != np.shape(v):
                print(f"{name}: {k} differs (shape {np.shape(ref[key])} in the reference, "
                      f"{np.shape(v)} here)")
            elif not same:
                print(f"{name}: {k} differs (max |diff| "
                      f"{np.max(np.abs(ref[key] - v)):.3g})")
        for key in ref.files:
            sc, k = key.split("/")
            if sc == name and k not in st and not (k == "ed" and not np.any(ref[key])):
                print(f"{name}: {k} is in the reference only")
                bad += 1
        print(f"{name}: {len(st['id'])} particles after {args.steps} steps: "
              f"{'bitwise identical' if not bad else 'DIFFERENT'}", flush=True)
        total += bad
    return 1 if total else 0


if __name__ == "__main__":
    sys.exit(main())
