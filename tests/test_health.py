"""RunHealth counts on hand-made trajectories, and the 20 % thresholds at their edges."""

import numpy as np
import pytest

from fusionodom.core.estimate import UNOBSERVED_VARIANCE
from fusionodom.pipeline import Trajectory
from fusionodom.pipeline.health import assess, reason_key

OBS = [0.1, 0.1, 0.01]
NONE = [np.sqrt(UNOBSERVED_VARIANCE)] * 3
NAN = [np.nan] * 3


def _traj(std, est, bridged, skipped=(), reasons=None):
    n = len(std) + 1
    return Trajectory(
        timestamps=np.arange(n) * 250_000,
        relative=np.zeros((n - 1, 3)),
        estimates={"a": np.array(est, dtype=float)},
        fused_std=np.array(std, dtype=float),
        bridged=np.array(bridged),
        skipped=tuple(skipped),
        invalid_reasons={"a": reasons or {}},
    )


def test_counts_by_origin():
    # frame 0 estimated, 1 fused but observing nothing (coasted), 2 invalid (coasted),
    # 3 bridged, 4 estimated.
    t = _traj(
        [OBS, NONE, NAN, NAN, OBS],
        [[1, 0, 0], [1, 0, 0], NAN, NAN, [1, 0, 0]],
        [False, False, False, True, False],
        skipped=[(4, "corrupt")],
        reasons={"scan 17 is empty": 1},
    )
    h = assess(t)
    assert (h.frames, h.estimated, h.coasted, h.bridged, h.skipped) == (5, 2, 2, 1, 1)
    # 1 of 4 readable frames invalid (25 %) and 2 of 5 coasted (40 %): both over 20 %.
    assert h.invalid == {"a": (1, "scan 17 is empty")}
    assert len(h.warnings) == 2 and h.degraded
    assert h.summary().startswith("5 frames: 2 estimated, 2 coasted, 1 bridged; 1 scans skipped")


@pytest.mark.parametrize(("bad", "degraded"), [(2, False), (3, True)])
def test_twenty_percent_is_the_edge(bad, degraded):
    # 10 frames: 2 invalid is exactly 20 % (not degraded), 3 is over.
    std = [NAN] * bad + [OBS] * (10 - bad)
    est = [NAN] * bad + [[1, 0, 0]] * (10 - bad)
    h = assess(_traj(std, est, [False] * 10))
    assert h.degraded is degraded and len(h.warnings) == (2 if degraded else 0)


def test_reasons_differing_only_in_numbers_count_once():
    assert reason_key("scan 1600000000250000 has no modulation") == reason_key(
        "scan 17 has no modulation"
    )
    assert reason_key("dt = -0.25 s") == "dt = # s"
