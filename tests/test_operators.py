"""SPH sums: gradients of linear fields, momentum conservation, signs of the pair forces."""
import numpy as np
import pytest

from psph import operators as ops
from psph.kernels import dw_f, dw_g, kernel_constants
from psph.neighbours import NeighbourList, lists
from psph.particles import arrays
from psph.physics.kernel import Params as KernelParams
from psph.scene import lattice_kernel_sum

from conftest import lattice_cloud

D, RHO0 = 1.0, 1.0
#: no row list: the pair pass takes the rows 0, ..., n - 1
ALL = np.zeros(0, np.int64)


def pair_pass(n, rows, x, v, m, kind, nl, kp, continuity, mirror, w, fw, rho, drho, nnb, vol,
              fuse, corr, grad, minv):
    """:func:`psph.operators.pair_pass` on these arrays (its records made here)."""
    ops.pair_pass(n, rows, arrays(x=x, v=v, m=m, kind=kind, rho=rho, drho=drho, nnb=nnb,
                                  vol=vol, grad=grad, minv=minv),
                  lists(nl.offsets, nl.nbr, fw, w), kp, ops.PairFlags(continuity, mirror, fuse,
                                                                      corr))


def acceleration(n_owned, x, v, m, rho, vol, p, s, kind, minv, nl, fw, mp, acc, grad=None,
                 accd=None):
    """:func:`psph.operators.acceleration` on these arrays (its records made here)."""
    ops.acceleration(n_owned, arrays(x=x, v=v, m=m, rho=rho, vol=vol, p=p, s=s, kind=kind,
                                     minv=minv, grad=grad), lists(nl.offsets, nl.nbr, fw), mp,
                     acc, accd)


def setup(x, h_over_d=1.1, lattice="hex", variant="normalised", gk=1, v=None, kind=None):
    """Lists, masses and the per-entry kernel values (continuity form, so rho is untouched)."""
    h = h_over_d * D
    cf, cg = kernel_constants(h, variant)
    if gk == 1:
        cg = cf
    n = len(x)
    m = np.full(n, RHO0 / lattice_kernel_sum(h, D, cf, lattice))
    nl = NeighbourList(h * 1.2)
    nl.build(x, np.arange(n, dtype=np.int64))
    v = np.zeros((n, 2)) if v is None else v
    kind = np.zeros(n, np.int8) if kind is None else kind
    nl.drho, nl.nnb = np.zeros(n), np.zeros(n, np.int64)
    pair_pass(n, ALL, x, v, m, kind, nl, KernelParams(h, cf, cg, gk),
                  True, False, nl.w, nl.fw, np.zeros(n), nl.drho, nl.nnb, np.zeros(n), False, False,
                  np.zeros((n, 4)), np.zeros((n, 3)))
    return h, cf, cg, m, nl


def interior(x, margin):
    lo, hi = x.min(axis=0) + margin, x.max(axis=0) - margin
    return np.flatnonzero(np.all((x > lo) & (x < hi), axis=1))


def lattice_moment(h, cg, m, lattice, gk):
    """M_xx of sum_j S_j grad W_ij (x) x_ji on the infinite lattice (S_j = m/rho0)."""
    pts = lattice_cloud(11, 11, D, lattice)
    mid = pts[np.argmin(np.hypot(*(pts - pts.mean(0)).T))]
    dwf = dw_f if gk == 1 else dw_g
    tot = 0.0
    for p in pts:
        r = np.hypot(*(mid - p))
        if 0 < r < h:
            tot += m / RHO0 * (-dwf(r, h, cg) / r) * (mid - p)[0] ** 2
    return tot


