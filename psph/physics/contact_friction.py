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
from ..pipeline import Pass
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


@nb.njit(cache=True, inline="always")
def along_push(fx, fy, ux, uy):
    """(|f|, n_x, n_y, u.n) for the push f and the velocity u, n = f/|f|; |f| = 0 (and the
    rest zero) where there is no push."""
    f = math.sqrt(fx * fx + fy * fy)
    if f == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    nx = fx / f
    ny = fy / f
    return f, nx, ny, ux * nx + uy * ny


@nb.njit(cache=True)
def coulomb(fx, fy, ux, uy, mu, cap):
    """The Coulomb friction acceleration (a_x, a_y) of a grain pushed with f = (fx, fy) per
    unit mass while it slides at u = (ux, uy) (D27): with n = f/|f| and u_t = u - (u.n) n,
    a_t = -min(mu |f|, cap |u_t|) u_t/|u_t|; (0, 0) where f or u_t is zero."""
    f, nx, ny, un = along_push(fx, fy, ux, uy)
    if f == 0.0:
        return 0.0, 0.0
    tx = ux - un * nx
    ty = uy - un * ny
    ut = math.sqrt(tx * tx + ty * ty)
    if ut == 0.0:
        return 0.0, 0.0
    a = min(mu * f, cap * ut)
    return -a * tx / ut, -a * ty / ut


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
def grain_friction(n_owned, kind, nnb, v, grav_x, grav_y, mu, dt, acc, most, offsets, nbr,
                   fw):
    """Add Coulomb friction to the acceleration of the grains with at most ``most`` granular
    neighbours (D27; D28 for ``most`` > 0).

    For an owned grain with ``nnb`` = 0 every pair term of (18) is with boundary particles,
    so f = a - g is the walls' push on it per unit mass, and the sliding u is its velocity
    (the walls are at rest).  For 0 < ``nnb`` <= ``most``, f = a - g is its neighbours' push
    (grains and walls) and u is its velocity less the mean velocity of the list entries
    inside h (``fw`` non-zero; boundary particles at rest), in list order.  The grain gets
    :func:`coulomb` with the cap 1/(2 dt), which lets one Verlet step
    (v^{n+1} = v^{n-1} + 2 dt a^n) stop the sliding but never reverse it.  Returns the
    number of grains braked.
    """
    cap = 0.5 / dt
    count = 0
    for i in range(n_owned):
        if kind[i] != 0 or nnb[i] > most:
            continue
        fx = acc[i, 0] - grav_x
        fy = acc[i, 1] - grav_y
        ux = v[i, 0]
        uy = v[i, 1]
        if nnb[i] > 0 and (fx != 0.0 or fy != 0.0):
            # relative to the neighbours inside h (D28); without a push there is no
            # friction and no mean to take
            ux, uy = relative_velocity(i, v, offsets, nbr, fw)
        ax, ay = coulomb(fx, fy, ux, uy, mu, cap)
        if ax == 0.0 and ay == 0.0:
            continue
        acc[i, 0] += ax
        acc[i, 1] += ay
        count += 1
    return count


@nb.njit(cache=True, inline="always")
def normal_damping(fx, fy, ux, uy, k):
    """The damping (a_x, a_y) = -k (u.n) n of the velocity u along the push f, n = f/|f|
    (D30); (0, 0) where f is zero."""
    f, nx, ny, un = along_push(fx, fy, ux, uy)
    if f == 0.0:
        return 0.0, 0.0
    return -k * un * nx, -k * un * ny


@nb.njit(cache=True)
def lone_share(n_owned, kind, nnb, m, v, push, push_c, grav_x, grav_y, mu, cap, k, out, c):
    """out[c:c+2] += the reaction on one wall of a contact law of the lone grains: the
    friction of D27 (:func:`coulomb` with ``mu`` and ``cap``) where ``k`` is 0, else the
    damping of D30 (:func:`normal_damping` with rate ``k``).

    ``push`` is the acceleration of each owned grain by every boundary particle (plus g),
    ``push_c`` by this wall's alone; a lone grain (``nnb`` = 0) that the law gives a (as
    the law's component gives it for the same state) exerts -m a on the walls that push
    it, shared in proportion to each wall's push along the whole: ((push_c - g).f)/|f|^2,
    which adds up to 1 over the walls."""
    fx_w = 0.0
    fy_w = 0.0
    for i in range(n_owned):
        if kind[i] != 0 or nnb[i] != 0:
            continue
        fx = push[i, 0] - grav_x
        fy = push[i, 1] - grav_y
        if k == 0.0:
            ax, ay = coulomb(fx, fy, v[i, 0], v[i, 1], mu, cap)
        else:
            ax, ay = normal_damping(fx, fy, v[i, 0], v[i, 1], k)
        if ax == 0.0 and ay == 0.0:
            continue
        share = ((push_c[i, 0] - grav_x) * fx + (push_c[i, 1] - grav_y) * fy) / \
            (fx * fx + fy * fy)
        fx_w -= m[i] * ax * share
        fy_w -= m[i] * ay * share
    out[c] += fx_w
    out[c + 1] += fy_w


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

    def apply(self, st) -> None:
        """Brake the sliding of the owned grains with few neighbours along the push on them."""
        p, nl = st.parts, st.nlist
        gx, gy = self.cfg.gravity
        self.braked = grain_friction(p.n_owned, p.kind, p.nnb, p.v, gx, gy, self.prm, st.dt,
                                     p.acc, self.most, nl.offsets, nl.nbr, nl.fw)

    def passes(self, written=()) -> list[Pass]:
        return [Pass("contact friction", "correction",
                     ("kind", "nnb", "v", "v_rest", "push", "fw", "dt"), ("acc",), self.apply,
                     "Coulomb friction min(mu_c |f|, |u_t|/(2 dt)) of grains with few "
                     "neighbours (D27, D28)")]

    def wall_reaction(self, st, push, push_c, wall, out, c) -> None:
        """Add to ``out[c:c+2]`` the reaction of this step's friction of lone grains on one
        wall (:func:`lone_share`): ``push`` the grains' acceleration by every boundary
        particle, ``push_c`` by that wall's (each plus g); ``wall`` is unused (the share
        follows the push)."""
        p = st.parts
        gx, gy = self.cfg.gravity
        lone_share(p.n_owned, p.kind, p.nnb, p.m, p.v, push, push_c, gx, gy,
                   self.prm, 0.5 / st.dt, 0.0, out, c)
