"""SPH sums of one time step, as numba kernels over Verlet lists (docs/model.md, "Discrete").

These are the discretisation's own passes; the stress models and boundary treatments of
:mod:`psph.physics` add theirs between them.  In step order, over all particles held (owned
and ghost):

1. :func:`pair_pass` - for every list entry k = (i, j): fw[k] = W'(r_ij)/r_ij of the
   gradient kernel and, where needed, w[k] = W_f(r_ij) (0 beyond h), computed once per step,
   with the density: summation ((15) resolved) or the continuity equation (1);
2. :func:`correction` - the inverse moment matrix M_i^-1 of the gradient kernel;
3. the velocity gradient (12) of every granular particle: fused into :func:`pair_pass`
   (with M_i^-1), or :func:`gradient_pass`; then the stress model's
   local update from it, and the wall stress;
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
import numpy as np

from .kernels import GradientKernel, dw, fw_f_q2, fw_wendland, w_f, w_f_q2, w_wendland


class Momentum(NamedTuple):
    """Constants of :func:`acceleration`: support h, whether the corrected gradient is used,
    Monaghan's a_mu, Cs and e_r, gravity's components in the scene's frame (x along
    the floor: non-zero on a slope), 4 nu of the non-affine viscosity (D29; 0: off), and
    whether Monaghan's viscosity acts between a grain and a boundary particle too (D35)."""

    h: float
    corr: bool
    alpha_visc: float
    cs: float
    eps_visc: float
    grav: float
    grav_x: float = 0.0
    nonaffine: float = 0.0
    wall_visc: bool = True


class PairFlags(NamedTuple):
    """What :func:`pair_pass` computes: the continuity equation (else summation density),
    W_f on boundary rows (``mirror``: a wall stress or velocity reads it), the velocity
    gradient fused into the sweep, and with it M_i^-1 (``corr``)."""

    continuity: bool
    mirror: bool
    fuse: bool
    corr: bool


@nb.njit(cache=True, inline="always")
def kernel_pair(r2, kc, want_w):
    """(W'(r)/r, W_f(r)) of an entry at r^2 = ``r2`` inside h, from the kernel's constants
    ``kc`` = (h, cf, cg, gradient form, poly, h^2, 1/h^2, cg/h^2); W_f only with ``want_w``
    (else 0).  With the derivative of (13) as gradient kernel (D4, ``poly``), W'/r and W are
    polynomials in q^2 = r^2/h^2: no square root and no division per entry."""
    h, cf, cg, gk, poly, h2, inv_h2, cg_h2 = kc
    if poly:
        q2 = r2 * inv_h2
        f = fw_f_q2(q2, cg_h2)
        wk = w_f_q2(q2, cf) if want_w else 0.0
    elif gk == GradientKernel.WENDLAND:
        r = math.sqrt(r2)
        f = fw_wendland(r, h, cg)
        wk = w_wendland(r, h, cf) if want_w else 0.0
    else:
        r = math.sqrt(r2)
        f = dw(r, h, cg, gk) / r
        wk = w_f(r, h, cf) if want_w else 0.0
    return f, wk


