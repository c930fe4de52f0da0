"""The run loop: scene -> decomposition -> steps, with diagnostics, snapshots and progress."""
from __future__ import annotations

import math
import signal
import sys
import time

import numpy as np

from . import guards
from . import scene as scene_mod
from .config import Config
from .decomposition import Distributor
from .diagnostics import Diagnostics, deposit_report
from .diagnostics import layout as diag_layout
from .fields import FIELDS
from .integrator import PHASES, Simulation
from .io import Output, WriteFailed, complete_snapshots


def initial_share(cfg: Config, dist: Distributor):
    """This rank's block of the built scene (ownership is settled by the first migration)."""
    sc = scene_mod.build(cfg)
    blocks = np.array_split(np.arange(len(sc.ids)), dist.size)[dist.rank]
    return sc.ids[blocks], sc.kind[blocks], {k: v[blocks] for k, v in sc.values.items()}


def compile_kernels(cfg: Config, dist: Distributor) -> None:
    """Compile (or load from numba's cache) every kernel on rank 0 first, then the others.

    Several ranks compiling at once would each spend the compile time and could race on the
    on-disk cache; here rank 0 runs two steps of a tiny copy of the scene on its own while
    the other ranks wait, and afterwards every rank loads the cached machine code.
    """
    if dist.size == 1:
        return
    if dist.rank == 0:
        tiny = Config({**cfg.as_dict(),
                       "scene": {**cfg.as_dict()["scene"], "length": 16 * cfg.sph.d,
                                 "height": 8 * cfg.sph.d, "floor_length": 0.0,
                                 # the kernels are the same; a 16 d period could be too
                                 # short for the halo (config.check_ranks)
                                 "periodic_x": False,
                                 # the column, on a floor, whatever the scene's geometry
                                 # (its bodies and named boundaries are left out)
                                 "column": True,
                                 "walls": sorted(set(cfg.scene.walls) | {"floor"})},
                       "time": {**cfg.as_dict()["time"], "max_steps": 2}})
        solo = dist.solo()
        sim = Simulation(tiny, solo, *initial_share(tiny, solo))
        sim.step()
        sim.step()
        Diagnostics(sim).record()
    dist.barrier()


def restart_share(snap: dict, dist: Distributor):
    """This rank's block of a snapshot read by :func:`psph.io.read_snapshot`: ids, kinds and
    the fields the registry marks ``restart`` (the rest follow their ``init_from``)."""
    rows = np.array_split(np.arange(len(snap["id"])), dist.size)[dist.rank]
    values = {k: snap[k][rows] for k, f in FIELDS.items()
              if f.restart and k in snap and k not in ("id", "kind")}
    return snap["id"][rows], snap["kind"][rows], values


def stop_status(code: float) -> int:
    """Exit status of a run stopped early, restartably, by stop request ``code`` (a signal
    number): 128 + it, so 143 for SIGTERM and 130 for SIGINT; the wall-time limit counts as
    SIGTERM, as a scheduler's would."""
    return 128 + int(code)


class StopRequest:
    """Turns SIGTERM and SIGINT, and the wall-time limit, into a request to stop.

    The handlers only set the simulation's ``stop_request``; the step's one reduction makes
    every rank see the largest request after the same step, so all ranks finish that step,
    write a complete snapshot and close the file together.  Repeated signals change nothing
    (a scheduler signals every process of the job, and ``mpirun`` forwards its own too).

    Parameters
    ----------
    sim : Simulation
        The run whose ``stop_request`` is set.
    walltime_s : float or None
        Seconds after ``t0`` at which to stop (as SIGTERM); None for no limit.
    t0 : float
        ``time.perf_counter()`` at the start of the run.
    """

    def __init__(self, sim, walltime_s=None, t0=0.0):
        self.sim = sim
        self.deadline = None if walltime_s is None else t0 + walltime_s
        #: whether this rank's own clock passed the limit
        self.by_walltime = False
        self._old = {}
        for sig in (signal.SIGTERM, signal.SIGINT):
            try:
                self._old[sig] = signal.signal(sig, self._handle)
            except ValueError:      # not the main thread (tests driving run() from a thread)
                pass

    def _handle(self, signum, frame):
        # the first signal decides; a repeat (a scheduler signals every process, and the
        # launcher forwards it too) changes nothing
        if self.sim.stop_request == 0.0:
            self.sim.stop_request = float(signum)

    def poll(self) -> None:
        """Request a stop once the wall-time limit has passed (called every step)."""
        if self.deadline is not None and self.sim.stop_request == 0.0 \
                and time.perf_counter() >= self.deadline:
            self.sim.stop_request = float(signal.SIGTERM)
            self.by_walltime = True

    def restore(self) -> None:
        """Put the previous handlers back."""
        for sig, old in self._old.items():
            signal.signal(sig, old)


