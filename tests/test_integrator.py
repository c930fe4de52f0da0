"""Time stepping on one rank: a column held by walls stays at rest; a release run is sane."""
import numpy as np
import pytest

from psph import scene, schemes
from psph.config import load
from psph.integrator import Simulation
from psph.particles import arrays

from conftest import serial_dist


def make_sim(cfg):
    sc = scene.build(cfg)
    return Simulation(cfg, serial_dist(), sc.ids, sc.kind, sc.values)


def granular(sim, name):
    p = sim.parts
    return getattr(p, name)[: p.n_owned][p.kind[: p.n_owned] == 0]


@pytest.mark.parametrize("deviator, quiet", [("implicit", 0.1), ("maxwell", 0.005)])
def test_column_held_by_walls_stays_at_rest(small_cfg, deviator, quiet):
    # after the start-up transient the Maxwell form, which holds a static deviator (D18),
    # is far quieter than the stationary (4) with its viscosity ceiling (D7)
    cfg = small_cfg("scene.walls=[\"left\", \"right\", \"floor\"]",
                    f"material.deviator=\"{deviator}\"")
    sim = make_sim(cfg)
    y0 = granular(sim, "x")[:, 1].copy()
    vmax = vlate = 0.0
    for k in range(4000):
        sim.step()
        vmax = max(vmax, sim.vmax)
        if k >= 3000:
            vlate = max(vlate, sim.vmax)
    ref = np.sqrt(cfg.scene.g * cfg.scene.height)
    x = granular(sim, "x")
    assert sim.tb > 1.0
    assert vmax < 0.1 * ref, f"max speed {vmax:.3g} m/s"
    assert vlate < quiet * ref, f"max speed over the last 1000 steps {vlate:.3g} m/s"
    assert x[:, 1].min() > 0.0                                       # nobody through the floor
    assert abs(x[:, 1].max() - y0.max()) < 0.02 * cfg.scene.height   # the top stays put
    assert np.isfinite(x).all()


def test_release_run_loses_potential_energy(small_cfg):
    cfg = small_cfg()
    sim = make_sim(cfg)
    m, y0 = granular(sim, "m"), granular(sim, "x")[:, 1].copy()
    for _ in range(2500):
        sim.step()
    x, v = granular(sim, "x"), granular(sim, "v")
    ep = (m * x[:, 1]).sum() / (m * y0).sum()
    assert np.isfinite(x).all() and np.isfinite(v).all()
    assert np.isfinite(sim.parts.p[: sim.parts.n]).all()
    assert ep < 0.99
    assert x[:, 0].max() > cfg.scene.length + 4 * cfg.sph.d  # the front has moved out
    assert np.all(x[:, 0] > -0.5 * cfg.sph.d)            # nobody through the left wall


@pytest.mark.parametrize("overrides", [
    ("material.deviator=\"paper\"",),
    ("sph.density=\"summation\"", "scene.lattice=\"square\""),
    ("sph.gradient_kernel=\"paper\"", "sph.gradient_correction=\"all\""),
])
def test_paper_variants_run(small_cfg, overrides):
    sim = make_sim(small_cfg(*overrides))
    for _ in range(200):
        sim.step()
    assert np.isfinite(granular(sim, "x")).all()


def test_dilatancy_expands_the_sheared_material(small_cfg):
    # Drucker-Prager collapse with and without dilatancy: psi > 0 leaves a plastic expansion
    # e_d >= 0 where the material yielded, and the granular volume sum m/rho is larger
    dp = ("material.model=\"drucker_prager\"", "material.phi_deg=19.8")
    vol, ed = {}, {}
    for psi in (0.0, 15.0):
        sim = make_sim(small_cfg(*dp, f"material.psi_deg={psi}"))
        for _ in range(1500):
            sim.step()
        vol[psi] = (granular(sim, "m") / granular(sim, "rho")).sum()
        ed[psi] = granular(sim, "ed") if sim.parts.has("ed") else None
        assert np.isfinite(granular(sim, "x")).all()
    assert ed[0.0] is None                      # without dilatancy e_d is not even held
    assert ed[15.0].min() >= 0.0 and ed[15.0].max() > 1e-3
    assert vol[15.0] > vol[0.0] * 1.001


def test_wall_faces_are_impermeable(small_cfg):
    # grains shot into the floor and the left wall at 40 m/s (far beyond any collapse speed)
    # are put back inside the faces and the corrections are counted (D19)
    cfg = small_cfg("scene.walls=[\"left\", \"right\", \"floor\"]")
    sim = make_sim(cfg)
    p = sim.parts
    g = np.flatnonzero(p.kind[: p.n_owned] == 0)
    low = g[np.argsort(p.x[g, 1])[:5]]
    p.v[low, 1] = p.vp[low, 1] = -40.0
    p.v[low[:2], 0] = p.vp[low[:2], 0] = -40.0
    for _ in range(300):
        sim.step()
    x = granular(sim, "x")
    assert sim.wall_hits > 0
    assert x[:, 1].min() >= 0.0 and x[:, 0].min() >= 0.0 and x[:, 0].max() <= cfg.scene.length
    assert np.isfinite(granular(sim, "v")).all()


