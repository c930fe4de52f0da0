"""Command line: ``python -m psph [SCENE.toml] [--set section.key=value ...] [--output PATH]``.

Bad input stops every rank with one line naming the cause and a non-zero exit, before any
work; an uncaught error on any rank aborts all ranks (no hang).
"""
from __future__ import annotations

import argparse
import os
import sys

#: The built-in default scene: the paper's column (geometry) at a coarser resolution and a
#: softer sound speed, with the schema's recommended stress model, mu(I) with the strain-rate
#: correction, run to t_b = 6.  In the default full-stress scheme (D32) it has no per-grain
#: law and is at rest by t_b 5.5 (docs/validation.md §9); in the paper's scheme
#: (``--set sph.scheme=paper``) it keeps the contact laws (D27, D30) and adds the non-affine
#: viscosity (D29) at zeta = 0.02, which stops the deposit's surface avalanche by t_b = 4
#: (the schema leaves D29 off, since it moves the failure line of Bui et al.'s rod collapse,
#: run/bui2008.toml, 16-17 deg from the measured; docs/model.md, D29).  About two minutes on
#: one core.  run/paper_column.toml holds the paper's settings and its hypoplastic model as
#: printed.
DEFAULT_SCENE = {
    "sph": {"d": 1.4e-3, "cs": 60.0, "nonaffine_visc": 0.02},
    "time": {"tb_end": 6.0},
}


def default_scene(overrides=()) -> dict:
    """The built-in default scene for the scheme that the ``section.key=value`` strings
    ``overrides`` choose: :data:`DEFAULT_SCENE` for the paper's; without D29 for the
    full-stress scheme (D32), which has no per-grain laws."""
    from .config import CORE_SCHEMA
    scheme = CORE_SCHEMA["sph"]["scheme"].default
    for text in overrides:
        name, _, value = text.partition("=")
        if name.strip() == "sph.scheme":
            scheme = value.strip().strip("\"'")
    if scheme == "paper":
        return DEFAULT_SCENE
    return {"sph": {k: v for k, v in DEFAULT_SCENE["sph"].items() if k != "nonaffine_visc"},
            "time": dict(DEFAULT_SCENE["time"])}