@nb.njit(cache=True, inline="always")
def pair_row(i, a, nl, kc, w0, flags):
    """One row of :func:`pair_pass`: writes fw (and, where wanted, w) of the entries of row
    ``i``; returns its density sum (rate or value), its granular neighbours inside h, the
    sums of M_i (xx, yy, xy) and those of (12) before M_i^-1 (xx, xy, yx, yy)."""
    x, v, m, kind, vol = a.x, a.v, a.m, a.kind, a.vol
    offsets, nbr, w, fw = nl.offsets, nl.nbr, nl.w, nl.fw
    continuity = flags.continuity
    h2 = kc[5]
    acc = 0.0 if continuity else m[i] * w0
    cnt = 0
    want_w = (not continuity) or (flags.mirror and kind[i] != 0)
    sums = flags.fuse and kind[i] == 0
    moment = flags.fuse and flags.corr
    mxx, myy, mxy = 0.0, 0.0, 0.0
    rxx, rxy, ryx, ryy = 0.0, 0.0, 0.0, 0.0
    vix, viy = v[i, 0], v[i, 1]
    for k in range(offsets[i], offsets[i + 1]):
        j = nbr[k]
        dx = x[i, 0] - x[j, 0]
        dy = x[i, 1] - x[j, 1]
        r2 = dx * dx + dy * dy
        if not (r2 < h2 and r2 > 0.0):
            fw[k] = 0.0
            if want_w:
                w[k] = 0.0
            continue
        f, wk = kernel_pair(r2, kc, want_w)
        fw[k] = f
        if want_w:
            w[k] = wk
        if continuity:
            acc += m[j] * f * ((vix - v[j, 0]) * dx + (viy - v[j, 1]) * dy)
        else:
            acc += m[j] * wk
        if moment:
            fm = -vol[j] * f
            mxx += fm * dx * dx
            myy += fm * dy * dy
            mxy += fm * dx * dy
        if sums:
            txx, txy, tyx, tyy = gradient_term(vol[j] * f, dx, dy, v[j, 0] - vix, v[j, 1] - viy)
            rxx += txx
            rxy += txy
            ryx += tyx
            ryy += tyy
        if kind[j] == 0:
            cnt += 1
    return acc, cnt, (mxx, myy, mxy), (rxx, rxy, ryx, ryy)


@nb.njit(cache=True)
def pair_pass(n, rows, a, nl, kp, flags):
    """Kernel values of the list entries of ``n`` rows, then their density, in one sweep;
    with ``fuse``, the velocity gradient's sums too.

    ``a`` is the particles' record (:class:`psph.particles.Arrays`: reads x, v, m, kind, vol;
    writes rho or drho, nnb, and with ``fuse`` grad and minv), ``nl`` the lists'
    (:class:`psph.neighbours.Lists`: writes w, fw), ``flags`` a :class:`PairFlags`.  The
    rows are 0, ..., n - 1 in memory order where ``rows`` is empty, else ``rows[:n]``
    (indices into the particles held).
    Each row reads the others' state and writes only its own, so any split of the rows into
    several calls gives the same bits (:class:`psph.neighbours.NeighbourList` ``rows``).

    ``kp`` is the kernel's record (:class:`psph.physics.kernel.Params`).  Summation's self
    term is (13)'s W_f(0), so Wendland's kernel runs with continuity only: a W(0) that
    depends on the kernel's form here slows the sweep 1.4 times (measured).  For each entry
    k = (i, j) inside h: fw[k] = W'(r)/r of the gradient kernel and, where a later sum needs
    it (summation density, or a boundary row when ``mirror``), w[k] = W_f(r) (the other
    rows' w is not written); both are 0 beyond h.  Then either the continuity equation (1)
    d rho_i/dt = sum_j m_j (u_i - u_j) . grad W_ij into ``drho`` (same uncorrected gradient
    kernel as the momentum equation, so pressure work matches the change of elastic energy),
    or summation density rho_i = sum_j m_j W_f(r_ij), self term first ((12)/(15) resolved)
    into ``rho``.  ``nnb[i]`` counts the granular neighbours closer than h.  ``drho`` (with
    summation) and ``rho`` (with continuity) are not touched.

    With ``fuse`` (continuity only: S_j = ``vol`` must be known before the sweep), each
    granular row also gets the sums of (12) before M_i^-1, sum_j S_j u_ji (x) grad W_ij, in
    ``grad`` (the terms and their order of :func:`velocity_gradient`, so the result is the
    same to the bit); with ``corr`` too, every row's M_i^-1 of :func:`correction` (the same
    sums) into ``minv``, and the granular rows' sums times it, L = R M_i^-1.
    """
    h = kp.h
    h2 = h * h
    inv_h2 = 1.0 / h2
    kc = (h, kp.cf, kp.cg, kp.gradient, kp.gradient == GradientKernel.INTERPOLATION, h2,
          inv_h2, kp.cg * inv_h2)
    w0 = w_f(0.0, h, kp.cf)
    ordered = len(rows) == 0
    grad, minv = a.grad, a.minv
    for r in range(n):
        i = r if ordered else rows[r]
        acc, cnt, mm, rr = pair_row(i, a, nl, kc, w0, flags)
        if flags.continuity:
            a.drho[i] = acc
        else:
            a.rho[i] = acc
        a.nnb[i] = cnt
        sums = flags.fuse and a.kind[i] == 0
        if flags.fuse and flags.corr:
            ma, mb, mc = inverse_moment(mm[0], mm[1], mm[2])
            minv[i, 0] = ma
            minv[i, 1] = mb
            minv[i, 2] = mc
            if sums:
                grad[i, 0], grad[i, 1], grad[i, 2], grad[i, 3] = corrected(
                    ma, mb, mc, rr[0], rr[1], rr[2], rr[3])
        elif sums:
            grad[i, 0] = rr[0]
            grad[i, 1] = rr[1]
            grad[i, 2] = rr[2]
            grad[i, 3] = rr[3]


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
        minv[i, 0], minv[i, 1], minv[i, 2] = inverse_moment(mxx, myy, mxy)


