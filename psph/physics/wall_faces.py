"""Impermeable wall faces (D19): a counted safety net behind the boundary particles.  A
granular particle that ends a step beyond a wall's face is mirrored back to the same depth
inside and loses its velocity into the wall (both Verlet levels)."""
from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from ..scene import side_wall_rows
from .component import Component


class Faces(NamedTuple):
    """The floor's x-range, the left and right faces (-inf / +inf where there is no wall)
    and the side walls' top."""

    floor_lo: float
    floor_hi: float
    left: float
    right: float
    top: float


@nb.njit(cache=True, inline="always")
def confine(i, x, v, vp, f):
    """Put particle i back inside the faces ``f``; return the number of corrections.

    Below the floor's face y = 0 while over the floor, or, below the walls' top, left of the
    left face or right of the right one: mirrored back, velocity into the wall removed.
    """
    hits = 0
    if x[i, 1] < 0.0 and f.floor_lo <= x[i, 0] <= f.floor_hi:
        x[i, 1] = -x[i, 1]
        v[i, 1] = max(v[i, 1], 0.0)
        vp[i, 1] = max(vp[i, 1], 0.0)
        hits += 1
    if x[i, 1] < f.top:
        if x[i, 0] < f.left:
            x[i, 0] = 2.0 * f.left - x[i, 0]
            v[i, 0] = max(v[i, 0], 0.0)
            vp[i, 0] = max(vp[i, 0], 0.0)
            hits += 1
        elif x[i, 0] > f.right:
            x[i, 0] = 2.0 * f.right - x[i, 0]
            v[i, 0] = min(v[i, 0], 0.0)
            vp[i, 0] = min(vp[i, 0], 0.0)
            hits += 1
    return hits


def faces_of(cfg) -> Faces:
    """Wall faces of the scene.

    The floor's face y = 0 spans the boundary particles under it, from x = -layers d (0
    without a left wall) to the floor's end; a missing side wall is at -inf / +inf.  The side
    walls' height is :func:`psph.scene.side_wall_rows`.
    """
    sc, d = cfg.scene, cfg.sph.d
    walls = set(sc.walls)
    fl = cfg.floor_length
    if "right" in walls:
        fl = max(fl, sc.length)
    lo = -sc.wall_layers * d if "left" in walls else 0.0
    hi = fl + (sc.wall_layers * d if "right" in walls else 0.0)
    top = side_wall_rows(sc.height, d) * d
    return Faces(lo, hi, 0.0 if "left" in walls else -np.inf,
                 sc.length if "right" in walls else np.inf, top)


class WallFaces(Component):
    """The faces of the scene's walls; :func:`confine` runs inside the Verlet update."""

    name = "wall faces"

    def params(self, cfg) -> Faces:
        return faces_of(cfg)
