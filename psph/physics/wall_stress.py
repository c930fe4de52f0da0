"""Stress of the boundary particles (D11): their own pressure (5) and either the Shepard
average of the granular neighbours' deviators, so that a wall resists shear as the material
does (``scene.wall_stress = "mirror"``, the default), or no deviator (``"pressure"``); or the
grains' whole stress passed on (``"extrapolated"``, D34, after Adami, Hu & Adams 2012): the
Shepard average of the grains' pressure with the hydrostatic difference to the wall particle,
and the Shepard average of their deviators scaled to that pressure, so that a wall carries
what the grains next to it carry, their friction included, and holds no pressure of its own
history."""
from __future__ import annotations

import numba as nb

from ..keys import Key
from ..operators import boundary_shepard, zero_boundary
from ..pipeline import Pass
from . import yield_surface
from .component import Component

KEYS = {
    "scene.wall_stress": Key("mirror", str, "-",
                             "stress of boundary particles: own pressure plus the granular "
                             "neighbours' deviator ('mirror'), pressure only, or the grains' "
                             "pressure and deviator passed on, the pressure extrapolated "
                             "hydrostatically ('extrapolated', D34; the full-stress scheme's)",
                             None,
                             ("mirror", "pressure", "extrapolated")),
}


@nb.njit(cache=True)
def extrapolated_stress(n, kind, x, p, s, rho, vol, m, offsets, nbr, w, prm):
    """sigma_w on every boundary particle w held (D34):
    P_w = max(0, sum_f W_wf (P_f + rho_f g . (x_w - x_f)) / sum_f W_wf) over its granular
    neighbours f (Adami et al. 2012, (27), a wall at rest), P_bar and s_bar the Shepard means
    of their P and s, and s_w = ((P_w + P_c) / (P_bar + P_c)) s_bar (0 where
    P_bar + P_c <= 0): the wall carries the grains' mobilised friction s/(P + P_c) at its own,
    extrapolated pressure, P_c = k_c / (n alpha_phi) the yield surface's cohesive shift (0 for
    a cohesionless material).  Then rho_w = rho0 (1 + P_w/B) and S_w = m_w / rho_w; P_w = 0,
    s_w = 0, rho_w = rho0 with no grain inside h.  ``prm`` = (g_x, g_y, rho0, B, P_c).  Only
    boundary rows are written and only granular rows read, so every rank gives a wall
    particle the same values."""
    gx, gy, rho0, b, pc = prm
    for i in range(n):
        if kind[i] == 0:
            continue
        wsum = 0.0
        acc = 0.0
        pbar = 0.0
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = nbr[k]
            if kind[j] == 0 and w[k] != 0.0:
                wk = w[k]
                wsum += wk
                pbar += wk * p[j]
                s0 += wk * s[j, 0]
                s1 += wk * s[j, 1]
                s2 += wk * s[j, 2]
                acc += wk * (p[j] + rho[j] * (gx * (x[i, 0] - x[j, 0])
                                              + gy * (x[i, 1] - x[j, 1])))
        pw = max(acc / wsum, 0.0) if wsum > 0.0 else 0.0
        # ((P_w + P_c) / (P_bar + P_c)) s_bar = (P_w + P_c) sum W s / (sum W P + P_c sum W)
        den = pbar + pc * wsum
        f = (pw + pc) / den if den > 0.0 else 0.0
        s[i, 0] = f * s0
        s[i, 1] = f * s1
        s[i, 2] = f * s2
        p[i] = pw
        rho[i] = rho0 * (1.0 + pw / b)
        vol[i] = m[i] / rho[i]


def cohesive_shift(cfg) -> float:
    """P_c = k_c / (n alpha_phi), Pa: the pressure by which cohesion shifts the Drucker-Prager
    yield surface sqrt(J2) = n alpha_phi (P + P_c) of ``material.phi_deg`` and
    ``material.cohesion`` (0 without cohesion, or for mu(I), which has none)."""
    mat = cfg.material
    if mat.model == "mu_i" or mat.cohesion <= 0.0:
        return 0.0
    alpha, kc = yield_surface.dp_constants(mat.phi_deg, mat.cohesion)
    return kc / (yield_surface.n_invariant(cfg) * alpha)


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


class Extrapolated(Component):
    """``scene.wall_stress = "extrapolated"`` (D34): the grains' pressure extrapolated
    hydrostatically, and their deviator at the same ratio to it (shifted by cohesion's P_c),
    on every boundary particle."""

    name = "extrapolated wall stress"
    KEYS = KEYS
    uses = tuple(KEYS)
    needs_boundary_w = True

    def params(self, cfg) -> tuple:
        return (*cfg.gravity, cfg.rho0, cfg.rho0 * cfg.sph.cs ** 2, cohesive_shift(cfg))

    def apply(self, st) -> None:
        """Set the boundary particles' deviator, pressure, density and volume."""
        p, nl = st.parts, st.nlist
        extrapolated_stress(p.n, p.kind, p.x, p.p, p.s, p.rho, p.vol, p.m, nl.offsets,
                            nl.nbr, nl.w, self.prm)

    def passes(self, *args) -> list[Pass]:
        return [Pass("wall stress", "pair", ("kind", "x", "s", "p", "rho", "m", "w"),
                     ("s_wall", "p", "rho", "vol"), self.apply,
                     "the boundary rows' P (Adami et al. 2012), "
                     "s = ((P + P_c)/(P_bar + P_c)) s_bar, rho and S from the grains' (D34)",
                     "stress")]