@nb.njit(cache=True, inline="always")
def inverse_moment(mxx, myy, mxy):
    """M^-1 of the symmetric M = (mxx, myy, mxy) as (xx, yy, xy); the scalar normalisation
    2/tr M where det M is below 1e-2 (tr M / 2)^2, the identity where tr M <= 0."""
    tr = mxx + myy
    det = mxx * myy - mxy * mxy
    if tr <= 0.0:
        return 1.0, 1.0, 0.0
    if det > 1e-2 * (0.5 * tr) ** 2:
        return myy / det, mxx / det, -mxy / det
    return 2.0 / tr, 2.0 / tr, 0.0


@nb.njit(cache=True, inline="always")
def gradient_term(fv, dx, dy, dux, duy):
    """One entry's terms of sum_j S_j u_ji (x) grad W_ij in (12): fv = S_j W'/r, x_ij and
    u_ji; (xx, xy, yx, yy).  The pair pass and :func:`velocity_gradient` share it, so their
    sums have the same bits."""
    gx = fv * dx
    gy = fv * dy
    return dux * gx, dux * gy, duy * gx, duy * gy


@nb.njit(cache=True, inline="always")
def corrected(a, b, c, rxx, rxy, ryx, ryy):
    """L = R M_i^-1, (12), for the sums R = (xx, xy, yx, yy) and the symmetric
    M_i^-1 = (a, b, c) as (xx, yy, xy); returns (Lxx, Lxy, Lyx, Lyy)."""
    return a * rxx + c * rxy, c * rxx + b * rxy, a * ryx + c * ryy, c * ryx + b * ryy


@nb.njit(cache=True)
def velocity_gradient(i, x, v, vol, minv, offsets, nbr, fw):
    """Velocity gradient L^{ab} = d u^a / d x^b at particle i, (12) with M_i^-1.

    ``vol`` holds S_j = m_j / rho_j.  Returns (Lxx, Lxy, Lyx, Lyy).
    """
    # sum_j S_j u_ji (x) grad W_ij first; M_i^-1 (symmetric) applied once to the sums
    rxx = 0.0
    rxy = 0.0
    ryx = 0.0
    ryy = 0.0
    vix = v[i, 0]
    viy = v[i, 1]
    for k in range(offsets[i], offsets[i + 1]):
        if fw[k] != 0.0:
            j = nbr[k]
            txx, txy, tyx, tyy = gradient_term(vol[j] * fw[k], x[i, 0] - x[j, 0],
                                               x[i, 1] - x[j, 1], v[j, 0] - vix,
                                               v[j, 1] - viy)
            rxx += txx
            rxy += txy
            ryx += tyx
            ryy += tyy
    return corrected(minv[i, 0], minv[i, 1], minv[i, 2], rxx, rxy, ryx, ryy)


