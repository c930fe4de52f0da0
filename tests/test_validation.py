"""A small validation case in the suite: the Bui et al. (2008) rod collapse with the
Drucker-Prager model of run/bui2008.toml at a coarse resolution (d = 5 mm, to its t_b = 6),
against a stored expectation.

The expectation (tests/data/bui2008_small.json) was produced by this very case; the tolerances
are stated there. The test also checks the run against the experiment with a loose bound.
"""
import json
import os
import sys

import numpy as np
import pytest

from test_cli import ROOT, psph

sys.path.insert(0, os.path.join(ROOT, "scripts"))
import runs  # noqa: E402,F401
import validate_bui  # noqa: E402

EXPECT = os.path.join(ROOT, "tests", "data", "bui2008_small.json")
SEED = os.path.join(os.path.dirname(ROOT), "shared", "seed")
ARGS = ["--set", "sph.d=5e-3", "--set", "output.snapshot_every_tb=6.0"]


@pytest.mark.skipif(not os.path.exists(os.path.join(SEED, "bui2008_surface.csv")),
                    reason="no experimental data beside the checkout")
def test_bui2008_small_against_stored_expectation(tmp_path):
    path = tmp_path / "bui.h5"
    r = psph(os.path.join(ROOT, "run", "bui2008.toml"), "--quiet", "--output", str(path), *ARGS)
    assert r.returncode == 0, r.stderr
    exp_s = validate_bui.load_csv("bui2008_surface.csv")
    exp_f = validate_bui.load_csv("bui2008_failure.csv")
    got = validate_bui.evaluate(str(path), 5e-3, 0.2, 0.1, exp_s, exp_f)
    with open(EXPECT) as fh:
        want = json.load(fh)
    tol = want["tolerance"]
    for key in ("rms_mm", "runout_m", "wall_height_m"):
        assert got[key] == pytest.approx(want[key], rel=tol[key]), key
    # and it is a granular collapse near the experiment, not just a repeatable one
    assert got["rms_mm"] < 15.0
    assert abs(got["runout_m"] - got["runout_exp_m"]) < 0.1
    assert got["Ek"] < 1e-2
    assert np.isfinite(got["failure_angle_deg"])


def test_deposit_extent_ignores_grains_thrown_ahead():
    import runs
    d = 1e-3
    i, j = np.meshgrid(np.arange(20), np.arange(5))
    body = np.column_stack([(i.ravel() + 0.5) * d, (j.ravel() + 0.5) * d])
    pair = np.array([[0.05, 0.5 * d], [0.05 + d, 0.5 * d]])       # touching each other only
    flyer = np.array([[0.005, 0.02]])                                # above the body
    front, top = runs.deposit_extent(np.concatenate([body, pair, flyer]), d)
    assert front == pytest.approx(20 * d)
    assert top == pytest.approx(5 * d)
    # a continuous layer on the floor is part of the deposit
    layer = np.column_stack([(np.arange(20, 40) + 0.5) * d, np.full(20, 0.5 * d)])
    assert runs.deposit_extent(np.concatenate([body, layer]), d)[0] == pytest.approx(40 * d)


def test_deposit_extent_lives_in_the_package():
    # the scripts and the run summary use one rule
    from psph.diagnostics import deposit_extent
    assert runs.deposit_extent is deposit_extent