def fmt_seconds(s: float) -> str:
    """Format seconds as 1h02m03s / 2m03s / 3.4s."""
    if not math.isfinite(s):
        return "?"
    if s < 60:
        return f"{s:.1f}s"
    m, sec = divmod(int(s), 60)
    h, m = divmod(m, 60)
    return f"{h}h{m:02d}m{sec:02d}s" if h else f"{m}m{sec:02d}s"


def run(cfg: Config, dist: Distributor, output_path: str | None, quiet: bool = False,
        restart: dict | None = None, append: bool = False,
        walltime_s: float | None = None, report: bool = True, observers=()) -> dict:
    """Run a scene to ``time.tb_end`` (or ``time.max_steps``).

    Parameters
    ----------
    cfg : Config
        Resolved configuration.
    dist : Distributor
        Decomposition.
    output_path : str or None
        HDF5 file to write; None writes nothing (tests, benchmarks).
    quiet : bool
        Suppress progress lines (the header and the lines every ``time.progress_s``).
    restart : dict, optional
        A snapshot from :func:`psph.io.read_snapshot` to continue from; default builds the
        scene.
    append : bool
        With ``restart``: continue in ``output_path`` itself (later snapshots and
        diagnostics are dropped first) instead of creating it.
    walltime_s : float, optional
        Stop (restartably, as on SIGTERM) once this many seconds have passed since the start.
    report : bool
        Print the one-screen summary at the end (rank 0), :func:`print_summary`.
    observers : sequence of (int, callable)
        ``(k, fn)``: ``fn(sim)`` after every k-th step, on every rank (:func:`psph.run`).

    Returns
    -------
    dict
        Summary: steps, wall time, final diagnostics, seconds per phase (mean over ranks),
        and ``stopped_by``: 0, or the signal number of an early stop (SIGTERM, SIGINT, or
        SIGTERM for the wall-time limit), after which the last snapshot is the state reached.
    """
    r = Run(cfg, dist, quiet, observers)
    r.start(restart)
    try:
        r.open_output(output_path, append)
    except OSError as exc:
        if dist.rank == 0:
            print(f"psph: error: {output_path}: cannot open the output file ({exc})",
                  file=sys.stderr, flush=True)
        return {"write_error": str(exc), "guard": None, "stopped_by": 0, "steps": 0}
    try:
        r.loop(append, walltime_s)
        r.finish()
    except WriteFailed as exc:
        if r.stopper:
            r.stopper.restore()
        return write_failed(exc, r.out, dist, r.sim)
    summary = r.summary()
    if dist.rank == 0 and summary["at_floor_end"] and not r.tripped:
        print(f"psph: warning: the deposit reaches the floor's end (x = "
              f"{r.sim.physics.faces.true_faces.floor_hi:.4g} m), so its runout is capped "
              f"there: lengthen scene.floor_length", file=sys.stderr, flush=True)
    if dist.rank == 0 and report and not r.tripped:
        print_summary(cfg, summary, output_path)
    return summary