@pytest.mark.parametrize("lattice", ["hex", "square"])
@pytest.mark.parametrize("gk, variant", [(1, "normalised"), (0, "normalised"), (0, "paper")])
def test_gradient_of_linear_field(lattice, gk, variant):
    x = lattice_cloud(13, 13, D, lattice)
    n = len(x)
    h, cf, cg, m, nl = setup(x, lattice=lattice, variant=variant, gk=gk)
    rho = np.full(n, RHO0)
    A = np.array([[0.3, -1.2], [0.7, 0.25]])
    v = x @ A.T + 5.0
    minv = np.zeros((n, 3))
    inner = interior(x, 1.5 * h)
    mm = lattice_moment(h, cg, m[0], lattice, gk)
    for enabled in (True, False):
        ops.correction(n, x, m, rho, nl.offsets, nl.nbr, nl.fw, enabled, minv)
        for i in inner:
            lxx, lxy, lyx, lyy = ops.velocity_gradient(i, x, v, m / rho, minv, nl.offsets,
                                                       nl.nbr, nl.fw)
            got = np.array([[lxx, lxy], [lyx, lyy]])
            if enabled:
                np.testing.assert_allclose(got, A, atol=1e-12)      # corrected: exact
            else:
                np.testing.assert_allclose(got, mm * A, atol=1e-12)  # scaled by the moment
    # the uncorrected scale factors quoted in docs/model.md
    expected = {("hex", 1, "normalised"): 1.293, ("square", 1, "normalised"): 0.902,
                ("hex", 0, "normalised"): 0.187, ("square", 0, "normalised"): 0.130,
                ("hex", 0, "paper"): 0.387, ("square", 0, "paper"): 0.270}
    assert mm == pytest.approx(expected[(lattice, gk, variant)], abs=1e-3)


def random_state(n, seed):
    rng = np.random.default_rng(seed)
    v = rng.normal(0, 0.1, (n, 2))
    rho = RHO0 * (1 + rng.uniform(-0.01, 0.02, n))
    s = rng.normal(0, 0.01, (n, 3))
    return v, rho, s


@pytest.mark.parametrize("corr", [False, True])
@pytest.mark.parametrize("gk", [0, 1])
def test_pair_forces_sum_to_zero(corr, gk):
    x = lattice_cloud(12, 12, D, "hex", jitter=0.15, seed=1)
    n = len(x)
    h, cf, cg, m, nl = setup(x, gk=gk)
    v, rho, s = random_state(n, 2)
    kind = np.zeros(n, np.int8)
    p = np.maximum(rho / RHO0 - 1.0, 0.0) * 400.0
    minv = np.zeros((n, 3))
    ops.correction(n, x, m, rho, nl.offsets, nl.nbr, nl.fw, corr, minv)
    acc = np.zeros((n, 2))
    acceleration(n, x, v, m, rho, m / rho, p, s, kind, minv, nl, nl.fw,
                     ops.Momentum(h, corr, 0.5, 20.0, 0.001, -9.81), acc)
    total = (m[:, None] * acc).sum(axis=0)
    scale = np.abs(m[:, None] * acc).sum()
    np.testing.assert_allclose(total, [0.0, -9.81 * m.sum()], atol=1e-13 * scale)


def two_particles(r, v_rel=0.0, rho=1.01):
    x = np.array([[0.0, 0.0], [r, 0.0]])
    v = np.array([[v_rel / 2, 0.0], [-v_rel / 2, 0.0]])
    h, cf, cg, m, nl = setup(x)
    rhoa = np.full(2, rho * RHO0)
    p = np.maximum(rhoa / RHO0 - 1.0, 0.0) * 400.0
    acc = np.zeros((2, 2))
    acceleration(2, x, v, m, rhoa, m / rhoa, p, np.zeros((2, 3)), np.zeros(2, np.int8),
                     np.zeros((2, 3)), nl, nl.fw,
                     ops.Momentum(h, False, 0.1, 20.0, 0.001, 0.0), acc)
    return acc


def test_two_particles_pressed_together_repel():
    acc = two_particles(0.8)
    assert acc[0, 0] < 0 < acc[1, 0]            # pushed apart along the line
    assert acc[0, 1] == 0 and acc[1, 1] == 0


def test_artificial_viscosity_only_on_approach():
    approach = two_particles(0.8, v_rel=+0.5, rho=0.99)    # P = 0: viscosity alone
    recede = two_particles(0.8, v_rel=-0.5, rho=0.99)
    assert approach[0, 0] < 0 < approach[1, 0]    # decelerates the approach
    assert np.all(recede == 0.0)


