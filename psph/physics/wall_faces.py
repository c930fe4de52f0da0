"""Impermeable wall faces (D19): a counted safety net behind the boundary particles.  A
granular particle that ends a step beyond a wall's face is mirrored back to the same depth
inside and loses its velocity into the wall (both Verlet levels); the rule itself runs in
:func:`psph.integrator.verlet`."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..keys import Key
from ..domain import floor_columns, side_wall_rows
from .component import Component

KEYS = {
    "scene.wall_faces": Key(True, bool, "-",
                            "keep grains inside the wall faces (D19); false leaves the walls "
                            "to the boundary particles alone, as in the paper"),
}


class Faces(NamedTuple):
    """The floor's x-range, the left and right faces (-inf / +inf where there is no wall)
    and the side walls' top."""

    floor_lo: float
    floor_hi: float
    left: float
    right: float
    top: float


def faces_of(cfg) -> Faces:
    """Wall faces of the scene.

    The floor's face y = 0 spans the boundary particles under it, from the first
    (:func:`psph.domain.floor_columns`: x = -layers d under a left wall) to the floor's end; a missing side wall is at -inf / +inf, a missing floor is an empty range.  The
    side
    walls' height is :func:`psph.domain.side_wall_rows`.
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


#: Faces no point is ever beyond (an empty floor range, no side walls): the rule is off.
NO_FACES = Faces(np.inf, -np.inf, -np.inf, np.inf, -np.inf)


class WallFaces(Component):
    """The faces of the scene's walls.  Their rule runs inside the Verlet update
    (:func:`psph.integrator.verlet`), fused into its loop: a per-particle call there costs
    ten times the loop itself (measured with numba 0.60; docs/architecture.md).  With
    ``scene.wall_faces = false`` the rule is given :data:`NO_FACES` and does nothing; the
    guard on grains inside the walls (:mod:`psph.guards`) still reads the true faces."""

    name = "wall faces"
    KEYS = KEYS
    uses = tuple(KEYS)

    def __init__(self, cfg):
        #: the scene's faces, whether or not the rule keeps grains inside them, and the same
        #: as the array the numba passes read (the guards, the diagnostics, wall damping)
        self.true_faces = faces_of(cfg)
        self.true_array = np.array(self.true_faces)
        super().__init__(cfg)

    def params(self, cfg) -> np.ndarray:
        """The faces as the array (floor_lo, floor_hi, left, right, top) of the Verlet pass
        (:data:`NO_FACES` when the rule is off)."""
        return self.true_array if cfg.scene.wall_faces else np.array(NO_FACES)
