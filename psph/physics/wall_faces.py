"""Impermeable wall faces (D19): a counted safety net behind the boundary particles.  A
granular particle that ends a step beyond a wall's face is mirrored back to the same depth
inside and loses its velocity into the wall (both Verlet levels); the rule itself runs in
:func:`psph.integrator.verlet`, the faces are :func:`psph.domain.faces_of`."""
from __future__ import annotations

import numpy as np

from ..domain import NO_FACES, faces_of
from ..keys import Key
from .component import Component

KEYS = {
    "scene.wall_faces": Key(True, bool, "-",
                            "keep grains inside the wall faces (D19); false leaves the walls "
                            "to the boundary particles alone, as in the paper"),
}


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
