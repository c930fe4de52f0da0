"""Inelastic contact of grains that have lost their neighbours (D30): a grain with no
granular neighbour, or only one, is held off the floor or off another grain by pressure
alone, and pressure is elastic, so it bounces on almost as fast as it came in.  Here the
part of its velocity along the push on it, relative to what pushes it, is damped, as in the
normal dashpot of a granular contact."""
from __future__ import annotations

import numba as nb

from ..keys import Key
from ..pipeline import Pass
from .component import Component
from .contact_friction import lone_share, normal_damping, relative_velocity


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
    With ``keep`` (the non-affine viscosity, D29, wrote ``accd`` this step) a_d is added to
    each owned row; else each owned row is overwritten, zero where no grain is damped.
    Returns the number of grains damped.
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
                ux, uy = relative_velocity(i, v, offsets, nbr, fw)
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
        #: whether it adds to a damping an earlier pass wrote (set by :meth:`passes`)
        self.keep = False
        #: grains damped on this rank in the last step
        self.damped = 0

    @classmethod
    def accepts(cls, cfg) -> bool:
        return cfg.scene.contact_damping > 0.0

    def params(self, cfg) -> float:
        # the rate zeta_c Cs / d at which a contact is loaded (D30, as D21)
        return cfg.scene.contact_damping * cfg.sph.cs / cfg.sph.d

    def apply(self, st) -> None:
        """Write the damping of the owned grains with few neighbours to ``st.accd``."""
        p, nl = st.parts, st.nlist
        gx, gy = self.cfg.gravity
        self.damped = damp_contacts(p.n_owned, p.kind, p.nnb, p.v, gx, gy, self.prm, st.dt,
                                    p.acc, self.most, nl.offsets, nl.nbr, nl.fw, st.accd,
                                    self.keep)

    def passes(self, written=()) -> list[Pass]:
        """One pass; it adds to the damping ``accd`` where an earlier pass wrote it (the
        non-affine viscosity, D29), else it writes every owned row."""
        self.keep = "accd" in written
        return [Pass("contact damping", "correction",
                     ("kind", "nnb", "v", "v_rest", "push", "fw", "dt")
                     + (("accd",) if self.keep else ()), ("accd",), self.apply,
                     "a_d = -min(zeta_c Cs/d, 1/dt) (u.n) n of grains with few neighbours "
                     "(D30)")]

    def wall_reaction(self, st, push, push_c, wall, out, c) -> None:
        """Add to ``out[c:c+2]`` the reaction of this step's damping of lone grains on one
        wall (:func:`psph.physics.contact_friction.lone_share`)."""
        p = st.parts
        gx, gy = self.cfg.gravity
        lone_share(p.n_owned, p.kind, p.nnb, p.m, p.v, push, push_c, gx, gy,
                   0.0, 0.0, min(self.prm, 1.0 / st.dt), out, c)
