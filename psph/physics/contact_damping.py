"""Inelastic contact of grains that have lost their neighbours (D30): a grain with no
granular neighbour, or only one, is held off the floor or off another grain by pressure
alone, and pressure is elastic, so it bounces on almost as fast as it came in.  Here the
part of its velocity along the push on it, relative to what pushes it, is damped, as in the
normal dashpot of a granular contact."""
from __future__ import annotations

import math

import numba as nb

from ..keys import Key
from .component import Component


KEYS = {
    "scene.contact_damping": Key(
        0.5, float, "-",
        "damping ratio zeta_c of the velocity along its contact push of a grain with at "
        "most scene.contact_damping_neighbours granular neighbours closer than h: that "
        "velocity, relative to the neighbours' mean, decays at the rate zeta_c Cs / d (D30); "
        "0 is off",
        lambda v: None if 0 <= v <= 1 else "must lie in [0, 1]"),
    "scene.contact_damping_neighbours": Key(
        1, int, "-", "the contact damping of scene.contact_damping acts on grains with at "
        "most this many granular neighbours closer than h (D30): 0 lone grains against the "
        "walls; 1 also a lone grain landing on another",
        lambda v: None if 0 <= v <= 6 else "must lie in 0..6 (the hexagonal lattice's six "
                                            "neighbours)"),
}


@nb.njit(cache=True, inline="always")
def normal_damping(fx, fy, ux, uy, k):
    """The damping (a_x, a_y) = -k (u.n) n of the velocity u along the push f, n = f/|f|
    (D30); (0, 0) where f is zero."""
    f = math.sqrt(fx * fx + fy * fy)
    if f == 0.0:
        return 0.0, 0.0
    nx = fx / f
    ny = fy / f
    un = ux * nx + uy * ny
    return -k * un * nx, -k * un * ny


@nb.njit(cache=True)
def damp_contacts(n_owned, kind, nnb, v, grav_x, grav_y, rate, dt, acc, most, offsets, nbr,
                  fw, accd, keep):
    """Damp the velocity along the contact push of the grains with at most ``most``
    granular neighbours (D30), into ``accd``.

    For an owned grain with ``nnb`` <= ``most``, f = a - g is the push of its list entries
    (the momentum equation's pair terms, before any other body force) and u is its velocity
    less the mean velocity of the entries inside h (``fw`` non-zero, in list order; boundary
    particles at rest, and none to take for a lone grain: the walls are at rest).  It gets
    a_d = -min(rate, 1/dt) (u.n) n, n = f/|f|: applied to both Verlet levels as a
    forward-Euler step, the cap lets one step stop the normal motion but never reverse it.
    Every other owned particle's ``accd`` row is left as it is with ``keep`` (the non-affine
    viscosity, D29, wrote it this step), else set to zero.  Returns the grains damped.
    """
    k = min(rate, 1.0 / dt)
    count = 0
    for i in range(n_owned):
        ax = 0.0
        ay = 0.0
        if kind[i] == 0 and nnb[i] <= most:
            ux = v[i, 0]
            uy = v[i, 1]
            if nnb[i] > 0:
                sx = 0.0
                sy = 0.0
                c = 0
                for e in range(offsets[i], offsets[i + 1]):
                    if fw[e] != 0.0:
                        j = nbr[e]
                        sx += v[j, 0]
                        sy += v[j, 1]
                        c += 1
                ux -= sx / c
                uy -= sy / c
            ax, ay = normal_damping(acc[i, 0] - grav_x, acc[i, 1] - grav_y, ux, uy, k)
            if ax != 0.0 or ay != 0.0:
                count += 1
        if keep:
            accd[i, 0] += ax
            accd[i, 1] += ay
        else:
            accd[i, 0] = ax
            accd[i, 1] = ay
    return count


@nb.njit(cache=True)
def wall_share(n_owned, kind, nnb, m, v, push, push_c, grav_x, grav_y, rate, dt, out, c):
    """out[c:c+2] += the reaction on one wall of the damping of the lone grains (D30).

    ``push`` is the acceleration of each owned grain by every boundary particle (plus g),
    ``push_c`` by this wall's alone; a lone grain (``nnb`` = 0) damped by a_d
    (:func:`normal_damping`, as :func:`damp_contacts` gives it for the same state) exerts
    -m a_d on the walls that push it, shared in proportion to each wall's push along the
    whole.  A grain with a granular neighbour is damped against that neighbour, not the
    walls."""
    k = min(rate, 1.0 / dt)
    fx_w = 0.0
    fy_w = 0.0
    for i in range(n_owned):
        if kind[i] != 0 or nnb[i] != 0:
            continue
        fx = push[i, 0] - grav_x
        fy = push[i, 1] - grav_y
        ax, ay = normal_damping(fx, fy, v[i, 0], v[i, 1], k)
        if ax == 0.0 and ay == 0.0:
            continue
        share = ((push_c[i, 0] - grav_x) * fx + (push_c[i, 1] - grav_y) * fy) / \
            (fx * fx + fy * fy)
        fx_w -= m[i] * ax * share
        fy_w -= m[i] * ay * share
    out[c] += fx_w
    out[c + 1] += fy_w


class ContactDamping(Component):
    """Chosen when ``scene.contact_damping`` > 0: a damping of the contacts of grains with
    few neighbours, in the integrator's damping array."""

    name = "contact damping"
    KEYS = KEYS
    uses = tuple(KEYS)
    switch = ("scene.contact_damping",)
    damping = True

    def __init__(self, cfg):
        super().__init__(cfg)
        self.most = cfg.scene.contact_damping_neighbours
        #: grains damped on this rank in the last step
        self.damped = 0

    @classmethod
    def accepts(cls, cfg) -> bool:
        return cfg.scene.contact_damping > 0.0

    def params(self, cfg) -> float:
        # the rate zeta_c Cs / d at which a contact is loaded (D30, as D21)
        return cfg.scene.contact_damping * cfg.sph.cs / cfg.sph.d

    def apply(self, sim) -> None:
        """Write the damping of the owned grains with few neighbours to ``sim.accd``."""
        p, nl, mp = sim.parts, sim.nlist, sim.momentum
        self.damped = damp_contacts(p.n_owned, p.kind, p.nnb, p.v, mp.grav_x, mp.grav,
                                    self.prm, sim.dt, p.acc, self.most, nl.offsets, nl.nbr,
                                    nl.fw, sim.accd, mp.nonaffine != 0.0)

    def wall_reaction(self, sim, push, push_c, wall, out, c) -> None:
        """Add to ``out[c:c+2]`` the reaction of this step's damping of lone grains on one
        wall (:func:`wall_share`)."""
        p, mp = sim.parts, sim.momentum
        wall_share(p.n_owned, p.kind, p.nnb, p.m, p.v, push, push_c, mp.grav_x, mp.grav,
                   self.prm, sim.dt, out, c)
