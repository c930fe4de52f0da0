#!/usr/bin/env bash
# Idempotent set-up for psph: Debian's MPICH, parallel HDF5 and ffmpeg (movies), then a
# virtual environment in .venv/ with mpi4py and h5py built against them, numba, pytest,
# matplotlib and the vtk wheel (ParaView's reader, for the test that reads the XDMF file);
# last, psph's numba kernels compiled into the cache (scripts/warm_cache.py).
# Quick (well under a second) when everything is already in place.
set -euo pipefail
cd "$(dirname "$0")/.."

stamp=.venv/.psph-setup
want=$(cat scripts/setup.sh pyproject.toml | sha256sum | cut -c1-16)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] && command -v mpicc >/dev/null \
   && [ -x .venv/bin/python ]; then
  exit 0
fi

log() { printf 'psph setup: %s\n' "$*" >&2; }
as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }

pkgs="mpich libmpich-dev libhdf5-mpich-dev pkg-config gcc ffmpeg"
py=${PYTHON:-python3}
if ! command -v "$py" >/dev/null; then pkgs="$pkgs python3"; fi
if command -v "$py" >/dev/null; then
  "$py" -c 'import ensurepip, venv' 2>/dev/null || pkgs="$pkgs python3-venv"
  "$py" -c 'import sysconfig, os, sys; sys.exit(not os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")))' \
    || pkgs="$pkgs python3-dev"
fi
missing=""
for p in $pkgs; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
  log "installing Debian packages:$missing"
  export DEBIAN_FRONTEND=noninteractive
  as_root apt-get update -qq
  as_root apt-get install -y -qq --no-install-recommends $missing >/dev/null
fi

if [ ! -x .venv/bin/python ]; then
  log "creating .venv"
  "$py" -m venv .venv
fi
pip() { .venv/bin/python -m pip -q --disable-pip-version-check "$@"; }

pip install "setuptools>=77" wheel "Cython>=3" pkgconfig "numpy>=1.26" \
  "numba>=0.60" "pytest>=7" "pytest-mpi>=0.6" "hypothesis>=6.100" "matplotlib>=3.7"

if ! .venv/bin/python -c 'from mpi4py import MPI; MPI.Get_library_version()' 2>/dev/null; then
  log "building mpi4py against the system MPICH (about 2 minutes)"
  MPICC=mpicc pip install --no-binary mpi4py --no-cache-dir "mpi4py>=3.1"
fi

if ! .venv/bin/python -c 'import h5py, sys; sys.exit(not h5py.get_config().mpi)' 2>/dev/null; then
  log "building h5py with parallel HDF5 (about 2 minutes)"
  CC=mpicc HDF5_MPI=ON HDF5_DIR=/usr/lib/$(gcc -print-multiarch)/hdf5/mpich \
    pip install --no-binary h5py --no-build-isolation --no-cache-dir --force-reinstall --no-deps "h5py>=3.10"
fi
.venv/bin/python -c 'import h5py, sys; sys.exit(not h5py.get_config().mpi)' \
  || { log "h5py was built without MPI"; exit 1; }

# the vtk wheel is optional: without it the ParaView test is skipped with a message
pip install "vtk>=9.3" || log "the vtk wheel could not be installed: tests/test_paraview.py will be skipped"

pip install --no-deps --no-build-isolation -e .
# numba's cache is keyed by each source file's path: compile into it now, for this checkout
log "compiling the numba kernels (about a minute)"
.venv/bin/python scripts/warm_cache.py
echo "$want" > "$stamp"
log "ready"
