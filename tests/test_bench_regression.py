"""The benchmark's regression check compares stages relative to the reference workload."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from run_all import REFERENCE, regression  # noqa: E402

BASE = {"date": "then", "figures": {REFERENCE: 0.020, "stage: a": 0.010, "stage: b": 0.004}}


def test_a_slower_machine_is_not_a_regression():
    # Everything 2x slower, the reference included: nothing flagged.
    now = {REFERENCE: 0.040, "stage: a": 0.020, "stage: b": 0.008}
    (line,) = regression(now, BASE)
    assert line.startswith("no figure")


def test_a_stage_slower_relative_to_the_reference_is_flagged():
    now = {REFERENCE: 0.020, "stage: a": 0.0125, "stage: b": 0.0047, "stage: new": 1.0}
    lines = regression(now, BASE)
    assert lines == ["SLOWER stage: a: 1.25× the baseline, relative to the reference"]


def test_no_baseline_says_how_to_make_one():
    (line,) = regression({REFERENCE: 0.02}, None)
    assert "--update-baseline" in line