class Run:
    """One run's state between :func:`run`'s stages: the set-up (:meth:`start`,
    :meth:`open_output`), the steps (:meth:`loop`), the end (:meth:`finish`) and the
    summary (:meth:`summary`)."""

    #: a time in t_b counts as reached within this
    EPS = 1e-12

    def __init__(self, cfg: Config, dist: Distributor, quiet: bool, observers=()):
        self.cfg, self.dist, self.observers = cfg, dist, tuple(observers)
        self.say = ((lambda *a: print(*a, flush=True)) if dist.rank == 0 and not quiet
                    else (lambda *a: None))
        self.t_start = time.perf_counter()
        self.out = None
        self.stopper = None
        self.tripped = None
        self.stopped_by = 0

    def start(self, restart: dict | None) -> None:
        """Compile the kernels, build the scene (or the restart's state) and its
        diagnostics, and say what runs."""
        cfg, dist = self.cfg, self.dist
        compile_kernels(cfg, dist)
        if restart is None:
            sim = Simulation(cfg, dist, *initial_share(cfg, dist))
            diag = Diagnostics(sim)
        else:
            a = restart["attrs"]
            sim = Simulation(cfg, dist, *restart_share(restart, dist), t=a["time"],
                             step=a["step"],
                             outflow0=int(a.get("outflow", 0)) if dist.rank == 0 else 0)
            sim.dt = float(a["dt"])
            diag = Diagnostics(sim, my0=restart["my0"])
        self.sim, self.diag = sim, diag
        self.n_total = dist.allsum_int(sim.parts.n_owned)
        self.n_gran = dist.allsum_int(int(np.count_nonzero(sim.parts.owned("kind") == 0)))
        self.say(f"psph: {self.n_gran} granular + {self.n_total - self.n_gran} boundary "
                 f"particles on {dist.size} rank(s); d = {cfg.sph.d:g} m, h = {cfg.h:g} m, "
                 f"Cs = {cfg.sph.cs:g} m/s, dt = {sim.dt:.3g} s, t_b end = "
                 f"{cfg.time.tb_end:g}")

    def open_output(self, path: str | None, append: bool) -> None:
        """Create the run's file (or open it to continue in, cut back to the restart's
        step); none where ``path`` is None.  Raises OSError where it cannot be opened."""
        cfg = self.cfg
        if not path:
            return
        self.out = Output(path, self.dist, cfg.to_toml(), self.diag.my0, append=append,
                          diagnostics=diag_layout(cfg))
        if append:
            self.out.f.attrs["config"] = cfg.to_toml()
            for name in self.out.truncate_after(self.sim.step_count):
                self.say(f"psph: snapshot {name} of {path} was left unreadable by a kill; "
                         "it stays in the file and every reader skips it")

    def loop(self, append: bool, walltime_s: float | None) -> None:
        """Step to ``time.tb_end`` (or ``time.max_steps``, a stop request or a guard),
        with the diagnostics every ``time.diag_every`` steps and the snapshots."""
        cfg, dist, sim, diag, out = self.cfg, self.dist, self.sim, self.diag, self.out
        snap_every, tb_end, max_steps = (cfg.output.snapshot_every_tb, cfg.time.tb_end,
                                         cfg.time.max_steps)
        self.steps0 = sim.step_count
        self.t_loop = last_print = time.perf_counter()
        if not append:
            diag.record()
            if out:
                out.save(sim, {"step": []})
                sim.timers.lap("output")
        next_snap = (math.floor(sim.tb / snap_every + 1e-9) + 1) * snap_every
        self.stopper = StopRequest(sim, walltime_s, self.t_start)
        dt_rest = sim.cfl_dt(0.0)
        gran = sim.parts.owned("kind") == 0
        e0 = guards.initial_energy(cfg, float(dist.sum_array(
            np.array([sim.parts.owned("m")[gran].sum()]))[0]), diag.my0)
        while sim.tb < tb_end - self.EPS and not (
                max_steps and sim.step_count - self.steps0 >= max_steps):
            self.stopper.poll()
            sim.step()
            if sim.stop:
                break
            for every, fn in self.observers:
                if sim.step_count % every == 0:
                    fn(sim)
            done_snap = sim.tb >= next_snap - self.EPS
            if (sim.step_count % cfg.time.diag_every == 0) or done_snap:
                sim.timers.reset_clock()
                # the ghosts' refresh the step left to the next one, before anything reads
                # them (charged to the halo phase; diag.record's own sync is then a no-op)
                sim.sync()
                sim.timers.lap("halo")
                self.tripped = guards.check(diag.record(), cfg, dt_rest, self.n_gran, e0)
                sim.timers.lap("diagnostics")
                if self.tripped:
                    break
            if done_snap and out:
                out.save(sim, diag.unflushed())
                sim.timers.lap("output")
            while sim.tb >= next_snap - self.EPS:
                next_snap += snap_every
            now = time.perf_counter()
            if now - last_print >= cfg.time.progress_s:
                last_print = now
                self.progress(now)
        sim.sync()
        self.stopper.restore()
        self.stopped_by = int(sim.stop)

    def progress(self, now: float) -> None:
        """One progress line: t_b, step, dt, throughput, ETA."""
        sim, tb_end = self.sim, self.cfg.time.tb_end
        el = now - self.t_loop
        rate = (sim.step_count - self.steps0) * self.n_total / el if el > 0 else 0.0
        frac = sim.tb / tb_end
        eta = el * (1 - frac) / frac if frac > 0 else float("inf")
        self.say(f"  t_b {sim.tb:6.3f}/{tb_end:g}  step {sim.step_count:8d}  "
                 f"dt {sim.dt:.3g} s  {rate:.3g} particle-steps/s  ETA {fmt_seconds(eta)}")

    def finish(self) -> None:
        """Say why the run stopped early, if it did; measure the end (the last record, the
        deposits, E_k against its peak) and write the last snapshot and the closing
        attributes."""
        cfg, dist, sim, diag, out, tripped = (self.cfg, self.dist, self.sim, self.diag,
                                              self.out, self.tripped)
        # a guard's last snapshot is written only where the state is still finite
        guard_snapshot = bool(tripped) and tripped[0] != "non-finite state"
        if tripped:
            pid, gx, gy = guards.offender(sim, tripped[0])
            if dist.rank == 0:
                print(f"psph: error: guard '{tripped[0]}' stopped the run at step "
                      f"{sim.step_count} (t_b = {sim.tb:.4g}): {tripped[1]}; first offending "
                      f"particle id {pid} at ({gx:.4g}, {gy:.4g}) m"
                      + ("; last snapshot written, marked 'guard'" if guard_snapshot and out
                         else ""), file=sys.stderr, flush=True)
        if self.stopped_by and dist.rank == 0:
            why = ("the wall-time limit" if self.stopper.by_walltime
                   else signal.Signals(self.stopped_by).name)
            print(f"psph: stopped by {why} at step {sim.step_count} (t_b = {sim.tb:.4g}): the "
                  f"last snapshot is restartable (--restart)", file=sys.stderr, flush=True)
        if not diag.records["step"] or diag.records["step"][-1] != sim.step_count:
            diag.record()
        self.wall_hits = dist.allsum_int(sim.wall_hits)
        self.deposits = measure_deposits(cfg, sim, dist)
        ek = np.asarray(diag.records["Ek"], float)
        peak = float(ek.max()) if len(ek) else 0.0
        self.ek_ratio = float(ek[-1] / peak) if peak > 0 else 0.0
        if out:
            last_tb = out.f["snapshots"][complete_snapshots(out.f)[-1]].attrs["tb"]
            out.save(sim, diag.unflushed(), {"guard": tripped[0]} if guard_snapshot else None,
                     snapshot=guard_snapshot or (not tripped and last_tb < sim.tb - self.EPS))
            # the cost of this (part of the) run, for speed-against-error studies
            out.finish({"wall_s": dist.bcast(time.perf_counter() - self.t_start),
                        "steps": sim.step_count - self.steps0, "wall_hits": self.wall_hits},
                       self.deposits, self.ek_ratio)

    def summary(self) -> dict:
        """The run's summary (:func:`run`'s return value)."""
        cfg, dist, sim, deposits = self.cfg, self.dist, self.sim, self.deposits
        wall = time.perf_counter() - self.t_start
        loop = time.perf_counter() - self.t_loop
        phases = dist.sum_array(np.array([sim.timers.t[k] for k in PHASES])) / dist.size
        ghosts = dist.allsum_int(sim.parts.n - sim.parts.n_owned)
        nsteps = sim.step_count - self.steps0
        return {
            "steps": nsteps, "wall_s": wall, "loop_s": loop, "n_particles": self.n_total,
            "n_granular": self.n_gran,
            "particle_steps_per_s": nsteps * self.n_total / loop if loop else 0.0,
            "final": {k: v[-1] for k, v in self.diag.records.items()},
            "phases": dict(zip(PHASES, phases)), "rebuilds": sim.n_rebuilds,
            "rebalances": sim.n_rebalances, "sim": sim, "diag": self.diag,
            "ghost_share": ghosts / self.n_total, "wall_hits": self.wall_hits,
            "stopped_by": self.stopped_by,
            "guard": self.tripped[0] if self.tripped else None,
            "deposits": deposits, "ek_over_peak": self.ek_ratio,
            "finished": not self.stopped_by and not self.tripped,
            # the deposit's front within 2 d of the floor's end: its runout is capped there
            # (not where named boundaries may carry the flow on)
            "at_floor_end": ("right" not in cfg.scene.walls and "floor" in cfg.scene.walls
                             and not cfg.boundaries and bool(deposits)
                             and deposits[0]["front"]
                             >= sim.physics.faces.true_faces.floor_hi - 2.0 * cfg.sph.d),
        }


