"""psph: MPI-parallel SPH for dry granular flow (Potapov & Reshetnikova 2019, and beyond).

Importing psph points numba's on-disk cache at a folder named by a hash of psph's own
sources (every ``.py`` file of the package, ``psph/physics/`` included), so a changed
source never meets a stale compiled kernel (numba checks only the
file that defines a function, not the files of the functions it inlines).
"""
import hashlib
import os
import pathlib

from .version import __version__


def _numba_cache_dir() -> str:
    here = pathlib.Path(__file__).parent
    h = hashlib.sha256()
    for f in sorted(here.rglob("*.py")):
        h.update(str(f.relative_to(here)).encode())
        h.update(f.read_bytes())
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "psph", f"numba-{__version__}-{h.hexdigest()[:16]}")


def run(scene=None, set=None, output=None, **options):
    """Run a scene in this process and return its :class:`psph.api.Result`
    (:func:`psph.api.run` has the parameters; docs/api.md the example)."""
    from .api import run as _run
    return _run(scene, set, output, **options)


if "NUMBA_CACHE_DIR" not in os.environ:
    os.environ["NUMBA_CACHE_DIR"] = _numba_cache_dir()
