"""The Navtech CTS350-X-class FMCW scanning radar: configuration and signal chain.

The parts of the model that belong to the sensor rather than the world:

* **Timing.** The antenna turns at ``rotation_hz``; a scan has ``num_azimuths`` rows,
  row ``j`` at ``t₀ + round(j · 10⁶ / (rotation_hz · A))`` µs (625 µs apart for
  400 azimuths at 4 Hz: 1600 azimuths per second). Its encoder count is
  ``round((j + ½) · E / A)`` (``E = 5600``), its azimuth ``count / E · 2π``.
* **Modulation.** Rows alternate up and down chirps (``even_up``: even rows up).
  A target whose range closes at ``u`` m/s appears at ``r + β u`` on an up-chirp row and
  ``r − β u`` on a down-chirp row. ``β = 0`` is a sensor without modulation (no
  up/down rows, as Oxford's).
* **Antenna.** A one-way power pattern ``|E(θ)|²`` of a cosine-tapered aperture,
  ``E(x) = cos(πx) / (1 − 4x²)``, ``x = (D/λ) sin θ``, with ``D/λ`` set so that the
  one-way half-power width is ``beam_fwhm_deg``; a floor at ``sidelobe_floor_db``
  (far sidelobes, radome scatter). Two-way gain ``|E|⁴``, averaged over the ``2π/A``
  the antenna turns while one row is measured.
* **Range response.** The beat signal of one chirp is windowed (Hann) and
  zero-padded; the range spectrum's impulse response is the window's transform,
  with a main lobe set by the chirp bandwidth (``c / 2B`` = 16.8 cm for 893 MHz,
  about 3.8 bins of 4.38 cm) and sidelobes at −31 dB falling 18 dB per octave.
* **Radar equation.** Received power ``P = K σ G(Δθ) r⁻⁴ H(r) 10^(−2 α r / 10)``:
  spreading ``r⁻⁴``, a receiver high-pass (range compensation) ``H(r) = x² / (1 + x²)``,
  ``x = r / stc_corner_m``, and atmospheric loss ``α``. ``K`` is set by
  ``snr_db_1m2_at_100m``: a 1 m² target at 100 m on boresight has that SNR.
* **Receiver.** Complex white noise of unit power per bin (before the range window;
  the window correlates it over neighbouring bins as in real data), ground clutter,
  transmitter leakage at the shortest ranges, soft saturation at ``saturation_db``
  and the uint8 log scale ``q = offset + counts_per_db · 10 log10 P`` (0.5 dB per count
  by default), clipped to ``[0, 255]``.

Everything is vectorised with numpy; tables (beam, window) are built once per
configuration.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from fusionodom.core import navtech
from fusionodom.errors import CheckedSettings, ConfigError, setting
from fusionodom.sim.artefacts import ArtefactSettings

__all__ = ["SensorConfig", "SensorModel", "SPEED_OF_LIGHT_M_S", "PARITIES", "BYTE10_MODES"]

SPEED_OF_LIGHT_M_S = 299_792_458.0
PARITIES = ("even_up", "odd_up")
BYTE10_MODES = ("valid", "chirp")


@dataclass(frozen=True, kw_only=True)
class SensorConfig(CheckedSettings):
    """Parameters of the simulated radar (defaults: Navtech CTS350-X as in the RDD).

    Geometry and format:
        num_azimuths: azimuth rows per scan (an even number).
        num_bins: range bins per row.
        bin_size_m: range-bin size (m).
        range_offset_m: range of bin 0's lower edge (m).
        rotation_hz: scans per second.
        encoder_size: encoder counts per revolution.
        doppler_beta_s: Doppler constant β (s): apparent range shift per m/s of closing
            speed. ``0``: a sensor without up/down modulation (as Oxford's): no row
            is shifted, every row's chirp is 0 (none), byte 10 is 255 (valid) and the
            log's ``radar_config.json`` says ``chirp: none``; ``chirp`` and ``byte10``
            then have no effect.
        chirp: which rows are up-chirps, ``even_up`` or ``odd_up``.
        byte10: what byte 10 of each row holds: ``valid`` (255 everywhere, Oxford) or
            ``chirp`` (255 on up rows, 0 on down rows, newer Boreas).

    Physics:
        carrier_hz: centre frequency (Hz), for the wavelength of the phases.
        bandwidth_hz: chirp bandwidth (Hz): range resolution ``c / 2B``.
        beam_fwhm_deg: one-way azimuth half-power beam width (deg).
        sidelobe_floor_db: one-way far-sidelobe floor of the antenna (dB).
        snr_db_1m2_at_100m: SNR of a 1 m² target at 100 m on boresight (dB).
        stc_corner_m: corner range of the receiver's high-pass range compensation (m).
        atmos_loss_db_per_km: two-way atmospheric loss (dB/km).
        saturation_db: received power (dB over noise) where the receiver saturates.
        leakage_db: peak transmitter-leakage power at zero range (dB over noise).
        ghost_2r_db: double-bounce ghost (target → ego car → target → radar) relative
            to the direct return of a target 10 m away (dB); it falls as r⁻² with the
            extra bounce's spreading (≈ σ_ego / 4πr², σ_ego ≈ 10 m²). Flat metal faces
            within 6° of square to the line of sight and ``ghost_2r_max_range_m``.
        ghost_2r_max_range_m: farthest target that gives a 2r ghost (m).
        noise_offset_counts: uint8 value of the receiver-noise power (0 dB).
        counts_per_db: uint8 counts per dB.

    Rendering:
        beam_rows: a scatterer is rendered in at most this many rows either side of
            its azimuth; within that, in every row where the antenna pattern (main
            lobe, sidelobes, floor) leaves its return at −30 dB of the noise or more.
        occlusion_cells: azimuth cells of the occlusion buffer per revolution.
        occlusion_margin_m: a scatterer counts as visible this far behind the first
            surface in its cell (half-width of that surface's range extent in a cell).

    Artefacts:
        artefacts: interference streaks, vehicle-fixed near returns and dense extended
            clutter (:class:`fusionodom.sim.artefacts.ArtefactSettings`; ``False``: none).
    """

    option_label: ClassVar[str] = "sensor option"

    num_azimuths: int = setting(navtech.AZIMUTHS, at_least=4, integer=True)
    num_bins: int = setting(navtech.BINS, at_least=16, integer=True)
    bin_size_m: float = setting(navtech.BIN_SIZE_M, above=0)
    range_offset_m: float = navtech.RANGE_OFFSET_M
    rotation_hz: float = setting(navtech.ROTATION_HZ, above=0)
    encoder_size: int = setting(navtech.ENCODER_SIZE, above=0, integer=True)
    doppler_beta_s: float = setting(navtech.DOPPLER_BETA_S, at_least=0)
    chirp: str = setting("even_up", choices=PARITIES)
    byte10: str = setting("valid", choices=BYTE10_MODES)
    carrier_hz: float = setting(76.5e9, above=0)
    bandwidth_hz: float = setting(893e6, above=0)
    beam_fwhm_deg: float = setting(1.8, above=0)
    sidelobe_floor_db: float = -40.0
    snr_db_1m2_at_100m: float = 40.0
    stc_corner_m: float = setting(30.0, above=0)
    atmos_loss_db_per_km: float = 0.8
    saturation_db: float = 115.0
    leakage_db: float = 30.0
    ghost_2r_db: float = -22.0
    ghost_2r_max_range_m: float = setting(40.0, above=0)
    noise_offset_counts: float = 23.0
    counts_per_db: float = setting(2.0, above=0)
    beam_rows: int = setting(24, at_least=1, integer=True)
    occlusion_cells: int = setting(2048, above=0, integer=True)
    occlusion_margin_m: float = 0.3
    artefacts: ArtefactSettings = ArtefactSettings()

    def __post_init__(self) -> None:
        super().__post_init__()
        # A mapping (JSON recipe) or a bool switches the artefacts (fusionodom.sim.artefacts).
        object.__setattr__(self, "artefacts", ArtefactSettings.coerce(self.artefacts))
        if self.num_azimuths % 2:
            raise ConfigError(
                f"num_azimuths (--azimuths) must be an even number >= 4 so that up and down "
                f"chirps pair up; got {self.num_azimuths}"
            )
        if self.num_azimuths > self.encoder_size:
            raise ConfigError(
                f"num_azimuths ({self.num_azimuths}) cannot exceed "
                f"encoder_size ({self.encoder_size})"
            )
        if 1e6 / (self.rotation_hz * self.num_azimuths) < 1.0:
            raise ConfigError("rotation_hz × num_azimuths exceeds 10⁶ azimuths per second")

    # ----------------------------------------------------------------- derived
    @property
    def scan_period_us(self) -> float:
        """Duration of one scan (µs)."""
        return 1e6 / self.rotation_hz

    @property
    def azimuth_period_us(self) -> float:
        """Time between rows (µs), 625 for the default sensor."""
        return 1e6 / (self.rotation_hz * self.num_azimuths)

    @property
    def wavelength_m(self) -> float:
        """Carrier wavelength (m)."""
        return SPEED_OF_LIGHT_M_S / self.carrier_hz

    @property
    def range_resolution_m(self) -> float:
        """Range resolution ``c / 2B`` (m)."""
        return SPEED_OF_LIGHT_M_S / (2.0 * self.bandwidth_hz)

    @property
    def max_range_m(self) -> float:
        """Far edge of the last bin (m)."""
        return self.range_offset_m + self.num_bins * self.bin_size_m

    def row_offsets_us(self) -> NDArray[np.int64]:
        """``(A,)`` time of each row after the scan's first row (µs)."""
        return np.round(np.arange(self.num_azimuths) * self.azimuth_period_us).astype(np.int64)

    def encoder_counts(self) -> NDArray[np.uint16]:
        """``(A,)`` encoder count of each row."""
        a = self.num_azimuths
        c = np.round((np.arange(a) + 0.5) * self.encoder_size / a).astype(np.int64)
        return np.mod(c, self.encoder_size).astype(np.uint16)

    def azimuths(self) -> NDArray[np.float64]:
        """``(A,)`` azimuth of each row (rad), exactly as a log reader computes it."""
        return self.encoder_counts().astype(np.float64) / self.encoder_size * 2.0 * np.pi

    @property
    def modulated(self) -> bool:
        """Whether rows alternate up and down chirps (``doppler_beta_s > 0``)."""
        return self.doppler_beta_s > 0

    def chirp_signs(self) -> NDArray[np.int8]:
        """``(A,)`` +1 for up-chirp rows, −1 for down-chirp rows (0 everywhere unmodulated)."""
        if not self.modulated:
            return np.zeros(self.num_azimuths, np.int8)
        rows = np.arange(self.num_azimuths)
        up = rows % 2 == (0 if self.chirp == "even_up" else 1)
        return np.where(up, 1, -1).astype(np.int8)

    def byte10_flags(self) -> NDArray[np.uint8]:
        """``(A,)`` byte-10 values written to each row."""
        if self.byte10 == "valid" or not self.modulated:
            return np.full(self.num_azimuths, 255, np.uint8)
        return np.where(self.chirp_signs() > 0, 255, 0).astype(np.uint8)

    @property
    def log_chirp_convention(self) -> str:
        """The ``chirp`` value for ``radar_config.json`` that describes these rows."""
        if not self.modulated:
            return "none"
        return "byte10" if self.byte10 == "chirp" else self.chirp


def _fft_length(n: int) -> int:
    """The smallest of 2^k, 3·2^k, 5·2^k, 15·2^k that is at least ``n``.

    pocketfft is markedly faster on these than on lengths with factors 7 or 11 that
    ``scipy.fft.next_fast_len`` may return (3840 vs 3773 points: ~1.7× faster).
    """
    best = None
    for m in (1, 3, 5, 15):
        k = max(0, int(np.ceil(np.log2(n / m))))
        while m * 2**k < n:
            k += 1
        best = m * 2**k if best is None else min(best, m * 2**k)
    return int(best)


def _aperture_field(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Field pattern ``cos(πx) / (1 − 4x²)`` of a cosine-tapered aperture (1 at x = 0)."""
    den = 1.0 - 4.0 * x * x
    near = np.abs(den) < 1e-9
    out = np.where(near, np.pi / 4.0, np.cos(np.pi * x) / np.where(near, 1.0, den))
    return out


class SensorModel:
    """Tables and signal-chain functions derived from a :class:`SensorConfig`.

    Args:
        config: the sensor configuration.
    """

    def __init__(self, config: SensorConfig) -> None:
        self.config = config
        self.azimuths = config.azimuths()
        self.row_offsets_us = config.row_offsets_us()
        self.chirp = config.chirp_signs()
        self.row_step = 2.0 * np.pi / config.num_azimuths
        self.nfft = _fft_length(config.num_bins + 128)
        # Build the tables now: the receiver back end reads them from another thread.
        _ = self._beam, self._beam_envelope, self.range_window, self.noise_gain
        _ = self.radar_constant

    # ------------------------------------------------------------------ antenna
    @cached_property
    def _beam(self) -> tuple[float, float, NDArray[np.float32]]:
        """Two-way gain table ``G(Δθ)`` (linear, 1 on boresight), smeared over a row."""
        c = self.config
        # Half-power point of |E|² for the cosine taper: solve |E(x)|² = 1/2 numerically.
        xs = np.linspace(0.0, 1.0, 200001)
        x_half = float(xs[np.argmin(np.abs(_aperture_field(xs) ** 2 - 0.5))])
        d_over_lambda = x_half / np.sin(np.radians(c.beam_fwhm_deg) / 2.0)
        half = (c.beam_rows + 1.5) * self.row_step
        step = min(self.row_step, np.radians(c.beam_fwhm_deg)) / 64.0
        grid = np.arange(-half, half + step / 2, step)
        floor = 10.0 ** (c.sidelobe_floor_db / 10.0)
        # Average the two-way pattern over the row's dwell (the antenna turns 2π/A).
        sub = (np.arange(32) + 0.5) / 32.0 - 0.5
        ang = grid[:, None] + sub[None, :] * self.row_step
        one_way = np.maximum(_aperture_field(d_over_lambda * np.sin(ang)) ** 2, floor)
        two_way = np.mean(one_way * one_way, axis=1)
        return float(-half), float(1.0 / step), (two_way / two_way.max()).astype(np.float32)

    @cached_property
    def _beam_envelope(self) -> NDArray[np.float64]:
        """``E[k]``: the largest two-way gain ``k − ½`` or more row spacings off axis.

        ``E[0] = 1``; non-increasing in ``k`` (``k = 0 … beam_rows + 1``).
        """
        lo, inv, table = self._beam
        ang = np.abs(lo + np.arange(table.size) / inv)
        k = np.arange(self.config.beam_rows + 2)
        edge = np.maximum(k - 0.5, 0.0) * self.row_step
        return np.array([float(table[ang >= e - 1e-12].max()) for e in edge])

    def rows_needed(self, power: NDArray[np.floating], threshold: float = 1e-3) -> NDArray[np.intp]:
        """How many rows either side a scatterer of boresight ``power`` shows in.

        The largest ``k ≤ beam_rows`` with ``power · E[k] ≥ threshold`` (0: only its own
        row): beyond that the antenna pattern puts it below −30 dB of the noise.
        """
        env = self._beam_envelope[1 : self.config.beam_rows + 1]  # k = 1 … beam_rows
        # env is non-increasing: count the k whose envelope keeps the return visible.
        return np.searchsorted(-env, -threshold / np.asarray(power, dtype=np.float64), side="right")

    def beam_gain(self, dtheta: NDArray[np.floating]) -> NDArray[np.float32]:
        """Two-way antenna gain (linear) at angle ``dtheta`` (rad) from a row's azimuth."""
        lo, inv, table = self._beam
        idx = np.rint((np.asarray(dtheta, dtype=np.float32) - np.float32(lo)) * np.float32(inv))
        idx = np.clip(idx, 0, table.size - 1).astype(np.intp)
        return table[idx]

    # -------------------------------------------------------------- range chain
    @cached_property
    def range_window(self) -> NDArray[np.complex64]:
        """``(nfft,)`` spectrum of the range response (beat-domain Hann window).

        Its inverse FFT is the real, symmetric impulse response ``h`` with ``h[0] = 1``.
        """
        c = self.config
        m = int(np.clip(round(self.nfft * c.bin_size_m / c.range_resolution_m), 3, self.nfft - 1))
        m += 1 - m % 2  # odd, so the window is centred on sample 0 and h is real
        w = np.zeros(self.nfft)
        k = np.arange(m) - (m - 1) // 2
        w[k % self.nfft] = 0.5 + 0.5 * np.cos(2.0 * np.pi * k / (m + 1))  # Hann, no zero ends
        w *= self.nfft / w.sum()  # h[0] = Σ w / N = 1: unit peak response
        return w.astype(np.complex64)

    @cached_property
    def noise_gain(self) -> float:
        """``Σ h²``: the noise power gain of the range response."""
        w = self.range_window.real.astype(np.float64)
        return float(np.sum(w * w) / self.nfft)

    def fill_complex_noise(
        self, rng: np.random.Generator, field: NDArray[np.complex64], variance: NDArray[np.float64]
    ) -> None:
        """Overwrite bin ``i`` of every row with circular complex noise of power ``variance[i]``.

        Bins from ``variance.size`` on (the FFT padding) are set to zero.

        Each real and imaginary part is the sum of two independent uniform variates
        (a triangular distribution), drawn straight from the generator's raw 64-bit
        output, which is several times cheaper than Gaussian sampling for the ~3 M
        values of a full-size scan. The range window then sums ~8 independent input
        samples per output bin (``(Σh²)² / Σh⁴``), so the noise a log holds is Gaussian
        to within an excess kurtosis of about −0.08 (Gaussian: 0) — indistinguishable
        in a uint8 log-power image.
        """
        a, nb = field.shape[0], variance.size
        raw = rng.bit_generator.random_raw(a * nb * 4 // 8 + 1).view(np.uint8)[: a * nb * 4]
        u = raw.reshape(2, a, 2 * nb)
        tri = np.add(u[0], u[1], dtype=np.int16)
        tri -= 255  # two U{0..255} have mean 255 together; variance 2 · (256² − 1) / 12
        # Per component, half the power; the same scale for the real and imaginary parts.
        scale = np.sqrt(0.5 * variance / (2.0 * (256.0**2 - 1.0) / 12.0)).astype(np.float32)
        flat = field.view(np.float32).reshape(a, -1)
        np.multiply(tri, np.repeat(scale, 2)[None, :], out=flat[:, : 2 * nb])
        flat[:, 2 * nb :] = 0.0

    @cached_property
    def radar_constant(self) -> float:
        """``K`` of the radar equation, in noise units × m⁴ / m²."""
        return float(
            10 ** (self.config.snr_db_1m2_at_100m / 10.0) / self.range_gain(np.array([100.0]))[0]
        )

    def range_gain(self, r: NDArray[np.floating]) -> NDArray[np.floating]:
        """``r⁻⁴ H(r) 10^(−α r / 10)``: everything in the radar equation that depends on range.

        With ``H(r) = x² / (1 + x²)``, ``x = r / r_c``: ``r⁻⁴ H = 1 / (r² (r² + r_c²))``.
        Computed in the input's precision (float32 stays float32).
        """
        c = self.config
        r = np.asarray(r)
        if r.dtype != np.float32:
            r = r.astype(np.float64)
        r = np.maximum(r, r.dtype.type(0.05))
        r2 = r * r
        atm = np.exp(r * r.dtype.type(-c.atmos_loss_db_per_km * np.log(10.0) / 1e4))
        return atm / (r2 * (r2 + r.dtype.type(c.stc_corner_m**2)))

    def to_counts(self, amplitude: NDArray[np.float32]) -> NDArray[np.uint8]:
        """Received amplitude ``|z|`` (√ noise units) → uint8 log scale, with soft saturation.

        The receiver limits smoothly: ``P → P / (1 + (P / P_sat)²)^½``; then
        ``q = offset + counts_per_db · 10 log10 P``, rounded down and clipped to [0, 255].
        """
        c = self.config
        with np.errstate(divide="ignore"):
            q = np.log10(amplitude)
        q *= np.float32(20.0 * c.counts_per_db)
        q += np.float32(c.noise_offset_counts)
        # Saturation matters only within a few dB of P_sat: fix those few bins up.
        knee = c.noise_offset_counts + c.counts_per_db * (c.saturation_db - 12.0)
        if q.max() > knee:
            hot = q > knee
            p_db = (q[hot] - c.noise_offset_counts) / c.counts_per_db
            q[hot] -= np.float32(c.counts_per_db * 5.0) * np.log10(
                1.0 + 10.0 ** ((2.0 * (p_db - c.saturation_db)) / 10.0)
            ).astype(np.float32)
        np.clip(q, 0.0, 255.0, out=q)
        return q.astype(np.uint8)

    def range_to_bin(self, r: NDArray[np.floating]) -> NDArray[np.float64]:
        """Fractional bin index (bin ``i`` has its centre at ``offset + (i + ½) · size``)."""
        c = self.config
        return (np.asarray(r, dtype=np.float64) - c.range_offset_m) / c.bin_size_m - 0.5