def write_failed(exc: WriteFailed, out: Output, dist: Distributor, sim) -> dict:
    """Stop a run whose output cannot be written: one line naming the file, the cause and
    the last complete snapshot to restart from; the summary's ``write_error`` makes the exit
    status 4 (:data:`psph.cli.WRITE_STATUS`).  Where the write failed on one rank alone, the
    other ranks may be inside a collective write: that rank ends them all (MPI_Abort)."""
    line = (f"psph: error: writing {exc}; the last complete {out.last_complete()} is "
            f"restartable (--restart {out.path} once there is room)")
    if exc.collective:
        if dist.rank == 0:
            print(line, file=sys.stderr, flush=True)
        out.close()
    else:
        print(line, file=sys.stderr, flush=True)
        if dist.size > 1:
            time.sleep(0.5)  # let the launcher forward the line before the ranks are ended
            dist.abort(4)
        try:
            out.close()
        except OSError:
            pass
    return {"write_error": str(exc), "guard": None, "stopped_by": int(sim.stop),
            "steps": sim.step_count}


#: E_k below this fraction of its peak counts as at rest in the run's summary.
REST = 1e-3


def measure_deposits(cfg: Config, sim, dist: Distributor) -> list:
    """Each granular body's deposit at the end (:func:`psph.diagnostics.deposit_report`),
    walked once on rank 0 and broadcast (the gather is the end's only collective)."""
    got = dist.gather_owned(sim.parts, ("id", "kind", "x"))
    if dist.rank != 0:
        return dist.bcast(None)
    gran = got["kind"] == 0
    return dist.bcast(deposit_report(scene_mod.body_id_ranges(cfg), cfg.scene.column,
                                     cfg.scene.walls, cfg.scene.length, got["id"][gran],
                                     got["x"][gran], cfg.sph.d,
                                     periodic=cfg.scene.periodic_x))


