"""Artefacts of real spinning-radar scans that the scatterer model alone lacks.

Side by side with the real Boreas scan (``tests/data/boreas_log``; ``docs/simulator.md``),
a simulated scan of isolated curves and blobs on noise lacked three things:

* **Whole-azimuth bright streaks** (interference from other radars, the sensor's own
  artefacts): a few rows per scan whose power is raised over the whole range. Here each
  scan gets a Poisson number of streak rows (mean ``interference_rate``), each a burst
  of broadband complex noise ``interference_db`` (uniform range) over the receiver
  noise, slowly varying along range; a burst spills into the next row half the time.
* **Strong vehicle-fixed returns in the first metres** (roof rack, mounts, the car's
  own body): in the Boreas scan 15 % of the rows have a return of 120–157 counts
  (≈ 50–65 dB over the noise) between 1 and 5 m, concentrated in a rear sector. Here a
  few sensor-fixed patches (seeded by ``vehicle_seed``, the same in every scan, with a
  small level wobble) add coherent returns of ``vehicle_db`` at fixed (azimuth, range).
* **Dense extended clutter**: in the Boreas scan 20 % of the cells between 2 and 40 m are
  10 dB above their range's median (the simulated scan: 5 %). Here a world-fixed
  log-normal reflectivity texture (lattice value noise of ``clutter_cell_m`` cells,
  ``clutter_sigma_db`` spread, seeded by ``clutter_seed``) multiplies a diffuse
  clutter power ``clutter_db_at_10m · (10 m / r)^clutter_exponent`` with the receiver's
  range compensation, up to the first opaque surface of each azimuth cell (occlusion),
  drawn as complex Gaussian (speckled) amplitude, fresh each scan.

Each is on by default and has its own switch in :class:`ArtefactSettings`
(``SensorConfig.artefacts``). Everything is added to the complex bin field before the
range window, so the window shapes the artefacts like the returns.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from fusionodom.errors import CheckedSettings, ConfigError, setting

__all__ = ["ArtefactSettings", "add_artefacts", "clutter_texture_db", "render_artefacts"]


@dataclass(frozen=True, kw_only=True)
class ArtefactSettings(CheckedSettings):
    """Switches and levels of the scan artefacts (dB over the receiver noise per bin).

    Attributes:
        interference: whole-azimuth streaks on.
        interference_rate: mean number of streak rows per scan.
        interference_db: ``(low, high)`` level of a streak (uniform in dB).
        vehicle_returns: vehicle-fixed near returns on.
        vehicle_db: peak level of the vehicle returns (dB over noise).
        vehicle_seed: seed of the vehicle's patch layout (fixed per sensor).
        clutter: dense extended clutter on.
        clutter_db_at_10m: median clutter-to-noise ratio of one bin at 10 m (dB).
        clutter_exponent: range law of the clutter power, ``r^−exponent``.
        clutter_sigma_db: spread (standard deviation, dB) of the reflectivity texture.
        clutter_cell_m: lattice cell of the texture (m).
        clutter_seed: seed of the texture (world-fixed).
    """

    option_label: ClassVar[str] = "artefacts:"

    interference: bool = True
    interference_rate: float = setting(4.0, at_least=0)
    interference_db: tuple[float, float] = (10.0, 25.0)
    vehicle_returns: bool = True
    vehicle_db: float = 58.0
    vehicle_seed: int = 7
    clutter: bool = True
    clutter_db_at_10m: float = 13.0
    clutter_exponent: float = setting(1.2, at_least=0)
    clutter_sigma_db: float = setting(8.0, at_least=0)
    clutter_cell_m: float = setting(1.5, above=0)
    clutter_seed: int = 11

    def __post_init__(self) -> None:
        super().__post_init__()
        lo, hi = (float(v) for v in self.interference_db)
        if not lo <= hi:
            raise ConfigError(
                f"artefacts: interference_db must be (low, high) with low <= high, "
                f"got {self.interference_db!r}"
            )

    @classmethod
    def coerce(cls, value: Any) -> ArtefactSettings:
        """``value`` as settings: an instance, a mapping of fields (a JSON config), or a bool."""
        if isinstance(value, cls):
            return value
        if isinstance(value, bool):
            return cls(interference=value, vehicle_returns=value, clutter=value)
        if isinstance(value, dict):
            d = dict(value)
            if "interference_db" in d:
                d["interference_db"] = tuple(d["interference_db"])
            return cls(**d)
        raise ConfigError(f"artefacts must be ArtefactSettings, a mapping or a bool, got {value!r}")

    @property
    def any(self) -> bool:
        """Whether any artefact is on."""
        return self.interference or self.vehicle_returns or self.clutter


_TABLE = 1024  # lattice values repeat every 1024 cells (1.5 km at 1.5 m)


@lru_cache(maxsize=8)
def _lattice(seed: int) -> NDArray[np.float64]:
    """``(1024, 1024)`` uniform [0, 1) lattice values (world-fixed, seeded)."""
    return np.random.default_rng(seed).random((_TABLE, _TABLE))


def clutter_texture_db(
    x: NDArray[np.float64], y: NDArray[np.float64], settings: ArtefactSettings
) -> NDArray[np.float64]:
    """World-fixed reflectivity texture (dB, zero median) at world points ``(x, y)``.

    Bilinear value noise of two octaves on lattices of ``clutter_cell_m`` and a third of
    it, scaled to the standard deviation ``clutter_sigma_db``.
    """
    out = np.zeros(np.broadcast(x, y).shape)
    total = 0.0
    for octave, (cell, weight) in enumerate(
        ((settings.clutter_cell_m, 1.0), (settings.clutter_cell_m / 3.0, 0.6))
    ):
        gx, gy = x / cell, y / cell
        ix, iy = np.floor(gx).astype(np.int64), np.floor(gy).astype(np.int64)
        fx, fy = gx - ix, gy - iy
        tab = _lattice(settings.clutter_seed * 31 + octave)
        i0, j0 = ix % _TABLE, iy % _TABLE
        i1, j1 = (i0 + 1) % _TABLE, (j0 + 1) % _TABLE
        v00, v10, v01, v11 = tab[i0, j0], tab[i1, j0], tab[i0, j1], tab[i1, j1]
        v = (v00 * (1 - fx) + v10 * fx) * (1 - fy) + (v01 * (1 - fx) + v11 * fx) * fy
        out += weight * (v - 0.5)
        # Variance of bilinear value noise of U(0,1) lattice values, averaged over a cell:
        # (1/12)·(2/3)² per axis product → 1/27.
        total += weight * weight / 27.0
    return out * (settings.clutter_sigma_db / np.sqrt(total))


def _complex_noise(rng: np.random.Generator, shape: tuple[int, ...]) -> NDArray[np.complex64]:
    z = rng.standard_normal((2, *shape), dtype=np.float32)
    return ((z[0] + 1j * z[1]) * np.float32(np.sqrt(0.5))).astype(np.complex64)


def add_artefacts(
    field: NDArray[np.complex64],
    *,
    settings: ArtefactSettings,
    ranges_m: NDArray[np.float64],
    azimuths: NDArray[np.float64],
    row_poses: NDArray[np.float64],
    range_gain: NDArray[np.float64],
    noise_gain: float,
    rng: np.random.Generator,
    first_surface_m: NDArray[np.float64] | None = None,
    unit_noise: Callable[[np.random.Generator, int, int], NDArray[np.complex64]] | None = None,
    range_shift_m: NDArray[np.float64] | None = None,
    transmission: Callable[[NDArray[np.float64]], NDArray[np.floating]] | None = None,
) -> None:
    """Add the artefacts to a scan's complex bin field (in place, before the range window).

    Args:
        field: ``(A, nfft)`` complex bin field; the first ``B = ranges_m.size`` bins are used.
        settings: which artefacts, and their levels.
        ranges_m: ``(B,)`` bin centre ranges (m).
        azimuths: ``(A,)`` row azimuths in the sensor frame (rad).
        row_poses: ``(A, 3)`` world sensor pose of each row (m, m, rad).
        range_gain: ``(B,)`` receiver range compensation ``H(r)`` (0–1).
        noise_gain: ``Σh²/nfft`` of the range window (noise power scale, see the sensor).
        rng: this scan's generator.
        first_surface_m: ``(A,)`` range of the first opaque surface along each row
            (``inf``: none); clutter stops there.
        unit_noise: ``(rng, rows, bins)`` → circular complex noise of unit power (the
            sensor's fast generator); Gaussian by default.
        range_shift_m: ``(A,)`` apparent-range shift ``c_j β u_j`` of static targets on
            each row (the Doppler zig-zag); the clutter texture is shifted with it.
        transmission: ``(R,)`` ranges → ``(A, R)`` two-way foliage transmission in front
            of each range on each row (clutter behind a hedge is attenuated like returns).
    """
    noise = unit_noise or (lambda g, m, n: _complex_noise(g, (m, n)))
    a = field.shape[0]
    nb = ranges_m.size
    if settings.clutter:
        step = 8  # evaluate the texture every 8 bins (≈ 0.35 m): finer than a cell
        rc = ranges_m[::step]
        ang = row_poses[:, 2:3] + azimuths[:, None]
        # Apparent range r' = r + c β u: the texture sits at the true range r' − c β u.
        rt = rc[None, :] - (0.0 if range_shift_m is None else range_shift_m[:, None])
        xw = row_poses[:, 0:1] + rt * np.cos(ang)
        yw = row_poses[:, 1:2] + rt * np.sin(ang)
        tex = clutter_texture_db(xw, yw, settings)
        r = np.maximum(rc, 1.0)
        level_db = settings.clutter_db_at_10m + 10.0 * settings.clutter_exponent * np.log10(
            10.0 / r
        )
        g10 = float(np.interp(10.0, ranges_m, range_gain))
        power = (
            10 ** ((level_db[None, :] + tex) / 10.0)
            * (range_gain[::step] / max(g10, 1e-12))[None, :]
        )
        if first_surface_m is not None:
            power = np.where(rc[None, :] <= first_surface_m[:, None], power, 0.0)
        if transmission is not None:
            power = power * transmission(rc)
        # Linear interpolation along range between the samples (a step function would put
        # edges at the same bins in every row: a zero-shift structure without zig-zag).
        coarse = np.sqrt(power / noise_gain)
        coarse = np.concatenate([coarse, coarse[:, -1:]], axis=1)
        pos = np.arange(nb) / step
        k = np.minimum(pos.astype(np.intp), coarse.shape[1] - 2)
        f = (pos - k)[None, :]
        amp = (coarse[:, k] * (1.0 - f) + coarse[:, k + 1] * f).astype(np.float32)
        # Speckle independent per row: a shared draw would not shift with the row's
        # Doppler and would pull the zig-zag towards zero; the texture carries the shift.
        field[:, :nb] += noise(rng, a, nb) * amp
    if settings.vehicle_returns:
        vr = np.random.default_rng(settings.vehicle_seed)
        centres = vr.uniform(0, 2 * np.pi, 4)
        centres[0] = np.deg2rad(270.0)  # a rear-side sector, as in the Boreas scan
        widths = np.deg2rad(vr.uniform(15.0, 50.0, 4))
        rr = vr.uniform(1.0, 3.5, (4, 3))
        levels = settings.vehicle_db - vr.uniform(0.0, 12.0, (4, 3))
        da = np.angle(np.exp(1j * (azimuths[:, None] - centres[None, :])))  # (A, 4)
        wobble = 1.0 + 0.05 * rng.standard_normal((a, 1))
        for k in range(4):
            inside = np.abs(da[:, k]) < widths[k] / 2
            taper = np.cos(np.pi * da[inside, k] / widths[k]) ** 2
            for m in range(3):
                fb = np.interp(rr[k, m], ranges_m, np.arange(nb, dtype=np.float64))
                i0 = int(np.floor(fb))
                if not 0 <= i0 < nb - 1:
                    continue
                w1 = fb - i0
                amp = np.sqrt(10 ** (levels[k, m] / 10.0)) * taper * wobble[inside, 0]
                ph = np.exp(1j * (2.3 * k + 1.7 * m))
                field[inside, i0] += (amp * (1 - w1) * ph).astype(np.complex64)
                field[inside, i0 + 1] += (amp * w1 * ph).astype(np.complex64)
    if settings.interference and settings.interference_rate > 0:
        n = int(rng.poisson(settings.interference_rate))
        lo, hi = (float(v) for v in settings.interference_db)
        for _ in range(n):
            j = int(rng.integers(a))
            rows = [j, (j + 1) % a] if rng.random() < 0.5 else [j]
            lvl = rng.uniform(lo, hi)
            # Level drifts along range (a chirp of another radar sweeps through the band).
            drift = np.linspace(0.0, rng.uniform(-6.0, 6.0), nb)
            amp = np.sqrt(10 ** ((lvl + drift) / 10.0) / noise_gain).astype(np.float32)
            for jj in rows:
                field[jj, :nb] += noise(rng, 1, nb)[0] * amp


def render_artefacts(
    field: NDArray[np.complex64], model: Any, geo: Any, rng: np.random.Generator, occlusion: Any
) -> None:
    """:func:`add_artefacts` for the renderer.

    One scan of ``model`` (a ``SensorModel``) with ``geo`` (a ``ScanGeometry``) and the
    scan's occlusion buffer (clutter stops at each cell's first opaque surface).
    """
    cfg = model.config
    settings: ArtefactSettings = cfg.artefacts
    if not settings.any:
        return
    ranges = cfg.range_offset_m + (np.arange(cfg.num_bins) + 0.5) * cfg.bin_size_m
    x = ranges / cfg.stc_corner_m
    az = cfg.azimuths()
    first, trans = None, None
    if occlusion is not None:
        cells = occlusion.cell_of(az)
        first = np.asarray(occlusion.z)[cells] + float(occlusion.margin_m)

        def trans(r: NDArray[np.float64]) -> NDArray[np.floating]:
            cc = np.broadcast_to(cells[:, None], (cells.size, r.size)).ravel()
            rr = np.broadcast_to(r[None, :], (cells.size, r.size)).ravel()
            return occlusion.foliage_loss(cc, rr).reshape(cells.size, r.size)

    def unit_noise(g: np.random.Generator, m: int, n: int) -> NDArray[np.complex64]:
        buf = np.empty((m, n), np.complex64)
        model.fill_complex_noise(g, buf, np.ones(n))
        return buf

    vel = np.asarray(geo.velocity)
    ang = np.asarray(geo.poses)[:, 2] + az
    u = vel[:, 0] * np.cos(ang) + vel[:, 1] * np.sin(ang)  # closing speed of static ground
    shift = cfg.chirp_signs() * cfg.doppler_beta_s * u

    add_artefacts(
        field,
        settings=settings,
        ranges_m=ranges,
        azimuths=az,
        row_poses=np.asarray(geo.poses),
        range_gain=x * x / (1.0 + x * x),
        noise_gain=float(model.noise_gain),
        rng=rng,
        first_surface_m=first,
        unit_noise=unit_noise,
        range_shift_m=shift,
        transmission=trans,
    )
