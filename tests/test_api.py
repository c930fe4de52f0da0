"""The in-process API, psph.run: the default scene in one process, its result against the
file it wrote, an observer, bad input."""
import h5py
import numpy as np
import pytest

import psph
from psph.config import ConfigError
from psph.io import read_diagnostics


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    seen = []
    path = tmp_path_factory.mktemp("api") / "api.h5"
    result = psph.run(None, set={"sph.d": 4e-3, "time.tb_end": 1.0}, output=str(path),
                      observe=lambda view: seen.append((view.step, view.tb,
                                                        view.kinetic_energy())),
                      every=50)
    return result, seen, path


def test_the_default_scene_in_one_process(default_run):
    result, seen, path = default_run
    assert result.status == "done" and result.config.sph.d == 4e-3
    assert result.tb[-1] == pytest.approx(1.0, abs=0.01)
    with h5py.File(path, "r") as f:
        on_file = read_diagnostics(f)
    # the result's series are the file's, record for record
    assert np.array_equal(result.ek, on_file["Ek"]) and len(result.ek) > 5
    assert np.array_equal(result.ep, on_file["Ep"])
    assert set(result.forces) == {"floor", "left"} and result.forces["floor"].shape[1] == 2
    # the column collapses: E_k rises from zero, E_p falls
    assert result.ek[0] == 0.0 and result.ek.max() > 0 and result.ep[-1] < 1.0
    dep = result.deposit[0]
    assert dep["name"] == "column" and dep["rule"] == "foot" and dep["front"] > 0.1


def test_the_observer_is_called_every_k_steps(default_run):
    result, seen, _ = default_run
    steps = [s for s, _, _ in seen]
    assert len(steps) == result.summary["steps"] // 50
    assert steps == list(range(50, 50 * len(steps) + 1, 50))
    assert all(e >= 0 for *_, e in seen) and max(e for *_, e in seen) > 0
    assert np.all(np.diff([tb for _, tb, _ in seen]) > 0)


def test_snapshots_are_read_when_indexed(default_run):
    result, _, _ = default_run
    snaps = result.snapshots
    assert len(snaps) >= 3 and snaps.times_tb[0] == 0.0
    last = snaps[-1]
    assert last["x"].shape == (len(last["id"]), 2) and last["tb"] == snaps.times_tb[-1]
    assert "velocity" in last and last["velocity"].shape[1] == 3


def test_a_run_without_an_output_path_writes_a_temporary_file():
    result = psph.run({"sph": {"d": 4e-3, "cs": 60.0}, "time": {"tb_end": 0.05}})
    assert len(result.snapshots) >= 2 and result.path.endswith("run.h5")


def test_a_key_under_its_old_name_is_read_with_a_warning():
    with pytest.warns(FutureWarning, match="scene.contact_damping is now contact.damping"):
        result = psph.run({"sph": {"d": 4e-3}, "scene": {"contact_damping": 0.25},
                           "time": {"tb_end": 0.02}})
    assert result.config.contact.damping == 0.25


def test_bad_input_raises_before_any_work(tmp_path):
    with pytest.raises(ConfigError, match="did you mean sph.cs"):
        psph.run(None, set={"sph.sc": 30.0})
    with pytest.raises(ConfigError, match="expected a TOML file"):
        psph.run(42)


def test_the_example_of_docs_api_runs(tmp_path, monkeypatch):
    import os
    import re
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with open(os.path.join(root, "docs", "api.md")) as fh:
        blocks = re.findall(r"```python\n(.*?)```", fh.read(), re.S)
    assert blocks
    monkeypatch.chdir(tmp_path)
    scope = {}
    exec(compile("\n".join(blocks), "docs/api.md", "exec"), scope)
    assert scope["result"].status == "done" and scope["grains"].sum() > 100


@pytest.mark.mpi(min_size=2)
def test_psph_run_under_mpirun_gives_every_rank_the_one_rank_answer():
    from mpi4py import MPI
    comm = MPI.COMM_WORLD
    sets = {"sph.d": 4e-3, "time.tb_end": 0.3}
    result = psph.run(None, set=sets, comm=comm)
    assert result.status == "done" and result.rank == comm.rank
    series = comm.allgather(result.ek)
    assert all(np.array_equal(series[0], s) for s in series)
    with h5py.File(result.path, "r") as f:
        assert f.attrs["n_ranks"] == comm.size
    if comm.rank == 0:
        # the state is the same bits on any number of ranks; the diagnostics' sums over
        # ranks are the same to rounding
        alone = psph.run(None, set=sets, comm=MPI.COMM_SELF)
        assert np.allclose(alone.ek, result.ek, rtol=1e-12, atol=0)
        a, b = alone.snapshots[-1], result.snapshots[-1]
        oa, ob = np.argsort(a["id"]), np.argsort(b["id"])
        for k in ("x", "v", "rho", "s"):
            assert np.array_equal(a[k][oa], b[k][ob]), k
    comm.barrier()
