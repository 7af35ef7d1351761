"""The radial stage's 2r ghost gate, against known motion on a synthetic scene."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from synthetic_radar import Scene, render_scan, rich_scene, segment

from fusionodom.errors import ConfigError
from fusionodom.estimators.doppler import RadialSettings, neighbour_pairs, radial_velocities
from fusionodom.radar.zigzag import DenoiseSettings, denoise_profiles_tensor, row_pair_shifts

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


def _dense_reference(scan, settings: RadialSettings):
    """``u`` and ``peak`` of the accepted pairs with the gate built densely (as first
    written), and the number of seeded pairs.

    A plain reference: masks over (rows × bins), seeds from ``np.median`` of each row,
    each pair's gate as the union of its seeds' intervals, every seeded pair correlated
    again in one batch.
    """
    up, down = neighbour_pairs(scan)
    lo = max(0, int(np.floor((settings.min_range_m - scan.range_offset_m) / scan.bin_size_m)))
    hi = min(scan.num_bins, int(np.ceil((settings.max_range_m - scan.range_offset_m)
                                        / scan.bin_size_m)))  # fmt: skip
    gain = 2.0 * scan.doppler_beta_s + (scan.timestamps[down] - scan.timestamps[up]) * 1e-6
    lag = int(np.ceil(settings.max_speed_m_s * np.max(np.abs(gain)) / scan.bin_size_m)) + 2
    first = np.minimum(up, down)
    raw = scan.power[:, lo:hi]
    prof = denoise_profiles_tensor(torch.from_numpy(raw.astype(np.float32)), settings.denoise)
    shift, peak, second = row_pair_shifts(prof, first, first + 1, lag)
    p, n = prof.numpy(), hi - lo
    bs, off = scan.bin_size_m, scan.range_offset_m
    r = off + (lo + np.arange(n) + 0.5) * bs
    drop = settings.counts_per_db * (settings.ghost_2r_level_db - settings.ghost_2r_min_snr_db
                                     - 20.0 * np.log10(r / 10.0))  # fmt: skip
    g = np.rint((2.0 * r - off) / bs - 0.5).astype(int) - lo
    strong = (p > 0) & (raw + drop > np.median(raw.astype(np.float32), axis=1)[:, None])
    seeds = np.zeros_like(strong)
    for row, j in zip(*np.nonzero(strong & (g >= 0) & (g < n)), strict=True):
        seeds[row, g[j]] = True
    m, redo = settings.ghost_2r_guard_bins, []
    gated = [k for k, a in enumerate(first) if seeds[a].any() or seeds[a + 1].any()]
    for k in gated:
        a, s = first[k], int(np.rint(shift[k]))
        gate = np.zeros(n, bool)
        for c in [*np.flatnonzero(seeds[a]), *(np.flatnonzero(seeds[a + 1]) - s)]:
            if 0 <= c < n:
                gate[max(c - m + min(s, 0), 0) : c + m + max(s, 0) + 1] = True
        gate_b = np.zeros(n, bool)  # a's gate moved by s
        gate_b[max(s, 0) : n + min(s, 0)] = gate[max(-s, 0) : n - max(s, 0)]
        redo += [np.where(gate, 0.0, p[a]), np.where(gate_b, 0.0, p[a + 1])]
    i = np.arange(len(gated)) * 2
    shift[gated], peak[gated], second[gated] = row_pair_shifts(
        torch.from_numpy(np.array(redo, np.float32)), i, i + 1, lag
    )
    u = -np.where(first == up, shift, -shift) * bs / gain
    keep = (peak >= settings.min_peak) & (second < settings.max_ambiguity * peak)
    keep &= np.abs(u) <= settings.max_speed_m_s
    return u[keep], peak[keep], len(gated)


def test_sparse_gate_matches_the_dense_gate_exactly():
    # Sparse profiles (hard 2.5 σ) and seeds down to the noise (−10 dB): many gated
    # pairs with overlapping gates (merged into runs), some over zeros only; every
    # radial velocity is the dense reference's, to the bit.
    settings = RadialSettings(
        denoise=DenoiseSettings(z_q=2.5, soft=False), ghost_2r_min_snr_db=-10.0
    )
    scan = render_scan(_scene(True), (0.0, 0.0, 0.0), body_velocity=V, **KW)
    u, peak, gated = _dense_reference(scan, settings)
    assert gated > 100
    rm = radial_velocities(scan, settings)
    assert np.array_equal(rm.u, u) and np.array_equal(rm.peak, peak)
