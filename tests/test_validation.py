"""Small validation cases in the suite: the recommended model (the schema default, mu(I)) in
the default scene at d = L0/40 against the experiments and plane-strain simulations of
collapses (../shared/seed/collapse-scaling.md); and the Bui et al. (2008) rod collapse with the
Drucker-Prager model (run/bui2008.toml with Bui's model chosen) at a coarse resolution (d = 5 mm, to its t_b = 6),
against a stored expectation (a regression test) and loosely against the experiment, whose
digitised surface and failure line are tests/data/bui2008_surface.csv and bui2008_failure.csv
(in the repository, so that a clean clone runs it too).

The expectation (tests/data/bui2008_small.json) was produced by this very case; the tolerances
are stated there. The test also checks the run against the experiment with a loose bound.
"""
import json
import os
import sys

import numpy as np
import pytest

from conftest import ensemble_cs, run_all
from test_cli import ROOT, psph

import runs  # noqa: F401
import validate_bui

EXPECT = os.path.join(ROOT, "tests", "data", "bui2008_small.json")
# Drucker-Prager, as the expectation was made (run/bui2008.toml ships mu(I), and the
# schema the Coulomb friction and the inelastic contact of lone grains, D27 and D30, which
# the expectation predates)
ARGS = ["--set", "sph.d=5e-3", "--set", "output.snapshot_every_tb=6.0",
        "--set", "contact.friction=0.0", "--set", "contact.damping=0.0",
        *(a for o in validate_bui.MODELS["drucker_prager"] for a in ("--set", o))]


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


def default_scene_draws(tmp_path, extra=()):
    """The default scene at d = L0/40 to t_b = 6 with the ``extra`` ``--set`` strings, three
    draws (Cs nudged, :func:`conftest.ensemble_cs`): each draw's runout (L - L0)/L0 of the
    connected deposit, its height at the wall H/H0, its last E_k over its peak and the share
    of its grains outside the deposit."""
    import h5py
    from psph.diagnostics import connected_deposit
    from psph.io import complete_snapshots, read_diagnostics
    d, L0, H0 = 2.5e-3, 0.1, 0.05
    cmds, paths = [], []
    for k, cs in enumerate(ensemble_cs(60.0)):
        paths.append(tmp_path / f"default{k}.h5")
        cmds.append([sys.executable, "-m", "psph", "--quiet", "--set", f"sph.d={d}",
                     "--set", f"sph.cs={cs!r}", "--set", "output.snapshot_every_tb=6.0",
                     *(a for o in extra for a in ("--set", o)), "--output", str(paths[-1])])
    out = {"runout": [], "height": [], "ek": [], "outside": []}
    for r, path in zip(run_all(cmds, cwd=ROOT), paths):
        assert r.returncode == 0, r.stderr
        with h5py.File(path, "r") as f:
            rec = read_diagnostics(f)
            last = f["snapshots"][complete_snapshots(f)[-1]]
            x = last["x"][:][last["kind"][:] == 0]
            assert "mu_i" in f.attrs["config"]
        assert rec["tb"][-1] == pytest.approx(6.0, abs=0.01)
        keep = connected_deposit(x, d)
        out["runout"].append((x[keep, 0].max() + 0.5 * d - L0) / L0)
        out["height"].append((x[keep, 1][x[keep, 0] - 0.5 * d < 0.025 * L0].max() + 0.5 * d) / H0)
        out["ek"].append(rec["Ek"][-1] / rec["Ek"].max())
        out["outside"].append(np.count_nonzero(~keep) / len(x))
    return out


@pytest.mark.full
def test_the_recommended_model_collapses_and_comes_to_rest_as_experiments_do(tmp_path):
    # The default scene (a = 0.5) with the schema's model, mu(I), in the paper's scheme (the
    # full-stress scheme's is the test below), at d = L0/40, to t_b = 6.
    # a < 1: the top of the column is left intact, H/H0 = 1 (Lube et al. 2005); the runout
    # (L - L0)/L0 lies in the plane-strain band 0.65-1.25 and in Lube et al.'s narrow-channel
    # 1.2-1.8 a = 0.6-0.9; the flow stops (Lajeunesse et al. 2005: by about t_b = 3-4;
    # here E_k below 1e-2 of its peak by t_b = 6), and hardly a grain is left outside the
    # deposit.  The late E_k is a few grains' avalanche and scatters tenfold (8e-4 to 1.1e-2)
    # under a nudge of Cs, the runout by +-0.07: the median of three runs is tested.
    med = {k: float(np.median(v))
           for k, v in default_scene_draws(tmp_path, ["sph.scheme=paper"]).items()}
    assert 0.65 <= med["runout"] <= 1.25 and 0.6 <= med["runout"] <= 0.9, med
    assert med["height"] > 0.95, med
    assert med["ek"] < 1e-2, med
    assert med["outside"] < 0.01, med


