"""The velocity boundary particles carry in the shear terms (beyond the paper, D26): at rest,
as the paper's walls, or a no-slip wall (Adami, Hu & Adams 2012): in the strain rate of the
stress models and in the artificial viscosity, a boundary particle moves at -v~, v~ the
Shepard mean of its granular neighbours' velocities, so that the velocity interpolated at the
wall's face is zero and the floor grips a shear flow.  The continuity equation and the
particles' positions keep the walls at rest."""
from __future__ import annotations

from ..keys import Key
from ..operators import boundary_shepard, zero_boundary
from ..pipeline import Pass
from .component import Component

KEYS = {
    "scene.wall_velocity": Key("rest", str, "-",
                               "velocity of the boundary particles in the strain rate and the "
                               "artificial viscosity: 'rest' (zero, as in the paper) or "
                               "'no_slip' (minus the Shepard mean of the granular neighbours' "
                               "velocities, Adami et al. 2012: the wall grips a shear flow; D26)",
                               None, ("rest", "no_slip")),
}


def extrapolate(n, kind, v, offsets, nbr, w):
    """v_i = -sum_j W_ij v_j / sum_j W_ij over the granular neighbours j of every boundary
    particle i held (a no-slip wall at rest: 2 v_wall - v~ with v_wall = 0); 0 with none
    inside h (:func:`psph.operators.boundary_shepard`).  Only boundary rows are written and
    only granular velocities read."""
    boundary_shepard(n, kind, v, offsets, nbr, w, -1.0)


def at_rest(n, kind, v):
    """v_i = 0 for every boundary particle held."""
    zero_boundary(n, kind, v)


class Rest(Component):
    """``scene.wall_velocity = "rest"``: boundary particles at rest in every term."""

    name = "walls at rest"
    KEYS = KEYS
    uses = tuple(KEYS)
    needs_boundary_w = False
    #: whether the shear terms see other boundary velocities than the continuity equation
    #: (then the velocity gradient cannot be summed in the pair pass)
    sets_velocity = False

    @classmethod
    def accepts(cls, cfg) -> bool:
        return cfg.scene.wall_velocity == "rest"

    def set(self, st) -> None:
        """Before the stress: the boundary particles' shear-term velocity (nothing here)."""

    def restore(self, st) -> None:
        """After the momentum equation: the boundary particles at rest again (nothing here)."""

    def shear_passes(self) -> list[Pass]:
        """The passes that set the walls' velocity of the shear terms (none: at rest)."""
        return []

    def rest_passes(self) -> list[Pass]:
        """The passes that put the walls back at rest after the momentum equation."""
        return []


class NoSlip(Rest):
    """``scene.wall_velocity = "no_slip"`` (D26); the pair pass fills W_ij on boundary rows."""

    name = "no-slip walls"
    needs_boundary_w = True
    sets_velocity = True

    @classmethod
    def accepts(cls, cfg) -> bool:
        return cfg.scene.wall_velocity == "no_slip"

    def set(self, st) -> None:
        p, nl = st.parts, st.nlist
        extrapolate(p.n, p.kind, p.v, nl.offsets, nl.nbr, nl.w)

    def restore(self, st) -> None:
        p = st.parts
        at_rest(p.n, p.kind, p.v)

    def shear_passes(self) -> list[Pass]:
        return [Pass("no-slip wall velocity", "pair", ("kind", "v", "w"), ("v_wall",), self.set,
                     "the boundary rows' v = -(Shepard mean of the grains') (D26)", "stress")]

    def rest_passes(self) -> list[Pass]:
        return [Pass("walls at rest", "local", ("kind",), ("v_wall", "v_rest"), self.restore,
                     "the boundary rows' v = 0 again (D26)")]