def _wall_pairs_acc(wall_visc, wall_speed=0.4):
    """Momentum of a granular lattice at P = 0 over a row of boundary particles moving up
    into it at ``wall_speed``, the grains' own velocity converging: (acc, kind, whether a
    grain has a boundary neighbour inside h)."""
    x = lattice_cloud(10, 8, D, "hex")
    kind = (x[:, 1] < 0.5 * D).astype(np.int8)
    n = len(x)
    v = np.where(kind[:, None] == 1, [0.0, wall_speed], -0.05 * (x - x.mean(axis=0)))
    h, cf, cg, m, nl = setup(x, v=v, kind=kind)
    rho = np.full(n, RHO0)
    acc = np.zeros((n, 2))
    acceleration(n, x, v, m, rho, m / rho, np.zeros(n), np.zeros((n, 3)), kind,
                 np.zeros((n, 3)), nl, nl.fw,
                 ops.Momentum(h, False, 0.1, 20.0, 0.001, 0.0, wall_visc=wall_visc), acc)
    walled = np.array([np.any((kind[nl.row(i)] == 1) & (nl.fw[nl.offsets[i]:nl.offsets[i + 1]]
                                                         != 0.0)) for i in range(n)])
    return acc, kind, walled


def test_without_wall_viscosity_a_boundary_particle_exerts_no_viscous_force():
    """D35: at P = 0 the momentum sum is Monaghan's viscosity alone.  With it between grains
    and wall, a boundary row moving up into the grains pushes its neighbours up, the faster
    the harder; with ``wall_visc`` off the wall's velocity changes no bit of any grain's
    acceleration, and the grains that see no boundary particle get the same bits as with it
    on (their pairs are all granular)."""
    on, kind, walled = _wall_pairs_acc(True)
    on_fast, _, _ = _wall_pairs_acc(True, wall_speed=1.0)
    off, _, _ = _wall_pairs_acc(False)
    off_fast, _, _ = _wall_pairs_acc(False, wall_speed=1.0)
    g = kind == 0
    assert walled[g].any() and (~walled[g]).any()
    assert np.all(on[g & walled, 1] > off[g & walled, 1])
    assert np.all(on_fast[g & walled, 1] > on[g & walled, 1])
    assert np.array_equal(off[g], off_fast[g])
    assert np.array_equal(on[g & ~walled], off[g & ~walled])
    assert np.abs(off[g]).max() > 1e-3


def test_density_summation_is_rho0_on_the_lattice():
    x = lattice_cloud(11, 11, D, "hex")
    n = len(x)
    h, cf, cg, m, nl = setup(x)
    rho = np.zeros(n)
    nnb = np.zeros(n, np.int64)
    pair_pass(n, ALL, x, np.zeros((n, 2)), m, np.zeros(n, np.int8), nl,
              KernelParams(h, cf, cg, 1), False, False, nl.w, nl.fw, rho, np.zeros(0),
              nnb, np.zeros(n), False, False, np.zeros((n, 4)), np.zeros((n, 3)))
    inner = interior(x, 1.5 * h)
    np.testing.assert_allclose(rho[inner], RHO0, rtol=1e-13)
    assert np.all(nnb[inner] == 6)


def test_continuity_rate_of_uniform_compression():
    # u = -k x compresses at rate 2k: d rho/dt = rho M_xx (2k) for the scaled gradient
    x = lattice_cloud(11, 11, D, "hex")
    n = len(x)
    k = 0.01
    v = -k * (x - x.mean(axis=0))
    h, cf, cg, m, nl = setup(x, v=v)
    drho = nl.drho
    mm = lattice_moment(h, cg, m[0], "hex", 1)
    inner = interior(x, 1.5 * h)
    np.testing.assert_allclose(drho[inner], RHO0 * mm * 2 * k, rtol=1e-12)