def free_name(path: str) -> str:
    """``path`` if it does not exist, else the first free ``stem-N.h5`` beside it."""
    if not os.path.exists(path):
        return path
    stem, ext = os.path.splitext(path)
    k = 1
    while os.path.exists(f"{stem}-{k}{ext}"):
        k += 1
    return f"{stem}-{k}{ext}"


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m psph``."""
    ap = argparse.ArgumentParser(
        prog="python -m psph",
        description="MPI-parallel SPH for dry granular flow (Potapov & Reshetnikova 2019). "
                    "Run under mpirun -n N for N strips.")
    ap.add_argument("scene", nargs="?", help="scene file (TOML); default: the built-in scene")
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    metavar="SECTION.KEY=VALUE", help="override a scene key (repeatable)")
    ap.add_argument("--output", help="HDF5 output path (overrides output.path)")
    ap.add_argument("--overwrite", action="store_true", help="replace an existing output file")
    ap.add_argument("--quiet", action="store_true",
                    help="no progress lines (the summary at the end is still printed)")
    from .version import __version__
    ap.add_argument("--version", action="version", version=f"psph {__version__}")
    ap.add_argument("--restart", metavar="RUN.h5",
                    help="continue the run stored in RUN.h5 (in that file, unless --output "
                         "names a new one); only time.*, output.* and parallel.* may be --set")
    ap.add_argument("--walltime", metavar="H:MM",
                    help="stop before this wall-clock time has passed, writing a restartable "
                         "snapshot, as on SIGTERM (exit status 143)")
    ap.add_argument("--snapshot", type=int, metavar="K",
                    help="with --restart: continue from snapshot K (default the last; "
                         "negative counts from the end)")
    return ap


def set_without_equals(argv: list[str]) -> str | None:
    """The key of the first ``--set KEY`` in ``argv`` whose value has no ``=`` (``--set
    sph.d 3e-3``), or None."""
    for k, a in enumerate(argv[:-1]):
        if a == "--set" and "=" not in argv[k + 1]:
            return argv[k + 1]
    return None


def parse_walltime(text: str) -> float:
    """Seconds of ``H:MM`` (or ``H:MM:SS``); ConfigError if it is not that."""
    from .config import ConfigError
    parts = text.split(":")
    try:
        if len(parts) not in (2, 3) or any(not p.isdigit() for p in parts):
            raise ValueError
        h, m, sec = (int(p) for p in (parts + ["0"])[:3])
        if m >= 60 or sec >= 60 or h * 3600 + m * 60 + sec == 0:
            raise ValueError
    except ValueError:
        raise ConfigError(f"--walltime {text!r}: expected H:MM (or H:MM:SS), more than "
                          f"zero") from None
    return float(h * 3600 + m * 60 + sec)


#: Sections that may change on a restart without changing the physics.
RESTART_SECTIONS = ("time", "output", "parallel", "guards")

#: Exit status of a run stopped by a run-time guard (psph.guards).
GUARD_STATUS = 3

#: Exit status of a run stopped because its output could not be written (a full disk).
WRITE_STATUS = 4


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    lead = os.environ.get("PMI_RANK", "0") in ("0", "")
    bad = set_without_equals(argv)
    if bad:
        # before argparse, which would take the value for the scene file or refuse it
        if lead:
            from .config import missing_equals
            print(f"psph: error: {missing_equals(bad)}", file=sys.stderr)
        return 2
    args = build_parser().parse_args(argv)
    loaded = load_input(args, lead)
    if isinstance(loaded, int):
        return loaded
    cfg, snap, walltime_s = loaded
    from .decomposition import Distributor, install_abort_hook

    dist = Distributor()
    install_abort_hook(dist)
    path, append = output_path(args, cfg, dist)
    if path is None:
        return 2
    announce(args, cfg, snap, dist, path, append)
    from .driver import run

    summary = run(cfg, dist, path, quiet=args.quiet, restart=snap, append=append,
                  walltime_s=walltime_s)
    return exit_status(summary)


def load_input(args, lead: bool):
    """The configuration (and the snapshot to restart from, and the wall-time limit) that
    the arguments ask for: (cfg, snap or None, seconds or None); or the exit status 2 after
    one error line (on the lead rank: every rank parses the same input and fails the same
    way, so no rank is left waiting).  Warnings for the keys go out here too."""
    import tomllib

    from .config import ConfigError, load, unused_keys
    from .io import OutputExists, read_snapshot

    snap = None
    try:
        walltime_s = parse_walltime(args.walltime) if args.walltime else None
        if args.restart:
            if args.scene:
                raise ConfigError(f"{args.scene}: a scene file cannot be given with --restart")
            for o in args.overrides:
                if o.split(".", 1)[0].strip() not in RESTART_SECTIONS:
                    raise ConfigError(f"--set {o!r}: only {', '.join(RESTART_SECTIONS)} keys "
                                      f"may change on a restart")
            if not os.path.exists(args.restart):
                raise ConfigError(f"{args.restart}: no such run to restart")
            snap = read_snapshot(args.restart, args.snapshot)
            cfg = load(None, args.overrides, data=tomllib.loads(snap["config"]))
        else:
            if args.snapshot is not None:
                raise ConfigError("--snapshot goes with --restart")
            cfg = load(args.scene, args.overrides,
                       data=None if args.scene else default_scene(args.overrides))
    except (ConfigError, OutputExists, OSError) as exc:
        if lead:
            print(f"psph: error: {exc}", file=sys.stderr)
        return 2
    if lead:
        for line in unused_keys(cfg):
            print(line, file=sys.stderr, flush=True)
    return cfg, snap, walltime_s


def output_path(args, cfg, dist):
    """(the run file's path, whether the run appends to it), agreed by every rank; (None,
    False) after one error line (an existing file, too many ranks for the scene)."""
    from .io import OutputExists, check_writable

    append = bool(args.restart) and not args.output
    path = args.restart if append else (args.output or cfg.output.path)
    auto_name = (not args.output and "output.path" not in cfg.explicit and not args.overwrite
                 and not append)
    err = None
    if dist.rank == 0:
        try:
            if auto_name:
                path = free_name(path)  # no path was asked for: never replace an old run
            if not append:
                check_writable(path, args.overwrite)
        except OutputExists as exc:
            err = str(exc)
    if err is None:
        from .config import check_ranks
        err = check_ranks(cfg, dist.size)
    err, path = dist.bcast((err, path))
    if err:
        if dist.rank == 0:
            print(f"psph: error: {err}", file=sys.stderr)
        return None, False
    return path, append


def announce(args, cfg, snap, dist, path: str, append: bool) -> None:
    """The line that says what runs: a restart, or the built-in scene."""
    if dist.rank != 0 or args.quiet:
        return
    if snap is not None:
        print(f"psph: restarting from {args.restart} snapshot {snap['name']} "
              f"(t_b = {snap['attrs']['tb']:.4g}, step {snap['attrs']['step']})"
              + (f" into {path}" if not append else ""), flush=True)
    elif not args.scene:
        from .physics import model_class
        print(f"psph: no scene given: running the built-in default (the paper's column at "
              f"d = {cfg.sph.d:g} m, Cs = {cfg.sph.cs:g} m/s, the {cfg.sph.scheme} scheme, "
              f"stress model {model_class(cfg).name}, about two minutes on one core); "
              f"run/paper_column.toml has the paper's full settings", flush=True)


def exit_status(summary: dict) -> int:
    """The exit status of a finished run: a write failure, a guard, a stop request, or 0."""
    if summary.get("write_error"):
        return WRITE_STATUS
    if summary["guard"]:
        return GUARD_STATUS
    if summary["stopped_by"]:
        from .driver import stop_status
        return stop_status(summary["stopped_by"])
    return 0
