"""The one-scan lookahead of the correlative de-skew, and the callers that feed it.

References: scans rendered with a known yaw-rate ramp (each sweep its own constant
twist), the ground truth of a simulated log, and recording fake estimators.
"""

from __future__ import annotations

import numpy as np
import pytest
from synthetic_radar import render_scan, rich_scene

from fusionodom.core import Estimate, RadarScan, invalid_estimate
from fusionodom.errors import ConfigError
from fusionodom.estimators.base import estimate_pair, lookahead_of
from fusionodom.estimators.correlative import CorrelativeEstimator
from fusionodom.geometry import compose
from fusionodom.geometry import log as se2_log
from fusionodom.io import RadarLog
from fusionodom.pipeline import Pipeline, PipelineConfig
from fusionodom.pipeline.comparison import compare
from fusionodom.radar.deskew import DeskewSettings
from fusionodom.registry import create_fuser
from fusionodom.train.datasets import training_twist

T0 = 1_650_000_000_000_000
SWEEP_S = 0.25  # 400 rows, 625 µs apart
#: Yaw rate of sweep k (rad/s): a ramp of 0.2 rad/s (11.5 °/s) per scan.
OMEGA = np.array([0.1, 0.3, 0.5, 0.7, 0.9])
V = 8.0


@pytest.fixture(scope="module")
def ramp_scans() -> list[RadarScan]:
    """Scans whose sweep k turns at OMEGA[k]; scan k+1 starts where sweep k ends."""
    sc = rich_scene(21)
    pose = np.zeros(3)
    scans = []
    for k, w in enumerate(OMEGA):
        scans.append(
            render_scan(sc, pose, t0=T0 + k * 250_000, seed=k, body_velocity=(V, 0.0),
                        yaw_rate=float(w), chirp="even_up", distort=True)
        )
        # The renderer's row pose at the end of the sweep (= the next scan's first row).
        pose = compose(pose, np.array([V * SWEEP_S, 0.0, w * SWEEP_S]))
    return scans


def _stream(est, scans, lookahead):
    out = []
    for k in range(1, len(scans)):
        nxt = scans[k + 1] if lookahead and k + 1 < len(scans) else None
        out.append(estimate_pair(est, scans[k - 1], scans[k], nxt))
    return out


def test_lookahead_deskews_each_scan_with_its_own_sweeps_yaw_rate(ramp_scans):
    look = CorrelativeEstimator(cart_resolution_m=0.25)  # the default: lookahead 1
    causal = CorrelativeEstimator(cart_resolution_m=0.25, deskew=DeskewSettings(lookahead=0))
    assert lookahead_of(look) == 1 and lookahead_of(causal) == 0
    with_la = _stream(look, ramp_scans, True)
    without = _stream(causal, ramp_scans, False)
    err_la, err_causal = [], []
    for k in (1, 2, 3):  # pairs (k-1, k) with an upcoming scan
        e = with_la[k - 1]
        assert e.valid and e.info["lookahead"] == 1
        assert e.info["deskew_source"] == "doppler+lookahead"
        # Each scan de-skewed with its own sweep's yaw rate (the ramp steps 0.2 rad/s a
        # scan; measured within 0.007 rad/s; at the start of the stream, extrapolated
        # from the two pairs after it: 0.115 for 0.1).
        assert e.info["deskew_yaw_rate"] == pytest.approx(OMEGA[k], abs=0.01)
        tol = 0.01 if k > 1 else 0.03
        assert e.info["deskew_yaw_rate_previous"] == pytest.approx(OMEGA[k - 1], abs=tol)
        # The causal de-skew lags: the pair's own (refined) yaw rate, measured 0.05–0.1
        # rad/s short of the current sweep's.
        assert OMEGA[k] - without[k - 1].info["deskew_yaw_rate"] > 0.04
        err_la.append(abs(e.mean[2] - OMEGA[k - 1] * SWEEP_S))
        err_causal.append(abs(without[k - 1].mean[2] - OMEGA[k - 1] * SWEEP_S))
    # The pair's yaw is its sweep's rotation: measured ≤ 0.08° with the lookahead, up to
    # 1.6° causally (the cold start) and 0.36° in the ramp.
    assert max(err_la) < np.deg2rad(0.1), np.rad2deg(err_la)
    assert sum(err_la) < 0.2 * sum(err_causal), (np.rad2deg(err_la), np.rad2deg(err_causal))


def test_last_pair_is_the_causal_estimate_and_flagged(ramp_scans):
    look = CorrelativeEstimator(cart_resolution_m=0.25)
    causal = CorrelativeEstimator(cart_resolution_m=0.25, deskew=DeskewSettings(lookahead=0))
    last = _stream(look, ramp_scans, True)[-1]
    ref = _stream(causal, ramp_scans, False)[-1]
    assert last.info["lookahead"] == 0
    assert "no upcoming scan" in last.info["lookahead_reason"]
    np.testing.assert_array_equal(last.mean, ref.mean)
    # Streaming calls (no upcoming at all) are the causal stream, each one flagged.
    streamed = _stream(CorrelativeEstimator(cart_resolution_m=0.25), ramp_scans, False)
    assert all(e.info["lookahead"] == 0 for e in streamed)
    np.testing.assert_array_equal(streamed[-1].mean, ref.mean)


