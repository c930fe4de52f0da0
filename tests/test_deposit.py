"""The run's summary and the file's /deposit group measure each body's deposit from the
body's own geometry: a column against a wall from its foot, a free column both ways from its
centre, a [[body]] by its largest connected group; checked against the particles."""
import os
import re

import h5py
import numpy as np
import pytest

from psph.diagnostics import deposit_report, deposit_rule

from test_cli import ROOT, psph

COARSE = ["--set", "sph.d=4e-3"]


def component_extent(x, d, origin=None):
    """min x - d/2, max x + d/2, max y + d/2 of a group of grains linked by neighbours closer
    than 1.5 d, found from the pairwise distances by label propagation (independent of the
    cell-list walk of psph.diagnostics): the group of the grain nearest ``origin``, or the
    largest group."""
    near = ((x[:, None, :] - x[None, :, :]) ** 2).sum(axis=2) < (1.5 * d) ** 2
    label = np.arange(len(x))
    while True:
        new = np.where(near, label[None, :], len(x)).min(axis=1)
        if np.array_equal(new, label):
            break
        label = new
    if origin is None:
        pick = np.bincount(label).argmax()
    else:
        pick = label[np.argmin(np.hypot(x[:, 0] - origin[0], x[:, 1] - origin[1]))]
    g = label == pick
    return x[g, 0].min() - d / 2, x[g, 0].max() + d / 2, x[g, 1].max() + d / 2, int(g.sum())


def the_one_body(bodies, x, d, rule, origin=None):
    """The scene's one body, its rule, and its extents equal to the particles' own."""
    (b,) = bodies
    assert b["rule"] == rule
    assert (b["back"], b["front"], b["top"], b["grains"]) == component_extent(x, d, origin)
    return b


def run_scene(tmp_path, scene, *sets):
    out = tmp_path / "run.h5"
    r = psph(os.path.join(ROOT, "run", scene), *COARSE, *sets, "--output", str(out))
    assert r.returncode == 0, r.stderr
    with h5py.File(out, "r") as f:
        bodies = [dict(f["deposit"][k].attrs) for k in sorted(f["deposit"])]
        g = f["snapshots"][sorted(f["snapshots"])[-1]]
        gran = g["kind"][:] == 0
        x = g["x"][:][gran]
        ids = g["id"][:][gran]
        root = dict(f.attrs)
    return r.stdout, bodies, x, ids, root


@pytest.mark.full
def test_a_free_column_is_measured_both_ways_from_its_centre(tmp_path):
    stdout, bodies, x, _, root = run_scene(tmp_path, "free_column.toml", "--set",
                                           "time.tb_end=2.0")
    d, L0 = 4e-3, 0.1
    b = the_one_body(bodies, x, d, "centre", (L0 / 2, 0.0))
    assert np.allclose(b["origin"], (L0 / 2, 0.0))
    # it spreads both ways from where it stood, about evenly: each front is set by its last
    # few grains, one draw of a spread up to 0.11 L0 wide (docs/scenes.md)
    assert b["back"] < -0.01 and b["front"] > L0 + 0.01
    assert abs((b["back"] + b["front"]) / 2 - L0 / 2) < 0.1 * L0
    assert root["deposit_front"] == b["front"]
    m = re.search(r"fronts ([\d.]+) mm to the left and ([\d.]+) mm to the right", stdout)
    assert m, stdout
    left, right = float(m[1]) / 1e3, float(m[2]) / 1e3
    assert left == pytest.approx(L0 / 2 - b["back"], abs=1e-5)
    assert right == pytest.approx(b["front"] - L0 / 2, abs=1e-5)
    assert left > L0 / 2 and right > L0 / 2


@pytest.mark.full
def test_a_body_on_the_chute_is_measured_by_its_main_mass(tmp_path):
    stdout, bodies, x, _, _ = run_scene(tmp_path, "chute_obstacle.toml", "--set",
                                        "time.tb_end=3.0")
    b = the_one_body(bodies, x, 4e-3, "main mass")
    assert b["name"] == "release"
    # released at t_b 0.5 from behind the gate at x = -0.26 m: it has slid past it
    assert b["front"] > -0.26 + 0.01 and b["back"] >= -0.38 - 4e-3
    assert b["grains"] >= 0.95 * b["total"]
    assert "of body 'release', its largest connected group" in stdout
    assert "-1." not in stdout.split("deposit")[-1].split("\n")[0]


@pytest.mark.full
def test_a_column_against_a_wall_is_measured_from_its_foot(tmp_path):
    stdout, bodies, x, _, _ = run_scene(tmp_path, "barrier_impact.toml", "--set",
                                        "time.tb_end=2.0")
    d = 4e-3
    b = the_one_body(bodies, x, d, "foot", (0.0, 0.0))
    assert np.allclose(b["origin"], (0.0, 0.0))
    # held by the wall at x = 0 and the barrier's face at x = 0.2 m
    assert b["back"] >= -d and b["front"] <= 0.2 + d
    m = re.search(r"from the wall's foot: runout ([\d.]+) mm", stdout)
    assert m and float(m[1]) / 1e3 == pytest.approx(b["front"], abs=1e-5)


def test_the_rules_follow_the_scene():
    assert deposit_rule(["left", "floor"], True, 0.1) == ("foot", (0.0, 0.0))
    assert deposit_rule(["right", "floor"], True, 0.1) == ("foot", (0.1, 0.0))
    assert deposit_rule(["floor"], True, 0.1) == ("centre", (0.05, 0.0))
    assert deposit_rule([], False, 0.1) == ("main mass", None)
    assert deposit_rule(["floor"], True, 0.1, periodic=True) == ("layer", None)


def test_each_body_is_measured_alone_and_grains_thrown_off_are_left_out():
    d = 1e-3
    from psph.scene import lattice_points
    a = lattice_points(20, 5, d, "hex")                   # a heap on the left
    b = lattice_points(10, 4, d, "hex") + [0.05, 0.0]     # another body far to the right
    flyer = np.array([[0.03, 0.002]])                     # one grain of the first, alone
    x = np.concatenate([a, flyer, b])
    ids = np.arange(len(x))
    bodies = [("column", 0, len(a) + 1), ("heap", len(a) + 1, len(x))]
    col, heap = deposit_report(bodies, True, ["floor"], 0.02, ids, x, d)
    assert col["total"] == len(a) + 1 and col["grains"] == len(a)
    assert col["front"] == pytest.approx(a[:, 0].max() + d / 2)
    assert col["back"] == pytest.approx(a[:, 0].min() - d / 2)
    assert heap["rule"] == "main mass" and heap["grains"] == len(b)
    assert heap["back"] == pytest.approx(b[:, 0].min() - d / 2)
