"""What DAVE-NN sees of one scan: three input forms, each a fixed window in metres.

Every form is resampled from whatever bin size and bin count the log has onto a fixed
grid in metres, so one checkpoint serves logs of other sizes (RDD's 3600 bins,
Boreas' 6848 of 0.0438 m, Oxford's 3768 of 0.0432 m, a short simulated log). All need
the up/down modulation; a scan without it is refused (:class:`EstimatorError`).

- ``cartesian``: the paper's input, the up-chirp and down-chirp rows as a 2-channel
  Cartesian image (``cart_pixels`` square, half-width ``max_range_m``). The zig-zag is a
  shift of 2βv ≈ 1 m at 10 m/s: one or two pixels at 0.5 m/px.
- ``polar``: the same two channels in polar form, rows = azimuth pairs (resampled to
  ``n_rows``), columns = range from ``min_range_m`` to ``max_range_m`` every
  ``range_step_m``. The zig-zag is a pure shift along the columns, ≈ 23 bins at 10 m/s.
- ``ncc``: the two channels compared explicitly first: for each up/down azimuth pair
  the normalised cross-correlation of the two (high-passed) range profiles at lags
  ``−max_lag … +max_lag`` columns, a ``(1, n_rows, 2·max_lag + 1)`` map whose ridge
  traces ``2β u(α)`` over azimuth. Lag ``+ℓ`` means the up-chirp profile is the
  down-chirp profile shifted by ``ℓ·range_step_m`` to larger ranges (up: ``r + βu``,
  down: ``r − βu``; ``u`` the closing speed).

Values: power in [0, 1] (``cartesian``, ``polar``), correlation in [−1, 1] (``ncc``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import uniform_filter1d

from fusionodom.core import RadarScan
from fusionodom.errors import CheckedSettings, ConfigError, EstimatorError, setting
from fusionodom.radar.cartesian import CartesianGeometry
from fusionodom.radar.doppler_split import doppler_channels, doppler_channels_cartesian

__all__ = ["DAVE_INPUTS", "DaveInputConfig", "dave_input"]

DAVE_INPUTS = ("cartesian", "polar", "ncc")


@dataclass(frozen=True, kw_only=True)
class DaveInputConfig(CheckedSettings):
    """How a scan becomes DAVE-NN's input tensor.

    Attributes:
        kind: one of :data:`DAVE_INPUTS`.
        cart_pixels: Cartesian image size (``cartesian``; the paper: 255).
        max_range_m: far end of the window (m); the Cartesian half-width.
        min_range_m: near end of the polar window (m); skips the leakage near 0.
        range_step_m: polar column spacing (m).
        n_rows: azimuth pairs after resampling (``polar``, ``ncc``; 200 for 400 rows).
        max_lag: largest lag of the ``ncc`` map (columns); ±45 × 0.05 m covers
            ±2.25 m of 2βu, i.e. ±23 m/s at β = 0.049 s.
        highpass_m: width of the moving average removed from each profile before the
            correlation (m), so the slow fall of power with range does not dominate.
    """

    kind: str = setting("ncc", choices=DAVE_INPUTS)
    cart_pixels: int = setting(128, at_least=16, integer=True)
    max_range_m: float = 64.0
    min_range_m: float = 4.0
    range_step_m: float = setting(0.05, above=0)
    n_rows: int = setting(200, at_least=8, integer=True)
    max_lag: int = 45
    highpass_m: float = 1.5

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0 <= self.min_range_m < self.max_range_m:
            raise ConfigError(
                f"need 0 <= min_range_m < max_range_m, got {self.min_range_m}, {self.max_range_m}"
            )
        if not (isinstance(self.max_lag, int) and 1 <= self.max_lag < self.n_columns // 4):
            raise ConfigError(
                f"max_lag must be an integer in [1, {self.n_columns // 4}), got {self.max_lag!r}"
            )

    @property
    def n_columns(self) -> int:
        """Range columns of the polar window."""
        return int(round((self.max_range_m - self.min_range_m) / self.range_step_m))

    @property
    def channels(self) -> int:
        """Input channels of the network."""
        return 1 if self.kind == "ncc" else 2

    @property
    def shape(self) -> tuple[int, int, int]:
        """``(C, H, W)`` of the input."""
        if self.kind == "cartesian":
            return (2, self.cart_pixels, self.cart_pixels)
        if self.kind == "polar":
            return (2, self.n_rows, self.n_columns)
        return (1, self.n_rows, 2 * self.max_lag + 1)


def _polar_window(scan: RadarScan, cfg: DaveInputConfig) -> NDArray[np.float32]:
    """``(2, n_rows, n_columns)`` up/down rows resampled onto the fixed metric window."""
    img, _ = doppler_channels(scan)  # (2, A/2, B) in [0, 1]
    a = img.shape[1]
    if cfg.n_rows < a:
        # Both resamplings are linear and separable: the azimuth one first, on fewer
        # rows the range integral then costs a fraction (n_rows / (A/2)) of the time.
        img = _resample_rows(img.astype(np.float32, copy=False), cfg.n_rows)
    # Each column is the mean power over its range interval [r − step/2, r + step/2]:
    # the integral of the piecewise-constant bins, read off their running sum at the
    # column edges. Exact for any bin size, coarser or finer than the step; beyond the
    # log's last bin the window is empty (zero power).
    b = scan.bin_size_m
    run = np.concatenate(
        [np.zeros(img.shape[:-1] + (1,), np.float64), np.cumsum(img, axis=-1, dtype=np.float64)],
        axis=-1,
    )  # running sum at bin edges (in bins)
    edges = cfg.min_range_m + np.arange(cfg.n_columns + 1) * cfg.range_step_m
    pos = np.clip((edges - scan.range_offset_m) / b, 0.0, float(scan.num_bins))
    i0 = np.minimum(np.floor(pos).astype(np.int64), scan.num_bins - 1)
    frac = pos - i0
    at = run[..., i0] + frac * (run[..., i0 + 1] - run[..., i0])
    out = (np.diff(at, axis=-1) * (b / cfg.range_step_m)).astype(np.float32)
    if out.shape[1] != cfg.n_rows:
        out = _resample_rows(out, cfg.n_rows)
    return np.ascontiguousarray(out, dtype=np.float32)


def _resample_rows(x: NDArray[np.float32], n_rows: int) -> NDArray[np.float32]:
    """Azimuth pairs (axis 1) resampled to ``n_rows`` (linear, periodic in azimuth)."""
    a = x.shape[1]
    pos = (np.arange(n_rows) + 0.5) * a / n_rows - 0.5
    j0 = np.floor(pos).astype(np.int64)
    f = (pos - j0).astype(np.float32)[None, :, None]
    return x[:, j0 % a] * (1.0 - f) + x[:, (j0 + 1) % a] * f


def _ncc_map(polar: NDArray[np.float32], cfg: DaveInputConfig) -> NDArray[np.float32]:
    """``(1, n_rows, 2L+1)`` normalised cross-correlation of each up/down profile pair."""
    h = max(3, int(round(cfg.highpass_m / cfg.range_step_m)) | 1)
    x = polar - uniform_filter1d(polar, size=h, axis=-1, mode="nearest")
    x = x - x.mean(axis=-1, keepdims=True)
    up, down = x[0], x[1]
    n = up.shape[-1]
    # Zero padding by max_lag is enough for the lags kept to be linear, not circular.
    size = 1 << int(np.ceil(np.log2(n + cfg.max_lag + 1)))
    # c[ℓ] = Σ_r up[r + ℓ] · down[r]: peaks at ℓ = (r_up − r_down) / step = 2βu / step.
    c = np.fft.irfft(np.fft.rfft(up, size) * np.conj(np.fft.rfft(down, size)), size)
    lags = np.arange(-cfg.max_lag, cfg.max_lag + 1)
    c = c[:, lags % size]
    norm = np.sqrt((up * up).sum(-1) * (down * down).sum(-1))
    c = c / np.maximum(norm, 1e-12)[:, None]
    return c[None].astype(np.float32)


def dave_input(scan: RadarScan, cfg: DaveInputConfig) -> NDArray[np.float32]:
    """The ``cfg.shape`` float32 input of DAVE-NN for one scan.

    Raises:
        EstimatorError: the scan carries no up/down modulation.
    """
    if not scan.has_doppler:
        raise EstimatorError(
            f"scan {scan.source or scan.timestamp} has no up/down chirp modulation: DAVE-NN "
            "reads the Doppler zig-zag and cannot serve this sensor (set 'chirp' in "
            "radar_config.json if the sensor does alternate)"
        )
    if cfg.kind == "cartesian":
        geo = CartesianGeometry.fit_range(cfg.cart_pixels, cfg.max_range_m)
        return doppler_channels_cartesian(scan, geo).astype(np.float32, copy=False)
    polar = _polar_window(scan, cfg)
    return polar if cfg.kind == "polar" else _ncc_map(polar, cfg)
