"""Run-time guards: each trips on what it names and on nothing else; a run made to trip one
stops within one diagnostics interval with one line, exit status 3, and a file that opens."""
import math

import h5py
import numpy as np
import pytest

from psph import guards
from psph.cli import DEFAULT_SCENE
from psph.config import load
from psph.diagnostics import outside_level
from psph.io import read_diagnostics
from psph.physics import Physics

from test_cli import MPIRUN, psph

OK = {"Ep": 0.8, "Ek": 0.05, "max_speed": 0.4, "dt": 1e-5, "rho_max": 1.02, "in_walls": 0,
      "outside": 0}
N = 1000


@pytest.mark.parametrize("change, name", [
    ({}, None),
    ({"max_speed": math.nan}, "non-finite state"),
    ({"Ep": math.inf}, "non-finite state"),
    ({"Ep": 1.05, "Ek": 0.1}, None),              # 1.10 exactly at the threshold: not above
    ({"Ep": 1.05, "Ek": 0.12}, "energy rise"),
    ({"Ep": 0.2, "Ek": 1.9}, "energy rise"),       # kinetic energy from nowhere
    ({"dt": 1e-9}, "time-step collapse"),
    ({"rho_max": 1.49}, None),
    ({"rho_max": 1.51}, "density blow-up"),
    ({"rho_max": math.nan}, "non-finite state"),
    ({"in_walls": 1}, "grain inside a wall"),
    ({"outside": 1}, "material left the domain"),
    # the specific diagnosis is named, not the energy rise it ends in
    ({"outside": 3, "Ep": 0.2, "Ek": 1.9}, "material left the domain"),
    ({"dt": 1e-9, "Ek": 1.9}, "time-step collapse"),
])
def test_check_names_the_guard(change, name):
    cfg = load(None, [])
    got = guards.check({**OK, **change}, cfg, dt_rest=2e-5, n_granular=N)
    assert (got[0] if got else None) == name
    if got:
        assert "\n" not in got[1]


def test_a_scene_relaxes_a_guard_but_cannot_silence_it():
    cfg = load(None, ["guards.energy_rise=1.0", "guards.outside=0.01"])
    assert guards.check({**OK, "Ep": 1.5, "Ek": 0.5}, cfg, 2e-5, N) is None
    assert guards.check({**OK, "Ep": 2.5}, cfg, 2e-5, N)[0] == "energy rise"
    assert guards.check({**OK, "outside": 10}, cfg, 2e-5, N) is None
    assert guards.check({**OK, "outside": 11}, cfg, 2e-5, N)[0] == "material left the domain"
    for bad in ("guards.energy_rise=0", "guards.energy_rise=1e9", "guards.dt_floor=0",
                "guards.outside=1", "guards.in_walls=1.0", "guards.density_rise=0"):
        with pytest.raises(Exception, match="guards"):
            load(None, [bad])


def test_the_energy_guard_counts_a_thrown_columns_kinetic_energy():
    # a column released at u0 starts with E_p + E_k/2 = 1 + |u0|^2 M / (2 g sum m y0)
    cfg = load(None, ["scene.velocity_x=3.0", "scene.velocity_y=-4.0"])
    e0 = guards.initial_energy(cfg, m_granular=2.0, my0=0.5)
    assert e0 == pytest.approx(1.0 + 0.5 * 25.0 * 2.0 / (0.5 * 9.81))
    rec = {**OK, "Ep": 1.0, "Ek": 2.0 * (e0 - 1.0)}
    assert guards.check(rec, cfg, 2e-5, N, e0) is None
    assert guards.check(rec, cfg, 2e-5, N)[0] == "energy rise"


SMALL = ["sph.d=2.5e-3", "sph.cs=20.0", "time.tb_end=4", "time.diag_every=50"]

#: guard -> the settings that make the small column trip it (each a physical cause)
TRIGGERS = {
    # sph.cfl = 0.9, which the configuration accepts, blows the paper's column up (E_p 7
    # times its start): named within one diagnostics interval instead of a run that ends
    # "done" (the full-stress scheme runs this column to t_b 4 at 0.9 without tripping it)
    "energy rise": ['sph.scheme="paper"', "sph.cfl=0.9"],
    # a floor no longer than the column: grains run off its end and fall
    "material left the domain": ["scene.floor_length=0.1"],
    # thrown at the floor at 10 m/s, the walls left to the boundary particles alone
    "grain inside a wall": ["scene.wall_faces=false", "scene.velocity_y=-10.0"],
    # thrown at the floor at 10 m/s, half the sound speed: the weakly compressible scheme
    # breaks down
    "density blow-up": ["scene.velocity_y=-10.0"],
    # thrown along the floor at 25 m/s, faster than sound: the step falls to 0.50 of its
    # value at rest (the floor tightened from 10^-3 to 0.55 to make it trip at once)
    "time-step collapse": ["scene.velocity_x=25.0", "guards.dt_floor=0.55"],
}