def _shuffled_state(seed, corr, fuse_corr=False):
    """A jittered cloud stored out of id order, with boundary particles and 'ghosts' (the
    last quarter of the rows, not owned), as a strip sees it; the pair pass sums the
    velocity gradient (and, with ``fuse_corr``, M^-1 and the corrected gradient)."""
    x = lattice_cloud(14, 12, D, "hex", jitter=0.2, seed=seed)
    n = len(x)
    rng = np.random.default_rng(seed)
    ids = rng.permutation(n).astype(np.int64) * 3 + 7
    kind = (rng.uniform(size=n) < 0.2).astype(np.int8)
    h = 1.1 * D
    cf, cg = kernel_constants(h, "normalised")
    m = np.full(n, RHO0 / lattice_kernel_sum(h, D, cf, "hex"))
    nl = NeighbourList(h * 1.3)
    nl.build(x, ids)
    v, rho, s = random_state(n, seed)
    p = np.maximum(rho / RHO0 - 1.0, 0.0) * 400.0
    drho, nnb, grad = np.zeros(n), np.zeros(n, np.int64), np.zeros((n, 4))
    minv = np.full((n, 3), np.nan)
    pair_pass(n, ALL, x, v, m, kind, nl, KernelParams(h, cf, cf, 1),
                  True, False, nl.w, nl.fw, rho, drho, nnb, m / rho, True, fuse_corr, grad, minv)
    if not fuse_corr:
        ops.correction(n, x, m, rho, nl.offsets, nl.nbr, nl.fw, corr, minv)
    return x, v, m, rho, p, s, kind, minv, nl, h, grad


@pytest.mark.parametrize("corr,nonaffine", [(False, 0.0), (True, 0.0), (True, 0.8)])
def test_each_pair_once_gives_the_full_rows_to_the_bit(corr, nonaffine):
    # the pair-once sweep adds each particle's terms in ascending neighbour id, as its full
    # row does, and computes a pair's terms so that both sides get the same bits: the two
    # momentum sums agree exactly, whatever the storage order (with D29's term too)
    x, v, m, rho, p, s, kind, minv, nl, h, grad = _shuffled_state(3, corr)
    n = len(x)
    n_owned = 3 * n // 4
    mp = ops.Momentum(h, corr, 0.5, 20.0, 0.001, -9.81, 0.3, nonaffine)
    full, once = np.zeros((n, 2)), np.full((n, 2), np.nan)
    dfull, donce = np.zeros((n_owned, 2)), np.full((n, 2), np.nan)
    acceleration(n_owned, x, v, m, rho, m / rho, p, s, kind, minv, nl,
                     nl.fw, mp, full, grad, dfull)
    ops.momentum(n, n_owned, arrays(x=x, v=v, m=m, rho=rho, vol=m / rho, p=p, s=s, kind=kind,
                                    minv=minv, grad=grad),
                 lists(nl.offsets, nl.nbr, nl.fw, order=nl.by_id, start=nl.first_up), mp,
                 np.zeros((n, 4)), once, donce)
    assert np.array_equal(once[:n_owned], full[:n_owned])
    if nonaffine:
        assert np.array_equal(donce[:n_owned], dfull)
        assert np.abs(dfull[kind[:n_owned] == 0]).max() > 0.05
    assert np.all(once[:n_owned][kind[:n_owned] != 0] == 0.0)
    assert np.abs(full[:n_owned][kind[:n_owned] == 0]).max() > 1.0


@pytest.mark.parametrize("corr", [False, True])
def test_the_gradient_summed_in_the_pair_pass_is_the_gradient_pass_to_the_bit(corr):
    # the velocity gradient (and, with the correction, M^-1) taken in the pair pass: the
    # same bits as the correction's and the gradient's own sweeps over the full rows
    x, v, m, rho, p, s, kind, minv, nl, h, fused = _shuffled_state(4, corr, fuse_corr=corr)
    n = len(x)
    if corr:
        own_minv = np.zeros((n, 3))
        ops.correction(n, x, m, rho, nl.offsets, nl.nbr, nl.fw, True, own_minv)
        assert np.array_equal(minv, own_minv)
    own = np.zeros((n, 4))
    ops.gradient_pass(n, kind, x, v, m / rho, minv, nl.offsets, nl.nbr, nl.fw, own)
    g = kind == 0
    assert np.array_equal(fused[g], own[g])
    assert np.abs(own[g]).max() > 0.01


