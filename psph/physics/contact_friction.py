"""Coulomb friction of a lone grain against a wall (D27): a grain with no granular neighbour
inside its support feels no stress of the material, so nothing but the artificial viscosity
brakes it as it slides on the floor; here the boundary particles' push on it, its contact
force, carries a Coulomb friction, as the floor of a real grain does."""
from __future__ import annotations

import math

import numba as nb

from ..keys import Key
from .component import Component


def _friction(v):
    return None if v >= 0.0 else "must be >= 0"


KEYS = {
    "scene.contact_friction": Key(0.38, float, "-",
                                  "Coulomb friction coefficient mu_c of a grain with no "
                                  "granular neighbour closer than h against the boundary "
                                  "particles that push it (D27; the default is the default "
                                  "material's mu_s); 0 is off", _friction),
}


@nb.njit(cache=True)
def lone_grain_friction(n_owned, kind, nnb, v, grav_x, grav_y, mu, dt, acc):
    """Add Coulomb friction to the lone granular grains' acceleration (D27).

    For an owned grain with ``nnb`` = 0 every pair term of (18) is with boundary particles,
    so f = a - g is the walls' push on it per unit mass.  With n = f/|f| and the velocity
    along the wall u_t = u - (u.n) n, it gets a_t = -min(mu |f|, |u_t| / (2 dt)) u_t/|u_t|:
    the cap lets one Verlet step (v^{n+1} = v^{n-1} + 2 dt a^n) stop the sliding but never
    reverse it.  Returns the number of grains braked.
    """
    cap = 0.5 / dt
    count = 0
    for i in range(n_owned):
        if kind[i] != 0 or nnb[i] != 0:
            continue
        fx = acc[i, 0] - grav_x
        fy = acc[i, 1] - grav_y
        f = math.sqrt(fx * fx + fy * fy)
        if f == 0.0:
            continue
        nx = fx / f
        ny = fy / f
        un = v[i, 0] * nx + v[i, 1] * ny
        tx = v[i, 0] - un * nx
        ty = v[i, 1] - un * ny
        ut = math.sqrt(tx * tx + ty * ty)
        if ut == 0.0:
            continue
        a = min(mu * f, cap * ut)
        acc[i, 0] -= a * tx / ut
        acc[i, 1] -= a * ty / ut
        count += 1
    return count


class ContactFriction(Component):
    """Chosen when ``scene.contact_friction`` > 0: Coulomb friction of lone grains."""

    name = "contact friction"
    KEYS = KEYS
    uses = tuple(KEYS)
    switch = ("scene.contact_friction",)

    @classmethod
    def accepts(cls, cfg) -> bool:
        return cfg.scene.contact_friction > 0.0

    def params(self, cfg) -> float:
        return cfg.scene.contact_friction

    def apply(self, sim) -> None:
        """Brake the owned lone grains' sliding along the walls that push them."""
        p = sim.parts
        mp = sim.momentum
        lone_grain_friction(p.n_owned, p.kind, p.nnb, p.v, mp.grav_x, mp.grav, self.prm,
                            sim.dt, p.acc)