def one_error_line(stderr):
    lines = [ln for ln in stderr.splitlines() if ln.startswith("psph: error:")]
    assert len(lines) == 1, stderr
    return lines[0]


@pytest.mark.parametrize("ranks", [1, pytest.param(2, marks=pytest.mark.full)])
@pytest.mark.parametrize("guard", list(TRIGGERS))
def test_a_run_made_to_trip_a_guard_stops_with_one_line(tmp_path, guard, ranks):
    if ranks > 1 and MPIRUN is None:
        pytest.skip("no mpirun")
    out = tmp_path / "tripped.h5"
    sets = [a for kv in SMALL + TRIGGERS[guard] for a in ("--set", kv)]
    r = psph("--quiet", *sets, "--output", str(out), mpi=ranks)
    assert r.returncode == 3, r.stderr
    line = one_error_line(r.stderr)
    assert f"guard '{guard}'" in line
    assert "step" in line and "t_b" in line and "particle id" in line
    step = int(line.split(" at step ")[1].split()[0])
    # stopped at the first diagnostics record after it tripped: a multiple of diag_every
    assert step % 50 == 0
    pid = int(line.split("particle id ")[1].split()[0])
    with h5py.File(out, "r") as f:
        last = f["snapshots"][sorted(f["snapshots"])[-1]]
        assert last.attrs["guard"] == guard and last.attrs["complete"]
        assert last.attrs["step"] == step
        # the particle named does break the guard in the last snapshot
        i = int(np.flatnonzero(last["id"][:] == pid)[0])
        x, rho = last["x"][i], last["rho"][i]
        cfg = load(None, SMALL + TRIGGERS[guard], data=DEFAULT_SCENE)
        if guard == "material left the domain":
            assert x[1] < outside_level(cfg)
        elif guard == "grain inside a wall":
            assert x[1] < -0.5 * cfg.sph.d
        elif guard == "density blow-up":
            assert rho > 1.5 * cfg.rho0
        # and it stopped at the first record after a step that trips a guard, not later
        recs = read_diagnostics(f)
        assert recs["step"][-1] == step
        n = int(np.count_nonzero(last["kind"][:] == 0))
        e0 = guards.initial_energy(cfg, float(last["m"][0]) * n, float(f.attrs["my0"]))
        rows = [{k: recs[k][j] for k in recs} for j in range(len(recs["step"]))]
        # the run's step at rest: its CFL speed is the fastest wave of its physics
        dt_rest = cfg.sph.cfl * cfg.sph.d / Physics(cfg).wave_speed()
        assert guards.check(rows[-1], cfg, dt_rest, n, e0)[0] == guard
        assert all(guards.check(r, cfg, dt_rest, n, e0) is None for r in rows[1:-1])


def poison_one_velocity(monkeypatch, at_step, pid):
    """Make Simulation.step set particle ``pid``'s velocity to NaN after step ``at_step``
    (on whichever rank owns it): a fault no scene produces on purpose."""
    from psph.integrator import Simulation
    step = Simulation.step

    def faulty(self):
        step(self)
        if self.step_count == at_step:
            own = np.flatnonzero(self.parts.owned("id") == pid)
            if len(own):
                self.parts.v[own[0]] = np.nan
    monkeypatch.setattr(Simulation, "step", faulty)


def nonfinite_run(monkeypatch, capsys, dist, path):
    from psph.driver import run
    poison_one_velocity(monkeypatch, at_step=150, pid=7)
    cfg = load(None, SMALL)
    summary = run(cfg, dist, path, quiet=True)
    assert summary["guard"] == "non-finite state"
    assert summary["final"]["step"] == 150      # the record right after the fault
    err = capsys.readouterr().err
    if dist.rank == 0:
        line = one_error_line(err)
        assert "guard 'non-finite state'" in line and "at step 150" in line
        assert "particle id 7 " in line
    else:
        assert "psph: error" not in err
    dist.barrier()
    with h5py.File(path, "r") as f:
        # no snapshot of a non-finite state: the file ends with the last good one
        snaps = sorted(f["snapshots"])
        assert all("guard" not in f["snapshots"][s].attrs for s in snaps)
        assert f["snapshots"][snaps[-1]].attrs["complete"]


def test_a_nonfinite_state_stops_the_run(monkeypatch, capsys, tmp_path):
    from conftest import serial_dist
    nonfinite_run(monkeypatch, capsys, serial_dist(), str(tmp_path / "nan.h5"))


@pytest.mark.mpi(min_size=2)
def test_a_nonfinite_state_stops_every_rank(monkeypatch, capsys, tmp_path):
    from mpi4py import MPI

    from psph.decomposition import Distributor
    dist = Distributor(MPI.COMM_WORLD)
    path = MPI.COMM_WORLD.bcast(str(tmp_path / "nan.h5"))
    nonfinite_run(monkeypatch, capsys, dist, path)
