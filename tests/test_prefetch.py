"""Read-ahead of decoded scans: order, errors and stopping (fusionodom.io.prefetch)."""

import threading

import numpy as np
import pytest

from fusionodom.errors import ConfigError, LogFormatError
from fusionodom.io import LogWriter, RadarConfig, RadarLog
from fusionodom.io.prefetch import prefetch
from fusionodom.pipeline import Pipeline, PipelineConfig


def test_items_come_out_in_order_and_complete():
    assert list(prefetch(iter(range(100)), depth=3)) == list(range(100))
    assert list(prefetch(range(5), depth=0)) == [0, 1, 2, 3, 4]


def test_production_runs_in_another_thread():
    main = threading.get_ident()
    threads = list(prefetch((threading.get_ident() for _ in range(3)), depth=1))
    assert all(t != main for t in threads)


def test_source_error_is_raised_at_its_position():
    def source():
        yield 1
        yield 2
        raise LogFormatError("scan 3 is truncated")

    out = []
    with pytest.raises(LogFormatError, match="truncated"):
        for x in prefetch(source(), depth=2):
            out.append(x)
    assert out == [1, 2]


def test_break_stops_the_thread_after_at_most_depth_extra_items():
    produced = []

    def source():
        for i in range(1000):
            produced.append(i)
            yield i

    gen = prefetch(source(), depth=2)
    for x in gen:
        if x == 4:
            break
    gen.close()
    assert len(produced) <= 5 + 2 + 1
    assert not any(t.name == "fusionodom-prefetch" for t in threading.enumerate())


@pytest.mark.parametrize("depth", [-1, 1.5, True])
def test_bad_depth_is_a_config_error(depth):
    with pytest.raises(ConfigError, match="depth"):
        list(prefetch(range(3), depth=depth))


def _log(tmp_path, scan_factory, n=6):
    scans = [scan_factory(t0=1_600_000_000_000_000 + k * 250_000, seed=k) for k in range(n)]
    with LogWriter(tmp_path / "log", config=RadarConfig(bin_size_m=0.25, chirp="even_up")) as w:
        for s in scans:
            w.write(s)
    return RadarLog(tmp_path / "log")


def test_pipeline_with_read_ahead_is_bit_identical(tmp_path, scan_factory):
    log = _log(tmp_path, scan_factory)
    cfg = PipelineConfig(estimator_options={"correlative": {"cart_pixels": 64}})
    plain = Pipeline.from_config(cfg).run(log, progress=False, read_ahead=0)
    ahead = Pipeline.from_config(cfg).run(log, progress=False, read_ahead=2)
    np.testing.assert_array_equal(plain.relative, ahead.relative)
    np.testing.assert_array_equal(plain.timestamps, ahead.timestamps)
    for name in plain.estimates:
        np.testing.assert_array_equal(plain.estimates[name], ahead.estimates[name])


def test_read_ahead_stops_at_max_scans(tmp_path, scan_factory):
    log = _log(tmp_path, scan_factory)
    p = log.scan_path(4)
    p.write_bytes(p.read_bytes()[:50])  # corrupt, but past max_scans: never read
    cfg = PipelineConfig(estimator_options={"correlative": {"cart_pixels": 64}})
    traj = Pipeline.from_config(cfg).run(log, progress=False, max_scans=3, read_ahead=2)
    assert len(traj.timestamps) == 3
    assert traj.skipped == () and log.skipped == []
