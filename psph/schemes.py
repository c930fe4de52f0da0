"""The discretisations as pipelines of declared passes (:mod:`psph.pipeline`).

Two schemes (``sph.scheme``): the paper's, Potapov & Reshetnikova's (2019) discretisation
(docs/model.md, "Discrete": the combined kernel's sums over Verlet lists, the stress model's
local update, the momentum equation (18) with Monaghan's viscosity, the body forces and contact
laws the scene chooses, and the two-level Verlet scheme), and the full-stress scheme (D32),
the same pipeline with Wendland's kernel, the stress dissipation D33 (its deviator pass here)
and the walls that carry the grains' stress (D34), and without the per-grain laws, all chosen
through the configuration's presets.  :func:`build` assembles either from the configuration's
components; each component contributes its own declared passes (``Component.passes``), the
discretisation's own passes are here.
"""
from __future__ import annotations

from . import operators as ops
from .neighbours import NO_ROWS
from .pipeline import Pass, Scheme

def _pair_rows(st, n, rows, kp, flags) -> None:
    """:func:`psph.operators.pair_pass` over the ``n`` rows ``rows`` (the first ``n`` in
    memory order where ``rows`` is empty)."""
    ops.pair_pass(n, rows, st.parts.record(), st.nlist.record(), kp, flags)


def kernel_density_pass(physics, flags: ops.PairFlags) -> Pass:
    """The kernel values of every list entry and the density (or its rate) in one sweep
    (:func:`psph.operators.pair_pass`), with the continuity equation also the volumes and
    pressures (5) of the stress model, before the sweep, which reads them where it sums the
    velocity gradient (``flags.fuse``).

    Where the ghosts still hold the last step's state, their refresh is posted first, the
    rows that read no ghost are done while it is in flight, then it is finished and the
    other rows are done: the same bits in either order, since each row writes only its own
    values."""
    kp, model, cont = physics.kernel.prm, physics.model, flags.continuity

    def run(st) -> None:
        p, nl, tm = st.parts, st.nlist, st.timers
        if st.ghosts_stale:
            st.halo.start_refresh(p)
            tm.lap("halo")
            if cont:
                model.volumes_and_pressures(p, 0, p.n_owned)
            _pair_rows(st, nl.n_inner, nl.rows[: nl.n_inner], kp, flags)
            tm.lap("density")
            st.halo.finish_refresh(p)
            st.ghosts_stale = False
            tm.lap("halo")
            if cont:
                # the ghosts' volumes, from their refreshed density
                model.volumes_and_pressures(p, p.n_owned, p.n)
            _pair_rows(st, p.n - nl.n_inner, nl.rows[nl.n_inner: p.n], kp, flags)
        else:
            if cont:
                model.volumes_and_pressures(p)
            _pair_rows(st, p.n, NO_ROWS, kp, flags)

    reads = ("x", "v", "m", "kind", "lists") + (("rho", "v_wall") if cont else ())
    writes = ("fw", "nnb") + (("w",) if flags.mirror or not cont else ())
    if cont:
        writes += ("drho", "vol", "p")
    else:
        writes += ("rho",)
    if flags.fuse:
        writes += ("grad",) + (("minv",) if flags.corr else ())
    doc = ("W'/r and W_f of each entry; " + ("d rho/dt (1), S and P (5) first"
                                             if cont else "rho by summation (15)")
           + ("; the sums of L (12)" if flags.fuse else ""))
    return Pass("kernel and density", "pair", reads, writes, run, doc, "density")


def pressure_pass(physics) -> Pass:
    """S = m/rho and P (5) from the summation density of this step."""
    model = physics.model

    def run(st) -> None:
        model.volumes_and_pressures(st.parts)

    return Pass("volumes and pressures", "local", ("m", "rho"), ("vol", "p"), run,
                "S = m/rho, P (5)", "density")


def correction_pass() -> Pass:
    """M_i^-1 of the gradient kernel (:func:`psph.operators.correction`)."""

    def run(st) -> None:
        p, nl = st.parts, st.nlist
        ops.correction(p.n, p.x, p.m, p.rho, nl.offsets, nl.nbr, nl.fw, True, p.minv)

    return Pass("gradient correction", "pair", ("x", "m", "rho", "fw"), ("minv",), run,
                "M_i^-1 of the gradient kernel (D4)", "correction")


def gradient_pass(corr: bool) -> Pass:
    """The velocity gradient (12) of every granular particle, a sweep of its own (M_i^-1
    read with the correction, else the identity the field holds from the start)."""

    def run(st) -> None:
        p, nl = st.parts, st.nlist
        ops.gradient_pass(p.n, p.kind, p.x, p.v, p.vol, p.minv, nl.offsets, nl.nbr, nl.fw,
                          p.grad)

    return Pass("velocity gradient", "pair", ("x", "v", "v_wall", "vol", "fw")
                + (("minv",) if corr else ()), ("grad",), run, "L = sum_j S_j u_ji (x) grad W_ij M_i^-1 (12)", "stress")


