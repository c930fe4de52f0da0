"""The domain's geometry that follows from the configuration alone (pure functions of the
scene keys): the period of a periodic x, the floor's length and the columns of its boundary
particles, the side walls' rows, and the wall faces that keep the grains inside them.

The configuration (:mod:`psph.config`, its ``floor_length`` and ``period``), the scene
(:mod:`psph.scene`), which lays the particles, and the wall faces
(:mod:`psph.physics.wall_faces`), which hold the grains in, all read it here, so none of them
imports another for it.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from .config import Config


def period(length: float, d: float) -> float:
    """Period of a periodic x (``scene.periodic_x``), m: the length L0 rounded to whole d."""
    return max(1, round(length / d)) * d


def floor_length(sc, d: float) -> float:
    """The floor's length from x = 0, m, for the scene section ``sc``: the period of a
    periodic x, ``scene.floor_length`` where given, else the automatic choice: Lube's
    large-a runout plus a margin, with 1 + 3a keeping the plane-strain runouts of tall
    columns (up to 20 L0 at a = 8, docs/validation.md) on the floor."""
    if sc.periodic_x:
        return period(sc.length, d)
    if sc.floor_length > 0:
        return sc.floor_length
    a = sc.height / sc.length
    return sc.length * max(2.0 + 3.0 * a ** (2.0 / 3.0), 1.0 + 3.0 * a)


def floor_columns(cfg: Config) -> tuple[int, int]:
    """The floor's boundary particles sit at x = (i + 1/2) d for i0 <= i < i1.

    The floor runs from x = 0 to the floor length (under a left wall it starts under the
    wall, -wall_layers d; it runs on under a right wall).  Without a left wall it reaches as
    far to the left of the column as to its right, so that a free column spreads both ways
    on a floor symmetric about the column's middle.
    """
    sc, d, nl = cfg.scene, cfg.sph.d, cfg.scene.wall_layers
    walls = set(sc.walls)
    fl = cfg.floor_length
    if "right" in walls:
        fl = max(fl, sc.length)
    nfx = round(fl / d)
    i0 = -nl if "left" in walls else -(nfx - max(1, round(sc.length / d)))
    return i0, nfx + (nl if "right" in walls else 0)


def side_wall_rows(height: float, d: float) -> int:
    """Rows of boundary particles in a side wall: the walls stand 1.2 H0 high."""
    return round(1.2 * height / d) + 1


class Faces(NamedTuple):
    """The floor's x-range, the left and right faces (-inf / +inf where there is no wall)
    and the side walls' top."""

    floor_lo: float
    floor_hi: float
    left: float
    right: float
    top: float


#: Faces no point is ever beyond (an empty floor range, no side walls): the rule is off.
NO_FACES = Faces(np.inf, -np.inf, -np.inf, np.inf, -np.inf)


def faces_of(cfg: Config) -> Faces:
    """Wall faces of the scene.

    The floor's face y = 0 spans the boundary particles under it, from the first
    (:func:`floor_columns`: x = -layers d under a left wall) to the floor's end; a missing
    side wall is at -inf / +inf, a missing floor is an empty range.  The side walls' height
    is :func:`side_wall_rows`.
    """
    sc, d = cfg.scene, cfg.sph.d
    if sc.periodic_x:
        # a periodic floor has no ends, and there are no side walls
        return Faces(-np.inf, np.inf, -np.inf, np.inf, -np.inf)
    walls = set(sc.walls)
    fl = cfg.floor_length
    if "right" in walls:
        fl = max(fl, sc.length)
    lo = floor_columns(cfg)[0] * d
    hi = fl + (sc.wall_layers * d if "right" in walls else 0.0)
    if "floor" not in walls:
        # no floor (the scene's named boundaries hold the sand): an empty floor range
        lo, hi = np.inf, -np.inf
    top = side_wall_rows(sc.height, d) * d
    return Faces(lo, hi, 0.0 if "left" in walls else -np.inf,
                 sc.length if "right" in walls else np.inf, top)
