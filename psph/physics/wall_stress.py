"""Stress of the boundary particles (D11): their own pressure (5) and either the Shepard
average of the granular neighbours' deviators, so that a wall resists shear as the material
does (``scene.wall_stress = "mirror"``, the default), or no deviator (``"pressure"``)."""
from __future__ import annotations

from ..keys import Key
from ..operators import boundary_shepard, zero_boundary
from ..pipeline import Pass
from .component import Component

KEYS = {
    "scene.wall_stress": Key("mirror", str, "-",
                             "stress of boundary particles: own pressure plus the granular "
                             "neighbours' deviator ('mirror'), or pressure only", None,
                             ("mirror", "pressure")),
}


def mirror_pass(n, kind, s, offsets, nbr, w):
    """s_i = sum_j W_ij s_j / sum_j W_ij over the granular neighbours j of every boundary
    particle i held ((12) interpolation, Shepard-normalised); 0 with none inside h
    (:func:`psph.operators.boundary_shepard`)."""
    boundary_shepard(n, kind, s, offsets, nbr, w, 1.0)


def zero_pass(n, kind, s):
    """s_i = 0 for every boundary particle held."""
    zero_boundary(n, kind, s)


class Mirror(Component):
    """``scene.wall_stress = "mirror"``; the pair pass fills W_ij on boundary rows for it."""

    name = "mirror wall stress"
    KEYS = KEYS
    uses = tuple(KEYS)
    needs_boundary_w = True

    def apply(self, st) -> None:
        """Set the boundary particles' deviator."""
        p, nl = st.parts, st.nlist
        mirror_pass(p.n, p.kind, p.s, nl.offsets, nl.nbr, nl.w)

    def passes(self, *args) -> list[Pass]:
        return [Pass("wall stress", "pair", ("kind", "s", "w"), ("s_wall",), self.apply,
                     "the boundary rows' s: Shepard mean of the grains' (D11)", "stress")]


class PressureOnly(Component):
    """``scene.wall_stress = "pressure"``: boundary particles carry their pressure alone."""

    name = "pressure wall stress"
    KEYS = KEYS
    uses = tuple(KEYS)
    needs_boundary_w = False

    def apply(self, st) -> None:
        """Set the boundary particles' deviator to zero."""
        p = st.parts
        zero_pass(p.n, p.kind, p.s)

    def passes(self, *args) -> list[Pass]:
        return [Pass("wall stress", "local", ("kind",), ("s_wall",), self.apply,
                     "the boundary rows' s = 0 (D11)", "stress")]
