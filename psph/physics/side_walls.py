"""Side-wall friction of a quasi-2-D laboratory channel (D20): the Coulomb friction of its two
walls, parallel to the plane of the flow, averaged over its width W, as a body force."""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..keys import Key
from ..pipeline import Pass
from .component import Component

KEYS = {
    "scene.side_wall_friction_deg": Key(0.0, float, "deg",
                                        "friction angle delta_w between the grains and the "
                                        "channel's side walls (with channel_width > 0)",
                                        lambda v: None if 0 <= v < 90
                                        else "must lie in [0, 90) degrees"),
}


@nb.njit(cache=True)
def side_wall_friction(n_owned, kind, v, rho, p, coef, dt, acc):
    """Coulomb friction of a quasi-2-D channel's two side walls, averaged over its width W
    (D20): a_i -= min(coef P_i / rho_i, |u_i| / (2 dt)) u_i / |u_i|, coef = 2 tan(delta_w) / W.

    The walls' normal stress is taken as the pressure P (K_w = 1).  The cap lets the walls
    stop a grain within one Verlet step (v^{n+1} = v^{n-1} + 2 dt a^n) but never reverse it;
    a grain at rest feels no wall force.  Owned granular particles only; ``acc`` is updated.
    """
    for i in range(n_owned):
        if kind[i] != 0:
            continue
        sp = math.sqrt(v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1])
        if sp == 0.0:
            continue
        a = min(coef * max(p[i], 0.0) / rho[i], sp / (2.0 * dt))
        acc[i, 0] -= a * v[i, 0] / sp
        acc[i, 1] -= a * v[i, 1] / sp


class SideWalls(Component):
    """Chosen when ``scene.channel_width`` > 0."""

    name = "side-wall friction"
    KEYS = KEYS
    uses = tuple(KEYS)
    switch = ("scene.channel_width",)

    @classmethod
    def accepts(cls, cfg) -> bool:
        return cfg.scene.channel_width > 0.0

    def params(self, cfg) -> float:
        # a_f = 2 tan(delta_w) P / (rho W) (D20)
        sc = cfg.scene
        return 2.0 * np.tan(np.radians(sc.side_wall_friction_deg)) / sc.channel_width

    def apply(self, st) -> None:
        """Add the walls' friction to the owned granular particles' acceleration."""
        p = st.parts
        side_wall_friction(p.n_owned, p.kind, p.v, p.rho, p.p, self.prm, st.dt, p.acc)

    def passes(self, written=()) -> list[Pass]:
        return [Pass("side-wall friction", "correction", ("kind", "v", "rho", "p", "acc", "dt"),
                     ("acc",), self.apply, "a -= min(2 tan(delta_w) P/(rho W), |u|/(2 dt)) "
                     "u/|u| (D20)")]
