"""Inelastic wall contact (D21): the velocity of a grain normal to a wall it touches is damped,
as in the normal dashpot of a granular contact, so that grains landing on the floor or thrown
at a wall do not bounce back almost elastically from the boundary particles' pressure."""
from __future__ import annotations

import numba as nb
import numpy as np

from ..keys import Key
from ..pipeline import Pass
from .component import Component
from .wall_faces import faces_of

KEYS = {
    "scene.wall_damping": Key(0.0, float, "-",
                              "damping ratio zeta of a grain's velocity normal to a wall it "
                              "touches: that velocity decays at the rate zeta Cs / d (D21); "
                              "0 is off",
                              lambda v: None if 0 <= v <= 1 else "must lie in [0, 1]"),
}


@nb.njit(cache=True, inline="always")
def touched_walls(xi, yi, faces, reach):
    """Which walls a grain at (xi, yi) is within ``reach`` of: (the floor, as a bool; the side
    wall, 0 none, 1 the left, 2 the right; a grain within reach of both is the left one's).
    ``faces`` as :meth:`psph.physics.wall_faces.WallFaces.params` (floor x-range, left and
    right faces, the walls' top)."""
    floor = yi < reach and faces[0] <= xi <= faces[1]
    side = 0
    if yi < faces[4]:
        if xi < faces[2] + reach:
            side = 1
        elif xi > faces[3] - reach:
            side = 2
    return floor, side


@nb.njit(cache=True)
def damp_normal(n_owned, kind, x, v, faces, reach, rate, dt, acc):
    """Damp the velocity normal to each wall face of the grains within ``reach`` of it (D21).

    A grain whose centre lies within ``reach`` = h - d/2 of a face (so that it has that
    wall's first row of boundary particles, d/2 behind the face, in its support;
    :func:`touched_walls`) gets a_n -= min(rate |u_n|, |u_n| / (2 dt)) sign(u_n) for its
    velocity u_n normal to the face, towards the wall or away from it.  The cap lets one
    Verlet step (v^{n+1} = v^{n-1} + 2 dt a^n) stop the normal motion but never reverse it.
    """
    k = min(rate, 0.5 / dt)
    for i in range(n_owned):
        if kind[i] != 0:
            continue
        floor, side = touched_walls(x[i, 0], x[i, 1], faces, reach)
        if floor:
            acc[i, 1] -= k * v[i, 1]
        if side:
            acc[i, 0] -= k * v[i, 0]


@nb.njit(cache=True)
def wall_share(n_owned, kind, m, x, v, faces, reach, rate, dt, wall, out, c):
    """out[c:c+2] += the reaction of the damping of :func:`damp_normal` on one wall: +m k u_n
    of each grain it damps against that wall (``wall`` 0 the floor, 1 the left wall, 2 the
    right; :func:`touched_walls`)."""
    k = min(rate, 0.5 / dt)
    fx = 0.0
    fy = 0.0
    for i in range(n_owned):
        if kind[i] != 0:
            continue
        floor, side = touched_walls(x[i, 0], x[i, 1], faces, reach)
        if wall == 0 and floor:
            fy += m[i] * k * v[i, 1]
        elif wall > 0 and side == wall:
            fx += m[i] * k * v[i, 0]
    out[c] += fx
    out[c + 1] += fy


class WallDamping(Component):
    """Chosen when ``scene.wall_damping`` > 0: a body force on the grains touching a wall."""

    name = "wall damping"
    KEYS = KEYS
    uses = tuple(KEYS)
    switch = ("scene.wall_damping",)

    @classmethod
    def accepts(cls, cfg) -> bool:
        return cfg.scene.wall_damping > 0.0

    def params(self, cfg) -> tuple[float, float]:
        # the contact's reach h - d/2 and the damping rate zeta Cs / d (D21)
        return cfg.h - 0.5 * cfg.sph.d, cfg.scene.wall_damping * cfg.sph.cs / cfg.sph.d

    def __init__(self, cfg):
        super().__init__(cfg)
        self.faces = np.array(faces_of(cfg))

    def apply(self, st) -> None:
        """Add the damping to the owned granular particles' acceleration."""
        p = st.parts
        reach, rate = self.prm
        damp_normal(p.n_owned, p.kind, p.x, p.v, self.faces, reach, rate, st.dt, p.acc)

    def passes(self, written=()) -> list[Pass]:
        return [Pass("wall damping", "correction", ("kind", "x", "v", "acc", "dt"), ("acc",),
                     self.apply, "a_n -= min(zeta Cs/d, 1/(2 dt)) u_n of grains at a wall "
                     "(D21)")]

    def wall_reaction(self, st, push, push_c, wall, out, c) -> None:
        """Add to ``out[c:c+2]`` the reaction of the damping on wall number ``wall``
        (:func:`wall_share`; nothing on a named boundary, which it does not damp)."""
        if wall < 0:
            return
        p = st.parts
        reach, rate = self.prm
        wall_share(p.n_owned, p.kind, p.m, p.x, p.v, self.faces, reach, rate, st.dt, wall,
                   out, c)
