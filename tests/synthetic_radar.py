"""Small synthetic radar scans for estimator tests: known reflectors, known motion.

Static world reflectors (points, and segments sampled densely) are rendered into a
polar image at the sensor pose of each azimuth row. Row ``k`` looks along azimuth
``α_k``; a reflector at sensor-frame range ``r`` and bearing ``b`` adds a Gaussian beam
(σ_az in azimuth) × Gaussian range response (σ_r) centred on the apparent range

    r + s_k · β · u,   u = (v_sensor − v_target) · (cos b, sin b),

with ``s_k = +1`` on up-chirp rows, ``−1`` on down-chirp rows, 0 without modulation
(docs/conventions.md). Moving targets are points with their own world velocity.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fusionodom.core import RadarScan
from fusionodom.geometry import compose, inverse, transform_points


@dataclass
class Scene:
    """World reflectors: ``points`` (N, 2) m, ``amps`` (N,), ``velocity`` (N, 2) m/s."""

    points: np.ndarray
    amps: np.ndarray
    velocity: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if self.velocity is None:
            self.velocity = np.zeros_like(self.points)

    def __add__(self, other: Scene) -> Scene:
        return Scene(
            np.concatenate([self.points, other.points]),
            np.concatenate([self.amps, other.amps]),
            np.concatenate([self.velocity, other.velocity]),
        )


def segment(p0, p1, amp=0.25, spacing=0.05) -> Scene:
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    n = max(2, int(np.linalg.norm(p1 - p0) / spacing))
    t = np.linspace(0, 1, n)[:, None]
    return Scene(p0 + t * (p1 - p0), np.full(n, amp))


def rich_scene(seed: int = 0, radius: float = 30.0, n_points: int = 160) -> Scene:
    """Scattered point reflectors plus a few wall segments: a feature-rich place."""
    rng = np.random.default_rng(seed)
    r = radius * np.sqrt(rng.uniform(0.02, 1.0, n_points))
    a = rng.uniform(0, 2 * np.pi, n_points)
    pts = np.stack([r * np.cos(a), r * np.sin(a)], 1)
    sc = Scene(pts, rng.uniform(0.5, 1.0, n_points))
    for _ in range(8):
        c = rng.uniform(-radius * 0.8, radius * 0.8, 2)
        d = rng.uniform(-1, 1, 2)
        d = d / np.linalg.norm(d) * rng.uniform(3, 10)
        sc = sc + segment(c - d / 2, c + d / 2, amp=rng.uniform(0.15, 0.3))
    return sc


def tunnel_scene(half_width: float = 4.0, length: float = 400.0) -> Scene:
    """Two long parallel walls along x with no structure along the track."""
    return segment((-length / 2, -half_width), (length / 2, -half_width)) + segment(
        (-length / 2, half_width), (length / 2, half_width)
    )


def render_scan(
    scene: Scene,
    pose,
    *,
    body_velocity=(0.0, 0.0),
    yaw_rate: float = 0.0,
    azimuths: int = 400,
    bins: int = 350,
    bin_size: float = 0.1,
    chirp: str = "none",
    beta: float = 0.049,
    t0: int = 1_600_000_000_000_000,
    row_dt_us: int = 625,
    sigma_az_deg: float = 0.6,
    sigma_r_bins: float = 1.2,
    noise: float = 0.04,
    distort: bool = False,
    seed: int = 0,
    counts_per_db: float | None = None,
) -> RadarScan:
    """Render one scan of ``scene`` from sensor ``pose`` = (x, y, θ) at the first row.

    With ``distort`` the sensor moves during the sweep with constant body velocity and
    yaw rate (each row rendered at its own pose); otherwise every row uses ``pose``.
    The Doppler shift always uses ``body_velocity`` (m/s, body frame). With
    ``counts_per_db`` the rows are log power, as a Navtech sensor writes them:
    ``counts_per_db · 10 log10(P / noise)`` (noise at 0 counts), unclipped above; without,
    ``255 · P`` clipped at 1.
    """
    rng = np.random.default_rng(seed)
    rows = np.arange(azimuths)
    az = (rows + 0.5) * 2 * np.pi / azimuths
    ts = t0 + row_dt_us * rows.astype(np.int64)
    if chirp == "even_up":
        sgn = np.where(rows % 2 == 0, 1.0, -1.0)
    elif chirp == "odd_up":
        sgn = np.where(rows % 2 == 1, 1.0, -1.0)
    else:
        sgn = np.zeros(azimuths)
    v_body = np.asarray(body_velocity, float)
    power = np.zeros((azimuths, bins))
    sig_a = np.deg2rad(sigma_az_deg)
    rr_lag = np.arange(-5, 6)
    for k in range(azimuths):
        p = np.asarray(pose, float)
        if distort:
            dt = (ts[k] - t0) * 1e-6
            w = yaw_rate * dt
            # Constant body twist: exact for zero yaw rate, second order otherwise.
            p = compose(p, np.array([v_body[0] * dt, v_body[1] * dt, w]))
        inv = inverse(p)
        q = transform_points(inv, scene.points)
        b = np.arctan2(q[:, 1], q[:, 0])
        da = (b - az[k] + np.pi) % (2 * np.pi) - np.pi
        sel = np.abs(da) < 3.5 * sig_a
        if not np.any(sel):
            continue
        r = np.hypot(q[sel, 0], q[sel, 1])
        e = np.stack([np.cos(b[sel]), np.sin(b[sel])], 1)
        # Target velocity in the sensor frame (rotate the world velocity by −θ).
        c, s = np.cos(p[2]), np.sin(p[2])
        vw = scene.velocity[sel]
        vt = np.stack([c * vw[:, 0] + s * vw[:, 1], -s * vw[:, 0] + c * vw[:, 1]], 1)
        u = ((v_body[None, :] - vt) * e).sum(1)
        rapp = r + sgn[k] * beta * u
        fb = rapp / bin_size - 0.5
        amp = scene.amps[sel] * np.exp(-0.5 * (da[sel] / sig_a) ** 2)
        centre = np.round(fb).astype(int)
        idx = centre[:, None] + rr_lag[None, :]
        val = amp[:, None] * np.exp(-0.5 * ((idx - fb[:, None]) / sigma_r_bins) ** 2)
        ok = (idx >= 0) & (idx < bins)
        np.add.at(power[k], idx[ok], val[ok])
    if counts_per_db is not None:
        # Exponential (speckle-like) receiver noise of mean `noise`, then the log scale.
        p = power + noise * rng.exponential(1.0, power.shape)
        power8 = np.clip(counts_per_db * 10.0 * np.log10(p / noise), 0, 255).astype(np.uint8)
    else:
        power = np.clip(power, 0, 1.0) + noise * rng.random(power.shape)
        power8 = (np.clip(power, 0, 1) * 255).astype(np.uint8)
    enc = np.round(az / (2 * np.pi) * 5600).astype(np.uint16) % 5600
    return RadarScan(
        power=power8,
        azimuths=enc / 5600.0 * 2 * np.pi,
        timestamps=ts,
        chirp=np.sign(sgn).astype(np.int8),
        bin_size_m=bin_size,
        range_offset_m=0.0,
        doppler_beta_s=beta,
        timestamp=int(t0),
        encoder=enc,
        flags=np.where(sgn > 0, 255, 0).astype(np.uint8),
    )
