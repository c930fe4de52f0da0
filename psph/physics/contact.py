"""The contact of grains that have lost their neighbours (D27, D28, D30): one law, one pass,
one reaction on the walls.

With a kernel support of 1.1 d a dilation of 10 % parts two neighbours, and a grain with no
granular neighbour, or only one, feels no stress of the material: nothing brakes it as it
slides on the floor, and the boundary particles' pressure, which is elastic, throws it back
up as fast as it landed.  For such a grain the push of its list entries, f = a - g (the
momentum equation's pair terms, before any body force), is its contact force, and its
velocity u relative to what pushes it (its neighbours' mean inside h; the walls are at rest)
is the contact's sliding and approach.  With n = f/|f|, u_n = u.n and u_t = u - u_n n:

- the normal dashpot (D30), for grains with at most ``contact.damping_neighbours`` granular
  neighbours: a_n = -min(zeta_c Cs/d, 1/dt) u_n n;
- the Coulomb friction (D27; D28 for grains with up to ``contact.friction_neighbours``
  neighbours): a_t = -min(mu_c |f|, |u_t|/dt) u_t/|u_t|.

Their sum goes to the integrator's damping array (applied to both Verlet levels as a
forward-Euler step, :func:`psph.integrator.verlet`): the caps let one step stop the normal or
the sliding motion but never reverse it.  The walls' force diagnostics hold the reaction of
the lone grains' law (:func:`contact_reaction`), the same law evaluated on the walls' push.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb

from ..keys import Key
from ..pipeline import Pass
from .component import Component


def _nonneg(v):
    return None if v >= 0.0 else "must be >= 0"


def _unit(v):
    return None if 0 <= v <= 1 else "must lie in [0, 1]"


def _count(v):
    return None if 0 <= v <= 6 else "must lie in 0..6 (the hexagonal lattice's six neighbours)"


KEYS = {
    "contact.friction": Key(
        0.38, float, "-", "Coulomb friction coefficient mu_c of a grain with few granular "
        "neighbours closer than h against what pushes it (D27; the default is the default "
        "material's mu_s); 0 is off", _nonneg),
    "contact.friction_neighbours": Key(
        0, int, "-", "the friction of contact.friction acts on grains with at most this many "
        "granular neighbours closer than h, their velocity taken relative to their "
        "neighbours' mean (D28); 0: lone grains only (D27)", _count),
    "contact.damping": Key(
        0.5, float, "-", "damping ratio zeta_c of the velocity along its contact push of a "
        "grain with few granular neighbours: that velocity, relative to the neighbours' mean, "
        "decays at the rate zeta_c Cs / d (D30); 0 is off", _unit),
    "contact.damping_neighbours": Key(
        1, int, "-", "the damping of contact.damping acts on grains with at most this many "
        "granular neighbours closer than h (D30): 0 lone grains against the walls; 1 also a "
        "lone grain landing on another", _count),
}

#: the keys' names before they had a section of their own: accepted, with a warning
RENAMED = {
    "scene.contact_friction": "contact.friction",
    "scene.contact_friction_neighbours": "contact.friction_neighbours",
    "scene.contact_damping": "contact.damping",
    "scene.contact_damping_neighbours": "contact.damping_neighbours",
}


class Law(NamedTuple):
    """The contact law's constants: mu_c and K_f of the friction, the dashpot's rate
    zeta_c Cs / d (the rate at which a contact is loaded) and K_d."""

    friction: float
    friction_neighbours: int
    rate: float
    damping_neighbours: int


@nb.njit(cache=True, inline="always")
def relative_velocity(i, v, offsets, nbr, fw):
    """u_i less the mean velocity of the list entries of ``i`` inside h (``fw`` non-zero),
    summed in list order, so the same on any number of ranks (boundary particles at rest);
    u_i where there is none."""
    sx = 0.0
    sy = 0.0
    c = 0
    for k in range(offsets[i], offsets[i + 1]):
        if fw[k] != 0.0:
            j = nbr[k]
            sx += v[j, 0]
            sy += v[j, 1]
            c += 1
    if c == 0:
        return v[i, 0], v[i, 1]
    return v[i, 0] - sx / c, v[i, 1] - sy / c


@nb.njit(cache=True)
def contact_law(fx, fy, ux, uy, law, nnb, dt):
    """The contact acceleration (a_x, a_y) of a grain with ``nnb`` granular neighbours,
    pushed with f = (fx, fy) per unit mass while it moves at u = (ux, uy) relative to what
    pushes it: the normal dashpot of D30 where ``nnb`` <= K_d, plus the Coulomb friction of
    D27/D28 where ``nnb`` <= K_f (module docstring); (0, 0) where f is zero.  ``law`` is a
    :class:`Law` (or the same four values as a tuple)."""
    mu, most_f, rate, most_d = law
    f = math.sqrt(fx * fx + fy * fy)
    if f == 0.0:
        return 0.0, 0.0
    nx = fx / f
    ny = fy / f
    un = ux * nx + uy * ny
    ax = 0.0
    ay = 0.0
    if rate > 0.0 and nnb <= most_d:
        k = min(rate, 1.0 / dt)
        ax -= k * un * nx
        ay -= k * un * ny
    if mu > 0.0 and nnb <= most_f:
        tx = ux - un * nx
        ty = uy - un * ny
        ut = math.sqrt(tx * tx + ty * ty)
        if ut > 0.0:
            a = min(mu * f, ut / dt)
            ax -= a * tx / ut
            ay -= a * ty / ut
    return ax, ay


@nb.njit(cache=True)
def contact_pass(n_owned, a, nl, law, grav, dt, keep, accd):
    """The contact law of every owned grain with few neighbours into ``accd``: added to each
    owned row with ``keep`` (an earlier pass wrote ``accd`` this step), else written over it
    (zero where no grain is in contact).  ``a`` is the particles' record (kind, nnb, v, and
    acc holding the momentum equation's push plus g), ``nl`` the lists' (the entries inside
    h for the neighbours' mean), ``grav`` = (g_x, g_y).  Returns the grains it acted on."""
    kind, nnb, v, acc = a.kind, a.nnb, a.v, a.acc
    most = max(law[1], law[3])
    count = 0
    for i in range(n_owned):
        ax = 0.0
        ay = 0.0
        if kind[i] == 0 and nnb[i] <= most:
            ux = v[i, 0]
            uy = v[i, 1]
            if nnb[i] > 0:
                ux, uy = relative_velocity(i, v, nl.offsets, nl.nbr, nl.fw)
            ax, ay = contact_law(acc[i, 0] - grav[0], acc[i, 1] - grav[1], ux, uy, law, nnb[i],
                                 dt)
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
def contact_reaction(n_owned, a, push, push_c, law, grav, dt, out, c):
    """out[c:c+2] += the reaction on one wall of the contact law of the lone grains.

    ``push`` is the acceleration of each owned grain by every boundary particle (plus g),
    ``push_c`` by this wall's alone; a lone grain (``nnb`` = 0: only walls push it, and u is
    its own velocity, the walls being at rest) that :func:`contact_law` gives a, as the
    step's pass gives it for the same state, exerts -m a on the walls that push it, shared
    in proportion to each wall's push along the whole, ((push_c - g).f)/|f|^2, which adds up
    to 1 over the walls.  ``a`` is the particles' record (kind, nnb, m, v)."""
    kind, nnb, m, v = a.kind, a.nnb, a.m, a.v
    fx_w = 0.0
    fy_w = 0.0
    for i in range(n_owned):
        if kind[i] != 0 or nnb[i] != 0:
            continue
        fx = push[i, 0] - grav[0]
        fy = push[i, 1] - grav[1]
        ax, ay = contact_law(fx, fy, v[i, 0], v[i, 1], law, 0, dt)
        if ax == 0.0 and ay == 0.0:
            continue
        share = ((push_c[i, 0] - grav[0]) * fx + (push_c[i, 1] - grav[1]) * fy) / \
            (fx * fx + fy * fy)
        fx_w -= m[i] * ax * share
        fy_w -= m[i] * ay * share
    out[c] += fx_w
    out[c + 1] += fy_w


class Contact(Component):
    """Chosen when ``contact.friction`` or ``contact.damping`` is above 0: the contact law of
    grains with few neighbours, in the integrator's damping array."""

    name = "contact"
    KEYS = KEYS
    uses = tuple(KEYS)
    switch = ("contact.friction", "contact.damping")

    def __init__(self, cfg):
        super().__init__(cfg)
        self.grav = tuple(cfg.gravity)
        #: whether it adds to a damping an earlier pass wrote (set by :meth:`passes`)
        self.keep = False
        #: grains it acted on, on this rank, in the last step
        self.count = 0

    @classmethod
    def accepts(cls, cfg) -> bool:
        return cfg.contact.friction > 0.0 or cfg.contact.damping > 0.0

    def params(self, cfg) -> Law:
        co = cfg.contact
        return Law(co.friction, co.friction_neighbours, co.damping * cfg.sph.cs / cfg.sph.d,
                   co.damping_neighbours)

    def apply(self, st) -> None:
        """The contact law of the owned grains with few neighbours into ``st.accd``."""
        p = st.parts
        self.count = contact_pass(p.n_owned, p.record(), st.nlist.record(), self.prm,
                                  self.grav, st.dt, self.keep, st.accd)

    def passes(self, written=()) -> list[Pass]:
        """One pass; it adds to the damping ``accd`` where an earlier pass wrote it (the
        non-affine viscosity, D29), else it writes every owned row."""
        self.keep = "accd" in written
        return [Pass("contact", "correction", ("kind", "nnb", "v", "v_rest", "push", "fw", "dt")
                     + (("accd",) if self.keep else ()), ("accd",), self.apply,
                     "-min(zeta_c Cs/d, 1/dt) u_n n - min(mu_c |f|, |u_t|/dt) u_t/|u_t| of "
                     "grains with few neighbours (D27, D28, D30)")]

    def wall_reaction(self, sim, push, push_c, wall, out, c) -> None:
        """Add to ``out[c:c+2]`` the reaction of the lone grains' contact law on one wall
        (:func:`contact_reaction`): ``push`` the grains' acceleration by every boundary
        particle, ``push_c`` by that wall's (each plus g); ``wall`` is unused (the share
        follows the push).  ``sim`` has the particles and the step ``dt``."""
        p = sim.parts
        contact_reaction(p.n_owned, p.record(), push, push_c, self.prm, self.grav, sim.dt,
                         out, c)
