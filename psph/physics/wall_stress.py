"""Stress of the boundary particles (D11): their own pressure (5) and either the Shepard
average of the granular neighbours' deviators, so that a wall resists shear as the material
does (``scene.wall_stress = "mirror"``, the default), or no deviator (``"pressure"``)."""
from __future__ import annotations

import numba as nb

from ..keys import Key
from .component import Component

KEYS = {
    "scene.wall_stress": Key("mirror", str, "-",
                             "stress of boundary particles: own pressure plus the granular "
                             "neighbours' deviator ('mirror'), or pressure only", None,
                             ("mirror", "pressure")),
}


@nb.njit(cache=True)
def mirror_pass(n, kind, s, offsets, nbr, w):
    """s_i = sum_j W_ij s_j / sum_j W_ij over the granular neighbours j of every boundary
    particle i held ((12) interpolation, Shepard-normalised); 0 with none inside h."""
    for i in range(n):
        if kind[i] == 0:
            continue
        wsum = 0.0
        axx = 0.0
        ayy = 0.0
        axy = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = nbr[k]
            if kind[j] == 0 and w[k] != 0.0:
                wsum += w[k]
                axx += w[k] * s[j, 0]
                ayy += w[k] * s[j, 1]
                axy += w[k] * s[j, 2]
        if wsum > 0.0:
            s[i, 0] = axx / wsum
            s[i, 1] = ayy / wsum
            s[i, 2] = axy / wsum
        else:
            s[i, 0] = 0.0
            s[i, 1] = 0.0
            s[i, 2] = 0.0


@nb.njit(cache=True)
def zero_pass(n, kind, s):
    """s_i = 0 for every boundary particle held."""
    for i in range(n):
        if kind[i] != 0:
            s[i, 0] = 0.0
            s[i, 1] = 0.0
            s[i, 2] = 0.0


class Mirror(Component):
    """``scene.wall_stress = "mirror"``; the pair pass fills W_ij on boundary rows for it."""

    name = "mirror wall stress"
    KEYS = KEYS
    uses = tuple(KEYS)
    needs_boundary_w = True

    def apply(self, sim) -> None:
        """Set the boundary particles' deviator."""
        p, nl = sim.parts, sim.nlist
        mirror_pass(p.n, p.kind, p.s, nl.offsets, nl.nbr, nl.w)


class PressureOnly(Component):
    """``scene.wall_stress = "pressure"``: boundary particles carry their pressure alone."""

    name = "pressure wall stress"
    KEYS = KEYS
    uses = tuple(KEYS)
    needs_boundary_w = False

    def apply(self, sim) -> None:
        """Set the boundary particles' deviator to zero."""
        p = sim.parts
        zero_pass(p.n, p.kind, p.s)