@pytest.mark.parametrize("fuse_corr", [False, True])
def test_the_pair_pass_over_a_split_of_the_rows_gives_the_same_bits(fuse_corr):
    # the strip's interior rows first and the rest after the ghosts' refresh
    # (integrator.Simulation._pair_pass): each row writes only its own values, so the
    # pass over the rows in two calls, in any order, is the pass over all of them
    x, v, m, rho, p, s, kind, minv, nl, h, grad = _shuffled_state(5, True, fuse_corr)
    n = len(x)
    cf, _ = kernel_constants(h, "normalised")
    out = {}
    for name, parts in (("all", [np.arange(n)]),
                        ("split", [np.arange(n)[1::3], np.arange(n)[::3][::-1],
                                   np.zeros(0, np.int64), np.arange(n)[2::3]])):
        w, fw = np.full(len(nl.w), np.nan), np.full(len(nl.fw), np.nan)
        drho, nnb = np.full(n, np.nan), np.full(n, -1)
        g, mi = np.full((n, 4), np.nan), np.full((n, 3), np.nan)
        for rows in parts:
            # an empty part is n = 0 rows (an empty list with n > 0 would be every row)
            pair_pass(len(rows), rows, x, v, m, kind, nl,
                          KernelParams(h, cf, cf, 1), True, True, w, fw, rho, drho, nnb, m / rho,
                          True, fuse_corr, g, mi)
        out[name] = (fw[: nl.offsets[n]], drho, nnb, g[kind == 0], mi if fuse_corr else None)
    for a, b in zip(out["all"], out["split"]):
        if a is not None:
            assert np.array_equal(a, b)
    assert np.all(np.isfinite(out["all"][1]))


def _damping(x, v, grad, nu4=1.0, h_over_d=1.1):
    """D29's damping (accd) of every particle of a granular cloud, over the full rows."""
    n = len(x)
    h, cf, cg, m, nl = setup(x, h_over_d, v=v)
    rho = np.full(n, RHO0)
    mp = ops.Momentum(h, False, 0.0, 20.0, 0.001, 0.0, 0.0, nu4)
    acc, accd = np.zeros((n, 2)), np.zeros((n, 2))
    acceleration(n, x, v, m, rho, m / rho, np.zeros(n), np.zeros((n, 3)),
                     np.zeros(n, np.int8), np.zeros((n, 3)), nl, nl.fw, mp, acc,
                     grad, accd)
    return m, accd


def test_the_non_affine_viscosity_leaves_any_uniform_velocity_gradient_alone():
    # D29: du_ij = u_ij - (L_i + L_j) x_ij / 2 vanishes for u = L x (shear, stretch and
    # rotation), whatever the particles' arrangement
    x = lattice_cloud(12, 12, D, "hex", jitter=0.15, seed=5)
    lmat = np.array([[0.3, 1.7], [-0.9, -0.4]])
    v = x @ lmat.T
    grad = np.tile(lmat.reshape(4), (len(x), 1))
    _, accd = _damping(x, v, grad)
    _, ref = _damping(x, v + np.array([[0.0, 1.0]]) * x[:, :1] * 0.5, grad)
    assert np.abs(accd).max() < 1e-10 * np.abs(ref).max()
    assert np.abs(ref).max() > 1e-3