def test_side_walls_shorten_the_runout(small_cfg):
    # a quasi-2-D channel's side-wall friction (D20) only takes energy out of the flow: the
    # front advances less and less potential energy is released than in plane strain.
    # 3500 steps: by 2500 the fronts were 4.7 mm apart with D30 (5.2 without), too close to
    # the 2 d asked; by 3500, 9.1 mm
    front, ep = {}, {}
    for width in (0.0, 0.01):
        extra = (f"scene.channel_width={width}", "scene.side_wall_friction_deg=25.0") \
            if width else ()
        sim = make_sim(small_cfg(*extra))
        m, y0 = granular(sim, "m"), granular(sim, "x")[:, 1].copy()
        for _ in range(3500):
            sim.step()
        x = granular(sim, "x")
        assert np.isfinite(x).all()
        front[width] = np.sort(x[:, 0])[-5]
        ep[width] = (m * x[:, 1]).sum() / (m * y0).sum()
    assert front[0.01] < front[0.0] - 2 * 2.5e-3
    assert ep[0.01] > ep[0.0]


def test_a_damping_given_to_both_verlet_levels_decays_without_the_parasitic_mode():
    # D29's damping a_d = -lambda u applied as a forward-Euler step to both levels decays
    # the velocity as (1 - lambda dt)^n; the same term put in the leapfrog's acceleration
    # grows the parasitic mode by about 1 + lambda dt a step
    from psph.integrator import verlet
    lam_dt, steps = 0.2, 40
    faces = np.array([-1e9, 1e9, -1e9, 1e9, -1e9])
    out = {}
    for damp in (True, False):
        x, v, vp = np.zeros((1, 2)), np.array([[1.0, 0.0]]), np.array([[1.0, 0.0]])
        acc, accd = np.zeros((1, 2)), np.zeros((1, 2))
        for k in range(steps):
            a = -lam_dt * v
            if damp:
                accd[:] = a
            else:
                acc[:] = a
            verlet(1, arrays(kind=np.zeros(1, np.int8), x=x, v=v, vp=vp, acc=acc,
                             xref=np.zeros((1, 2))), accd, damp, 1.0, k == 0, faces, -np.inf)
        out[damp] = abs(v[0, 0])
    assert out[True] == pytest.approx((1 - lam_dt) ** steps, rel=1e-12)
    assert out[False] > 10.0


def slide_a_lone_grain(wall_viscosity, steps=12000):
    """One grain of the default (full-stress) scene at d = 2.5 mm, put 0.2 m ahead of its
    column on the floor with no stress and sent along it at 1 m/s: (its height above its row
    at the end, in d; its mean deceleration over the run, in g)."""
    cfg = load(None, ["sph.d=2.5e-3", 'scene.walls=["left", "floor"]', "scene.floor_length=0.5",
                      f"sph.wall_viscosity={'true' if wall_viscosity else 'false'}"])
    sim = make_sim(cfg)
    p = sim.parts
    g = np.flatnonzero(p.kind[: p.n_owned] == 0)
    k = g[np.argmax(p.x[g, 0] - 10.0 * p.x[g, 1])]   # the bottom row's last grain
    y0 = p.x[k, 1]
    p.x[k, 0] += 0.2
    p.v[k] = p.vp[k] = (1.0, 0.0)
    p.p[k], p.s[k] = 0.0, 0.0
    for _ in range(steps):
        sim.step()
    return (p.x[k, 1] - y0) / cfg.sph.d, (1.0 - p.v[k, 0]) / sim.t / cfg.scene.g


def test_a_lone_grain_slides_along_the_floor_without_the_wall_viscositys_bounce():
    # D35: with Monaghan's viscosity between grains only, a grain alone on the floor keeps
    # its row and slows by a fraction of g (the wall's stress, D34, holds it); with the
    # viscosity across the floor it is thrown up off the floor and braked several times harder
    rise, decel = slide_a_lone_grain(False)
    assert abs(rise) < 0.1 and 0.1 < decel < 0.6
    rise_wv, decel_wv = slide_a_lone_grain(True)
    assert rise_wv > 1.0 and decel_wv > 2.0 * decel


def test_boundary_rows_without_their_boundary_entries_give_the_same_bits(monkeypatch):
    # the full-stress default scene, d = 5 mm: its lists' boundary rows hold their granular
    # neighbours alone (schemes.boundary_rows_grains_only); 400 steps of the collapse give
    # the same bits as with every neighbour listed, on fewer entries
    cfg = load(None, ["sph.d=5e-3"])
    assert schemes.boundary_rows_grains_only(cfg)
    assert not schemes.boundary_rows_grains_only(load(None, ['sph.gradient_correction="all"']))
    assert not schemes.boundary_rows_grains_only(load(None, ['sph.scheme="paper"',
                                                             'sph.density="summation"']))
    runs = []
    for grains_only in (True, False):
        monkeypatch.setattr(schemes, "boundary_rows_grains_only", lambda c, g=grains_only: g)
        sim = make_sim(cfg)
        for _ in range(400):
            sim.step()
        p = sim.parts
        runs.append((int(sim.nlist.offsets[p.n]),
                     [getattr(p, f)[: p.n_owned].copy() for f in ("x", "v", "rho", "s")]))
    (entries, state), (entries_all, state_all) = runs
    assert entries < entries_all
    for a, b in zip(state, state_all):
        assert np.array_equal(a.view(np.int64), b.view(np.int64))
