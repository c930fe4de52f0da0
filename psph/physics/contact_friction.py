"""Coulomb friction of a lone grain against a wall (D27): a grain with no granular neighbour
inside its support feels no stress of the material, so nothing but the artificial viscosity
brakes it as it slides on the floor; here the boundary particles' push on it, its contact
force, carries a Coulomb friction, as the floor of a real grain does.  Optionally (D28) the
same friction acts on a grain with a few granular neighbours, against its neighbours' mean
velocity: such a grain's strain rate, and so its stress, rests on too few neighbours to
resist its sliding over the deposit's surface."""
from __future__ import annotations

import math

import numba as nb

from ..keys import Key
from .component import Component


def _friction(v):
    return None if v >= 0.0 else "must be >= 0"


def _count(v):
    return None if 0 <= v <= 6 else "must lie in 0..6 (the hexagonal lattice's six neighbours)"


KEYS = {
    "scene.contact_friction": Key(0.38, float, "-",
                                  "Coulomb friction coefficient mu_c of a grain with no "
                                  "granular neighbour closer than h against the boundary "
                                  "particles that push it (D27; the default is the default "
                                  "material's mu_s); 0 is off", _friction),
    "scene.contact_friction_neighbours": Key(
        0, int, "-", "the Coulomb friction of scene.contact_friction also acts on grains with "
        "up to this many granular neighbours closer than h, against their neighbours' mean "
        "velocity (D28); 0: lone grains only (D27)", _count),
}


@nb.njit(cache=True)
def grain_friction(n_owned, kind, nnb, v, grav_x, grav_y, mu, dt, acc, most, offsets, nbr,
                   fw):
    """Add Coulomb friction to the acceleration of the grains with at most ``most`` granular
    neighbours (D27; D28 for ``most`` > 0).

    For an owned grain with ``nnb`` = 0 every pair term of (18) is with boundary particles,
    so f = a - g is the walls' push on it per unit mass, and the sliding u is its velocity
    (the walls are at rest).  For 0 < ``nnb`` <= ``most``, f = a - g is its neighbours' push
    (grains and walls) and u is its velocity less the mean velocity of the list entries
    inside h (``fw`` non-zero; boundary particles at rest), in list order.  With n = f/|f|
    and u_t = u - (u.n) n, the grain gets a_t = -min(mu |f|, |u_t| / (2 dt)) u_t/|u_t|: the
    cap lets one Verlet step (v^{n+1} = v^{n-1} + 2 dt a^n) stop the sliding but never
    reverse it.  Returns the number of grains braked.
    """
    cap = 0.5 / dt
    count = 0
    for i in range(n_owned):
        if kind[i] != 0 or nnb[i] > most:
            continue
        fx = acc[i, 0] - grav_x
        fy = acc[i, 1] - grav_y
        f = math.sqrt(fx * fx + fy * fy)
        if f == 0.0:
            continue
        ux = v[i, 0]
        uy = v[i, 1]
        if nnb[i] > 0:
            # u_i less the mean velocity of the neighbours inside h (D28)
            sx = 0.0
            sy = 0.0
            c = 0
            for k in range(offsets[i], offsets[i + 1]):
                if fw[k] != 0.0:
                    j = nbr[k]
                    sx += v[j, 0]
                    sy += v[j, 1]
                    c += 1
            ux -= sx / c
            uy -= sy / c
        nx = fx / f
        ny = fy / f
        un = ux * nx + uy * ny
        tx = ux - un * nx
        ty = uy - un * ny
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

    def __init__(self, cfg):
        super().__init__(cfg)
        self.most = cfg.scene.contact_friction_neighbours
        #: grains braked on this rank in the last step
        self.braked = 0

    @classmethod
    def accepts(cls, cfg) -> bool:
        return cfg.scene.contact_friction > 0.0

    def params(self, cfg) -> float:
        return cfg.scene.contact_friction

    def apply(self, sim) -> None:
        """Brake the sliding of the owned grains with few neighbours along the push on them."""
        p, nl = sim.parts, sim.nlist
        mp = sim.momentum
        self.braked = grain_friction(p.n_owned, p.kind, p.nnb, p.v, mp.grav_x, mp.grav,
                                     self.prm, sim.dt, p.acc, self.most, nl.offsets, nl.nbr,
                                     nl.fw)
