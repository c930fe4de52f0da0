"""SPH sums of one time step, as numba kernels over Verlet lists (docs/model.md, "Discrete").

These are the discretisation's own passes; the stress models and boundary treatments of
:mod:`psph.physics` add theirs between them.  In step order, over all particles held (owned
and ghost):

1. :func:`pair_pass` - for every list entry k = (i, j): fw[k] = W'(r_ij)/r_ij of the
   gradient kernel and, where needed, w[k] = W_f(r_ij) (0 beyond h), computed once per step,
   with the density: summation ((15) resolved) or the continuity equation (1);
2. :func:`correction` - the inverse moment matrix M_i^-1 of the gradient kernel;
3. (the stress model's pass, which calls :func:`velocity_gradient`; the wall stress);
4. :func:`acceleration` - momentum (18) as resolved, Monaghan viscosity, gravity, for the
   owned granular particles only.

With grad W_ij = fw[k] x_ij (x_ij = x_i - x_j), the gradient points from i towards j.
Each row of the neighbour list is sorted by particle id, so each sum is taken in the same
order on any decomposition.  ``kind`` is 0 for granular, 1 for boundary particles.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb

from .kernels import dw, w_f


class Momentum(NamedTuple):
    """Constants of :func:`acceleration`: support h, whether the corrected gradient is used,
    Monaghan's a_mu, Cs and e_r, and gravity's components in the scene's frame (x along
    the floor: non-zero on a slope)."""

    h: float
    corr: bool
    alpha_visc: float
    cs: float
    eps_visc: float
    grav: float
    grav_x: float = 0.0


@nb.njit(cache=True)
def pair_pass(n, x, v, m, kind, offsets, nbr, kp, continuity, mirror, w, fw, rho, drho, nnb):
    """Kernel values of every list entry, then the density, in one sweep.

    ``kp`` is the kernel's record (:class:`psph.physics.kernel.Params`).  For each entry
    k = (i, j) inside h: fw[k] = W'(r)/r of the gradient kernel and, where a later sum needs
    it (summation density, or a boundary row with a granular j when ``mirror``),
    w[k] = W_f(r); both are 0 beyond h.  Then either the continuity equation (1)
    d rho_i/dt = sum_j m_j (u_i - u_j) . grad W_ij into ``drho`` (same uncorrected gradient
    kernel as the momentum equation, so pressure work matches the change of elastic energy),
    or summation density rho_i = sum_j m_j W_f(r_ij), self term first ((12)/(15) resolved)
    into ``rho``.  ``nnb[i]`` counts the granular neighbours closer than h.  ``drho`` (with
    summation) and ``rho`` (with continuity) are not touched.
    """
    h = kp.h
    cf = kp.cf
    cg = kp.cg
    gk = kp.gradient
    w0 = w_f(0.0, h, cf)
    for i in range(n):
        acc = 0.0 if continuity else m[i] * w0
        cnt = 0
        want_w = (not continuity) or (mirror and kind[i] != 0)
        for k in range(offsets[i], offsets[i + 1]):
            j = nbr[k]
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            r2 = dx * dx + dy * dy
            if r2 < h * h and r2 > 0.0:
                r = math.sqrt(r2)
                f = dw(r, h, cg, gk) / r
                fw[k] = f
                wk = w_f(r, h, cf) if want_w else 0.0
                w[k] = wk
                if continuity:
                    acc += m[j] * f * ((v[i, 0] - v[j, 0]) * dx + (v[i, 1] - v[j, 1]) * dy)
                else:
                    acc += m[j] * wk
                if kind[j] == 0:
                    cnt += 1
            else:
                fw[k] = 0.0
                w[k] = 0.0
        if continuity:
            drho[i] = acc
        else:
            rho[i] = acc
        nnb[i] = cnt


@nb.njit(cache=True)
def correction(n, x, m, rho, offsets, nbr, fw, enabled, minv):
    """Inverse of M_i = sum_j S_j grad W_ij (x) (x_j - x_i), stored as (xx, yy, xy).

    With the correction, sum_j (A_j - A_i) S_j M_i^-1 grad W_ij is exact for linear A.
    A particle whose neighbours do not span the plane (det M below 1e-2 (tr M / 2)^2) gets
    the scalar normalisation 2/tr M instead; one with no neighbour gets the identity.
    ``enabled = False`` stores the identity everywhere (uncorrected gradients).
    """
    for i in range(n):
        if not enabled:
            minv[i, 0] = 1.0
            minv[i, 1] = 1.0
            minv[i, 2] = 0.0
            continue
        mxx = 0.0
        myy = 0.0
        mxy = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            if fw[k] != 0.0:
                j = nbr[k]
                dx = x[i, 0] - x[j, 0]
                dy = x[i, 1] - x[j, 1]
                # grad W_ij (x) x_ji = -(W'/r) x_ij (x) x_ij, symmetric and >= 0
                f = -(m[j] / rho[j]) * fw[k]
                mxx += f * dx * dx
                myy += f * dy * dy
                mxy += f * dx * dy
        tr = mxx + myy
        det = mxx * myy - mxy * mxy
        if tr <= 0.0:
            minv[i, 0] = 1.0
            minv[i, 1] = 1.0
            minv[i, 2] = 0.0
        elif det > 1e-2 * (0.5 * tr) ** 2:
            minv[i, 0] = myy / det
            minv[i, 1] = mxx / det
            minv[i, 2] = -mxy / det
        else:
            minv[i, 0] = 2.0 / tr
            minv[i, 1] = 2.0 / tr
            minv[i, 2] = 0.0


@nb.njit(cache=True)
def velocity_gradient(i, x, v, vol, minv, offsets, nbr, fw):
    """Velocity gradient L^{ab} = d u^a / d x^b at particle i, (12) with M_i^-1.

    ``vol`` holds S_j = m_j / rho_j.  Returns (Lxx, Lxy, Lyx, Lyy).
    """
    lxx = 0.0
    lxy = 0.0
    lyx = 0.0
    lyy = 0.0
    for k in range(offsets[i], offsets[i + 1]):
        if fw[k] != 0.0:
            j = nbr[k]
            f = vol[j] * fw[k]
            gx = f * (x[i, 0] - x[j, 0])
            gy = f * (x[i, 1] - x[j, 1])
            cgx = minv[i, 0] * gx + minv[i, 2] * gy
            cgy = minv[i, 2] * gx + minv[i, 1] * gy
            dux = v[j, 0] - v[i, 0]
            duy = v[j, 1] - v[i, 1]
            lxx += dux * cgx
            lxy += dux * cgy
            lyx += duy * cgx
            lyy += duy * cgy
    return lxx, lxy, lyx, lyy


@nb.njit(cache=True)
def acceleration(n_owned, x, v, m, rho, vol, p, s, kind, minv, offsets, nbr, fw, mp, acc):
    """Momentum (18) as resolved: du_i/dt = sum_j S_j (sigma_i + sigma_j)/rho_i . G_ij
    - sum_j m_j Pi_ij G_ij + g, with G_ij = grad W_ij, or (M_i^-1 + M_j^-1)/2 grad W_ij
    with ``corr`` (both antisymmetric in i, j, so pair forces cancel).

    Pi_ij = -a_mu Cs mu_ij / rho_bar_ij, mu_ij = h u_ij.x_ij / (r^2 + e_r h^2), only on
    approach (u_ij.x_ij < 0).  Written for owned granular particles; others get zero.
    ``mp`` is the :class:`Momentum` record.
    """
    h = mp.h
    corr = mp.corr
    alpha_visc = mp.alpha_visc
    cs = mp.cs
    grav = mp.grav
    grav_x = mp.grav_x
    eh2 = mp.eps_visc * h * h
    for i in range(n_owned):
        if kind[i] != 0:
            acc[i, 0] = 0.0
            acc[i, 1] = 0.0
            continue
        sixx = s[i, 0] - p[i]
        siyy = s[i, 1] - p[i]
        sixy = s[i, 2]
        ax = 0.0
        ay = 0.0
        vx = 0.0
        vy = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            f = fw[k]
            if f == 0.0:
                continue
            j = nbr[k]
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            gx = f * dx
            gy = f * dy
            if corr:
                axx = 0.5 * (minv[i, 0] + minv[j, 0])
                ayy = 0.5 * (minv[i, 1] + minv[j, 1])
                axy = 0.5 * (minv[i, 2] + minv[j, 2])
                cgx = axx * gx + axy * gy
                cgy = axy * gx + ayy * gy
            else:
                cgx = gx
                cgy = gy
            txx = sixx + s[j, 0] - p[j]
            tyy = siyy + s[j, 1] - p[j]
            txy = sixy + s[j, 2]
            c = vol[j]
            ax += c * (txx * cgx + txy * cgy)
            ay += c * (txy * cgx + tyy * cgy)
            vdotr = (v[i, 0] - v[j, 0]) * dx + (v[i, 1] - v[j, 1]) * dy
            if vdotr < 0.0:
                mu = h * vdotr / (dx * dx + dy * dy + eh2)
                pi = -alpha_visc * cs * mu / (0.5 * (rho[i] + rho[j]))
                vx -= m[j] * pi * cgx
                vy -= m[j] * pi * cgy
        acc[i, 0] = ax / rho[i] + vx + grav_x
        acc[i, 1] = ay / rho[i] + vy + grav


@nb.njit(cache=True)
def boundary_shepard(n, kind, a, offsets, nbr, w, sign):
    """a_i = sign sum_j W_ij a_j / sum_j W_ij over the granular neighbours j of every boundary
    particle i held ((12) interpolation, Shepard-normalised), for the 2 or 3 columns of
    ``a``; 0 with none inside h.  Only boundary rows are written and only granular rows read:
    the wall's deviator (D11, sign 1) and a no-slip wall's velocity (D26, sign -1)."""
    nc = a.shape[1]
    for i in range(n):
        if kind[i] == 0:
            continue
        wsum = 0.0
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = nbr[k]
            if kind[j] == 0 and w[k] != 0.0:
                wk = w[k]
                wsum += wk
                a0 += wk * a[j, 0]
                a1 += wk * a[j, 1]
                if nc > 2:
                    a2 += wk * a[j, 2]
        if wsum > 0.0:
            a[i, 0] = sign * (a0 / wsum)
            a[i, 1] = sign * (a1 / wsum)
            if nc > 2:
                a[i, 2] = sign * (a2 / wsum)
        else:
            for c in range(nc):
                a[i, c] = 0.0


@nb.njit(cache=True)
def zero_boundary(n, kind, a):
    """a_i = 0 for every boundary particle held."""
    for i in range(n):
        if kind[i] != 0:
            for c in range(a.shape[1]):
                a[i, c] = 0.0
