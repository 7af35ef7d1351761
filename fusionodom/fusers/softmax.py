"""``softmax``: the paper's complementary filter on the forward translation.

Rennie et al., Sec. "Estimation fusion", line by line as :meth:`SoftmaxFuser.update`
computes it (S: the scan matcher, D: the velocity estimator, e.g. ``doppler`` or
``dave``, any estimator whose estimate carries t_x logits ``grids["tx"]``):

1. ``C_x = max_{t_y} C_xy``: the scan matcher's correlation reduced over t_y, all ``n``
   of its t_x bins: by default (``profile="whole"``) the whole correlation image's
   (the correlative estimator's ``grids["cx"]``, every shift of the image: n = 383
   at the default 384 px, ±63.7 m), else the search window's volume ``grids["txy"]``
   (``profile="window"``, ±8 m) (:func:`scan_matcher_profile`);
2. Eq. 4: ``C_x`` resized to the ``b`` bins of D's t_x logits ``l_x`` (bilinear, i.e.
   linear in the bin index, pixel-centre aligned: :func:`~fusionodom.core.resize_linear`),
   then both standardised to zero mean and unit variance (:func:`standardise`);
3. the confidences ``c_S = max softmax(C_x / τ_S)``, ``c_D = max softmax(l_x / τ_D)``
   (:func:`confidence`);
4. ``[w_S, w_D] = softmax([c_S, c_D] / τ_w)`` (:func:`complementary_weights`);
5. ``t_x = w_S t_x,S + w_D t_x,D`` with the two estimates' means; t_y and θ are S's.

Which ``C_x`` (``profile``): the standardised profile's peak measures how far the
correlation peak stands out from the *rest of the image's* shifts. The search window
alone is mostly peak (a raw radar correlation is a 1–2 m wide hill): 33 bins resized to
127 spread the peak over ~15 bins, and c_S stays at 0.03–0.06 on feature-rich and
tunnel scenes alike. Over the whole image the same peak stands on a long flat floor:
on simulated validation logs (20 s, seed 3) the median c_S is 0.61 on
the campus and 0.05 in the tunnel, against c_D ≈ 0.65 for the Doppler grid on both, so
the matcher takes the forward translation on about 40 % of the campus frames and none
of the tunnel's. That is the paper's rule; it hands over on the *sharpness* of the
matcher's peak, not on its accuracy relative to Doppler's, and on these simulated logs
Doppler's t_x is 2–40× more accurate everywhere, so the handover costs accuracy there
(the demo log's sections: ``docs/results.md``).

Resampling (``resample``): ``"paper"`` (default) is step 2 as written: the profile's
``n`` bins become ``b`` bins whatever their metric span. ``"metric"`` (an extension)
instead interpolates ``C_x`` *in metres* onto D's support values ([−1, 5] m):
physically aligned, but it upsamples the 0.5 m bins ~10×, the peak spreads over ~20
bins, c_S stays below ~0.05 and Doppler takes all weight in every frame.

``fuse_ty`` applies the same rule to t_y, with ``C_y = max over t_x of C_xy`` and D's
t_y logits: the extension the paper mentions but does not use.

Covariance (not in the paper): the covariance of the weighted sum of two independent
estimates, ``A Σ_S Aᵀ + B Σ_D Bᵀ`` with ``A = diag(w_S, 1, 1)``, ``B = diag(w_D, 0, 0)``,
plus the weighted spread ``w_S w_D (t_x,S − t_x,D)²`` on t_x, so that disagreement the
weights do not resolve shows up as uncertainty. It is positive definite whenever the
inputs are.

Gaussian logits (``velocity_input``): the paper's DAVE-NN logits are classifier scores,
flat away from their peak. A Gaussian's log-density ``−(t − μ)² / 2σ²`` is a parabola,
and standardising is affine, so its standardised shape — hence ``c_D`` — is the same
for every σ: a Doppler estimator that publishes Gaussian logits never looks confident.
``velocity_input="probabilities"`` (an extension; default ``"logits"``, the paper)
standardises ``softmax(l_x)`` instead, a peaked profile like ``C_x`` whose sharpness
follows σ. The same applies to t_y with ``fuse_ty``.

An estimate without the needed grid is given one from its own Gaussian on the same
support: for the scan matcher (no ``"txy"`` volume) the density profile
``exp(−(t − μ)² / 2σ²)``, peaked like a correlation; for the velocity estimator (no
``"tx"`` grid) the logits ``−(t − μ)² / 2σ²``. ``info["grid_S"]`` / ``info["grid_D"]``
say ``"gaussian"`` when that happened.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusionodom.core import Estimate, ScoreGrid1D, ScoreGrid2D, gaussian_grid, invalid_estimate
from fusionodom.core import softmax as softmax_fn
from fusionodom.core.estimate import UNOBSERVED_VARIANCE
from fusionodom.core.grids import resize_linear
from fusionodom.errors import CheckedSettings, ConfigError, setting
from fusionodom.fusers.configured import ConfiguredFuser
from fusionodom.registry import register_fuser

__all__ = [
    "PROFILE_SOURCES",
    "RESAMPLE_MODES",
    "VELOCITY_INPUTS",
    "SoftmaxConfig",
    "SoftmaxFuser",
    "standardise",
    "confidence",
    "complementary_weights",
    "scan_matcher_profile",
]


#: What the velocity estimator's grid is standardised as: its logits (paper) or softmax.
VELOCITY_INPUTS = ("logits", "probabilities")

#: How ``C_x`` is brought onto the velocity estimator's bins (module docstring).
RESAMPLE_MODES = ("paper", "metric")

#: Which correlation ``C_x`` is read: the whole image's or the search window's.
PROFILE_SOURCES = ("whole", "window")


@dataclass(frozen=True, kw_only=True)
class SoftmaxConfig(CheckedSettings):
    """Options of the ``softmax`` fuser.

    Attributes:
        scan_matcher: estimator name ('S') whose estimate carries the volume ``C_xy``
            (``grids["txy"]``) and provides t_y and θ.
        velocity: estimator name ('D') whose estimate carries the t_x logits ``l_x``
            (``grids["tx"]``, and ``grids["ty"]`` for ``fuse_ty``): ``doppler`` or a
            learned estimator such as ``dave``.
        resample: ``"paper"`` (Eq. 4: resize ``C_x``'s bins to ``b``) or ``"metric"``
            (interpolate it in metres onto D's support); see the module docstring.
        tau_s: temperature τ_S of the scan matcher's confidence (paper: 1).
        tau_d: temperature τ_D of the velocity estimator's confidence (paper: 1.2).
        tau_w: temperature τ_w of the weights (paper: 1e-4, nearly a hard switch).
        fuse_ty: also fuse t_y the same way (an extension; the paper fuses t_x only).
        tx_support: ``(start_m, stop_m, bins)`` of the t_x support used when the
            velocity estimate has no t_x grid (its default support).
        ty_support: the same for t_y (only with ``fuse_ty``).
        velocity_input: ``"logits"`` (the paper: standardise ``l_x``) or
            ``"probabilities"`` (standardise ``softmax(l_x)``; see the module docstring).
        profile: ``"whole"`` (default, Eq. 4: the scan matcher's ``C_x`` over every shift
            of the image, ``grids["cx"]``, where the estimate has it) or ``"window"``
            (``C_xy`` of the search window, ``grids["txy"]``).

    """

    scan_matcher: str = "correlative"
    velocity: str = "doppler"
    option_label: ClassVar[str] = "softmax fuser option"

    tau_s: float = setting(1.0, above=0)
    tau_d: float = setting(1.2, above=0)
    tau_w: float = setting(1e-4, above=0)
    fuse_ty: bool = False
    tx_support: tuple[float, float, int] = (-1.0, 5.0, 127)
    ty_support: tuple[float, float, int] = (-1.0, 1.0, 127)
    velocity_input: str = setting("logits", choices=VELOCITY_INPUTS)
    resample: str = setting("paper", choices=RESAMPLE_MODES)
    profile: str = setting("whole", choices=PROFILE_SOURCES)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.scan_matcher == self.velocity:
            raise ConfigError(
                "softmax fuser options scan_matcher and velocity name the same estimator "
                f"({self.scan_matcher!r}); name two different estimators"
            )
        for name in ("tx_support", "ty_support"):
            v = tuple(getattr(self, name))
            if len(v) != 3 or not v[0] < v[1] or int(v[2]) != v[2] or v[2] < 2:
                raise ConfigError(
                    f"softmax fuser option {name} must be (start_m, stop_m, bins) with "
                    f"start < stop and bins >= 2, got {getattr(self, name)!r}"
                )
            object.__setattr__(self, name, (float(v[0]), float(v[1]), int(v[2])))


def standardise(x: ArrayLike) -> NDArray[np.float64]:
    """Zero mean, unit (population) variance; a constant vector becomes all zeros."""
    v = np.asarray(x, dtype=np.float64)
    z = v - v.mean()
    sd = float(np.sqrt(np.mean(z * z)))
    return z / sd if sd > 0 else np.zeros_like(z)


def confidence(scores: ArrayLike, temperature: float) -> float:
    """The paper's sharpness confidence ``max softmax(standardise(scores) / τ)``, in (0, 1]."""
    return float(np.max(softmax_fn(standardise(scores), temperature)))


def complementary_weights(c_s: float, c_d: float, tau_w: float) -> tuple[float, float]:
    """``[w_S, w_D] = softmax([c_S, c_D] / τ_w)``; they sum to 1."""
    w = softmax_fn(np.array([c_s, c_d]), tau_w)
    return float(w[0]), float(w[1])


def scan_matcher_profile(
    volume: ScoreGrid2D | ScoreGrid1D,
    support: ArrayLike,
    axis: str = "tx",
    resample: str = "paper",
) -> ScoreGrid1D:
    """``C_x`` (``axis="tx"``: max over t_y) or ``C_y`` (max over t_x) on ``support``'s bins.

    ``volume`` is the 2-D ``C_xy``, or an already reduced 1-D profile (the correlative
    estimator's whole-image ``grids["cx"]`` / ``grids["cy"]``), used as it is.
    ``resample="paper"``: the profile's bins resized to ``len(support)`` bins (Eq. 4; the
    values are then labelled with ``support``, which they only stand for). ``"metric"``:
    linear interpolation onto the support values (m), clamped to the end values outside
    the profile's range.
    """
    if isinstance(volume, ScoreGrid1D):
        reduced = volume
    else:
        reduced = volume.max_over_y() if axis == "tx" else volume.max_over_x()
    s = np.asarray(support, dtype=np.float64)
    if resample == "paper":
        return ScoreGrid1D(s, resize_linear(reduced.logits, s.size))
    return reduced.resample(s)


@register_fuser("softmax")
class SoftmaxFuser(ConfiguredFuser[SoftmaxConfig]):
    """The paper's complementary filter (stateless; see the module docstring).

    Args:
        config: a :class:`SoftmaxConfig`; its fields may also be given as keywords.

    """

    name = "softmax"
    config_class = SoftmaxConfig

    @property
    def inputs(self) -> tuple[str, ...]:
        """Estimator names this fuser needs (checked when a pipeline is built)."""
        return (self.config.scan_matcher, self.config.velocity)

    def update(self, estimates: Mapping[str, Estimate], dt: float) -> Estimate:
        """Fuse the scan matcher's and the velocity estimator's estimates (``dt`` unused)."""
        cfg = self.config
        s = estimates.get(cfg.scan_matcher)
        d = estimates.get(cfg.velocity)
        s = s if s is not None and s.valid else None
        d = d if d is not None and d.valid else None
        if s is None or d is None:
            return self._single(s, d)
        info: dict[str, object] = {"used": f"{cfg.scan_matcher}+{cfg.velocity}"}
        w_s, w_d = self._weights(s, d, "tx", info)
        a = np.diag([w_s, 1.0, 1.0])
        b = np.diag([w_d, 0.0, 0.0])
        mean = s.mean.copy()
        mean[0] = w_s * s.mean[0] + w_d * d.mean[0]  # step 5: t_x = w_S t_x,S + w_D t_x,D
        spread = np.diag([w_s * w_d * (s.mean[0] - d.mean[0]) ** 2, 0.0, 0.0])
        if cfg.fuse_ty:
            w_sy, w_dy = self._weights(s, d, "ty", info)
            a[1, 1], b[1, 1] = w_sy, w_dy
            mean[1] = w_sy * s.mean[1] + w_dy * d.mean[1]
            spread[1, 1] = w_sy * w_dy * (s.mean[1] - d.mean[1]) ** 2
        cov = a @ s.cov @ a.T + b @ d.cov @ b.T + spread
        return Estimate(mean=mean, cov=cov, name=self.name, info=info)

    def _single(self, s: Estimate | None, d: Estimate | None) -> Estimate:
        """The output when at most one of the two estimates is usable."""
        cfg = self.config
        if s is not None:
            return Estimate(mean=s.mean, cov=s.cov, name=self.name, info=self._alone(1.0))
        if d is not None:
            # Velocity only: its translation; θ is left to the pipeline's motion prior.
            cov = d.cov.copy()
            cov[2, :] = cov[:, 2] = 0.0
            cov[2, 2] = UNOBSERVED_VARIANCE
            return Estimate(mean=d.mean, cov=cov, name=self.name, info=self._alone(0.0))
        return invalid_estimate(
            self.name,
            f"neither {cfg.scan_matcher!r} nor {cfg.velocity!r} gave a valid estimate",
        )

    def _alone(self, w_s: float) -> dict[str, object]:
        """``info`` of a single-estimator output: ``w_s`` 1 (scan matcher) or 0 (velocity)."""
        cfg, w_d = self.config, 1.0 - w_s
        used = cfg.scan_matcher if w_s else cfg.velocity
        sm, vel = f"w_{cfg.scan_matcher}", f"w_{cfg.velocity}"
        return {"w_S": w_s, "w_D": w_d, sm: w_s, vel: w_d, "used": used}

    def _weights(
        self, s: Estimate, d: Estimate, axis: str, info: dict[str, object]
    ) -> tuple[float, float]:
        """Confidences and weights for ``axis`` (``"tx"`` or ``"ty"``), recorded in ``info``."""
        cfg = self.config
        i = 0 if axis == "tx" else 1
        suffix = "" if axis == "tx" else "_y"
        logits = d.grid_1d(axis)
        if logits is None:
            start, stop, bins = cfg.tx_support if axis == "tx" else cfg.ty_support
            support = np.linspace(start, stop, bins)
            logits = gaussian_grid(float(d.mean[i]), float(d.cov[i, i]), support)
            info["grid_D" + suffix] = "gaussian"
        else:
            info["grid_D" + suffix] = axis
        whole = s.grids.get("cx" if axis == "tx" else "cy")
        volume = s.grids.get("txy")
        if cfg.profile == "whole" and isinstance(whole, ScoreGrid1D):
            # Steps 1-2: C_x over the whole image (max over t_y), resized to b bins (Eq. 4).
            profile = scan_matcher_profile(whole, logits.support, axis, cfg.resample)
            info["grid_S" + suffix] = "cx" if axis == "tx" else "cy"
        elif isinstance(volume, ScoreGrid2D):
            # The same from the search window's C_xy (the estimate's own volume).
            profile = scan_matcher_profile(volume, logits.support, axis, cfg.resample)
            info["grid_S" + suffix] = "txy"
        else:
            g = gaussian_grid(float(s.mean[i]), float(s.cov[i, i]), logits.support)
            profile = ScoreGrid1D(g.support, np.exp(g.logits - g.logits.max()))
            info["grid_S" + suffix] = "gaussian"
        scores_d = logits.logits
        if cfg.velocity_input == "probabilities":
            scores_d = softmax_fn(scores_d)
        c_s = confidence(profile.logits, cfg.tau_s)  # steps 2-3: standardise, max softmax
        c_d = confidence(scores_d, cfg.tau_d)
        w_s, w_d = complementary_weights(c_s, c_d, cfg.tau_w)  # step 4
        # The paper's symbols, and the same keyed by estimator (steps.csv's fuser_w_<name>).
        sm, vel, tag = cfg.scan_matcher, cfg.velocity, "" if axis == "tx" else "_ty"
        info.update(
            {
                f"c_S{suffix}": c_s,
                f"c_D{suffix}": c_d,
                f"w_S{suffix}": w_s,
                f"w_D{suffix}": w_d,
                f"c_{sm}{tag}": c_s,
                f"c_{vel}{tag}": c_d,
                f"w_{sm}{tag}": w_s,
                f"w_{vel}{tag}": w_d,
            }
        )
        return w_s, w_d
