#!/usr/bin/env bash
# The test suite: set-up (idempotent), the MPI tests, then the serial tests.
#   bash scripts/test.sh              the quick suite, under 5 minutes on 2 cores: the MPI tests
#                                     on 2 ranks and every serial test but the long validation
#                                     and hard-case runs (marked `full`)
#   bash scripts/test.sh --full       everything: the MPI tests on 2 and 4 ranks (4
#                                     oversubscribed on a 2-core machine is fine), every test
#   bash scripts/test.sh --only-full  what the quick suite leaves out (CI runs the quick suite,
#                                     then this): the MPI tests on 4 ranks, the `full` tests
# Further arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in
  --full) sel=""; ranks="2 4"; shift ;;
  --only-full) sel="full"; ranks="4"; shift ;;
  *) sel="not full"; ranks="2" ;;
esac
bash scripts/setup.sh
py=.venv/bin/python
for n in $ranks; do
  # on 4 ranks in --only-full: every MPI test (none is marked full)
  msel=$sel; [ "$n" = 4 ] && [ "$sel" = full ] && msel=""
  echo "== MPI tests on $n ranks (each rank reports)"
  set +e
  mpirun -n "$n" "$py" -m pytest -q -p no:cacheprovider --with-mpi \
    -m "mpi${msel:+ and $msel}" tests "$@" 2>&1 | grep -v -E '^(MPI |MPICH |mpi4py |$)'
  rc=${PIPESTATUS[0]}
  set -e
  # 5: no MPI test in this selection
  [ "$rc" -eq 0 ] || [ "$rc" -eq 5 ] || { echo "MPI tests failed on $n ranks (exit $rc)"; exit "$rc"; }
done
echo "== serial tests${sel:+ ($sel)}"
"$py" -m pytest -q ${sel:+-m "$sel"} tests "$@"
