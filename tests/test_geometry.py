"""Named boundaries and granular bodies (psph.geometry, D25): parsing, the particles laid,
the checks that stop bad geometry before any work (one line, exit status 2, on 1 and 2 ranks),
gates and the forces on named boundaries."""
import math
import os

import numpy as np
import pytest

from psph import geometry, scene
from psph.config import ConfigError, load
from psph.diagnostics import Diagnostics, outside_level
from psph.driver import initial_share
from psph.integrator import Simulation

from conftest import serial_dist, settled_wall_forces
from test_cli import MPIRUN, ROOT, psph

D = 2.5e-3
BASE = """
[scene]
length = 0.1
height = 0.05
{scene}
[sph]
d = 2.5e-3
cs = 20.0
[time]
tb_end = 0.1
[output]
snapshot_every_tb = 0.1
"""


def scene_file(tmp_path, text, scene_keys=""):
    path = tmp_path / "scene.toml"
    path.write_text(BASE.format(scene=scene_keys) + text)
    return str(path)


# ------------------------------------------------------------------ the particles laid
def test_a_segment_holds_layers_of_particles_on_its_side():
    b = geometry.parse("t", 0, {"name": "s", "shape": "segment",
                                "points": [[0.0, 0.0], [10 * D, 0.0]]})
    pts = geometry.points(b, D, 2)
    assert len(pts) == 20
    np.testing.assert_allclose(sorted(set(np.round(pts[:, 1] / D, 9))), [-1.5, -0.5])
    np.testing.assert_allclose(np.sort(pts[pts[:, 1] > -D, 0]) / D, np.arange(10) + 0.5)
    left = geometry.points(geometry.Boundary("s", "segment", b.points, "left"), D, 2)
    assert (left[:, 1] > 0).all()


def test_a_rectangle_is_filled_on_a_grid_of_spacing_d():
    b = geometry.parse("t", 0, {"name": "r", "shape": "rectangle",
                                "points": [[0.2, 0.06], [0.2 + 4 * D, 0.0]]})
    pts = geometry.points(b, D, 2)
    assert len(pts) == 4 * 24
    assert pts[:, 0].min() == pytest.approx(0.2 + 0.5 * D)
    assert pts[:, 1].max() == pytest.approx(0.06 - 0.5 * D)


def test_a_bend_leaves_no_gap_on_its_outer_side():
    # a floor that turns up a 35 degree ramp: the outer side of the bend (below it) is an
    # arc; every point of the layers' mid-lines lies within d of a particle
    b = geometry.parse("t", 0, {"name": "p", "shape": "polyline",
                                "points": [[-0.1, 0.07], [0.0, 0.0], [0.1, 0.0]]})
    pts = geometry.points(b, D, 2)
    for r in (0.5 * D, 1.5 * D):
        for ang in np.linspace(0, math.radians(90 - 55), 20):
            q = r * np.array([math.sin(-ang), -math.cos(ang)])
            assert np.hypot(*(pts - q).T).min() < D, (r, ang)
    # and no two particles closer than d/2
    diff = pts[:, None, :] - pts[None, :, :]
    dist = np.hypot(diff[..., 0], diff[..., 1]) + np.eye(len(pts))
    assert dist.min() >= 0.5 * D - 1e-12


@pytest.mark.parametrize("scheme", ["paper", "full_stress"])
def test_a_rectangle_body_at_the_column_holds_the_columns_particles(scheme):
    col = load(None, ["sph.d=2.5e-3", f"sph.scheme={scheme}"])
    bodies = load(None, [f"sph.scheme={scheme}"],
                  data={"sph": {"d": 2.5e-3}, "scene": {"column": False},
                        "body": [{"shape": "rectangle", "points": [[0.0, 0.0], [0.1, 0.05]]}]})
    a = scene.build(col)
    b = scene.build(bodies)
    xa = a.values["x"][a.kind == 0]
    xb = b.values["x"][b.kind == 0]
    assert len(xa) == len(xb)
    np.testing.assert_allclose(xa[np.lexsort(xa.T)], xb[np.lexsort(xb.T)], atol=1e-12)
    # the same geostatic start inside it; the full-stress scheme's column counts its weight
    # from its lattice's top (D32), a body from its outline: within half a row of it
    ra = a.values["rho"][a.kind == 0][np.lexsort(xa.T)]
    rb = b.values["rho"][b.kind == 0][np.lexsort(xb.T)]
    if scheme == "paper":
        np.testing.assert_allclose(ra, rb, rtol=1e-12)
    else:
        half_row = 0.5 * 2.5e-3 * math.sqrt(3.0) / 2.0
        assert np.abs(ra - rb).max() <= col.rho0 * col.scene.g * half_row / col.sph.cs ** 2


