#!/usr/bin/env bash
# The whole test suite: set-up (idempotent), the serial tests, then the MPI tests on 2 and
# 4 ranks (4 oversubscribed on a 2-core machine is fine).  Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
py=.venv/bin/python
for n in 2 4; do
  echo "== MPI tests on $n ranks (each rank reports)"
  set +e
  mpirun -n "$n" "$py" -m pytest -q -p no:cacheprovider --with-mpi -m mpi tests "$@" 2>&1 \
    | grep -v -E '^(MPI |MPICH |mpi4py |$)'
  rc=${PIPESTATUS[0]}
  set -e
  [ "$rc" -eq 0 ] || { echo "MPI tests failed on $n ranks (exit $rc)"; exit "$rc"; }
done
echo "== serial tests"
"$py" -m pytest -q tests "$@"
