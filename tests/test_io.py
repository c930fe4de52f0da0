"""Output: identical files on 1 and 2 ranks, exact restart, crash safety, XDMF."""
import os
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

from psph.io import diagnostic_names

from test_cli import MPIRUN, ROOT, psph

SCENE = ["--quiet", "--set", "sph.d=2.5e-3", "--set", "sph.cs=20.0", "--set", "time.tb_end=0.3",
         "--set", "output.snapshot_every_tb=0.1"]
needs_mpi = pytest.mark.skipif(MPIRUN is None, reason="no mpirun")


def snapshots(path):
    """{name: {field: array sorted by id}} and the diagnostics of a run file."""
    out = {}
    with h5py.File(path, "r") as f:
        for name in sorted(f["snapshots"]):
            g = f["snapshots"][name]
            assert g.attrs["complete"]
            order = np.argsort(g["id"][:])
            out[name] = {k: g[k][:][order] for k in g if k != "rank"}
            out[name]["attrs"] = (g.attrs["step"], g.attrs["time"])
        diag = {k: f["diagnostics"][k][:] for k in diagnostic_names(f)}
    return out, diag


def assert_same_run(a, b, diagnostics=True):
    sa, da = snapshots(a)
    sb, db = snapshots(b)
    assert list(sa) == list(sb) and len(sa) >= 4
    for name in sa:
        assert sa[name]["attrs"] == sb[name]["attrs"]
        for k in sa[name]:
            if k != "attrs":
                assert np.array_equal(sa[name][k], sb[name][k]), f"{name}/{k}"
    if diagnostics:
        for k in ("step", "time", "runout", "height", "max_speed"):
            assert np.array_equal(da[k], db[k]), k


@pytest.fixture(scope="module")
def serial_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("io") / "serial.h5"
    r = psph(*SCENE, "--output", str(path))
    assert r.returncode == 0, r.stderr
    return path


@needs_mpi
def test_one_and_two_ranks_write_identical_snapshots(serial_run, tmp_path):
    two = tmp_path / "two.h5"
    r = psph(*SCENE, "--output", str(two), mpi=2)
    assert r.returncode == 0, r.stderr
    assert_same_run(serial_run, two, diagnostics=False)
    with h5py.File(two, "r") as f:
        g = f["snapshots"][sorted(f["snapshots"])[-1]]
        assert set(np.unique(g["rank"][:])) == {0, 1} and f.attrs["n_ranks"] == 2


def test_restart_in_place_is_bitwise(serial_run, tmp_path):
    copy = tmp_path / "restarted.h5"
    shutil.copy(serial_run, copy)
    r = psph("--quiet", "--restart", str(copy), "--snapshot", "1")
    assert r.returncode == 0, r.stderr
    assert_same_run(serial_run, copy)


def break_header(path, name):
    """Zero the object header of snapshot ``name``: the state a kill leaves when a link
    reaches the disk ahead of the group it names (HDF5 then cannot open or unlink it)."""
    with h5py.File(path, "r") as f:
        addr = h5py.h5o.get_info(f["snapshots"][name].id).addr
    with open(path, "r+b") as fh:
        fh.seek(addr)
        fh.write(bytes(64))


def test_a_snapshot_a_kill_left_unreadable_is_skipped_and_the_restart_goes_on(serial_run,
                                                                               tmp_path):
    from psph.io import complete_snapshots, read_snapshot
    copy = tmp_path / "broken.h5"
    shutil.copy(serial_run, copy)
    with h5py.File(copy, "r") as f:
        names = sorted(f["snapshots"])
    break_header(copy, names[-1])
    with h5py.File(copy, "r") as f:
        with pytest.raises(KeyError):
            f["snapshots"][names[-1]]
        assert complete_snapshots(f) == names[:-1]
    assert read_snapshot(str(copy))["name"] == names[-2]
    r = psph("--restart", str(copy))          # from the last readable snapshot
    assert r.returncode == 0, r.stderr
    assert f"snapshot {names[-1]} of {copy} was left unreadable" in r.stdout
    sa, da = snapshots(serial_run)
    with h5py.File(copy, "r") as f:
        got = complete_snapshots(f)
        assert got == names[:-1] + [f"{int(names[-1]) + 1:06d}"]   # numbered past the broken
        g = f["snapshots"][got[-1]]
        order = np.argsort(g["id"][:])
        for k in sa[names[-1]]:
            if k != "attrs":
                assert np.array_equal(g[k][:][order], sa[names[-1]][k]), k
        db = {k: f["diagnostics"][k][:] for k in diagnostic_names(f)}
    for k in ("step", "time", "runout", "height", "max_speed"):
        assert np.array_equal(da[k], db[k]), k
    with open(str(copy).replace(".h5", ".xdmf")) as fh:
        grids = [e.get("Name") for e in ET.fromstring(fh.read()).findall("./Domain/Grid/Grid")]
    assert grids == got


