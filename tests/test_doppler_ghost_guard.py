"""The radial stage's 2r ghost gate, against known motion on a synthetic scene."""

from __future__ import annotations

import numpy as np
import pytest
from synthetic_radar import Scene, render_scan, rich_scene, segment

from fusionodom.errors import ConfigError
from fusionodom.estimators.doppler import RadialSettings, radial_velocities

V = np.array([4.47, 0.0])  # body velocity (m/s): the wall route's speed, straight ahead
KW = dict(bins=1000, bin_size=0.0876, chirp="even_up", counts_per_db=2.0, noise=0.04, seed=1)


def _scene(ghost: bool) -> Scene:
    """Scattered reflectors and a strong car back 12 m ahead, square to the forward rows.

    With ``ghost`` the car back's ego double bounce is added as the simulator models it:
    a copy at twice the range, seen with twice the closing speed (a point at ``2p``
    moving at ``−V`` in the world, the sensor at rest at the origin), 22 dB below it at
    10 m and falling as ``r⁻²``.
    """
    face = segment((12.0, -1.0), (12.0, 1.0), amp=200.0)
    sc = rich_scene(3, radius=40.0) + face
    if ghost:
        r = np.hypot(*face.points.T)
        amp = face.amps * 10 ** (-22.0 / 10.0) * (10.0 / r) ** 2
        sc = sc + Scene(2.0 * face.points, amp, np.tile(-V, (r.size, 1)))
    return sc


def _forward_error(ghost: bool, guard_bins: int) -> float:
    """Mean ``u − u_true`` (m/s) of the accepted pairs within 6° of straight ahead."""
    scan = render_scan(_scene(ghost), (0.0, 0.0, 0.0), body_velocity=V, **KW)
    rm = radial_velocities(scan, RadialSettings(ghost_2r_guard_bins=guard_bins))
    fwd = np.abs(np.angle(np.exp(1j * rm.azimuth))) < np.radians(6.0)
    assert fwd.sum() >= 10
    u_true = V[0] * np.cos(rm.azimuth[fwd]) + V[1] * np.sin(rm.azimuth[fwd])
    return float(np.mean(rm.u[fwd] - u_true))


def test_gate_removes_the_ghosts_pull_towards_twice_the_speed():
    clean = _forward_error(ghost=False, guard_bins=0)
    # Without the gate the ghost's correlation lobe at twice the shift pulls the
    # forward pairs' |u| up (about +0.1 m/s here, 2 % of u); gated, they read what the
    # ghost-free scene reads (the synthetic's own +0.04 m/s included).
    assert _forward_error(ghost=True, guard_bins=0) - clean > 0.06
    assert abs(_forward_error(ghost=True, guard_bins=2) - clean) < 0.015


def test_gate_leaves_a_ghost_free_scene_alone():
    # The gate also hides the static scene at 2r; translated with the pair's shift it
    # does not move the static scene's peak.
    assert abs(_forward_error(ghost=False, guard_bins=2) - _forward_error(False, 0)) < 0.005


@pytest.mark.parametrize("bins", [-1, 1.5])
def test_gate_settings_are_checked(bins):
    with pytest.raises(ConfigError):
        RadialSettings(ghost_2r_guard_bins=bins)