def test_a_polygon_body_is_the_lattice_inside_it():
    cfg = load(None, [], data={"sph": {"d": D}, "scene": {"column": False},
                               "body": [{"shape": "polygon", "points": [
                                   [0.0, 0.0], [0.12, 0.0], [0.0, 0.05], [0.0, 0.0]]}]})
    sc = scene.build(cfg)
    x = sc.values["x"][sc.kind == 0]
    assert geometry.inside(cfg.bodies[0].polygon, x).all()
    # a triangle of area 0.003 m^2 on the hexagonal lattice (d^2 sqrt(3)/2 per particle)
    assert len(x) == pytest.approx(0.003 / (D * D * math.sqrt(3) / 2), rel=0.08)


def test_ids_of_named_boundaries_are_contiguous_and_in_order(tmp_path):
    cfg = load(scene_file(tmp_path, """
[[boundary]]
name = "barrier"
shape = "rectangle"
points = [[0.15, 0.0], [0.16, 0.03]]
[[boundary]]
name = "lid"
shape = "segment"
points = [[0.15, 0.08], [0.2, 0.08]]
side = "left"
"""))
    sc = scene.build(cfg)
    ranges = scene.named_id_ranges(cfg)
    assert [r[0] for r in ranges] == ["barrier", "lid"]
    assert ranges[-1][2] == len(sc.ids)
    x = sc.values["x"]
    bar = x[ranges[0][1]:ranges[0][2]]
    assert (bar[:, 0] > 0.15).all() and (bar[:, 0] < 0.16).all()
    lid = x[ranges[1][1]:ranges[1][2]]
    assert (lid[:, 1] > 0.08).all()                 # "left" of a segment drawn to +x: above
    assert (sc.kind[ranges[0][1]:] == scene.BOUNDARY).all()


def test_the_domain_reaches_below_a_low_boundary():
    cfg = load(None, [], data={"sph": {"d": D}, "scene": {"outflow": True},
                               "boundary": [{"name": "pit", "shape": "segment",
                                             "points": [[0.3, -0.05], [0.4, -0.05]]}]})
    assert outside_level(cfg) < -0.05 - 2 * D
    assert outside_level(load(None, ["sph.d=2.5e-3"])) > -0.05


# ------------------------------------------------------------------ bad geometry
BAD = [
    ("""[[body]]
shape = "polygon"
points = [[0.2, 0.0], [0.3, 0.0], [0.25, 0.03]]
""", "the polygon is not closed"),
    ("""[[body]]
shape = "polygon"
points = [[0.2, 0.0], [0.3, 0.03], [0.3, 0.0], [0.2, 0.03], [0.2, 0.0]]
""", "the polygon crosses itself"),
    ("""[[body]]
name = "a"
shape = "rectangle"
points = [[0.2, 0.0], [0.3, 0.03]]
[[body]]
name = "b"
shape = "rectangle"
points = [[0.25, 0.0], [0.35, 0.03]]
""", "body 'b': overlaps body 'a'"),
    ("""[[body]]
name = "a"
shape = "rectangle"
points = [[0.05, 0.0], [0.15, 0.03]]
""", "body 'a': overlaps the column"),
    ("""[[body]]
name = "a"
shape = "rectangle"
points = [[0.2, 0.0], [0.3, 0.03]]
[[boundary]]
name = "post"
shape = "rectangle"
points = [[0.24, 0.0], [0.26, 0.05]]
""", "body 'a': overlaps a wall or boundary"),
    ("""[[body]]
name = "a"
shape = "rectangle"
points = [[0.5, 0.0], [0.6, 0.03]]
""", "body 'a': lies outside the domain"),
    ("""[[boundary]]
name = "thin"
shape = "rectangle"
points = [[0.2, 0.0], [0.201, 0.03]]
""", "boundary 'thin': 0.001 m thick, too thin for the kernel"),
    ("""[[boundary]]
name = "wall"
shape = "rectangle"
points = [[0.05, 0.0], [0.06, 0.03]]
""", "boundary 'wall': overlaps the column"),
    ("""[[boundary]]
name = "zig"
shape = "polyline"
points = [[0.2, 0.0], [0.3, 0.05], [0.3, 0.0], [0.2, 0.05]]
""", "the polyline crosses itself"),
]


@pytest.mark.parametrize("text, words", BAD)
def test_bad_geometry_is_refused_before_any_work(tmp_path, text, words):
    path = scene_file(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        load(path)
    assert words in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("ranks", [1, 2])
@pytest.mark.parametrize("case", range(len(BAD)))
def test_bad_geometry_ends_every_rank_with_one_line_and_status_2(tmp_path, ranks, case):
    if ranks > 1 and MPIRUN is None:
        pytest.skip("no mpirun")
    text, words = BAD[case]
    path = scene_file(tmp_path, text)
    out = tmp_path / "never.h5"
    r = psph(path, "--output", str(out), mpi=ranks if ranks > 1 else 0, timeout=120)
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.startswith("psph:")]
    assert len(lines) == 1 and words in lines[0], r.stderr
    assert not out.exists()