def test_the_non_affine_viscosity_damps_the_odd_even_shear_mode():
    # rows sliding alternately left and right: the central-difference velocity gradient is
    # blind to it (L = 0 in the bulk), D29 is not: every bulk particle is pushed against its
    # own row's velocity
    x = lattice_cloud(12, 12, D, "hex")
    row = np.floor(x[:, 1] / (D * np.sqrt(3.0) / 2.0)).astype(int)
    v = np.zeros_like(x)
    v[:, 0] = np.where(row % 2 == 0, 0.01, -0.01)
    h, cf, cg, m, nl = setup(x, v=v)
    grad = np.zeros((len(x), 4))
    pair_pass(len(x), ALL, x, v, m, np.zeros(len(x), np.int8), nl,
              KernelParams(h, cf, cf, 1), True, False, nl.w, nl.fw, np.zeros(len(x)),
              nl.drho, nl.nnb, m / RHO0, True, False, grad, np.zeros((len(x), 3)))
    bulk = interior(x, 2.5 * D)
    assert np.abs(grad[bulk]).max() < 1e-12
    _, accd = _damping(x, v, grad)
    assert np.all(accd[bulk, 0] * v[bulk, 0] < 0.0)


def test_the_non_affine_viscosity_conserves_momentum_and_never_adds_energy():
    # a random state, lone pairs at the edges among it: the pairs' terms cancel, and the
    # power sum_i m_i accd_i . u_i is never positive (a pair that would gain is left out)
    x = lattice_cloud(10, 10, D, "hex", jitter=0.35, seed=9)
    rng = np.random.default_rng(9)
    v = rng.normal(size=x.shape)
    h, cf, cg, m, nl = setup(x, v=v)
    grad = np.zeros((len(x), 4))
    pair_pass(len(x), ALL, x, v, m, np.zeros(len(x), np.int8), nl,
              KernelParams(h, cf, cf, 1), True, False, nl.w, nl.fw, np.zeros(len(x)),
              nl.drho, nl.nnb, m / RHO0, True, True, grad, np.zeros((len(x), 3)))
    m, accd = _damping(x, v, grad)
    assert np.abs((m[:, None] * accd).sum(axis=0)).max() < 1e-12 * np.abs(m[:, None] * accd).sum()
    power = float((m[:, None] * accd * v).sum())
    assert power < 0.0
    # the gradient inflated (as at a lone pair with an ill-conditioned M): still no gain
    _, accd3 = _damping(x, v, 3.0 * grad)
    assert float((m[:, None] * accd3 * v).sum()) <= 0.0


def dissipation_rate(x, p, gy=0.0, h_over_d=2.6):
    """The Riemann dissipation's density rate (D33) of the cloud ``x`` at rest with the
    pressures ``p``, gravity (0, gy), rho0 = 1, c = 1, the Wendland kernel."""
    h = h_over_d * D
    cw, _ = kernel_constants(h, "wendland_c2")
    n = len(x)
    nl = NeighbourList(h * 1.2)
    nl.build(x, np.arange(n, dtype=np.int64))
    drhod = np.zeros(n)
    a = arrays(x=x, v=np.zeros((n, 2)), m=np.ones(n), kind=np.zeros(n, np.int8),
               rho=np.ones(n), drho=np.zeros(n), drhod=drhod, nnb=np.zeros(n, np.int64),
               vol=np.full(n, np.sqrt(3.0) / 2.0), p=p, grad=np.zeros((n, 4)),
               minv=np.zeros((n, 3)))
    nl.fw, nl.w = np.zeros(len(nl.nbr)), np.zeros(len(nl.nbr))
    rec = lists(nl.offsets, nl.nbr, nl.fw, nl.w)
    ops.pair_pass(n, ALL, a, rec, KernelParams(h, cw, cw, 2),
                  ops.PairFlags(True, False, False, False))
    ops.stress_dissipation(n, a, rec, ops.Dissipation(1.0, 0.0, 0.0, gy, RHO0, False), h)
    return drhod