@nb.njit(cache=True)
def gradient_pass(n, kind, x, v, vol, minv, offsets, nbr, fw, grad):
    """``grad[i]`` = (Lxx, Lxy, Lyx, Lyy) of :func:`velocity_gradient` for every granular
    particle held (the sweep of its own, where :func:`pair_pass` cannot fuse it)."""
    for i in range(n):
        if kind[i] != 0:
            continue
        lxx, lxy, lyx, lyy = velocity_gradient(i, x, v, vol, minv, offsets, nbr, fw)
        grad[i, 0] = lxx
        grad[i, 1] = lxy
        grad[i, 2] = lyx
        grad[i, 3] = lyy


@nb.njit(cache=True, inline="always")
def pair_force(f, dx, dy, dvx, dvy, t, mm, corr, rsum, eh2, acs_h):
    """The terms of a pair (i, j) in (18), from scalars only (a call per entry that passed
    arrays would cost two reference counts each): f = W'(r_ij)/r_ij, x_ij, u_ij,
    T = sigma_i + sigma_j as (xx, yy, xy), M_i^-1 + M_j^-1 (with ``corr``) as (xx, yy, xy)
    and rho_i + rho_j.  Returns the
    stress part F = T . G_ij, the viscous factor q = Pi_ij / m_j (0 unless approaching) and
    G_ij; i gets S_j F / rho_i + m_j q G_ij.  Every input is symmetric in (i, j) or changes
    sign with it, so (j, i) gives the same bits with the sign of G."""
    txx, tyy, txy = t
    mxx, myy, mxy = mm
    gx = f * dx
    gy = f * dy
    if corr:
        cgx = 0.5 * mxx * gx + 0.5 * mxy * gy
        cgy = 0.5 * mxy * gx + 0.5 * myy * gy
    else:
        cgx = gx
        cgy = gy
    fx = txx * cgx + txy * cgy
    fy = txy * cgx + tyy * cgy
    vdotr = dvx * dx + dvy * dy
    q = 0.0
    if vdotr < 0.0:
        # Pi_ij / m_j = -a_mu Cs h u_ij.x_ij / ((r^2 + e_r h^2) rho_bar_ij), one division
        q = acs_h * vdotr / ((dx * dx + dy * dy + eh2) * (0.5 * rsum))
    return fx, fy, q, cgx, cgy


@nb.njit(cache=True, inline="always")
def nonaffine_term(f, dx, dy, dvx, dvy, lxx, lxy, lyx, lyy, nu4, rsum):
    """The non-affine viscosity of a granular pair (D29), per unit m_j: 4 nu (W'/r) du / rsum
    with du = u_ij - (L_i + L_j) x_ij / 2, from f = W'(r)/r, x_ij, u_ij, L_i + L_j and
    rho_i + rho_j.  du is zero for any uniform velocity gradient, rotation included, and
    changes sign with (i, j), so the pair's terms cancel; zero where it would not
    dissipate."""
    ux = dvx - 0.5 * (lxx * dx + lxy * dy)
    uy = dvy - 0.5 * (lyx * dx + lyy * dy)
    # the pair's power is 4 nu m_i m_j (W'/r) du.u_ij / rsum: only where du.u_ij > 0 does it
    # dissipate (where M^-1 is ill-conditioned, at a lone pair, (L_i + L_j) x_ij / 2 can
    # exceed u_ij and du turn against it), so the term is dropped elsewhere
    if ux * dvx + uy * dvy <= 0.0:
        return 0.0, 0.0
    c = nu4 * f / rsum
    return c * ux, c * uy