def test_tables_cannot_be_overrides_and_names_are_unique(tmp_path):
    with pytest.raises(ConfigError, match="not overrides"):
        load(None, ["boundary.name=x"])
    path = scene_file(tmp_path, """[[boundary]]
name = "b"
shape = "segment"
points = [[0.2, 0.05], [0.3, 0.05]]
[[boundary]]
name = "b"
shape = "segment"
points = [[0.2, 0.08], [0.3, 0.08]]
""")
    with pytest.raises(ConfigError, match="two boundaries have this name"):
        load(path)
    with pytest.raises(ConfigError, match="shorthand walls"):
        load(None, [], data={"boundary": [{"name": "floor", "shape": "segment",
                                            "points": [[0.2, 0.0], [0.3, 0.0]]}]})
    with pytest.raises(ConfigError, match="no granular material"):
        load(None, [], data={"scene": {"column": False}})
    with pytest.raises(ConfigError, match="a floor is required"):
        load(None, [], data={"scene": {"walls": ["left"]}})


def test_the_tables_survive_the_run_file(tmp_path):
    import tomllib
    path = scene_file(tmp_path, """[[body]]
name = "heap"
shape = "polygon"
points = [[0.2, 0.0], [0.3, 0.0], [0.25, 0.03], [0.2, 0.0]]
[[boundary]]
name = "gate"
shape = "rectangle"
points = [[0.31, 0.0], [0.32, 0.04]]
remove_tb = 0.05
""")
    cfg = load(path)
    again = load(None, [], data=tomllib.loads(cfg.to_toml()))
    assert again.bodies == cfg.bodies and again.boundaries == cfg.boundaries


# ------------------------------------------------------------------ gates and forces
def held_column(extra=()):
    """The default column held on its right by a named gate rectangle at x = L0, removed at
    t_b = 0.3, in a scene with a left wall."""
    return load(None, ["sph.d=2.5e-3", "sph.cs=20.0", *extra], data={
        "boundary": [{"name": "gate", "shape": "rectangle",
                      "points": [[0.1, 0.0], [0.1 + 3 * D, 0.06]], "remove_tb": 0.3}]})


def test_a_gate_holds_the_column_then_lets_it_go():
    cfg = held_column()
    dist = serial_dist()
    sim = Simulation(cfg, dist, *initial_share(cfg, dist))
    diag = Diagnostics(sim)
    _, lo, hi, _ = scene.named_id_ranges(cfg)[0]

    def gate_count():
        ids = sim.parts.owned("id")
        return int(((ids >= lo) & (ids < hi)).sum())

    n_gate = gate_count()
    assert n_gate == hi - lo > 0
    while sim.tb < 0.29:
        sim.step()
    rec = diag.record()
    # held: the grains press on the gate as on the left wall, equal and opposite
    assert rec["force/gate"][0] > 0.0 and rec["force/left"][0] < 0.0
    assert rec["runout"] < 0.1 + D
    while sim.tb < 0.31:
        sim.step()
    assert gate_count() == 0 and sim.parts.n_owned == len(scene.build(cfg).ids) - n_gate
    rec = diag.record()
    assert np.all(rec["force/gate"] == 0.0)
    while sim.tb < 2.3:
        sim.step()
    assert diag.record()["runout"] > 0.1 + 0.03       # collapsing once the gate has gone


@pytest.mark.parametrize("scheme", ["paper", "full_stress"])
def test_a_column_at_rest_between_a_wall_and_a_named_boundary_balances(scheme):
    # static balance: the walls carry the weight (the paper's floor alone; the full-stress
    # scheme's side walls a share, D34), the two sides push equal and opposite
    # (tests/test_diagnostics.py's box, its right wall a named rectangle)
    cfg = load(None, ["sph.d=2.5e-3", "sph.cs=20.0", 'material.model="hypoplastic"',
                      'material.deviator="maxwell"', f"sph.scheme={scheme}"], data={
        "boundary": [{"name": "side", "shape": "rectangle",
                      "points": [[0.1, 0.0], [0.1 + 3 * D, 0.06]]}]})
    dist = serial_dist()
    sim = Simulation(cfg, dist, *initial_share(cfg, dist))
    diag = Diagnostics(sim)
    p = sim.parts
    weight = float(p.owned("m")[p.owned("kind") == 0].sum()) * cfg.scene.g
    f = settled_wall_forces(sim, diag, ("floor", "left", "side"))
    floor, left, side = f["floor"], f["left"], f["side"]
    assert abs(-(floor[:, 1] + left[:, 1] + side[:, 1]).mean() / weight - 1.0) < 0.01
    if scheme == "paper":
        assert abs(-floor[:, 1].mean() / weight - 1.0) < 0.01
    assert np.all(left[:, 0] < 0) and np.all(side[:, 0] > 0.05 * weight)   # pushed outwards
    np.testing.assert_allclose(left[:, 0], -side[:, 0], rtol=0.01)