def test_lookahead_options():
    with pytest.raises(ConfigError, match=r"lookahead must be an integer in \[0, 1\], got 2"):
        DeskewSettings(lookahead=2)
    with pytest.raises(ConfigError, match="fused_prior"):
        DeskewSettings(lookahead=1, fused_prior=True)
    # Without a de-skew there is nothing to look ahead for.
    off = DeskewSettings(enabled=False, doppler_shift=False, lookahead=1)
    assert CorrelativeEstimator(deskew=off).lookahead == 0


class _Recorder:
    """A fake estimator that records what it is called with."""

    name = "rec"

    def __init__(self, lookahead: int) -> None:
        self.calls: list[tuple] = []
        if lookahead:
            self.lookahead = lookahead

    def _answer(self, previous, current, upcoming):
        self.calls.append((previous and previous.timestamp, current.timestamp,
                           upcoming and upcoming.timestamp))
        if previous is None:
            return invalid_estimate("rec", "no previous scan")
        return Estimate(mean=np.zeros(3), cov=np.eye(3) * 1e-4, name="rec")


class _Causal(_Recorder):
    def estimate(self, previous, current):  # no `upcoming` keyword at all
        return self._answer(previous, current, None)


class _Ahead(_Recorder):
    def estimate(self, previous, current, *, upcoming=None):
        return self._answer(previous, current, upcoming)


def test_pipeline_passes_upcoming_exactly_when_asked(scan_factory, caplog):
    scans = [scan_factory(t0=T0 + 250_000 * k) for k in range(5)]
    ts = [s.timestamp for s in scans]
    ahead, causal = _Ahead(1), _Causal(0)
    pipe = Pipeline(estimators={"a": ahead, "c": causal}, fuser=create_fuser("none", source="a"))
    assert pipe.lookahead == 1
    traj = pipe.run(scans, progress=False)
    assert list(traj.timestamps) == ts
    assert ahead.calls == [(ts[k - 1], ts[k], ts[k + 1] if k + 1 < 5 else None)
                           for k in range(1, 5)]
    assert causal.calls == [(ts[k - 1], ts[k], None) for k in range(1, 5)]
    # max_scans: the upcoming scan never reaches past the scans run.
    ahead.calls.clear()
    pipe.run(scans, progress=False, max_scans=3)
    assert ahead.calls == [(ts[0], ts[1], ts[2]), (ts[1], ts[2], None)]
    # A streaming caller (Pipeline.step without upcoming) passes none.
    assert "WARNING" not in caplog.text  # run() gives every pair but the last its scan
    ahead.calls.clear()
    pipe.reset()
    for s in scans[:3]:
        pipe.step(s)
    assert [c[2] for c in ahead.calls] == [None, None]
    assert caplog.text.count("use a one-scan lookahead, but Pipeline.step") == 1
    ahead.calls.clear()
    pipe.step(scans[3], upcoming=scans[4])
    assert ahead.calls == [(ts[2], ts[3], ts[4])]


def test_pipeline_bridges_a_corrupt_scan_in_order_with_lookahead(sim_log, tmp_path):
    import shutil

    log_dir = tmp_path / "log"
    shutil.copytree(sim_log, log_dir)
    RadarLog(log_dir).scan_path(4).write_bytes(b"not a png")
    ahead = _Ahead(1)
    pipe = Pipeline(estimators={"a": ahead}, fuser=create_fuser("none", source="a"))
    traj = pipe.run(RadarLog(log_dir), progress=False, read_ahead=0)
    ts = [int(t) for t in RadarLog(log_dir).timestamps]
    assert list(traj.timestamps) == ts  # the bridged scan keeps its place
    assert [i for i, _ in traj.skipped] == [4]
    assert traj.bridged[3]  # relative pose 3 is scan 4's
    # Scan 3's upcoming is the next *readable* scan, 5; scan 5 is matched against 3.
    assert (ts[2], ts[3], ts[5]) in ahead.calls and (ts[3], ts[5], ts[6]) in ahead.calls


def test_compare_shares_a_lookahead_estimator_and_passes_upcoming(sim_log):
    opts = {"correlative": {"cart_pixels": 64}}  # the default lookahead
    methods = {
        "raw": PipelineConfig(estimators=("correlative",), fuser="none",
                              estimator_options=opts),
        "raw again": PipelineConfig(estimators=("correlative",), fuser="none",
                                    estimator_options=opts),
    }
    res = compare(RadarLog(sim_log), methods, progress=False)
    single = Pipeline.from_config(methods["raw"]).run(RadarLog(sim_log), progress=False)
    for r in res:
        np.testing.assert_array_equal(r.trajectory.relative, single.relative)


def test_training_twist_mirrors_the_lookahead(sim_log):
    lg = RadarLog(sim_log)
    causal, ahead = DeskewSettings(lookahead=0), DeskewSettings()
    for k in (1, 5, len(lg) - 1):
        scan = lg[k]
        tw = training_twist(lg, k, scan, ahead)
        if k + 1 < len(lg):
            dt = (int(lg.timestamps[k + 1]) - int(lg.timestamps[k])) * 1e-6
            want = se2_log(lg.gt_relative(k + 1))[2] / dt  # the sweep of scan k
        else:  # the last scan: inference's causal estimate, as without lookahead
            want = training_twist(lg, k, scan, causal)[2]
        assert tw[2] == pytest.approx(want, abs=1e-12)
    dt = (int(lg.timestamps[5]) - int(lg.timestamps[4])) * 1e-6
    assert training_twist(lg, 5, lg[5], causal)[2] == pytest.approx(
        se2_log(lg.gt_relative(5))[2] / dt, abs=1e-12
    )