def acceleration(n_owned, a, nl, mp, acc, accd=None):
    """Momentum (18) as resolved: du_i/dt = sum_j S_j (sigma_i + sigma_j)/rho_i . G_ij
    - sum_j m_j Pi_ij G_ij + g, with G_ij = grad W_ij, or (M_i^-1 + M_j^-1)/2 grad W_ij
    with ``corr`` (both antisymmetric in i, j, so pair forces cancel).

    Pi_ij = -a_mu Cs mu_ij / rho_bar_ij, mu_ij = h u_ij.x_ij / (r^2 + e_r h^2), only on
    approach (u_ij.x_ij < 0), and, without ``mp.wall_visc`` (D35), only between two
    granular particles.  With ``mp.nonaffine`` (D29), the granular pairs' damping
    sum_j 4 nu m_j (W'/r)_ij du_ij / (rho_i + rho_j), du_ij = u_ij - (L_i + L_j) x_ij / 2
    from the velocity gradients ``grad`` (required then), goes to ``accd`` (n_owned, 2).
    Written for owned granular particles; others get zero.
    ``a`` is the particles' record (:class:`psph.particles.Arrays`), ``nl`` the lists'
    (:class:`psph.neighbours.Lists`; its ``fw`` chooses the entries), ``mp`` the
    :class:`Momentum` record.  Over the full rows of the owned particles:
    the wall-force diagnostics (which select a wall's entries of the granular rows) and the
    tests; the step visits each pair once (:func:`momentum`), to the same bits.
    """
    if a.grad.shape[0] == 0:
        if mp.nonaffine != 0.0:
            raise ValueError("acceleration: the non-affine viscosity needs grad")
        a = a._replace(grad=np.zeros((len(a.x), 4)))
    if accd is None:
        accd = np.zeros((n_owned, 2))
    rows = np.arange(n_owned, dtype=np.int64)
    momentum(n_owned, n_owned, a, nl._replace(order=rows, start=nl.offsets), mp,
             np.zeros((n_owned, 4)), acc, accd, False)