def deposit_lines(cfg: Config, deposits: list, label: str) -> list[str]:
    """The summary's lines on each body's ``label`` ("deposit", or "extent" of a flow still
    moving), by the body's own rule (:func:`psph.diagnostics.deposit_rule`)."""
    L0, H0, mm = cfg.scene.length, cfg.scene.height, 1e3
    lines = []
    for b in deposits:
        share = f"{b['grains']} of {b['total']} grains"
        if not b["grains"]:
            lines.append(f"  {label} of {b['name']}: no grain left on the floor")
        elif b["rule"] == "foot":
            x0 = b["origin"][0]
            run_out = b["front"] - x0 if x0 == 0.0 else x0 - b["back"]
            lines.append(
                f"  {label} of the column, from the wall's foot: runout {run_out * mm:.2f} mm "
                f"((L - L0)/L0 = {(run_out - L0) / L0:.3f}), height {b['top'] * mm:.2f} mm "
                f"(H/H0 = {b['top'] / H0:.3f}), {share}")
        elif b["rule"] == "layer":
            lines.append(f"  {label} of the layer (periodic in x): top {b['top'] * mm:.2f} mm "
                         f"(H/H0 = {b['top'] / H0:.3f}), {share}")
        elif b["rule"] == "centre":
            c = b["origin"][0]
            left, right = c - b["back"], b["front"] - c
            lines.append(
                f"  {label} of the free column, from its centre x = {c * mm:.1f} mm: fronts "
                f"{left * mm:.2f} mm to the left and {right * mm:.2f} mm to the right "
                f"((L - L0/2)/(L0/2) = {(left - L0 / 2) / (L0 / 2):.3f} and "
                f"{(right - L0 / 2) / (L0 / 2):.3f}), height {b['top'] * mm:.2f} mm "
                f"(H/H0 = {b['top'] / H0:.3f}), {share}")
        else:
            lines.append(
                f"  {label} of body {b['name']!r}, its largest connected group: x from "
                f"{b['back'] * mm:.2f} to {b['front'] * mm:.2f} mm, top y {b['top'] * mm:.2f} mm, "
                f"{share}")
    return lines