def dissipation_pass(dp: ops.Dissipation, h: float) -> Pass:
    """The stress dissipation's rates (D33) of every granular row held, a sweep of its own
    after the density's (it reads the ghosts' refreshed pressures and the entries' W'/r)."""

    def run(st) -> None:
        ops.stress_dissipation(st.parts.n, st.parts.record(), st.nlist.record(), dp, h)

    reads = ("x", "kind", "vol", "p", "fw", "lists") + (("s",) if dp.zeta > 0.0 else ())
    writes = ("drhod",) + (("dsd",) if dp.zeta > 0.0 else ())
    return Pass("stress dissipation", "pair", reads, writes, run,
                "(1/c) sum_j S_j (P_j - P_i - rho0 g.x_ji) (-W'_ij) into drhod"
                + (", zeta c sum_j S_j (s_j - s_i) (-W'_ij) into dsd" if dp.zeta > 0.0 else "")
                + " (D33)", "density")


def deviator_dissipation_pass() -> Pass:
    """The stress dissipation's step of the deviator (D33), before the stress model's
    update, so that its return or cap applies to the sum."""

    def run(st) -> None:
        p = st.parts
        ops.add_deviator_rate(p.n, p.kind, p.s, p.dsd, st.dt)

    return Pass("deviator dissipation", "local", ("kind", "s", "dsd", "dt"), ("s",), run,
                "s += dt zeta c sum_j S_j (s_j - s_i) (-W'_ij) (D33)", "stress")


def momentum_pass(mp: ops.Momentum) -> Pass:
    """The momentum equation (18) of the owned particles, each pair visited once
    (:func:`psph.operators.momentum`)."""
    damping = mp.nonaffine != 0.0

    def run(st) -> None:
        p = st.parts
        st.grow()
        ops.momentum(p.n, p.n_owned, p.record(), st.nlist.record(), mp, st.sums, p.acc,
                     st.accd)

    reads = ("x", "v", "v_wall", "m", "rho", "vol", "p", "s", "s_wall", "fw", "lists")
    if mp.corr:
        reads += ("minv",)
    if damping:
        reads += ("grad",)
    return Pass("momentum", "force", reads, ("acc", "push") + (("accd",) if damping else ()),
                run, "du/dt (18), Monaghan's viscosity"
                + ("" if mp.wall_visc else " between grains only (D35)") + ", gravity"
                + (", the non-affine viscosity into accd (D29)" if damping else ""))


def build(cfg, physics, mp: ops.Momentum, integrate) -> Scheme:
    """The scheme ``cfg.sph.scheme`` for configuration ``cfg``, with its components ``physics`` (a
    :class:`psph.physics.Physics`), the momentum equation's record ``mp`` and the
    integrator's pass ``integrate(damping)`` (:func:`psph.integrator.verlet_pass`; damping:
    whether an earlier pass writes the damping ``accd``)."""
    cont = physics.density.continuity
    corr = cfg.sph.gradient_correction in ("strain", "all")
    walls = physics.wall_velocity
    diss = cont and physics.density.dissipation
    flags = ops.PairFlags(cont, physics.wall_stress.needs_boundary_w or walls.needs_boundary_w,
                          cont and not walls.sets_velocity, corr)
    passes = [kernel_density_pass(physics, flags)]
    if not cont:
        passes.append(pressure_pass(physics))
    if corr and not flags.fuse:
        passes.append(correction_pass())
    passes += walls.shear_passes()
    if not flags.fuse:
        passes.append(gradient_pass(corr))
    if diss:
        dp = ops.Dissipation(1.0 / physics.wave_speed(), physics.density.deviator_dissipation,
                             *cfg.gravity, cfg.rho0,
                             physics.density.deviator_dissipation_walls)
        passes.append(dissipation_pass(dp, cfg.h))
        if dp.zeta > 0.0:
            passes.append(deviator_dissipation_pass())
    passes += physics.model.passes() + physics.wall_stress.passes()
    passes.append(momentum_pass(mp))
    passes += walls.rest_passes()
    for force in physics.body_forces:
        passes += force.passes(written(passes))
    passes.append(integrate("accd" in written(passes)))
    passes += physics.density.passes()
    return Scheme(cfg.sph.scheme, passes)


def boundary_rows_grains_only(cfg) -> bool:
    """Whether the lists' boundary rows may hold their granular neighbours alone
    (:meth:`psph.neighbours.NeighbourList.build`): no pass of ``cfg``'s step sums over a
    boundary row's boundary entries.  With the continuity equation (1) a boundary row's terms
    from another boundary particle are (0 - 0) . grad W = 0 (boundary particles do not move),
    the walls' stress and velocity read a boundary row's granular entries, and the momentum
    equation skips pairs of two boundary particles; summation density (15) (a boundary row's
    rho sums all its neighbours) and the correction in the momentum equation (which reads a
    boundary particle's M^-1) need them."""
    return cfg.sph.density == "continuity" and cfg.sph.gradient_correction != "all"


def written(passes) -> set:
    """Every name that ``passes`` write."""
    return {w for ps in passes for w in ps.writes}