def test_snapshots_are_numbered_past_every_name_in_use():
    from psph.io import next_snapshot_number
    assert next_snapshot_number([]) == 0
    assert next_snapshot_number(["000000", "000001", "000003"]) == 4


@needs_mpi
def test_restart_on_two_ranks_into_a_new_file_is_bitwise(serial_run, tmp_path):
    new = tmp_path / "cont.h5"
    r = psph("--quiet", "--restart", str(serial_run), "--snapshot", "2", "--output", str(new),
             mpi=2)
    assert r.returncode == 0, r.stderr
    sa, _ = snapshots(serial_run)
    sb, _ = snapshots(new)
    names = sorted(sa)
    assert len(sb) == 2     # the restart snapshot and the one after it
    for na, nb in zip(names[2:], sorted(sb)):
        for k in sa[na]:
            if k != "attrs":
                assert np.array_equal(sa[na][k], sb[nb][k]), f"{na}/{k}"


@pytest.mark.parametrize("sets, state", [
    # deviator and dilatancy strain e_d are state: a restart must continue them exactly
    (["material.model=\"drucker_prager\"", "material.phi_deg=19.8", "material.psi_deg=10.0"],
     "ed"),
    # D32-D34: the full-stress scheme's state is the paper's (x, v, rho on both levels, s); its
    # walls' pressure and the dissipation's rates are recomputed each step
    (["sph.scheme=full_stress"], "s"),
    # D33 across the walls reads the walls' deviator of the step before: a restart carries it
    (["sph.scheme=full_stress", "sph.deviator_dissipation_walls=true"], "s"),
    # the paper's scheme (the default is the full-stress scheme)
    (["sph.scheme=paper"], "s")])
def test_restart_keeps_the_stress_state(tmp_path, sets, state):
    ref = tmp_path / "ref.h5"
    r = psph(*SCENE, *(a for o in sets for a in ("--set", o)), "--output", str(ref))
    assert r.returncode == 0, r.stderr
    copy = tmp_path / "ref-restarted.h5"
    shutil.copy(ref, copy)
    r = psph("--quiet", "--restart", str(copy), "--snapshot", "1")
    assert r.returncode == 0, r.stderr
    assert_same_run(ref, copy)
    sa, _ = snapshots(ref)
    assert np.abs(sa[sorted(sa)[-1]][state]).max() > 0.0


def test_restart_refuses_physics_changes(serial_run):
    r = psph("--restart", str(serial_run), "--set", "sph.cs=40")
    assert r.returncode == 2 and "only time, output, parallel" in r.stderr


def test_xdmf_points_at_datasets_of_matching_shape(serial_run):
    xdmf = str(serial_run).replace(".h5", ".xdmf")
    root = ET.parse(xdmf).getroot()
    steps = root.findall("./Domain/Grid/Grid")
    with h5py.File(serial_run, "r") as f:
        assert len(steps) == len(f["snapshots"])
        for step in steps:
            g = f["snapshots"][step.get("Name")]
            assert step.get("CollectionType") == "Spatial"
            # the time in seconds, t_b beside it
            assert float(step.find("Time").get("Value")) == g.attrs["time"]
            kinds = g["kind"][:]
            ng = int(g.attrs["n_granular"])
            assert (kinds[:ng] == 0).all() and (kinds[ng:] == 1).all()
            grids = step.findall("Grid")
            assert [e.get("Name") for e in grids] == ["granular", "boundary"]
            for grid, n in zip(grids, (ng, len(kinds) - ng)):
                assert int(grid.find("Topology").get("NumberOfElements")) == n
                assert grid.find("Topology").get("TopologyType") == "Polyvertex"
                attrs = {a.get("Name"): a for a in grid.findall("Attribute")}
                # the default test scene's Maxwell model holds no dilatancy strain
                assert {"id", "kind", "rank", "rho", "p", "sxx", "syy", "sxy", "velocity",
                        "stress", "speed", "tb", "time_s"} <= set(attrs)
                assert "ed" not in attrs and "vx" not in attrs
                assert attrs["velocity"].get("AttributeType") == "Vector"
                assert attrs["stress"].get("AttributeType") == "Tensor"
                for slab in grid.iter("DataItem"):
                    if slab.get("ItemType") != "HyperSlab":
                        continue
                    sel, data = slab.findall("DataItem")
                    fname, dset = data.text.strip().split(":")
                    assert fname == os.path.basename(serial_run)
                    whole = tuple(int(v) for v in data.get("Dimensions").split())
                    assert f[dset].shape == whole
                    start, stride, count = np.array(sel.text.split(), int).reshape(3, -1)
                    assert count[0] == n and start[0] + count[0] <= whole[0]
                    assert tuple(int(v) for v in slab.get("Dimensions").split())[0] == n


def completed_snapshots(xdmf):
    """Snapshots announced by the XDMF file, which is replaced atomically after each one."""
    try:
        with open(xdmf) as fh:
            return fh.read().count("<Grid Name=\"0")
    except FileNotFoundError:
        return 0