def print_summary(cfg: Config, s: dict, output_path) -> None:
    """One screen: steps, wall time, runout, final height, time per phase."""
    f = s["final"]
    moving = s["ek_over_peak"] >= REST
    state = (f"still moving (E_k/peak {s['ek_over_peak']:.2g})" if moving
             else f"at rest (E_k/peak {s['ek_over_peak']:.2g})")
    head = (f"psph: done at t_b {f['tb']:.3f}, {state}" if s["finished"]
            else f"psph: stopped at t_b {f['tb']:.3f}, {state}")
    lines = [
        head,
        f"  steps {s['steps']}  wall {fmt_seconds(s['wall_s'])}  "
        f"({s['particle_steps_per_s']:.3g} particle-steps/s over {s['n_particles']} particles)",
        *deposit_lines(cfg, s["deposits"], "extent (still moving)" if moving else "deposit"),
        f"  Ep {f['Ep']:.4f}  Ek {f['Ek']:.3g}  max speed {f['max_speed']:.3g} m/s  "
        f"list rebuilds {s['rebuilds']}  rebalances {s['rebalances']}  imbalance {f['imbalance']:.3f}  "
        f"ghosts {100 * s['ghost_share']:.1f} % of particles  "
        f"wall-face corrections {s['wall_hits']}"
        + (f"  outflow {f['outflow']} grains removed" if cfg.scene.outflow else ""),
        "  time per phase (mean over ranks):",
    ]
    tot = sum(s["phases"].values()) or 1.0
    for k, v in s["phases"].items():
        lines.append(f"    {k:<13s} {v:9.2f} s  {100 * v / tot:5.1f} %")
    if output_path:
        lines.append(f"  output: {output_path}")
    print("\n".join(lines), flush=True)
    sys.stdout.flush()
