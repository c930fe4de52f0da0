"""The scenes of run/ built from bodies and named boundaries (docs/scenes.md), each run coarse
(d = 3 mm) through the command line and checked against what the physics says they must do."""
import os
import sys

import h5py
import numpy as np
import pytest

from psph.config import load
from psph.diagnostics import outside_level
from psph.io import complete_snapshots, read_diagnostics

from test_cli import ROOT, psph

import barrier_force
import slope_failure

COARSE = ["--set", "sph.d=3e-3", "--quiet"]


def run_scene(tmp_path, name, *sets):
    out = tmp_path / f"{name}.h5"
    r = psph(os.path.join(ROOT, "run", f"{name}.toml"), "--output", str(out), *COARSE, *sets)
    assert r.returncode == 0, r.stderr
    return str(out)


@pytest.mark.full
def test_a_bank_steeper_than_phi_fails_and_a_flatter_one_stands(tmp_path):
    # mu_s = 0.38: phi = atan(mu_s) = 20.8 deg; the banks' faces are 40 and 15 deg
    path = run_scene(tmp_path, "slope_failure", "--set", "time.tb_end=6.0")
    steep, gentle = slope_failure.analyse(path)
    assert steep["angle_start_deg"] > 35.0
    assert steep["angle_end_deg"] < 30.0 and steep["crest_moved_d"] > 3.0
    assert abs(gentle["angle_end_deg"] - gentle["angle_start_deg"]) < 1.0
    assert gentle["max_moved_d"] < 0.5


@pytest.mark.full
def test_the_barrier_feels_the_flow_as_its_momentum_flux(tmp_path):
    path = run_scene(tmp_path, "barrier_impact", "--set", "time.tb_end=3.0")
    with h5py.File(path, "r") as f:
        ds = f["diagnostics/force/barrier"]
        assert ds.attrs["units"] == "N/m" and ds.shape[1] == 2
        rec = read_diagnostics(f)
    early = rec["tb"] < 0.5
    assert np.all(rec["force/barrier"][early] == 0.0)      # nothing has reached it yet
    r = barrier_force.analyse(path, "barrier", 0.02)
    assert r["peak_smooth_tb"] > 1.0 and r["end_N_per_m"] > 0.0
    # the peak (averaged over 0.1 t_b) against rho0 h u^2 of the incoming flow: 1.5 here,
    # 1.14 at the scene's own d = 1.5 mm (docs/scenes.md)
    assert 0.5 < r["smooth_over_flux"] < 3.0
    import subprocess
    subprocess.run([sys.executable, "-m", "psph.plot", path, "--outdir", str(tmp_path)],
                   check=True, capture_output=True, cwd=ROOT)
    assert (tmp_path / "barrier_impact-forces.png").exists()


@pytest.mark.full
def test_the_chute_flow_passes_its_gate_and_reaches_the_obstacle(tmp_path):
    path = run_scene(tmp_path, "chute_obstacle", "--set", "time.tb_end=8.0")
    with h5py.File(path, "r") as f:
        rec = read_diagnostics(f)
        cfg = load(os.path.join(ROOT, "run", "chute_obstacle.toml"), ["sph.d=3e-3"])
        low = outside_level(cfg)
        for name in complete_snapshots(f):
            g = f["snapshots"][name]
            y = g["x"][:][g["kind"][:] == 0, 1]
            assert y.min() > low
    after = rec["tb"] > 0.5 + 1e-9
    assert np.all(rec["force/gate"][after] == 0.0) and np.any(rec["force/gate"][~after] != 0)
    assert rec["force/obstacle"][:, 0].max() > 0.0
    assert rec["outflow"][-1] == 0


@pytest.mark.full
def test_a_steep_bank_of_a_rougher_sand_stands(tmp_path):
    # the same 40 deg bank with a friction of its own, mu_s = 1.0 (45 deg): it stands, beside
    # the failure of test_a_bank_steeper_than_phi_fails_and_a_flatter_one_stands; and the run
    # restarts bitwise with the particles' materials
    import shutil
    from test_io import assert_same_run
    text = open(os.path.join(ROOT, "run", "slope_failure.toml")).read()
    text = text.replace('name = "steep"\nshape = "polygon"',
                        'name = "steep"\nshape = "polygon"\nmaterial = {mu_s = 1.0, mu_2 = 1.3}')
    scene = tmp_path / "rough.toml"
    scene.write_text(text)
    out = tmp_path / "rough.h5"
    r = psph(str(scene), "--output", str(out), *COARSE, "--set", "time.tb_end=6.0",
             "--set", "output.snapshot_every_tb=1.5")
    assert r.returncode == 0, r.stderr
    steep, gentle = slope_failure.analyse(str(out))
    assert steep["max_moved_d"] < 0.5 and gentle["max_moved_d"] < 0.5
    copy = tmp_path / "restarted.h5"
    shutil.copy(out, copy)
    r = psph("--quiet", "--restart", str(copy), "--snapshot", "2")
    assert r.returncode == 0, r.stderr
    assert_same_run(out, copy)