@pytest.mark.full
def test_a_restart_across_a_gate_is_bitwise(tmp_path):
    # the chute, coarse: snapshots every 0.25 t_b, its gate opens at 0.5; a restart from the
    # snapshot at t_b = 0.25 (gate closed) opens it at the same step, and one from t_b = 0.75
    # (gate gone) does not open it again
    import shutil
    from test_io import assert_same_run
    run = tmp_path / "chute.h5"
    sets = ["--set", "sph.d=3e-3", "--set", "time.tb_end=1.0", "--set",
            "output.snapshot_every_tb=0.25"]
    r = psph(os.path.join(ROOT, "run", "chute_obstacle.toml"), "--quiet", "--output", str(run),
             *sets)
    assert r.returncode == 0, r.stderr
    for k in ("1", "3"):
        copy = tmp_path / f"restarted{k}.h5"
        shutil.copy(run, copy)
        r = psph("--quiet", "--restart", str(copy), "--snapshot", k)
        assert r.returncode == 0, r.stderr
        assert_same_run(run, copy)


def test_a_grain_inside_a_named_boundary_trips_the_wall_guard():
    from psph import guards
    cfg = load(os.path.join(ROOT, "run", "chute_obstacle.toml"), ["sph.d=3e-3"])
    quads, tbs = geometry.solid_quads(cfg.boundaries, cfg.sph.d, cfg.scene.wall_layers)
    # the chute's two segments, the gate and the block (the gate's removed at its t_b)
    assert len(quads) == 4 and sorted(tbs) == [0.0, 0.0, 0.0, 0.5]
    assert geometry.in_quads(0.11, 0.015, quads)            # inside the block
    assert not geometry.in_quads(0.11, 0.0295, quads)       # within d/2 of its top
    assert geometry.in_quads(0.3, -0.004, quads)             # inside the runout's layers
    assert not geometry.in_quads(0.3, 0.001, quads)          # on the runout
    dist = serial_dist()
    sim = Simulation(cfg, dist, *initial_share(cfg, dist))
    diag = Diagnostics(sim)
    assert diag.record()["in_walls"] == 0
    p = sim.parts
    k = int(np.flatnonzero(p.owned("kind") == 0)[0])
    p.x[k] = (0.11, 0.015)
    rec = diag.measure()
    assert rec["in_walls"] == 1
    assert guards.check(rec, cfg, 1.0, 1000)[0] == "grain inside a wall"
    pid, x, y = guards.offender(sim, "grain inside a wall")
    assert pid == int(p.id[k]) and (x, y) == (0.11, 0.015)
    # the gate's solid stands until the gate opens
    p.x[k] = (-0.2575, 0.25)
    assert diag.measure()["in_walls"] == 1
    sim.t = 0.6 * cfg.t_scale
    assert diag.measure()["in_walls"] == 0


def test_a_bodys_own_material_is_checked(tmp_path):
    body = """[[body]]
name = "gravel"
shape = "rectangle"
points = [[0.2, 0.0], [0.3, 0.03]]
material = MAT
"""
    for mat, words in (("{phi_deg = 30.0}", "sets mu_s, mu_2, i0, grain_d only"),
                       ("{mu_s = -1.0}", "material.mu_s = -1.0: must be a number > 0"),
                       ("{mu_s = 0.7}", "material.mu_2 = 0.64: must exceed its mu_s = 0.7"),
                       ("3", "expected an inline table")):
        with pytest.raises(ConfigError, match=words.replace("(", r"\(").replace(".", r"\.")):
            load(scene_file(tmp_path, body.replace("MAT", mat)))
    with pytest.raises(ConfigError, match="sets the mu\\(I\\) friction"):
        load(scene_file(tmp_path, body.replace("MAT", "{mu_s = 0.5}")),
             ['material.model="drucker_prager"'])
    cfg = load(scene_file(tmp_path, body.replace("MAT", "{mu_s = 0.5, mu_2 = 0.9}")))
    assert dict(cfg.bodies[0].material) == {"mu_s": 0.5, "mu_2": 0.9}
    sc = scene.build(cfg)
    g = sc.kind == 0
    mat = sc.values["mat"][g]
    inside = geometry.inside(cfg.bodies[0].polygon, sc.values["x"][g])
    assert np.all(mat[inside] == 1.0) and np.all(mat[~inside] == 0.0) and inside.any()