def test_stress_noise_tells_a_smooth_deviator_from_an_alternating_one():
    # scripts/stress_noise.py: on a hexagonal lattice, a deviator linear in y has each bulk
    # grain equal to its six neighbours' mean (the shell is symmetric), one that alternates
    # from row to row differs from it by 2/3 of the jump, as large as the field itself
    import stress_noise
    d = 1.0e-3
    rows, cols = 12, 20
    x = np.array([[(c + 0.5 * (r % 2)) * d, r * d * np.sqrt(3) / 2]
                  for r in range(rows) for c in range(cols)])
    p = np.full(len(x), 100.0)
    n, rms, dev = stress_noise.noise(x, 30.0 + 1e3 * x[:, 1], p, 1.1 * d, 50.0)
    assert n == (rows - 2) * (cols - 2) and dev < 1e-9 * rms
    alt = np.where(np.round(x[:, 1] / (d * np.sqrt(3) / 2)) % 2 == 0, 40.0, 20.0)
    n, rms, dev = stress_noise.noise(x, alt, p, 1.1 * d, 50.0)
    assert dev == pytest.approx(2.0 / 3.0 * 20.0, rel=1e-9)


def test_the_convergence_script_averages_the_draws_at_each_resolution():
    # scripts/convergence.py --draws: the runs at one d are one row, their mean with its
    # standard error, coarsest first; the draws' nudges of Cs are 0, +1, -1, +2, ...
    import convergence
    assert convergence.nudges(5) == [0, 1, -1, 2, -2]
    rows = [{"d": d, "L0/d": 0.1 / d, "connected": c, "profile": np.full(3, c)}
            for d, c in [(1e-3, 0.80), (2e-3, 0.70), (1e-3, 0.90), (1e-3, 0.85)]]
    means = convergence.mean_rows(rows, ["connected"])
    assert [m["d"] for m in means] == [2e-3, 1e-3] and [m["draws"] for m in means] == [1, 3]
    assert means[1]["connected"] == pytest.approx(0.85)
    assert means[1]["connected se"] == pytest.approx(0.05 / np.sqrt(3))
    assert np.isnan(means[0]["connected se"])
    np.testing.assert_allclose(means[1]["profile"], 0.85)


def test_the_full_stress_scheme_carries_a_layers_weight_in_its_stress(tmp_path):
    # The geostatic test, against the analytic answer: a periodic 2 cm layer settled on a
    # flat floor (d = 2 mm, to t_b 4) carries the weight above it, -sigma_yy = rho0 g depth,
    # in every grain deeper than 3 d (median within 2 %, interquartile range under 4 %; the
    # paper's scheme gives 0.74-0.77), the floor carries its weight within 1 %, and its mass
    # per unit area is rho0 (D32-D34).
    import geostatic
    path = tmp_path / "layer.h5"
    r = psph(*(a for o in geostatic.LAYER + ["sph.d=0.002", "time.tb_end=4",
                                              "sph.scheme=full_stress"]
               for a in ("--set", o)), "--output", str(path), "--quiet")
    assert r.returncode == 0, r.stderr
    ratio, floor, mass = geostatic.ratios(str(path))
    q1, med, q3 = np.percentile(ratio, [25, 50, 75])
    assert abs(med - 1.0) < 0.02 and q3 - q1 < 0.04, (q1, med, q3)
    assert abs(floor - 1.0) < 0.01, floor
    # 12 rows of d sqrt(3)/2 = 20.78 mm of material for H0 = 20 mm: rho0 per unit area
    assert mass == pytest.approx(12 * np.sqrt(3.0) / 2.0 * 0.002 / 0.02, rel=1e-9)


@pytest.mark.full
def test_the_full_stress_scheme_collapses_and_comes_to_rest_without_per_grain_laws(tmp_path):
    # The default scene (a = 0.5, mu(I)) with the full-stress scheme, whose per-grain laws
    # are off, at d = L0/40 to t_b 6, three draws, each: the runout lies in the plane-strain
    # band 0.65-1.25 (collapse-scaling.md: Staron & Hinch's DEM 1.25, Lagree et al.'s mu(I)
    # continuum 1.1); the top is left intact (H/H0 > 0.95, Lube et al. 2005); E_k is below
    # 1e-3 of its peak by t_b 6 and under 0.3 % of the grains lie outside the deposit.
    out = default_scene_draws(tmp_path, ["sph.scheme=full_stress"])
    assert all(0.65 <= r <= 1.25 for r in out["runout"]), out
    assert all(h > 0.95 for h in out["height"]), out
    assert all(e < 1e-3 for e in out["ek"]), out
    assert all(o < 0.003 for o in out["outside"]), out
