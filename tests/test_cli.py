"""Command line: help, one-line errors with non-zero exit (every rank), a short run."""
import os
import shutil
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TINY = ["--set", "sph.d=2.5e-3", "--set", "sph.cs=20.0", "--set", "time.tb_end=0.1",
        "--set", "output.snapshot_every_tb=0.05"]
MPIRUN = shutil.which("mpirun")


def psph(*args, timeout=300, mpi=0):
    cmd = [sys.executable, "-m", "psph", *args]
    if mpi:
        cmd = [MPIRUN, "-n", str(mpi), *cmd]
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout)


def test_help():
    r = psph("--help")
    assert r.returncode == 0 and "--set" in r.stdout and "SCENE" in r.stdout.upper()


@pytest.mark.parametrize("args, words", [
    (["--set", "sph.bogus=1"], "unknown key sph.bogus"),
    (["--set", "material.phi_deg=120"], "material.phi_deg = 120"),
    (["missing.toml"], "missing.toml: no such scene file"),
])
def test_bad_input_one_line_nonzero(args, words):
    r = psph(*args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and lines[0].startswith("psph: error:")


def test_existing_output_is_not_overwritten(tmp_path):
    out = tmp_path / "run.h5"
    out.write_bytes(b"precious")
    r = psph(*TINY, "--output", str(out))
    assert r.returncode == 2 and "output exists" in r.stderr
    assert out.read_bytes() == b"precious"


def test_short_run_writes_the_layout(tmp_path):
    out = tmp_path / "run.h5"
    r = psph(*TINY, "--output", str(out))
    assert r.returncode == 0, r.stderr
    # t_b 0.1: the column is still collapsing, and the summary says so
    assert "psph: done at t_b 0.100, still moving" in r.stdout
    assert "extent (still moving) of the column, from the wall's foot: runout" in r.stdout
    with h5py.File(out, "r") as f:
        assert "[sph]" in f.attrs["config"] and f.attrs["psph_version"]
        assert 0 < f.attrs["deposit_front"] and 0 < f.attrs["deposit_top"]
        assert f.attrs["wall_hits"] >= 0
        snaps = sorted(f["snapshots"])
        assert snaps[0] == "000000" and len(snaps) >= 3
        g = f["snapshots"][snaps[-1]]
        n = g["id"].shape[0]
        for name, shape, dtype in [("id", (n,), np.int64), ("kind", (n,), np.int8),
                                   ("x", (n, 2), np.float64), ("v", (n, 2), np.float64),
                                   ("rho", (n,), np.float64), ("p", (n,), np.float64),
                                   ("s", (n, 3), np.float64)]:
            assert g[name].shape == shape and g[name].dtype == dtype
        assert g.attrs["tb"] == pytest.approx(0.1, abs=0.01) and g.attrs["step"] > 0
        assert sorted(g["id"][:]) == list(range(n))
        from psph.io import diagnostic_names
        lengths = {f["diagnostics"][k].shape[0] for k in diagnostic_names(f)}
        assert len(lengths) == 1 and lengths == {f["diagnostics"].attrs["records"]} and \
            lengths.pop() > 2
        for k in ["step", "time", "tb", "Ek", "Ep", "runout", "height", "max_speed", "dt"]:
            assert k in f["diagnostics"]
        ep = f["diagnostics/Ep"][:]
        assert ep[0] == pytest.approx(1.0) and ep[-1] < 1.0


def test_a_key_the_physics_does_not_use_is_reported_once_and_the_run_goes_on(tmp_path):
    out = tmp_path / "dp.h5"
    r = psph("--set", "material.model=\"drucker_prager\"", "--set", "material.c0=0.2",
             "--set", "time.max_steps=10", "--output", str(out))
    assert r.returncode == 0, r.stderr
    warnings = [ln for ln in r.stderr.splitlines() if "warning" in ln]
    assert len(warnings) == 1 and "material.c0" in warnings[0] and "hypoplastic" in warnings[0]
    assert "stress model drucker_prager" in r.stdout and out.exists()


@pytest.mark.skipif(MPIRUN is None, reason="no mpirun")
def test_bad_input_under_mpi_ends_every_rank():
    t0 = time.time()
    r = psph("--set", "sph.cs=-1", mpi=2, timeout=120)
    assert r.returncode != 0 and time.time() - t0 < 60
    assert r.stderr.count("psph: error:") == 1


@pytest.mark.skipif(MPIRUN is None, reason="no mpirun")
def test_uncaught_error_on_one_rank_aborts_all():
    code = ("import time\n"
            "from psph.decomposition import Distributor, install_abort_hook\n"
            "d = Distributor(); install_abort_hook(d)\n"
            "if d.rank == 1:\n    raise RuntimeError('boom on rank 1')\n"
            "d.comm.Barrier()\n")
    t0 = time.time()
    r = subprocess.run([MPIRUN, "-n", "2", sys.executable, "-c", code], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode != 0
    assert time.time() - t0 < 30
    assert "boom on rank 1" in r.stderr


def test_deposit_at_the_floor_end_is_reported(tmp_path):
    # a floor no longer than the column: the deposit's runout is capped at its end, which the
    # run says on stderr; on the automatic floor it does not
    r = psph(*TINY, "--set", "scene.floor_length=0.1", "--output", str(tmp_path / "a.h5"))
    assert r.returncode == 0, r.stderr
    assert "warning: the deposit reaches the floor's end" in r.stderr
    r = psph(*TINY, "--output", str(tmp_path / "b.h5"))
    assert r.returncode == 0 and "warning" not in r.stderr


def test_version():
    from psph import __version__
    r = psph("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"psph {__version__}"


@pytest.mark.parametrize("key, hint", [("sph.sc=30", "did you mean sph.cs?"),
                                       ("time.tb_edn=2", "did you mean time.tb_end?"),
                                       ("sph.phi_deg=30", "did you mean material.phi_deg?"),
                                       ("materal.mu_s=0.4", "did you mean material?")])
def test_a_misspelt_key_gets_did_you_mean(key, hint):
    r = psph("--set", key)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and hint in lines[0], r.stderr


def test_set_without_equals_is_named():
    r = psph("--set", "sph.d", "3e-3")
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1
    assert "--set 'sph.d': expected section.key=value with an '='" in lines[0]
    assert "write --set sph.d=VALUE" in lines[0]


def test_quiet_hides_progress_but_not_the_summary(tmp_path):
    r = psph(*TINY, "--quiet", "--output", str(tmp_path / "q.h5"))
    assert r.returncode == 0, r.stderr
    assert "particle-steps/s  ETA" not in r.stdout and "granular +" not in r.stdout
    assert r.stdout.startswith("psph: done at t_b 0.100") and "runout" in r.stdout


def test_a_stop_before_rest_says_so(tmp_path):
    out = tmp_path / "cut.h5"
    r = psph(*TINY, "--set", "time.max_steps=40", "--set", "time.tb_end=1",
             "--output", str(out))
    assert r.returncode == 0, r.stderr
    assert "still moving" in r.stdout and "extent (still moving)" in r.stdout
    assert "deposit of" not in r.stdout
    with h5py.File(out, "r") as f:
        assert f.attrs["ek_over_peak"] > 1e-3


def test_a_restart_file_that_does_not_open_is_named(tmp_path):
    bad = tmp_path / "not_a_run.h5"
    bad.write_bytes(b"not hdf5 at all")
    r = psph("--restart", str(bad))
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and str(bad) in lines[0]
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["x"] = 1
    r = psph("--restart", str(other))
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and str(other) in lines[0]
    assert "not a psph output file" in lines[0]


def test_docs_help_and_check():
    r = subprocess.run([sys.executable, "-m", "psph.docs", "--help"], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 0 and "--check" in r.stdout
    r = subprocess.run([sys.executable, "-m", "psph.docs", "--check"], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout


def test_docs_check_names_a_stale_page(tmp_path):
    from psph import docs
    (tmp_path / "docs").mkdir()
    docs.write(str(tmp_path))
    assert docs.main(["--check", "--root", str(tmp_path)]) == 0
    (tmp_path / "docs" / "output.md").write_text("old\n")
    assert docs.stale(str(tmp_path)) == ["docs/output.md"]
    assert docs.main(["--check", "--root", str(tmp_path)]) == 1
    assert (tmp_path / "docs" / "output.md").read_text() == "old\n"