@nb.njit(cache=True)
def momentum(n, n_owned, a, nl, mp, sums, acc, accd, once=True):
    """:func:`acceleration` with each pair visited once, from the records ``a`` and ``nl``,
    into ``acc`` (D29's viscosity into ``accd``).  Rows in ``nl.order`` (ascending id), each
    from ``nl.start[i]`` (its first higher id) on; a pair's terms (:func:`pair_force`) are
    passed to j, with the opposite sign and i's S and m, through ``sums`` (n, 4; ``accd``
    for D29), so each particle gets its terms in ascending neighbour id: its full row's bits
    on any decomposition.  With ``once`` False: whole rows, nothing passed on."""
    x, v, m, rho, vol, p, s, kind, minv, grad = (a.x, a.v, a.m, a.rho, a.vol, a.p, a.s, a.kind,
                                                 a.minv, a.grad)
    nbr, fw = nl.nbr, nl.fw
    eh2, acs_h, nu4 = mp.eps_visc * mp.h * mp.h, mp.alpha_visc * mp.cs * mp.h, mp.nonaffine
    clear_sums(n, sums, accd, nu4 != 0.0)
    for r in range(len(nl.order)):
        i = nl.order[r]
        if kind[i] != 0 and not once:
            acc[i, 0], acc[i, 1] = 0.0, 0.0
            continue
        xi, yi, vxi, vyi, rhoi = x[i, 0], x[i, 1], v[i, 0], v[i, 1], rho[i]
        sixx, siyy, sixy = s[i, 0] - p[i], s[i, 1] - p[i], s[i, 2]
        mixx, miyy, mixy = minv[i, 0], minv[i, 1], minv[i, 2]
        ax, ay, vx, vy = sums[i, 0], sums[i, 1], sums[i, 2], sums[i, 3]
        dampx, dampy = (accd[i, 0], accd[i, 1]) if nu4 != 0.0 else (0.0, 0.0)
        for k in range(nl.start[i], nl.offsets[i + 1]):
            f = fw[k]
            j = nbr[k]
            if f == 0.0 or (kind[i] != 0 and kind[j] != 0):
                continue
            fx, fy, q, cgx, cgy = pair_force(
                f, xi - x[j, 0], yi - x[j, 1], vxi - v[j, 0], vyi - v[j, 1],
                (sixx + (s[j, 0] - p[j]), siyy + (s[j, 1] - p[j]), sixy + s[j, 2]),
                (mixx + minv[j, 0], miyy + minv[j, 1], mixy + minv[j, 2]), mp.corr,
                rhoi + rho[j], eh2, acs_h if mp.wall_visc or kind[i] + kind[j] == 0 else 0.0)
            ax += vol[j] * fx
            ay += vol[j] * fy
            if q != 0.0:
                vx += (m[j] * q) * cgx
                vy += (m[j] * q) * cgy
            na = nu4 != 0.0 and kind[i] == 0 and kind[j] == 0
            if na:
                ux, uy = nonaffine_term(f, xi - x[j, 0], yi - x[j, 1], vxi - v[j, 0],
                                        vyi - v[j, 1], grad[i, 0] + grad[j, 0],
                                        grad[i, 1] + grad[j, 1], grad[i, 2] + grad[j, 2],
                                        grad[i, 3] + grad[j, 3], nu4, rhoi + rho[j])
                dampx += m[j] * ux
                dampy += m[j] * uy
            if once:
                sums[j, 0] -= vol[i] * fx
                sums[j, 1] -= vol[i] * fy
                if q != 0.0:
                    sums[j, 2] -= (m[i] * q) * cgx
                    sums[j, 3] -= (m[i] * q) * cgy
                if na:
                    accd[j, 0] -= m[i] * ux
                    accd[j, 1] -= m[i] * uy
        if i < n_owned:
            granular = kind[i] == 0
            acc[i, 0] = ax / rhoi + vx + mp.grav_x if granular else 0.0
            acc[i, 1] = ay / rhoi + vy + mp.grav if granular else 0.0
            if nu4 != 0.0:
                accd[i, 0], accd[i, 1] = dampx, dampy


@nb.njit(cache=True)
def clear_sums(n, sums, accd, damping):
    """Zero the partial sums of :func:`momentum` (and the damping's, with ``damping``)."""
    for i in range(n):
        for c in range(4):
            sums[i, c] = 0.0
        if damping:
            accd[i, 0] = 0.0
            accd[i, 1] = 0.0


class Dissipation(NamedTuple):
    """Constants of the stress dissipation (D33): 1/c, the deviator's fraction zeta (0: the
    pressure alone), gravity (g_x, g_y) and rho0 of its hydrostatic part, and whether the
    deviator's part sums across the walls (``sph.deviator_dissipation_walls``)."""

    inv_c: float
    zeta: float
    gx: float
    gy: float
    rho0: float
    walls: bool


#: (|sum_j S_j grad W_ij| h)^2 at or below which a row's support is whole, for D33's deviator
#: part: 0.05 of a row away from walls (the interior of a lattice: 0; a free surface's rows:
#: about 1), 0.25 of a row beside a wall with the walls in the sum (the floor's and the side
#: walls' rows of a column at rest: 0.05-0.26, those cut by a free surface too: above 0.3;
#: docs/model.md D33).
WHOLE2 = 0.05 ** 2
WHOLE2_WALLED = 0.25 ** 2


@nb.njit(cache=True, inline="always")
def stress_difference(i, j, p, s, prm, wr, dx, dy):
    """D33's terms of the pair (i, j), ``wr`` = S_j (-W'(r_ij)), (dx, dy) = x_i - x_j:
    wr (P_j - P_i - rho0 g . (x_j - x_i)), the Riemann solver's u* less the mean with the
    hydrostatic difference taken out, and wr (s_j - s_i) where the deviator is dissipated
    too (else zeros)."""
    dlt = p[j] - p[i] + prm.rho0 * (prm.gx * dx + prm.gy * dy)
    if prm.zeta > 0.0:
        return (wr * dlt, wr * (s[j, 0] - s[i, 0]), wr * (s[j, 1] - s[i, 1]),
                wr * (s[j, 2] - s[i, 2]))
    return wr * dlt, 0.0, 0.0, 0.0