@pytest.mark.parametrize("ranks, wait_for, extra", [
    (1, 2, 0.0), (1, 3, 0.7), pytest.param(2, 2, 0.3, marks=pytest.mark.full)])
def test_sigkill_leaves_a_readable_file(tmp_path, ranks, wait_for, extra):
    if ranks > 1 and MPIRUN is None:
        pytest.skip("no mpirun")
    path = tmp_path / "killed.h5"
    cmd = [sys.executable, "-m", "psph", "--quiet", "--set", "sph.d=2.5e-3", "--set",
           "sph.cs=20.0", "--set", "time.tb_end=100", "--set", "output.snapshot_every_tb=0.02",
           "--output", str(path)]
    if ranks > 1:
        cmd = [MPIRUN, "-n", str(ranks), *cmd]
    proc = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    xdmf = str(path).replace(".h5", ".xdmf")
    t0 = time.time()
    while completed_snapshots(xdmf) < wait_for and time.time() - t0 < 300:
        assert proc.poll() is None, "the run ended early"
        time.sleep(0.05)
    time.sleep(extra)            # kill at different moments of the step loop
    seen = completed_snapshots(xdmf)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert seen >= wait_for
    from psph.io import complete_snapshots
    with h5py.File(path, "r") as f:
        names = complete_snapshots(f)
        assert len(names) >= seen      # every snapshot completed before the kill is there
        assert len(f["snapshots"]) - len(names) <= 1   # at most the one being written
        n = None
        for name in names:
            g = f["snapshots"][name]
            ids = np.sort(g["id"][:])
            n = n or len(ids)
            assert np.array_equal(ids, np.arange(n)), name
            assert np.isfinite(g["x"][:]).all()
        # the diagnostics written whole are there, at least one per completed snapshot; a kill
        # during an append may leave the datasets longer, never shorter, than the count
        from psph.io import read_diagnostics
        records = f["diagnostics"].attrs["records"]
        assert all(f["diagnostics"][k].shape[0] >= records for k in diagnostic_names(f))
        diag = read_diagnostics(f)
        assert {len(v) for v in diag.values()} == {records} and records >= len(names)
        assert np.all(np.diff(diag["step"]) > 0)


@pytest.mark.parametrize("psi, has_ed", [(0.0, False), (10.0, True)])
def test_snapshots_hold_only_the_fields_the_physics_needs(tmp_path, psi, has_ed):
    # Drucker-Prager without dilatancy needs no e_d: it is not written (nor held, nor sent:
    # tests/test_particles.py, tests/test_mpi_decomposition.py)
    out = tmp_path / "dp.h5"
    r = psph(*SCENE, "--set", "material.model=\"drucker_prager\"", "--set",
             f"material.psi_deg={psi}", "--set", "time.tb_end=0.1", "--output", str(out))
    assert r.returncode == 0, r.stderr
    with h5py.File(out, "r") as f:
        for name in f["snapshots"]:
            g = f["snapshots"][name]
            assert ("ed" in g) == has_ed
            assert {"id", "kind", "rank", "x", "v", "vp", "rho", "rhop", "p", "s", "m"} <= set(g)
    with open(str(out).replace(".h5", ".xdmf")) as fh:
        assert ('Name="ed"' in fh.read()) == has_ed


@pytest.fixture
def small_disk(tmp_path):
    """A 3 MB tmpfs (mounting needs root: skipped elsewhere), unmounted afterwards."""
    where = tmp_path / "disk"
    where.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", str(where)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here ({r.stderr.strip() or 'not root'})")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], capture_output=True)


@needs_mpi
def test_a_full_disk_stops_every_rank_with_one_line(small_disk, tmp_path):
    out = small_disk / "run.h5"
    r = psph("--quiet", "--set", "sph.d=2.5e-3", "--set", "sph.cs=20.0", "--set",
             "time.tb_end=2.0", "--set", "output.snapshot_every_tb=0.05", "--output", str(out),
             mpi=2, timeout=300)
    assert r.returncode == 4, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr
    line = lines[0]
    assert line.startswith(f"psph: error: writing {out}: no space left on the device")
    last = line.split("the last complete snapshot ")[1].split()[0]
    # the snapshots already written are whole, the one named is the last, and it restarts
    copy = tmp_path / "copy.h5"
    shutil.copy(out, copy)
    with h5py.File(copy, "r") as f:
        from psph.io import complete_snapshots
        names = complete_snapshots(f)
        assert names[-1] == last and len(names) >= 3 and names == sorted(f["snapshots"])
        tb = float(f["snapshots"][last].attrs["tb"])
    r = psph("--quiet", "--restart", str(copy), "--set", f"time.tb_end={tb + 0.1}", mpi=2)
    assert r.returncode == 0, r.stderr
    assert "psph: done at t_b" in r.stdout

