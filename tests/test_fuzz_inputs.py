"""Fuzzing the text inputs of a log and the environment's step.

Property: every input is accepted, or raises a :class:`FusionOdomError` (for the
environment also Gymnasium's own errors); nothing else escapes. Where an input is
accepted, what was read is checked against what was written.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fusionodom.errors import FusionOdomError
from fusionodom.io import LogWriter, RadarConfig, RadarLog, read_odometry_csv
from fusionodom.io.boreas_poses import BOREAS_POSE_COLUMNS, read_boreas_radar_poses
from fusionodom.io.ground_truth import ODOMETRY_COLUMNS

FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))

# Cells that break parsers: numbers at and beyond int64/float limits, non-numbers, blanks.
CELL = st.one_of(
    st.integers(-(2**70), 2**70).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["", " ", "nan", "inf", "-inf", "1e400", "0x10", "1_000", "١٢", "\ufeff1"]),
    st.text(max_size=8),
)


NUMBER = st.one_of(
    st.integers(-(2**70), 2**70).map(str),
    st.integers(0, 2**62).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
)


# Rows of the header's width with mostly numeric cells, so parsing gets past the shape check.
def _rows(width):
    cell = st.one_of(NUMBER, NUMBER, NUMBER, CELL)
    return st.lists(st.lists(cell, min_size=width, max_size=width), max_size=6)


def _dir() -> Path:
    return Path(tempfile.mkdtemp(prefix="fuzz-"))


def _accept_or_fusionodom_error(fn):
    try:
        return fn()
    except FusionOdomError:
        return None


@FUZZ
@given(
    st.one_of(
        st.text(max_size=300),
        st.lists(st.tuples(CELL, CELL), max_size=12).map(
            lambda rows: "\n".join(f"{a} {b}" for a, b in rows)
        ),
        st.lists(st.tuples(NUMBER, st.sampled_from(["0", "1", "2", "-1", ""])), max_size=12).map(
            lambda rows: "\n".join(f"{a} {b}" for a, b in rows)
        ),
    )
)
def test_radar_timestamps(text):
    d = _dir()
    (d / "radar").mkdir()
    (d / "radar.timestamps").write_text(text, encoding="utf-8", errors="surrogatepass")
    log = _accept_or_fusionodom_error(lambda: RadarLog(d, dataset="sim"))
    if log is not None:
        assert len(log) >= 1 and np.all(np.diff(log.timestamps) > 0)


def _csv(header, rows) -> str:
    return "\n".join([",".join(header)] + [",".join(r) for r in rows]) + "\n"


GT_READERS = {
    "radar_odometry.csv": (read_odometry_csv, ODOMETRY_COLUMNS),
    "radar_poses.csv": (read_boreas_radar_poses, BOREAS_POSE_COLUMNS),
}


@pytest.mark.parametrize("name", GT_READERS)
@FUZZ
@given(data=st.data(), skip_bad=st.booleans())
def test_ground_truth_csv(name, data, skip_bad):
    reader, columns = GT_READERS[name]
    width = len(columns)
    text = data.draw(
        st.one_of(
            st.text(max_size=300),
            st.lists(st.lists(CELL, min_size=width - 3, max_size=width + 1), max_size=6).map(
                lambda rows: _csv(columns, rows)
            ),
            _rows(width).map(lambda rows: _csv(columns, rows)),
            _rows(8).map(lambda rows: _csv(columns[:8], rows)),  # Oxford without radar columns
        )
    )
    p = _dir() / name
    p.write_text(text, encoding="utf-8", errors="surrogatepass")
    table = _accept_or_fusionodom_error(lambda: reader(p, skip_bad=skip_bad))
    if table is not None:
        assert table.poses.shape == (len(table), 3) and np.all(np.isfinite(table.poses))
        assert len(set(zip(table.destination, table.source, strict=True))) == len(table)


JSON = st.recursive(
    st.one_of(
        st.none(),
        st.booleans(),
        st.integers(-(2**70), 2**70),
        st.floats(allow_nan=True, allow_infinity=True),
        st.text(max_size=10),
        st.sampled_from(["oxford", "boreas", "rdd", "sim", "auto", "even_up", "byte10"]),
    ),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner),
    max_leaves=6,
)
KEYS = st.sampled_from(
    ["bin_size_m", "range_offset_m", "encoder_size", "doppler_beta_s", "chirp", "dataset", "x"]
)


@pytest.fixture(scope="module")
def one_scan_log(tmp_path_factory):
    from conftest import make_scan

    path = tmp_path_factory.mktemp("fuzzlog") / "log"
    with LogWriter(path, config=RadarConfig(bin_size_m=0.25)) as w:
        w.write(make_scan())
        w.write(make_scan(t0=1_600_000_000_250_000, seed=1))
    return path


@FUZZ
@given(st.one_of(st.dictionaries(KEYS, JSON, max_size=6), JSON, st.text(max_size=50)))
def test_radar_config_json(one_scan_log, data):
    text = data if isinstance(data, str) else json.dumps(data)
    (one_scan_log / "radar_config.json").write_text(text)
    log = _accept_or_fusionodom_error(lambda: RadarLog(one_scan_log))
    if log is not None:
        scan = _accept_or_fusionodom_error(lambda: log[1])
        if scan is not None:
            assert np.isfinite(scan.max_range_m) and scan.bin_size_m > 0


@pytest.fixture(scope="module")
def env(one_scan_log, tmp_path_factory):
    from conftest import make_scan

    from fusionodom.envs import RadarReplayEnv

    path = tmp_path_factory.mktemp("fuzzenv") / "log"
    scans = [make_scan(t0=1_600_000_000_000_000 + k * 250_000, seed=k) for k in range(4)]
    ts = np.array([s.timestamp for s in scans])
    with LogWriter(path, config=RadarConfig(bin_size_m=0.25, chirp="even_up")) as w:
        for s in scans:
            w.write(s)
        w.write_odometry(ts[:-1], ts[1:], np.tile([1.0, 0.0, 0.01], (3, 1)))
    return RadarReplayEnv(logs=[path])


ACTION = st.one_of(
    st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=5),
    st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=3),
    st.lists(st.lists(st.floats(), max_size=3), max_size=3),
    st.text(max_size=5),
    st.none(),
    st.integers(),
)


@FUZZ
@given(st.lists(ACTION, min_size=1, max_size=6))
def test_env_step(env, actions):
    env.reset(options={"start": 0})
    for a in actions:
        try:
            _, reward, term, trunc, info = env.step(a)
        except (FusionOdomError, gymnasium.error.Error):
            continue
        assert np.isfinite(reward) and np.all(np.isfinite(info["agent_pose"]))
        if term or trunc:
            env.reset(options={"start": 0})