@nb.njit(cache=True)
def stress_dissipation(n, a, nl, prm, h):
    """The stress dissipation's rates (D33) of every granular row held, from the entries'
    W'/r (``nl.fw``, this step's) and the pressures, deviators and volumes of ``a``:
    drhod_i = (1/c) sum_j S_j (P_j - P_i - rho0 g . (x_j - x_i)) (-W'(r_ij)) over granular j,
    and, with zeta > 0, dsd_i = zeta c sum_j S_j (s_j - s_i) (-W'(r_ij)) on rows whose support
    is whole (no boundary neighbour, |sum_j S_j grad W_ij| h <= 0.05: next to a wall or a free
    surface the one-sided sum would relax the deviator that holds the material at rest).
    With ``prm.walls`` the boundary neighbours' deviators (the walls' stress, D34, of the step
    before) enter the deviator's sum and S_j grad W_ij, and a row beside a wall is whole where
    |sum_j S_j grad W_ij| h <= 0.25 over grains and walls; the pressure's sum stays granular.
    A boundary row's drhod is 0.  Each row writes only its own rates."""
    x, kind, vol, p, s = a.x, a.kind, a.vol, a.p, a.s
    offsets, nbr, fw = nl.offsets, nl.nbr, nl.fw
    h2 = h * h
    for i in range(n):
        if kind[i] != 0:
            a.drhod[i] = 0.0
            continue
        dis, ds0, ds1, ds2, gsx, gsy = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        walled = False
        for k in range(offsets[i], offsets[i + 1]):
            f = fw[k]
            if f == 0.0:
                continue
            j = nbr[k]
            if kind[j] != 0:
                walled = True
                if prm.walls and prm.zeta > 0.0:
                    dx = x[i, 0] - x[j, 0]
                    dy = x[i, 1] - x[j, 1]
                    q = vol[j] * f
                    _, e0, e1, e2 = stress_difference(i, j, p, s, prm,
                                                      -q * math.sqrt(dx * dx + dy * dy), dx, dy)
                    ds0, ds1, ds2 = ds0 + e0, ds1 + e1, ds2 + e2
                    gsx, gsy = gsx + q * dx, gsy + q * dy
                continue
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            q = vol[j] * f
            dr, e0, e1, e2 = stress_difference(i, j, p, s, prm, -q * math.sqrt(dx * dx + dy * dy),
                                               dx, dy)
            dis, ds0, ds1, ds2 = dis + dr, ds0 + e0, ds1 + e1, ds2 + e2
            gsx, gsy = gsx + q * dx, gsy + q * dy
        a.drhod[i] = prm.inv_c * dis
        if prm.zeta > 0.0:
            g2 = (gsx * gsx + gsy * gsy) * h2
            if walled:
                whole = prm.walls and g2 <= WHOLE2_WALLED
            else:
                whole = g2 <= WHOLE2
            c = prm.zeta / prm.inv_c if whole else 0.0
            a.dsd[i, 0] = c * ds0
            a.dsd[i, 1] = c * ds1
            a.dsd[i, 2] = c * ds2


@nb.njit(cache=True)
def add_deviator_rate(n, kind, s, rate, dt):
    """s_i += dt rate_i for every granular particle held (a forward-Euler step: the stress
    dissipation's, D33)."""
    for i in range(n):
        if kind[i] == 0:
            s[i, 0] += dt * rate[i, 0]
            s[i, 1] += dt * rate[i, 1]
            s[i, 2] += dt * rate[i, 2]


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
