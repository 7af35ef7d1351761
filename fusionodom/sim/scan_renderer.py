"""Render one radar scan of a scene: from scatterers to uint8 polar rows.

For each scan the renderer

1. gathers the static scatterers within range (tile index), the agents' ones and a
   fresh draw of the leaves of the foliage within range;
2. finds, for every scatterer, the row whose beam sweeps across it, solving
   ``a_j = bearing_j(p)`` by fixed-point iteration with the sensor pose of row ``j``
   (the sensor moves during the sweep);
3. forms (scatterer, row) pairs for every row whose antenna gain towards it (main
   lobe, sidelobes, floor) keeps its return at −30 dB of the noise or more (at most
   ``beam_rows`` either side) and evaluates, with the exact sensor pose, sensor
   velocity and agent pose at that row's own timestamp:

   * range ``r = |p − o_j|``, bearing, and angle off the row's azimuth ``Δθ``;
   * closing speed ``u = (v_sensor − v_target) · e`` (``e``: unit line of sight);
   * apparent range ``r' = r + c_j β u`` (``c_j = ±1``: up/down chirp);
   * power ``P = K σ f(θ_inc) G(Δθ) r⁻⁴ H(r) · T_foliage · visible``;
   * phase ``4π r / λ + φ₀``;

4. adds multipath ghosts (mirror images seen through mirror walls are scatterers of
   their own; double bounces off the ego vehicle appear at ``2r`` with ``2u``);
5. deposits the complex amplitudes ``√P e^{jφ}`` into the range bins by linear
   interpolation (which keeps each return's centroid at its fractional bin), adds
   transmitter leakage, receiver noise and ground clutter, convolves each row with the
   range response (FFT with the beat-domain window) and converts ``|·|²`` to uint8.

Coherent summation of many scatterers per resolution cell gives speckle by itself.
Step 1 and the row assignment of step 2 live in :mod:`fusionodom.sim.gather`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft
from numpy.typing import NDArray

from fusionodom.sim.artefacts import render_artefacts
from fusionodom.sim.gather import Candidates, ScanGeometry, assign_rows, gather
from fusionodom.sim.occlusion import OcclusionBuffer
from fusionodom.sim.sensor import SensorModel
from fusionodom.sim.world import Scene

__all__ = ["ScanRenderer", "receiver_back_end", "render_scan"]

_TWO_PI = 2.0 * np.pi
#: Specular lobe width (rad, standard deviation): a facet a few wavelengths wide.
_SPECULAR_SIGMA = np.radians(2.5)
#: A face within this angle of square to the line of sight can return a 2r ghost.
_GHOST_2R_COS = float(np.cos(np.radians(6.0)))
#: Flat indices into the ``(A, nfft)`` bin field, and the real and imaginary parts added.
_Deposit = tuple[NDArray[np.int32], NDArray[np.float32], NDArray[np.float32]]


class ScanRenderer:
    """Renders the scans of one scene in two stages.

    :meth:`field` (the front end: geometry, visibility, Doppler, deposits, noise)
    produces the complex bin field of a scan; :func:`receiver_back_end` turns it into
    uint8 rows (range FFT, window, magnitude, log scale). :meth:`render` does both;
    :func:`fusionodom.sim.write_log` runs the back end on its writer thread so both CPU
    cores work. The result is the same either way.

    Args:
        scene: what is there.
        model: the sensor.
    """

    def __init__(self, scene: Scene, model: SensorModel) -> None:
        self.scene = scene
        self.model = model

    def render(self, geo: ScanGeometry, rng: np.random.Generator) -> NDArray[np.uint8]:
        """Render one scan as ``(A, B)`` uint8 polar rows.

        Args:
            geo: timing and ego motion of this scan (:func:`scan_geometry`).
            rng: this scan's random generator (leaves, receiver noise).
        """
        return receiver_back_end(self.field(geo, rng), self.model)

    def field(
        self, geo: ScanGeometry, rng: np.random.Generator, out: NDArray[np.complex64] | None = None
    ) -> NDArray[np.complex64]:
        """The ``(A, nfft)`` complex bin field of one scan, before the range window.

        Args:
            geo: timing and ego motion of this scan (:func:`scan_geometry`).
            rng: this scan's random generator (leaves, receiver noise).
            out: a buffer to fill (reused between scans to avoid page faults).
        """
        scene, model = self.scene, self.model
        cfg = model.config
        a = cfg.num_azimuths
        cand, occ = gather(scene, model, geo, rng)
        n = len(cand.sc)

        deposits: list[_Deposit] = []
        if n:
            j0 = assign_rows(cand.approx_xy, model, geo)
            bore = _scatterer_power(cand, j0, model, geo, occ)
            ii = np.flatnonzero(bore.keep)
            # Each scatterer in as many rows as its power keeps it visible (exact bound).
            width = model.rows_needed(bore.power[ii])
            groups = []
            for w in np.unique(width):
                sel = ii[width == w]
                offs = np.arange(-w, w + 1)
                groups.append(
                    (np.repeat(sel, offs.size), (j0[sel][:, None] + offs[None, :]).ravel() % a)
                )
            if groups:
                pi = np.concatenate([g[0] for g in groups])
                pj = np.concatenate([g[1] for g in groups])
                deposits = _pairs(cand, pi, pj, bore, model, geo)

        # Noise and clutter first (they overwrite the buffer), then leakage and returns.
        field = out if out is not None else np.empty((a, model.nfft), np.complex64)
        _add_receiver(field, scene, model, geo, rng)
        render_artefacts(field, model, geo, rng, occ)  # streaks, vehicle returns, clutter
        if deposits:
            # Interleaved (re, im) float32 view of the complex field: one add.at.
            flat = field.view(np.float32).reshape(-1)
            idx = np.concatenate([o[0] for o in deposits]) * np.int32(2)
            np.add.at(
                flat,
                np.concatenate([idx, idx + 1]),
                np.concatenate([o[1] for o in deposits] + [o[2] for o in deposits]),
            )
        return field


def receiver_back_end(field: NDArray[np.complex64], model: SensorModel) -> NDArray[np.uint8]:
    """Range spectrum of a bin field → uint8 rows: FFT, window, inverse FFT, ``|·|``, log.

    Convolving each row with the range impulse response ``h`` (the window's transform)
    as ``IFFT(FFT(field) · W)``; then :meth:`SensorModel.to_counts`. Overwrites ``field``.
    """
    spec = sfft.fft(field, axis=1, overwrite_x=True)
    spec *= model.range_window[None, :]
    z = sfft.ifft(spec, axis=1, overwrite_x=True)
    return model.to_counts(np.abs(z[:, : model.config.num_bins]))


def render_scan(
    scene: Scene, model: SensorModel, geo: ScanGeometry, rng: np.random.Generator
) -> NDArray[np.uint8]:
    """Render one scan of ``scene`` (a one-off :class:`ScanRenderer`)."""
    return ScanRenderer(scene, model).render(geo, rng)


@dataclass(frozen=True, eq=False)
class _Sight:
    """Lines of sight from the sensor to scatterers ``pi`` at the times of rows ``pj``.

    Attributes:
        dx: ``(P,)`` scatterer minus sensor position, world x (m, float32).
        dy: ``(P,)`` the same, world y.
        r: ``(P,)`` range (m, float32, at least 1 mm).
        moving: indices (into ``pi``) of the pairs whose scatterer belongs to an agent.
        rx: ``(len(moving),)`` those scatterers' offsets from their owner's origin,
            world x (m).
        ry: the same, world y.
    """

    dx: NDArray[np.float32]
    dy: NDArray[np.float32]
    r: NDArray[np.float32]
    moving: NDArray[np.intp]
    rx: NDArray[np.float64]
    ry: NDArray[np.float64]


def _sight(
    cand: Candidates, pi: NDArray[np.intp], pj: NDArray[np.intp], geo: ScanGeometry
) -> _Sight:
    """Scatterers ``pi`` seen from the sensor at the times of rows ``pj``.

    Static scatterers (owner 0) are where they are; agents' are moved with their
    owner's pose at that row's time. Positions are subtracted in float64 (world
    coordinates reach kilometres), the offsets kept in float32.
    """
    xy = cand.sc.xy[pi]
    px, py = xy[:, 0].copy(), xy[:, 1].copy()
    moving = np.flatnonzero(cand.owner[pi] != 0)
    rx = ry = np.zeros(0)
    if moving.size:
        op = cand.pose_tab[cand.owner[pi[moving]], pj[moving]]
        c, s = np.cos(op[:, 2]), np.sin(op[:, 2])
        bx, by = px[moving], py[moving]
        rx = c * bx - s * by
        ry = s * bx + c * by
        px[moving] = op[:, 0] + rx
        py[moving] = op[:, 1] + ry
    sp = geo.poses[pj]
    dx = (px - sp[:, 0]).astype(np.float32)
    dy = (py - sp[:, 1]).astype(np.float32)
    r = np.maximum(np.hypot(dx, dy), np.float32(1e-3))
    return _Sight(dx=dx, dy=dy, r=r, moving=moving, rx=rx, ry=ry)


@dataclass(frozen=True, eq=False)
class _Boresight:
    """What each candidate scatterer returns on boresight, at the row that sweeps it.

    Attributes:
        keep: ``(N,)`` whether it can show above the noise at all (visible and
            ≥ −30 dB).
        power: ``(N,)`` its boresight power (noise units, float32).
        ghost: ``(N,)`` whether it also returns a double-bounce ghost via the ego
            vehicle (a flat metal face within 6° of square to the line of sight and
            within ``ghost_2r_max_range_m``).
    """

    keep: NDArray[np.bool_]
    power: NDArray[np.float32]
    ghost: NDArray[np.bool_]


def _scatterer_power(
    cand: Candidates,
    j0: NDArray[np.intp],
    model: SensorModel,
    geo: ScanGeometry,
    occ: OcclusionBuffer,
) -> _Boresight:
    """Boresight power of every scatterer at the row that sweeps across it.

    Visibility, foliage transmission and the incidence law depend on the line of
    sight, which turns by a negligible amount while the beam crosses a scatterer
    (a few rows, ~2 ms), so they are evaluated once, at row ``j0``. The incidence law
    is ``cos²θ + k_s exp(−(1 − cos θ) / σ_s²)``, whose specular lobe is the Gaussian
    ``exp(−θ² / 2σ_s²)`` to second order in the small angles where it matters.
    """
    cfg = model.config
    sc = cand.sc
    sight = _sight(cand, np.arange(len(sc)), j0, geo)
    dx, dy, r, moving = sight.dx, sight.dy, sight.r, sight.moving
    alpha = np.arctan2(dy, dx) - geo.poses[j0, 2].astype(np.float32)
    # Incidence: the normal turns with its owner.
    nx = sc.normal[:, 0].copy()
    ny = sc.normal[:, 1].copy()
    if moving.size:
        th = cand.pose_tab[cand.owner[moving], j0[moving], 2]
        c, s = np.cos(th).astype(np.float32), np.sin(th).astype(np.float32)
        nx[moving], ny[moving] = c * nx[moving] - s * ny[moving], s * nx[moving] + c * ny[moving]
    iso = (nx == 0) & (ny == 0)
    cos_inc = -(nx * dx + ny * dy) / r
    cos_inc = np.where(sc.two_sided, np.abs(cos_inc), cos_inc)
    np.clip(cos_inc, 0.0, 1.0, out=cos_inc)
    f_inc = cos_inc * cos_inc + sc.specular * np.exp(
        (cos_inc - 1.0) * np.float32(1.0 / _SPECULAR_SIGMA**2)
    )
    f_inc = np.where(iso, np.float32(1.0), f_inc)
    # Occlusion (real scatterers) or seen through its mirror (ghosts), and foliage.
    cell = occ.cell_of(alpha)
    real = sc.mirror < 0
    vis = np.where(real, occ.visible(cell, r, sc.segment), occ.seen_through(cell, sc.mirror))
    trans = occ.foliage_loss(cell, np.where(real, r, np.minimum(r, occ.z[cell])))
    gain_r = model.range_gain(r).astype(np.float32)
    power = (np.float32(model.radar_constant) * sc.rcs) * f_inc * gain_r * trans
    keep = vis & (power > 1e-3) & (r <= cfg.max_range_m + 1.0)
    # A double bounce via the ego car needs the face square to the line of sight.
    ghost = sc.ghost_2r & (cos_inc >= _GHOST_2R_COS) & (r <= cfg.ghost_2r_max_range_m)
    return _Boresight(keep=keep, power=power.astype(np.float32), ghost=ghost)


def _pairs(
    cand: Candidates,
    pi: NDArray[np.intp],
    pj: NDArray[np.intp],
    bore: _Boresight,
    model: SensorModel,
    geo: ScanGeometry,
) -> list[_Deposit]:
    """Evaluate (scatterer, row) pairs at the row's own time: their bin deposits.

    Range, bearing and closing speed use the exact sensor pose and velocity of the
    row's timestamp (and the agent's pose then), through :func:`_sight`; the rest
    runs in float32.
    """
    cfg = model.config
    sight = _sight(cand, pi, pj, geo)
    dx, dy, r, moving = sight.dx, sight.dy, sight.r, sight.moving
    row_dir = (geo.poses[:, 2] + model.azimuths).astype(np.float32)
    dtheta = np.arctan2(dy, dx) - row_dir[pj]
    dtheta = np.mod(dtheta + np.float32(np.pi), np.float32(_TWO_PI)) - np.float32(np.pi)
    power = bore.power[pi] * model.beam_gain(dtheta)
    # Closing speed u = (v_sensor − v_target) · e, e = (dx, dy) / r.
    sv = geo.velocity.astype(np.float32)[pj]
    vx, vy = sv[:, 0], sv[:, 1]
    if moving.size:
        # Target point velocity: owner velocity + ω × (point − origin).
        ov = cand.vel_tab[cand.owner[pi[moving]], pj[moving]]
        vx[moving] -= (ov[:, 0] - ov[:, 2] * sight.ry).astype(np.float32)
        vy[moving] -= (ov[:, 1] + ov[:, 2] * sight.rx).astype(np.float32)
    u = (vx * dx + vy * dy) / r
    keep = np.flatnonzero(power > 1e-3)  # 30 dB below the noise: invisible even summed
    if keep.size == 0:
        return []
    amp = np.sqrt(power[keep])
    r_k, u_k, rows = r[keep], u[keep], pj[keep]
    shift = model.chirp[rows].astype(np.float32) * np.float32(cfg.doppler_beta_s)
    phase = np.float32(4.0 * np.pi / cfg.wavelength_m) * r_k
    phase += cand.sc.phase[pi[keep]]
    out = [_deposit(rows, r_k + shift * u_k, amp, phase, model)]
    # Double bounce via the ego vehicle: twice the range, twice the closing speed.
    g2 = np.flatnonzero(bore.ghost[pi[keep]])
    if g2.size:
        # The extra bounce off the ego car spreads as σ_ego / 4πr²: −22 dB at 10 m.
        amp2 = amp[g2] * (np.float32(10 ** (cfg.ghost_2r_db / 20.0) * 10.0) / r_k[g2])
        out.append(
            _deposit(rows[g2], 2.0 * (r_k[g2] + shift[g2] * u_k[g2]), amp2, 2.0 * phase[g2], model)
        )
    return out


def _deposit(
    rows: NDArray[np.intp],
    r_app: NDArray[np.float32],
    amp: NDArray[np.float32],
    phase: NDArray[np.float32],
    model: SensorModel,
) -> _Deposit:
    """Split complex amplitudes between the two nearest bins (linear interpolation).

    Returns flat indices into the ``(A, nfft)`` field and the real / imaginary weights.
    """
    cfg = model.config
    nfft = model.nfft
    pos = (r_app - np.float32(cfg.range_offset_m)) * np.float32(1.0 / cfg.bin_size_m) - np.float32(
        0.5
    )
    i0 = np.floor(pos)
    f = pos - i0
    ok = (i0 >= 0) & (i0 < nfft - 1)
    i0 = i0[ok].astype(np.int32)
    f, rows = f[ok], rows[ok]
    ar = amp[ok] * np.cos(phase[ok])
    ai = amp[ok] * np.sin(phase[ok])
    base = rows.astype(np.int32) * np.int32(nfft) + i0
    g = np.float32(1.0) - f
    return (
        np.concatenate([base, base + 1]),
        np.concatenate([ar * g, ar * f]),
        np.concatenate([ai * g, ai * f]),
    )


def _add_receiver(
    field: NDArray[np.complex64],
    scene: Scene,
    model: SensorModel,
    geo: ScanGeometry,
    rng: np.random.Generator,
) -> None:
    """Fill the bin field with receiver noise and ground clutter, then add leakage.

    Noise and clutter are circular complex random values, placed before the range
    window so that, as in real data, the window correlates them over neighbouring
    bins; the input variance is scaled by ``1 / Σh²`` so the noise power after the
    window is 1. The clutter power falls as ``(10 m / r)²`` from its level at 10 m.
    Bins beyond ``num_bins`` (FFT padding) are zeroed.
    """
    cfg = model.config
    a, nb = cfg.num_azimuths, cfg.num_bins
    ranges = cfg.range_offset_m + (np.arange(nb) + 0.5) * cfg.bin_size_m
    s_mid = float(scene.ego.profile.s_at(geo.t_rows[a // 2]))
    cnr10 = 10 ** (scene.clutter_at(s_mid) / 10.0)
    rr = np.maximum(ranges, 2.0)
    var = (1.0 + cnr10 * (10.0 / rr) ** 2) / model.noise_gain
    model.fill_complex_noise(rng, field, var)
    # Receiver self-interference in the first bins (the same every row).
    leak_r = ranges <= 1.5
    if np.any(leak_r):
        lr = np.maximum(ranges[leak_r], 0.0)
        amp = np.sqrt(10 ** ((cfg.leakage_db - 8.0 * lr) / 10.0))
        phase = np.arange(lr.size) * 2.1  # a fixed, incoherent-looking phase per bin
        leak = (amp * np.exp(1j * phase)).astype(np.complex64)
        wobble = (1.0 + 0.1 * rng.standard_normal((a, 1))).astype(np.float32)
        field[:, : lr.size] += leak[None, :] * wobble
