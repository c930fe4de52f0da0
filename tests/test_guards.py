"""Run-time guards: each trips on what it names and on nothing else; a run made to trip one
stops within one diagnostics interval with one line, exit status 3, and a file that opens."""
import math

import h5py
import pytest

from psph import guards
from psph.config import load

from test_cli import MPIRUN, psph

OK = {"Ep": 0.8, "Ek": 0.05, "max_speed": 0.4, "dt": 1e-5}


@pytest.mark.parametrize("change, name", [
    ({}, None),
    ({"max_speed": math.nan}, "non-finite state"),
    ({"Ep": math.inf}, "non-finite state"),
    ({"Ep": 1.05, "Ek": 0.1}, None),              # 1.10 exactly at the threshold: not above
    ({"Ep": 1.05, "Ek": 0.12}, "energy rise"),
    ({"Ep": 0.2, "Ek": 1.9}, "energy rise"),       # kinetic energy from nowhere
    ({"dt": 1e-9}, "time-step collapse"),
])
def test_check_names_the_guard(change, name):
    cfg = load(None, [])
    got = guards.check({**OK, **change}, cfg, dt_rest=2e-5)
    assert (got[0] if got else None) == name
    if got:
        assert "\n" not in got[1]


def test_a_scene_relaxes_a_guard_but_cannot_silence_it():
    cfg = load(None, ["guards.energy_rise=1.0"])
    assert guards.check({**OK, "Ep": 1.5, "Ek": 0.5}, cfg, 2e-5) is None
    assert guards.check({**OK, "Ep": 2.5}, cfg, 2e-5)[0] == "energy rise"
    for bad in ("guards.energy_rise=0", "guards.energy_rise=1e9", "guards.dt_floor=0"):
        with pytest.raises(Exception, match="guards"):
            load(None, [bad])


@pytest.mark.parametrize("ranks", [1, 2])
def test_an_unstable_courant_number_trips_the_energy_guard(tmp_path, ranks):
    # sph.cfl = 0.9 blows the small column up (E_p 7 times its start): the energy guard
    # names it within one diagnostics interval instead of a run that ends "done"
    if ranks > 1 and MPIRUN is None:
        pytest.skip("no mpirun")
    out = tmp_path / "unstable.h5"
    r = psph("--quiet", "--set", "sph.d=2.5e-3", "--set", "sph.cs=20.0", "--set",
             "sph.cfl=0.9", "--set", "time.tb_end=4", "--set", "time.diag_every=50",
             "--output", str(out), mpi=ranks)
    assert r.returncode == 3
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("psph: error:")]
    assert len(lines) == 1 and "guard 'energy rise'" in lines[0]
    assert "step" in lines[0] and "t_b" in lines[0] and "particle id" in lines[0]
    step = int(lines[0].split(" at step ")[1].split()[0])
    assert step % 50 == 0 and step <= 200
    with h5py.File(out, "r") as f:
        last = f["snapshots"][sorted(f["snapshots"])[-1]]
        assert last.attrs["guard"] == "energy rise" and last.attrs["complete"]
        assert last.attrs["step"] == step
