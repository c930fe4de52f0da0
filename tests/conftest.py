"""Shared helpers for the tests: small scenes and a serial distributor."""
import numpy as np
import pytest

from psph.config import load


@pytest.fixture
def small_cfg():
    """A coarse column: fast, still many particles per side.  The paper's scheme and its
    hypoplastic model, for which the tests that use it were sized (the schema's defaults are
    the full-stress scheme and mu(I))."""
    def make(*overrides):
        return load(None, ["sph.d=2.5e-3", "sph.cs=20.0", 'sph.scheme="paper"',
                           'material.model="hypoplastic"', *overrides])
    return make


def settled_wall_forces(sim, diag, names, tb_from=3.0, tb_to=4.5, every=250):
    """The recorded force per unit width on each wall of ``names``, one row a record, taken
    every ``every`` steps once the start-up oscillation has settled (t_b in (tb_from,
    tb_to]); a dict of (records, 2) arrays."""
    out = {name: [] for name in names}
    while sim.tb < tb_to:
        for _ in range(every):
            sim.step()
        if sim.tb > tb_from:
            rec = diag.record()
            for name in names:
                out[name].append(rec[f"force/{name}"])
    return {name: np.array(v) for name, v in out.items()}


def serial_dist():
    """A one-rank Distributor on COMM_SELF (works inside mpirun too)."""
    from mpi4py import MPI

    from psph.decomposition import Distributor
    return Distributor(MPI.COMM_SELF)


def lattice_cloud(nx=9, ny=9, d=1.0, lattice="hex", jitter=0.0, seed=0):
    """Lattice points with optional random jitter (fraction of d)."""
    from psph.scene import lattice_points
    pts = lattice_points(nx, ny, d, lattice)
    if jitter:
        pts = pts + np.random.default_rng(seed).uniform(-jitter, jitter, pts.shape) * d
    return pts


#: Relative nudges of Cs for an ensemble of a flow: a granular collapse or slide amplifies
#: rounding, so that one run's front, late E_k or slip scatters widely under a change of
#: Cs by 2e-5 (docs/validation.md, "One run is one draw"); such figures are tested as the
#: median or mean of three runs, never of one.
NUDGES = (-2e-5, 0.0, 2e-5)


def ensemble_cs(cs):
    """The sound speeds of an ensemble of three runs about ``cs``."""
    return [cs * (1.0 + e) for e in NUDGES]


def run_all(cmds, jobs=2, timeout=600, cwd=None):
    """Run the command lines ``cmds`` (lists) in ``cwd``, ``jobs`` at a time; return their
    CompletedProcess results (returncode, stdout, stderr) in order."""
    import subprocess
    out = [None] * len(cmds)
    live = []
    todo = list(enumerate(cmds))
    while todo or live:
        while todo and len(live) < jobs:
            k, cmd = todo.pop(0)
            live.append((k, subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE,
                                             stderr=subprocess.PIPE, text=True)))
        k, proc = live.pop(0)
        so, se = proc.communicate(timeout=timeout)
        out[k] = subprocess.CompletedProcess(proc.args, proc.returncode, so, se)
    return out


def lone_grain(cfg, x0, v0):
    """A one-rank Simulation of grain 0 of ``cfg``'s scene alone among the boundary
    particles, at ``x0`` with velocity ``v0``, at rest density and with no deviator."""
    from psph import scene
    from psph.integrator import Simulation
    sc = scene.build(cfg)
    keep = np.concatenate([[0], np.flatnonzero(sc.kind == 1)])
    vals = {k: v[keep].copy() for k, v in sc.values.items()}
    vals["x"][0] = x0
    vals["rho"][0] = cfg.rho0
    vals["s"][0] = 0.0
    vals["v"] = np.zeros((len(keep), 2))
    vals["v"][0] = v0
    vals["vp"] = vals["v"].copy()
    return Simulation(cfg, serial_dist(), sc.ids[keep], sc.kind[keep], vals)
