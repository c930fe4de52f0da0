"""The fast subset of scripts/hard_cases.py: each case must pass its physical check (the full
suite, with its table in docs/robustness.md, is ``scripts/hard_cases.py``)."""

import pytest

import hard_cases

from test_cli import MPIRUN

QUICK = [name for name, (_, quick) in hard_cases.CASES.items() if quick]


@pytest.mark.full
@pytest.mark.skipif(MPIRUN is None, reason="no mpirun")
@pytest.mark.parametrize("name", QUICK)
def test_hard_case_passes(name, tmp_path):
    case, _ = hard_cases.CASES[name]
    out = case(str(tmp_path))
    assert out.passed, f"{name}: {out.result}"
