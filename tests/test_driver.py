"""Graceful stops: SIGTERM / SIGINT and the wall-time limit leave a complete, restartable
snapshot and exit 143 (130), on one and two ranks; the restart ends bitwise as if never
stopped."""
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from test_cli import MPIRUN, ROOT, psph
from test_io import completed_snapshots

RUN = ["--quiet", "--set", "sph.d=2.5e-3", "--set", "sph.cs=20.0", "--set",
       "output.snapshot_every_tb=0.1"]


def last_state(path):
    """The last complete snapshot's arrays sorted by id, and its step and time."""
    from psph.io import complete_snapshots
    with h5py.File(path, "r") as f:
        g = f["snapshots"][complete_snapshots(f)[-1]]
        order = np.argsort(g["id"][:])
        return {k: g[k][:][order] for k in g if k != "rank"}, (g.attrs["step"], g.attrs["time"])


def ranks_of(root):
    """Pids of the Python processes (the ranks) descending from process ``root``."""
    parent, argv0 = {}, {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as fh:
                parent[int(d)] = int(fh.read().rsplit(")", 1)[1].split()[1])
            with open(f"/proc/{d}/cmdline", "rb") as fh:
                argv0[int(d)] = fh.read().split(b"\0")[0].decode()
        except (OSError, IndexError, ValueError):
            continue

    def descends(pid):
        while pid in parent and pid > 1:
            pid = parent[pid]
            if pid == root:
                return True
        return False
    exe = os.path.realpath(sys.executable)
    return sorted(pid for pid, a in argv0.items()
                  if a and descends(pid) and os.path.realpath(a) == exe)


def start(path, ranks, tb_end, sig_after=None, extra=()):
    cmd = [sys.executable, "-m", "psph", *RUN, "--set", f"time.tb_end={tb_end}",
           "--output", str(path), *extra]
    if ranks > 1:
        cmd = [MPIRUN, "-n", str(ranks), *cmd]
    return subprocess.Popen(cmd, cwd=ROOT, start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("ranks, sig, status", [
    (1, signal.SIGINT, 130),
    pytest.param(2, signal.SIGTERM, 143, marks=pytest.mark.full)])
def test_a_signal_stops_every_rank_with_a_restartable_snapshot(tmp_path, ranks, sig, status):
    if ranks > 1 and MPIRUN is None:
        pytest.skip("no mpirun")
    ref = tmp_path / "ref.h5"
    r = psph(*RUN, "--set", "time.tb_end=0.5", "--output", str(ref), mpi=ranks)
    assert r.returncode == 0, r.stderr
    cut = tmp_path / "cut.h5"
    proc = start(cut, ranks, 0.5)
    xdmf = str(cut).replace(".h5", ".xdmf")
    t0 = time.time()
    while completed_snapshots(xdmf) < 3 and time.time() - t0 < 120:
        assert proc.poll() is None, "the run ended early"
        time.sleep(0.02)
    # one rank alone gets the signal (mpirun's own exit status after it is itself signalled
    # is MPICH's to decide); the others learn of it through the step's reduction
    pids = [proc.pid] if ranks == 1 else ranks_of(proc.pid)
    assert len(pids) == ranks
    os.kill(pids[-1], sig)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == status, err
    assert "stopped by" in err and "restartable" in err
    stop_state, (stop_step, _) = last_state(cut)
    _, (end_step, _) = last_state(ref)
    assert 0 < stop_step < end_step                  # it stopped in the middle
    from psph.io import complete_snapshots
    with h5py.File(cut, "r") as f:
        assert len(complete_snapshots(f)) == len(f["snapshots"])   # all complete
    r = psph("--quiet", "--restart", str(cut), mpi=ranks)
    assert r.returncode == 0, r.stderr
    a, sa = last_state(ref)
    b, sb = last_state(cut)
    assert sa == sb
    for k in a:
        assert np.array_equal(a[k], b[k]), k


def test_the_walltime_limit_stops_the_run_restartably(tmp_path):
    path = tmp_path / "wall.h5"
    t0 = time.time()
    proc = start(path, 1, 100.0, extra=("--walltime", "0:00:04"))
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert "wall-time limit" in err and time.time() - t0 < 60
    state, (step, _) = last_state(path)
    assert step > 0 and np.isfinite(state["x"]).all()


@pytest.mark.parametrize("text", ["1", "0:00", "1:60", "a:10", "1:00:99"])
def test_a_bad_walltime_is_one_line(text):
    r = psph("--walltime", text, "--set", "time.max_steps=1")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "--walltime" in lines[0]