def test_riemann_dissipation_leaves_a_hydrostatic_pressure_alone_and_damps_alternating_rows():
    """D33: P = -rho0 g y (hydrostatic) gives no rate anywhere, edges included; rows of
    alternating pressure (the zero-force mode of the momentum sum) are pulled together: the
    rate has the sign of the neighbours' excess."""
    x = lattice_cloud(24, 24, D, "hex")
    inner = interior(x, 3.0 * D)
    g = 3.0
    rate = dissipation_rate(x, RHO0 * g * (x[:, 1].max() - x[:, 1]), gy=-g)
    assert np.abs(rate).max() < 1e-9 * g
    rows = np.floor(x[:, 1] / (D * np.sqrt(3.0) / 2.0)).astype(int)
    alt = np.where(rows % 2 == 0, 1.0, -1.0)
    rate = dissipation_rate(x, alt)
    assert np.all(rate[inner] * alt[inner] < 0.0)
    # a linear pressure without gravity is diffused only where the support is cut (a
    # free surface): the interior sees none, the top row is pulled towards the rows below
    rate = dissipation_rate(x, -x[:, 1])
    assert np.abs(rate[inner]).max() < 1e-9
    assert np.all(rate[rows == rows.max()] > 0.0)


def deviator_dissipation_rate(x, kind, s, walls):
    """D33's deviator rate (zeta = 1, c = 1, no gravity) of the cloud ``x`` at rest, its
    boundary particles (``kind`` 1) carrying the deviators ``s`` like the grains."""
    h = 2.6 * D
    cw, _ = kernel_constants(h, "wendland_c2")
    n = len(x)
    nl = NeighbourList(h * 1.2)
    nl.build(x, np.arange(n, dtype=np.int64))
    dsd = np.zeros((n, 3))
    a = arrays(x=x, v=np.zeros((n, 2)), m=np.ones(n), kind=kind, rho=np.ones(n),
               drho=np.zeros(n), drhod=np.zeros(n), dsd=dsd, nnb=np.zeros(n, np.int64),
               vol=np.full(n, np.sqrt(3.0) / 2.0), p=np.ones(n), s=s, grad=np.zeros((n, 4)),
               minv=np.zeros((n, 3)))
    nl.fw, nl.w = np.zeros(len(nl.nbr)), np.zeros(len(nl.nbr))
    rec = lists(nl.offsets, nl.nbr, nl.fw, nl.w)
    ops.pair_pass(n, ALL, a, rec, KernelParams(h, cw, cw, 2),
                  ops.PairFlags(True, False, False, False))
    ops.stress_dissipation(n, a, rec, ops.Dissipation(1.0, 1.0, 0.0, 0.0, RHO0, walls), h)
    return dsd


def test_the_deviators_dissipation_across_the_walls_damps_the_rows_beside_them():
    """D33 with ``walls``: the rows beside a floor of boundary particles, left alone without
    it, are dissipated: alternating rows of s_yy are pulled together there (the rate has the
    sign of the neighbours' excess), a deviator that the walls carry unchanged gives none,
    and the rows away from the wall are the same to the bit either way."""
    x = lattice_cloud(24, 24, D, "hex")
    rows = np.rint((x[:, 1] - x[:, 1].min()) / (D * np.sqrt(3.0) / 2.0)).astype(int)
    kind = np.where(rows < 3, 1, 0).astype(np.int8)
    side = (x[:, 0] > x[:, 0].min() + 3.0 * D) & (x[:, 0] < x[:, 0].max() - 3.0 * D)
    beside = side & (kind == 0) & (rows <= 4)
    alt = np.where(rows % 2 == 0, 1.0, -1.0)
    s = np.zeros((len(x), 3))
    s[:, 1] = np.where(kind == 0, alt, 0.0)
    off = deviator_dissipation_rate(x, kind, s.copy(), False)
    on = deviator_dissipation_rate(x, kind, s.copy(), True)
    assert np.all(off[beside] == 0.0)
    assert np.all(on[beside, 1] * alt[beside] < 0.0)
    away = side & (rows > 6) & (rows < rows.max() - 3)
    assert np.array_equal(off[away], on[away]) and np.all(off[away, 1] * alt[away] < 0.0)
    uniform = np.tile([0.3, -0.3, 0.2], (len(x), 1))
    assert np.abs(deviator_dissipation_rate(x, kind, uniform, True)[beside]).max() < 1e-9
